"""Compiled per-step bookkeeping of the core, after the plant has moved: the step's events
(arrival, collision), the clock, progress along the paths, misses, who flies on, the ETAs
and their team mean, the online metrics and every reward term, in one pass over (B, N).

At N = 4 these are some forty numpy operations of a few numbers each, a microsecond of
overhead apiece; here they are one call. The rules are documented where they are defined
(``events.py``: the events; ``core.py``: misses, ETA and team mean; ``rewards.py``: the
reward terms); this module is their only implementation, and ``tests/test_kernel_twins.py``
holds it equal, to the bit, to the same rules written out in numpy.

Sums follow numpy's order where numpy's result is what a test or a face compares against:
a team's sum over its UAVs is numpy's pairwise sum (``_pairwise``), and the reward terms are
added in ``TERMS`` order.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uav_coop_env.geometry._projection_kernel import project
from uav_coop_env.sim._step_kernels import step_events

#: Reward term rows of the ``terms`` array (``rewards.TERMS`` order).
(T_PROGRESS, T_CROSS, T_TIMING, T_SMOOTH, T_SEPARATION, T_ARRIVAL, T_SPREAD, T_HEADING,
 T_COLLISION, T_MISS) = range(10)
N_TERMS = 10


@njit(cache=True)
def _pairwise(a, lo, n):
    """The sum of ``a[lo:lo + n]`` in numpy's pairwise order (``add.reduce`` over a contiguous
    axis) for n <= 128, which covers every team (``n_uavs`` <= 64): a plain loop below 8
    values, else eight running sums. Above 128 numpy halves the range and recurses; a
    compiled recursion does not survive numba's cache, so that case is not written here."""
    if n < 8:
        res = 0.0
        for i in range(n):
            res += a[lo + i]
        return res
    r = np.empty(8)
    for j in range(8):
        r[j] = a[lo + j]
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += a[lo + i + j]
        i += 8
    res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def expected_arrivals(time_s, lengths, s, ground_velocity, arrival_time, out):
    """``out`` (B, N): the arrival time where arrived, else now + distance to go / ground
    speed (at least 1 m/s)."""
    nb, nn = s.shape
    for b in range(nb):
        for i in range(nn):
            if math.isfinite(arrival_time[b, i]):
                out[b, i] = arrival_time[b, i]
            else:
                gx, gz = ground_velocity[b, i, 0], ground_velocity[b, i, 1]
                speed = max(math.sqrt(gx * gx + gz * gz), 1.0)
                out[b, i] = time_s[b] + max(lengths[b, i] - s[b, i], 0.0) / speed


@njit(cache=True)
def team_means(eta, known, out):
    """``out`` (B,): the mean of ``eta`` (B, N) over the ``known`` agents of each team (over
    all of them where none is)."""
    nb, nn = eta.shape
    row = np.empty(nn)
    for b in range(nb):
        count = 0
        for i in range(nn):
            row[i] = eta[b, i] if known[b, i] else 0.0
            count += known[b, i]
        if count > 0:
            out[b] = _pairwise(row, 0, nn) / count
        else:
            out[b] = _pairwise(eta[b], 0, nn) / nn


@njit(cache=True)
def bookkeeping(pos0, pos1, psi0, psi1, slots, flying, actions, overload_change, t0, steps,
                settings, weights, tx, tz, tpsi, run_starts, run_records, rows, back, window,
                lengths, s_earlier,
                arrival_time, arrival_pose, collided_ever, ground_velocity, s, cross,
                path_psi, miss_counted, last_action, min_separation, max_overload_change,
                time_s, flags, nearest, eta, team, terms, rewards, pair_tau, pair_dist):
    """One step's bookkeeping; every array is (B, N) unless noted, ``_ever``/state arrays
    are updated in place and the rest are outputs.

    Args (inputs): ``pos0``/``pos1`` (B, N, 2) and ``psi0``/``psi1`` the poses before and
    after the plant; ``slots`` (B, N, 3); ``flying``; ``actions`` (B, N, 2);
    ``overload_change``; ``t0`` (B,) the clock before; ``steps`` (B,) steps taken (+1 here);
    ``settings`` (dt, capture radius, collision distance, safety distance, max cycles,
    path-table sample spacing); ``weights`` the ``RewardWeights`` in ``TERMS`` order of
    use (progress, cross_track, timing, smoothness, separation, arrival_bonus,
    arrival_spread, heading_error, collision, miss); the path table (``tx``, ``tz``,
    ``tpsi`` (P, N, K), its runs ``run_starts`` and ``run_records`` (``ReferenceTable.runs``),
    ``rows`` (B,), ``back``, ``window``) and ``lengths``; ``s_earlier`` the arc lengths
    a step before ``s`` (the projection's prefetch hints, ``_reference_kernel.project``).

    ``s`` holds the along-track positions before the step and gets those after (``cross``,
    ``path_psi`` with them). The heading-error reward term is left at 0: it needs the
    arrival's heading error, which the caller adds where someone arrived (rare).

    ``flags`` (5, B, N) gets, in this order, who arrived, collided, was truncated, missed
    (counted once) this step, and who flies on.

    Returns ``(pairs closer than the collision distance, arrivals, UAVs that left by
    collision or truncation)`` of the step, so the caller looks for any only when there is
    one.
    """
    arrived, collided, truncated, missed, active = flags[0], flags[1], flags[2], flags[3], \
        flags[4]
    nb, nn = flying.shape
    dt, capture, collision_m, safety_m = settings[0], settings[1], settings[2], settings[3]
    max_cycles, ds = settings[4], settings[5]
    slot_tau = np.empty((nb, nn))
    slot_dist = np.empty((nb, nn))
    step_events(pos0, pos1, slots, flying, slot_tau, slot_dist, pair_tau, pair_dist)
    s_prev = s.copy()
    project(tx, tz, tpsi, run_starts, run_records, rows, ds, pos1, s_prev, s_earlier, back,
            window, s, cross, path_psi, False)
    n_crash_pairs, n_arrived, n_left = 0, 0, 0
    for b in range(nb):
        time_s[b] = t0[b] + dt
        steps[b] += 1
        out_of_time = steps[b] >= max_cycles
        for i in range(nn):
            for j in range(i + 1, nn):
                n_crash_pairs += pair_dist[b, i, j] < collision_m
        step_nearest = math.inf
        step_change = -math.inf
        for i in range(nn):
            # Events (events.py): the slot approach within the capture radius before the
            # step's end; a pair closer than the collision distance; whichever came first.
            got_there = flying[b, i] and slot_dist[b, i] <= capture and slot_tau[b, i] < 1.0
            crash, crash_tau, near = False, math.inf, math.inf
            for j in range(nn):
                d = pair_dist[b, i, j]
                near = min(near, d)
                if d < collision_m:
                    crash = True
                    crash_tau = min(crash_tau, pair_tau[b, i, j])
            if crash:
                got_there = got_there and slot_tau[b, i] < crash_tau
            arrived[b, i] = got_there
            collided[b, i] = crash and not got_there
            nearest[b, i] = near
            step_nearest = min(step_nearest, near)
            step_change = max(step_change, overload_change[b, i])
            if got_there:
                n_arrived += 1
                tau = slot_tau[b, i]
                arrival_time[b, i] = t0[b] + tau * dt
                for k in range(2):
                    arrival_pose[b, i, k] = pos0[b, i, k] + tau * (pos1[b, i, k] - pos0[b, i, k])
                arrival_pose[b, i, 2] = psi0[b, i] + tau * (psi1[b, i] - psi0[b, i])
            collided_ever[b, i] = collided_ever[b, i] or collided[b, i]
            ended = arrived[b, i] or collided[b, i]
            truncated[b, i] = flying[b, i] and not ended and out_of_time
            n_left += collided[b, i] or truncated[b, i]
            # Progress (CoopCore._bookkeep): ground velocity, a miss counted once, who
            # flies on.
            if flying[b, i]:
                for k in range(2):
                    ground_velocity[b, i, k] = (pos1[b, i, k] - pos0[b, i, k]) / dt
                    last_action[b, i, k] = actions[b, i, k]
            past_end = (flying[b, i] and not arrived[b, i]
                        and s[b, i] > lengths[b, i] + capture)
            missed[b, i] = (past_end or truncated[b, i]) and not miss_counted[b, i]
            miss_counted[b, i] = miss_counted[b, i] or missed[b, i]
            active[b, i] = flying[b, i] and not ended and not truncated[b, i]
        min_separation[b] = min(min_separation[b], step_nearest)
        max_overload_change[b] = max(max_overload_change[b], step_change)
    expected_arrivals(time_s, lengths, s, ground_velocity, arrival_time, eta)
    known = np.empty((nb, nn), dtype=np.bool_)
    for b in range(nb):
        for i in range(nn):
            known[b, i] = flying[b, i] or math.isfinite(arrival_time[b, i])
    team_means(eta, known, team)
    reward_terms(flying, s, s_prev, lengths, pos0, pos1, cross, eta, team, overload_change,
                 nearest, arrived, collided, missed, arrival_time, safety_m, weights, terms,
                 rewards)
    return n_crash_pairs, n_arrived, n_left


@njit(cache=True)
def reward_terms(flying, s, s_prev, lengths, pos0, pos1, cross, eta, team, overload_change,
                 nearest, arrived, collided, missed, arrival_time, safety_m, w, terms, rewards):
    """Every reward term (``rewards.py``, each as its formula is written there) into
    ``terms`` (10, B, N), the heading-error term 0 (the caller's), and their sum in ``TERMS``
    order into ``rewards``; ``w``: the weights (see ``bookkeeping``)."""
    nb, nn = flying.shape
    for b in range(nb):
        for i in range(nn):
            fly = flying[b, i]
            # Progress counts up to the path's end only: flying past the slot earns nothing
            # (else missing the slot and flying on along the extension would pay).
            progress_m = (min(s[b, i], lengths[b, i]) - min(s_prev[b, i], lengths[b, i])
                          if fly else 0.0)
            dx, dz = pos1[b, i, 0] - pos0[b, i, 0], pos1[b, i, 1] - pos0[b, i, 1]
            flown = math.sqrt(dx * dx + dz * dz)
            cross_m = cross[b, i] if fly else 0.0
            timing = eta[b, i] - team[b] if fly else 0.0
            ratio = progress_m / max(flown, 1e-6)
            terms[T_PROGRESS, b, i] = w[0] * min(max(ratio, -1.0), 1.0)
            terms[T_CROSS, b, i] = -w[1] * abs(cross_m) / 1000.0
            terms[T_TIMING, b, i] = -w[2] * min(abs(timing) / 10.0, 3.0)
            terms[T_SMOOTH, b, i] = -w[3] * abs(overload_change[b, i])
            terms[T_SEPARATION, b, i] = -w[4] * min(max(1.0 - nearest[b, i] / safety_m, 0.0),
                                                    1.0)
            if arrived[b, i]:
                offset = arrival_time[b, i] - team[b]
                terms[T_ARRIVAL, b, i] = w[5]
                terms[T_SPREAD, b, i] = -w[6] * min(abs(offset) / 5.0, 2.0)
            else:
                terms[T_ARRIVAL, b, i] = 0.0
                terms[T_SPREAD, b, i] = 0.0
            terms[T_HEADING, b, i] = 0.0
            terms[T_COLLISION, b, i] = -w[8] if collided[b, i] else 0.0
            terms[T_MISS, b, i] = -w[9] if missed[b, i] else 0.0
            total = terms[0, b, i]
            for k in range(1, N_TERMS):
                total += terms[k, b, i]
            rewards[b, i] = total
