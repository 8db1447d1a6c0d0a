"""The environment's Gymnasium ids, registered when this module is imported.

Any of these makes ``gymnasium.make("UAVCoop-v0", **kwargs)`` work::

    gymnasium.make("uav_coop_env.envs.registration:UAVCoop-v0")  # gymnasium imports this module
    import uav_coop_env.envs.registration                         # explicitly
    from uav_coop_env import uav_coop_v0                     # any environment face imports it

``import uav_coop_env`` alone does not: the package's own import loads no RL library (not
even gymnasium), so that its geometry, planning, plants and disturbances can be used without
one (docs/design.md, "Architecture").
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

#: Gymnasium id -> entry point (``module:class``).
GYMNASIUM_IDS: dict[str, str] = {
    "UAVCoop-v0": "uav_coop_env.envs.centralized:UAVCoopCentralEnv",
}


def register_gymnasium_envs() -> None:
    """Register every id of ``GYMNASIUM_IDS`` that is not registered yet (idempotent)."""
    for env_id, entry_point in GYMNASIUM_IDS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)


register_gymnasium_envs()
