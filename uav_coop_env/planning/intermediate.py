"""The virtual "intermediate point" of Eq. (4).

Each UAV's path is split at its midpoint (by arc length); the path becomes two Dubins paths,
start -> midpoint and midpoint -> terminal slot, and the heading at the midpoint is a free
choice in 0, 1, ..., 359 deg. Eq. (4) picks the N headings minimising the variance of the N
total lengths: a search over 360^N combinations, done exactly here without enumerating them
(``min_variance_selection``). Beyond the paper, ``refine_to_common_length`` then moves each
heading continuously so every path hits the same length.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.angles import wrap_to_pi
from uav_coop_env.geometry.dubins import jit_disabled, kernel_word_args, shortest_length_codes

_BISECTION_STEPS = 50
#: A refined heading is accepted when its path length is this close to the common length, m.
REFINE_TOLERANCE_M = 1e-6


def _median(values: NDArray[np.float64]) -> float:
    """``np.median(values)`` to the bit, by one partition (numpy's wrapper costs more than
    the partition): the middle value, or the mean of the two middle values of an even count,
    the mean taken as numpy's is, summed from +0.0 (so a median of -0.0 is +0.0)."""
    flat = values.ravel()
    half = flat.size // 2
    if flat.size % 2:
        return float(0.0 + np.partition(flat, half)[half])
    middle = np.partition(flat, (half - 1, half))
    return float((0.0 + middle[half - 1] + middle[half]) / 2.0)


def min_variance_selection(values: NDArray[np.float64]) -> tuple[NDArray[np.intp], float]:
    """Pick one value per row so that the variance of the picks is smallest (exact).

    Why a sweep is exact: for picks ``x`` and any number ``m``, ``sum_i (x_i - m)^2 >=
    N var(x)``, with equality at ``m = mean(x)``. So min var = min over m of
    ``sum_i min_{x in row i} (x - m)^2 / N``: for each m every row takes its value *nearest*
    to m. Sliding m from -inf to +inf, a row's nearest value only changes at midpoints of
    consecutive sorted values, so there are at most ``N (K - 1) + 1`` distinct selections.
    Sorting those midpoints and updating the running sum and sum of squares (values centred
    first, to avoid cancellation) visits all of them in O(NK log NK); the optimum is among
    them because the optimal picks are the nearest-value selection for m = their mean.
    Ties go to the selection with the smallest m (the shortest paths).

    Args:
        values: ``(N, K)`` candidate values (e.g. path lengths, m) per row.

    Returns:
        ``(indices, variance)``: ``(N,)`` column picked in each row, and the variance.
    """
    values = np.asarray(values, dtype=np.float64)
    n, k = values.shape
    order = np.argsort(values, axis=1, kind="stable")
    v = np.take_along_axis(values, order, axis=1)
    v = v - _median(v)
    if k == 1:
        return np.zeros(n, dtype=np.intp), float(values[:, 0].var())
    breaks = 0.5 * (v[:, 1:] + v[:, :-1]).ravel()
    d_sum = (v[:, 1:] - v[:, :-1]).ravel()
    d_sq = (v[:, 1:] ** 2 - v[:, :-1] ** 2).ravel()
    owner = np.repeat(np.arange(n), k - 1)
    sweep = np.argsort(breaks, kind="stable")
    sums = np.concatenate(([v[:, 0].sum()], v[:, 0].sum() + np.cumsum(d_sum[sweep])))
    squares = np.concatenate(([np.sum(v[:, 0] ** 2)],
                              np.sum(v[:, 0] ** 2) + np.cumsum(d_sq[sweep])))
    variances = squares / n - (sums / n) ** 2
    best = int(np.argmin(variances))
    steps = np.bincount(owner[sweep[:best]], minlength=n)
    picks = order[np.arange(n), steps]
    return picks.astype(np.intp), float(values[np.arange(n), picks].var())


def split_lengths(starts: NDArray[np.float64], midpoints: NDArray[np.float64],
                  goals: NDArray[np.float64], radii: NDArray[np.float64],
                  headings: NDArray[np.float64], words: str) -> NDArray[np.float64]:
    """Total length through the intermediate point for each UAV and candidate heading.

    Args:
        starts: ``(N, 3)`` start poses.
        midpoints: ``(N, 2)`` intermediate positions, m.
        goals: ``(N, 3)`` goal poses.
        radii: ``(N,)`` turning radii, m.
        headings: ``(N, K)`` intermediate headings, rad.
        words: Dubins word selection.

    Returns:
        ``(N, K)`` lengths start -> (midpoint, heading) -> goal, m (compiled,
        ``_dubins_kernel.split_kernel``, unless the JIT is off: the same lengths).
    """
    if jit_disabled():
        return split_lengths_by_pairs(starts, midpoints, goals, radii, headings, words)
    from uav_coop_env.geometry._dubins_kernel import split_kernel

    allowed, paper = kernel_word_args(words)
    lengths = np.empty(headings.shape)
    s, m, g, r, h = (np.ascontiguousarray(a, dtype=np.float64)
                     for a in (starts, midpoints, goals, radii, headings))
    split_kernel(s, m, g, r, h, allowed, paper, lengths)
    return lengths


def split_lengths_by_pairs(starts: NDArray[np.float64], midpoints: NDArray[np.float64],
                           goals: NDArray[np.float64], radii: NDArray[np.float64],
                           headings: NDArray[np.float64], words: str) -> NDArray[np.float64]:
    """``split_lengths`` as both halves of every candidate in one batch of
    ``shortest_length_codes`` (its reference, and its path without the JIT)."""
    n, k = headings.shape
    poses = np.empty((n, k, 3))
    poses[..., :2] = midpoints[:, None, :]
    poses[..., 2] = headings
    mid = poses.reshape(-1, 3)
    q0 = np.repeat(starts, k, axis=0)
    q1 = np.repeat(goals, k, axis=0)
    r = np.repeat(radii, k)
    both, _ = shortest_length_codes(np.concatenate([q0, mid]), np.concatenate([mid, q1]),
                                    np.concatenate([r, r]), words)
    return (both[: n * k] + both[n * k:]).reshape(n, k)


def _bisect(starts, midpoints, goals, radii, lo, hi, lo_below, target: float, words):
    """The heading bisection of ``refine_to_common_length`` in one compiled call
    (``_bisection_kernel.bisect_headings``): each bracket's end on the side of ``lo_below``
    moves to the midpoint while the length there stays on that side of ``target``."""
    from uav_coop_env.planning._bisection_kernel import bisect_headings

    allowed, paper = kernel_word_args(words)
    lo, hi = np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)
    s, m, g, r = (np.ascontiguousarray(a, dtype=np.float64)
                  for a in (starts, midpoints, goals, radii))
    bisect_headings(s, m, g, r, lo, hi, np.ascontiguousarray(lo_below, dtype=np.bool_), target,
                    allowed, paper, _BISECTION_STEPS)
    return lo, hi


def refine_to_common_length(starts, midpoints, goals, radii, grid: NDArray[np.float64],
                            grid_lengths: NDArray[np.float64], picked_headings: NDArray[np.float64],
                            picked_lengths: NDArray[np.float64], words: str,
                            ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Continuous headings that give every UAV the common length ``T`` (beyond the paper).

    ``T`` is the mean of the picked lengths. A UAV already within ``REFINE_TOLERANCE_M`` of
    ``T`` keeps its pick. For the others, every pair of neighbouring grid headings whose
    lengths straddle ``T`` brackets a solution; all brackets are bisected at once, and each
    UAV takes the accepted solution (length within ``REFINE_TOLERANCE_M`` of ``T``: a bracket
    around a jump of the length, where the shortest word switches, fails) nearest in heading
    to its pick. A UAV with no accepted bracket keeps its pick.

    Args:
        starts: ``(N, 3)`` start poses.
        midpoints: ``(N, 2)`` intermediate positions, m.
        goals: ``(N, 3)`` goal poses.
        radii: ``(N,)`` turning radii, m.
        grid: ``(K,)`` headings, rad, evenly spaced over the circle.
        grid_lengths: ``(N, K)`` lengths on the grid, m.
        picked_headings: ``(N,)`` the Eq. (4) heading per UAV, rad.
        picked_lengths: ``(N,)`` the length at that heading, m.
        words: Dubins word selection.

    Returns:
        ``(headings, lengths)``: ``(N,)`` rad and m.
    """
    n = grid_lengths.shape[0]
    target = picked_lengths.mean()
    headings, lengths = picked_headings.copy(), picked_lengths.copy()
    f = grid_lengths - target
    straddles = (f <= 0) != (np.roll(f, -1, axis=1) <= 0)
    straddles &= (np.abs(picked_lengths - target) > REFINE_TOLERANCE_M)[:, None]
    uav, col = np.nonzero(straddles)
    if uav.size == 0:
        return headings, lengths
    lo = grid[col]
    hi = lo + (grid[1] - grid[0])
    lo_below = f[uav, col] <= 0
    lo, hi = _bisect(starts[uav], midpoints[uav], goals[uav], radii[uav], lo, hi, lo_below,
                    float(target), words)
    sol = 0.5 * (lo + hi)
    sol_len = split_lengths(starts[uav], midpoints[uav], goals[uav], radii[uav],
                            sol[:, None], words)[:, 0]
    ok = np.abs(sol_len - target) <= REFINE_TOLERANCE_M
    dist = np.abs(wrap_to_pi(sol - picked_headings[uav]))
    for i in range(n):  # N is small (agents); the work above is batched over all brackets
        mine = np.flatnonzero((uav == i) & ok)
        if mine.size:
            j = mine[np.argmin(dist[mine])]
            headings[i], lengths[i] = sol[j], sol_len[j]
    return headings, lengths
