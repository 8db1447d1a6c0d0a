"""Compiled projection of positions onto the sampled reference paths of ``ReferenceTable``
(the formula is documented there; this is its only implementation)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def project(tx_all, tz_all, tpsi_all, rows, ds, pos, s_prev, back, window, out_s, out_cross,
            out_psi):
    """Project positions onto sampled paths in a window around ``s_prev`` (see
    ``ReferenceTable.project``): nearest sample, then the foot point on the segment
    (j, j+1) or (j-1, j) that holds it. Episode b reads stored row ``rows[b]``."""
    nb, nn = s_prev.shape
    k = tx_all.shape[2]
    buf = np.empty(window + 1)
    for b in range(nb):
        tx, tz, tpsi = tx_all[rows[b]], tz_all[rows[b]], tpsi_all[rows[b]]
        for i in range(nn):
            px, pz = pos[b, i, 0], pos[b, i, 1]
            start = min(max(int(s_prev[b, i] / ds) - back, 0), max(k - window - 1, 0))
            stop = min(start + window, k - 1)
            # Squared distances in one branch-free (vectorised) pass, then the first minimum.
            row_x, row_z = tx[i, start:stop], tz[i, start:stop]
            m = stop - start
            for q in range(m):
                dx, dz = px - row_x[q], pz - row_z[q]
                buf[q] = dx * dx + dz * dz
            best, best_d = 0, math.inf
            for q in range(m):
                if buf[q] < best_d:
                    best_d, best = buf[q], q
            best += start
            j = min(best, k - 2)
            ex, ez = tx[i, j + 1] - tx[i, j], tz[i, j + 1] - tz[i, j]
            seg2 = max(ex * ex + ez * ez, 1e-12)
            t = ((px - tx[i, j]) * ex + (pz - tz[i, j]) * ez) / seg2
            if t < 0.0 and j > 0:
                j -= 1
                ex, ez = tx[i, j + 1] - tx[i, j], tz[i, j + 1] - tz[i, j]
                seg2 = max(ex * ex + ez * ez, 1e-12)
            rx, rz = px - tx[i, j], pz - tz[i, j]
            t = min(1.0, max(0.0, (rx * ex + rz * ez) / seg2))
            out_s[b, i] = (j + t) * ds
            out_cross[b, i] = (ex * rz - ez * rx) / math.sqrt(seg2)
            out_psi[b, i] = tpsi[i, j] + t * (tpsi[i, j + 1] - tpsi[i, j])
