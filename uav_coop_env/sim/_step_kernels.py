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

from uav_coop_env.common._sincos_kernel import sincos_into
from uav_coop_env.sim.observation_layout import (
    BASE_INDEX,
    BASE_SIZE,
    CROSS_TRACK_SCALE_M,
    DISTANCE_SCALE_M,
    NEIGHBOUR_POSITION_SCALE_M,
    NEIGHBOUR_SIZE,
    NEIGHBOUR_VELOCITY_SCALE_MPS,
    TIMING_SCALE_S,
)

# Feature positions by name (module-level ints: compile-time constants for numba).
_SPEED, _HEADING, _CROSS = BASE_INDEX["speed"], BASE_INDEX["heading_to_path"], \
    BASE_INDEX["cross_track"]
_PROGRESS, _TO_GO, _TIMING = BASE_INDEX["progress"], BASE_INDEX["distance_to_go"], \
    BASE_INDEX["timing"]
_BEARING, _RANGE, _SLOT_ERR = BASE_INDEX["slot_bearing"], BASE_INDEX["slot_range"], \
    BASE_INDEX["slot_heading_error"]
_LAST, _TIME = BASE_INDEX["last_action"], BASE_INDEX["time"]


@njit(cache=True, inline="always")
def _bearing_from_heading(dx, dz, cos_psi, sin_psi):
    """(|d|, sin, cos) of (atan2(dz, dx) - psi), the bearing of the vector d seen from heading
    psi, by the angle-difference identities; a zero d has bearing 0, as atan2(0, 0)."""
    norm = math.sqrt(dx * dx + dz * dz)
    if norm > 0.0:
        return norm, (dz * cos_psi - dx * sin_psi) / norm, (dx * cos_psi + dz * sin_psi) / norm
    return norm, -sin_psi, cos_psi


@njit(cache=True)
def _heading_sincos(state, psi_col, path_psi):
    """The cos and sin of each agent's heading (``state[..., psi_col]``, (B, N)) at ``2 m`` and
    of its heading relative to the path (minus ``path_psi``) at ``2 m + 1``, for agent
    ``m = b N + i``: in one vectorised pass (``_sincos_kernel``), where one library call
    at a time cost a third of the observation kernel. Returns ``(cosines, sines)``."""
    nb, nn = path_psi.shape
    angles = np.empty(2 * nb * nn)
    for b in range(nb):
        for i in range(nn):
            h = state[b, i, psi_col]
            angles[2 * (b * nn + i)] = h
            angles[2 * (b * nn + i) + 1] = h - path_psi[b, i]
    cosines, sines = np.empty(2 * nb * nn), np.empty(2 * nb * nn)
    sincos_into(angles, cosines, sines)
    return cosines, sines


@njit(cache=True)
def observations(out, low, high, v0, state, psi_col, v_col, s, cross, path_psi, lengths, slots,
                 slot_unit, pos, ground_vel, eta, team, last_action, steps, max_cycles, n_neighbors,
                 nb_pos, nb_vel, nb_active, nb_link, clipped, clip_counts):
    """Fill ``out`` (B, N, obs) in the order of ``ObservationLayout`` and clip finite values
    to the bounds; returns -1, or where the first non-finite feature is, as the flat index
    ``(b * N + i) * obs + feature``.

    Heading and airspeed are read from the plant ``state`` (B, N, S) at columns ``psi_col``
    and ``v_col``; the time feature is min(steps / max_cycles, 1) (``steps`` (B,)).
    ``slot_unit`` (B, N, 2) is (cos, sin) of each slot's heading ``slots[..., 2]``.
    ``team`` (B, N) is each receiver's team mean ETA, or (B, 1) where one mean serves the
    whole team; the teammates are seen as ``nb_pos``, ``nb_vel`` (B, N, 2) and
    ``nb_active`` (B, N) say (their messages, ``comms.py``), and only where
    ``nb_link[b, i, j]`` (B, N, N) when it is not empty (an empty one: every teammate is
    seen). ``clipped`` (B, N) gets how many features of each agent were clipped and
    ``clip_counts`` (obs,) adds them up per feature. A non-finite value is left as it is,
    never clipped: ``min(hi, max(lo, nan))`` would turn NaN into the lower bound
    silently."""
    nb, nn = s.shape
    use_link = nb_link.shape[0] > 0
    per_agent_team = team.shape[1] == nn
    taken = np.zeros(nn, dtype=np.bool_)
    dist = np.empty(nn)
    first_bad = -1
    cosines, sines = _heading_sincos(state, psi_col, path_psi)
    for b in range(nb):
        time_frac = min(steps[b] / max_cycles, 1.0)
        for i in range(nn):
            o = out[b, i]
            m = 2 * (b * nn + i)
            ch, sh = cosines[m], sines[m]
            bx, bz = slots[b, i, 0] - pos[b, i, 0], slots[b, i, 1] - pos[b, i, 1]
            o[_SPEED] = state[b, i, v_col] / v0 - 1.0
            o[_HEADING], o[_HEADING + 1] = sines[m + 1], cosines[m + 1]
            o[_CROSS] = cross[b, i] / CROSS_TRACK_SCALE_M
            o[_PROGRESS] = s[b, i] / lengths[b, i]
            o[_TO_GO] = (lengths[b, i] - s[b, i]) / DISTANCE_SCALE_M
            mean = team[b, i] if per_agent_team else team[b, 0]
            o[_TIMING] = (eta[b, i] - mean) / TIMING_SCALE_S
            # sin, cos of (bearing - psi) and of (slot heading - psi) by the angle-difference
            # identities, from the unit vectors: no atan2 and two sincos fewer an agent. The
            # float64 values move at round-off; the float32 features do not
            # (benchmarks/compare_observations.py checks it).
            dist_to_slot, o[_BEARING], o[_BEARING + 1] = _bearing_from_heading(bx, bz, ch, sh)
            o[_RANGE] = dist_to_slot / DISTANCE_SCALE_M
            cs, ss = slot_unit[b, i, 0], slot_unit[b, i, 1]
            o[_SLOT_ERR], o[_SLOT_ERR + 1] = ss * ch - cs * sh, cs * ch + ss * sh
            o[_LAST], o[_LAST + 1] = last_action[b, i, 0], last_action[b, i, 1]
            o[_TIME] = time_frac
            # K nearest flying teammates, nearest first (stable for ties: lower index first).
            for j in range(nn):
                seen = nb_active[b, j] and j != i and ((not use_link) or nb_link[b, i, j])
                dx, dz = nb_pos[b, j, 0] - pos[b, i, 0], nb_pos[b, j, 1] - pos[b, i, 1]
                dist[j] = math.sqrt(dx * dx + dz * dz) if seen else math.inf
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
                    rx, rz = nb_pos[b, j, 0] - pos[b, i, 0], nb_pos[b, j, 1] - pos[b, i, 1]
                    wx = nb_vel[b, j, 0] - ground_vel[b, i, 0]
                    wz = nb_vel[b, j, 1] - ground_vel[b, i, 1]
                    o[base] = (rx * ch + rz * sh) / NEIGHBOUR_POSITION_SCALE_M
                    o[base + 1] = (-rx * sh + rz * ch) / NEIGHBOUR_POSITION_SCALE_M
                    o[base + 2] = (wx * ch + wz * sh) / NEIGHBOUR_VELOCITY_SCALE_MPS
                    o[base + 3] = (-wx * sh + wz * ch) / NEIGHBOUR_VELOCITY_SCALE_MPS
                    o[base + 4] = 1.0
                else:
                    for q in range(NEIGHBOUR_SIZE):
                        o[base + q] = 0.0
            # The clip, with no branch on where a value falls: under random flight the
            # cross-track error alone is clipped for over half the agents, in no order, and
            # the branches' mispredictions cost more than the selects.
            n_clipped, n_bad = 0, 0
            for q in range(o.shape[0]):
                x = o[q]
                lo, hi = low[q], high[q]
                finite = abs(x) < math.inf
                below = finite & (x < lo)
                above = finite & (x > hi)
                o[q] = lo if below else (hi if above else x)
                hit = below | above
                n_clipped += hit
                clip_counts[q] += hit
                n_bad += not finite
            bad = -1
            if n_bad:
                for q in range(o.shape[0]):
                    if not math.isfinite(o[q]):
                        bad = q
                        break
            clipped[b, i] = n_clipped
            if bad >= 0 and first_bad < 0:
                first_bad = (b * nn + i) * o.shape[0] + bad
    return first_bad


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


@njit(cache=True)
def step_commands(actions, nominal, scale_n, scale_v, n_max, v0, v_min, v_max, clipped, cmd):
    """The step's actions clipped to [-1, 1] (into ``clipped``) and mapped to (n_z, V)
    commands (into ``cmd``), all ``(M, 2)``: ``action_mapping.commands_from_actions``
    (its numpy twin) with the same operations in the same order. ``nominal`` ``(M, 2)`` is
    the residual mode's nominal command; empty ``(0, 2)`` in the absolute mode."""
    residual = nominal.shape[0] > 0
    for m in range(actions.shape[0]):
        a0 = min(1.0, max(-1.0, actions[m, 0]))
        a1 = min(1.0, max(-1.0, actions[m, 1]))
        clipped[m, 0], clipped[m, 1] = a0, a1
        if residual:
            c0 = nominal[m, 0] + a0 * (scale_n * n_max)
            c1 = nominal[m, 1] + a1 * (scale_v * (v_max - v0))
        else:
            c0 = a0 * n_max
            c1 = v0 + a1 * (v_max - v0)
        cmd[m, 0] = min(n_max, max(-n_max, c0))
        cmd[m, 1] = min(v_max, max(v_min, c1))


@njit(cache=True)
def held_commands(flying, cmd, last_command, held, overload_change):
    """``held`` ``(B, N, 2)``: ``cmd`` where the UAV flies, else its ``last_command`` (an
    agent that left keeps its last command); ``overload_change`` ``(B, N)``: |held n_z -
    last n_z| where it flies, else 0."""
    for b in range(flying.shape[0]):
        for i in range(flying.shape[1]):
            if flying[b, i]:
                held[b, i, 0], held[b, i, 1] = cmd[b, i, 0], cmd[b, i, 1]
                overload_change[b, i] = abs(cmd[b, i, 0] - last_command[b, i, 0])
            else:
                held[b, i, 0], held[b, i, 1] = last_command[b, i, 0], last_command[b, i, 1]
                overload_change[b, i] = 0.0


@njit(cache=True)
def settle_states(new_state, state, flying, x_col, z_col, psi_col, settled, pos, psi):
    """The step's plant states: ``new_state`` where the UAV flies, else its ``state`` (a UAV
    that left stays where it was), all ``(B, N, S)``, into ``settled``; with its positions
    ``(B, N, 2)`` (columns ``x_col``, ``z_col``) and headings ``(B, N)`` (``psi_col``).
    Returns -1, or where the first non-finite value of ``settled`` is, as the flat index
    ``(b * N + i) * S + column``."""
    first_bad = -1
    nb, nn, ns = state.shape
    for b in range(nb):
        for i in range(nn):
            src = new_state if flying[b, i] else state
            for k in range(ns):
                value = src[b, i, k]
                settled[b, i, k] = value
                if first_bad < 0 and not math.isfinite(value):
                    first_bad = (b * nn + i) * ns + k
            pos[b, i, 0], pos[b, i, 1] = settled[b, i, x_col], settled[b, i, z_col]
            psi[b, i] = settled[b, i, psi_col]
    return first_bad


@njit(cache=True)
def first_nonfinite_row(values):
    """The first row of ``values`` ``(M, K)`` holding a NaN or an infinity, or -1 (one pass,
    no temporary arrays: the VecEnv checks every step's actions with it)."""
    for m in range(values.shape[0]):
        for k in range(values.shape[1]):
            if not math.isfinite(values[m, k]):
                return m
    return -1


@njit(cache=True)
def vector_step_tally(flying, step_rewards, ended, returns, lengths, rewards, dones):
    """A ``CoopVecEnv`` step's sub-env outputs from the core's, all ``(B, N)``: ``rewards``
    (float32) the step's reward where the agent flew, else 0; ``dones`` where it ended this
    step or had already (a padding step); the episode ``returns`` and ``lengths`` advanced in
    place. Returns how many of the steps were padding."""
    padding = 0
    for b in range(flying.shape[0]):
        for i in range(flying.shape[1]):
            if flying[b, i]:
                r = step_rewards[b, i]
                lengths[b, i] += 1
                dones[b, i] = ended[b, i]
            else:
                r = 0.0
                padding += 1
                dones[b, i] = True
            returns[b, i] += r  # + 0.0 too, as the sum of every step's reward (signed zeros)
            rewards[b, i] = r
    return padding


@njit(cache=True)
def zero_inactive(obs, active, team_done):
    """Zero the ``(B, N, obs)`` observations of agents no longer ``active`` ``(B, N)``, in
    place; ``team_done`` ``(B,)`` gets whether no agent of the team is."""
    for b in range(active.shape[0]):
        anyone = False
        for i in range(active.shape[1]):
            if active[b, i]:
                anyone = True
            else:
                obs[b, i, :] = 0.0
        team_done[b] = not anyone
