"""The environment's faces over the simulation core, and its renderer.

- ``parallel.ParallelEnv``: PettingZoo's parallel API (``uav_coop_env.uav_coop_v0`` also
  gives the AEC form);
- ``centralized.CentralizedEnv``: one Gymnasium agent flying the whole team
  (``gymnasium.make("UAVCoop-v0")``; ids registered by ``registration``);
- ``vector.CoopVecEnv``: B teams batched as a stable-baselines3 VecEnv;
- ``render``: frames of a running episode (``drawing``: the shared matplotlib primitives).

Task names (``uav_coop_env.tasks``) are resolved here, at the faces.
"""
