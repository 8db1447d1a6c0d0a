"""Compiled per-step work of the core: observation building and the step's events (the path
projection lives with the reference table, ``_reference_kernel.py``).

A ParallelEnv step with N = 4 is a few dozen numbers; in numpy each operation costs a
microsecond of overhead, so these loops over (B, N) run compiled instead. Formulas are
documented where they are used (``reference_table.py``, ``observation.py``); this module is
their only implementation.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uav_coop_env.observation import BASE_SIZE, NEIGHBOUR_SIZE


@njit(cache=True)
def observations(out, low, high, v0, psi, v, s, cross, path_psi, lengths, slots, pos,
                 ground_vel, eta, team, last_action, time_frac, active, n_neighbors,
                 clipped, first_bad, clip_counts):
    """Fill ``out`` (B, N, obs) in the order of ``ObservationLayout`` and clip finite values
    to the bounds. ``clipped`` (B, N) gets how many features of each agent were clipped,
    ``clip_counts`` (obs,) adds them up per feature, and ``first_bad`` (B, N) gets the index
    of the first non-finite feature (-1: none). A non-finite value is left as it is, never
    clipped: ``min(hi, max(lo, nan))`` would turn NaN into the lower bound silently."""
    nb, nn = psi.shape
    taken = np.zeros(nn, dtype=np.bool_)
    dist = np.empty(nn)
    for b in range(nb):
        for i in range(nn):
            o = out[b, i]
            h = psi[b, i]
            ch, sh = math.cos(h), math.sin(h)
            rel = h - path_psi[b, i]
            bx, bz = slots[b, i, 0] - pos[b, i, 0], slots[b, i, 1] - pos[b, i, 1]
            bearing = math.atan2(bz, bx) - h
            slot_err = slots[b, i, 2] - h
            o[0] = v[b, i] / v0 - 1.0
            o[1], o[2] = math.sin(rel), math.cos(rel)
            o[3] = cross[b, i] / 1000.0
            o[4] = s[b, i] / lengths[b, i]
            o[5] = (lengths[b, i] - s[b, i]) / 10000.0
            o[6] = (eta[b, i] - team[b]) / 10.0
            o[7], o[8] = math.sin(bearing), math.cos(bearing)
            o[9] = math.sqrt(bx * bx + bz * bz) / 10000.0
            o[10], o[11] = math.sin(slot_err), math.cos(slot_err)
            o[12], o[13] = last_action[b, i, 0], last_action[b, i, 1]
            o[14] = time_frac[b]
            # K nearest flying teammates, nearest first (stable for ties: lower index first).
            for j in range(nn):
                dx, dz = pos[b, j, 0] - pos[b, i, 0], pos[b, j, 1] - pos[b, i, 1]
                dist[j] = math.sqrt(dx * dx + dz * dz) if (active[b, j] and j != i) else math.inf
            # Selection of the K smallest (K is tiny; a sort per agent would allocate).
            taken[:] = False
            for k in range(n_neighbors):
                base = BASE_SIZE + NEIGHBOUR_SIZE * k
                j, dj = -1, math.inf
                for q in range(nn):
                    if not taken[q] and dist[q] < dj:
                        j, dj = q, dist[q]
                if j >= 0:
                    taken[j] = True
                    rx, rz = pos[b, j, 0] - pos[b, i, 0], pos[b, j, 1] - pos[b, i, 1]
                    wx = ground_vel[b, j, 0] - ground_vel[b, i, 0]
                    wz = ground_vel[b, j, 1] - ground_vel[b, i, 1]
                    o[base] = (rx * ch + rz * sh) / 5000.0
                    o[base + 1] = (-rx * sh + rz * ch) / 5000.0
                    o[base + 2] = (wx * ch + wz * sh) / 100.0
                    o[base + 3] = (-wx * sh + wz * ch) / 100.0
                    o[base + 4] = 1.0
                else:
                    for q in range(NEIGHBOUR_SIZE):
                        o[base + q] = 0.0
            n_clipped, bad = 0, -1
            for q in range(o.shape[0]):
                x = o[q]
                if not math.isfinite(x):
                    if bad < 0:
                        bad = q
                elif x < low[q]:
                    o[q] = low[q]
                    n_clipped += 1
                    clip_counts[q] += 1
                elif x > high[q]:
                    o[q] = high[q]
                    n_clipped += 1
                    clip_counts[q] += 1
            clipped[b, i] = n_clipped
            first_bad[b, i] = bad


@njit(cache=True, inline="always")
def _closest(r0x, r0z, dx, dz):
    """Closest approach of r0 + tau d to the origin: (tau in [0, 1], distance)."""
    dd = dx * dx + dz * dz
    tau = 0.0 if dd <= 0.0 else min(1.0, max(0.0, -(r0x * dx + r0z * dz) / dd))
    cx, cz = r0x + tau * dx, r0z + tau * dz
    return tau, math.sqrt(cx * cx + cz * cz)


@njit(cache=True)
def step_events(pos0, pos1, slots, flying, slot_tau, slot_dist, pair_tau, pair_dist):
    """Within-step closest approaches (the geometry of ``metrics.closest_approach``): of each
    flying UAV to its slot, and of each pair of flying UAVs (inf where either is not)."""
    nb, nn = flying.shape
    for b in range(nb):
        for i in range(nn):
            slot_tau[b, i], slot_dist[b, i] = _closest(
                pos0[b, i, 0] - slots[b, i, 0], pos0[b, i, 1] - slots[b, i, 1],
                pos1[b, i, 0] - pos0[b, i, 0], pos1[b, i, 1] - pos0[b, i, 1])
            pair_tau[b, i, i], pair_dist[b, i, i] = 0.0, math.inf
            for j in range(i + 1, nn):
                if flying[b, i] and flying[b, j]:
                    r0x, r0z = pos0[b, i, 0] - pos0[b, j, 0], pos0[b, i, 1] - pos0[b, j, 1]
                    tau, d = _closest(r0x, r0z, pos1[b, i, 0] - pos1[b, j, 0] - r0x,
                                      pos1[b, i, 1] - pos1[b, j, 1] - r0z)
                else:
                    tau, d = 0.0, math.inf
                pair_tau[b, i, j] = pair_tau[b, j, i] = tau
                pair_dist[b, i, j] = pair_dist[b, j, i] = d
