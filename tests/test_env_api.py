"""API compliance of every face of uav_coop_v0, with the known traps of the API stack in mind
(docs/design.md)."""

from __future__ import annotations

import hashlib
import pickle
import subprocess
import sys
import textwrap

import cloudpickle
import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from pettingzoo.test import (
    api_test,
    max_cycles_test,
    parallel_api_test,
    parallel_seed_test,
    render_test,
    seed_test,
)
from stable_baselines3.common.env_checker import check_env as sb3_check_env

from uav_coop_env import uav_coop_v0

FAST = {"plant": "point_mass"}


class _PointMassModule:
    """``max_cycles_test`` wants a module; this one builds point-mass envs."""

    @staticmethod
    def parallel_env(**kw):
        return uav_coop_v0.parallel_env(plant="point_mass", **kw)

    @staticmethod
    def env(**kw):
        return uav_coop_v0.env(plant="point_mass", **kw)


def test_metadata_and_agents():
    env = uav_coop_v0.parallel_env(**FAST)
    assert env.metadata["name"] == "uav_coop_v0"
    assert env.metadata["render_modes"] == ["human", "rgb_array"]
    assert env.metadata["is_parallelizable"] is True and env.metadata["render_fps"] > 0
    assert env.possible_agents == ["uav_0", "uav_1", "uav_2", "uav_3"]
    # Spaces are built once: the same object every call (a known trap: lru_cache keeps envs alive).
    assert env.observation_space("uav_0") is env.observation_space("uav_0")
    assert env.action_space("uav_1") is env.action_space("uav_1")
    assert uav_coop_v0.raw_env is type(env)


@pytest.mark.parametrize("plant", ["point_mass", "six_dof", "six_dof_heun", "six_dof_ab2",
                                   "six_dof_lanes"])
def test_pettingzoo_parallel_api(plant):
    parallel_api_test(uav_coop_v0.parallel_env(plant=plant), num_cycles=120)


@pytest.mark.parametrize("n", [2, 8, 16])
def test_parallel_api_random_scenario_sizes(n):
    parallel_api_test(uav_coop_v0.parallel_env(scenario="random", n_uavs=n, **FAST),
                      num_cycles=60)


def test_pettingzoo_aec_api():
    # Only the AEC test checks observation dtype, bounds and flag types (a known trap).
    api_test(uav_coop_v0.env(**FAST), num_cycles=200)


def test_pettingzoo_seed_tests():
    parallel_seed_test(lambda: uav_coop_v0.parallel_env(scenario="random", **FAST),
                       num_cycles=100)
    seed_test(lambda: uav_coop_v0.env(scenario="random", **FAST), num_cycles=100)


def test_pettingzoo_max_cycles():
    max_cycles_test(_PointMassModule)


def test_max_cycles_set_on_the_env_below_one_is_refused_by_name():
    """Wrappers may set ``max_cycles`` on the env; the time feature divides by it."""
    env = uav_coop_v0.parallel_env(scenario="random", **FAST)
    env.reset(seed=0)
    env.max_cycles = 0
    with pytest.raises(ValueError, match="max_cycles must be >= 1"):
        env.step({a: np.zeros(2) for a in env.agents})
    with pytest.raises(ValueError, match="max_cycles must be >= 1"):
        env.reset(seed=0)
    env.max_cycles = 5  # and a valid value works again
    env.reset(seed=0)
    for _ in range(5):
        *_, truncs, _ = env.step({a: np.zeros(2) for a in env.agents})
    assert all(truncs.values())


def test_pettingzoo_render():
    render_test(lambda render_mode=None: uav_coop_v0.env(render_mode=render_mode, max_cycles=3,
                                                         **FAST))


def test_rendering_envs_dropped_without_close_leave_no_figure_open():
    """Pickled copies and envs thrown away without close() (as fuzzers, vector wrappers and
    notebooks do) must not pile up figures in pyplot."""
    import gc

    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    for seed in range(25):
        env = uav_coop_v0.parallel_env(render_mode="rgb_array", **FAST)
        env.reset(seed=seed)
        assert env.render().shape[2] == 3
        pickle.loads(pickle.dumps(env)).render()
        del env
    gc.collect()
    assert set(plt.get_fignums()) == before


def test_gymnasium_and_sb3_checkers():
    env = gymnasium.make("UAVCoop-v0", **FAST)
    gym_check_env(env.unwrapped)
    sb3_check_env(gymnasium.make("UAVCoop-v0", **FAST))
    obs, _ = env.reset(seed=3)
    assert env.observation_space.contains(obs)


def test_centralized_episode_flags_and_metrics():
    env = gymnasium.make("UAVCoop-v0", max_cycles=8, **FAST)
    env.reset(seed=0)
    for _ in range(8):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    assert truncated and not terminated
    assert set(info["episode_metrics"]) >= {"arrival_time_spread_s", "success"}


def _rollout_digest(seed: int, steps: int = 300) -> str:
    env = uav_coop_v0.parallel_env(scenario="random", turbulence="light", gust_rate_per_min=2,
                                   **FAST)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(1234)
    h = hashlib.sha256()
    for _ in range(steps):
        if not env.agents:
            break
        acts = {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}
        obs, rew, term, trunc, _ = env.step(acts)
        for a in sorted(obs):
            h.update(obs[a].tobytes())
            h.update(np.float64(rew[a]).tobytes())
    return h.hexdigest()


def test_determinism_300_steps_in_process_and_subprocess():
    here = _rollout_digest(7)
    assert here == _rollout_digest(7)
    assert here != _rollout_digest(8)
    code = textwrap.dedent("""
        from tests.test_env_api import _rollout_digest
        print(_rollout_digest(7))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env={"PYTHONHASHSEED": "123", **__import__("os").environ})
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == here


@pytest.mark.parametrize("dumps", [pickle.dumps, cloudpickle.dumps])
def test_pickle_round_trip_mid_episode(dumps):
    env = uav_coop_v0.parallel_env(scenario="random", turbulence="moderate", **FAST)
    env.reset(seed=5)
    acts = {a: np.array([0.3, -0.2], np.float32) for a in env.agents}
    for _ in range(10):
        env.step(acts)
    clone = pickle.loads(dumps(env))
    for _ in range(20):
        a = env.step(acts)
        b = clone.step(acts)
        for part_a, part_b in zip(a[:2], b[:2], strict=True):
            for agent in part_a:
                np.testing.assert_array_equal(part_a[agent], part_b[agent])


def test_observations_inside_bounds_over_200_random_episodes():
    env = uav_coop_v0.parallel_env(scenario="random", max_cycles=40, **FAST)
    space = env.observation_space("uav_0")
    rng = np.random.default_rng(0)
    for episode in range(200):
        obs, _ = env.reset(seed=episode)
        while env.agents:
            for o in obs.values():
                assert o.dtype == np.float32 and space.contains(o), episode
            # Extreme actions half the time: spin, dive off the path, fly at the limits.
            acts = {a: (rng.choice([-1.0, 1.0], 2) if episode % 2 else rng.uniform(-1, 1, 2))
                    .astype(np.float32) for a in env.agents}
            obs, *_ = env.step(acts)
    assert np.isfinite(env.state()).all()
    assert env.state_space.contains(env.state())


# ----- bad input -------------------------------------------------------------------------------
@pytest.fixture
def env():
    e = uav_coop_v0.parallel_env(**FAST)
    e.reset(seed=0)
    return e


def _acts(env, **override):
    acts = {a: np.zeros(2, np.float32) for a in env.agents}
    acts.update(override)
    return acts


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.array([0.0, np.inf])])
def test_non_finite_action_names_the_agent(env, bad):
    with pytest.raises(ValueError, match="uav_2.*finite"):
        env.step(_acts(env, uav_2=bad))


def test_wrong_shape_unknown_and_missing_agents(env):
    with pytest.raises(ValueError, match="uav_1.*shape"):
        env.step(_acts(env, uav_1=np.zeros(3)))
    with pytest.raises(ValueError, match="unknown agent 'uav_9'"):
        env.step(_acts(env, uav_9=np.zeros(2)))
    acts = _acts(env)
    del acts["uav_3"]
    with pytest.raises(ValueError, match="missing actions.*uav_3"):
        env.step(acts)


@pytest.mark.parametrize("bad", ["x", "1", ["0.5", "0"], [None, 0.0], {"n": 0.0},
                                 np.array([True, False])])
def test_non_numeric_action_names_the_agent_and_changes_nothing(env, bad):
    """Strings (even "1", which numpy would turn into 1.0), None, dicts, booleans: a
    TypeError naming the agent, and the env is where it was."""
    before = env.state().copy()
    with pytest.raises(TypeError, match="action of uav_1 must be numbers"):
        env.step(_acts(env, uav_1=bad))
    assert np.array_equal(env.state(), before) and env.core.steps[0] == 0


def test_non_numeric_actions_on_the_other_faces():
    from uav_coop_env.envs.centralized import UAVCoopCentralEnv
    from uav_coop_env.envs.vector import CoopVecEnv

    central = UAVCoopCentralEnv(**FAST)
    central.reset(seed=0)
    with pytest.raises(TypeError, match="action must be numbers"):
        central.step(["x"] * 8)
    vec = CoopVecEnv(n_teams=1, seed=0, plan_pool=0, **FAST)
    vec.reset()
    with pytest.raises(TypeError, match="actions must be numbers"):
        vec.step_async(np.array([["a", "b"]] * vec.num_envs))


def test_out_of_range_actions_are_clipped(env):
    a = env.step(_acts(env, uav_0=np.array([5.0, -5.0], np.float32)))
    cmd = env.core.last_command[0, 0]
    assert cmd[0] == pytest.approx(1.0) and cmd[1] == pytest.approx(80.0)
    assert np.isfinite(a[1]["uav_0"])


def test_action_for_an_agent_that_has_left_is_ignored():
    env = uav_coop_v0.parallel_env(max_cycles=3, **FAST)
    env.reset(seed=0)
    for _ in range(3):
        env.step(_acts(env))
    assert env.agents == []
    # After the end: step({}) (SuperSuit's black_death) and stale actions give empty dicts.
    assert env.step({}) == ({}, {}, {}, {}, {})
    assert env.step({"uav_0": np.zeros(2)}) == ({}, {}, {}, {}, {})


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"plant": "glider"}, "plant must be one of"),
    ({"n_uavs": 5}, "n_uavs must be 4 for scenario 'paper'"),
    ({"scenario": "random", "n_uavs": 0}, r"n_uavs must be in \[1, 64\]"),
    ({"max_cycles": 0}, r"max_cycles must be in \[1, 100000\]"),
    ({"dt": 0.0}, r"dt must be in"),
    ({"action_mode": "delta"}, "action_mode"),
    ({"turbulence": "gale"}, "turbulence"),
    ({"render_mode": "ansi"}, "render_mode"),
    ({"reward_weights": {"progres": 1.0}}, "unknown reward weight"),
    ({"max_cyles": 10}, r"unknown keyword\(s\) \['max_cyles'\]"),
    ({"planner": {"deconflict_departure_search": "random"}},
     r"deconflict_departure_search must be one of \('greedy', 'exhaustive', 'joint'\)"),
    ({"planner": {"deconflict_clear_m": -1.0}}, r"deconflict_clear_m must be in \[0.0, 100.0\]"),
    ({"planner": {"deconflict_objective": "max"}},
     r"deconflict_objective must be one of \('sum', 'worst-first', 'sum-then-worst-first'\)"),
])
def test_invalid_config_raises(kwargs, match):
    with pytest.raises(ValueError, match=match):
        uav_coop_v0.parallel_env(**kwargs)


def test_seed_types(env):
    env.reset(seed=np.int64(3))
    with pytest.raises(TypeError, match="seed"):
        env.reset(seed=1.5)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=-1)


def test_reset_tolerates_unknown_options_and_max_cycles_attribute():
    env = uav_coop_v0.parallel_env(**FAST)
    env.max_cycles = 2  # parallel_api_test sets this attribute
    env.reset(seed=0, options={"options": 1})
    env.step(_acts(env))
    _, _, _, trunc, infos = env.step(_acts(env))
    assert all(trunc.values()) and env.agents == []
    assert env.unwrapped.episode_metrics is not None


def test_episode_metrics_exist_from_the_end_until_the_next_reset():
    """They are computed on first reading, from the record of the episode that ended."""
    env = uav_coop_v0.parallel_env(**FAST, max_cycles=3)
    env.reset(seed=4)
    assert env.unwrapped.episode_metrics is None
    for _ in range(3):
        assert env.unwrapped.episode_metrics is None
        env.step(_acts(env))
    assert env.agents == []
    expected = env.unwrapped.core.metrics(0)
    got = env.unwrapped.episode_metrics
    assert got.keys() == expected.keys()
    assert all(got[k] == expected[k] or (got[k] != got[k] and expected[k] != expected[k])
               for k in got)  # NaN (undefined) in both, or equal
    assert env.unwrapped.episode_metrics is got  # computed once
    env.reset(seed=5)
    assert env.unwrapped.episode_metrics is None
