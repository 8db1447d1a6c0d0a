"""Reduced soak: every task on both plants, random and extreme actions (full authority
bang-bang, switching every step), turbulence, gusts, faults and lossy comms wherever the
task has them. No exception; every observation finite and inside its space, every reward
and every flat info a finite number; the metrics finite wherever they are defined."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env import uav_coop_v0
from uav_coop_env.envs.parallel import FLAT_INFO_KEYS
from uav_coop_env.tasks import task_names

#: Metrics that are NaN by definition when some UAV did not arrive (docs/design.md).
_UNDEFINED_UNLESS_ALL_ARRIVED = {"arrival_time_spread_s", "max_terminal_heading_error_deg"}


def _actions(env, rng: np.random.Generator, mode: str, step: int) -> dict:
    if mode == "bang-bang":  # the extremes, flipping sign every step
        sign = 1.0 if step % 2 == 0 else -1.0
        return {a: np.array([sign, -sign], np.float32) for a in env.agents}
    return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}


@pytest.mark.parametrize("plant", ["point_mass", "six_dof"])
@pytest.mark.parametrize("task", task_names())
def test_soak_every_task(task, plant):
    # Faults strike in the first 20 s here (the tasks draw 60-180 s), inside these episodes.
    strike = {"fault_time_range_s": (2.0, 20.0)} if task.startswith("faults") else {}
    env = uav_coop_v0.parallel_env(task=task, plant=plant, max_cycles=50, **strike)
    space = env.observation_space(env.possible_agents[0])
    rng = np.random.default_rng(0)
    steps = 0
    for episode, mode in enumerate(("random", "bang-bang", "random")):
        obs, infos = env.reset(seed=9_000_000 + episode)
        while env.agents:
            for agent, o in obs.items():
                assert np.isfinite(o).all() and space.contains(o), (agent, steps)
            for agent, info in infos.items():
                values = [info[k] for k in FLAT_INFO_KEYS]
                assert all(math.isfinite(v) for v in values), (agent, info)
            obs, rewards, _, _, infos = env.step(_actions(env, rng, mode, steps))
            assert all(math.isfinite(r) for r in rewards.values()), rewards
            steps += 1
        metrics = env.unwrapped.episode_metrics
        for key, value in metrics.items():
            if isinstance(value, float) and key not in _UNDEFINED_UNLESS_ALL_ARRIVED:
                assert math.isfinite(value), (key, value)
        assert np.isfinite(env.state()).all()
        if strike:  # the fault struck during the episode
            core = env.unwrapped.core
            assert core.faults.uav[0] >= 0 and core.faults.time_s[0] <= core.time_s[0]
    assert steps >= 150


def test_soak_whole_flights_by_the_follower():
    """Random residuals on the path follower fly every task's plans to their end on both
    plants, so arrivals, collisions, misses and faults all happen: no exception, nothing
    non-finite, nothing outside the airframe's envelope (``studies.flight_checks``)."""
    from studies.soak import soak_episodes

    result = soak_episodes(16, max_cycles=1200, seed=3, progress=False, follower=True)
    assert result["exceptions"] == 0, result["exception_messages"]
    assert result["non_finite"] == 0 and result["outside_envelope"] == 0, result["problems"]
    assert result["episodes"] == 16 and result["arrivals"] > 20
