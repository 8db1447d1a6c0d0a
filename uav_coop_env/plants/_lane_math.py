"""Branch-free arctangent and exponential that LLVM can vectorize (the sine and cosine are
``_sincos_kernel``'s).

A loop that calls ``math.atan2`` (or ``asin``, ``exp``) cannot be vectorized: numba has no
vector math library here, so each call stays a scalar call into libm. These polynomials are
plain arithmetic, ``np.rint`` and selects, so a loop over bodies that uses them runs 8
bodies per AVX-512 instruction (``_six_dof_lanes``). Each is within two units in the last
place of libm over its whole domain (``tests/test_lane_math.py`` holds them to ``math`` on
dense grids and at the edges).

The arctangent's coefficients, on [-tan(pi/8), tan(pi/8)]: a least-squares fit of
(atan(r) - r) / r^3 as a polynomial in r^2, made at 40 digits by mpmath on 200 Chebyshev
nodes (maximum error 1 ulp there).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_TAN_PI_8 = 0.41421356237309503
_PI_4 = 0.7853981633974483
_PI_2 = 1.5707963267948966
_ATAN = (-0.33333333333333187, 0.1999999999995094, -0.1428571427995913, 0.11111110772667618,
         -0.09090897471908112, 0.07692055490588258, -0.06663053814161533,
         0.058475455697872096, -0.050378420221120136, 0.038029343584793096,
         -0.017870555997701647)
#: exp(-k / 2) for k = 0 .. 88, the table ``exp_nonpositive`` scales its series by.
_EXP_HALF_STEPS = np.exp(-0.5 * np.arange(89))
#: The fast-math flags of these functions and of the loops that inline them: no
#: reassociation (it would undo the order of ``_sincos_kernel``'s Cody-Waite reduction, and
#: of these series) and no approximate reciprocals; fused multiply-adds allowed.
LANE_FASTMATH = {"contract", "nsz"}
#: Below this ``exp_nonpositive`` returns exp(-44) ~ 8e-20 (what it is used for adds it to 1).
EXP_FLOOR = -44.0


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def atan_ratio(y, x):
    """atan(y / x) (rad) for x > 0 and any finite y, which is atan2(y, x) there; with
    ``y = sin a``, ``x = cos a`` (a in (-pi/2, pi/2)) it is asin(y).

    The ratio r = min/max of |y| and x is in [0, 1]; above tan(pi/8) it is mapped to
    (r - 1) / (r + 1) (and pi/4 added back), so the series sees |r| <= tan(pi/8); one
    division either way."""
    ay = abs(y)
    swapped = ay > x
    num = min(ay, x)
    den = max(ay, x)
    shifted = num > _TAN_PI_8 * den
    r = (num - den if shifted else num) / (num + den if shifted else den)
    z = r * r
    c = _ATAN
    poly = c[10]
    poly = poly * z + c[9]
    poly = poly * z + c[8]
    poly = poly * z + c[7]
    poly = poly * z + c[6]
    poly = poly * z + c[5]
    poly = poly * z + c[4]
    poly = poly * z + c[3]
    poly = poly * z + c[2]
    poly = poly * z + c[1]
    poly = poly * z + c[0]
    a = r + r * z * poly
    a = a + _PI_4 if shifted else a
    a = _PI_2 - a if swapped else a
    return -a if y < 0 else a


@njit(cache=True, error_model="numpy", fastmath=LANE_FASTMATH, inline="always")
def exp_nonpositive(x):
    """exp(x) for x <= 0 (x above 0 is taken as 0; below ``EXP_FLOOR`` as ``EXP_FLOOR``):
    exp(-k/2) from a table (k = round(-2 x)) times the Taylor series of exp(r), |r| <= 1/4."""
    x = min(0.0, max(EXP_FLOOR, x))
    k = np.rint(x * 2.0)
    r = x - 0.5 * k
    series = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (
        1.0 / 120.0 + r * (1.0 / 720.0 + r * (1.0 / 5040.0 + r * (1.0 / 40320.0 + r * (
            1.0 / 362880.0 + r * (1.0 / 3628800.0 + r * (1.0 / 39916800.0 + r / 479001600.0
                                                          )))))))))))
    return _EXP_HALF_STEPS[np.int64(-k)] * series
