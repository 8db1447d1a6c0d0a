"""Infos one flat NaN-free shape (so PettingZoo's seed test and tensor stacking work), and
observations that never hide a non-finite value behind a clip."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pettingzoo.test import seed_test
from pettingzoo.utils.conversions import parallel_to_aec

from uav_coop_env import uav_coop_v0
from uav_coop_env.envs.parallel import FLAT_INFO_KEYS


def _random_actions(env, rng):
    return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}


def _rollout(seed: int, **kwargs):
    """Every (observations, rewards, terminations, truncations, infos) of one episode."""
    env = uav_coop_v0.parallel_env(**kwargs)
    out = [env.reset(seed=seed)]
    rng = np.random.default_rng(seed)
    while env.agents:
        out.append(env.step(_random_actions(env, rng)))
    return out, env


def _assert_flat(info: dict) -> None:
    assert tuple(info) == FLAT_INFO_KEYS
    for key, value in info.items():
        assert isinstance(value, bool | int | float), key
        assert math.isfinite(value), key


def test_pettingzoo_seed_test_passes_on_the_aec_form():
    """PettingZoo compares infos with ==; NaN != NaN made this fail."""
    seed_test(lambda: parallel_to_aec(uav_coop_v0.parallel_env(plant="point_mass",
                                                                max_cycles=120)),
              num_cycles=200)


def test_two_rollouts_are_equal_to_the_truncation_step():
    a, env = _rollout(3, scenario="random", max_cycles=150)  # the default plant: 6-DOF
    b, _ = _rollout(3, scenario="random", max_cycles=150)
    assert len(a) == len(b) == 151  # reset + 150 steps: nobody arrives in 75 s
    last_obs, _, _, last_trunc, last_info = a[-1]
    assert all(last_trunc.values())
    for (obs_a, *rest_a), (obs_b, *rest_b) in zip(a, b, strict=True):
        assert obs_a.keys() == obs_b.keys()
        for agent in obs_a:
            np.testing.assert_array_equal(obs_a[agent], obs_b[agent])
        assert rest_a == rest_b  # rewards, flags and infos (the last: infos) compare with ==
    assert not env.unwrapped.episode_metrics["all_arrived"]


@pytest.mark.parametrize("plant", ["point_mass", "six_dof"])
def test_infos_have_one_flat_shape_at_reset_and_every_step(plant):
    env = uav_coop_v0.parallel_env(plant=plant, action_mode="residual", max_cycles=700)
    _, infos = env.reset(seed=0)
    assert set(infos) == set(env.possible_agents)
    for info in infos.values():
        _assert_flat(info)
        assert not info["arrived"] and info["arrival_time_s"] == -1.0
    arrivals = 0
    while env.agents:
        _, rewards, _, _, infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
        for agent, info in infos.items():
            _assert_flat(info)
            terms = sum(v for k, v in info.items() if k.startswith("reward_"))
            assert rewards[agent] == pytest.approx(terms)
            if info["arrived"]:
                arrivals += 1
                assert info["arrival_time_s"] > 0 and 0 <= info["terminal_heading_error_deg"] < 5
    assert arrivals == 4


def test_full_infos_carry_the_nested_forms_without_nan():
    env = uav_coop_v0.parallel_env(plant="point_mass", info_level="full", max_cycles=4)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    while env.agents:
        _, _, _, _, infos = env.step(_random_actions(env, rng))
    for info in infos.values():
        assert set(info) >= set(FLAT_INFO_KEYS) | {"reward_terms", "episode_metrics"}
        metrics = info["episode_metrics"]
        # Nobody arrived in 2 s: spread and heading are undefined (None, never NaN).
        assert metrics["arrival_time_spread_s"] is None
        assert metrics["max_terminal_heading_error_deg"] is None
        assert metrics["success"] is False
    with pytest.raises(ValueError, match="info_level"):
        uav_coop_v0.parallel_env(info_level="nested")


def test_a_non_finite_observation_raises_naming_the_agent_and_feature():
    env = uav_coop_v0.parallel_env(plant="point_mass")
    env.reset(seed=0)
    core = env.unwrapped.core
    core.ground_velocity[0, 2, 0] = np.nan  # the team's mean ETA, so everyone's timing
    with pytest.raises(FloatingPointError, match=r"uav_0.*'timing' is nan"):
        core.observations()
    env.reset(seed=0)
    core.proj.cross[0, 1] = np.inf
    with pytest.raises(FloatingPointError, match=r"uav_1.*'cross_track' is inf"):  # not clipped
        core.observations()


def test_a_non_finite_plant_state_raises_naming_the_agent_and_variable():
    env = uav_coop_v0.parallel_env(plant="point_mass")
    env.reset(seed=0)
    core = env.unwrapped.core
    core.state[0, 3, core.plant.layout.X] = np.inf
    with pytest.raises(FloatingPointError, match=r"uav_3.*'X'"):
        env.step({a: np.zeros(2, np.float32) for a in env.agents})


def test_clipped_features_are_counted_not_hidden():
    env = uav_coop_v0.parallel_env(plant="point_mass")
    env.reset(seed=0)
    core = env.unwrapped.core
    assert core.clip_counts.sum() == 0 and core.obs_clipped.sum() == 0
    core.proj.cross[0, 1] = 50_000.0  # 50 km off the path: the feature's bound is 10 km
    obs = core.observations()
    names = env.unwrapped.observation_layout.component_names
    k = names.index("cross_track")
    assert obs[0, 1, k] == env.observation_space("uav_1").high[k]
    assert core.obs_clipped[0].tolist() == [0, 1, 0, 0]
    assert core.clip_counts[k] == 1 and core.clip_counts.sum() == 1
    core.proj.cross[0, 2] = -50_000.0  # and below the lower bound, on another agent
    obs = core.observations()
    assert obs[0, 2, k] == env.observation_space("uav_2").low[k]
    assert core.obs_clipped[0].tolist() == [0, 1, 1, 0] and core.clip_counts[k] == 3
    _, infos = env.reset(seed=0)
    assert core.clip_counts.sum() == 0 and infos["uav_1"]["observation_clipped"] == 0
