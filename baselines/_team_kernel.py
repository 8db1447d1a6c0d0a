"""Compiled fitness and optimiser loop of the swarm planners (``swarm_policies``).

The cost of every particle (one decision for every UAV of the team) is its predicted flight
over the horizon (``swarm_policies`` module docstring), evaluated in one compiled loop. The
headings' cos/sin are advanced by rotating through each step's small heading change (series,
error < 1e-10 below 0.1 rad), so the prediction needs no trigonometric call per step.
``tests/test_baselines.py`` checks it against a plain numpy implementation.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from baselines.swarm import initial, keep_best, move
from uav_coop_env.angles import rotate_unit, wrap_scalar_to_pi
from uav_coop_env.atmosphere import GRAVITY_MPS2 as G

CPSO, PSO = 0, 1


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


@njit(cache=True)
def team_cost(x, mode, q):  # noqa: C901 (one compiled pass per particle: splitting it costs calls in the hot loop)
    """``(P,)`` cost of particles ``x`` ``(P, 2N)`` = (overloads, speed rates) for the
    ``TeamProblem`` ``q``; each predicted step's overload (decision + feed-forward) is limited
    to ``n_max`` as the plant does. Dubins-CPSO UAVs flagged ``terminal`` are scored as the
    mission scores them: the closest predicted approach to their slot (``slots`` (N, 3))
    plus ``heading_weight`` times the heading error at that moment, measured (as the metric
    does) against the bearing from that predicted point to the ring centre ``centre`` (2,),
    instead of the distance to the waypoint."""
    (pose, speed, wind, dt, horizon, v_min, v_max, n_max, target, tangent, heading_weight,
     flying, feedforward, safety, collision, separation_weight, spread_weight, crash_penalty,
     t_end, slots, centre, terminal) = q
    n_p, d = x.shape
    n_uav = d // 2
    out = np.empty(n_p)
    pos = np.empty((horizon, n_uav, 2))
    v_end = np.empty(n_uav)
    psi_end = np.empty(n_uav)
    slot_dist = np.empty(n_uav)
    slot_psi = np.empty(n_uav)
    slot_bearing = np.empty(n_uav)
    n_fly = 0
    for i in range(n_uav):
        n_fly += flying[i]
    for p in range(n_p):
        for i in range(n_uav):
            psi = pose[i, 2]
            c, s = math.cos(psi), math.sin(psi)
            v, px, pz = speed[i], pose[i, 0], pose[i, 1]
            best2 = math.inf
            slot_x, slot_z = px, pz
            for k in range(horizon):
                n_k = min(n_max, max(-n_max, x[p, i] + feedforward[k, i]))
                turn = dt * G * n_k / v
                c, s = rotate_unit(c, s, turn)
                psi += turn
                px += dt * (v * c + wind[0])
                pz += dt * (v * s + wind[1])
                v = min(v_max, max(v_min, v + dt * x[p, n_uav + i]))
                pos[k, i, 0], pos[k, i, 1] = px, pz
                d2 = (px - slots[i, 0]) ** 2 + (pz - slots[i, 1]) ** 2
                if d2 < best2:
                    best2, slot_psi[i] = d2, psi
                    slot_x, slot_z = px, pz
            v_end[i], psi_end[i] = v, psi
            slot_dist[i] = math.sqrt(best2)
            if terminal[i]:  # one atan2 per UAV, at its predicted closest approach
                slot_bearing[i] = math.atan2(centre[1] - slot_z, centre[0] - slot_x)
        cost = 0.0
        if mode == CPSO:
            mean_v = 0.0
            for i in range(n_uav):
                if flying[i]:
                    mean_v += v_end[i] / n_fly
            for i in range(n_uav):
                if flying[i]:
                    if terminal[i]:
                        miss = slot_dist[i]
                        err = wrap_scalar_to_pi(slot_psi[i] - slot_bearing[i])
                    else:
                        miss = math.hypot(pos[horizon - 1, i, 0] - target[i, 0],
                                          pos[horizon - 1, i, 1] - target[i, 1])
                        err = wrap_scalar_to_pi(psi_end[i] - tangent[i])
                    cost += (miss + heading_weight[i] * abs(err) + abs(v_end[i] - mean_v)) / n_fly
        else:
            lo, hi = math.inf, -math.inf
            for i in range(n_uav):
                if flying[i]:
                    dist = math.hypot(pos[horizon - 1, i, 0] - target[i, 0],
                                      pos[horizon - 1, i, 1] - target[i, 1])
                    eta = t_end + dist / v_end[i]
                    lo, hi = min(lo, eta), max(hi, eta)
                    cost += dist / n_fly
            cost += spread_weight * (hi - lo)
        crash = False
        for i in range(n_uav):
            for j in range(i + 1, n_uav):
                if flying[i] and flying[j]:
                    closest2 = math.inf
                    for k in range(horizon):
                        dx, dz = pos[k, i, 0] - pos[k, j, 0], pos[k, i, 1] - pos[k, j, 1]
                        closest2 = min(closest2, dx * dx + dz * dz)
                    closest = math.sqrt(closest2)
                    # Both orders of the pair count, as in the numpy reference.
                    # Quadratic: gentle at the edge of the safety distance (paths that merge
                    # near the ring pass 300-500 m apart harmlessly), steep close in.
                    intrusion = max(0.0, 1.0 - closest / safety)
                    cost += 2.0 * separation_weight * intrusion * intrusion
                    crash |= closest < collision
        out[p] = cost + (crash_penalty if crash else 0.0)
    return out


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
