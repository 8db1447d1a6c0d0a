"""Exact, batched Dubins geometry (paper Sec. 3.1.1, Table 1, Appendix B).

A Dubins path joins two planar poses ``q = (x, z, psi)`` with at most three pieces, each a
circular arc of radius ``R`` or a straight line: the six "words" LSL, LSR, RSL, RSR, RLR, LRL.
Conventions (docs/design.md): ``psi`` in radians from +x toward +z; "L" turns toward increasing
``psi``, so the left-turn centre lies at ``psi + pi/2`` (Appendix B: ``X_L = X + R cos(a + pi/2)``).

How the segments are found: every construction works on the four turning circles (left/right
at the start, left/right at the goal) scaled to unit radius, in world axes (no rotation into the
start-goal frame is needed):

* CSC words follow from the tangent lines between two circles. For two circles of the same
  turning sense (LSL, RSR) the straight piece is parallel to the line of centres and as long as
  the centre distance ``D``; for opposite senses (LSR, RSL) it is an inner tangent of length
  ``sqrt(D^2 - 4)`` tilted by ``atan2(2, p)`` from the line of centres (Appendix B's angle ``q``).
* CCC words (RLR, LRL) put a third circle tangent to both end circles; its centre sits at
  distance 2 from each (``D <= 4``), on either side of the line of centres. Both sides are
  evaluated and the shorter is the word's path.

All candidate words are evaluated at once in numpy over ``M`` pose pairs; no Python loop over
``M``. Lengths are exact up to floating-point round-off (about 1e-9 m at 30 km paths).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.common.angles import mod_2pi
from uav_coop_env.geometry._dubins_kernel import (
    COINCIDENT_CENTRES,
    TANGENCY_TOL,
    all_pairs_kernel,
    exact_word_segments,
    radius_grid_kernel,
    shortest_kernel,
)

#: The six Dubins words in the order used for word codes everywhere in this module.
WORDS: tuple[str, ...] = ("LSL", "LSR", "RSL", "RSR", "RLR", "LRL")
#: The four CSC words the paper uses (Sec. 3.1.1: "the most commonly used in engineering").
CSC_WORDS: tuple[str, ...] = WORDS[:4]
_WORD_ARRAY = np.array(WORDS)
_HALF_PI = 0.5 * np.pi


WordSelection = Literal["all", "paper"] | Sequence[str]


# --------------------------------------------------------------------------------------------
# Input validation
# --------------------------------------------------------------------------------------------
def as_pose_array(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """Return ``value`` as a finite float64 ``(M, 3)`` array, or raise ValueError naming it."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be numeric poses (x, z, psi); got {value!r}") from exc
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name} must have shape (3,) or (M, 3) as (x_m, z_m, psi_rad); "
                         f"got shape {np.shape(value)}")
    if np.isfinite(arr).all():
        return arr
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise ValueError(f"{name} must be finite; row {int(np.flatnonzero(bad)[0])} is "
                         f"{arr[bad][0].tolist()}")
    return arr


def as_radii(radius: ArrayLike, m: int) -> NDArray[np.float64]:
    """Return radii as a positive finite ``(m,)`` array (scalars broadcast)."""
    try:
        arr = np.asarray(radius, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"radius must be numeric metres; got {radius!r}") from exc
    if arr.shape != (m,):  # (broadcast_to costs more than the rest of the checks together)
        try:
            arr = np.broadcast_to(arr, (m,))
        except ValueError as exc:
            raise ValueError(f"radius must be a scalar or have shape ({m},); got shape "
                             f"{arr.shape}") from exc
    if not (np.isfinite(arr).all() and (arr > 0).all()):
        bad = arr[~(np.isfinite(arr) & (arr > 0))][0]
        raise ValueError(f"radius must be finite and > 0 m; got {bad}")
    return arr


def _word_rows(words: WordSelection) -> NDArray[np.intp] | None:
    """Word codes allowed by ``words``; None means the paper's Table 1 rule."""
    if isinstance(words, str):
        if words == "all":
            return np.arange(len(WORDS))
        if words == "paper":
            return None
        words = (words,)
    rows = []
    for w in words:
        if w not in WORDS:
            raise ValueError(f"words must be 'all', 'paper' or names from {WORDS}; got {w!r}")
        rows.append(WORDS.index(w))
    if not rows:
        raise ValueError("words must name at least one Dubins word")
    return np.array(sorted(set(rows)), dtype=np.intp)


# --------------------------------------------------------------------------------------------
# The batched core
# --------------------------------------------------------------------------------------------
def _circle_pair(ax, az, bx, bz, fallback):
    """Distance and direction (rad) from centre a to centre b; ``fallback`` where they coincide."""
    dx = bx - ax
    dz = bz - az
    dist = np.sqrt(dx * dx + dz * dz)
    direction = np.where(dist > COINCIDENT_CENTRES, np.arctan2(dz, dx), fallback)
    return dist, direction


def word_segments(q0: NDArray[np.float64], q1: NDArray[np.float64],
                  radius: NDArray[np.float64]) -> NDArray[np.float64]:
    """Segment lengths of every word, for validated inputs.

    Args:
        q0: ``(M, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        q1: ``(M, 3)`` goal poses.
        radius: ``(M,)`` turning radii, m, > 0.

    Returns:
        ``(6, M, 3)`` segment lengths in metres, word order ``WORDS``; ``inf`` where the word
        has no path (LSR/RSL with overlapping circles, CCC with circles more than 4R apart).
    """
    inv_r = 1.0 / radius
    x0, z0, psi0 = q0[:, 0] * inv_r, q0[:, 1] * inv_r, q0[:, 2]
    x1, z1, psi1 = q1[:, 0] * inv_r, q1[:, 1] * inv_r, q1[:, 2]
    s0, c0, s1, c1 = np.sin(psi0), np.cos(psi0), np.sin(psi1), np.cos(psi1)
    # Unit-radius turning centres (Appendix B): left at psi + pi/2, right at psi - pi/2.
    l0x, l0z, r0x, r0z = x0 - s0, z0 + c0, x0 + s0, z0 - c0
    l1x, l1z, r1x, r1z = x1 - s1, z1 + c1, x1 + s1, z1 - c1

    seg = np.full((6, q0.shape[0], 3), np.inf)
    d_ll, phi_ll = _circle_pair(l0x, l0z, l1x, l1z, psi0)
    d_rr, phi_rr = _circle_pair(r0x, r0z, r1x, r1z, psi0)
    d_lr, phi_lr = _circle_pair(l0x, l0z, r1x, r1z, psi0)
    d_rl, phi_rl = _circle_pair(r0x, r0z, l1x, l1z, psi0)

    # LSL / RSR: outer tangent, straight piece parallel to the line of centres.
    seg[0, :, 0], seg[0, :, 1], seg[0, :, 2] = mod_2pi(phi_ll - psi0), d_ll, mod_2pi(psi1 - phi_ll)
    seg[3, :, 0], seg[3, :, 1], seg[3, :, 2] = mod_2pi(psi0 - phi_rr), d_rr, mod_2pi(phi_rr - psi1)

    # LSR / RSL: inner tangent, exists when the circles do not overlap (D >= 2).
    for row, dist, phi, sense in ((1, d_lr, phi_lr, 1.0), (2, d_rl, phi_rl, -1.0)):
        ok = dist * dist >= 4.0 - TANGENCY_TOL
        straight = np.sqrt(np.maximum(dist[ok] ** 2 - 4.0, 0.0))
        theta = phi[ok] + sense * np.arctan2(2.0, straight)
        seg[row, ok, 0] = mod_2pi(sense * (theta - psi0[ok]))
        seg[row, ok, 1] = straight
        seg[row, ok, 2] = mod_2pi(sense * (theta - psi1[ok]))

    # RLR / LRL: a middle circle tangent to both, exists when D <= 4; two mirror solutions.
    for row, dist, phi, sense in ((4, d_rr, phi_rr, -1.0), (5, d_ll, phi_ll, 1.0)):
        ok = dist <= 4.0 + TANGENCY_TOL
        half_apex = np.arccos(np.clip(dist[ok] * 0.25, -1.0, 1.0))
        best = np.full((int(ok.sum()), 3), np.inf)
        for side in (1.0, -1.0):
            # Headings at the two tangency points: a circle of turning sense s (+1 L, -1 R)
            # touches its neighbour where the heading is (direction to neighbour) + s*pi/2.
            # The middle circle turns the other way; by the isosceles triangle of centres
            # (sides 2, 2, D) its direction to the goal circle is phi - side*half_apex.
            theta1 = phi[ok] + side * half_apex + sense * _HALF_PI
            theta2 = phi[ok] - side * half_apex - sense * _HALF_PI
            cand = np.stack([mod_2pi(sense * (theta1 - psi0[ok])),
                             mod_2pi(-sense * (theta2 - theta1)),
                             mod_2pi(sense * (psi1[ok] - theta2))], axis=1)
            shorter = cand.sum(axis=1) < best.sum(axis=1)
            best[shorter] = cand[shorter]
        seg[row, ok] = best

    seg *= radius[None, :, None]
    return seg


def word_segments_compiled(q0: NDArray[np.float64], q1: NDArray[np.float64],
                           radius: NDArray[np.float64]) -> NDArray[np.float64]:
    """``word_segments`` by its compiled twin ``_dubins_kernel.exact_word_segments`` (the same
    operations in the same order), or by itself when numba's JIT is off. Same arguments and
    result; what the paths a plan keeps are built from (a few microseconds, not hundreds)."""
    if jit_disabled():
        return word_segments(q0, q1, radius)

    seg = np.empty((len(WORDS), q0.shape[0], 3))
    exact_word_segments(np.ascontiguousarray(q0), np.ascontiguousarray(q1),
                        np.ascontiguousarray(radius), seg)
    return seg


def _paper_word_codes(q0: NDArray[np.float64], q1: NDArray[np.float64]) -> NDArray[np.intp]:
    """The paper's Table 1 word for each pair, from the quadrants of alpha and beta.

    alpha and beta are the start and goal headings measured from the start->goal line (Sec.
    3.1.1, Fig. 2). "First/second quadrant" is read as ``[0, pi)``, "third/fourth" as
    ``[pi, 2*pi)``. Coincident positions use the +x axis as the line.

    Table 1: (I/II, I/II) -> RSL, (I/II, III/IV) -> RSR, (III/IV, I/II) -> LSL,
    (III/IV, III/IV) -> LSR.
    """
    line = np.arctan2(q1[:, 1] - q0[:, 1], q1[:, 0] - q0[:, 0])
    alpha_upper = mod_2pi(q0[:, 2] - line) < np.pi
    beta_upper = mod_2pi(q1[:, 2] - line) < np.pi
    rsl, rsr, lsl, lsr = (WORDS.index(w) for w in ("RSL", "RSR", "LSL", "LSR"))
    return np.where(alpha_upper, np.where(beta_upper, rsl, rsr), np.where(beta_upper, lsl, lsr))


def choose_words(seg: NDArray[np.float64], q0: NDArray[np.float64], q1: NDArray[np.float64],
                  words: WordSelection) -> NDArray[np.intp]:
    """Word code per pair: the shortest allowed word, or the paper's Table 1 rule."""
    lengths = seg.sum(axis=2)  # (6, M), inf where a word has no path
    rows = _word_rows(words)
    if rows is not None:
        return rows[np.argmin(lengths[rows], axis=0)]
    codes = _paper_word_codes(q0, q1)
    infeasible = ~np.isfinite(lengths[codes, np.arange(lengths.shape[1])])
    if infeasible.any():
        # Table 1's inner-tangent words do not exist when the circles overlap; the paper is
        # silent on that case, so fall back to the shortest CSC word, which always exists.
        codes = np.where(infeasible, np.argmin(lengths[:4], axis=0), codes)
    return codes


def shortest_lengths(q0s: ArrayLike, q1s: ArrayLike, radii: ArrayLike,
                     words: WordSelection = "all",
                     backend: Literal["auto", "numba", "numpy"] = "auto",
                     ) -> tuple[NDArray[np.float64], NDArray[np.str_]]:
    """Dubins path lengths for many pose pairs at once.

    Args:
        q0s: ``(M, 3)`` start poses ``(x_m, z_m, psi_rad)`` (or ``(3,)`` for one pair).
        q1s: ``(M, 3)`` goal poses.
        radii: turning radius in metres, scalar or ``(M,)``; must be > 0.
        words: ``"all"`` (shortest of the six words), ``"paper"`` (the word of the paper's
            Table 1 quadrant rule among the four CSC words) or a list of allowed word names.
        backend: ``"numba"`` (compiled loop, the fast path), ``"numpy"`` (the vectorised
            reference) or ``"auto"`` (numba unless ``NUMBA_DISABLE_JIT`` is set).

    Returns:
        ``(lengths, words)``: ``(M,)`` float64 metres and ``(M,)`` word names.

    Raises:
        ValueError: wrong shapes, non-finite poses, radius <= 0, unknown word or backend.
    """
    lengths, codes = shortest_length_codes(q0s, q1s, radii, words, backend)
    return lengths, _WORD_ARRAY[codes]


def shortest_length_codes(q0s: ArrayLike, q1s: ArrayLike, radii: ArrayLike,
                          words: WordSelection = "all",
                          backend: Literal["auto", "numba", "numpy"] = "auto",
                          ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """As ``shortest_lengths`` but with integer word codes (indices into ``WORDS``)."""
    q0 = as_pose_array(q0s, "q0s")
    q1 = as_pose_array(q1s, "q1s")
    if q0.shape != q1.shape:
        raise ValueError(f"q0s and q1s must have the same shape; got {q0.shape} and {q1.shape}")
    radius = as_radii(radii, q0.shape[0])
    _word_rows(words)  # an unknown word is refused before any work
    if backend not in ("auto", "numba", "numpy"):
        raise ValueError(f"backend must be 'auto', 'numba' or 'numpy'; got {backend!r}")
    if backend == "auto":
        backend = "numpy" if jit_disabled() else "numba"
    if backend == "numba":

        allowed, paper = kernel_word_args(words)
        lengths = np.empty(q0.shape[0])
        codes = np.empty(q0.shape[0], dtype=np.intp)
        shortest_kernel(np.ascontiguousarray(q0), np.ascontiguousarray(q1),
                        np.ascontiguousarray(radius), allowed, paper, lengths, codes)
        return lengths, codes
    seg = word_segments(q0, q1, radius)
    codes = choose_words(seg, q0, q1, words)
    return seg[codes, np.arange(q0.shape[0])].sum(axis=1), codes


def all_pairs_lengths(q0: NDArray[np.float64], q1: NDArray[np.float64], radius: float,
                      words: WordSelection) -> NDArray[np.float64]:
    """Shortest length from every start to every goal of every set, for validated inputs:
    ``(N, 3)`` starts, ``(C, G, 3)`` goal sets, one radius (m); returns ``(C, N, G)`` m.
    The lengths of ``shortest_length_codes`` pair by pair (compiled: each pose's sine and
    cosine taken once; without the JIT, that function on the broadcast pairs)."""
    c, g, n = q1.shape[0], q1.shape[1], q0.shape[0]
    if jit_disabled():
        p0 = np.broadcast_to(q0[None, :, None, :], (c, n, g, 3)).reshape(-1, 3)
        p1 = np.broadcast_to(q1[:, None, :, :], (c, n, g, 3)).reshape(-1, 3)
        return shortest_length_codes(p0, p1, radius, words)[0].reshape(c, n, g)

    allowed, paper = kernel_word_args(words)
    lengths = np.empty((c, n, g))
    all_pairs_kernel(np.ascontiguousarray(q0), np.ascontiguousarray(q1), float(radius),
                     allowed, paper, lengths)
    return lengths


def radius_grid_lengths(q0: NDArray[np.float64], q1: NDArray[np.float64],
                        radii: NDArray[np.float64], words: WordSelection) -> NDArray[np.float64]:
    """Shortest length of each pair at each radius, for validated inputs: ``(N, 3)`` starts
    and goals, ``(K,)`` radii (m); returns ``(N, K)`` m. The lengths of
    ``shortest_length_codes`` pair by pair (compiled: each pair's sines and cosines taken
    once; without the JIT, that function on the repeated pairs)."""
    n, k = q0.shape[0], radii.shape[0]
    if jit_disabled():
        return shortest_length_codes(np.repeat(q0, k, axis=0), np.repeat(q1, k, axis=0),
                                     np.tile(radii, n), words)[0].reshape(n, k)

    allowed, paper = kernel_word_args(words)
    lengths = np.empty((n, k))
    radius_grid_kernel(np.ascontiguousarray(q0), np.ascontiguousarray(q1),
                       np.ascontiguousarray(radii, dtype=np.float64), allowed, paper, lengths)
    return lengths


def kernel_word_args(words: WordSelection) -> tuple[NDArray[np.bool_], bool]:
    """The word selection as ``shortest_kernel`` takes it: ``(6,)`` eligible words, and
    whether the paper's Table 1 rule picks the word instead."""
    rows = _word_rows(words)
    allowed = np.zeros(len(WORDS), dtype=np.bool_)
    if rows is not None:
        allowed[rows] = True
    return allowed, rows is None


def jit_disabled() -> bool:
    """True when numba's JIT is switched off (``NUMBA_DISABLE_JIT=1``): compiled loops then
    run as slow Python, and the numpy references are used instead."""
    from numba import config

    return bool(getattr(config, "DISABLE_JIT"))  # noqa: B009 (set at run time by numba)
