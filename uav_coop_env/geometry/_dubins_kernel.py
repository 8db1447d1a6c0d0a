"""Compiled (numba) twin of ``dubins.word_segments`` for bulk shortest-length queries.

Same constructions as the numpy reference in ``uav_coop_env.geometry.dubins`` (see its module
docstring), written per pair so that numba can keep everything in registers: the numpy
version spends most of its time allocating temporaries. ``tests/test_dubins.py`` checks that
the two agree to 1e-9 m. With ``NUMBA_DISABLE_JIT=1`` this runs as plain Python (slow, for
debugging); ``dubins.shortest_lengths`` then uses the numpy path instead.

Every length kernel loops over ``pair_shortest``, which takes the headings' sines and cosines
as arguments: a batch in which many pairs share a pose (every UAV to every ring slot, one
pair over a grid of radii, the two halves of an intermediate-point candidate) takes them
once per pose, with the same lengths to the bit. ``exact_word_segments``, at the end, is
the other kind of twin: ``word_segments`` operation for operation, for the paths a plan
keeps.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uav_coop_env.common.angles import ARC_SNAP_RAD, TWO_PI, mod_2pi_scalar

#: Centre distances (unit radius) below this count as coincident circles: the tangent
#: direction is then arbitrary and we pick the start heading, so the path is a single arc.
#: 1e-10 R (0.3 um at R = 3 km) is far above the round-off of the centres (~1e-14 R at 30 km)
#: and far below the 1e-6 m to which paths are exact.
COINCIDENT_CENTRES = 1e-10
#: Tolerance (unit radius, squared) on tangency conditions such as ``D^2 >= 4`` so that
#: touching circles, which are feasible, are not lost to round-off.
TANGENCY_TOL = 1e-12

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
def _unit_lengths(x0, z0, psi0, s0, c0, x1, z1, psi1, s1, c1, out):
    """Fill ``out[6]`` with the unit-radius length of each word (inf where none); ``s0, c0,
    s1, c1`` are the sines and cosines of the two headings (a caller with many pairs that
    share a pose computes them once)."""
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


@njit(cache=True, inline="always")
def pair_shortest(p0x, p0z, psi0, s0, c0, p1x, p1z, psi1, s1, c1, radius, allowed, paper,
                  unit):
    """``(length_m, word code)`` of one pair: poses ``(p0x, p0z, psi0)`` to ``(p1x, p1z,
    psi1)`` in metres and radians, with the headings' sines and cosines ``s0, c0, s1, c1``
    given; ``unit`` is ``(6,)`` scratch. The one definition every kernel below loops over."""
    inv_r = 1.0 / radius
    x0, z0 = p0x * inv_r, p0z * inv_r
    x1, z1 = p1x * inv_r, p1z * inv_r
    _unit_lengths(x0, z0, psi0, s0, c0, x1, z1, psi1, s1, c1, unit)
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
    return unit[best] * radius, best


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
        psi0, psi1 = q0[m, 2], q1[m, 2]
        lengths[m], codes[m] = pair_shortest(
            q0[m, 0], q0[m, 1], psi0, math.sin(psi0), math.cos(psi0),
            q1[m, 0], q1[m, 1], psi1, math.sin(psi1), math.cos(psi1),
            radius[m], allowed, paper, unit)


@njit(cache=True)
def radius_grid_kernel(q0, q1, radii, allowed, paper, lengths):
    """Shortest length of each pair at each radius of a grid, the headings' sines and
    cosines taken once per pair (the same lengths as ``shortest_kernel`` pair by pair).

    Args:
        q0: ``(N, 3)`` float64 start poses.
        q1: ``(N, 3)`` float64 goal poses.
        radii: ``(K,)`` float64 turning radii, m, > 0.
        allowed: ``(6,)`` bool, as for ``shortest_kernel``.
        paper: as for ``shortest_kernel``.
        lengths: ``(N, K)`` float64 output, m.
    """
    unit = np.empty(6)
    for i in range(q0.shape[0]):
        psi0, psi1 = q0[i, 2], q1[i, 2]
        s0, c0, s1, c1 = math.sin(psi0), math.cos(psi0), math.sin(psi1), math.cos(psi1)
        for k in range(radii.shape[0]):
            lengths[i, k] = pair_shortest(q0[i, 0], q0[i, 1], psi0, s0, c0,
                                          q1[i, 0], q1[i, 1], psi1, s1, c1,
                                          radii[k], allowed, paper, unit)[0]


@njit(cache=True)
def all_pairs_kernel(q0, q1, radius, allowed, paper, lengths):
    """Shortest length from every start to every goal of every set, the headings' sines and
    cosines taken once per pose (the same lengths as ``shortest_kernel`` pair by pair).

    Args:
        q0: ``(N, 3)`` float64 start poses.
        q1: ``(C, G, 3)`` float64 goal poses, C sets of G.
        radius: turning radius, m, > 0.
        allowed: ``(6,)`` bool, as for ``shortest_kernel``.
        paper: as for ``shortest_kernel``.
        lengths: ``(C, N, G)`` float64 output, m.
    """
    unit = np.empty(6)
    n, g = q0.shape[0], q1.shape[1]
    s0, c0 = np.empty(n), np.empty(n)
    for i in range(n):
        s0[i], c0[i] = math.sin(q0[i, 2]), math.cos(q0[i, 2])
    for c in range(q1.shape[0]):
        for j in range(g):
            psi1 = q1[c, j, 2]
            s1, c1 = math.sin(psi1), math.cos(psi1)
            for i in range(n):
                lengths[c, i, j] = pair_shortest(q0[i, 0], q0[i, 1], q0[i, 2], s0[i], c0[i],
                                                 q1[c, j, 0], q1[c, j, 1], psi1, s1, c1,
                                                 radius, allowed, paper, unit)[0]


@njit(cache=True, inline="always")
def split_length(start, midpoint, heading, sin_h, cos_h, goal, sc_start, sc_goal, radius,
                 allowed, paper, unit):
    """Length start -> (midpoint, heading) -> goal, m (the two halves' shortest lengths,
    summed first to second): ``start``/``goal`` ``(3,)`` poses with their headings' sines
    and cosines ``sc_start``/``sc_goal`` ``(2,)``, ``midpoint`` ``(2,)``."""
    first = pair_shortest(start[0], start[1], start[2], sc_start[0], sc_start[1],
                          midpoint[0], midpoint[1], heading, sin_h, cos_h,
                          radius, allowed, paper, unit)[0]
    second = pair_shortest(midpoint[0], midpoint[1], heading, sin_h, cos_h,
                           goal[0], goal[1], goal[2], sc_goal[0], sc_goal[1],
                           radius, allowed, paper, unit)[0]
    return first + second


@njit(cache=True)
def split_kernel(starts, midpoints, goals, radii, headings, allowed, paper, lengths):
    """``intermediate.split_lengths`` in one pass: the two halves of each candidate share
    the heading's sine and cosine, and a UAV's candidates share its start's and goal's.

    Args:
        starts: ``(N, 3)`` float64 start poses.
        midpoints: ``(N, 2)`` float64 intermediate positions, m.
        goals: ``(N, 3)`` float64 goal poses.
        radii: ``(N,)`` float64 turning radii, m.
        headings: ``(N, K)`` float64 intermediate headings, rad.
        allowed: ``(6,)`` bool, as for ``shortest_kernel``.
        paper: as for ``shortest_kernel``.
        lengths: ``(N, K)`` float64 output, m.
    """
    unit = np.empty(6)
    sc_start, sc_goal = np.empty(2), np.empty(2)
    for i in range(starts.shape[0]):
        sc_start[0], sc_start[1] = math.sin(starts[i, 2]), math.cos(starts[i, 2])
        sc_goal[0], sc_goal[1] = math.sin(goals[i, 2]), math.cos(goals[i, 2])
        for k in range(headings.shape[1]):
            h = headings[i, k]
            lengths[i, k] = split_length(starts[i], midpoints[i], h, math.sin(h), math.cos(h),
                                         goals[i], sc_start, sc_goal, radii[i], allowed,
                                         paper, unit)


# --------------------------------------------------------------------------------------------
# The exact twin: ``dubins.word_segments`` operation for operation, for the paths a plan keeps
# --------------------------------------------------------------------------------------------
@njit(cache=True)
def exact_word_segments(q0, q1, radius, seg):
    """``dubins.word_segments`` compiled, with the same operations in the same order, so the
    same bits wherever numpy's ``sin``, ``cos``, ``arctan2``, ``arccos`` and ``sqrt`` are the
    C library's (``tests/test_dubins_kernels.py`` holds it to the reference).

    ``shortest_kernel`` is faster but arranged differently (it agrees to 1e-9 m); the paths a
    plan keeps come from this one, so that plans do not move with the backend.

    Args:
        q0: ``(M, 3)`` float64 start poses.
        q1: ``(M, 3)`` float64 goal poses.
        radius: ``(M,)`` float64 turning radii, > 0.
        seg: ``(6, M, 3)`` float64 output, m, word order ``WORDS``; inf where a word has
            no path.
    """
    for m in range(q0.shape[0]):
        inv_r = 1.0 / radius[m]
        x0, z0, psi0 = q0[m, 0] * inv_r, q0[m, 1] * inv_r, q0[m, 2]
        x1, z1, psi1 = q1[m, 0] * inv_r, q1[m, 1] * inv_r, q1[m, 2]
        s0, c0, s1, c1 = math.sin(psi0), math.cos(psi0), math.sin(psi1), math.cos(psi1)
        l0x, l0z, r0x, r0z = x0 - s0, z0 + c0, x0 + s0, z0 - c0
        l1x, l1z, r1x, r1z = x1 - s1, z1 + c1, x1 + s1, z1 - c1
        d_ll, phi_ll = _pair(l0x, l0z, l1x, l1z, psi0)
        d_rr, phi_rr = _pair(r0x, r0z, r1x, r1z, psi0)
        d_lr, phi_lr = _pair(l0x, l0z, r1x, r1z, psi0)
        d_rl, phi_rl = _pair(r0x, r0z, l1x, l1z, psi0)
        for w in range(6):
            for j in range(3):
                seg[w, m, j] = math.inf
        seg[_LSL, m, 0] = mod_2pi_scalar(phi_ll - psi0)
        seg[_LSL, m, 1] = d_ll
        seg[_LSL, m, 2] = mod_2pi_scalar(psi1 - phi_ll)
        seg[_RSR, m, 0] = mod_2pi_scalar(psi0 - phi_rr)
        seg[_RSR, m, 1] = d_rr
        seg[_RSR, m, 2] = mod_2pi_scalar(phi_rr - psi1)
        for row in (_LSR, _RSL):
            dist, phi, sense = (d_lr, phi_lr, 1.0) if row == _LSR else (d_rl, phi_rl, -1.0)
            if dist * dist >= 4.0 - TANGENCY_TOL:
                straight = math.sqrt(max(dist * dist - 4.0, 0.0))
                theta = phi + sense * math.atan2(2.0, straight)
                seg[row, m, 0] = mod_2pi_scalar(sense * (theta - psi0))
                seg[row, m, 1] = straight
                seg[row, m, 2] = mod_2pi_scalar(sense * (theta - psi1))
        for row in (_RLR, _LRL):
            dist, phi, sense = (d_rr, phi_rr, -1.0) if row == _RLR else (d_ll, phi_ll, 1.0)
            if dist <= 4.0 + TANGENCY_TOL:
                half_apex = math.acos(min(max(dist * 0.25, -1.0), 1.0))
                b0 = b1 = b2 = math.inf
                for side in (1.0, -1.0):
                    theta1 = phi + side * half_apex + sense * _HALF_PI
                    theta2 = phi - side * half_apex - sense * _HALF_PI
                    a0 = mod_2pi_scalar(sense * (theta1 - psi0))
                    a1 = mod_2pi_scalar(-sense * (theta2 - theta1))
                    a2 = mod_2pi_scalar(sense * (psi1 - theta2))
                    # (numpy sums a last axis of three left to right)
                    if (a0 + a1) + a2 < (b0 + b1) + b2:
                        b0, b1, b2 = a0, a1, a2
                seg[row, m, 0], seg[row, m, 1], seg[row, m, 2] = b0, b1, b2
        for w in range(6):
            for j in range(3):
                seg[w, m, j] *= radius[m]
