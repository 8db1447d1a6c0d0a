"""Mid-flight faults: authority loss, bias jump and a lost UAV do what ``faults.py`` says,
from the drawn time on, to the UAV drawn; metrics over the UAVs not lost."""

from __future__ import annotations

import numpy as np
import pytest

from uav_coop_env import uav_coop_v0
from uav_coop_env.envs.vector import CoopVecEnv
from uav_coop_env.plants.layout import PointMass
from uav_coop_env.sim.faults import AUTHORITY_LOSS, BIAS_JUMP, LOST, FaultDraw
from uav_coop_env.sim.metrics import Trajectory, episode_metrics, spread_of


def _env_with(kind: int, fault: str, time_s: float = 20.0, uav: int = 1):
    """A point-mass random episode whose fault is set to ``kind`` on ``uav`` at ``time_s``."""
    env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", fault=fault,
                                   action_mode="absolute", max_cycles=200)
    env.reset(seed=4)
    env.unwrapped.core.faults.install(0, FaultDraw(uav, time_s, kind))
    return env


def _fly_full_left_turn(env, steps):
    for _ in range(steps):
        if not env.agents:
            break
        env.step({a: np.array([1.0, 0.0], np.float32) for a in env.agents})


def test_authority_loss_limits_only_the_struck_uav_from_the_fault_on():
    env = _env_with(AUTHORITY_LOSS, "degraded", time_s=20.0, uav=1)
    _fly_full_left_turn(env, 80)
    commands = env.unwrapped.trajectory.commands[..., 0]  # executed, (T, N)
    times = np.arange(commands.shape[0]) * env.config.dt  # step starts
    after = times >= 20.0
    assert np.all(commands[~after] == 1.0)
    np.testing.assert_allclose(commands[after, 1], 0.6)  # 0.6 n_max, n_max = 1
    assert np.all(commands[:, [0, 2, 3]] == 1.0)
    # Closed form: in the steady turn the struck UAV's heading rate is g n (1 + b) / V.
    core = env.unwrapped.core
    v = core.plant.airspeeds(core.state)[0, 1]
    rate = np.diff(np.unwrap(env.unwrapped.trajectory.headings_rad[-6:, 1])) / env.config.dt
    expected = 9.80665 * 0.6 * (1 + core.bias[0, 1]) / v
    np.testing.assert_allclose(rate, expected, rtol=0.02)


def test_bias_jump_scales_the_executed_overload_of_the_struck_uav():
    env = _env_with(BIAS_JUMP, "degraded", time_s=5.0, uav=2)
    _fly_full_left_turn(env, 40)  # ~15 time constants after the jump
    state = env.unwrapped.core.state[0]
    executed = state[:, PointMass.N_Z]
    bias = env.unwrapped.core.bias[0]
    np.testing.assert_allclose(executed[2], 1.15, rtol=1e-3)
    others = [0, 1, 3]
    np.testing.assert_allclose(executed[others], 1.0 + bias[others], rtol=1e-3)


def test_a_lost_uav_leaves_at_its_time_and_the_metrics_are_over_the_others():
    env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", fault="lost",
                                   action_mode="residual")
    env.reset(seed=0)
    faults = env.unwrapped.core.faults
    lost = f"uav_{faults.uav[0]}"
    seen = None
    while env.agents:
        t0 = float(env.unwrapped.core.time_s[0])
        _, rewards, terms, _, infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
        if lost in infos and infos[lost]["lost"]:
            seen = t0
            assert terms[lost] and rewards[lost] == 0.0 and lost not in env.agents
    # It leaves in the first step that starts at or after the fault time.
    assert seen is not None and seen >= faults.time_s[0] > seen - env.config.dt
    traj = env.unwrapped.trajectory
    i = int(faults.uav[0])
    assert traj.lost[i] and np.isnan(traj.arrival_time_s[i])
    others = np.delete(traj.arrival_time_s, i)
    metrics = env.unwrapped.episode_metrics
    assert metrics["all_arrived"] == bool(np.isfinite(others).all())
    if metrics["all_arrived"]:
        assert metrics["arrival_time_spread_s"] == pytest.approx(float(spread_of(others)))


def test_the_metrics_leave_a_lost_uav_out():
    n = 3
    traj = Trajectory(time_s=np.array([0.0, 1.0]), positions_m=np.zeros((2, n, 2)) +
                      np.array([[0.0, 0.0], [1000.0, 0.0], [0.0, 1000.0]]),
                      headings_rad=np.zeros((2, n)), speeds_mps=np.full((2, n), 100.0),
                      commands=np.zeros((1, n, 2)), active=np.ones((1, n), bool),
                      slots=np.zeros((n, 3)), target=np.zeros(2),
                      arrival_time_s=np.array([10.0, np.nan, 12.5]),
                      arrival_pose=np.array([[1.0, 0.0, np.pi], [np.nan] * 3, [0.0, 1.0, 0.0]]))
    assert not episode_metrics(traj)["all_arrived"]
    lost = Trajectory(**{**traj.__dict__, "lost": np.array([False, True, False])})
    m = episode_metrics(lost)
    assert m["all_arrived"] and m["arrival_time_spread_s"] == pytest.approx(2.5)
    assert m["max_terminal_heading_error_deg"] == pytest.approx(90.0)


def test_fault_draws_replay_and_leave_the_scenario_and_air_mass_as_they_were():
    def episode(fault, seed):
        env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", fault=fault)
        env.reset(seed=seed)
        core = env.unwrapped.core
        return (core.scenarios[0].starts, core.bias[0].copy(),
                (int(core.faults.uav[0]), float(core.faults.time_s[0]), int(core.faults.kind[0])))
    starts, bias, draw = episode("lost", 7)
    again = episode("lost", 7)
    assert draw == again[2] and draw[2] == LOST and 60.0 <= draw[1] <= 180.0
    clean = episode("none", 7)
    np.testing.assert_array_equal(starts, clean[0])
    np.testing.assert_array_equal(bias, clean[1])
    kinds = {episode("degraded", s)[2][2] for s in range(12)}
    assert kinds == {AUTHORITY_LOSS, BIAS_JUMP}


def test_vecenv_teams_with_a_lost_uav_end_and_restart():
    vec = CoopVecEnv(2, scenario="random", plant="point_mass", fault="lost",
                     fault_time_range_s=(1.0, 2.0), max_cycles=40)
    vec.seed(3)
    vec.reset()
    ended = 0
    for _ in range(45):
        _, _, dones, infos = vec.step(np.zeros((vec.num_envs, 2), np.float32))
        ended += sum("team_metrics" in info for info in infos)
    assert ended >= 2 * 4  # each team ended once (every agent reports its team's metrics)


def test_fault_options_are_checked():
    with pytest.raises(ValueError, match="fault"):
        uav_coop_v0.parallel_env(fault="jammed")
    with pytest.raises(ValueError, match="fault_time_range_s"):
        uav_coop_v0.parallel_env(fault="lost", fault_time_range_s=(50.0, 10.0))
    with pytest.raises(ValueError, match="fault_authority"):
        uav_coop_v0.parallel_env(fault="degraded", fault_authority=0.0)
