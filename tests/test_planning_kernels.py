"""The planner's compiled bisections (``planning/_bisection_kernel.py``) against numpy
references written out here, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from uav_coop_env.planning import intermediate, radius


def _radius_bisection_numpy(starts, goals, lo, hi, target, words):
    """Eq. (3)'s radius bisection in numpy: the end whose length has grown to ``target``
    moves in, ``radius._BISECTION_STEPS`` times."""
    for _ in range(radius._BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        grows = radius._lengths(starts, goals, mid, words) >= target
        hi = np.where(grows, mid, hi)
        lo = np.where(grows, lo, mid)
    return lo, hi


def _heading_bisection_numpy(starts, midpoints, goals, radii, lo, hi, lo_below, target, words):
    """The intermediate heading's bisection in numpy."""
    for _ in range(intermediate._BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        below = intermediate.split_lengths(starts, midpoints, goals, radii, mid[:, None],
                                           words)[:, 0] <= target
        move_lo = below == lo_below
        lo = np.where(move_lo, mid, lo)
        hi = np.where(move_lo, hi, mid)
    return lo, hi


def _poses(rng, m):
    return np.column_stack([rng.uniform(-2e4, 2e4, m), rng.uniform(-2e4, 2e4, m),
                            rng.uniform(0.0, 2 * np.pi, m)])


@pytest.mark.parametrize("words", ["all", "paper"])
def test_radius_bisection_compiled_equals_numpy(words):
    rng = np.random.default_rng(1)
    starts, goals = _poses(rng, 40), _poses(rng, 40)
    lo = rng.uniform(1000.0, 2000.0, 40)
    hi = lo + 10.0
    target = float(np.median(radius._lengths(starts, goals, hi, words)))
    ref = _radius_bisection_numpy(starts, goals, lo.copy(), hi.copy(), target, words)
    got = radius._bisect(starts, goals, lo.copy(), hi.copy(), target, words)
    np.testing.assert_array_equal(got[0], ref[0])
    np.testing.assert_array_equal(got[1], ref[1])
    assert (ref[1] - ref[0] < 1e-6).all() and not np.array_equal(ref[0], lo)  # it bisected


@pytest.mark.parametrize("words", ["all", "paper"])
def test_heading_bisection_compiled_equals_numpy(words):
    rng = np.random.default_rng(2)
    m = 40
    starts, goals = _poses(rng, m), _poses(rng, m)
    midpoints = 0.5 * (starts[:, :2] + goals[:, :2])
    radii = rng.uniform(1200.0, 3000.0, m)
    lo = rng.uniform(0.0, 2 * np.pi, m)
    hi = lo + np.pi  # wide brackets: many straddle the target, so both ends move
    at_lo = intermediate.split_lengths(starts, midpoints, goals, radii, lo[:, None], words)[:, 0]
    target = float(np.median(at_lo))
    lo_below = at_lo <= target
    ref = _heading_bisection_numpy(starts, midpoints, goals, radii, lo.copy(), hi.copy(),
                                   lo_below, target, words)
    got = intermediate._bisect(starts, midpoints, goals, radii, lo.copy(), hi.copy(),
                               lo_below, target, words)
    np.testing.assert_array_equal(got[0], ref[0])
    np.testing.assert_array_equal(got[1], ref[1])
    assert (ref[0] != lo).any() and (ref[1] != hi).any()  # both ends moved somewhere


def test_the_selection_median_equals_numpys_to_the_bit():
    """``intermediate._median`` (one partition, not numpy's wrapper) against ``np.median``:
    odd and even counts, ties, and signed zeros (where the mean's +0.0 start shows)."""
    rng = np.random.default_rng(3)
    for trial in range(600):
        values = rng.normal(size=(int(rng.integers(1, 17)), int(rng.integers(1, 362))))
        values *= 10.0 ** rng.uniform(-3.0, 5.0)
        if trial % 3 == 0:
            values = np.round(values)  # many ties, +0.0 and -0.0 among them
        want = np.float64(np.median(values))
        assert np.float64(intermediate._median(values)).tobytes() == want.tobytes()
