"""The interface every comparator implements, and helpers to map commands to actions.

A policy is reset with the environment (after ``env.reset``) and then asked for one action
per live agent each step. Scripted planners read the true state only through ``env.team``
(``uav_coop_env.sim.team_view.TeamView``: poses, airspeeds, ground velocities, the wind
estimate, the plan, the reference paths and the progress along them, read-only, with
units) and never the env's own attributes; they act in ``action_mode="absolute"`` through
``env.action_for_command``.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Policy(Protocol):
    """A controller of the whole team."""

    name: str

    def reset(self, env: Any, seed: int | None = None) -> None:
        """Prepare for the episode the env has just been reset to (``seed`` for any
        randomness of the policy's own)."""

    def act(self, observations: dict[str, np.ndarray], env: Any) -> dict[str, np.ndarray]:
        """One action per agent in ``env.agents``."""


def actions_from_commands(env: Any, n_z: np.ndarray, speed_mps: np.ndarray
                          ) -> dict[str, np.ndarray]:
    """Actions for the live agents from ``(N,)`` overload and airspeed commands."""
    acts = env.action_for_command(n_z, speed_mps)
    return {a: acts[env.agent_index(a)] for a in env.agents}
