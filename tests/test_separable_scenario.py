"""The scenario ``random_separable`` and its tasks (``crowded-n8-v4``, ``crowded-n16-v4``,
``-v5`` and ``-v6``): starts that allow the safety distance, and plans that keep it."""

from __future__ import annotations

import numpy as np
import pytest

from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.separation import (
    escape_from_m,
    pairwise_closest_m,
    start_escape_m,
    start_separation_bound_m,
    start_verdict,
)
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.sim.plan_pool import draw_scenario, plan_for
from uav_coop_env.sim.scenarios import random_starts, separable_starts
from uav_coop_env.tasks import get_task, make_config

VEHICLE = VehicleLimits()
SPEED = VEHICLE.nominal_speed_mps
R_MIN = PlannerConfig().min_turn_radius_m
SAFETY_M = 500.0


def _trial_starts(config: EnvConfig, seed: int) -> np.ndarray:
    """Trial ``seed``'s starts, drawn as ``ParallelEnv.reset`` draws them."""
    return draw_scenario(config, np.random.default_rng(seed).spawn(1)[0].spawn(3)[0]).starts


def test_escape_from_one_start_is_the_pairwise_escape_of_the_team():
    # The row of the team's pairwise escape (three turns each) that belongs to the last UAV.
    rng = np.random.default_rng(3)
    for n in (2, 5, 9):
        team = random_starts(n, rng, bearing_range_deg=(-10.0, 10.0))
        full = start_escape_m(team, SPEED, R_MIN, levels=3)
        np.testing.assert_array_equal(escape_from_m(team[-1], team[:-1], SPEED, R_MIN),
                                      full[-1, :-1])
    assert escape_from_m(team[0], team[:0], SPEED, R_MIN).shape == (0,)  # alone: nothing


@pytest.mark.parametrize("n", [8, 16])
def test_separable_starts_allow_the_safety_distance_and_keep_the_sector(n):
    rng = np.random.default_rng(11)
    for _ in range(4):
        starts = separable_starts(n, rng, SPEED, R_MIN, SAFETY_M, bearing_range_deg=(-10, 10))
        assert start_verdict(starts, VEHICLE, R_MIN, SAFETY_M).one_turn_each_allows
        gaps = np.hypot(*(starts[:, None, :2] - starts[None, :, :2]).transpose(2, 0, 1))
        assert gaps[np.triu_indices(n, 1)].min() >= SAFETY_M
        radius = np.hypot(starts[:, 0], starts[:, 1])
        bearing = np.degrees(np.arctan2(starts[:, 1], starts[:, 0]))
        assert ((radius >= 20000.0) & (radius <= 22000.0)).all()
        assert (np.abs(bearing) <= 10.0).all()
    again = separable_starts(n, np.random.default_rng(11), SPEED, R_MIN, SAFETY_M,
                             bearing_range_deg=(-10, 10))
    np.testing.assert_array_equal(again, separable_starts(
        n, np.random.default_rng(11), SPEED, R_MIN, SAFETY_M, bearing_range_deg=(-10, 10)))


def test_the_rule_is_what_separates_the_two_scenarios():
    # Without it, most 16-UAV teams in a 20 deg sector start where no plan keeps 500 m (the
    # bound proves it); with it, none.
    rng = np.random.default_rng(5)
    plain = [random_starts(16, rng, bearing_range_deg=(-10, 10)) for _ in range(10)]
    ruled_out = [start_separation_bound_m(s, SPEED, R_MIN)[np.triu_indices(16, 1)].min()
                 < SAFETY_M for s in plain]
    assert sum(ruled_out) >= 7
    separable = [separable_starts(16, rng, SPEED, R_MIN, SAFETY_M, (-10, 10)) for _ in range(3)]
    assert not any(start_verdict(s, VEHICLE, R_MIN, SAFETY_M).ruled_out_for_any_plan
                   for s in separable)


def test_a_sector_too_narrow_for_the_rule_is_refused_by_name():
    config = make_config(scenario="random_separable", n_uavs=16,
                                   random_bearing_range_deg=(-1.0, 1.0))
    with pytest.raises(ValueError, match="scenario's start rule"):
        draw_scenario(config, np.random.default_rng(0))


@pytest.mark.parametrize(("task", "trials"), [("crowded-n8-v4", 4), ("crowded-n16-v4", 2),
                                               ("crowded-n16-v5", 2), ("crowded-n16-v6", 2)])
def test_separable_task_plans_keep_every_pair_the_safety_distance(task, trials):
    # The reduced form of docs/results/crowded_trials/crowded_trials.md's v4, v5 and v6 rows (every
    # trial's plan
    # keeps 500 m); the whole 100 trials are the slow test below.
    _assert_plans_keep_500_m(task, list(get_task(task).eval_seeds)[:trials])


@pytest.mark.slow
@pytest.mark.parametrize("task", ["crowded-n8-v4", "crowded-n16-v4", "crowded-n16-v5",
                                  "crowded-n16-v6"])
def test_separable_task_plans_keep_every_pair_the_safety_distance_in_every_trial(task):
    _assert_plans_keep_500_m(task, list(get_task(task).eval_seeds))


def _assert_plans_keep_500_m(task: str, seeds: list[int]) -> None:
    config = make_config(task=task, plant="point_mass")
    for seed in seeds:
        scenario = draw_scenario(config, np.random.default_rng(seed).spawn(1)[0].spawn(3)[0])
        plan = plan_for(config, scenario)
        assert pairwise_closest_m(plan)[0].min() >= SAFETY_M, (task, seed)
        for u in plan.uavs:  # a plan to the slots from the starts, lengths equal
            np.testing.assert_allclose(u.path.start, u.start)
            assert u.path.end[:2] == pytest.approx(u.slot[:2], abs=1e-6)
        assert plan.length_spread_m <= config.planner.length_tolerance_m
