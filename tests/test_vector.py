"""CoopVecEnv: agreement with the ParallelEnv, ended-agent padding, team auto-reset, checks."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import VecCheckNan  # noqa: E402

from uav_coop_env import uav_coop_v0  # noqa: E402
from uav_coop_env.envs.vector import CoopVecEnv  # noqa: E402
from uav_coop_env.sim.scenarios import Scenario  # noqa: E402


def near_scenario() -> Scenario:
    """Four UAVs 5-6 km out: plans of 13.4 km (~270 steps), arrivals at different steps,
    so the team outlives its first arrivals."""
    bearings = np.deg2rad([-30.0, -10.0, 10.0, 35.0])
    radius = np.array([5000.0, 5600.0, 5200.0, 6000.0])
    starts = np.column_stack([radius * np.cos(bearings), radius * np.sin(bearings),
                              bearings + np.pi + np.array([0.2, -0.1, 0.3, 0.0])])
    return Scenario(starts=starts, wind_speed_mps=4.0, wind_direction_deg=30.0)


def run_both(kwargs: dict, teams: int, seed: int, steps: int, scale: float):
    """Step a CoopVecEnv and ``teams`` ParallelEnvs (seeds seed + b) with the same random
    actions; yields each step's (vec results, per-team parallel results)."""
    vec = CoopVecEnv(n_teams=teams, seed=seed, **kwargs)
    envs = [uav_coop_v0.parallel_env(**kwargs) for _ in range(teams)]
    obs = vec.reset()
    first = [e.reset(seed=seed + b)[0] for b, e in enumerate(envs)]
    n = vec.n_agents
    for b, e in enumerate(envs):
        np.testing.assert_array_equal(obs[b * n:(b + 1) * n],
                                      np.stack([first[b][a] for a in e.possible_agents]))
    rng = np.random.default_rng(123)
    for _ in range(steps):
        actions = (scale * rng.uniform(-1, 1, (vec.num_envs, 2))).astype(np.float32)
        out = vec.step(actions)
        par = []
        for b, e in enumerate(envs):
            acts = {a: actions[b * n + i] for i, a in enumerate(e.possible_agents)
                    if a in e.agents}
            res = e.step(acts)
            ended = not e.agents
            par.append((res, ended, e.reset()[0] if ended else None))
        yield vec, out, envs, par


@pytest.mark.parametrize("mode", ["residual", "absolute"])
def test_vecenv_matches_parallel_env_through_auto_reset(mode):
    kwargs = {"scenario": near_scenario(), "plant": "point_mass", "action_mode": mode,
              "max_cycles": 300 if mode == "residual" else 60}
    resets = arrivals = padding = 0
    steps = 620 if mode == "residual" else 130
    for vec, (obs, rew, done, infos), envs, par in run_both(kwargs, 2, 7, steps, 0.2):
        n = vec.n_agents
        for b, ((p_obs, p_rew, p_term, p_trunc, _), ended, new_obs) in enumerate(par):
            for i, a in enumerate(envs[b].possible_agents):
                k = b * n + i
                if a in p_rew:  # the agent flew this step
                    assert rew[k] == pytest.approx(p_rew[a], rel=1e-6, abs=1e-6)
                    assert bool(done[k]) == (p_term[a] or p_trunc[a])
                    if done[k]:
                        np.testing.assert_array_equal(infos[k]["terminal_observation"], p_obs[a])
                        assert infos[k].get("TimeLimit.truncated", False) == p_trunc[a]
                        arrivals += p_term[a]
                    else:
                        np.testing.assert_array_equal(obs[k], p_obs[a])
                else:  # it had ended before: a flagged padding step
                    padding += 1
                    assert done[k] and rew[k] == 0.0 and infos[k]["padding"]
                    np.testing.assert_array_equal(infos[k]["terminal_observation"], 0.0)
                if not ended and a not in envs[b].agents:
                    np.testing.assert_array_equal(obs[k], 0.0)  # waiting for the team
            if ended:  # auto-reset: the next episode equals env.reset() without a seed
                resets += 1
                np.testing.assert_array_equal(
                    obs[b * n:(b + 1) * n], np.stack([new_obs[a] for a in envs[b].agents]))
                assert "team_metrics" in infos[b * n] and "is_success" in infos[b * n]
    assert resets >= 4  # every team ended twice
    if mode == "residual":  # the near-zero residual flies the plan: arrivals one by one
        assert arrivals >= 4 and padding >= 1


def test_team_metrics_equal_the_parallel_env_episode_metrics():
    kwargs = {"scenario": near_scenario(), "plant": "point_mass", "action_mode": "residual",
              "max_cycles": 300, "info_level": "full"}
    seen = 0
    for _vec, (_, _, _, infos), _envs, par in run_both(kwargs, 1, 3, 300, 0.0):
        (_, _, _, _, p_infos), ended, _ = par[0]
        if ended:
            want = next(iter(p_infos.values()))["episode_metrics"]
            got = infos[0]["team_metrics"]
            for key, value in got.items():
                assert value == pytest.approx(want[key], rel=1e-9, abs=1e-9), key
            seen += 1
            break
    assert seen == 1


def test_vecenv_outputs_have_sb3_types_and_stay_in_bounds():
    vec = VecCheckNan(CoopVecEnv(n_teams=3, seed=0, plan_pool=4, scenario="random",
                                 plant="point_mass", max_cycles=60), raise_exception=True)
    space = vec.observation_space
    obs = vec.reset()
    assert obs.shape == (12, space.shape[0]) and obs.dtype == np.float32
    rng = np.random.default_rng(0)
    for _ in range(130):
        obs, rew, done, infos = vec.step(rng.uniform(-1, 1, (12, 2)).astype(np.float32))
        assert obs.dtype == np.float32 and rew.dtype == np.float32 and done.dtype == np.bool_
        assert rew.shape == done.shape == (12,) and len(infos) == 12
        assert all(space.contains(o) for o in obs)


def test_done_sub_envs_get_infos_of_their_own_and_flying_ones_a_read_only_empty_one():
    """SB3's wrappers write into the infos of sub-envs that are done (VecNormalize,
    VecMonitor, VecFrameStack): each of those is a dict of its own, a write reaches that one
    only and never the next step's. The others share one empty info that refuses any change
    loudly, so nothing written there can leak into another sub-env's."""
    import copy
    import pickle

    from uav_coop_env.envs.vector import FLYING_INFO

    vec = CoopVecEnv(n_teams=2, seed=5, scenario=near_scenario(), plant="point_mass",
                     action_mode="residual", max_cycles=300)
    vec.reset()
    actions = np.zeros((8, 2), dtype=np.float32)
    done_infos = []
    for _ in range(320):
        _, _, done, infos = vec.step(actions)
        for k, info in enumerate(infos):
            assert (info is FLYING_INFO) == (not done[k])
        mine = [info for k, info in enumerate(infos) if done[k]]
        assert len({id(info) for info in mine}) == len(mine)
        for info in mine:
            info["written"] = True
        done_infos.extend(mine)
    assert len(done_infos) >= 8 and "written" not in FLYING_INFO
    assert len({id(info) for info in done_infos}) == len(done_infos)  # never one reused
    for change in (lambda d: d.__setitem__("x", 1), lambda d: d.update(x=1),
                   lambda d: d.setdefault("x", 1), lambda d: d.pop("x", None),
                   lambda d: d.popitem(), lambda d: d.clear(), lambda d: d.__delitem__("x"),
                   lambda d: d.__ior__({"x": 1})):
        with pytest.raises(TypeError, match="read-only empty dict.*dict\\(info\\)"):
            change(FLYING_INFO)
    assert FLYING_INFO == {} and isinstance(FLYING_INFO, dict)
    own = FLYING_INFO.copy()
    own["x"] = 1
    assert type(own) is dict and FLYING_INFO == {}
    assert pickle.loads(pickle.dumps(FLYING_INFO)) is FLYING_INFO
    assert copy.deepcopy([FLYING_INFO])[0] is FLYING_INFO


def test_sb3_wrappers_run_over_the_vecenv_through_ends_and_resets():
    """VecMonitor and VecNormalize write into the done sub-envs' infos; over episodes that
    end and auto-reset they run, and VecMonitor's episode lengths are the steps flown."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    vec = VecNormalize(VecMonitor(CoopVecEnv(n_teams=2, seed=5, scenario=near_scenario(),
                                             plant="point_mass", action_mode="residual",
                                             max_cycles=300)))
    vec.reset()
    lengths = np.zeros(vec.num_envs, dtype=int)
    episodes = 0
    for _ in range(320):
        _, _, done, infos = vec.step(np.zeros((vec.num_envs, 2), dtype=np.float32))
        lengths += 1
        for k in np.flatnonzero(done):
            assert infos[k]["episode"]["l"] == lengths[k]
            assert infos[k]["terminal_observation"].shape == vec.observation_space.shape
            lengths[k] = 0
            episodes += not infos[k].get("padding", False)
    assert episodes >= 8


def test_pool_episodes_draw_fresh_wind_and_bias():
    vec = CoopVecEnv(n_teams=6, seed=1, plan_pool=2, scenario="random", plant="point_mass")
    vec.reset()
    core = vec.core
    assert set(core.table.rows.tolist()) <= {0, 1}
    winds = {s.wind_speed_mps for s in core.scenarios}
    assert len(winds) == 6 and len({tuple(b) for b in core.bias}) == 6


def test_same_seed_same_experience():
    def roll(seed):
        vec = CoopVecEnv(n_teams=2, seed=seed, plan_pool=3, scenario="random",
                         plant="point_mass", max_cycles=40)
        obs = [vec.reset()]
        rng = np.random.default_rng(0)
        for _ in range(90):
            obs.append(vec.step(rng.uniform(-1, 1, (8, 2)).astype(np.float32))[0])
        return np.array(obs)

    np.testing.assert_array_equal(roll(5), roll(5))
    assert not np.array_equal(roll(5), roll(6))


def test_bad_actions_and_arguments_raise_clear_errors():
    vec = CoopVecEnv(n_teams=2, seed=0, scenario="random", plant="point_mass")
    vec.reset()
    bad = np.zeros((8, 2), dtype=np.float32)
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match=r"sub-env 5 \(team 1, uav_1\)"):
        vec.step(bad)
    with pytest.raises(ValueError, match=r"shape \(8, 2\)"):
        vec.step(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="n_teams"):
        CoopVecEnv(n_teams=0)
    with pytest.raises(ValueError, match="plan_pool"):
        CoopVecEnv(n_teams=1, plan_pool=-1)
    with pytest.raises(ValueError, match="unknown keyword"):
        CoopVecEnv(n_teams=1, wind=3)


def test_same_seed_same_experience_across_processes():
    """A known trap (docs/design.md): draws that depend on set/dict order differ across
    processes while passing in-process tests; two interpreters with different hash seeds must
    agree bit for bit."""
    import os
    import subprocess
    import sys

    script = (
        "import hashlib, numpy as np\n"
        "from uav_coop_env.envs.vector import CoopVecEnv\n"
        "v = CoopVecEnv(n_teams=2, seed=9, plan_pool=3, scenario='random', plant='point_mass',"
        " max_cycles=30)\n"
        "h = hashlib.sha256(v.reset().tobytes())\n"
        "rng = np.random.default_rng(1)\n"
        "for _ in range(70):\n"
        "    o, r, d, _ = v.step(rng.uniform(-1, 1, (8, 2)).astype(np.float32))\n"
        "    h.update(o.tobytes()); h.update(r.tobytes())\n"
        "print(h.hexdigest())\n")
    digests = {subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              check=True, env={**os.environ, "PYTHONHASHSEED": seed}
                              ).stdout.strip() for seed in ("1", "2")}
    assert len(digests) == 1 and len(next(iter(digests))) == 64


def test_episode_infos_and_padding_fraction_tally_the_steps():
    """An agent's ``infos[k]["episode"]`` (what SB3's Monitor reads) is the sum of the
    rewards it was given and the count of the steps it flew; ``padding_fraction`` is the
    share of padding steps handed out."""
    vec = CoopVecEnv(n_teams=2, seed=5, scenario=near_scenario(), plant="point_mass",
                     action_mode="residual", max_cycles=300)
    vec.reset()
    totals, lengths = np.zeros(vec.num_envs), np.zeros(vec.num_envs, dtype=int)
    padding = steps = finished = 0
    for _ in range(320):
        _, rew, done, infos = vec.step(np.zeros((vec.num_envs, 2), dtype=np.float32))
        steps += vec.num_envs
        for k, info in enumerate(infos):
            if info.get("padding"):
                padding += 1
                assert rew[k] == 0.0
                continue
            totals[k] += rew[k]
            lengths[k] += 1
            if done[k]:
                assert info["episode"]["l"] == lengths[k]
                assert info["episode"]["r"] == pytest.approx(totals[k], rel=1e-5, abs=1e-4)
                totals[k], lengths[k] = 0.0, 0
                finished += 1
    assert finished >= 8 and padding >= 1
    assert vec.padding_fraction == padding / steps
