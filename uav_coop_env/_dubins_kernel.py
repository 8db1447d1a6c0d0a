"""Compiled (numba) twin of ``dubins.word_segments`` for bulk shortest-length queries.

Same constructions as the numpy reference in ``uav_coop_env.dubins`` (see its module
docstring), written per pair so that numba can keep everything in registers: the numpy
version spends most of its time allocating temporaries. ``tests/test_dubins.py`` checks that
the two agree to 1e-9 m. With ``NUMBA_DISABLE_JIT=1`` this runs as plain Python (slow, for
debugging); ``dubins.shortest_lengths`` then uses the numpy path instead.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uav_coop_env.angles import ARC_SNAP_RAD, TWO_PI

# The tolerances are the numpy reference's (one definition; dubins.py imports this module
# only when a kernel is first called).
from uav_coop_env.dubins import COINCIDENT_CENTRES, TANGENCY_TOL

_HALF_PI = 0.5 * math.pi
_INV_TWO_PI = 1.0 / TWO_PI

# Word codes, as in dubins.WORDS: LSL, LSR, RSL, RSR, RLR, LRL.
_LSL, _LSR, _RSL, _RSR, _RLR, _LRL = 0, 1, 2, 3, 4, 5


@njit(cache=True, inline="always")
def _mod2pi(a: float) -> float:
    # floor form: several times faster than numba's Python-semantics float modulo.
    r = a - TWO_PI * math.floor(a * _INV_TWO_PI)
    return 0.0 if r > TWO_PI - ARC_SNAP_RAD else r


@njit(cache=True, inline="always")
def _pair(ax, az, bx, bz, fallback):
    dx = bx - ax
    dz = bz - az
    d = math.sqrt(dx * dx + dz * dz)
    return d, (math.atan2(dz, dx) if d > COINCIDENT_CENTRES else fallback)


@njit(cache=True)
def _ccc(dist, phi, psi0, psi1, sense):
    """Unit length of the shorter CCC solution; sense +1 for LRL, -1 for RLR (inf if none)."""
    if dist > 4.0 + TANGENCY_TOL:
        return math.inf
    half_apex = math.acos(min(1.0, dist * 0.25))
    best = math.inf
    for side in (1.0, -1.0):
        theta1 = phi + side * half_apex + sense * _HALF_PI
        theta2 = phi - side * half_apex - sense * _HALF_PI
        total = (_mod2pi(sense * (theta1 - psi0)) + _mod2pi(-sense * (theta2 - theta1))
                 + _mod2pi(sense * (psi1 - theta2)))
        best = min(best, total)
    return best


@njit(cache=True)
def _inner(dx, dz, psi0, psi1, sense):
    """Unit length of LSR (sense +1) or RSL (sense -1); inf when the circles overlap.

    ``(dx, dz)`` runs from the start circle's centre to the goal circle's. The straight piece
    leaves at the centre-line direction turned by ``sense * atan2(2, p)``; that sum of angles
    is taken as one atan2 of the centre vector multiplied by ``p + 2i*sense`` (saves a call).
    """
    d2 = dx * dx + dz * dz
    if d2 < 4.0 - TANGENCY_TOL:
        return math.inf
    straight = math.sqrt(max(d2 - 4.0, 0.0))
    theta = math.atan2(2.0 * sense * dx + straight * dz, straight * dx - 2.0 * sense * dz)
    return _mod2pi(sense * (theta - psi0)) + straight + _mod2pi(sense * (theta - psi1))


@njit(cache=True)
def _unit_lengths(x0, z0, psi0, x1, z1, psi1, out):
    """Fill ``out[6]`` with the unit-radius length of each word (inf where none)."""
    s0, c0, s1, c1 = math.sin(psi0), math.cos(psi0), math.sin(psi1), math.cos(psi1)
    l0x, l0z, r0x, r0z = x0 - s0, z0 + c0, x0 + s0, z0 - c0
    l1x, l1z, r1x, r1z = x1 - s1, z1 + c1, x1 + s1, z1 - c1
    d_ll, phi_ll = _pair(l0x, l0z, l1x, l1z, psi0)
    d_rr, phi_rr = _pair(r0x, r0z, r1x, r1z, psi0)
    out[_LSL] = _mod2pi(phi_ll - psi0) + d_ll + _mod2pi(psi1 - phi_ll)
    out[_RSR] = _mod2pi(psi0 - phi_rr) + d_rr + _mod2pi(phi_rr - psi1)
    out[_LSR] = _inner(r1x - l0x, r1z - l0z, psi0, psi1, 1.0)
    out[_RSL] = _inner(l1x - r0x, l1z - r0z, psi0, psi1, -1.0)
    out[_RLR] = _ccc(d_rr, phi_rr, psi0, psi1, -1.0)
    out[_LRL] = _ccc(d_ll, phi_ll, psi0, psi1, 1.0)


@njit(cache=True)
def _paper_code(x0, z0, psi0, x1, z1, psi1):
    """Table 1 quadrant rule (see ``dubins._paper_word_codes``)."""
    line = math.atan2(z1 - z0, x1 - x0)
    alpha_upper = _mod2pi(psi0 - line) < math.pi
    beta_upper = _mod2pi(psi1 - line) < math.pi
    if alpha_upper:
        return _RSL if beta_upper else _RSR
    return _LSL if beta_upper else _LSR


@njit(cache=True)
def shortest_kernel(q0, q1, radius, allowed, paper, lengths, codes):
    """Shortest allowed word per pair (or the Table 1 word when ``paper``).

    Args:
        q0: ``(M, 3)`` float64 start poses.
        q1: ``(M, 3)`` float64 goal poses.
        radius: ``(M,)`` float64 turning radii, > 0.
        allowed: ``(6,)`` bool, words eligible for the minimum (ignored when ``paper``).
        paper: use Table 1, falling back to the shortest CSC word when its word has no path.
        lengths: ``(M,)`` float64 output, m.
        codes: ``(M,)`` int64 output word codes.
    """
    unit = np.empty(6)
    for m in range(q0.shape[0]):
        inv_r = 1.0 / radius[m]
        x0, z0, psi0 = q0[m, 0] * inv_r, q0[m, 1] * inv_r, q0[m, 2]
        x1, z1, psi1 = q1[m, 0] * inv_r, q1[m, 1] * inv_r, q1[m, 2]
        _unit_lengths(x0, z0, psi0, x1, z1, psi1, unit)
        best = -1
        if paper:
            best = _paper_code(x0, z0, psi0, x1, z1, psi1)
            if not math.isfinite(unit[best]):
                best = -1
                for w in range(4):
                    if best < 0 or unit[w] < unit[best]:
                        best = w
        else:
            for w in range(6):
                if allowed[w] and (best < 0 or unit[w] < unit[best]):
                    best = w
        lengths[m] = unit[best] * radius[m]
        codes[m] = best
