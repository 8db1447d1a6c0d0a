"""Training and loading of learned comparators (stable-baselines3).

Empty for now: the VecEnv face, ``uav-coop train`` and the shipped models arrive with the
learned-comparators issue.
"""
