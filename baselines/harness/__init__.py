"""The Monte Carlo harness over the policies: ``monte_carlo`` (``uav-coop evaluate``: seeded
trials, resumable results), ``episode`` (one trial), ``backends`` (process pool or Ray),
``leaderboard`` (every task × policy) and ``plots`` (figures of plans and results)."""
