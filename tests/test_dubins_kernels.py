"""The compiled Dubins kernels that planning uses against the code they replaced, to the bit:
a plan must not move with the kernel that computed it.

- ``exact_word_segments`` against the numpy ``word_segments`` (the paths a plan keeps);
- the batched length kernels (every start to every slot, a radius grid, the split lengths
  through an intermediate point) against ``shortest_length_codes`` pair by pair.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env.geometry.dubins import (
    WORDS,
    all_pairs_lengths,
    radius_grid_lengths,
    shortest_length_codes,
    word_segments,
    word_segments_compiled,
)
from uav_coop_env.planning.intermediate import split_lengths, split_lengths_by_pairs

WORD_CHOICES = ["all", "paper", ("LSL", "RSR", "RLR")]


def _poses(rng, m, scale):
    return np.column_stack([rng.uniform(-scale, scale, m), rng.uniform(-scale, scale, m),
                            rng.uniform(-8.0, 8.0, m)])


def _hard_pairs(rng, m, scale):
    """Random pairs with the degenerate cases mixed in: the same position, the same heading,
    goals 2R and 4R from the start (the inner-tangent and CCC limits)."""
    q0, q1 = _poses(rng, m, scale), _poses(rng, m, scale)
    q1[: m // 8, :2] = q0[: m // 8, :2]
    q1[m // 8: m // 4, 2] = q0[m // 8: m // 4, 2]
    radius = rng.uniform(0.05, 1.0, m) * scale
    for k, gap in ((m // 4, 2.0), (m // 4 + 1, 4.0), (m // 4 + 2, 0.0)):
        q1[k] = q0[k] + np.array([gap * radius[k], 0.0, 0.0])
    return q0, q1, radius


def _libm_is_numpys() -> bool:
    """Whether numpy's transcendental functions give the C library's bits here (they may
    not where numpy has its own vectorised versions, e.g. on some AVX-512 builds)."""
    x = np.random.default_rng(0).uniform(-50.0, 50.0, 257)
    return all(
        np.array_equal(f(x), np.array([g(v) for v in x]))
        for f, g in ((np.sin, math.sin), (np.cos, math.cos),
                     (lambda a: np.arctan2(a, 1.3), lambda v: math.atan2(v, 1.3)),
                     (lambda a: np.arccos(a / 50.0), lambda v: math.acos(v / 50.0))))


@pytest.mark.parametrize("scale", [1.0, 3e3, 4e4])
def test_exact_word_segments_equals_the_numpy_reference(scale):
    rng = np.random.default_rng(int(scale))
    q0, q1, radius = _hard_pairs(rng, 400, scale)
    want = word_segments(q0, q1, radius)
    got = word_segments_compiled(q0, q1, radius)
    assert got.shape == (len(WORDS), 400, 3)
    assert np.isinf(want).any() and np.isfinite(want[4:]).any()  # both kinds of word exist
    if _libm_is_numpys():
        assert got.tobytes() == want.tobytes()
    else:  # the same constructions, different library sines: round-off apart
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("words", WORD_CHOICES)
def test_all_pairs_lengths_equal_the_pairwise_lengths_to_the_bit(words):
    rng = np.random.default_rng(3)
    starts, goal_sets = _poses(rng, 5, 2e4), _poses(rng, 21, 3e3).reshape(7, 3, 3)
    got = all_pairs_lengths(starts, goal_sets, 1500.0, words)
    q0 = np.broadcast_to(starts[None, :, None, :], (7, 5, 3, 3)).reshape(-1, 3)
    q1 = np.broadcast_to(goal_sets[:, None, :, :], (7, 5, 3, 3)).reshape(-1, 3)
    want = shortest_length_codes(q0, q1, 1500.0, words, backend="numba")[0]
    assert got.shape == (7, 5, 3)
    assert got.tobytes() == want.reshape(7, 5, 3).tobytes()


@pytest.mark.parametrize("words", WORD_CHOICES)
def test_radius_grid_lengths_equal_the_pairwise_lengths_to_the_bit(words):
    rng = np.random.default_rng(4)
    starts, goals, _ = _hard_pairs(rng, 16, 1e4)
    grid = np.linspace(500.0, 4000.0, 9)
    got = radius_grid_lengths(starts, goals, grid, words)
    want = shortest_length_codes(np.repeat(starts, 9, axis=0), np.repeat(goals, 9, axis=0),
                                 np.tile(grid, 16), words, backend="numba")[0]
    assert got.shape == (16, 9)
    assert got.tobytes() == want.reshape(16, 9).tobytes()


@pytest.mark.parametrize("words", WORD_CHOICES)
def test_split_lengths_equal_the_two_halves_pair_by_pair_to_the_bit(words):
    rng = np.random.default_rng(5)
    starts, goals = _poses(rng, 6, 2e4), _poses(rng, 6, 3e3)
    midpoints = 0.5 * (starts[:, :2] + goals[:, :2])
    radii = rng.uniform(1000.0, 3000.0, 6)
    headings = rng.uniform(-7.0, 7.0, (6, 40))
    got = split_lengths(starts, midpoints, goals, radii, headings, words)
    want = split_lengths_by_pairs(starts, midpoints, goals, radii, headings, words)
    assert got.shape == (6, 40)
    assert got.tobytes() == want.tobytes()


def test_without_the_jit_the_same_functions_give_the_reference_lengths(monkeypatch):
    """With ``NUMBA_DISABLE_JIT`` the dispatchers take numpy (the compiled loops would run
    as slow Python): the lengths agree with the compiled ones to round-off."""
    import uav_coop_env.geometry.dubins as dubins
    import uav_coop_env.planning.intermediate as intermediate

    rng = np.random.default_rng(6)
    starts, goals, _ = _hard_pairs(rng, 8, 1e4)
    goal_sets = _poses(rng, 12, 3e3).reshape(4, 3, 3)
    grid = np.linspace(500.0, 4000.0, 5)
    headings = rng.uniform(-7.0, 7.0, (8, 9))
    midpoints = 0.5 * (starts[:, :2] + goals[:, :2])
    radii = np.full(8, 1200.0)

    def compute():
        return (dubins.all_pairs_lengths(starts, goal_sets, 1500.0, "all"),
                dubins.radius_grid_lengths(starts, goals, grid, "all"),
                dubins.word_segments_compiled(starts, goals, radii),
                intermediate.split_lengths(starts, midpoints, goals, radii, headings, "all"))

    compiled = compute()
    monkeypatch.setattr(dubins, "jit_disabled", lambda: True)
    monkeypatch.setattr(intermediate, "jit_disabled", lambda: True)
    for got, want in zip(compute(), compiled, strict=True):
        assert got.shape == want.shape
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-8)
