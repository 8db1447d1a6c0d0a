"""Planned separation (``planning/separation.py``) against a brute-force sweep, and the
planner's deconfliction: never changes a plan without a conflict, keeps lengths equal, and
takes conflicts away."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from uav_coop_env.common.atmosphere import GRAVITY_MPS2
from uav_coop_env.planning.separation import planned_separation
from uav_coop_env.sim.plan_pool import draw_scenario, plan_for
from uav_coop_env.tasks import get_task, make_config


def _configs():
    off = make_config(task="random-v0", plant="point_mass")
    on = make_config(task="random-v0", plant="point_mass",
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
    # Measured on 1,000 plans in docs/results/planned_separation/planned_separation.md; here a
    # reduced floor.
    assert (after < 500).sum() <= 0.5 * (before < 500).sum()


def _crowded(n_plans, first_seed=8100):
    off = make_config(task="crowded-n8-v0", plant="point_mass")
    on = make_config(task="crowded-n8-v1", plant="point_mass")
    assert on.planner.deconflict and not off.planner.deconflict
    return off, on, [_scenario(off, first_seed + k) for k in range(n_plans)]


def test_batched_positions_equal_each_path_sampled_on_its_own():
    from uav_coop_env.planning.separation import _positions

    _, on, scenarios = _crowded(6, first_seed=8200)
    legs_seen = 0
    for scenario in scenarios:
        paths = list(plan_for(on, scenario).reference_paths)
        legs_seen += sum(len(p.segments) == 3 for p in paths)
        lengths = np.array([p.length for p in paths])
        arc = np.linspace(0.0, 1.0, 301)[None, :] * lengths[:, None]
        x, z = _positions(paths, arc)
        for i, path in enumerate(paths):
            xr, zr, _, _ = path.sample(arc[i])
            np.testing.assert_allclose(x[i], xr, atol=1e-6)
            np.testing.assert_allclose(z[i], zr, atol=1e-6)
    assert legs_seen > 0  # departure legs (three Dubins paths) covered too


def _escape_brute_force(p, q, speed, radius, horizon=30.0, dt=0.05):
    """Largest closest approach of two UAVs over constant turns, by stepping headings."""
    best = 0.0
    for ki in np.linspace(-1, 1, 7) / radius:
        for kj in np.linspace(-1, 1, 7) / radius:
            a, b = np.array(p, float), np.array(q, float)
            closest = np.hypot(*(a[:2] - b[:2]))
            for _ in range(int(horizon / dt)):
                for pose, k in ((a, ki), (b, kj)):  # midpoint heading: second order
                    mid = pose[2] + 0.5 * speed * k * dt
                    pose[:2] += speed * dt * np.array([np.cos(mid), np.sin(mid)])
                    pose[2] += speed * k * dt
                closest = min(closest, np.hypot(*(a[:2] - b[:2])))
            best = max(best, closest)
    return best


def _check_head_on_and_side_by_side(pair_separation, v, r):
    """Closed forms for a function of (starts, speed, radius) -> (N, N) separations: two
    UAVs head-on 600 m apart meet in 3 s, far too soon for any turn to open the gap (nothing
    flown at 100 m/s keeps them 500 m apart); side by side on parallel tracks, flying
    straight keeps the 600 m, and nothing keeps more at t = 0."""
    head_on = pair_separation(np.array([[0.0, 0.0, 0.0], [600.0, 0.0, np.pi]]), v, r)
    assert head_on[0, 1] < 500.0 and head_on[0, 0] == np.inf
    parallel = pair_separation(np.array([[0.0, 0.0, 0.0], [0.0, 600.0, 0.0]]), v, r)
    assert parallel[0, 1] == pytest.approx(600.0)


def test_start_escape_against_closed_form_and_brute_force():
    from uav_coop_env.planning.separation import start_escape_m

    v, r = 100.0, 1000.0
    _check_head_on_and_side_by_side(start_escape_m, v, r)
    rng = np.random.default_rng(5)
    for _ in range(3):
        p = (0.0, 0.0, rng.uniform(0, 2 * np.pi))
        q = (*(rng.uniform(500, 900) * np.array([1.0, 0.0])), rng.uniform(0, 2 * np.pi))
        got = start_escape_m(np.array([p, q]), v, r)[0, 1]
        # 0.5 s samples against 0.05 s steps: within the distance closed in 0.25 s at 2 V0.
        assert got == pytest.approx(_escape_brute_force(p, q, v, r), abs=50.0)


def test_start_escape_flies_its_straight_option_at_any_radius():
    # At 1200 m with 7 levels, linspace's middle curvature is -1e-19, not 0: an arc of that
    # curvature does not move, so a UAV "flying straight" stayed at its start and this pair
    # (from crowded-n8-v0) seemed to keep 1,082 m instead of the 451 m its turns give.
    from uav_coop_env.planning.separation import start_escape_m

    p, q = (21003.68, 2433.05, 4.0626), (20480.20, 1332.37, 1.6084)
    got = start_escape_m(np.array([p, q]), 100.0, 1200.0)[0, 1]
    assert got == pytest.approx(_escape_brute_force(p, q, 100.0, 1200.0), abs=50.0)
    assert got < 500.0


def _fly_controls(start, speed, curvature, dt):
    """Poses ``(T + 1, 3)`` of a UAV holding curvature ``curvature[k]`` over step k (exact
    arcs, so any piecewise-constant turn schedule is flown without integration error)."""
    from uav_coop_env.geometry.dubins_path import advance_pose

    poses = [np.asarray(start, dtype=float)]
    for k in curvature:
        x, z, psi = advance_pose(*poses[-1], speed * dt, k)
        poses.append(np.array([float(x), float(z), float(psi)]))
    return np.array(poses)


def test_start_separation_bound_holds_for_any_turns_and_rules_out_closing_pairs():
    from uav_coop_env.planning.separation import start_escape_m, start_separation_bound_m

    v, r, dt = 100.0, 1000.0, 0.5
    steps = 60  # the bound's 30 s window in its own 0.5 s samples
    _check_head_on_and_side_by_side(start_separation_bound_m, v, r)  # exact side by side
    rng = np.random.default_rng(17)
    for _ in range(12):
        p = (0.0, 0.0, rng.uniform(0, 2 * np.pi))
        q = (*(rng.uniform(400, 1500) * np.array([1.0, 0.0])), rng.uniform(0, 2 * np.pi))
        bound = start_separation_bound_m(np.array([p, q]), v, r)[0, 1]
        # It is an upper bound on what constant turns keep (the same samples) ...
        assert start_escape_m(np.array([p, q]), v, r)[0, 1] <= bound + 1e-9
        # ... and on what any turn schedule keeps: random switching, bang-bang and holds.
        for trial in range(40):
            if trial % 2:
                sched = rng.uniform(-1, 1, (2, steps)) / r
            else:
                hold = rng.integers(1, 20)
                sched = np.repeat(rng.choice([-1.0, 0.0, 1.0], (2, steps // hold + 1)) / r,
                                  hold, axis=1)[:, :steps]
            a, b = _fly_controls(p, v, sched[0], dt), _fly_controls(q, v, sched[1], dt)
            assert np.hypot(*(a[:, :2] - b[:, :2]).T).min() <= bound + 1e-6


def test_deconflicted_crowded_plans_keep_equal_lengths_and_well_formed_legs():
    off, on, scenarios = _crowded(10)
    cfg = on.planner
    v0 = cfg.nominal_speed_mps
    for scenario in scenarios:
        p0, p1 = plan_for(off, scenario), plan_for(on, scenario)
        assert p1.length_spread_m <= max(cfg.length_tolerance_m, p0.length_spread_m)
        legs = [u.path.segments[0] for u in p1.uavs if len(u.path.segments) == 3]
        if legs:  # every UAV has one, all of one of the configured durations
            assert len(legs) == len(p1.uavs)
            assert len({round(leg.length, 6) for leg in legs}) == 1
            assert min(abs(legs[0].length - v0 * d) for d in cfg.deconflict_departure_s) < 1e-6
            for leg in legs:  # a constant turn at R_min or a line
                assert sum(v > 0 for v in leg.segment_lengths) == 1
                assert leg.radius == cfg.min_turn_radius_m
        for u in p1.uavs:
            np.testing.assert_allclose(u.path.start, u.start)
            assert u.path.end[:2] == pytest.approx(u.slot[:2], abs=1e-6)


def test_deconfliction_clears_most_crowded_conflicts_the_starts_allow():
    # Measured on 1,000 plans per team size in
    # docs/results/planned_separation/planned_separation.md (N = 8:
    # 5.7 % of the paper's plans >= 500 m, 48.6 % deconflicted, 85.7 % of those whose starts
    # allow it); here a reduced version.
    from uav_coop_env.planning.separation import pairwise_closest_m, start_escape_m

    off, on, scenarios = _crowded(12)
    vehicle = on.vehicle
    tightest = vehicle.tightest_turn_radius_m
    clear_off = clear_on = allowed = clear_allowed = 0
    for scenario in scenarios:
        p0, p1 = plan_for(off, scenario), plan_for(on, scenario)
        clear_off += pairwise_closest_m(p0)[0].min() >= 500.0
        closest = pairwise_closest_m(p1)[0]
        clear_on += closest.min() >= 500.0
        starts = np.array([u.start for u in p1.uavs])
        if (start_escape_m(starts, vehicle.nominal_speed_mps, tightest) >= 500.0).all():
            allowed += 1
            clear_allowed += closest.min() >= 500.0
    assert clear_on >= clear_off + 3
    assert allowed >= 4 and clear_allowed >= 0.7 * allowed


def _jointly_brute_force(starts, speed, radius, distance, levels=3, horizon=30.0):
    """Every combination of constant turns, each pair's distance stepped finely."""
    import itertools

    from uav_coop_env.geometry.dubins_path import advance_pose

    t = np.arange(0.0, horizon + 0.1, 0.1)
    kappa = np.linspace(-1, 1, levels) / radius
    x, z, _ = advance_pose(starts[:, 0, None, None], starts[:, 1, None, None],
                           starts[:, 2, None, None], speed * t[None, None, :],
                           kappa[None, :, None])
    n = len(starts)
    for combo in itertools.product(range(levels), repeat=n):
        px, pz = x[np.arange(n), combo], z[np.arange(n), combo]
        d = np.hypot(px[:, None] - px[None], pz[:, None] - pz[None]).min(axis=-1)
        if (d[np.triu_indices(n, 1)] >= distance).all():
            return True
    return False


def test_starts_jointly_allow_against_every_combination():
    from uav_coop_env.planning.separation import start_escape_m, starts_jointly_allow

    rng = np.random.default_rng(11)
    seen = {True: 0, False: 0}
    for _ in range(40):
        n = int(rng.integers(3, 6))
        starts = np.column_stack([rng.uniform(0, 2500, n), rng.uniform(0, 1500, n),
                                  rng.uniform(0, 2 * np.pi, n)])
        got = starts_jointly_allow(starts, 100.0, 1200.0, 500.0)
        # Sampled at 0.5 s against 0.1 s: a verdict may differ only at the boundary.
        if got != _jointly_brute_force(starts, 100.0, 1200.0, 500.0):
            assert (starts_jointly_allow(starts, 100.0, 1200.0, 470.0)
                    and not starts_jointly_allow(starts, 100.0, 1200.0, 530.0))
        seen[got] += 1
        if got:  # one turn each keeps every pair apart, so each pair alone can be kept apart
            assert (start_escape_m(starts, 100.0, 1200.0, levels=3) >= 500.0).all()
    assert min(seen.values()) >= 5  # both verdicts covered


def test_exhaustive_departures_keep_500_m_wherever_one_turn_each_allows_it():
    # docs/results/planned_separation/planned_separation.md, N = 8: with
    # deconflict_departure_search=
    # "exhaustive" and deconflict_clear_m=0, every plan whose starts allow 500 m jointly (one
    # left, straight or right at R_min per UAV) keeps 500 m; the greedy legs of v1 do not.
    # A reduced version on scenarios of crowded-n8 where the v1 legs fall short.
    from uav_coop_env.planning.separation import pairwise_closest_m, starts_jointly_allow

    off = make_config(task="crowded-n8-v0", plant="point_mass")
    v1 = make_config(task="crowded-n8-v1", plant="point_mass")
    exhaustive = make_config(task="crowded-n8-v1", plant="point_mass", planner={
        "deconflict": True, "deconflict_departure_search": "exhaustive",
        "deconflict_clear_m": 0.0})
    r_min = v1.planner.min_turn_radius_m
    better = 0
    for seed in (5_000_051, 5_000_261, 5_000_188, 5_000_042, 5_000_007):
        scenario = draw_scenario(off, np.random.default_rng(seed).spawn(3)[0])
        closest_v1 = pairwise_closest_m(plan_for(v1, scenario))[0].min()
        plan = plan_for(exhaustive, scenario)
        closest = pairwise_closest_m(plan)[0].min()
        if starts_jointly_allow(scenario.starts, v1.vehicle.nominal_speed_mps, r_min, 500.0):
            assert closest >= 500.0, seed
        better += closest > closest_v1 + 1.0
        for u in plan.uavs:  # still a plan to the slots from the starts, lengths equal
            np.testing.assert_allclose(u.path.start, u.start)
            assert u.path.end[:2] == pytest.approx(u.slot[:2], abs=1e-6)
        assert plan.length_spread_m <= max(v1.planner.length_tolerance_m,
                                           plan_for(off, scenario).length_spread_m)
    assert better >= 2


def test_joint_choice_finds_a_combination_wherever_one_exists():
    import itertools

    from uav_coop_env.planning.separation import joint_choice

    rng = np.random.default_rng(23)
    seen = {True: 0, False: 0}
    for _ in range(60):
        n, levels = int(rng.integers(2, 7)), 3
        keeps = rng.random((n, n, levels, levels)) < rng.uniform(0.5, 0.9)
        keeps = keeps & keeps.transpose(1, 0, 3, 2)  # a pair's verdict, either way round
        preferred = rng.integers(0, levels, n)
        got = joint_choice(keeps, preferred=preferred)
        valid = [c for c in itertools.product(range(levels), repeat=n)
                 if all(keeps[i, j, c[i], c[j]] for i in range(n) for j in range(i + 1, n))]
        assert (got is not None) == bool(valid)
        if got is not None:
            assert tuple(int(v) for v in got) in valid
            if tuple(int(v) for v in preferred) in valid:  # tried first, so kept
                assert tuple(int(v) for v in got) == tuple(int(v) for v in preferred)
        seen[got is not None] += 1
    assert min(seen.values()) >= 10  # both verdicts covered


def test_joint_departures_clear_n16_plans_the_v1_search_leaves_in_conflict():
    # docs/results/planned_separation/planned_separation.md, N = 16: of the scenarios whose starts
    # allow 500 m
    # with one departure turn per UAV, the "joint" search (crowded-n16-v2) clears far more
    # than v1. A reduced version: three such scenarios, each in conflict under v1.
    from uav_coop_env.planning.separation import pairwise_closest_m, starts_jointly_allow

    v1 = make_config(task="crowded-n16-v1", plant="point_mass")
    v2 = make_config(task="crowded-n16-v2", plant="point_mass")
    assert v2.planner.deconflict_departure_search == "joint"
    for seed in (5_000_309, 5_000_627, 5_000_665):
        scenario = draw_scenario(v1, np.random.default_rng(seed).spawn(3)[0])
        assert starts_jointly_allow(scenario.starts, v1.vehicle.nominal_speed_mps,
                                    v1.planner.min_turn_radius_m, 500.0)
        assert pairwise_closest_m(plan_for(v1, scenario))[0].min() < 500.0
        plan = plan_for(v2, scenario)
        assert pairwise_closest_m(plan)[0].min() >= 500.0, seed
        for u in plan.uavs:  # still a plan to the slots from the starts, lengths equal
            np.testing.assert_allclose(u.path.start, u.start)
            assert u.path.end[:2] == pytest.approx(u.slot[:2], abs=1e-6)
        assert plan.length_spread_m <= v1.planner.length_tolerance_m


def test_what_the_crowded_tasks_trials_starts_rule_out():
    # docs/tasks.md's crowded cards: of each task's 100 evaluation trials, how many the
    # bound proves out for any flight at V0 (turns up to the vehicle's tightest) and for any
    # plan (no tighter than R_min), and how many one constant turn per UAV allows. Trial k's
    # scenario is drawn as the env's reset draws it.
    from uav_coop_env.planning.separation import (
        start_separation_bound_m,
        start_verdict,
        starts_jointly_allow,
    )
    from uav_coop_env.tasks import get_task

    # (proven out for any flight, for any plan, one turn each allows, the bound rules out
    # 100 m, 50 m): docs/results/crowded_trials/crowded_trials.md.
    published = {"crowded-n8-v2": (41, 44, 46, 0, 0), "crowded-n16-v2": (85, 90, 5, 4, 0),
                 "crowded-n8-v3": (48, 49, 46, 0, 0), "crowded-n16-v3": (93, 94, 3, 1, 0),
                 "crowded-n8-v4": (0, 0, 100, 0, 0), "crowded-n16-v4": (0, 0, 100, 0, 0),
                 "crowded-n16-v5": (0, 0, 100, 0, 0), "crowded-n16-v6": (0, 0, 100, 0, 0)}
    for task, expected in published.items():
        config = make_config(task=task, plant="point_mass")
        speed, r_min = config.vehicle.nominal_speed_mps, config.planner.min_turn_radius_m
        counts = np.zeros(5, dtype=int)
        for k, seed in enumerate(get_task(task).eval_seeds):
            episode_rng = np.random.default_rng(seed).spawn(1)[0]  # as ParallelEnv.reset
            starts = draw_scenario(config, episode_rng.spawn(3)[0]).starts
            verdict = start_verdict(starts, config.vehicle, r_min, 500.0)
            bound = verdict.bound_for_any_plan_m
            counts += (verdict.ruled_out_for_any_flight, verdict.ruled_out_for_any_plan,
                       verdict.one_turn_each_allows, bound < 100.0, bound < 50.0)
            if k % 25 == 0:  # the verdict is the two functions it composes
                tightest = speed ** 2 / (GRAVITY_MPS2 * config.vehicle.max_overload)
                assert verdict.ruled_out_for_any_flight == bool(
                    (start_separation_bound_m(starts, speed, tightest) < 500.0).any())
                assert bound == start_separation_bound_m(starts, speed, r_min).min()
                assert verdict.one_turn_each_allows == (bound >= 500.0 and starts_jointly_allow(
                    starts, speed, r_min, 500.0))
        assert tuple(counts) == expected, task


def test_max_min_choice_against_every_combination():
    import itertools

    from uav_coop_env.planning.separation import joint_choice, max_min_choice

    rng = np.random.default_rng(31)
    for _ in range(40):
        n, levels = int(rng.integers(2, 7)), 3
        closest = rng.uniform(0.0, 800.0, (n, n, levels, levels))
        closest = np.minimum(closest, closest.transpose(1, 0, 3, 2))  # either way round
        cap = 500.0
        preferred = rng.integers(0, levels, n)
        got, kept = max_min_choice(closest, cap, preferred)
        worst = [min(min(closest[i, j, c[i], c[j]] for i in range(n) for j in range(i + 1, n)),
                     cap) for c in itertools.product(range(levels), repeat=n)]
        assert kept == pytest.approx(max(worst))
        assert min(min(closest[i, j, got[i], got[j]] for i in range(n)
                       for j in range(i + 1, n)), cap) == pytest.approx(kept)
    # A capped search gives up rather than run on: None although a combination exists,
    # and max_min_choice then keeps what it found, no more than the most.
    keeps = np.ones((6, 6, 3, 3), dtype=bool)
    assert joint_choice(keeps) is not None and joint_choice(keeps, max_nodes=2) is None
    for bad in (0, -3, 2.5, True):  # a cap that could visit nothing is a mistake, named
        with pytest.raises(ValueError, match="max_nodes"):
            joint_choice(keeps, max_nodes=bad)
    capped, kept_capped = max_min_choice(closest, 500.0, max_nodes=1)
    assert kept_capped <= max_min_choice(closest, 500.0)[1]
    n = closest.shape[0]
    assert min(closest[i, j, capped[i], capped[j]] for i in range(n)
               for j in range(i + 1, n)) >= kept_capped


@pytest.mark.parametrize(("task", "seed", "summed_m"), [
    # docs/results/crowded_trials/crowded_trials.md: 43 m summed
    ("crowded-n8-v2", 2_850_073, 43.0),
    ("crowded-n16-v2", 2_950_041, 4.0),   # 4 m summed
])
def test_worst_first_lifts_the_pair_the_summed_objective_leaves_inside_collision(
        task, seed, summed_m):
    # docs/results/crowded_trials/crowded_trials.md: the summed objective plans a pair within the
    # 50 m
    # collision distance where the bound allows far more; putting the worst pair first
    # (the v3 tasks' planner) keeps every pair at least 75 m apart on the same starts.
    from uav_coop_env.planning.separation import pairwise_closest_m, start_verdict

    summed = make_config(task=task, plant="point_mass")
    planner = dataclasses.replace(summed.planner, deconflict_departure_search="joint",
                                  deconflict_objective="worst-first")
    worst_first = dataclasses.replace(summed, planner=planner)
    scenario = draw_scenario(summed, np.random.default_rng(seed).spawn(1)[0].spawn(3)[0])
    assert start_verdict(scenario.starts, summed.vehicle, summed.planner.min_turn_radius_m,
                         500.0).bound_for_any_plan_m >= 100.0
    before = pairwise_closest_m(plan_for(summed, scenario))[0].min()
    assert before == pytest.approx(summed_m, abs=1.0)
    plan = plan_for(worst_first, scenario)
    assert pairwise_closest_m(plan)[0].min() >= 75.0
    for u in plan.uavs:  # still a plan to the slots from the starts, lengths equal
        np.testing.assert_allclose(u.path.start, u.start)
        assert u.path.end[:2] == pytest.approx(u.slot[:2], abs=1e-6)
    assert plan.length_spread_m <= summed.planner.length_tolerance_m


@pytest.mark.parametrize(("task", "seed", "expect_m"), [
    # docs/results/crowded_trials/crowded_trials.md: on this v4 trial the worst-first search alone
    # stops at
    # 305 m, the summed search clears every pair; on this v2 trial the summed search leaves a
    # pair 4 m apart, the worst-first search keeps it at least 75 m.
    ("crowded-n16-v4", 2_480_022, 500.0),
    ("crowded-n16-v2", 2_950_041, 75.0),
])
def test_sum_then_worst_first_keeps_the_better_of_the_two_searches(task, seed, expect_m):
    from uav_coop_env.planning.separation import pairwise_closest_m

    base = make_config(task=task, plant="point_mass")
    scenario = draw_scenario(base, np.random.default_rng(seed).spawn(1)[0].spawn(3)[0])

    def closest(objective: str) -> float:
        planner = dataclasses.replace(base.planner, deconflict_departure_search="joint",
                                      deconflict_clear_m=0.0, deconflict_objective=objective)
        plan = plan_for(dataclasses.replace(base, planner=planner), scenario)
        return float(pairwise_closest_m(plan)[0].min())

    single = {objective: closest(objective) for objective in ("sum", "worst-first")}
    both = closest("sum-then-worst-first")
    assert min(single.values()) < expect_m <= max(single.values())  # the searches differ
    assert both == max(single.values()) >= expect_m


def test_a_retry_with_more_swaps_clears_a_plan_the_first_searches_leave_short():
    # docs/results/separable_separation/separable_separation.md: this N = 16 team of
    # random_separable (not an
    # evaluation seed) has starts that allow 500 m, and the v4 planner leaves a pair 350 m
    # apart; with deconflict_retry_swaps=192 (the v1 Table A2 tasks') the searches run
    # again with four times the swaps and the plan keeps 500 m.
    from uav_coop_env.planning import PlannerConfig
    from uav_coop_env.planning.separation import pairwise_closest_m, start_verdict

    first = make_config(task="crowded-n16-v4", plant="point_mass")
    retry = make_config(task="crowded-n16-v4", plant="point_mass",
                                  planner={"deconflict_retry_swaps": 192})
    scenario = draw_scenario(first, np.random.default_rng(8_000_113).spawn(3)[0])
    assert start_verdict(scenario.starts, first.vehicle, first.planner.min_turn_radius_m,
                         500.0).one_turn_each_allows
    before = pairwise_closest_m(plan_for(first, scenario))[0].min()
    plan = plan_for(retry, scenario)
    assert before == pytest.approx(350.3, abs=1.0)
    assert pairwise_closest_m(plan)[0].min() >= 500.0
    assert plan.length_spread_m <= first.planner.length_tolerance_m
    with pytest.raises(ValueError, match="deconflict_retry_swaps.*deconflict_swaps"):
        PlannerConfig(deconflict=True, deconflict_retry_swaps=48)


def test_a_retry_leaves_a_clear_plan_as_it_was():
    # A plan the first searches clear is never planned again: the same paths to the bit.
    task = "crowded-n8-v4"
    first = make_config(task=task, plant="point_mass")
    retry = make_config(task=task, plant="point_mass",
                                  planner={"deconflict_retry_swaps": 192})
    seed = get_task(task).eval_seed
    scenario = draw_scenario(first, np.random.default_rng(seed).spawn(1)[0].spawn(3)[0])
    a, b = plan_for(first, scenario), plan_for(retry, scenario)
    assert planned_separation(a).distance_m >= 500.0
    assert [u.slot_index for u in a.uavs] == [u.slot_index for u in b.uavs]
    assert [u.path.length for u in a.uavs] == [u.path.length for u in b.uavs]


def test_the_retry_on_departure_legs_of_its_own_clears_what_more_swaps_alone_do_not():
    # docs/results/separable_separation/separable_separation.md: on this N = 16 team of
    # random_separable (not an
    # evaluation seed) the retry with the first search's legs (10-30 s) still leaves a pair
    # 417 m apart; crowded-n16-v5's retry, on legs of 5-60 s, keeps every pair 500 m apart.
    from uav_coop_env.planning import PlannerConfig

    config = make_config(task="crowded-n16-v5", plant="point_mass")
    assert config.planner.deconflict_retry_departure_s == (5.0, 10.0, 15.0, 20.0, 30.0, 45.0,
                                                           60.0)
    scenario = draw_scenario(config, np.random.default_rng(8_001_242).spawn(3)[0])
    plan = plan_for(config, scenario)
    assert planned_separation(plan).distance_m >= 500.0
    assert plan.length_spread_m <= config.planner.length_tolerance_m
    for u in plan.uavs:  # still a plan to the slots from the starts
        np.testing.assert_allclose(u.path.start, u.start)
        assert u.path.end[:2] == pytest.approx(u.slot[:2], abs=1e-6)
    with pytest.raises(ValueError, match="deconflict_retry_departure_s needs"):
        PlannerConfig(deconflict=True, deconflict_retry_departure_s=(60.0,))
    with pytest.raises(ValueError, match="deconflict_retry_departure_s must be"):
        PlannerConfig(deconflict=True, deconflict_retry_swaps=192,
                      deconflict_retry_departure_s=(0.0,))


def test_the_retry_on_finer_legs_clears_the_plans_v5_leaves_short():
    # docs/results/separable_separation/separable_separation.md: on this N = 16 team
    # crowded-n16-v5's planner
    # keeps its closest pair 483 m apart; crowded-n16-v6's retry, on legs every 2.5-7.5 s
    # from 5 to 60 s, keeps every pair 500 m apart (509 m) on a plan to the slots.
    config = make_config(task="crowded-n16-v6", plant="point_mass")
    legs = config.planner.deconflict_retry_departure_s
    assert legs[0] == 5.0 and legs[-1] == 60.0 and max(np.diff(legs)) == 7.5
    assert len(legs) > len(make_config(
        task="crowded-n16-v5", plant="point_mass").planner.deconflict_retry_departure_s)
    scenario = draw_scenario(config, np.random.default_rng(8_002_152).spawn(3)[0])
    plan = plan_for(config, scenario)
    assert planned_separation(plan).distance_m >= 500.0
    assert plan.length_spread_m <= config.planner.length_tolerance_m
    assert sorted(u.slot_index for u in plan.uavs) == list(range(16))
    for u in plan.uavs:
        np.testing.assert_allclose(u.path.start, u.start)
        assert u.path.end[:2] == pytest.approx(u.slot[:2], abs=1e-6)
