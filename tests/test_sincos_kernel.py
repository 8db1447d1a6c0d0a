"""The sin/cos of the observations and of the point-mass plant (``_sincos_kernel``) against
the C library's, value by value: within two units in the last place over the whole reduced
range, equal to it beyond that range, and NaN for what is not finite; its scalar form equal
to its vectorised one."""

from __future__ import annotations

import math

import numpy as np

from uav_coop_env.common._sincos_kernel import REDUCTION_LIMIT_RAD, sincos_into


def _both(x):
    x = np.ascontiguousarray(x, dtype=np.float64)
    c, s = np.empty_like(x), np.empty_like(x)
    sincos_into(x, c, s)
    return c, s


def _excess_over_bound(x, c, s):
    """Largest distance of ``c``, ``s`` from math.cos/math.sin of ``x`` beyond the kernel's
    bound (two units in the last place of the library's value, plus 1e-25 rad a radian of
    the angle: the reduction's error, which only shows where the value is near zero)."""
    worst = 0.0
    for got, library in ((c, math.cos), (s, math.sin)):
        want = np.array([library(v) for v in x.tolist()])
        bound = 2.0 * np.spacing(np.abs(want)) + 1e-25 * (1.0 + np.abs(x))
        worst = max(worst, float(np.max(np.abs(got - want) - bound)))
    return worst


def test_within_two_units_in_the_last_place_of_the_library():
    rng = np.random.default_rng(0)
    x = np.concatenate([
        rng.uniform(-4.0, 4.0, 100_000),                     # headings as flown
        rng.uniform(-REDUCTION_LIMIT_RAD, REDUCTION_LIMIT_RAD, 100_000),
        np.sign(rng.normal(size=50_000)) * 10.0 ** rng.uniform(-12, 5, 50_000),
        np.arange(-2000, 2001) * (math.pi / 4),                # octant boundaries
        np.arange(-2000, 2001) * (math.pi / 2) + 1e-9,         # just beside the quadrants
    ])
    c, s = _both(x)
    assert _excess_over_bound(x, c, s) <= 0.0
    # and not just within it: most values are the library's own
    same = [(math.cos(v), math.sin(v)) == (cv, sv) for v, cv, sv in zip(x, c, s, strict=True)]
    assert np.mean(same) > 0.5


def test_exact_where_it_must_be_and_the_library_beyond_its_range():
    c, s = _both([0.0, -0.0, 5e-324, -1e-300])
    assert c.tolist() == [1.0, 1.0, 1.0, 1.0]
    assert s.tolist() == [0.0, -0.0, 5e-324, -1e-300]
    assert math.copysign(1.0, s[1]) == -1.0  # sin(-0) is -0
    far = np.array([REDUCTION_LIMIT_RAD * 1.0000001, -3.0e5, 1e10, -1e300, 2.0 ** 60])
    c, s = _both(far)
    assert c.tolist() == [math.cos(v) for v in far]
    assert s.tolist() == [math.sin(v) for v in far]


def test_not_finite_gives_nan():
    c, s = _both([math.nan, math.inf, -math.inf, 1.0])
    assert np.isnan(c[:3]).all() and np.isnan(s[:3]).all()
    assert np.isfinite([c[3], s[3]]).all()  # its neighbours' NaN leave it alone


def test_the_scalar_form_gives_the_vectorised_values_to_the_bit():
    """The point-mass plant takes its start headings' cos and sin in lanes for a chunk of
    bodies and one at a time for a body it integrates again alone: the two must agree."""
    from numba import njit

    from uav_coop_env.common._sincos_kernel import sincos

    @njit
    def one_at_a_time(x, c, s):
        for m in range(x.shape[0]):
            c[m], s[m] = sincos(x[m])

    rng = np.random.default_rng(1)
    x = np.concatenate([rng.uniform(-40.0, 40.0, 50_000),
                        np.arange(-200, 201) * (math.pi / 4), [0.0, -0.0, 5e-324],
                        [REDUCTION_LIMIT_RAD, -REDUCTION_LIMIT_RAD * 1.0000001, 1e300],
                        [math.nan, math.inf, -math.inf]])
    c, s = _both(x)
    c1, s1 = np.empty_like(x), np.empty_like(x)
    one_at_a_time(x, c1, s1)
    np.testing.assert_array_equal(c1, c)
    np.testing.assert_array_equal(s1, s)
    assert (np.signbit(s1) == np.signbit(s)).all()
