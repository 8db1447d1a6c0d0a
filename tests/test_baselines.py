"""Scripted baselines and the evaluation harness (fast: point-mass plant)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import baselines.harness.monte_carlo as ev
from baselines.guidance import DubinsPolicy, FollowerGains, GuidanceConfig, GuidancePolicy
from baselines.harness.monte_carlo import EvalConfig, evaluate, run_episode
from baselines.policy import Policy
from tests.swarm_oracle import numpy_team_cost, random_team_problem
from uav_coop_env import uav_coop_v0
from uav_coop_env.common.atmosphere import GRAVITY_MPS2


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


def _assert_commands_within_limits(env):
    """Every executed command of the episode obeyed |n_z| <= n_max and the speed range."""
    traj = env.unwrapped.trajectory
    cmd = traj.commands[traj.active]
    lim = env.unwrapped.team.limits
    assert np.abs(cmd[:, 0]).max() <= lim.max_overload + 1e-9
    v_min, v_max = lim.speed_range_mps
    assert cmd[:, 1].min() >= v_min - 1e-9 and cmd[:, 1].max() <= v_max + 1e-9


@pytest.mark.parametrize("cls", [DubinsPolicy, GuidancePolicy])
def test_policies_respect_the_limits_and_are_deterministic(cls):
    assert isinstance(cls(), Policy)
    env, first = _fly(cls(), seed=3, scenario="random")
    _assert_commands_within_limits(env)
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


def _lateral_offsets_at_arrival(compensate: bool) -> tuple[np.ndarray, np.ndarray]:
    """Guidance on Table 2 (5.7 m/s wind, point mass): each UAV's signed offset from its slot
    across the slot heading at arrival, m, and the crosswind drift of the last 1.5 km
    flown on the slot heading, m."""
    gains = FollowerGains(terminal_wind_compensation=compensate)
    policy = GuidancePolicy(GuidanceConfig(follower=gains))
    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass", action_mode="absolute")
    obs, _ = env.reset(seed=0)
    policy.reset(env)
    while env.agents:
        obs, *_ = env.step(policy.act(obs, env))
    core = env.unwrapped.core
    slots, pose, wind = core.slots[0], core.arrival_pose[0], core.mean_wind[0]
    normal = np.stack([-np.sin(slots[:, 2]), np.cos(slots[:, 2])], axis=1)
    drift = (normal @ wind) * gains.terminal_distance_m / core.limits.nominal_speed_mps
    return np.sum((pose[:, :2] - slots[:, :2]) * normal, axis=1), drift


def test_terminal_wind_compensation_arrives_on_the_slot():
    """Flying the last stretch on the air heading drifts with the crosswind (w_perp * 15 s,
    47-71 m here); tracking the path in the air mass removes the drift."""
    offset_on, drift = _lateral_offsets_at_arrival(True)
    offset_off, _ = _lateral_offsets_at_arrival(False)
    assert np.abs(drift).min() > 40.0
    assert np.abs(offset_on).max() < 5.0
    assert np.abs(offset_off).max() > 0.6 * np.abs(drift).max()
    # uncorrected, the UAV drifts downwind: the offset has the drift's sign
    assert (np.sign(offset_off) == np.sign(drift)).all()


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


@pytest.mark.parametrize("name", ["pso", "dubins-cpso", "pso-fast", "dubins-cpso-fast"])
def test_swarm_planners_respect_limits_and_replay(name):
    from baselines.harness.monte_carlo import POLICIES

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
    _assert_commands_within_limits(env)
    if name.startswith("dubins-cpso"):  # its search window bounds the command change per step
        assert env.unwrapped.episode_metrics["max_command_overload_change"] <= 0.4 + 1e-6
    _, second = fly(4)
    np.testing.assert_array_equal(first, second)
    _, other = fly(5)
    assert not np.array_equal(first[:5], other[:5])


# n_max = 30 (no aircraft's, a check of the arithmetic): turns of up to 2 rad a step, where
# the kernel's series would be far off, so its exact rotation (above 0.3 rad a step) must be
# taken for those particles.
@pytest.mark.parametrize("n_max", [1.0, 30.0])
@pytest.mark.parametrize("mode", [0, 1])
def test_compiled_team_cost_matches_numpy(mode, n_max):
    from baselines.swarm._team_kernel import TeamProblem, team_cost

    x, args = random_team_problem(np.random.default_rng(mode), n_max)
    np.testing.assert_allclose(team_cost(x, mode, TeamProblem(*args)),
                               numpy_team_cost(x, mode, *args),
                               rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("window", [None, 0.4])
@pytest.mark.parametrize("offset", [False, True])
def test_swarm_bounds_match_numpy(window, offset):
    from baselines.swarm._team_kernel import swarm_bounds

    rng = np.random.default_rng(7)
    n, n_max, v_min, rate, dt = 5, 1.2, 80.0, 1.5, 0.5
    speed, last = rng.uniform(79, 121, n), rng.uniform(-1.5, 1.5, n)
    ff, cap = rng.uniform(-0.3, 0.3, n), rng.uniform(100, 120, n)
    low_n, high_n = np.full(n, -n_max), np.full(n, n_max)
    if window is not None:
        low_n, high_n = np.maximum(low_n, last - window), np.minimum(high_n, last + window)
    if offset:
        low_n, high_n = low_n - ff, high_n - ff
    want = (np.r_[low_n, np.maximum(-rate, (v_min - speed) / dt)],
            np.r_[high_n, np.minimum(rate, (cap - speed) / dt)])
    got = swarm_bounds(speed, last, np.nan if window is None else window,
                       ff if offset else np.zeros(n), cap, n_max, v_min, rate, dt)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_array_equal(a, b)


def _cpso_paper_metrics(plant):
    row, _ = run_episode("dubins-cpso", "paper", plant, 0)
    return row


def _assert_paper_cpso_bounds(row):
    """Table 3: Dubins-CPSO on the paper scenario (point-mass plant)."""
    assert row["all_arrived"]
    assert row["arrival_time_spread_s"] <= 2.0
    assert row["max_terminal_heading_error_deg"] <= 2.0
    assert row["max_command_overload_change"] <= 0.5
    assert row["min_separation_m"] >= 50.0


def test_dubins_cpso_meets_the_paper_bounds_point_mass():
    _assert_paper_cpso_bounds(_cpso_paper_metrics("point_mass"))


def test_fast_kernel_dubins_cpso_meets_the_paper_bounds_point_mass():
    """The fast kernel decides differently, but it is the same planner: Table 3's bounds."""
    row, _ = run_episode("dubins-cpso-fast", "paper", "point_mass", 0)
    _assert_paper_cpso_bounds(row)


@pytest.mark.slow
def test_dubins_cpso_meets_the_paper_bounds_six_dof():
    _assert_paper_cpso_bounds(_cpso_paper_metrics("six_dof"))


def test_dubins_cpso_experimental_options_fly_within_limits():
    """The documented, off-by-default options still produce valid commands."""
    from baselines.swarm.policies import DubinsCPSOPolicy, SwarmPlannerConfig

    cfg = SwarmPlannerConfig(curvature_feedforward=True, heading_weight_m_per_rad=300.0,
                             schedule="position", terminal_heading_distance_m=0.0)
    env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", max_cycles=30)
    obs, _ = env.reset(seed=2)
    policy = DubinsCPSOPolicy(cfg)
    policy.reset(env, 2)
    while env.agents:
        obs, *_ = env.step(policy.act(obs, env))
    _assert_commands_within_limits(env)
    assert env.unwrapped.episode_metrics["max_command_overload_change"] <= 0.4 + 1e-6


# ----- honest metrics: limits from the first step, the paper's PSO, envelope counts --------------
@pytest.mark.parametrize("name", ["dubins", "guidance", "dubins-cpso"])
def test_rate_limits_apply_from_the_first_step(name):
    """The UAVs start trimmed (n = 0): the first command is limited like any other, and the
    metric counts it (a 1.2 km opening arc needs n = 0.85, more than either limit)."""
    from baselines.harness.monte_carlo import make_policy

    policy = make_policy(name)
    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass", max_cycles=6)
    obs, _ = env.reset(seed=0)
    policy.reset(env, 0)
    while env.agents:
        obs, *_ = env.step(policy.act(obs, env))
    first = env.unwrapped.trajectory.commands[0, :, 0]
    limit = policy.overload_change_limit
    assert np.abs(first).max() <= limit + 1e-6
    assert env.unwrapped.episode_metrics["max_command_overload_change"] <= limit + 1e-6


def test_residual_nominal_ramps_from_trim():
    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass", action_mode="residual")
    env.reset(seed=0)
    nominal = env.unwrapped.core.nominal_command()[0, :, 0]
    assert np.abs(nominal).max() <= 0.25 + 1e-9


def test_pso_is_traditional_pso():
    """The paper's "PSO" row: no chaos, no crossover or mutation, no search window."""
    from baselines.swarm.policies import PSOPolicy

    swarm = PSOPolicy().config.swarm
    assert (swarm.chaos_factor, swarm.crossover_probability, swarm.mutation_probability) == (
        0.0, 0.0, 0.0)
    assert (swarm.particles, swarm.generations) == (100, 10)  # Table 2's budget, as CPSO
    assert getattr(PSOPolicy(), "overload_change_limit", None) is None


def test_envelope_counts_a_missing_uav_as_a_failure():
    nan = float("nan")
    base = {"policy": "p", "trial": 0, "mean_path_length_m": 1.0, "terminal_miss_distance_m": 1.0,
            "rate_limit": nan, "rate_limit_binding_fraction": nan, "saturated_fraction": 0.0,
            "decision_ms": 1.0, "max_command_overload_change": 0.3, "min_separation_m": 400.0}
    rows = [{**base, "trial": 0, "all_arrived": True, "success": True,
             "arrival_time_spread_s": 1.0, "max_terminal_heading_error_deg": 1.0},
            {**base, "trial": 1, "all_arrived": False, "success": False,
             "arrival_time_spread_s": nan, "max_terminal_heading_error_deg": nan}]
    s = ev.summarise(rows, ["p"])["p"]
    assert s["all_arrived"] == 1 and s["successes"] == 1
    assert s["envelope"] == {"all arrived": 1, "spread < 5 s": 1, "heading < 1.5°": 1,
                             "Δn ≤ 0.5": 2, "no collision": 2, "all five": 1}
    # Spread statistics are over the all-arrived trial only.
    assert s["arrival_time_spread_s"]["n"] == 1 and s["arrival_time_spread_s"]["max"] == 1.0


def _fly_faults(seed: int, replan: bool, cpso: bool = False, team: bool = True):
    from baselines.replan import ReplanConfig
    from baselines.swarm.policies import DubinsCPSOPolicy, SwarmPlannerConfig

    config = ReplanConfig(enabled=replan, team=team)
    policy = (DubinsCPSOPolicy(SwarmPlannerConfig(replan=config)) if cpso
              else GuidancePolicy(GuidanceConfig(replan=config)))
    env = uav_coop_v0.parallel_env(task="faults-v0", plant="point_mass", action_mode="absolute")
    obs, _ = env.reset(seed=seed)
    policy.reset(env, seed)
    while env.agents:
        obs, *_ = env.step(policy.act(obs, env))
    return env, policy


def test_guidance_replans_a_uav_that_lost_turn_authority():
    """``faults``, seed 5,500,018 (not an evaluation seed): UAV 2 loses authority (0.6 n_max)
    with tighter arcs ahead than it can hold. On the static plan it misses its slot by
    1.7 km; re-planned at a radius it can fly, every UAV arrives, together. The new arcs need
    at most ``load_fraction`` of the authority at the design speed."""
    env_static, _ = _fly_faults(5_500_018, replan=False)
    env, policy = _fly_faults(5_500_018, replan=True)
    assert not env_static.unwrapped.episode_metrics["all_arrived"]
    assert env_static.unwrapped.episode_metrics["terminal_miss_distance_m"] > 1000.0
    m = env.unwrapped.episode_metrics
    assert policy.replanner.replanned == (2,)
    assert m["success"] and m["arrival_time_spread_s"] < 1.0
    table, _ = policy.replanner._paths[2]
    config, v = policy.replanner.config, policy.replanner._design_speed(env)
    need = v ** 2 * np.abs(table.kappa).max() / GRAVITY_MPS2
    assert need <= config.load_fraction * 0.6 * env.unwrapped.team.limits.max_overload + 1e-9


def test_dubins_cpso_replans_a_uav_that_lost_turn_authority_and_retimes_the_team():
    """The same fault for Dubins-CPSO: on the static plan UAV 2 misses its slot by ~1 km;
    re-planned, it aims along its new path on a schedule re-timed for the whole team (no
    earlier than UAV 2 can make at V0), and every UAV arrives, together."""
    env_static, _ = _fly_faults(5_500_018, replan=False, cpso=True)
    env, policy = _fly_faults(5_500_018, replan=True, cpso=True)
    assert not env_static.unwrapped.episode_metrics["all_arrived"]
    assert env_static.unwrapped.episode_metrics["terminal_miss_distance_m"] > 800.0
    m = env.unwrapped.episode_metrics
    assert policy.replanner.replanned == (2,) and policy._retimed is not None
    assert m["success"] and m["arrival_time_spread_s"] < 1.0
    t_r, arrival, _, lengths = policy._retimed
    assert arrival >= env.unwrapped.plan.arrival_time_s and t_r < arrival
    assert lengths[2] == pytest.approx(policy.replanner._paths[2][0].lengths[0, 0])


@pytest.mark.parametrize("cpso", [False, True])
def test_a_uav_struck_near_its_slot_gets_the_whole_team_replanned(cpso):
    """``faults``, seed 5,500,011 (not an evaluation seed): UAV 2 loses authority with
    about 3 km to go; at the radius it can fly it needs a loop, and re-planned alone it
    arrives over 100 s after the others (Guidance), or misses (Dubins-CPSO). Re-planned as a
    team, every UAV gets an equal-length path at that radius or wider from where it is to its
    own slot, and all arrive together."""
    alone, _ = _fly_faults(5_500_011, replan=True, cpso=cpso, team=False)
    env, policy = _fly_faults(5_500_011, replan=True, cpso=cpso, team=True)
    before = alone.unwrapped.episode_metrics
    assert not before["success"]
    if before["all_arrived"]:
        assert before["arrival_time_spread_s"] > 100.0
    m = env.unwrapped.episode_metrics
    assert policy.replanner.replanned == (0, 1, 2, 3)
    assert m["success"] and m["arrival_time_spread_s"] < 1.0
    tables = [policy.replanner._paths[j][0] for j in range(4)]
    lengths = np.array([float(t.lengths[0, 0]) for t in tables])
    assert np.ptp(lengths) <= policy.replanner.config.team_length_tolerance_m
    # Every arc at least as wide as the struck UAV needs (what its own re-plan would fly).
    widest_curvature = max(np.abs(t.kappa).max() for t in tables)
    v = policy.replanner._design_speed(env)
    need = v ** 2 * widest_curvature / GRAVITY_MPS2
    authority = 0.6 * env.unwrapped.team.limits.max_overload
    assert need <= policy.replanner.config.load_fraction * authority + 1e-6


def test_no_replan_without_an_authority_loss():
    """Where no command is limited (a bias fault, or an authority loss no arc of the path
    reaches), nobody is re-planned and the flight is exactly the static plan's."""
    for seed, cpso in ((5_500_000, False), (5_500_001, False), (5_500_000, True)):
        env_a, pol_a = _fly_faults(seed, replan=True, cpso=cpso)  # no command limited
        env_b, _ = _fly_faults(seed, replan=False, cpso=cpso)
        assert pol_a.replanner.replanned == ()
        assert np.array_equal(env_a.unwrapped.trajectory.positions_m,
                              env_b.unwrapped.trajectory.positions_m)


def test_a_ramped_wind_offset_leaves_the_start_to_the_ground_path():
    """``FollowerGains.wind_offset_ramp_m``: far from the final stretch the ramped law is the
    wind-blind law exactly (no air-mass shift), where the held shift is a cross-track error
    from the first step; inside the stretch the two are the same law."""
    from uav_coop_env.geometry.path_following import vector_field_overload

    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass", action_mode="absolute")
    env.reset(seed=0)
    team = env.unwrapped.team
    table, prog = team.reference_table, team.path_progress
    assert prog.s.shape == (4,)
    wind = np.array([0.0, 9.0])
    held, ramped = FollowerGains(), FollowerGains(wind_offset_ramp_m=3000.0)

    def command(gains, s, cross, w):
        x, z, psi = table.point(s)
        proj = type(prog)(s=s, cross=cross, psi=psi)
        return vector_field_overload(table, proj, team.airspeeds_mps[None],
                                     team.ground_velocities_mps[None], psi,
                                     team.limits.max_overload, gains, w)[0]

    start = np.zeros((1, 4))
    blind = command(held, start, np.zeros((1, 4)), None)
    np.testing.assert_array_equal(command(ramped, start, np.zeros((1, 4)), wind), blind)
    assert np.abs(command(held, start, np.zeros((1, 4)), wind) - blind).max() > 0.05
    inside = table.lengths - held.terminal_distance_m + 10.0
    np.testing.assert_array_equal(command(ramped, inside, np.full((1, 4), 30.0), wind),
                                  command(held, inside, np.full((1, 4), 30.0), wind))
    with pytest.raises(ValueError, match="wind_offset_ramp_m"):
        FollowerGains(wind_offset_ramp_m=-1.0)
    with pytest.raises(ValueError, match="cross_track_scale_m"):
        FollowerGains(cross_track_scale_m=0.0)


@pytest.mark.parametrize(("ramp_m", "keeps_m"), [(0.0, None), (3000.0, 500.0)])
def test_guidance_ramps_the_wind_offset_and_keeps_the_departure_leg(ramp_m, keeps_m):
    """``windy-v1`` trial 2,250,095 (6-DOF): with the wind shift held from the start, UAV 2
    turns the wrong way out of a departure leg planned at the tightest radius, cannot catch
    it and meets UAV 0 (27 m: a collision); with Guidance's ramp the pair keeps 500 m."""
    policy = GuidancePolicy(GuidanceConfig(follower=FollowerGains(wind_offset_ramp_m=ramp_m)))
    env = uav_coop_v0.parallel_env(task="windy-v1", action_mode="absolute")
    obs, _ = env.reset(seed=2_250_095)
    policy.reset(env)
    while env.agents:
        obs, *_ = env.step(policy.act(obs, env))
    closest = env.unwrapped.episode_metrics["min_separation_m"]
    if keeps_m is None:
        assert closest < 50.0
    else:
        assert closest >= keeps_m and env.unwrapped.episode_metrics["success"]
    assert GuidanceConfig().follower.wind_offset_ramp_m == 3000.0
