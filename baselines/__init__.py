"""Scripted comparators and the Monte Carlo evaluation harness.

- ``policy.Policy``: the interface (``reset(env, seed)``, ``act(observations, env)``).
- ``guidance.DubinsPolicy``: pure static planning (the paper's "Dubins" row).
- ``guidance.GuidancePolicy``: vector-field follower + arrival-time consensus (beyond the paper).
- ``evaluate``: the harness behind ``uav-coop evaluate``.

PSO and Dubins-CPSO (Sec. 3.2) are not implemented yet.
"""
