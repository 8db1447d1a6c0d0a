"""Training of learned comparators (stable-baselines3) on the batched env
(``uav_coop_env.envs.vector.CoopVecEnv``).

- ``config.TrainConfig``: one training run (no RL import; the CLI reads its defaults).
- ``train.train``: ``uav-coop train`` (PPO / SAC, held-out evaluation, checkpoints, resume).
- ``held_out.evaluate_policy_batched``: one batched episode per held-out seed.
- ``supersuit_route.make_supersuit_vec_env``: the SuperSuit path to SB3, for comparison.
- the shipped PPO and SAC policies it trained live in ``baselines/models/`` (package data,
  flown by ``baselines.learned.LearnedPolicy``).
"""
