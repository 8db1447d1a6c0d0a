"""The comparators that act on the environment, and the harness that evaluates them.

- ``policy.Policy``: the interface (``reset(env, seed)``, ``act(observations, env)``);
  ``registry.POLICIES``: every scripted policy by name.
- ``guidance.DubinsPolicy``: pure static planning (the paper's "Dubins" row).
- ``guidance.GuidancePolicy``: vector-field follower + arrival-time consensus (beyond the paper).
- ``swarm``: the paper's planners of Sec. 3.2, PSO and Dubins-CPSO, over the (chaotic)
  particle-swarm optimiser.
- ``learned.LearnedPolicy``: a trained model (``baselines/models``, ``policy_file``) as a
  policy.
- ``harness``: the Monte Carlo harness behind ``uav-coop evaluate`` and the leaderboard.
- ``results_io``: results files written atomically, one writer per folder.
"""
