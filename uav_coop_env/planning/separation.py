"""Planned separation: how close two UAVs of a plan come when each flies its reference path
at the plan's common pace (every path flown in the planned arrival time T, so UAV i is at
arc length L_i t / T at time t; with the lengths equalised that is V0 for every UAV).

The static planner uses it to deconflict (``PlannerConfig.deconflict``); the flown
separation differs from it by how far each follower strays from its path and its schedule.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.geometry.dubins_path import advance_pose
from uav_coop_env.planning.plan_types import CooperativePlan

#: Time step of the check, s: at 100 m/s two UAVs close at most 100 m between samples on
#: crossing tracks, well under the 500 m the check is for.
PLANNED_SEPARATION_DT_S = 0.5


class PlannedSeparation(NamedTuple):
    """The closest planned approach of any two UAVs of a plan."""

    distance_m: float   #: their distance then, m (inf for a single UAV)
    time_s: float       #: when, s from the start
    pair: tuple[int, int]  #: which two (-1, -1 for a single UAV)


def pairwise_closest_m(plan: CooperativePlan, dt_s: float = PLANNED_SEPARATION_DT_S,
                       after_s: float = 0.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The closest planned approach of every pair of UAVs of ``plan`` flown at the plan's
    common pace, sampled every ``dt_s`` seconds from ``after_s`` to the planned arrival.

    Returns:
        ``(N, N)`` closest distances, m (inf on the diagonal), and ``(N, N)`` times of them,
        s from the start.
    """
    paths = list(plan.reference_paths)
    n = len(paths)
    arrival = plan.arrival_time_s
    t = np.arange(min(after_s, arrival), arrival + dt_s, dt_s)
    lengths = np.array([path.length for path in paths])
    x, z = _positions(paths, np.minimum(t[None, :] * lengths[:, None] / arrival,
                                        lengths[:, None]))
    dx, dz = x[:, None] - x[None, :], z[:, None] - z[None, :]
    d2 = dx * dx + dz * dz  # (N, N, T)
    d2[np.arange(n), np.arange(n)] = np.inf
    k = np.argmin(d2, axis=-1)
    return np.sqrt(np.take_along_axis(d2, k[..., None], axis=-1)[..., 0]), t[k]


def _positions(paths: list, arc_m: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(N, T)`` plane positions of every path at its own ``(N, T)`` arc lengths (within
    ``[0, length]``), all segments of all paths advanced in one call."""
    starts, lengths, kappa = [], [], []
    for path in paths:
        poses = np.concatenate([seg.segment_starts[:3] for seg in path.segments])
        starts.append(poses)
        lengths.append(np.concatenate([seg.segment_lengths for seg in path.segments]))
        kappa.append(np.concatenate([seg.curvatures for seg in path.segments]))
    width = max(len(v) for v in lengths)
    pose = np.zeros((len(paths), width, 3))
    seg_len, curv = np.zeros((len(paths), width)), np.zeros((len(paths), width))
    for i in range(len(paths)):  # ragged (1 to 3 Dubins paths each) -> padded
        m = len(lengths[i])
        pose[i, :m], seg_len[i, :m], curv[i, :m] = starts[i], lengths[i], kappa[i]
        pose[i, m:] = paths[i].segments[-1].segment_starts[3]  # padding: the end pose
    bounds = np.cumsum(seg_len, axis=1) - seg_len  # (N, S) arc length at each segment start
    # The last segment starting at or before s (padding starts at the end: s = length lands
    # on it and advances 0 from the end pose).
    seg = np.clip((bounds[:, None, :] <= arc_m[:, :, None]).sum(axis=-1) - 1, 0, width - 1)
    rows = np.arange(len(paths))[:, None]
    origin = pose[rows, seg]
    x, z, _ = advance_pose(origin[..., 0], origin[..., 1], origin[..., 2],
                           arc_m - bounds[rows, seg], curv[rows, seg])
    return x, z


def planned_separation(plan: CooperativePlan, dt_s: float = PLANNED_SEPARATION_DT_S,
                       after_s: float = 0.0) -> PlannedSeparation:
    """The closest approach of two UAVs of ``plan`` (a ``CooperativePlan``) flown at the
    plan's common pace, sampled every ``dt_s`` seconds from ``after_s`` up to the planned
    arrival (``after_s`` > 0 leaves out the first seconds, where starts a few hundred metres
    apart with arbitrary headings decide the separation whatever the plan)."""
    if len(plan.uavs) < 2:
        return PlannedSeparation(float("inf"), 0.0, (-1, -1))
    closest, when = pairwise_closest_m(plan, dt_s, after_s)
    i, j = (int(v) for v in np.unravel_index(int(np.argmin(closest)), closest.shape))
    return PlannedSeparation(float(closest[i, j]), float(when[i, j]), (min(i, j), max(i, j)))


def conflict_depth_m(closest_m: NDArray[np.float64], separation_m: float) -> float:
    """How far a plan falls short of ``separation_m``, summed over its pairs, m: the sum
    over pairs i < j of ``max(0, separation_m - closest_m[i, j])`` (0: no conflict).
    Summed rather than the worst pair alone so that a change which clears one pair without
    bringing another closer counts as progress."""
    upper = closest_m[np.triu_indices(closest_m.shape[0], 1)]
    return float(np.clip(separation_m - upper, 0.0, None).sum())


#: Horizon of ``start_escape_m``, s: long enough for any pair to turn away from each other
#: (a 90 deg turn at the tightest radius takes ~16 s at V0), short enough that a sustained
#: hard turn does not circle back into the check.
START_ESCAPE_HORIZON_S = 30.0


def start_escape_m(starts: NDArray[np.float64], speed_mps: float, min_radius_m: float,
                   horizon_s: float = START_ESCAPE_HORIZON_S, levels: int = 7,
                   dt_s: float = PLANNED_SEPARATION_DT_S) -> NDArray[np.float64]:
    """What the start geometry allows whatever the plan: for every pair, the largest closest
    approach over the first ``horizon_s`` seconds that any two constant turns give (each UAV
    flies one of ``levels`` curvatures from hard left to hard right at ``min_radius_m``, or
    straight, at ``speed_mps``).

    A pair below the safety distance here is not kept apart by any turn held from the start
    for ``horizon_s``: an estimate of what the starts allow, not a proof (a plan that changes
    its turn sooner is not covered). Give ``min_radius_m`` the vehicle's tightest turn (not
    the planner's) for a generous estimate.

    Args:
        starts: ``(N, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        speed_mps: speed along the path, m/s (the plan's common pace, V0).
        min_radius_m: tightest turn radius, m.
        horizon_s: how long the turns are flown, s.
        levels: curvatures per UAV, evenly spaced over [-1, 1] / ``min_radius_m``.
        dt_s: time step of the check, s.

    Returns:
        ``(N, N)`` distances, m (inf on the diagonal).
    """
    closest = _closest_on_turns(starts, speed_mps, min_radius_m, horizon_s, levels, dt_s)
    best = closest.max(axis=(2, 3))
    best[np.arange(best.shape[0]), np.arange(best.shape[0])] = np.inf
    return best


def escape_from_m(pose: NDArray[np.float64], others: NDArray[np.float64], speed_mps: float,
                  min_radius_m: float, horizon_s: float = START_ESCAPE_HORIZON_S,
                  levels: int = 3, dt_s: float = PLANNED_SEPARATION_DT_S) -> NDArray[np.float64]:
    """``start_escape_m`` of one start against each of ``others``: for each, the largest
    closest approach over the first ``horizon_s`` seconds that two constant turns give, m.
    ``levels`` defaults to the three turns of ``starts_jointly_allow`` (hard left, straight,
    hard right), so a start that one of ``others`` leaves below a distance here can be in no
    team that ``starts_jointly_allow`` accepts at that distance.

    Args:
        pose: ``(3,)`` the start ``(x_m, z_m, psi_rad)``.
        others: ``(K, 3)`` the other starts.
        speed_mps: speed, m/s.
        min_radius_m: tightest turn radius, m.
        horizon_s: how long the turns are flown, s.
        levels: curvatures per UAV, evenly spaced over [-1, 1] / ``min_radius_m``.
        dt_s: time step of the check, s.

    Returns:
        ``(K,)`` distances, m.
    """
    team = np.vstack([np.asarray(others, dtype=np.float64).reshape(-1, 3),
                      np.asarray(pose, dtype=np.float64).reshape(1, 3)])
    if team.shape[0] == 1:  # no others: nothing to keep apart from
        return np.empty(0)
    closest = _closest_on_turns(team, speed_mps, min_radius_m, horizon_s, levels, dt_s,
                                rows=slice(-1, None))  # (1, K + 1, L, L)
    return closest[0, :-1].max(axis=(1, 2))


def starts_jointly_allow(starts: NDArray[np.float64], speed_mps: float, min_radius_m: float,
                         distance_m: float, horizon_s: float = START_ESCAPE_HORIZON_S,
                         levels: int = 3, dt_s: float = PLANNED_SEPARATION_DT_S) -> bool:
    """Whether one choice of constant turns for all UAVs at once (each one of ``levels``
    curvatures, as in ``start_escape_m``) keeps every pair at least ``distance_m`` apart over
    the first ``horizon_s`` seconds.

    ``start_escape_m`` asks each pair alone, so a UAV may need one turn for one neighbour and
    another for the next; here it flies one. Exact (``joint_choice``); its time can grow
    exponentially with N (on the ``crowded`` tasks' starts: milliseconds at N = 8, at most
    ~0.6 s at N = 16).

    Args:
        starts: ``(N, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        speed_mps: speed, m/s.
        min_radius_m: tightest turn radius, m.
        distance_m: the separation to keep, m.
        horizon_s: how long the turns are flown, s.
        levels: curvatures per UAV, evenly spaced over [-1, 1] / ``min_radius_m``.
        dt_s: time step of the check, s.
    """
    keeps = _closest_on_turns(starts, speed_mps, min_radius_m, horizon_s, levels,
                              dt_s) >= distance_m  # (N, N, L, L)
    return joint_choice(keeps) is not None


class _OutOfNodes(Exception):
    """``joint_choice`` visited its ``max_nodes``."""


def joint_choice(keeps: NDArray[np.bool_], preferred: NDArray[np.intp] | None = None,
                 max_nodes: int | None = None) -> NDArray[np.intp] | None:
    """One option per UAV such that every pair keeps apart, or None where there is none.

    A backtracking search over the UAVs (the one with the fewest options left first; each
    choice prunes the options of the others, and a branch ends as soon as some UAV has none
    left), exact; its time can grow exponentially with N, so ``max_nodes`` can cap it.

    Args:
        keeps: ``(N, N, L, L)``, ``keeps[i, j, a, b]``: UAVs i and j keep apart when i takes
            option a and j option b (symmetric: ``keeps[j, i, b, a]`` the same).
        preferred: ``(N,)`` the option to try first for each UAV (None: in index order).
        max_nodes: give up after this many partial choices (None: never); giving up also
            returns None, so with a cap None means "none found", not "none exists".

    Returns:
        ``(N,)`` option indices, or None.
    """
    if max_nodes is not None and (isinstance(max_nodes, bool) or not isinstance(
            max_nodes, (int, np.integer)) or max_nodes < 1):
        raise ValueError(f"max_nodes must be None or an integer >= 1; got {max_nodes!r}")
    n, levels = keeps.shape[0], keeps.shape[2]
    chosen = np.full(n, -1, dtype=np.intp)
    visited = 0

    def order(i: int, allowed: NDArray[np.bool_]) -> list[int]:
        options = [int(a) for a in np.flatnonzero(allowed)]
        if preferred is not None and int(preferred[i]) in options:
            options.remove(int(preferred[i]))
            options.insert(0, int(preferred[i]))
        return options

    def search(options: list[NDArray[np.bool_]], open_: list[int]) -> bool:
        nonlocal visited
        if not open_:
            return True
        visited += 1
        if max_nodes is not None and visited > max_nodes:
            raise _OutOfNodes
        i = min(open_, key=lambda k: int(options[k].sum()))
        rest = [k for k in open_ if k != i]
        for a in order(i, options[i]):
            pruned = list(options)
            for k in rest:
                pruned[k] = options[k] & keeps[i, k, a]
            if all(pruned[k].any() for k in rest) and search(pruned, rest):
                chosen[i] = a
                return True
        return False

    try:
        found = search([np.ones(levels, dtype=bool) for _ in range(n)], list(range(n)))
    except _OutOfNodes:
        return None
    return chosen if found else None


def max_min_choice(closest_m: NDArray[np.float64], cap_m: float,
                   preferred: NDArray[np.intp] | None = None, max_nodes: int | None = None
                   ) -> tuple[NDArray[np.intp], float]:
    """One option per UAV whose closest pair keeps the most, up to ``cap_m``: by bisection
    over the pairs' distinct distances, each step one ``joint_choice`` (whether some
    combination keeps every pair at least that far apart; that holds for a distance if it
    holds for any larger one). Exact with ``max_nodes`` None; with a cap, a step that runs
    out counts as "no", so the result keeps at least what it says but may not be the most.

    Args:
        closest_m: ``(N, N, L, L)``, ``closest_m[i, j, a, b]``: how close UAVs i and j come
            when i takes option a and j option b, m (symmetric as in ``joint_choice``).
        cap_m: keeping this much counts as keeping no more, m.
        preferred: ``(N,)`` the option to try first for each UAV (None: in index order).
        max_nodes: ``joint_choice``'s cap, per step.

    Returns:
        ``(N,)`` option indices, and the distance their closest pair keeps (capped), m.
    """
    n = closest_m.shape[0]
    values = np.unique(np.minimum(closest_m[np.triu_indices(n, 1)].ravel(), cap_m))
    low, high = 0, values.size - 1  # every combination keeps values[0]: low holds
    best = joint_choice(closest_m >= values[0], preferred)
    while low < high:
        mid = (low + high + 1) // 2
        found = joint_choice(closest_m >= values[mid], preferred, max_nodes)
        if found is None:
            high = mid - 1
        else:
            low, best = mid, found
    assert best is not None  # values[0] is the least distance of all: always kept
    return best, float(values[low])


def start_separation_bound_m(starts: NDArray[np.float64], speed_mps: float,
                             min_radius_m: float, horizon_s: float = START_ESCAPE_HORIZON_S,
                             dt_s: float = PLANNED_SEPARATION_DT_S) -> NDArray[np.float64]:
    """What the start geometry rules out, whatever the flight: for every pair, an upper bound
    on the closest approach over the first ``horizon_s`` seconds of any two paths flown at
    ``speed_mps`` with turns no tighter than ``min_radius_m`` (any turns, changed at any
    time). Where it is below the safety distance, no plan flown at that speed keeps the pair
    that far apart: a proof, where ``start_escape_m`` (constant turns) is an estimate.

    Why it holds: a UAV whose heading starts at psi_0 and turns at most omega = V / R has
    heading within omega s of psi_0 at time s, so its velocity differs from the straight
    line's by at most 2 V sin(min(omega s, pi) / 2); integrated, it is at most
    D(t) = 4 R (1 - cos(omega t / 2)) from where flying straight would put it (for
    t <= pi / omega; 4 R + 2 V (t - pi / omega) after). By the triangle inequality the pair's
    distance at time t is at most that of their straight lines plus 2 D(t); the bound is the
    least of that over the sampled instants (each sample is a true upper bound at its
    instant, so sampling keeps it one).

    Args:
        starts: ``(N, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        speed_mps: speed along the path, m/s (the plan's common pace, V0).
        min_radius_m: tightest turn radius, m (the planner's for what a plan can do, the
            vehicle's V0^2 / (g n_max) for what any flight at V0 can do).
        horizon_s: the window, s (later instants only loosen the bound).
        dt_s: time step of the samples, s.

    Returns:
        ``(N, N)`` distances, m (inf on the diagonal).
    """
    s = np.asarray(starts, dtype=np.float64)
    t = np.arange(0.0, horizon_s + dt_s, dt_s)
    omega = speed_mps / min_radius_m
    half_turn_s = np.pi / omega
    drift = np.where(t <= half_turn_s,
                     4.0 * min_radius_m * (1.0 - np.cos(0.5 * omega * np.minimum(t, half_turn_s))),
                     4.0 * min_radius_m + 2.0 * speed_mps * (t - half_turn_s))  # D(t), (T,)
    heading = np.column_stack([np.cos(s[:, 2]), np.sin(s[:, 2])])  # (N, 2)
    gap = s[None, :, :2] - s[:, None, :2]  # (N, N, 2): from i to j
    closing = speed_mps * (heading[None, :, :] - heading[:, None, :])  # (N, N, 2)
    straight = gap[:, :, None, :] + closing[:, :, None, :] * t[None, None, :, None]
    bound = (np.hypot(straight[..., 0], straight[..., 1]) + 2.0 * drift).min(axis=-1)
    bound[np.arange(s.shape[0]), np.arange(s.shape[0])] = np.inf
    return bound


class StartVerdict(NamedTuple):
    """What a team's starts decide about keeping a distance over the first
    ``START_ESCAPE_HORIZON_S`` seconds (``start_verdict``)."""

    ruled_out_for_any_flight: bool  #: proven: no flight at V0 within n_max keeps it
    ruled_out_for_any_plan: bool    #: proven: no path no tighter than R_min keeps it
    bound_for_any_plan_m: float     #: the least pair's bound for such paths, m
    one_turn_each_allows: bool      #: one constant turn per UAV keeps it (exact)


def start_verdict(starts: NDArray[np.float64], vehicle: VehicleLimits, min_radius_m: float,
                  distance_m: float) -> StartVerdict:
    """Whether ``starts`` rule ``distance_m`` out, proven (``start_separation_bound_m``: for
    any flight at V0 with turns up to ``vehicle.tightest_turn_radius_m``, and for any path no
    tighter than ``min_radius_m``), and whether one constant turn per UAV at ``min_radius_m``
    allows it (``starts_jointly_allow``; not searched where the bound rules it out).

    Args:
        starts: ``(N, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        vehicle: the vehicle's limits (V0, n_max).
        min_radius_m: the planner's tightest turn, m.
        distance_m: the separation asked for, m.
    """
    speed = vehicle.nominal_speed_mps
    upper = np.triu_indices(np.asarray(starts).shape[0], 1)
    any_flight = start_separation_bound_m(starts, speed, vehicle.tightest_turn_radius_m)
    bound = float(start_separation_bound_m(starts, speed, min_radius_m)[upper].min())
    ruled_out = bound < distance_m
    return StartVerdict(
        ruled_out_for_any_flight=bool(any_flight[upper].min() < distance_m),
        ruled_out_for_any_plan=bool(ruled_out), bound_for_any_plan_m=bound,
        one_turn_each_allows=bool(not ruled_out and starts_jointly_allow(
            starts, speed, min_radius_m, distance_m)))


def _closest_on_turns(starts: NDArray[np.float64], speed_mps: float, min_radius_m: float,
                      horizon_s: float, levels: int, dt_s: float,
                      rows: slice | None = None) -> NDArray[np.float64]:
    """``(N, N, L, L)``: the closest approach of UAVs i and j over the first ``horizon_s``
    seconds when i holds curvature a and j curvature b (``levels`` curvatures evenly spaced
    over [-1, 1] / ``min_radius_m``); with ``rows``, only those UAVs i (``(R, N, L, L)``)."""
    s = np.asarray(starts, dtype=np.float64)
    curvature = np.linspace(-1.0 / min_radius_m, 1.0 / min_radius_m, levels)
    # linspace's middle value can come out as -1e-19 instead of 0 (at 1200 m with 7 levels),
    # and an arc of such a curvature does not move in floating point (the UAV would stay at
    # its start): snap it to the line it stands for.
    curvature[np.abs(curvature) < 1e-9 / min_radius_m] = 0.0
    arc = speed_mps * np.arange(0.0, horizon_s + dt_s, dt_s)
    x, z, _ = advance_pose(s[:, 0, None, None], s[:, 1, None, None], s[:, 2, None, None],
                           arc[None, None, :], curvature[None, :, None])  # (N, L, T)
    picked = slice(None) if rows is None else rows
    dx = x[picked, None, :, None, :] - x[None, :, None, :, :]  # (N or R, N, L, L, T)
    dz = z[picked, None, :, None, :] - z[None, :, None, :, :]
    return np.hypot(dx, dz).min(axis=-1)
