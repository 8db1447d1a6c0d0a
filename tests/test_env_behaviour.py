"""What the environment does: scenarios, events, rewards, metrics, rendering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env import uav_coop_v0
from uav_coop_env.sim.metrics import closest_approach
from uav_coop_env.sim.rewards import TERMS
from uav_coop_env.sim.scenarios import (
    PAPER_START_HEADINGS_DEG,
    PAPER_START_POSITIONS_M,
    Scenario,
)

FAST = {"plant": "point_mass"}


def _zero(env):
    return {a: np.zeros(2, np.float32) for a in env.agents}


def _run(env, policy=_zero, seed=0):
    """Play one episode; return the infos of its final step."""
    obs, infos = env.reset(seed=seed)
    while env.agents:
        obs, rew, term, trunc, infos = env.step(policy(env))
    return infos


# ----- scenarios ---------------------------------------------------------------------------------
def test_paper_scenario_is_table_2():
    env = uav_coop_v0.parallel_env(**FAST)
    env.reset(seed=0)
    scen = env.core.scenarios[0]
    np.testing.assert_allclose(scen.starts[:, :2], PAPER_START_POSITIONS_M)
    np.testing.assert_allclose(np.degrees(scen.starts[:, 2]), PAPER_START_HEADINGS_DEG)
    assert (scen.wind_speed_mps, scen.wind_direction_deg) == (5.7, 7.6)
    cfg = env.config
    assert cfg.dt == 0.5 and cfg.safety_distance_m == 500.0
    # The calibrated planner (docs/paper.md): flyable radii; Table 2's printed 1000-3000 m
    # are the "paper_table2" scenario's.
    assert (cfg.planner.min_turn_radius_m, cfg.planner.max_turn_radius_m) == (1200.0, 3200.0)
    literal = uav_coop_v0.parallel_env(scenario="paper_table2", **FAST).config.planner
    assert (literal.min_turn_radius_m, literal.max_turn_radius_m) == (1000.0, 3000.0)
    assert literal.allow_infeasible_turns and not cfg.planner.allow_infeasible_turns
    assert env.core.limits.max_overload == 1.0 and env.core.limits.nominal_speed_mps == 100.0
    # Reset draws only what Table 2 leaves open: the bias.
    bias0 = env.core.bias.copy()
    env.reset(seed=1)
    np.testing.assert_allclose(env.core.scenarios[0].starts, scen.starts)
    assert not np.allclose(env.core.bias, bias0)
    assert ((env.core.bias >= 0) & (env.core.bias <= 0.05)).all()


def test_random_scenario_follows_sec_4_1():
    env = uav_coop_v0.parallel_env(scenario="random", n_uavs=6, **FAST)
    for seed in range(30):
        env.reset(seed=seed)
        s = env.core.scenarios[0]
        r = np.hypot(s.starts[:, 0], s.starts[:, 1])
        bearing = np.degrees(np.arctan2(s.starts[:, 1], s.starts[:, 0]))
        assert ((r >= 20000) & (r <= 22000)).all()
        assert ((bearing >= -45) & (bearing <= 45)).all()
        assert 0 <= s.wind_speed_mps <= 5.0
        assert ((env.core.bias >= 0) & (env.core.bias <= 0.05)).all()


def test_each_reset_flies_its_own_wind_and_bias():
    """A second reset must not keep the first episode's constant wind and bias."""
    env = uav_coop_v0.parallel_env(scenario="random", **FAST)
    for seed in (1, 2, 3):
        env.reset(seed=seed)
        scen, used = env.core.scenarios[0], env.core._disturbance
        a = np.deg2rad(scen.wind_direction_deg)
        expected = scen.wind_speed_mps * np.array([np.cos(a), np.sin(a)])
        np.testing.assert_allclose(used.wind_mps[0, :, :2], np.tile(expected, (4, 1)))
        np.testing.assert_array_equal(used.overload_bias, env.core.bias)


def test_plan_and_reference_paths_are_exposed():
    env = uav_coop_v0.parallel_env(**FAST)
    env.reset(seed=0)
    paths = env.unwrapped.reference_paths
    assert len(paths) == 4 and env.unwrapped.plan.length_spread_m < 1e-3
    for path, uav in zip(paths, env.unwrapped.plan.uavs, strict=True):
        end = path.end
        assert math.hypot(end[0] - uav.slot[0], end[1] - uav.slot[1]) < 1e-6


# ----- events ------------------------------------------------------------------------------------
def test_residual_zero_action_flies_the_plan_and_arrives():
    env = uav_coop_v0.parallel_env(action_mode="residual", **FAST)
    infos = _run(env)
    m = env.unwrapped.episode_metrics
    assert m["all_arrived"] and m["terminal_miss_distance_m"] < env.config.capture_radius_m
    traj = env.unwrapped.trajectory
    for i in range(4):
        # The arrival lies where the step's closest approach is, inside the step.
        t = traj.arrival_time_s[i]
        k = int(np.searchsorted(traj.time_s, t, side="right")) - 1
        tau, dist = closest_approach(traj.positions_m[k, i], traj.positions_m[k + 1, i],
                                     traj.slots[i, :2])
        assert t == pytest.approx(traj.time_s[k] + tau * env.config.dt, abs=1e-9)
        assert dist <= env.config.capture_radius_m
        pose = traj.arrival_pose[i]
        assert math.hypot(pose[0] - traj.slots[i, 0], pose[1] - traj.slots[i, 1]) == \
            pytest.approx(dist, abs=1e-6)
    # The final step's infos (the agents still present then) carry the episode metrics.
    assert infos and all(infos[a]["arrived"] for a in infos)
    assert m["mean_path_length_m"] == pytest.approx(env.unwrapped.plan.lengths_m.mean(), rel=0.05)


def test_agents_leave_when_they_arrive():
    env = uav_coop_v0.parallel_env(action_mode="residual", **FAST)
    env.reset(seed=0)
    seen_counts = set()
    while env.agents:
        before = list(env.agents)
        _, _, term, trunc, infos = env.step(_zero(env))
        for a in before:
            if term[a]:
                assert a not in env.agents and infos[a]["arrived"]
                assert infos[a]["arrival_time_s"] == env.unwrapped.team.arrival_times_s[
                    env.unwrapped.agent_index(a)]
        seen_counts.add(len(env.agents))
    assert len(seen_counts) > 1  # they arrive at different steps, one by one


def test_head_on_collision_terminates_both():
    scen = Scenario(starts=np.array([[-1000.0, 0.0, 0.0], [1000.0, 0.0, math.pi]]),
                    target=(0.0, 30000.0))
    env = uav_coop_v0.parallel_env(scenario=scen, n_uavs=2, **FAST)
    env.reset(seed=0)
    straight = {a: np.array([0.0, 0.0], np.float32) for a in env.agents}  # n = 0 at V0
    for _ in range(30):
        _, _, term, _, infos = env.step(straight)
        if any(term.values()):
            break
    assert all(term.values()) and env.agents == []
    assert all(infos[a]["collided"] for a in infos)
    assert all(infos[a]["reward_collision"] < 0 for a in infos)
    m = env.unwrapped.episode_metrics
    assert m["min_separation_m"] < 50.0 and not m["success"]
    (t, i, j, d), = env.unwrapped.trajectory.collisions
    assert (i, j) == (0, 1) and t == pytest.approx(10.0, abs=0.6) and d < 50.0


def test_truncation_and_final_infos():
    env = uav_coop_v0.parallel_env(max_cycles=5, **FAST)
    env.reset(seed=0)
    for _ in range(5):
        _, _, term, trunc, infos = env.step(_zero(env))
    assert all(trunc.values()) and not any(term.values())
    for info in infos.values():
        assert info["reward_miss"] < 0 and not info["arrived"]
    assert env.unwrapped.episode_metrics["all_arrived"] is False


def test_reward_is_the_sum_of_its_terms():
    env = uav_coop_v0.parallel_env(action_mode="residual", **FAST)
    env.reset(seed=0)
    for _ in range(5):
        _, rew, _, _, infos = env.step(_zero(env))
        for a, r in rew.items():
            terms = {t: infos[a][f"reward_{t}"] for t in TERMS}
            assert set(terms) == set(TERMS)
            assert r == pytest.approx(sum(terms.values()))
            weight = env.unwrapped.config.reward_weights.progress
            assert terms["progress"] == pytest.approx(weight, rel=0.15)  # on path at V0


def test_observation_layout_reads_features_by_name():
    env = uav_coop_v0.parallel_env(action_mode="residual", **FAST)
    obs, _ = env.reset(seed=0)
    layout = env.unwrapped.observation_layout
    assert layout.size == env.observation_space("uav_0").shape[0]
    o = obs["uav_0"]
    assert o[layout.slice("speed")][0] == pytest.approx(0.0, abs=1e-6)  # trimmed at V0
    assert o[layout.slice("progress")][0] == pytest.approx(0.0, abs=1e-3)
    assert o[layout.slice("neighbour_0_present")][0] == 1.0
    with pytest.raises(KeyError, match="no observation feature"):
        layout.slice("altitude")


def test_small_teams_pad_neighbours():
    scen = Scenario(starts=np.array([[-20000.0, 0.0, 0.0], [20000.0, 1000.0, math.pi]]))
    env = uav_coop_v0.parallel_env(scenario=scen, n_uavs=2, n_neighbors=3, **FAST)
    obs, _ = env.reset(seed=0)
    layout = env.unwrapped.observation_layout
    o = obs["uav_0"]
    assert o[layout.slice("neighbour_0_present")][0] == 1.0
    assert o[layout.slice("neighbour_1_present")][0] == 0.0
    assert (o[layout.slice("neighbour_2_pos")] == 0).all()


# ----- rendering --------------------------------------------------------------------------------
def test_rgb_array_frame_and_idempotent_close():
    env = uav_coop_v0.parallel_env(render_mode="rgb_array", **FAST)
    env.reset(seed=0)
    for _ in range(3):
        env.step(_zero(env))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 5  # something was drawn
    env.close()
    env.close()
    assert uav_coop_v0.parallel_env(**FAST).render() is None  # no render_mode: nothing


# ----- reward design (what a learner could exploit) ---------------------------------------------
def test_residual_zero_action_flies_exactly_like_dubins_policy():
    """The residual nominal is the baselines' follower at V0: zero residual = DubinsPolicy."""
    from baselines.guidance import DubinsPolicy

    tracks = []
    for mode in ("residual", "absolute"):
        env = uav_coop_v0.parallel_env(scenario="random", action_mode=mode, **FAST)
        obs, _ = env.reset(seed=4)
        policy = DubinsPolicy()
        policy.reset(env, 4)
        for _ in range(300):
            obs, *_ = env.step(_zero(env) if mode == "residual" else policy.act(obs, env))
        tracks.append(env.unwrapped.trajectory.positions_m)
    # Absolute actions are float32, so the two differ by rounding only.
    np.testing.assert_allclose(tracks[0], tracks[1], atol=0.05)


def test_progress_pays_per_metre_flown_not_for_speed():
    rewards = {}
    for speed_action in (-1.0, 1.0):  # 0.8 V0 and 1.2 V0 along the plan
        env = uav_coop_v0.parallel_env(action_mode="residual", **FAST)
        env.reset(seed=0)
        for _ in range(40):
            _, rew, _, _, infos = env.step({a: np.array([0.0, speed_action], np.float32)
                                            for a in env.agents})
        rewards[speed_action] = infos["uav_0"]["reward_progress"]
    weight = env.unwrapped.config.reward_weights.progress
    assert rewards[-1.0] == pytest.approx(weight, abs=0.02)
    assert rewards[1.0] == pytest.approx(weight, abs=0.02)


def test_flying_past_the_slot_costs_the_miss_penalty_once():
    """A UAV that overshoots its slot is charged at once (not 10 minutes later at truncation,
    where discounting would hide it), and only once."""
    env = uav_coop_v0.parallel_env(action_mode="residual", capture_radius_m=1.0, max_cycles=800,
                                   **FAST)
    env.reset(seed=0)
    lengths = env.unwrapped.team.reference_table.lengths[0]
    charged, passed_at = [], None
    while env.agents:
        _, _, _, _, infos = env.step(_zero(env))
        s = env.unwrapped.team.path_progress.s
        if "uav_0" in infos:
            charged.append(infos["uav_0"]["reward_miss"])
            if passed_at is None and s[0] > lengths[0] + 1.0:
                passed_at = len(charged) - 1
    weight = env.unwrapped.config.reward_weights.miss
    assert passed_at is not None and charged[passed_at] == -weight
    assert charged.count(-weight) == 1  # not again at truncation


def test_worst_arrival_still_beats_a_miss():
    from uav_coop_env.sim.config import RewardWeights
    from uav_coop_env.sim.rewards import reward_terms

    one = np.ones((1, 1))
    kw = {"progress_m": 0 * one, "flown_m": one, "cross_track_m": 0 * one,
          "timing_s": 0 * one,
          "overload_change": 0 * one, "nearest_m": 1e4 * one, "safety_m": 500.0,
          "collided": one < 0}
    w = RewardWeights()
    worst = reward_terms(w, arrived=one > 0, arrival_offset_s=1e3 * one,
                         heading_error_deg=180 * one, missed=one < 0, **kw)
    miss = reward_terms(w, arrived=one < 0, arrival_offset_s=0 * one,
                        heading_error_deg=0 * one, missed=one > 0, **kw)
    assert sum(v.item() for v in worst.values()) == pytest.approx(-10.0)
    assert sum(v.item() for v in miss.values()) == pytest.approx(-20.0)


def test_residual_scale_sets_the_authority_of_the_residual():
    env = uav_coop_v0.parallel_env(action_mode="residual", residual_scale=(0.2, 0.5), **FAST)
    env.reset(seed=0)
    core = env.unwrapped.core
    nominal = core.nominal_command()
    core._last_nominal[:] = 0.0  # it remembers its last output; trim before the first
    _, cmd = core.commands_from_actions(np.full((1, 4, 2), 0.5))
    np.testing.assert_allclose(cmd[..., 0], np.clip(nominal[..., 0] + 0.5 * 0.2, -1, 1))
    np.testing.assert_allclose(cmd[..., 1], 100.0 + 0.5 * 0.5 * 20.0)
    with pytest.raises(ValueError, match="residual_scale"):
        uav_coop_v0.parallel_env(residual_scale=(0.0, 1.0))
