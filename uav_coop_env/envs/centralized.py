"""``gymnasium.make("UAVCoop-v0")``: the whole team as one single-agent Gymnasium env.

Observation: the ParallelEnv's ``state()`` (for each agent an alive flag and its
observation). Action: ``Box(-1, 1, (2 N,), float32)``, agent i's two action components at
``[2i, 2i + 2]``; components of agents that have left are ignored. Reward: the sum of the
agents' rewards. ``terminated`` when every agent has ended by arrival or collision,
``truncated`` at the time limit. ``info["episode_metrics"]`` at the end (None where a
metric is undefined: no NaN in infos).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

import uav_coop_env.envs.registration  # noqa: F401  (importing any face registers the Gymnasium ids)
from uav_coop_env.envs.parallel import raw_env
from uav_coop_env.sim.actions import numeric_actions
from uav_coop_env.sim.metrics import finite_or_none


class UAVCoopCentralEnv(gym.Env):
    """Centralized form of ``uav_coop_v0`` (arguments: those of ``EnvConfig``)."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(self, **kwargs: Any) -> None:
        self.parallel = raw_env(**kwargs)
        self.config = self.parallel.config  # the EnvConfig, as on the other faces
        self.render_mode = self.parallel.render_mode
        self.agents = list(self.parallel.possible_agents)
        self.observation_space = self.parallel.state_space
        self.action_space = spaces.Box(-1.0, 1.0, (2 * len(self.agents),), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        _, infos = self.parallel.reset(seed=seed, options=options)
        return self.parallel.state(), {"agents": infos}

    def step(self, action):
        a = numeric_actions(action, "action")
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}; got {a.shape}")
        if not np.isfinite(a).all():
            bad = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(f"action component {bad} (agent {self.agents[bad // 2]}) must be "
                             f"finite; got {a[bad]}")
        live = self.parallel.agents
        actions = {ag: a[2 * i: 2 * i + 2] for i, ag in enumerate(self.agents) if ag in live}
        _, rewards, terms, truncs, infos = self.parallel.step(actions)
        reward = float(sum(rewards.values()))
        done = not self.parallel.agents
        truncated = bool(done and any(truncs.values()))
        terminated = bool(done and not truncated)
        info: dict[str, Any] = {"agents": infos}
        if self.parallel.episode_metrics is not None:
            info["episode_metrics"] = finite_or_none(self.parallel.episode_metrics)
        return self.parallel.state(), reward, terminated, truncated, info

    def render(self):
        return self.parallel.render()

    def close(self) -> None:
        self.parallel.close()
