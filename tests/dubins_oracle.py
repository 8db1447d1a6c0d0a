"""Brute-force Dubins oracle, independent of the closed forms in ``uav_coop_env.geometry.dubins``.

For each word the first arc angle ``t`` is scanned on a fine grid and the rest of the path is
solved for numerically: a CSC word needs the straight line leaving the first circle to be
tangent to the goal circle (signed distance from the goal centre to the line = s*R); a CCC
word needs the middle circle's centre to lie 2R from the goal circle's centre. Roots are
bracketed on the grid and bisected. Only elementary trigonometry, no shared code.
"""

from __future__ import annotations

import math

import numpy as np

SENSE = {"L": 1.0, "R": -1.0}


def _centre(x, z, psi, sense, r):
    return x + r * math.cos(psi + sense * math.pi / 2), z + r * math.sin(psi + sense * math.pi / 2)


def _roots(g, n_grid=4000):
    t = np.linspace(0.0, 2 * math.pi, n_grid + 1)
    vals = np.array([g(v) for v in t])
    roots = []
    for k in np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0):
        lo, hi = t[k], t[k + 1]
        glo = vals[k]
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            gm = g(mid)
            if (gm <= 0) == (glo <= 0):
                lo, glo = mid, gm
            else:
                hi = mid
        roots.append(0.5 * (lo + hi))
    return roots


def _mod2pi(a):
    a = a % (2 * math.pi)
    return 0.0 if a > 2 * math.pi - 1e-9 else a


def _pose_on_arc(x0, z0, psi0, sense, r, t):
    cx, cz = _centre(x0, z0, psi0, sense, r)
    psi = psi0 + sense * t
    rim = psi - sense * math.pi / 2
    return cx + r * math.cos(rim), cz + r * math.sin(rim), psi


def oracle_length(q0, q1, r, word):
    """Shortest length of ``word`` from q0 to q1 (inf if none), by root finding."""
    x0, z0, psi0 = q0
    x1, z1, psi1 = q1
    s0, s2 = SENSE[word[0]], SENSE[word[2]]
    c1x, c1z = _centre(x1, z1, psi1, s2, r)
    best = math.inf
    if word[1] == "S":
        def g(t):
            px, pz, psi = _pose_on_arc(x0, z0, psi0, s0, r, t)
            ux, uz = math.cos(psi), math.sin(psi)
            return ux * (c1z - pz) - uz * (c1x - px) - s2 * r

        for t in _roots(g):
            px, pz, psi = _pose_on_arc(x0, z0, psi0, s0, r, t)
            straight = math.cos(psi) * (c1x - px) + math.sin(psi) * (c1z - pz)
            if straight < -1e-9:
                continue
            q = _mod2pi(s2 * (psi1 - psi))
            best = min(best, r * t + max(straight, 0.0) + r * q)
        return best
    sm = -s0

    def g(t):
        px, pz, psi = _pose_on_arc(x0, z0, psi0, s0, r, t)
        mx, mz = _centre(px, pz, psi, sm, r)
        return math.hypot(mx - c1x, mz - c1z) - 2 * r

    for t in _roots(g):
        px, pz, psi = _pose_on_arc(x0, z0, psi0, s0, r, t)
        mx, mz = _centre(px, pz, psi, sm, r)
        qx, qz = 0.5 * (mx + c1x), 0.5 * (mz + c1z)
        a_from = math.atan2(pz - mz, px - mx)
        a_to = math.atan2(qz - mz, qx - mx)
        middle = _mod2pi(sm * (a_to - a_from))
        psi_after = psi + sm * middle
        q = _mod2pi(s0 * (psi1 - psi_after))
        best = min(best, r * (t + middle + q))
    return best


def integrate_path(start, word, segment_lengths, radius, steps_per_segment=2000):
    """End pose from integrating x' = cos psi, z' = sin psi, psi' = kappa with RK4."""
    x, z, psi = start
    for letter, length in zip(word, segment_lengths, strict=True):
        kappa = 0.0 if letter == "S" else SENSE[letter] / radius
        if length == 0:
            continue
        h = length / steps_per_segment
        for _ in range(steps_per_segment):
            # psi is linear in s, so each RK4 stage is exact in psi; x, z integrate cos/sin.
            k1 = (math.cos(psi), math.sin(psi))
            pm = psi + 0.5 * h * kappa
            k2 = (math.cos(pm), math.sin(pm))
            pe = psi + h * kappa
            k4 = (math.cos(pe), math.sin(pe))
            x += h / 6 * (k1[0] + 4 * k2[0] + k4[0])
            z += h / 6 * (k1[1] + 4 * k2[1] + k4[1])
            psi = pe
    return x, z, psi
