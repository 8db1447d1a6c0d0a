"""``from uav_coop_env import uav_coop_v0``: PettingZoo entry points.

- ``uav_coop_v0.parallel_env(**kwargs)``: the ParallelEnv.
- ``uav_coop_v0.env(**kwargs)``: the AEC form (PettingZoo's ``parallel_to_aec``, each action
  checked when it is given, order-enforcing).
- ``uav_coop_v0.raw_env``: the ParallelEnv class.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec_wrapper
from pettingzoo.utils.wrappers import OrderEnforcingWrapper

import uav_coop_env.envs.registration  # noqa: F401  (importing any face registers the Gymnasium ids)
from uav_coop_env.envs.parallel import raw_env


def parallel_env(**kwargs: Any) -> raw_env:
    """The ParallelEnv (see ``raw_env`` for the arguments)."""
    return raw_env(**kwargs)


class CheckedAEC(parallel_to_aec_wrapper):
    """PettingZoo's AEC conversion with each action checked when the agent gives it.

    The plain conversion stores an agent's action and hands the whole set to the ParallelEnv
    when the last agent has acted: a bad action from an earlier agent would surface at
    someone else's turn and stay stored, so the episode could not go on. Here a bad action is
    refused at its own agent's turn (``raw_env.check_action``: TypeError / ValueError naming
    the agent) and nothing changes; a departed agent's turn takes ``None`` only.
    """

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            if action is not None:
                raise ValueError(f"{agent} has ended: its turn takes action None (PettingZoo's "
                                 f"dead step); got {action!r:.100}")
        else:
            self.env.check_action(agent, action)
        super().step(action)


def env(**kwargs: Any) -> OrderEnforcingWrapper:
    """The AEC form of the environment (``CheckedAEC``, order-enforcing)."""
    return OrderEnforcingWrapper(CheckedAEC(raw_env(**kwargs)))


__all__ = ["CheckedAEC", "env", "parallel_env", "raw_env"]
