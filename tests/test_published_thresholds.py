"""Every published threshold, written here as the number the docs publish, with a case just
inside and one just outside: success (Sec. 2.1: spread < 5 s, heading < 5 deg, no
collision), Table A2's envelope (spread < 5 s, heading < 1.5 deg, delta-n <= 0.5, no
collision), the suite's goal (spread <= 1 s, heading <= 1 deg, delta-n <= 0.3), the capture
radius (100 m) and the collision distance (50 m). None of these numbers is read from the
code under test; the collision rule is also tested alone, on trials that fail for no other
reason."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.harness.leaderboard import board_entry
from baselines.harness.monte_carlo import ENVELOPE
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.sim.events import detect_events
from uav_coop_env.sim.metrics import (
    Trajectory,
    episode_metrics,
    online_episode_metrics,
    success_of,
)

# ----- success: Sec. 2.1 ------------------------------------------------------------------


@pytest.mark.parametrize("spread, heading, expected", [
    (4.999, 4.999, True),   # just inside both
    (5.0, 0.0, False),      # spread must be below 5 s
    (5.001, 0.0, False),
    (0.0, 5.0, False),      # heading must be below 5 deg
    (0.0, 5.001, False),
    (math.nan, 0.0, False),  # undefined (a UAV missing) fails
    (0.0, math.nan, False),
])
def test_success_is_spread_below_5_s_and_heading_below_5_deg(spread, heading, expected):
    assert success_of(True, False, spread, heading) is expected


def test_success_needs_every_uav_and_no_collision():
    assert success_of(True, False, 0.0, 0.0)
    assert not success_of(False, False, 0.0, 0.0)
    assert not success_of(True, True, 0.0, 0.0)  # a perfect arrival with a collision fails


def test_the_online_metrics_fail_a_collided_trial_that_is_otherwise_perfect():
    times, headings = np.array([100.0, 100.0, 100.0]), np.array([0.1, 0.2, 0.3])
    clean = online_episode_metrics(times, headings, 0.1, 400.0, collided=False)
    crashed = online_episode_metrics(times, headings, 0.1, 400.0, collided=True)
    assert clean["success"] and not crashed["success"]
    assert crashed["all_arrived"] and crashed["arrival_time_spread_s"] == 0.0


def _parallel_pair(gap_m: float, collisions: tuple = ()) -> Trajectory:
    """Two UAVs flying side by side ``gap_m`` apart, -x at 100 m/s for 10 s, each onto its
    slot at the same instant, heading within 1.5 deg of the bearing to the target (0, 0):
    a perfect trial but for how close the pair flew."""
    t = np.arange(21) * 0.5
    x = 2000.0 - 100.0 * t
    z = np.array([gap_m / 2, -gap_m / 2])
    positions = np.stack([np.stack([x, np.full_like(x, zi)], -1) for zi in z], 1)
    slots = np.array([[1000.0, z[0], math.pi], [1000.0, z[1], math.pi]])
    return Trajectory(
        time_s=t, positions_m=positions, headings_rad=np.full((21, 2), math.pi),
        speeds_mps=np.full((21, 2), 100.0), commands=np.zeros((20, 2, 2)),
        active=np.ones((20, 2), bool), slots=slots, target=np.zeros(2),
        arrival_time_s=np.array([10.0, 10.0]), arrival_pose=slots.copy(),
        collisions=collisions)


def test_the_collision_distance_is_50_m_and_a_collision_alone_fails_the_trial():
    inside, outside = episode_metrics(_parallel_pair(49.0)), episode_metrics(_parallel_pair(51.0))
    for m in (inside, outside):  # the same trial in every other respect
        assert m["all_arrived"] and m["arrival_time_spread_s"] == 0.0
        assert m["max_terminal_heading_error_deg"] < 1.5
    assert outside["min_separation_m"] == pytest.approx(51.0) and outside["success"]
    assert inside["min_separation_m"] == pytest.approx(49.0) and not inside["success"]
    # A collision the env recorded fails the trial whatever the recorded separation says.
    recorded = episode_metrics(_parallel_pair(51.0, collisions=((5.0, 0, 1, 49.0),)))
    assert not recorded["success"]


# ----- Table A2's envelope ----------------------------------------------------------------

_INSIDE = {"all_arrived": 1.0, "arrival_time_spread_s": 4.999,
           "max_terminal_heading_error_deg": 1.499, "max_command_overload_change": 0.5,
           "min_separation_m": 50.0}


def test_the_envelope_reads_as_table_a2():
    assert [label for label, _ in ENVELOPE] == [
        "all arrived", "spread < 5 s", "heading < 1.5°", "Δn ≤ 0.5", "no collision"]
    assert all(test(_INSIDE) for _, test in ENVELOPE)


@pytest.mark.parametrize("label, key, outside", [
    ("all arrived", "all_arrived", 0.0),
    ("spread < 5 s", "arrival_time_spread_s", 5.0),
    ("heading < 1.5°", "max_terminal_heading_error_deg", 1.5),
    ("Δn ≤ 0.5", "max_command_overload_change", 0.501),
    ("no collision", "min_separation_m", 49.99),
])
def test_each_envelope_test_fails_just_outside_its_bound(label, key, outside):
    row = {**_INSIDE, key: outside}
    failed = [name for name, test in ENVELOPE if not test(row)]
    assert failed == [label]


# ----- the suite's goal -------------------------------------------------------------------

def _row(**metrics: float) -> dict[str, float | str]:
    base = {"policy": "p", "task": "t", "overrides": "", "scenario": "random", "plant": "p",
            "success": 1.0, "all_arrived": 1.0, "arrival_time_spread_s": 0.5,
            "max_terminal_heading_error_deg": 0.5, "max_command_overload_change": 0.2,
            "min_separation_m": 400.0, "decision_ms": 0.1, "seed": 7.0}
    return {**base, **metrics}


@pytest.mark.parametrize("key, inside, outside", [
    ("arrival_time_spread_s", 1.0, 1.001),
    ("max_terminal_heading_error_deg", 1.0, 1.001),
    ("max_command_overload_change", 0.3, 0.301),
])
def test_the_goal_is_spread_1_s_heading_1_deg_and_delta_n_0_3(key, inside, outside):
    assert board_entry([_row(**{key: inside})], 50.0)["goal"] == 1
    assert board_entry([_row(**{key: outside})], 50.0)["goal"] == 0


def test_the_goal_counts_successes_only():
    assert board_entry([_row(success=0.0)], 50.0)["goal"] == 0


# ----- capture radius and collision distance inside a step ----------------------------------

def test_the_env_defaults_are_the_published_distances():
    config = EnvConfig()
    assert config.capture_radius_m == 100.0
    assert config.collision_distance_m == 50.0


def _one_step(offset_m: float, gap_m: float):
    """A step of 0.5 s at 100 m/s: UAV 0 passes its slot (0, 0) ``offset_m`` abeam at mid
    step; UAVs 1 and 2 (far from theirs) pass each other ``gap_m`` apart."""
    pos0 = np.array([[[-25.0, offset_m], [5000.0, 0.0], [5050.0, gap_m]]])
    pos1 = np.array([[[25.0, offset_m], [5050.0, 0.0], [5000.0, gap_m]]])
    slots = np.array([[[0.0, 0.0, 0.0], [-9000.0, 0.0, 0.0], [9000.0, 0.0, 0.0]]])
    psi = np.zeros((1, 3))
    return detect_events(pos0, pos1, psi, psi, slots, np.ones((1, 3), bool), 100.0, 50.0)


def test_an_arrival_is_a_closest_approach_within_100_m():
    assert _one_step(99.9, 1000.0).arrived[0, 0]
    assert not _one_step(100.1, 1000.0).arrived[0, 0]


def test_a_collision_is_a_pair_closer_than_50_m():
    inside, outside = _one_step(1000.0, 49.9), _one_step(1000.0, 50.1)
    assert inside.collided[0, 1] and inside.collided[0, 2] and not inside.collided[0, 0]
    assert not outside.collided.any()
