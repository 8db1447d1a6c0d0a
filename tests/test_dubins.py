"""Dubins geometry against a brute-force oracle, numerical integration and invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.dubins_oracle import integrate_path, oracle_length
from uav_coop_env.geometry import dubins
from uav_coop_env.geometry.dubins import WORDS, shortest_lengths
from uav_coop_env.geometry.dubins_path import path_of_word, shortest_path


def _heading_error(a, b):
    return abs(math.remainder(a - b, 2 * math.pi))


def _assert_reaches(path, q1, pos_tol=1e-6, psi_tol=1e-9):
    x, z, psi = path.end
    assert math.hypot(x - q1[0], z - q1[1]) < pos_tol
    assert _heading_error(psi, q1[2]) < psi_tol


def _random_pairs(rng, m, spread):
    q0 = np.column_stack([rng.uniform(-spread, spread, (m, 2)), rng.uniform(-np.pi, np.pi, m)])
    q1 = np.column_stack([rng.uniform(-spread, spread, (m, 2)), rng.uniform(-np.pi, np.pi, m)])
    return q0, q1


# Hypothesis strategies: realistic scales (tens of km, radii 0.5-3 km) and near-degenerate ones.
coord = st.floats(-30000, 30000, allow_nan=False)
angle = st.floats(-4 * math.pi, 4 * math.pi, allow_nan=False)
pose = st.tuples(coord, coord, angle)
radius = st.floats(500.0, 3000.0)


# ----- brute-force oracle ---------------------------------------------------------------------
@pytest.mark.parametrize("spread", [1.5, 6.0])
def test_every_word_matches_root_finding_oracle(spread):
    """Each word's length equals the oracle's; the shortest equals the oracle's minimum."""
    rng = np.random.default_rng(7)
    q0, q1 = _random_pairs(rng, 40, spread)
    r = 1.0
    seg = dubins.word_segments(q0, q1, np.full(len(q0), r))
    lengths = seg.sum(axis=2)
    feasible_ccc = 0
    for m in range(len(q0)):
        oracle = {w: oracle_length(tuple(q0[m]), tuple(q1[m]), r, w) for w in WORDS}
        for k, w in enumerate(WORDS):
            if math.isinf(oracle[w]):
                assert math.isinf(lengths[k, m]), (w, m)
            else:
                assert lengths[k, m] == pytest.approx(oracle[w], abs=1e-7), (w, m)
        feasible_ccc += math.isfinite(oracle["RLR"]) + math.isfinite(oracle["LRL"])
        best, word = shortest_lengths(q0[m], q1[m], r)
        assert best[0] == pytest.approx(min(oracle.values()), abs=1e-7)
        assert all(best[0] <= v + 1e-9 for v in oracle.values())
        assert oracle[str(word[0])] == pytest.approx(best[0], abs=1e-7)
    if spread < 2:
        assert feasible_ccc > 10  # the close-range case really exercises CCC words


def test_segments_integrate_to_the_goal_pose():
    """RK4 integration of each word's curvature profile ends at q1 (independent of sample())."""
    rng = np.random.default_rng(3)
    q0, q1 = _random_pairs(rng, 12, 3000.0)
    for m in range(len(q0)):
        for w in WORDS:
            try:
                p = path_of_word(q0[m], q1[m], 1000.0, w)
            except ValueError:
                continue
            x, z, psi = integrate_path(p.start, p.word, p.segment_lengths, p.radius)
            assert math.hypot(x - q1[m, 0], z - q1[m, 1]) < 1e-6
            assert _heading_error(psi, q1[m, 2]) < 1e-9


# ----- properties ----------------------------------------------------------------------------

@given(pose, pose, radius)
def test_sampled_path_ends_at_goal(q0, q1, r):
    p = shortest_path(q0, q1, r)
    _assert_reaches(p, q1)
    assert p.length == pytest.approx(sum(p.segment_lengths), abs=0)
    assert np.isfinite(p.segment_lengths).all()



@given(pose, pose, radius)
def test_length_at_least_distance_and_not_absurd(q0, q1, r):
    p = shortest_path(q0, q1, r)
    d = math.hypot(q1[0] - q0[0], q1[1] - q0[1])
    # At the declared exactness: positions closer than 1e-10 R count as one point, so a goal
    # 1e-7 m "behind" the start is the start (found by hypothesis: q0 = (6e-8, 0, 0)).
    assert p.length >= d - 1e-6
    # Any pose pair is joined by a path no longer than d + 4*pi*R (two full turns at most,
    # e.g. turn to face the goal, fly straight, turn to the goal heading).
    assert p.length <= d + 4 * math.pi * r + 1e-6



@given(pose, pose, radius, st.floats(0.1, 10.0))
def test_length_scales_with_the_problem(q0, q1, r, k):
    p = shortest_path(q0, q1, r)
    scaled = shortest_path((k * q0[0], k * q0[1], q0[2]), (k * q1[0], k * q1[1], q1[2]), k * r)
    # abs: the declared 1e-6 m exactness (turns below 1e-10 rad snap to zero).
    assert scaled.length == pytest.approx(k * p.length, rel=1e-9, abs=1e-6)



@given(pose, pose, radius)
def test_mirror_and_reverse_symmetry(q0, q1, r):
    p = shortest_path(q0, q1, r)
    mirrored = shortest_path((q0[0], -q0[1], -q0[2]), (q1[0], -q1[1], -q1[2]), r)
    assert mirrored.length == pytest.approx(p.length, rel=1e-9, abs=1e-6)
    # Flying the path backwards: from q1 with reversed heading to q0 with reversed heading.
    back = shortest_path((q1[0], q1[1], q1[2] + math.pi), (q0[0], q0[1], q0[2] + math.pi), r)
    assert back.length == pytest.approx(p.length, rel=1e-9, abs=1e-6)


def test_mirror_swaps_turn_directions():
    q0, q1 = (0.0, 0.0, 0.3), (5000.0, 2000.0, 2.0)
    p = shortest_path(q0, q1, 1000.0)
    m = shortest_path((0.0, 0.0, -0.3), (5000.0, -2000.0, -2.0), 1000.0)
    assert m.word == p.word.translate(str.maketrans("LR", "RL"))


# ----- pydubins-style invariants and degenerate cases ----------------------------------------
def test_straight_line_is_the_distance():
    p = shortest_path((0.0, 0.0, 0.0), (7000.0, 0.0, 0.0), 1000.0)
    assert p.length == pytest.approx(7000.0, abs=1e-9)
    assert p.segment_lengths[0] == 0.0 and p.segment_lengths[2] == 0.0


def test_half_loop_is_pi_r():
    r = 1234.0
    p = shortest_path((0.0, 0.0, 0.0), (0.0, 2 * r, math.pi), r)
    assert p.length == pytest.approx(math.pi * r, abs=1e-9)
    assert p.word in ("LSL", "LRL")
    _assert_reaches(p, (0.0, 2 * r, math.pi))


def test_coincident_poses_give_zero_length():
    for psi in (0.0, 1.0, -2.5, 7.0):
        p = shortest_path((10.0, -5.0, psi), (10.0, -5.0, psi), 1000.0)
        assert p.length == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("q1", [(0.0, 0.0, math.pi), (0.0, 0.0, 1.0), (3000.0, 0.0, math.pi),
                                (0.0, 2000.0, 0.0), (0.0, 1e-7, 1e-7)])
def test_degenerate_pairs_are_finite_and_exact(q1):
    q0 = (0.0, 0.0, 0.0)
    p = shortest_path(q0, q1, 1000.0)
    assert np.isfinite(p.length)
    _assert_reaches(p, q1)
    lengths, words = shortest_lengths(np.array([q0] * 3), np.array([q1] * 3), 1000.0)
    assert np.isfinite(lengths).all() and (lengths == pytest.approx(p.length))


def test_turn_in_place_matches_oracle():
    """Same position, heading reversed: the hardest short-range case."""
    q0, q1 = (0.0, 0.0, 0.0), (0.0, 0.0, math.pi)
    p = shortest_path(q0, q1, 1.0)
    assert p.length == pytest.approx(min(oracle_length(q0, q1, 1.0, w) for w in WORDS), abs=1e-7)


# ----- batch, backends, paper rule -------------------------------------------------------------
def test_batched_equals_scalar_loop_and_backends_agree():
    rng = np.random.default_rng(11)
    q0, q1 = _random_pairs(rng, 400, 8000.0)
    radii = rng.uniform(500, 3000, 400)
    for words in ("all", "paper", ("LSL", "RSR")):
        fast, fast_w = shortest_lengths(q0, q1, radii, words, backend="numba")
        ref, ref_w = shortest_lengths(q0, q1, radii, words, backend="numpy")
        np.testing.assert_allclose(fast, ref, atol=1e-9, rtol=0)
        assert (fast_w == ref_w).all()
        for m in range(0, 400, 37):
            p = shortest_path(q0[m], q1[m], radii[m], words)
            assert p.length == pytest.approx(fast[m], abs=1e-9) and p.word == fast_w[m]


def test_radii_broadcast():
    rng = np.random.default_rng(0)
    q0, q1 = _random_pairs(rng, 5, 5000.0)
    a, _ = shortest_lengths(q0, q1, 1500.0)
    b, _ = shortest_lengths(q0, q1, np.full(5, 1500.0))
    np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("alpha", "beta", "word"), [
    (0.5, 2.0, "RSL"), (0.5, -2.0, "RSR"), (-0.5, 2.0, "LSL"), (-0.5, -2.0, "LSR"),
    (0.0, 0.1, "RSL"), (math.pi + 0.1, 0.1, "LSL"),
])
def test_paper_table1_rule(alpha, beta, word):
    # Start-goal line along +x, so alpha and beta are the headings themselves (Fig. 2).
    p = shortest_path((0.0, 0.0, alpha), (20000.0, 0.0, beta), 1000.0, words="paper")
    assert p.word == word
    _assert_reaches(p, (20000.0, 0.0, beta))


def test_paper_rule_on_rotated_frames():
    """The rule uses angles relative to the start-goal line, so it is rotation invariant."""
    rng = np.random.default_rng(5)
    q0, q1 = _random_pairs(rng, 300, 20000.0)
    base, words = shortest_lengths(q0, q1, 1000.0, words="paper")
    rot = 1.1
    c, s = math.cos(rot), math.sin(rot)

    def rotate(q):
        x, z = c * q[:, 0] - s * q[:, 1], s * q[:, 0] + c * q[:, 1]
        return np.column_stack([x, z, q[:, 2] + rot])

    turned, turned_words = shortest_lengths(rotate(q0), rotate(q1), 1000.0, words="paper")
    np.testing.assert_allclose(turned, base, atol=1e-6)
    assert (turned_words == words).all()
    assert set(words) <= set(dubins.CSC_WORDS)
    shortest, _ = shortest_lengths(q0, q1, 1000.0)
    assert (base >= shortest - 1e-9).all()


def test_paper_rule_falls_back_when_its_word_has_no_path():
    # Goal right beside the start: RSL's circles overlap, so the rule's word does not exist.
    p = shortest_path((0.0, 0.0, 0.5), (500.0, 0.0, 2.0), 1000.0, words="paper")
    assert p.word in dubins.CSC_WORDS
    _assert_reaches(p, (500.0, 0.0, 2.0))


# ----- sampling ------------------------------------------------------------------------------
def test_sample_is_arc_length_parametrised():
    p = shortest_path((0.0, 0.0, 1.0), (9000.0, -4000.0, -2.0), 1500.0)
    s = np.linspace(0.0, p.length, 20001)
    x, z, psi, kappa = p.sample(s)
    chord = np.hypot(np.diff(x), np.diff(z)).sum()
    assert chord == pytest.approx(p.length, rel=1e-7)
    # Heading is the integral of curvature.
    turned = np.sum(0.5 * (kappa[1:] + kappa[:-1]) * np.diff(s))
    assert psi[-1] - psi[0] == pytest.approx(turned, abs=1e-3)
    assert set(np.round(kappa * 1500.0, 12)) <= {-1.0, 0.0, 1.0}


def test_sample_extends_along_tangents():
    p = shortest_path((0.0, 0.0, 0.0), (5000.0, 3000.0, 1.0), 1000.0)
    x, z, psi, kappa = p.sample(np.array([-100.0, p.length + 250.0]))
    assert (x[0], z[0], psi[0], kappa[0]) == pytest.approx((-100.0, 0.0, 0.0, 0.0))
    ex, ez, epsi = p.end
    assert x[1] == pytest.approx(ex + 250.0 * math.cos(epsi))
    assert z[1] == pytest.approx(ez + 250.0 * math.sin(epsi))
    assert kappa[1] == 0.0


# ----- bad input ---------------------------------------------------------------------------
@pytest.mark.parametrize("r", [0.0, -5.0, float("nan"), float("inf")])
def test_bad_radius_raises(r):
    with pytest.raises(ValueError, match="radius"):
        shortest_path((0, 0, 0), (1, 1, 1), r)
    with pytest.raises(ValueError, match="radius"):
        shortest_lengths([(0, 0, 0)], [(1, 1, 1)], r)


def test_bad_poses_raise():
    with pytest.raises(ValueError, match="q0"):
        shortest_path((0, float("nan"), 0), (1, 1, 1), 1.0)
    with pytest.raises(ValueError, match="q1s.*row 1"):
        shortest_lengths([(0, 0, 0)] * 2, [(1, 1, 1), (1, 1, float("inf"))], 1.0)
    with pytest.raises(ValueError, match="shape"):
        shortest_lengths(np.zeros((3, 2)), np.zeros((3, 2)), 1.0)
    with pytest.raises(ValueError, match="same shape"):
        shortest_lengths(np.zeros((3, 3)), np.zeros((2, 3)), 1.0)
    with pytest.raises(ValueError, match="radius"):
        shortest_lengths(np.zeros((3, 3)), np.ones((3, 3)), [1.0, 2.0])
    with pytest.raises(TypeError):
        shortest_path("abc", (1, 1, 1), 1.0)


def test_bad_words_raise():
    with pytest.raises(ValueError, match="words"):
        shortest_lengths([(0, 0, 0)], [(1, 1, 1)], 1.0, words="XYZ")
    with pytest.raises(ValueError, match="word"):
        path_of_word((0, 0, 0), (1, 1, 1), 1.0, "LLL")
    with pytest.raises(ValueError, match="backend"):
        shortest_lengths([(0, 0, 0)], [(1, 1, 1)], 1.0, backend="cuda")


def test_infeasible_word_raises():
    # Goal 100 km away: no CCC path exists.
    with pytest.raises(ValueError, match="RLR has no path"):
        path_of_word((0, 0, 0), (100000.0, 0, 0), 1000.0, "RLR")
