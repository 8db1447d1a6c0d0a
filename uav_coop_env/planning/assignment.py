"""UAV-to-slot assignment that minimises the variance of path lengths (Sec. 3.1.2).

Given a length matrix ``L[i, j]`` (UAV i flying to slot j), find the permutation ``perm``
minimising ``var_i L[i, perm[i]]``.

* N <= ``exact_max_n``: every permutation is evaluated, vectorised over many candidate rings
  at once (exact).
* Larger N: variance is ``mean_i (L[i, perm[i]] - T)^2`` at ``T`` = the mean, and for a fixed
  ``T`` that is a linear assignment problem. We alternate: solve the assignment for ``T``
  (Hungarian method, O(N^3)), set ``T`` to the mean of the assigned lengths, repeat until the
  assignment stops changing, from several starting ``T``. Each pass cannot increase the
  variance, but the result is a local optimum, not a proven global one.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numba import njit, types
from numba.typed import Dict
from numpy.typing import NDArray


@njit(cache=True)
def hungarian(cost: NDArray[np.float64]) -> NDArray[np.int64]:
    """Minimum-cost perfect assignment of a square cost matrix (Kuhn-Munkres, O(n^3)).

    Why ours and not SciPy's ``linear_sum_assignment``: alone, SciPy's is as fast, but the
    iterated search below calls it thousands of times per plan from a compiled loop, which
    SciPy's would turn into a Python loop.

    Shortest augmenting paths with row/column potentials: each row is added in turn and the
    potentials are shifted by the smallest reduced cost until a free column is reached. The
    columns not yet visited are kept in a list in increasing order (the scan then skips the
    visited ones without testing each), and the scan's two running minima are selects, not
    branches (the comparisons depend on the data, so branches would often mispredict): the
    same arithmetic in the same order as the plain form, and the same first minimum on ties.

    Args:
        cost: ``(n, n)`` finite costs.

    Returns:
        ``(n,)`` column assigned to each row.
    """
    n = cost.shape[0]
    u = np.zeros(n + 1)
    v = np.zeros(n + 1)
    owner = np.zeros(n + 1, dtype=np.int64)  # owner[j]: row (1-based) holding column j; 0 free
    came_from = np.zeros(n + 1, dtype=np.int64)
    min_reduced = np.empty(n + 1)
    unvisited = np.empty(n, dtype=np.int64)  # columns (1-based) not visited, increasing
    visited = np.empty(n + 1, dtype=np.int64)  # columns visited, column 0 first
    for row in range(1, n + 1):
        owner[0] = row
        col = 0
        min_reduced[:] = math.inf
        n_unvisited, n_visited = n, 0
        for k in range(n):
            unvisited[k] = k + 1
        while True:
            visited[n_visited] = col
            n_visited += 1
            r = owner[col]
            u_r, cost_r = u[r], cost[r - 1]
            delta = math.inf
            nearest = 0  # position in ``unvisited`` of the column of least reduced cost
            for k in range(n_unvisited):
                j = unvisited[k]
                reduced = cost_r[j - 1] - u_r - v[j]
                least = min_reduced[j]
                lower = reduced < least
                least = reduced if lower else least
                min_reduced[j] = least
                came_from[j] = col if lower else came_from[j]
                closer = least < delta
                delta = least if closer else delta
                nearest = k if closer else nearest
            for k in range(n_visited):
                j = visited[k]
                u[owner[j]] += delta
                v[j] -= delta
            for k in range(n_unvisited):
                min_reduced[unvisited[k]] -= delta
            col = unvisited[nearest]
            for k in range(nearest, n_unvisited - 1):  # visited now: out of the list
                unvisited[k] = unvisited[k + 1]
            n_unvisited -= 1
            if owner[col] == 0:
                break
        while col != 0:  # flip the augmenting path
            prev = came_from[col]
            owner[col] = owner[prev]
            col = prev
    result = np.empty(n, dtype=np.int64)
    for j in range(1, n + 1):
        result[owner[j] - 1] = j - 1
    return result


@njit(cache=True)
def _iterated_assignment(lengths: NDArray[np.float64], n_starts: int) -> NDArray[np.int64]:
    """Local minimum of the length variance for one ``(n, n)`` matrix (see module doc).

    After its first pass a start's search is a function of its assignment alone (the next
    target is the mean length it assigns), so a start that reaches an assignment an earlier
    start passed through, on the way to a fixed point it reached within the pass limit,
    would follow that start to the same fixed point: it stops there, with the result it
    would have given (no better than the best so far). Kept are the assignments of such
    converged searches, with how many passes each still needed."""
    max_passes = 50
    n = lengths.shape[0]
    flat = np.sort(lengths.ravel())
    best = np.arange(n)
    best_var = math.inf
    seen = np.empty((n_starts * max_passes, n), dtype=np.int64)
    seen_left = np.empty(n_starts * max_passes, dtype=np.int64)
    index = Dict.empty(key_type=types.int64, value_type=types.int64)  # hash -> row of seen
    n_seen = 0
    trail = np.empty((max_passes, n), dtype=np.int64)
    for k in range(n_starts):
        target = flat[(k * (flat.size - 1)) // max(n_starts - 1, 1)]
        perm = np.full(n, -1, dtype=np.int64)
        converged, joined, passes = False, False, 0
        for p in range(max_passes):
            new = hungarian((lengths - target) ** 2)
            if (new == perm).all():
                converged = True
                break
            perm = new
            trail[p] = perm
            passes = p + 1
            h = _perm_hash(perm)
            row = index[h] if h in index else -1
            if row >= 0 and (seen[row] == perm).all() and p + seen_left[row] < max_passes:
                joined = True
                break
            chosen = np.array([lengths[i, perm[i]] for i in range(n)])
            target = chosen.mean()
        if joined:
            continue
        if converged:  # every assignment on the way leads here within the pass limit
            for p in range(passes):
                h = _perm_hash(trail[p])
                if h not in index:
                    index[h] = n_seen
                    seen[n_seen] = trail[p]
                    seen_left[n_seen] = passes - p  # passes still needed, the last included
                    n_seen += 1
        chosen = np.array([lengths[i, perm[i]] for i in range(n)])
        var = chosen.var()
        if var < best_var:
            best_var = var
            best = perm.copy()
    return best


@njit(cache=True, inline="always")
def _perm_hash(perm: NDArray[np.int64]) -> int:
    """An int64 hash of an assignment (a hit is checked against the assignment itself)."""
    h = 1469598103934665603
    for v in perm:
        h = (h ^ (v + 1)) * 1099511628211
    return h


def min_variance_assignments(lengths: NDArray[np.float64], exact_max_n: int = 6,
                             n_starts: int = 8) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Best assignment for each of many candidate length matrices.

    Args:
        lengths: ``(C, N, N)`` path lengths, m: candidate c, UAV i, slot j.
        exact_max_n: enumerate all N! permutations up to this N.
        n_starts: starting targets for the iterated Hungarian method (larger N).

    Returns:
        ``(perms, variances)``: ``(C, N)`` slot of each UAV and ``(C,)`` length variance, m^2.
    """
    lengths = np.asarray(lengths, dtype=np.float64)
    n_cand, n, _ = lengths.shape
    rows = np.arange(n)
    if n <= exact_max_n:
        perms = np.array(list(itertools.permutations(range(n))), dtype=np.intp)  # (P, N)
        chosen = lengths[:, rows[None, :], perms]  # (C, P, N)
        variances = chosen.var(axis=2)
        best = np.argmin(variances, axis=1)
        return perms[best], variances[np.arange(n_cand), best]
    perms = np.stack([_iterated_assignment(lengths[c], n_starts) for c in range(n_cand)])
    chosen = lengths[np.arange(n_cand)[:, None], rows[None, :], perms]
    return perms.astype(np.intp), chosen.var(axis=1)
