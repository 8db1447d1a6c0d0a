"""Compiled fitness and optimiser loop of the swarm planners (``swarm_policies``).

The cost of every particle (one decision for every UAV of the team) is its predicted flight
over the horizon (``swarm_policies`` module docstring), evaluated in one compiled loop. The
headings' cos/sin are advanced by rotating through each step's small heading change (series,
error < 1e-10 below 0.1 rad), so the prediction needs no trigonometric call per step.
Particles are the innermost loop (the arrays are laid out particle-last) and each particle's
arithmetic is the scalar model's in the same order, so the loops vectorise and the costs are
the same to the bit as a particle-at-a-time loop (whole episodes reproduce exactly).
``tests/test_baselines.py`` checks it against a plain numpy implementation
(``tests/swarm_oracle.py``). The same loop, with its ``fast`` switch on
(``team_cost_of_columns``), is the fast kernel's cost (``_fast_team_kernel``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from baselines.swarm.optimizer import initial, keep_best, move
from uav_coop_env.common.angles import rotate_unit, small_turn, wrap_to_pi_into
from uav_coop_env.common.atmosphere import GRAVITY_MPS2 as G

CPSO, PSO = 0, 1
#: Particles a vector register holds (AVX-512: 8 doubles; AVX2 machines take two of 4).
_LANES = 8


class TeamProblem(NamedTuple):
    """One decision's prediction problem for the whole team (N UAVs, horizon H steps).

    Compiled kernels take it as one argument (numba types a named tuple field by field).
    """

    pose: np.ndarray            #: (N, 3) x, z (m), psi (rad) now
    speed: np.ndarray           #: (N,) airspeeds, m/s
    wind: np.ndarray            #: (2,) wind estimate, m/s
    dt: float                   #: decision step, s
    horizon: int                #: H, decision steps predicted
    v_min: float                #: speed range, m/s
    v_max: float
    n_max: float                #: |n_z| limit
    target: np.ndarray          #: (N, 2) Dubins-CPSO waypoint or PSO slot at the horizon, m
    tangent: np.ndarray         #: (N,) reference tangent at the waypoint, rad
    heading_weight: np.ndarray  #: (N,) metres of cost per radian of heading error
    flying: np.ndarray          #: (N,) bool: UAVs still flying
    feedforward: np.ndarray     #: (H, N) overload added to each decision (curvature)
    safety: float               #: predicted separations below this are penalised, m
    collision: float            #: predicted separations below this cost ``crash_penalty``, m
    separation_weight: float    #: weight of the quadratic separation penalty
    spread_weight: float        #: PSO: cost of the predicted arrival spread, m per s
    crash_penalty: float        #: cost of a predicted collision (dominates every other term)
    t_end: float                #: PSO: time at the end of the horizon, s
    slots: np.ndarray           #: (N, 3) terminal slot poses
    centre: np.ndarray          #: (2,) ring centre, m
    terminal: np.ndarray        #: (N,) bool: UAVs in the terminal phase


@njit(cache=True, inline="always")
def _turn_series(a, fast):
    """``(sin a, cos a)`` by ``rotate_unit``'s series (|a| <= 0.3 rad): its divisions by
    constants, or with ``fast`` multiplications by their reciprocals (``angles.small_turn``:
    other last bits)."""
    if fast:
        return small_turn(a)
    a2 = a * a
    return (a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0)))),
            1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (
                1.0 - a2 / 56.0 * (1.0 - a2 / 90.0)))))


@njit(cache=True, inline="always")
def _distance(dx, dz, fast):
    """``hypot(dx, dz)``, or with ``fast`` ``sqrt(dx^2 + dz^2)`` (no library call; other
    last bits)."""
    return math.sqrt(dx * dx + dz * dz) if fast else math.hypot(dx, dz)


@njit(cache=True, inline="always")
def _track_slot(px, pz, psi, sx, sz, best2, at_psi, row, slot_x, slot_z):
    """The closest approach to the slot (sx, sz) so far: where the particles' positions
    ``px``, ``pz`` (P,) are nearer than ``best2`` (squared, m^2), it and the heading and the
    position there (row ``row`` of ``at_psi`` (N, P), ``slot_x``, ``slot_z``) take the new
    values."""
    for p in range(px.shape[0]):
        x_p, z_p = px[p], pz[p]
        d2 = (x_p - sx) ** 2 + (z_p - sz) ** 2
        better = d2 < best2[p]
        best2[p] = d2 if better else best2[p]
        at_psi[row, p] = psi[p] if better else at_psi[row, p]
        slot_x[p] = x_p if better else slot_x[p]
        slot_z[p] = z_p if better else slot_z[p]


# error_model="numpy": a float division without the zero check that raises
# ZeroDivisionError (speeds are >= v_min > 0); that check is a branch that stops the particle
# loops from vectorising.
@njit(cache=True, error_model="numpy", inline="always")
def _predict(xt, q, pos, v_end, psi_end, slot_dist, slot_psi, slot_bearing, fast):  # noqa: C901
    """Fly every particle's decision over the horizon (module docstring), particles in the
    innermost loop: each particle's arithmetic is the scalar model's, in the same order (so
    the results are the same to the bit), and the loops over particles vectorise.

    ``xt`` is the particles transposed, (2N, P); ``fast`` is the fast kernel's arithmetic
    (``_turn_series``). Writes ``pos`` (H, N, 2, P), and per (N, P):
    ``v_end``, ``psi_end`` and, in the rows of terminal UAVs only (the others' are left as
    they were: the cost does not read them), ``slot_dist`` (the closest predicted approach to
    the slot), ``slot_psi`` (heading there) and ``slot_bearing`` (bearing from there to the
    ring centre).

    The exact branch of ``rotate_unit`` (turns over 0.3 rad a step) is only looked for when
    the overload limit and the slowest speed allow such a turn at all."""
    (pose, speed, wind, dt, horizon, v_min, v_max, n_max, target, tangent, heading_weight,
     flying, feedforward, safety, collision, separation_weight, spread_weight, crash_penalty,
     t_end, slots, centre, terminal) = q
    n_p = xt.shape[1]
    n_uav = pose.shape[0]
    c, s, c_new, s_new = np.empty(n_p), np.empty(n_p), np.empty(n_p), np.empty(n_p)
    v, psi, px, pz = np.empty(n_p), np.empty(n_p), np.empty(n_p), np.empty(n_p)
    turn, best2 = np.empty(n_p), np.empty(n_p)
    slot_x, slot_z = np.empty(n_p), np.empty(n_p)
    wx, wz = wind[0], wind[1]
    for i in range(n_uav):
        if not flying[i]:  # the cost reads nothing of a UAV no longer flying
            continue
        # (written so that a speed of zero or below, or NaN, also counts as possible)
        exact_possible = not dt * G * n_max <= 0.29 * min(v_min, speed[i])
        c0, s0 = math.cos(pose[i, 2]), math.sin(pose[i, 2])
        c[:], s[:], psi[:] = c0, s0, pose[i, 2]
        v[:], px[:], pz[:] = speed[i], pose[i, 0], pose[i, 1]
        best2[:] = math.inf
        slot_x[:], slot_z[:] = pose[i, 0], pose[i, 1]
        sx, sz = slots[i, 0], slots[i, 1]
        # The particles' overloads are row i of xt, their speed rates row n_uav + i. The
        # loops index xt and pos in full rather than through row views: numba counts the
        # references of every view it makes (two atomic calls each), and the horizon loop
        # would make hundreds of views an evaluation. The arithmetic is the same.
        rate_row = n_uav + i
        track = terminal[i]
        for k in range(horizon):
            ff = feedforward[k, i]
            if not exact_possible:
                # The turn and the move below in one pass (the same arithmetic per particle):
                # one loop's overhead a step instead of two. The move is written out in both
                # (an inlined helper that writes the arrays kept these loops from vectorising:
                # an evaluation took 3x as long).
                for p in range(n_p):
                    n_k = min(n_max, max(-n_max, xt[i, p] + ff))
                    vp = v[p]
                    a = dt * G * n_k / vp
                    sin_a, cos_a = _turn_series(a, fast)
                    cp, sp = c[p] * cos_a - s[p] * sin_a, s[p] * cos_a + c[p] * sin_a
                    c[p], s[p] = cp, sp
                    psi[p] = psi[p] + a
                    x_p = px[p] + dt * (vp * cp + wx)
                    z_p = pz[p] + dt * (vp * sp + wz)
                    px[p], pz[p] = x_p, z_p
                    v[p] = min(v_max, max(v_min, vp + dt * xt[rate_row, p]))
                    pos[k, i, 0, p], pos[k, i, 1, p] = x_p, z_p
                if track:
                    _track_slot(px, pz, psi, sx, sz, best2, slot_psi, i, slot_x, slot_z)
                continue
            for p in range(n_p):
                n_k = min(n_max, max(-n_max, xt[i, p] + ff))
                a = dt * G * n_k / v[p]
                turn[p] = a
                # rotate_unit's series branch, inlined so the loop stays call-free.
                sin_a, cos_a = _turn_series(a, fast)
                c_new[p] = c[p] * cos_a - s[p] * sin_a
                s_new[p] = s[p] * cos_a + c[p] * sin_a
            # rotate_unit's exact branch where it applies (a separate pass: a max reduction in
            # the loop above would keep it from vectorising), then the move.
            for p in range(n_p):
                if abs(turn[p]) > 0.3:
                    c_new[p], s_new[p] = rotate_unit(c[p], s[p], turn[p])
            for p in range(n_p):
                cp, sp, vp = c_new[p], s_new[p], v[p]
                c[p], s[p] = cp, sp
                psi[p] = psi[p] + turn[p]
                x_p = px[p] + dt * (vp * cp + wx)
                z_p = pz[p] + dt * (vp * sp + wz)
                px[p], pz[p] = x_p, z_p
                v[p] = min(v_max, max(v_min, vp + dt * xt[rate_row, p]))
                pos[k, i, 0, p], pos[k, i, 1, p] = x_p, z_p
            if track:
                _track_slot(px, pz, psi, sx, sz, best2, slot_psi, i, slot_x, slot_z)
        v_end[i, :], psi_end[i, :] = v, psi
        if track:  # one atan2 per UAV, at its predicted closest approach
            for p in range(n_p):
                slot_dist[i, p] = math.sqrt(best2[p])
                slot_bearing[i, p] = math.atan2(centre[1] - slot_z[p], centre[0] - slot_x[p])


@njit(cache=True, error_model="numpy")
def team_cost(x, mode, q):
    """``(P,)`` cost of particles ``x`` ``(P, 2N)`` = (overloads, speed rates) for the
    ``TeamProblem`` ``q``; each predicted step's overload (decision + feed-forward) is limited
    to ``n_max`` as the plant does. Dubins-CPSO UAVs flagged ``terminal`` are scored as the
    mission scores them: the closest predicted approach to their slot (``slots`` (N, 3))
    plus ``heading_weight`` times the heading error at that moment, measured (as the metric
    does) against the bearing from that predicted point to the ring centre ``centre`` (2,),
    instead of the distance to the waypoint."""
    return team_cost_of_columns(np.ascontiguousarray(x.T), mode, q, False)


@njit(cache=True, error_model="numpy")
def team_cost_of_columns(xt, mode, q, fast):
    """``team_cost`` of the particles as columns, ``xt`` ``(2N, P)``; ``fast``: the fast
    kernel's arithmetic (``_turn_series``, ``_distance``)."""
    # The particle loops run over a whole number of vector lanes (_LANES): the particles
    # beyond the last whole vector otherwise run one at a time, in every one of the ~100
    # loops an evaluation has, each costing several times a vectorized one. The padding
    # repeats particle 0 and its costs are dropped; each particle's arithmetic is unchanged.
    n_p = xt.shape[1]
    lanes = -(-n_p // _LANES) * _LANES
    if lanes != n_p:
        padded = np.empty((xt.shape[0], lanes))
        for j in range(xt.shape[0]):
            for p in range(n_p):
                padded[j, p] = xt[j, p]
            for p in range(n_p, lanes):
                padded[j, p] = xt[j, 0]
        xt = padded
    # Each branch inlines the body with a constant switch, which the compiler folds: a
    # switch read inside the particle loops would keep them from vectorising.
    if fast:
        return _team_cost_body(xt, mode, q, True)[:n_p]
    return _team_cost_body(xt, mode, q, False)[:n_p]


@njit(cache=True, error_model="numpy", inline="always")
def _team_cost_body(xt, mode, q, fast):  # noqa: C901 (one compiled pass: splitting it costs calls in the hot loop)
    (pose, speed, wind, dt, horizon, v_min, v_max, n_max, target, tangent, heading_weight,
     flying, feedforward, safety, collision, separation_weight, spread_weight, crash_penalty,
     t_end, slots, centre, terminal) = q
    d, n_p = xt.shape
    n_uav = d // 2
    out = np.empty(n_p)
    pos = np.empty((horizon, n_uav, 2, n_p))
    v_end, psi_end = np.empty((n_uav, n_p)), np.empty((n_uav, n_p))
    slot_dist, slot_psi = np.empty((n_uav, n_p)), np.empty((n_uav, n_p))
    slot_bearing = np.empty((n_uav, n_p))
    _predict(xt, q, pos, v_end, psi_end, slot_dist, slot_psi, slot_bearing, fast)
    n_fly = 0
    for i in range(n_uav):
        n_fly += flying[i]
    # Every particle's cost is summed term by term in the order of the scalar model (so
    # the sums are the same to the bit), particles innermost.
    cost = np.zeros(n_p)
    last = horizon - 1
    if mode == CPSO:
        mean_v = np.zeros(n_p)
        for i in range(n_uav):
            if flying[i]:
                for p in range(n_p):
                    mean_v[p] += v_end[i, p] / n_fly
        # Each UAV's misses and raw heading errors, their wraps, then the sum: three loops
        # that vectorise (a wrap inside the sum's loop, a branch, would keep it scalar).
        miss, raw, err = np.empty(n_p), np.empty(n_p), np.empty(n_p)
        for i in range(n_uav):
            if flying[i]:
                if terminal[i]:
                    for p in range(n_p):
                        miss[p] = slot_dist[i, p]
                        raw[p] = slot_psi[i, p] - slot_bearing[i, p]
                else:
                    tx, tz, tangent_i = target[i, 0], target[i, 1], tangent[i]
                    for p in range(n_p):
                        miss[p] = _distance(pos[last, i, 0, p] - tx, pos[last, i, 1, p] - tz,
                                            fast)
                        raw[p] = psi_end[i, p] - tangent_i
                wrap_to_pi_into(raw, err)
                weight = heading_weight[i]
                for p in range(n_p):
                    cost[p] += (miss[p] + weight * abs(err[p])
                                + abs(v_end[i, p] - mean_v[p])) / n_fly
    else:
        lo, hi = np.full(n_p, math.inf), np.full(n_p, -math.inf)
        for i in range(n_uav):
            if flying[i]:
                for p in range(n_p):
                    dist = _distance(pos[last, i, 0, p] - target[i, 0],
                                     pos[last, i, 1, p] - target[i, 1], fast)
                    eta = t_end + dist / v_end[i, p]
                    lo[p], hi[p] = min(lo[p], eta), max(hi[p], eta)
                    cost[p] += dist / n_fly
        for p in range(n_p):
            cost[p] += spread_weight * (hi[p] - lo[p])
    crash = np.zeros(n_p, dtype=np.bool_)
    closest2 = np.empty(n_p)
    # How far each UAV's predicted position can get from where it is within the horizon, m:
    # every step moves it by dt * |V (cos, sin) + w| <= dt (V + |w|), V its speed now or at
    # most v_max after. A pair farther apart now than both reaches plus the larger of the
    # safety and collision distances (and 1 m for round-off) keeps every particle's every
    # predicted separation beyond both: its terms add exactly 0 and no crash, so it is
    # skipped (far apart is most pairs most of the time; the same bits either way).
    wind_speed = math.sqrt(wind[0] * wind[0] + wind[1] * wind[1])
    keep_out = max(safety, collision) + 1.0
    for i in range(n_uav):
        for j in range(i + 1, n_uav):
            if flying[i] and flying[j]:
                # (NaN speeds give a NaN reach, and such a pair is never skipped)
                fastest = ((v_max if speed[i] <= v_max else speed[i])
                           + (v_max if speed[j] <= v_max else speed[j]))
                reach = horizon * dt * (fastest + 2.0 * wind_speed)
                if (math.hypot(pose[i, 0] - pose[j, 0], pose[i, 1] - pose[j, 1])
                        > reach + keep_out):
                    continue
                closest2[:] = math.inf
                for k in range(horizon):
                    for p in range(n_p):
                        dx = pos[k, i, 0, p] - pos[k, j, 0, p]
                        dz = pos[k, i, 1, p] - pos[k, j, 1, p]
                        closest2[p] = min(closest2[p], dx * dx + dz * dz)
                for p in range(n_p):
                    closest = math.sqrt(closest2[p])
                    # Both orders of the pair count, as in the numpy reference.
                    # Quadratic: gentle at the edge of the safety distance (paths that merge
                    # near the ring pass 300-500 m apart harmlessly), steep close in.
                    intrusion = max(0.0, 1.0 - closest / safety)
                    cost[p] += 2.0 * separation_weight * intrusion * intrusion
                    crash[p] |= closest < collision
    for p in range(n_p):
        out[p] = cost[p] + (crash_penalty if crash[p] else 0.0)
    return out


@njit(cache=True)
def swarm_bounds(speed, last, window, offset, speed_cap, n_max, v_min, max_rate, dt):
    """``(low, high)``, each ``(2N,)`` (overloads, then speed rates), of one decision's
    search box: overloads within ``n_max`` and, where ``window`` is not NaN, within
    ``window`` of the ``(N,)`` ``last`` commands, less the ``(N,)`` ``offset`` (a
    feed-forward the decision rides on); speed rates within ``max_rate`` (m/s^2) and such
    that a step of ``dt`` s keeps the ``(N,)`` ``speed`` between ``v_min`` and the ``(N,)``
    ``speed_cap`` (m/s)."""
    n = speed.size
    low, high = np.empty(2 * n), np.empty(2 * n)
    for i in range(n):
        lo, hi = -n_max, n_max
        if window == window:
            lo, hi = max(lo, last[i] - window), min(hi, last[i] + window)
        low[i], high[i] = lo - offset[i], hi - offset[i]
        low[n + i] = max(-max_rate, (v_min - speed[i]) / dt)
        high[n + i] = min(max_rate, (speed_cap[i] - speed[i]) / dt)
    return low, high


@njit(cache=True)
def optimise_team(gen, low, high, particles, generations, params, seeds, mode, q):
    """``swarm.optimise`` with ``team_cost`` (of the ``TeamProblem`` ``q``) as the fitness,
    compiled end to end."""
    x, v, chaos = initial(gen, low, high, particles, seeds)
    pbest = x.copy()
    pbest_cost = team_cost(x, mode, q)
    g = np.argmin(pbest_cost)
    for k in range(generations):
        xi = params[5] * (1.0 - k / generations)
        x = move(gen, x, v, chaos, pbest, pbest[g].copy(), low, high, params, xi)
        cost = team_cost(x, mode, q)
        g = keep_best(x, cost, pbest, pbest_cost)
    return pbest[g].copy(), pbest_cost[g]
