"""Scripted comparators and the Monte Carlo evaluation harness.

- ``policy.Policy``: the interface (``reset(env, seed)``, ``act(observations, env)``).
- ``guidance.DubinsPolicy``: pure static planning (the paper's "Dubins" row).
- ``guidance.GuidancePolicy``: vector-field follower + arrival-time consensus (beyond the paper).
- ``evaluate``: the harness behind ``uav-coop evaluate``.
- ``swarm``: the (chaotic) particle-swarm optimiser, batched over particles.
- ``swarm_policies.PSOPolicy`` / ``DubinsCPSOPolicy``: the paper's planners of Sec. 3.2
  (Dubins-CPSO's terminal heading is < 1.5 deg in 47 of the 50 random trials; README).
- ``learned.LearnedPolicy``: a trained SB3 model (``training/models``) as a policy.
"""
