"""Test-wide settings: hypothesis runs derandomized so CI is reproducible; set
HYPOTHESIS_PROFILE=explore to search with fresh random examples (and more of them)."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None, max_examples=300)
settings.register_profile("explore", max_examples=20000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
