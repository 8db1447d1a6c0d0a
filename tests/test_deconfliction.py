"""Planned separation (``planning/separation.py``) against a brute-force sweep, and the
planner's deconfliction: never changes a plan without a conflict, keeps lengths equal, and
takes conflicts away."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uav_coop_env.env_config import EnvConfig
from uav_coop_env.plan_pool import draw_scenario, plan_for
from uav_coop_env.planning.separation import planned_separation


def _configs():
    off = EnvConfig.from_kwargs(task="random", plant="point_mass")
    on = EnvConfig.from_kwargs(task="random", plant="point_mass",
                               planner=dataclasses.replace(off.planner, deconflict=True))
    return off, on


def _scenario(config, seed):
    return draw_scenario(config, np.random.default_rng(seed).spawn(3)[0])


def _brute_force(plan, dt=0.05):
    """Min pairwise distance of the paths flown at the common pace, sampled finely."""
    t = np.arange(0.0, plan.arrival_time_s + dt, dt)
    pos = []
    for p in plan.reference_paths:
        x, z, _, _ = p.sample(np.minimum(t * p.length / plan.arrival_time_s, p.length))
        pos.append(np.stack([x, z], -1))
    pos = np.array(pos)
    n = len(pos)
    return min(np.linalg.norm(pos[i] - pos[j], axis=-1).min()
               for i in range(n) for j in range(i + 1, n))


@pytest.mark.parametrize("seed", [3, 11])
def test_planned_separation_matches_a_fine_sweep(seed):
    off, _ = _configs()
    plan = plan_for(off, _scenario(off, seed))
    got = planned_separation(plan)
    # 0.5 s samples of two UAVs closing at most 2 V0: within 100 m x 0.5 s / 2 of the sweep.
    assert got.distance_m == pytest.approx(_brute_force(plan), abs=50.0)
    i, j = got.pair
    assert 0 <= i < j < len(plan.uavs) and 0.0 <= got.time_s <= plan.arrival_time_s
    later = planned_separation(plan, after_s=20.0)
    assert later.time_s >= 20.0 and later.distance_m >= got.distance_m


def test_deconfliction_keeps_clear_plans_and_clears_conflicting_ones():
    off, on = _configs()
    before, after = [], []
    for seed in range(40):
        scenario = _scenario(off, 7000 + seed)
        p0, p1 = plan_for(off, scenario), plan_for(on, scenario)
        s0, s1 = planned_separation(p0).distance_m, planned_separation(p1).distance_m
        before.append(s0)
        after.append(s1)
        assert p1.length_spread_m <= max(off.planner.length_tolerance_m, p0.length_spread_m)
        if s0 >= off.planner.separation_m:  # no conflict: the very same plan
            assert p1.ring_rotation_rad == p0.ring_rotation_rad
            np.testing.assert_array_equal(p1.lengths_m, p0.lengths_m)
        else:
            assert s1 >= s0
    before, after = np.array(before), np.array(after)
    assert (before < 500).sum() >= 5  # the check has conflicts to work on
    # Measured on 1,000 plans in docs/results/planned_separation.md; here a reduced floor.
    assert (after < 500).sum() <= 0.5 * (before < 500).sum()
