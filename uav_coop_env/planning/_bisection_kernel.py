"""Compiled twins of the planner's two bisections (Eq. (3)'s radius, the refined heading of
Eq. (4)): the same arithmetic as the numpy loops in ``radius.py`` and ``intermediate.py``,
which stay as the reference (``tests/test_planning_kernels.py`` holds them equal to the bit),
without a Python round trip per step. A bisection step is one shortest-path query per pair
on a few pairs, so at reset the round trips, not the geometry, were the cost.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uav_coop_env.geometry._dubins_kernel import shortest_kernel, split_length


@njit(cache=True)
def bisect_radii(q0, q1, lo, hi, target, allowed, paper, steps):
    """``steps`` bisections, in place on ``lo``/``hi``, of the radius at which each pair's
    shortest length reaches ``target``: ``hi`` where the length at the midpoint is at least
    ``target``, else ``lo`` moves to it.

    Args:
        q0: ``(M, 3)`` float64 start poses.
        q1: ``(M, 3)`` float64 goal poses.
        lo: ``(M,)`` float64 lower brackets, m (updated).
        hi: ``(M,)`` float64 upper brackets, m (updated).
        target: the length to reach, m.
        allowed: ``(6,)`` bool eligible words (``dubins.kernel_word_args``).
        paper: whether Table 1's rule picks the word.
        steps: bisection steps.
    """
    m = q0.shape[0]
    mid = np.empty(m)
    lengths = np.empty(m)
    codes = np.empty(m, dtype=np.intp)
    for _ in range(steps):
        for k in range(m):
            mid[k] = 0.5 * (lo[k] + hi[k])
        shortest_kernel(q0, q1, mid, allowed, paper, lengths, codes)
        for k in range(m):
            if lengths[k] >= target:
                hi[k] = mid[k]
            else:
                lo[k] = mid[k]


@njit(cache=True)
def bisect_headings(starts, midpoints, goals, radii, lo, hi, lo_below, target, allowed,
                    paper, steps):
    """``steps`` bisections, in place on ``lo``/``hi``, of the intermediate heading at which
    each bracket's split length (start -> (midpoint, heading) -> goal) crosses ``target``.

    Args:
        starts: ``(M, 3)`` float64 start poses.
        midpoints: ``(M, 2)`` float64 intermediate positions, m.
        goals: ``(M, 3)`` float64 goal poses.
        radii: ``(M,)`` float64, m.
        lo: ``(M,)`` float64 lower heading brackets, rad (updated).
        hi: ``(M,)`` float64 upper heading brackets, rad (updated).
        lo_below: ``(M,)`` bool, whether the length at ``lo`` is at most ``target``.
        target: the common length, m.
        allowed: ``(6,)`` bool eligible words (``dubins.kernel_word_args``).
        paper: whether Table 1's rule picks the word.
        steps: bisection steps.
    """
    m = starts.shape[0]
    unit = np.empty(6)
    sc_start, sc_goal = np.empty(2), np.empty(2)
    for k in range(m):
        sc_start[0], sc_start[1] = math.sin(starts[k, 2]), math.cos(starts[k, 2])
        sc_goal[0], sc_goal[1] = math.sin(goals[k, 2]), math.cos(goals[k, 2])
        for _ in range(steps):
            h = 0.5 * (lo[k] + hi[k])
            length = split_length(starts[k], midpoints[k], h, math.sin(h), math.cos(h),
                                  goals[k], sc_start, sc_goal, radii[k], allowed, paper, unit)
            if (length <= target) == lo_below[k]:
                lo[k] = h
            else:
                hi[k] = h
