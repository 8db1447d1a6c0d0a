"""``env.team``: the one view of the true state scripted policies read; it cannot change the
simulation and it follows the episode."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env import uav_coop_v0


def _env():
    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass", action_mode="absolute")
    env.reset(seed=3)
    return env


def test_every_array_is_read_only():
    team = _env().unwrapped.team
    arrays = [team.poses, team.airspeeds_mps, team.ground_velocities_mps,
              team.wind_estimate_mps, team.target_m, team.executed_commands,
              team.arrival_times_s, team.path_progress.s, team.path_progress.cross,
              team.path_progress.psi]
    for array in arrays:
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0.0


def test_the_view_reads_the_episode_with_its_units():
    env = _env()
    team = env.unwrapped.team
    n = len(env.possible_agents)
    assert team.poses.shape == (n, 3) and team.airspeeds_mps.shape == (n,)
    assert team.ground_velocities_mps.shape == (n, 2) and team.wind_estimate_mps.shape == (2,)
    # The paper scenario (Table 2): 4 UAVs trimmed at V0 = 100 m/s, wind 5.7 m/s toward 7.6 deg.
    np.testing.assert_allclose(team.airspeeds_mps, 100.0)
    np.testing.assert_allclose(team.wind_estimate_mps,
                               5.7 * np.array([math.cos(math.radians(7.6)),
                                               math.sin(math.radians(7.6))]), atol=0.06)
    # At the reset every UAV sits at its planned start pose.
    starts = np.array([u.start for u in team.plan.uavs])
    np.testing.assert_allclose(team.poses[:, :2], starts[:, :2])
    np.testing.assert_allclose(np.cos(team.poses[:, 2] - starts[:, 2]), 1.0)
    assert team.time_s == 0.0 and team.dt_s == 0.5 and team.capture_radius_m == 100.0
    assert np.isnan(team.arrival_times_s).all()
    np.testing.assert_array_equal(team.path_progress.s >= 0.0, True)


def test_the_view_follows_the_episode_and_changes_nothing():
    env = _env()
    team = env.unwrapped.team
    before = team.poses.copy()
    zero = {a: np.zeros(2, np.float32) for a in env.agents}
    env.step(zero)
    assert team.time_s == pytest.approx(0.5)
    moved = np.hypot(*(team.poses[:, :2] - before[:, :2]).T)
    # Half a second at about 100 m/s, give or take the wind and the speed command.
    assert ((moved > 40.0) & (moved < 60.0)).all()
    # Reading it changes nothing: two envs of one seed stay equal whether read or not.
    a, b = _env(), _env()
    for _ in range(20):
        _ = a.unwrapped.team.poses, a.unwrapped.team.path_progress
        a.step(zero)
        b.step(zero)
    np.testing.assert_array_equal(a.unwrapped.team.poses, b.unwrapped.team.poses)
