"""``from uav_coop_env import uav_coop_v0``: PettingZoo entry points.

- ``uav_coop_v0.parallel_env(**kwargs)``: the ParallelEnv.
- ``uav_coop_v0.env(**kwargs)``: the AEC form (``parallel_to_aec``, order-enforcing).
- ``uav_coop_v0.raw_env``: the ParallelEnv class.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec

import uav_coop_env.registration  # noqa: F401  (importing any face registers the Gymnasium ids)
from uav_coop_env.parallel_env import raw_env


def parallel_env(**kwargs: Any) -> raw_env:
    """The ParallelEnv (see ``raw_env`` for the arguments)."""
    return raw_env(**kwargs)


def env(**kwargs: Any):
    """The AEC form of the environment."""
    return parallel_to_aec(raw_env(**kwargs))


__all__ = ["env", "parallel_env", "raw_env"]
