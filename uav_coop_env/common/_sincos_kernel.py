"""``sincos_into``: sine and cosine of many angles at once, in a loop the compiler runs in
SIMD lanes, within two units in the last place of the C library's; ``sincos``: the same
values one at a time.

The observations need cos and sin of every UAV's heading and of its heading relative to the
path, each step, and the point-mass plant those of every body's heading at the start of a
step; the C library's ``sin``/``cos`` are calls, one value at a time, ~10 ns each here: at
16,384 agents they were a third of the observation kernel's time and over a third of the
plant's. This is the classic construction, written out so that it vectorises:

1. Reduction: q = round(x / (pi/2)) and r = x - q pi/2, with pi/2 split into a high part of
   31 significant bits (q times it is exact for |q| < 2^22) and a low part (Cody and
   Waite), which leave 3.5e-27 of pi/2 out: r in [-pi/4, pi/4] carries an error under
   1e-21 rad for |x| up to ``REDUCTION_LIMIT_RAD``.
2. On [-pi/4, pi/4]: sin r = r + r^3 P(r^2) and cos r = 1 - r^2/2 + r^4 Q(r^2), with the
   minimax coefficients of the Cephes library's ``sin.c`` (S. L. Moshier), good to a unit
   in the last place there.
3. The quadrant q mod 4 swaps and negates them, by selects, not branches.

Angles beyond ``REDUCTION_LIMIT_RAD`` in magnitude, and values that are not finite, are
handed to the C library instead (a second loop, which nothing normal reaches).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: pi/2 in two parts: 31 significant bits (so q * _PIO2_HIGH is exact for |q| < 2^22), and
#: the rest rounded to a double.
_PIO2_HIGH = 1.5707963267341256
_PIO2_LOW = 6.077100506506192e-11
_TWO_OVER_PI = 0.6366197723675814
#: Above this |x| (rad) the two-part reduction's error grows past what the polynomials
#: allow, and the C library reduces instead; a heading there has turned ~16,000 times.
REDUCTION_LIMIT_RAD = 1.0e5
#: Cephes ``sin.c``: sin r = r + r^3 (S0 + S1 z + ... + S5 z^5), z = r^2, |r| <= pi/4.
_S0, _S1, _S2 = -1.66666666666666307295e-1, 8.33333333332211858878e-3, \
    -1.98412698295895385996e-4
_S3, _S4, _S5 = 2.75573136213857245213e-6, -2.50507477628578072866e-8, \
    1.58962301576546568060e-10
#: and cos r = 1 - z/2 + z^2 (C0 + C1 z + ... + C5 z^5).
_C0, _C1, _C2 = 4.16666666666665929218e-2, -1.38888888888730564116e-3, \
    2.48015872888517045348e-5
_C3, _C4, _C5 = -2.75573141792967388112e-7, 2.08757008419747316778e-9, \
    -1.13585365213876817300e-11


@njit(cache=True, error_model="numpy", inline="always")
def _reduced_sincos(v):
    """``(cos v, sin v)`` by the reduction and polynomials above, correct for
    ``|v| <= REDUCTION_LIMIT_RAD``; the one copy of the arithmetic, so the scalar and the
    vectorised forms give the same bits. No branch: the loops that call it vectorise."""
    q = np.floor(v * _TWO_OVER_PI + 0.5)
    r = (v - q * _PIO2_HIGH) - q * _PIO2_LOW
    z = r * r
    s = r + r * z * (_S0 + z * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * _S5)))))
    s = r if z == 0.0 else s  # sin(-0) = -0 (the sum above makes it +0)
    c = 1.0 - 0.5 * z + z * z * (_C0 + z * (_C1 + z * (_C2 + z * (_C3 + z * (_C4
                                                                          + z * _C5)))))
    quadrant = np.int64(q) if abs(v) <= REDUCTION_LIMIT_RAD else 0
    # Quadrant 1: (sin, cos) = (c, -s); 2: (-s, -c); 3: (-c, s).
    odd = (quadrant & 1) != 0
    s_q, c_q = (c, s) if odd else (s, c)
    return (-c_q if ((quadrant + 1) & 2) != 0 else c_q), (-s_q if (quadrant & 2) != 0 else s_q)


@njit(cache=True, error_model="numpy", inline="always")
def sincos(v):
    """``(cos v, sin v)`` for one float64: ``sincos_into``'s values (the C library's
    beyond ``REDUCTION_LIMIT_RAD`` and for what is not finite)."""
    if abs(v) <= REDUCTION_LIMIT_RAD:
        return _reduced_sincos(v)
    return math.cos(v), math.sin(v)


@njit(cache=True, error_model="numpy", inline="always")
def sincos_into(x, cos_out, sin_out):
    """``cos_out[m], sin_out[m] = cos(x[m]), sin(x[m])`` for 1-D float64 arrays ``x``.

    Within two units in the last place of ``math.cos``/``math.sin`` (a quarter of the values
    differ from theirs, by one unit mostly), plus, near the zeros, the reduction's ~1e-26
    rad a quarter-turn of the angle; the same values as theirs beyond
    ``REDUCTION_LIMIT_RAD``; NaN for NaN and +-inf, as theirs. The tests hold all of it.
    Inlined into its callers, so a short array (a chunk of bodies) costs no call."""
    n = x.shape[0]
    for m in range(n):
        cos_out[m], sin_out[m] = _reduced_sincos(x[m])
    for m in range(n):
        if not abs(x[m]) <= REDUCTION_LIMIT_RAD:  # (NaN too)
            cos_out[m], sin_out[m] = math.cos(x[m]), math.sin(x[m])
