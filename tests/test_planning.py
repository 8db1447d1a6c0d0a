"""The static cooperative planner: each step against brute force, the plan against geometry."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from uav_coop_env.geometry.dubins import CSC_WORDS, shortest_length_codes
from uav_coop_env.geometry.dubins_path import shortest_path
from uav_coop_env.planning import PlannerConfig, plan_cooperative
from uav_coop_env.planning.assignment import hungarian, min_variance_assignments
from uav_coop_env.planning.intermediate import min_variance_selection
from uav_coop_env.planning.radius import optimise_turn_radii
from uav_coop_env.planning.slots import (
    candidate_ring_radii,
    choose_terminal_slots,
    ring_slots,
    slot_candidates,
)
from uav_coop_env.sim.scenarios import paper_starts, random_starts


def _lengths(q0, q1, r, words="all"):
    return shortest_length_codes(q0, q1, r, words)[0]


# ----- slots ---------------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 4, 7])
def test_ring_slots_are_even_on_the_ring_and_face_the_centre(n):
    target = np.array([300.0, -200.0])
    slots = ring_slots(n, 2500.0, 0.4, target)
    rel = slots[:, :2] - target
    np.testing.assert_allclose(np.hypot(rel[:, 0], rel[:, 1]), 2500.0)
    bearings = np.arctan2(rel[:, 1], rel[:, 0])
    gaps = np.mod(np.diff(np.append(bearings, bearings[0] + 2 * np.pi)), 2 * np.pi)
    if n > 1:
        np.testing.assert_allclose(gaps, 2 * np.pi / n)
    heading = np.column_stack([np.cos(slots[:, 2]), np.sin(slots[:, 2])])
    np.testing.assert_allclose(np.sum(heading * -rel / 2500.0, axis=1), 1.0)


def test_slot_search_matches_brute_force():
    """Plain loops over rotations and permutations, with scalar shortest_path, agree."""
    starts = random_starts(3, np.random.default_rng(4), bearing_range_deg=(-120, 120))
    cfg = PlannerConfig(ring_rotation_step_deg=7.0)
    choice = choose_terminal_slots(starts, np.zeros(2), cfg)
    best = math.inf
    for rot in np.arange(0.0, 120.0 - 1e-9, 7.0):
        slots = ring_slots(3, cfg.terminal_radius_m, np.deg2rad(rot))
        for perm in itertools.permutations(range(3)):
            lens = [shortest_path(starts[i], slots[perm[i]], cfg.min_turn_radius_m).length
                    for i in range(3)]
            best = min(best, float(np.var(lens)))
    assert choice.variance_m2 == pytest.approx(best, rel=1e-9, abs=1e-6)
    np.testing.assert_allclose(np.var(choice.lengths_m), choice.variance_m2)


@pytest.mark.parametrize(("count", "separation_deg"), [(8, 5.0), (16, 5.0), (40, 3.0)])
def test_slot_alternatives_are_the_greedy_picks_of_the_brute_force_ranking(count,
                                                                           separation_deg):
    """The alternatives are the ring rotations ranked by their best assignment's length
    variance (plain loops over rotations and permutations), taken best first and skipping
    any within ``separation_deg`` of one already taken (modulo the 2 pi / N symmetry; the
    separations are off the 2 deg grid, so no gap sits on the boundary)."""
    n = 3
    starts = random_starts(n, np.random.default_rng(6), bearing_range_deg=(-150, 150))
    cfg = PlannerConfig(ring_rotation_step_deg=2.0)
    rotations = np.arange(0.0, 120.0 - 1e-9, 2.0)
    variances = []
    for rot in rotations:
        slots = ring_slots(n, cfg.terminal_radius_m, np.deg2rad(rot))
        variances.append(min(
            float(np.var([shortest_path(starts[i], slots[perm[i]], cfg.min_turn_radius_m).length
                          for i in range(n)])) for perm in itertools.permutations(range(n))))
    taken: list[float] = []
    for k in sorted(range(rotations.size), key=lambda k: variances[k]):
        gaps = [abs((n * (rotations[k] - t) + 180.0) % 360.0 - 180.0) / n for t in taken]
        if all(g >= separation_deg for g in gaps):
            taken.append(float(rotations[k]))
        if len(taken) == count:
            break
    got = slot_candidates(starts, np.zeros(2), cfg, count, separation_deg)
    np.testing.assert_allclose(np.degrees([c.rotation_rad for c in got]), taken, atol=1e-9)
    np.testing.assert_allclose([c.variance_m2 for c in got],
                               sorted(variances[int(round(t / 2.0))] for t in taken),
                               rtol=1e-9, atol=1e-6)


def test_annulus_search_never_worse_than_any_fixed_radius():
    starts = paper_starts()
    cfg = PlannerConfig(terminal_radius_range_m=(1500.0, 3000.0), terminal_radius_step_m=500.0)
    np.testing.assert_allclose(candidate_ring_radii(cfg), [1500, 2000, 2500, 3000])
    best = choose_terminal_slots(starts, np.zeros(2), cfg)
    assert best.ring_radius_m in (1500.0, 2000.0, 2500.0, 3000.0)
    for r in (1500.0, 2000.0, 2500.0, 3000.0):
        fixed = choose_terminal_slots(starts, np.zeros(2), PlannerConfig(terminal_radius_m=r))
        assert best.variance_m2 <= fixed.variance_m2 + 1e-9


# ----- assignment ----------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 5, 6])
def test_hungarian_is_optimal(n):
    rng = np.random.default_rng(n)
    for _ in range(20):
        cost = rng.uniform(0, 100, (n, n))
        perm = hungarian(cost)
        assert sorted(perm) == list(range(n))
        brute = min(sum(cost[i, p[i]] for i in range(n)) for p in itertools.permutations(range(n)))
        assert cost[np.arange(n), perm].sum() == pytest.approx(brute)


def _textbook_hungarian(cost):
    """The shortest-augmenting-path Hungarian method in its plain form (every column tested
    in every scan, branches on the comparisons), in Python."""
    n = cost.shape[0]
    u, v = [0.0] * (n + 1), [0.0] * (n + 1)
    owner, came_from = [0] * (n + 1), [0] * (n + 1)
    for row in range(1, n + 1):
        owner[0], col = row, 0
        min_reduced, visited = [math.inf] * (n + 1), [False] * (n + 1)
        while True:
            visited[col] = True
            r, delta, next_col = owner[col], math.inf, 0
            for j in range(1, n + 1):
                if not visited[j]:
                    reduced = float(cost[r - 1, j - 1]) - u[r] - v[j]
                    if reduced < min_reduced[j]:
                        min_reduced[j], came_from[j] = reduced, col
                    if min_reduced[j] < delta:
                        delta, next_col = min_reduced[j], j
            for j in range(n + 1):
                if visited[j]:
                    u[owner[j]] += delta
                    v[j] -= delta
                else:
                    min_reduced[j] -= delta
            col = next_col
            if owner[col] == 0:
                break
        while col != 0:
            owner[col] = owner[came_from[col]]
            col = came_from[col]
    result = [0] * n
    for j in range(1, n + 1):
        result[owner[j] - 1] = j - 1
    return result


def test_hungarian_equals_its_textbook_form_ties_included():
    """The compiled method (its scan over a list of unvisited columns, minima by selects)
    returns the plain form's assignment, also where several are optimal (small integer
    costs: many ties) and on the squared deviations the iterated search feeds it."""
    rng = np.random.default_rng(11)
    for trial in range(400):
        n = int(rng.integers(1, 13))
        if trial % 2:
            cost = rng.integers(0, 4, (n, n)).astype(float)
        else:
            cost = (rng.uniform(2000.0, 9000.0, (n, n)) - rng.uniform(2000.0, 9000.0)) ** 2
        assert hungarian(cost).tolist() == _textbook_hungarian(cost)


def test_exact_assignment_is_the_brute_force_optimum():
    rng = np.random.default_rng(2)
    lengths = rng.uniform(2e4, 3e4, (10, 5, 5))
    perms, variances = min_variance_assignments(lengths)
    for c in range(10):
        brute = min(np.var([lengths[c, i, p[i]] for i in range(5)])
                    for p in itertools.permutations(range(5)))
        assert variances[c] == pytest.approx(brute)
        assert np.var(lengths[c, np.arange(5), perms[c]]) == pytest.approx(variances[c])


def test_iterated_hungarian_beyond_exact_n_is_near_optimal():
    """N = 7 (above exact_max_n): it is a local search, so measure how often it is optimal."""
    rng = np.random.default_rng(0)
    all_perms = np.array(list(itertools.permutations(range(7))))
    ratios = []
    for _ in range(30):
        lengths = rng.uniform(2e4, 3e4, (7, 7))
        perms, variances = min_variance_assignments(lengths[None], exact_max_n=6)
        assert sorted(perms[0]) == list(range(7))
        optimum = lengths[np.arange(7), all_perms].var(axis=1).min()
        ratios.append(variances[0] / optimum)
    ratios = np.array(ratios)
    assert (ratios >= 1 - 1e-12).all()
    assert np.mean(ratios < 1 + 1e-9) >= 0.9
    assert ratios.max() < 1.2


def _iterated_without_shortcut(lengths, n_starts, max_passes=50):
    """The module doc's iteration written out plainly: every start runs to its fixed point
    (or the pass limit), with no early stop for starts that join an earlier one."""
    n = lengths.shape[0]
    flat = np.sort(lengths.ravel())
    best, best_var = np.arange(n), math.inf
    for k in range(n_starts):
        target = flat[(k * (flat.size - 1)) // max(n_starts - 1, 1)]
        perm = np.full(n, -1)
        for _ in range(max_passes):
            new = hungarian((lengths - target) ** 2)
            if (new == perm).all():
                break
            perm = new
            target = np.array([lengths[i, perm[i]] for i in range(n)]).mean()
        var = np.array([lengths[i, perm[i]] for i in range(n)]).var()
        if var < best_var:
            best, best_var = perm.copy(), var
    return best


def test_iterated_assignment_stops_early_only_where_the_result_is_the_same():
    """The compiled search stops a start that joins an earlier, converged one; on random,
    tied and nearly separable matrices (N = 7 to 19) it returns the plain iteration's
    assignment."""
    from uav_coop_env.planning.assignment import _iterated_assignment

    rng = np.random.default_rng(5)
    for trial in range(120):
        n = int(rng.integers(7, 20))
        if trial % 3 == 0:
            lengths = rng.uniform(2e4, 2.6e4, (n, n))
        elif trial % 3 == 1:
            lengths = rng.integers(0, 4, (n, n)).astype(float)  # many ties
        else:
            a, b = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
            lengths = 2e4 + 3e3 * np.abs(a[:, None] - b[None, :]) + rng.normal(0, 5, (n, n))
        for starts in (1, 8):
            np.testing.assert_array_equal(_iterated_assignment(lengths, starts),
                                          _iterated_without_shortcut(lengths, starts))


# ----- Eq. (4) selection ----------------------------------------------------------------------
@pytest.mark.parametrize(("n", "k"), [(1, 5), (2, 30), (3, 12), (4, 7)])
def test_min_variance_selection_is_exact(n, k):
    rng = np.random.default_rng(n * 100 + k)
    for trial in range(15):
        values = rng.uniform(0, 1000, (n, k))
        if trial % 3 == 0:
            values = np.round(values / 50) * 50  # many ties and duplicates
        picks, var = min_variance_selection(values)
        brute = min(np.var([values[i, c[i]] for i in range(n)])
                    for c in itertools.product(range(k), repeat=n))
        assert var == pytest.approx(brute, abs=1e-9)
        assert np.var(values[np.arange(n), picks]) == pytest.approx(var, abs=1e-12)


def test_min_variance_selection_ignores_a_large_common_offset():
    """Values near 3e4 m with sub-millimetre differences: centring prevents cancellation."""
    rng = np.random.default_rng(9)
    values = 29000.0 + rng.uniform(0, 1e-3, (4, 360))
    picks, var = min_variance_selection(values)
    picks_small, var_small = min_variance_selection(values - 29000.0)
    assert var == pytest.approx(var_small, rel=1e-6)
    np.testing.assert_array_equal(picks, picks_small)
    assert var < 1e-9  # 360 candidates per row over 1 mm: the picks nearly coincide


# ----- Eq. (3) radii -------------------------------------------------------------------------
def test_radius_step_equalises_at_the_smallest_radius():
    starts = paper_starts()
    cfg = PlannerConfig()
    choice = choose_terminal_slots(starts, np.zeros(2), cfg)
    goals = choice.goals
    radii, lengths = optimise_turn_radii(starts, goals, cfg)
    at_min = _lengths(starts, goals, cfg.min_turn_radius_m)
    target = at_min.max()
    assert radii[np.argmax(at_min)] == cfg.min_turn_radius_m
    assert (radii >= cfg.min_turn_radius_m).all() and (radii <= cfg.max_turn_radius_m).all()
    np.testing.assert_allclose(lengths, _lengths(starts, goals, radii))
    grid = np.arange(cfg.min_turn_radius_m, cfg.max_turn_radius_m + 1, 1.0)
    for i in range(4):
        curve = _lengths(np.repeat(starts[i:i + 1], grid.size, 0),
                         np.repeat(goals[i:i + 1], grid.size, 0), grid)
        if curve.max() >= target:
            # Reached: within L_max of maxL, and no radius 1 m smaller gets there.
            assert abs(lengths[i] - target) < cfg.length_tolerance_m
            assert (curve[grid < radii[i] - 1.0] < target).all()
        else:
            assert lengths[i] >= curve.max() - cfg.length_tolerance_m


# ----- the whole plan -------------------------------------------------------------------------
def _check_plan_geometry(plan, cfg, n):
    assert len(plan.uavs) == n
    assert sorted(u.slot_index for u in plan.uavs) == list(range(n))
    slots = ring_slots(n, plan.ring_radius_m, plan.ring_rotation_rad, plan.target)
    for u in plan.uavs:
        np.testing.assert_allclose(u.slot, slots[u.slot_index], atol=1e-9)
        x, z, psi = u.path.end
        assert math.hypot(x - u.slot[0], z - u.slot[1]) < 1e-6
        assert abs(math.remainder(psi - u.slot[2], 2 * math.pi)) < 1e-9
        # Heading at arrival points at the target centre.
        bearing = math.atan2(plan.target[1] - z, plan.target[0] - x)
        assert abs(math.remainder(psi - bearing, 2 * math.pi)) < 1e-9
        assert u.path.start == pytest.approx(u.start)
        assert cfg.min_turn_radius_m <= u.turn_radius_m <= cfg.max_turn_radius_m
        assert all(seg.radius == u.turn_radius_m for seg in u.path.segments)
        if cfg.words == "paper":
            assert set(u.path.words) <= set(CSC_WORDS)
    assert plan.arrival_time_s == pytest.approx(plan.lengths_m.max() / cfg.nominal_speed_mps)


def test_paper_scenario_plan_is_equal_length_to_a_micrometre():
    cfg = PlannerConfig()
    plan = plan_cooperative(paper_starts(), (0.0, 0.0), cfg)
    _check_plan_geometry(plan, cfg, 4)
    assert plan.length_spread_m < 1e-6
    spreads = plan.stage_spreads_m
    assert list(spreads) == ["slots", "radius", "intermediate_grid", "intermediate_refined"]
    # Each stage leaves the lengths at least as equal as the one before.
    values = list(spreads.values())
    assert all(b <= a + 1e-9 for a, b in itertools.pairwise(values))
    for u in plan.uavs:
        # The intermediate point is the midpoint of the direct (Eq. (3)) path.
        direct = shortest_path(u.start, u.slot, u.turn_radius_m)
        x, z, _, _ = direct.sample(np.array([0.5 * direct.length]))
        assert u.intermediate[:2] == pytest.approx((x[0], z[0]), abs=1e-6)
        assert u.path.segments[0].end[:2] == pytest.approx(u.intermediate[:2], abs=1e-6)


def test_paper_grid_only_and_paper_words():
    cfg = PlannerConfig(refine_intermediate_heading=False, words="paper")
    plan = plan_cooperative(paper_starts(), (0.0, 0.0), cfg)
    _check_plan_geometry(plan, cfg, 4)
    assert plan.length_spread_m == pytest.approx(plan.stage_spreads_m["intermediate_grid"])
    assert plan.length_spread_m < plan.stage_spreads_m["radius"]
    for u in plan.uavs:  # the 1-deg grid (or the path's own tangent) only
        on_grid = abs(math.remainder(math.degrees(u.intermediate[2]), 1.0)) < 1e-9
        direct = shortest_path(u.start, u.slot, u.turn_radius_m, "paper")
        tangent = direct.sample(np.array([0.5 * direct.length]))[2][0]
        assert on_grid or abs(math.remainder(u.intermediate[2] - tangent, 2 * math.pi)) < 1e-9


def test_without_intermediate_point_paths_are_single_dubins():
    cfg = PlannerConfig(use_intermediate_point=False)
    plan = plan_cooperative(paper_starts(), (0.0, 0.0), cfg)
    _check_plan_geometry(plan, cfg, 4)
    assert all(len(u.path.segments) == 1 and u.intermediate is None for u in plan.uavs)
    assert plan.length_spread_m == pytest.approx(plan.stage_spreads_m["radius"])


@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_random_plans_are_equal_length(n):
    cfg = PlannerConfig()
    for seed in range(4):
        starts = random_starts(n, np.random.default_rng(seed), bearing_range_deg=(-180, 180))
        plan = plan_cooperative(starts, (0.0, 0.0), cfg)
        _check_plan_geometry(plan, cfg, n)
        assert plan.length_spread_m < 1e-3


def test_plan_is_deterministic_and_ignores_rng():
    a = plan_cooperative(paper_starts())
    b = plan_cooperative(paper_starts(), rng=np.random.default_rng(123))
    np.testing.assert_array_equal(a.lengths_m, b.lengths_m)


# ----- validation ----------------------------------------------------------------------------
@pytest.mark.parametrize(("field", "value", "match"), [
    ("terminal_radius_m", -1.0, "terminal_radius_m"),
    ("max_turn_radius_m", 500.0, r"max_turn_radius_m must be in \[1200.0"),
    ("min_turn_radius_m", 0.0, "min_turn_radius_m"),
    ("words", "some", "words"),
    ("intermediate_heading_step_deg", 0.0, "intermediate_heading_step_deg"),
    ("terminal_radius_range_m", (3000.0, 1000.0), r"terminal_radius_range_m\[1\]"),
    ("exact_assignment_max_n", 9, "exact_assignment_max_n"),
])
def test_config_rejects_out_of_range(field, value, match):
    with pytest.raises(ValueError, match=match):
        PlannerConfig(**{field: value})


def test_config_from_dict_rejects_unknown_keys():
    assert PlannerConfig.from_dict({"words": "paper"}).words == "paper"
    with pytest.raises(ValueError, match="terminal_radius"):
        PlannerConfig.from_dict({"terminal_raduis_m": 2000.0})


def test_plan_rejects_bad_inputs():
    with pytest.raises(ValueError, match="starts"):
        plan_cooperative(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="starts"):
        plan_cooperative([[0.0, 0.0, float("nan")]])
    with pytest.raises(ValueError, match="target"):
        plan_cooperative(paper_starts(), target=(0.0, 0.0, 0.0))
    with pytest.raises(TypeError, match="config"):
        plan_cooperative(paper_starts(), config={"words": "all"})
    with pytest.raises(TypeError, match="rng"):
        plan_cooperative(paper_starts(), rng=42)


# ----- flyable arcs, separated starts, slot alternatives ------------------------------------------
def test_flyable_radius_is_the_level_turn_formula():
    from uav_coop_env.planning.radius import flyable_radius_m

    # n = V^2 / (g R): at 100 m/s and n = 1, R = 10^4 / 9.80665 m.
    assert flyable_radius_m(100.0, 1.0) == pytest.approx(1e4 / 9.80665, rel=1e-4)
    assert flyable_radius_m(105.7, 0.5) == pytest.approx(2 * 105.7**2 / 9.80665, rel=1e-4)


def test_planner_refuses_arcs_the_vehicle_cannot_fly():
    starts = paper_starts()
    literal = PlannerConfig.table2_literal()
    strict = PlannerConfig(min_turn_radius_m=1000.0, max_turn_radius_m=3000.0,
                           terminal_radius_m=2000.0)
    with pytest.raises(ValueError, match=r"needs n = 1\.\d+ > max_overload 1.*min_turn_radius_m"):
        plan_cooperative(starts, (0, 0), strict, design_wind_mps=5.7)
    plan = plan_cooperative(starts, (0, 0), literal, design_wind_mps=5.7)  # opted in
    assert min(u.turn_radius_m for u in plan.uavs) < 1139.0
    # The default is flyable at V0 plus the paper's wind, and every planned radius with it.
    default = plan_cooperative(starts, (0, 0), PlannerConfig(), design_wind_mps=5.7)
    assert min(u.turn_radius_m for u in default.uavs) >= 105.7**2 / 9.80665
    with pytest.raises(ValueError, match="max_overload"):
        plan_cooperative(starts, (0, 0), PlannerConfig(), design_wind_mps=30.0)


def test_random_starts_keep_the_safety_distance():
    for seed in range(200):
        starts = random_starts(8, np.random.default_rng(seed), min_separation_m=500.0)
        gaps = np.linalg.norm(starts[:, None, :2] - starts[None, :, :2], axis=-1)
        assert gaps[np.triu_indices(8, 1)].min() >= 500.0
        radius = np.hypot(starts[:, 0], starts[:, 1])
        assert ((radius >= 20000.0) & (radius <= 22000.0)).all()
    with pytest.raises(ValueError, match="could not place UAV"):
        random_starts(4, np.random.default_rng(0), distance_range_m=(100.0, 101.0),
                      bearing_range_deg=(0.0, 1.0), min_separation_m=500.0)


def test_random_plans_have_equal_lengths():
    """The slot alternatives close the cases where Eq. (3) and (4) cannot: every plan keeps
    its lengths within 1 m (the planner's tolerance), and among these 50 there are plans the
    paper's single slot choice leaves metres to kilometres apart."""
    from uav_coop_env.sim.config import EnvConfig
    from uav_coop_env.sim.plan_pool import draw_scenario, plan_for

    config = EnvConfig(scenario="random")
    single = EnvConfig(scenario="random", planner=PlannerConfig(slot_alternatives=1))
    spreads, singles = [], []
    for seed in range(50):
        scenario = draw_scenario(config, np.random.default_rng(seed))
        spreads.append(plan_for(config, scenario).length_spread_m)
        singles.append(plan_for(single, scenario).length_spread_m)
    assert max(spreads) <= 1.0
    assert np.all(np.array(spreads) <= np.array(singles) + 1e-9)
    assert sum(s > 1.0 for s in singles) >= 1
