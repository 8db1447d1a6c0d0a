"""Long-running checks that print figures (soak, extremes sweep); reduced versions run in tests."""
