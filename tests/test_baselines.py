"""Scripted baselines and the evaluation harness (fast: point-mass plant)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import baselines.evaluate as ev
from baselines.evaluate import EvalConfig, evaluate, run_episode
from baselines.guidance import DubinsPolicy, GuidancePolicy
from baselines.policy import Policy
from uav_coop_env import uav_coop_v0


def _fly(policy, seed=0, scenario="paper"):
    env = uav_coop_v0.parallel_env(scenario=scenario, plant="point_mass")
    obs, _ = env.reset(seed=seed)
    policy.reset(env, seed)
    actions = []
    while env.agents:
        act = policy.act(obs, env)
        assert set(act) == set(env.agents)
        for a in act.values():
            assert a.shape == (2,) and np.all(np.abs(a) <= 1.0)
        actions.append({k: v.copy() for k, v in act.items()})
        obs, *_ = env.step(act)
    return env, actions


@pytest.mark.parametrize("cls", [DubinsPolicy, GuidancePolicy])
def test_policies_respect_the_limits_and_are_deterministic(cls):
    assert isinstance(cls(), Policy)
    env, first = _fly(cls(), seed=3, scenario="random")
    traj = env.unwrapped.trajectory
    cmd = traj.commands[traj.active]
    lim = env.unwrapped.limits
    assert np.abs(cmd[:, 0]).max() <= lim.max_overload + 1e-9
    v_min, v_max = lim.speed_range_mps
    assert cmd[:, 1].min() >= v_min - 1e-9 and cmd[:, 1].max() <= v_max + 1e-9
    # Smooth commands: the follower limits the change per step (Table 3's quantity).
    assert env.unwrapped.episode_metrics["max_command_overload_change"] <= 0.25 + 1e-6
    _, second = _fly(cls(), seed=3, scenario="random")
    assert len(first) == len(second)
    for a, b in zip(first, second, strict=True):
        for k in a:
            np.testing.assert_array_equal(a[k], b[k])


def test_dubins_flies_v0_and_guidance_synchronises():
    env_d, _ = _fly(DubinsPolicy())
    traj = env_d.unwrapped.trajectory
    assert np.all(traj.commands[traj.active][:, 1] == 100.0)  # constant V0, no timing feedback
    env_g, _ = _fly(GuidancePolicy())
    m_d, m_g = env_d.unwrapped.episode_metrics, env_g.unwrapped.episode_metrics
    assert m_g["all_arrived"] and m_g["arrival_time_spread_s"] < 1.0
    assert m_g["max_terminal_heading_error_deg"] < 2.0
    assert m_g["arrival_time_spread_s"] < m_d["arrival_time_spread_s"]


def test_harness_writes_resumes_and_summarises(tmp_path, monkeypatch):
    cfg = EvalConfig(policies=("dubins", "guidance"), scenario="random", trials=2, seed=5,
                     plant="point_mass", workers=1, out=str(tmp_path / "res"))
    summary = evaluate(cfg, progress=False, plots=False)
    rows = list(csv.DictReader((tmp_path / "res" / "episodes.csv").open()))
    assert [(r["policy"], r["trial"], r["seed"]) for r in rows] == [
        ("dubins", "0", "5"), ("dubins", "1", "6"), ("guidance", "0", "5"),
        ("guidance", "1", "6")]
    # Same trial, same conditions for every policy.
    for k in ("0", "1"):
        pair = [r for r in rows if r["trial"] == k]
        assert pair[0]["wind_speed_mps"] == pair[1]["wind_speed_mps"]
        assert pair[0]["bias_max"] == pair[1]["bias_max"]
    assert summary["guidance"]["trials"] == 2 and 0 <= summary["guidance"]["success_rate"] <= 1
    assert (tmp_path / "res" / "summary.md").read_text().startswith("Scenario `random`")
    assert not list((tmp_path / "res").glob(".*.tmp"))
    # Resume: nothing is flown again; a longer run flies only the new trials.
    calls = []
    real = ev._trial
    monkeypatch.setattr(ev, "_trial", lambda t: calls.append(t) or real(t))
    evaluate(cfg, progress=False, plots=False)
    assert calls == []
    evaluate(EvalConfig(**{**cfg.__dict__, "trials": 3}), progress=False, plots=False)
    assert sorted((c[0], c[1]) for c in calls) == [("dubins", 2), ("guidance", 2)]
    with pytest.raises(ValueError, match="different run"):
        evaluate(EvalConfig(**{**cfg.__dict__, "plant": "six_dof"}), progress=False, plots=False)


def test_harness_row_matches_a_direct_episode():
    row, env = run_episode("guidance", "paper", "point_mass", 0)
    assert row["arrival_time_spread_s"] == env.unwrapped.episode_metrics["arrival_time_spread_s"]
    assert row["wind_speed_mps"] == 5.7 and row["steps"] > 400


def test_plots_are_written(tmp_path):
    cfg = EvalConfig(policies=("guidance",), scenario="paper", trials=1, plant="point_mass",
                     workers=1, out=str(tmp_path))
    evaluate(cfg, progress=False, plots=True)
    for name in ("trajectories_paper.png", "distributions.png"):
        assert (tmp_path / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"policies": ("cpso",)}, "unknown policy"),
    ({"trials": 0}, "trials"), ({"scenario": "moon"}, "scenario"),
])
def test_eval_config_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        EvalConfig(**kwargs)


@pytest.mark.parametrize("name", ["pso", "dubins-cpso"])
def test_swarm_planners_respect_limits_and_replay(name):
    from baselines.evaluate import POLICIES

    def fly(seed):
        env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", max_cycles=30)
        obs, _ = env.reset(seed=seed)
        policy = POLICIES[name]()
        assert isinstance(policy, Policy)
        policy.reset(env, seed)
        acts = []
        while env.agents:
            a = policy.act(obs, env)
            acts.append(np.stack([a[k] for k in sorted(a)]))
            obs, *_ = env.step(a)
        return env, np.array(acts)

    env, first = fly(4)
    traj = env.unwrapped.trajectory
    cmd = traj.commands[traj.active]
    lim = env.unwrapped.limits
    assert np.abs(cmd[:, 0]).max() <= lim.max_overload + 1e-9
    v_min, v_max = lim.speed_range_mps
    assert cmd[:, 1].min() >= v_min - 1e-9 and cmd[:, 1].max() <= v_max + 1e-9
    if name == "dubins-cpso":  # its search window bounds the command change per step
        assert env.unwrapped.episode_metrics["max_command_overload_change"] <= 0.4 + 1e-6
    _, second = fly(4)
    np.testing.assert_array_equal(first, second)
    _, other = fly(5)
    assert not np.array_equal(first[:5], other[:5])
