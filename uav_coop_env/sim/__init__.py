"""The batched simulation core: ``CoopCore`` steps B lock-step episodes of N UAVs each.

- ``config.EnvConfig``: every setting of an episode, checked when made;
- ``scenarios``: start poses, target and wind; ``plan_pool``: pre-planned geometries;
- ``core.CoopCore`` with its stages: ``actions`` (action to command), ``events`` (arrivals,
  collisions), ``rewards``, ``observations`` (``observation_layout``: the feature table),
  ``comms`` (delayed, lossy team messages), ``faults``;
- ``episode_record``, ``records``, ``metrics``: what an episode leaves, and each metric's
  one definition.

No RL library is imported here: the faces in ``uav_coop_env.envs`` wrap this core.
"""
