"""Episode metrics on hand-built trajectories whose answers are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env.sim.metrics import (
    Trajectory,
    closest_approach,
    episode_metrics,
    finite_or_none,
    fraction_of_steps_at,
    heading_errors_of,
    max_command_overload_change,
    min_separation_m,
    pairwise_closest,
    path_lengths_m,
    terminal_miss_distance_m,
)


def _straight_pair():
    """Two UAVs on parallel lines z = +-300 m flying +x at 100 m/s for 20 steps of 0.5 s,
    slots at x = 520 (UAV 0, arrives at 5.2 s) and x = 760 (UAV 1, 7.6 s); target (1000, 0)."""
    t = 0.5 * np.arange(21)
    pos = np.zeros((21, 2, 2))
    pos[:, 0, 0] = pos[:, 1, 0] = 100.0 * t
    pos[:, 0, 1], pos[:, 1, 1] = 300.0, -300.0
    cmd = np.zeros((20, 2, 2))
    cmd[:5, 0, 0] = [0, 0, 0.2, 0.2, -0.1]
    cmd[:, 1, 0] = 0.6
    cmd[:3, 1, 0] = 0.9
    slots = np.array([[520.0, 300.0, 0.0], [760.0, -300.0, 0.0]])
    arrival = np.array([5.2, 7.6])
    pose = np.column_stack([[520.0, 760.0], [300.0, -300.0], [0.0, 0.0]])
    active = np.ones((20, 2), dtype=bool)
    active[11:, 0] = False  # arrived during step 10, [5.0, 5.5) s
    active[16:, 1] = False  # arrived during step 15, [7.5, 8.0) s
    return Trajectory(time_s=t, positions_m=pos, headings_rad=np.zeros((21, 2)),
                      speeds_mps=np.full((21, 2), 100.0), commands=cmd, active=active,
                      slots=slots,
                      target=np.array([1000.0, 0.0]), arrival_time_s=arrival,
                      arrival_pose=pose)


def test_closest_approach_against_dense_sampling():
    rng = np.random.default_rng(0)
    for _ in range(200):
        p0, p1, g = rng.uniform(-100, 100, (3, 2))
        tau, dist = closest_approach(p0, p1, g)
        grid = np.linspace(0, 1, 20001)
        d = np.linalg.norm(p0 + grid[:, None] * (p1 - p0) - g, axis=1)
        assert dist == pytest.approx(d.min(), abs=1e-4)
        assert abs(tau - grid[np.argmin(d)]) < 1e-3 or abs(d[np.argmin(d)] - dist) < 1e-9
    tau, dist = closest_approach(np.zeros(2), np.zeros(2), np.array([3.0, 4.0]))
    assert (tau, dist) == (0.0, 5.0)  # a UAV that does not move


def test_pairwise_closest_head_on():
    p0 = np.array([[-100.0, 10.0], [100.0, -10.0]])
    p1 = np.array([[100.0, 10.0], [-100.0, -10.0]])
    tau, dist = pairwise_closest(p0, p1)
    assert tau[0, 1] == pytest.approx(0.5) and dist[0, 1] == pytest.approx(20.0)


def test_metrics_of_a_known_trajectory():
    traj = _straight_pair()
    m = episode_metrics(traj)
    assert m["arrival_time_spread_s"] == pytest.approx(2.4)
    # Heading 0 at (520, 300) vs bearing to (1000, 0): atan2(-300, 480).
    expected = max(abs(math.degrees(math.atan2(-300, 480))),
                   abs(math.degrees(math.atan2(300, 240))))
    assert m["max_terminal_heading_error_deg"] == pytest.approx(expected)
    # The first command counts against trim (n = 0): UAV 1 opens with 0.9. Later changes:
    # 0.2 -> -0.1 and 0.9 -> 0.6 (0.3 each).
    assert m["max_command_overload_change"] == pytest.approx(0.9)
    assert m["min_separation_m"] == pytest.approx(600.0)  # both flying until 5.5 s
    assert m["terminal_miss_distance_m"] == pytest.approx(0.0, abs=1e-9)
    assert m["all_arrived"] and not m["success"]  # heading error ~ 51 deg
    # Flown length up to the interpolated arrival: 100 m/s x arrival time.
    np.testing.assert_allclose(path_lengths_m(traj), [520.0, 760.0])
    assert m["mean_path_length_m"] == pytest.approx(640.0)


def test_inactive_steps_do_not_count():
    traj = _straight_pair()
    active = traj.active.copy()
    active[3:, 0] = False  # UAV 0 stopped flying after step 2
    cmd = traj.commands.copy()
    cmd[5, 0, 0] = 9.0  # a jump while inactive is not a command change
    t = Trajectory(**{**traj.__dict__, "active": active, "commands": cmd})
    assert max_command_overload_change(t) == pytest.approx(0.9)  # UAV 1's first command
    flat = Trajectory(**{**t.__dict__, "commands": np.where(np.arange(20)[:, None, None] < 3,
                                                            0.0, cmd)})
    assert max_command_overload_change(flat) == pytest.approx(0.6)  # 0 -> 0.6 at step 3
    assert min_separation_m(t) == pytest.approx(600.0)
    # UAV 0's closest approach to its slot while flying (x <= 150 m): 370 m.
    assert terminal_miss_distance_m(t) == pytest.approx(370.0)


def test_not_all_arrived_and_collision_fail_success():
    traj = _straight_pair()
    late = Trajectory(**{**traj.__dict__, "arrival_time_s": np.array([5.2, np.nan])})
    m = episode_metrics(late)
    # With a UAV missing, spread and heading are undefined (not the spread of those who came).
    assert math.isnan(m["arrival_time_spread_s"]) and math.isnan(
        m["max_terminal_heading_error_deg"])
    assert not m["all_arrived"] and not m["success"]
    close = traj.positions_m.copy()
    close[:, 1, 1] = 280.0  # 20 m apart the whole time
    aligned = {**traj.__dict__, "positions_m": close,
               "arrival_pose": np.array([[520.0, 300.0, -0.5586], [760.0, 280.0, 0.0]])}
    m = episode_metrics(Trajectory(**aligned))
    assert m["min_separation_m"] == pytest.approx(20.0) and not m["success"]


def test_compiled_step_events_equal_the_metrics_geometry():
    """The core's compiled event geometry is the same as metrics.py's (one definition)."""
    from uav_coop_env.sim._step_kernels import step_events

    rng = np.random.default_rng(4)
    b, n = 3, 5
    p0 = rng.uniform(-500, 500, (b, n, 2))
    p1 = p0 + rng.uniform(-60, 60, (b, n, 2))
    p1[0, 1] = p0[0, 1]  # one UAV that does not move
    slots = np.concatenate([rng.uniform(-500, 500, (b, n, 2)), np.zeros((b, n, 1))], -1)
    flying = rng.uniform(size=(b, n)) > 0.2
    tau, dist = np.empty((b, n)), np.empty((b, n))
    ptau, pdist = np.empty((b, n, n)), np.empty((b, n, n))
    step_events(p0, p1, slots, flying, tau, dist, ptau, pdist)
    ref_tau, ref_dist = closest_approach(p0, p1, slots[..., :2])
    np.testing.assert_allclose(tau, ref_tau, atol=1e-12)
    np.testing.assert_allclose(dist, ref_dist, atol=1e-9)
    rt, rd = pairwise_closest(p0, p1)
    both = flying[:, :, None] & flying[:, None, :] & ~np.eye(n, dtype=bool)
    np.testing.assert_allclose(pdist[both], rd[both], atol=1e-9)
    np.testing.assert_allclose(ptau[both], rt[both], atol=1e-12)
    assert np.isinf(pdist[~both]).all()


def test_fraction_of_steps_at_a_limit():
    from uav_coop_env.sim.metrics import fraction_of_steps_at, overload_changes

    traj = _straight_pair()
    # UAV 0 flies 11 steps, UAV 1 16: 27 flying agent-steps. Changes of 0.3 or more: UAV 1's
    # opening 0.9 (from trim) and its 0.9 -> 0.6 at step 3; UAV 0's 0.2 -> -0.1 at step 4.
    changes = overload_changes(traj.commands, traj.active)
    assert changes[0].tolist() == pytest.approx([0.0, 0.9])
    assert fraction_of_steps_at(traj, overload_change_limit=0.3) == pytest.approx(3 / 27)
    # |n| >= 0.9: UAV 1's first three steps.
    assert fraction_of_steps_at(traj, max_overload=0.9) == pytest.approx(3 / 27)
    with pytest.raises(ValueError, match="exactly one"):
        fraction_of_steps_at(traj)


def test_online_metrics_follow_the_same_rules():
    """The core's online metrics call the same rules: spread and heading undefined (NaN)
    while a UAV is missing; success then False."""
    from uav_coop_env import uav_coop_v0

    env = uav_coop_v0.parallel_env(plant="point_mass", max_cycles=3)
    env.reset(seed=0)
    while env.agents:
        env.step({a: np.zeros(2, np.float32) for a in env.agents})
    online = env.unwrapped.core.online_metrics(0)
    offline = env.unwrapped.episode_metrics
    assert math.isnan(online["arrival_time_spread_s"]) and math.isnan(
        offline["arrival_time_spread_s"])
    for key in ("max_command_overload_change", "min_separation_m", "all_arrived", "success"):
        assert online[key] == pytest.approx(offline[key]), key


# ----- rules the mutation study (studies/mutation.py) found untested -----------------------

def test_closest_approach_of_a_slow_or_still_point():
    # 0.5 m in a step (|d|^2 = 0.25 < 1): the approach is still interpolated inside it.
    tau, dist = closest_approach(np.array([-0.25, 3.0]), np.array([0.25, 3.0]), np.zeros(2))
    assert tau == pytest.approx(0.5) and dist == pytest.approx(3.0)
    # Not moving at all: the start is the closest point.
    tau, dist = closest_approach(np.array([4.0, 3.0]), np.array([4.0, 3.0]), np.zeros(2))
    assert tau == 0.0 and dist == pytest.approx(5.0)


def test_heading_error_against_the_bearing_to_an_off_centre_target():
    # At (1000, 500) heading -2.0 rad, the target (0, 0) lies at atan2(-500, -1000) =
    # -2.67795 rad: 0.67795 rad = 38.843 deg off. Heading toward it: 0.
    pose = np.array([[1000.0, 500.0, -2.0], [1000.0, 500.0, math.atan2(-500.0, -1000.0)]])
    errors = heading_errors_of(pose, np.zeros(2))
    np.testing.assert_allclose(errors, [38.843, 0.0], atol=1e-3)
    # The same geometry moved by (300, -200), target with it.
    shifted = pose + np.array([300.0, -200.0, 0.0])
    np.testing.assert_allclose(heading_errors_of(shifted, np.array([300.0, -200.0])), errors)


def test_command_changes_are_zero_where_nothing_flew():
    traj = _straight_pair()
    calm = Trajectory(**{**traj.__dict__, "commands": np.zeros_like(traj.commands)})
    assert max_command_overload_change(calm) == 0.0  # inactive steps add nothing
    empty = Trajectory(**{**traj.__dict__, "time_s": traj.time_s[:1],
                          "positions_m": traj.positions_m[:1],
                          "headings_rad": traj.headings_rad[:1],
                          "speeds_mps": traj.speeds_mps[:1], "commands": traj.commands[:0],
                          "active": traj.active[:0]})
    assert max_command_overload_change(empty) == 0.0
    grounded = Trajectory(**{**traj.__dict__, "active": np.zeros_like(traj.active)})
    assert fraction_of_steps_at(grounded, overload_change_limit=0.25) == 0.0
    assert fraction_of_steps_at(grounded, max_overload=1.0) == 0.0


def test_a_path_flown_until_an_arrival_early_in_a_step():
    # UAV 0 of the straight pair arrives 5 % into step 10 instead of 40 %: 5.025 s x 100 m/s.
    traj = _straight_pair()
    early = Trajectory(**{**traj.__dict__, "arrival_time_s": np.array([5.025, 7.6])})
    np.testing.assert_allclose(path_lengths_m(early), [502.5, 760.0])


def test_exactly_the_collision_distance_is_not_a_collision():
    # "Closer than 50 m" (Sec. 3.2.2): a pair exactly 50 m apart has not collided.
    traj = _straight_pair()
    at = traj.positions_m.copy()
    at[:, 1, 1] = 250.0  # 50 m from UAV 0 the whole time
    m = episode_metrics(Trajectory(**{**traj.__dict__, "positions_m": at}))
    assert m["min_separation_m"] == pytest.approx(50.0)
    closer = at.copy()
    closer[:, 1, 1] = 250.001  # 49.999 m
    assert not _collided(Trajectory(**{**traj.__dict__, "positions_m": at}))
    assert _collided(Trajectory(**{**traj.__dict__, "positions_m": closer}))


def _collided(traj: Trajectory) -> bool:
    """Whether ``episode_metrics`` counts a collision: the success of an otherwise perfect
    copy of ``traj`` (every UAV on its slot at 5.2 s, heading at the target)."""
    target = traj.target
    pose = traj.arrival_pose.copy()
    pose[:, 2] = np.arctan2(target[1] - pose[:, 1], target[0] - pose[:, 0])
    perfect = Trajectory(**{**traj.__dict__, "arrival_time_s": np.array([5.2, 5.2]),
                            "arrival_pose": pose})
    return not episode_metrics(perfect)["success"]


def test_a_trajectory_cannot_be_edited():
    traj = _straight_pair()
    with pytest.raises(AttributeError):
        traj.time_s = np.zeros(21)  # type: ignore[misc]


def test_undefined_metrics_become_none_and_the_rest_stay():
    out = finite_or_none({"spread": math.nan, "heading": 0.4, "count": 3, "flag": True})
    assert out == {"spread": None, "heading": 0.4, "count": 3, "flag": True}
