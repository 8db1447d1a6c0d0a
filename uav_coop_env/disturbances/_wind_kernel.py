"""Compiled wind at an instant: the mean wind, the Dryden turbulence turned into the plane's
axes, and the 1-cosine gusts, in one pass over ``(B, N)`` (at 4,096 UAVs the same as some
fifteen numpy operations, each a pass of its own, took a third of a disturbed step).

The arithmetic is numpy's, operation by operation in the same order (plain IEEE, no
fast-math, so no multiply-adds fused), and the gust's cosine and the direction's cosine and
sine are the C library's, as numpy's float64 ``cos``/``sin`` are: the same bits as the
formulas written out in numpy (``tests/test_disturbances.py`` holds them). The turbulence's
filter outputs stay numpy products (``model.rows_times``), whose rounding is BLAS's.
"""

from __future__ import annotations

import math

from numba import njit

_TWO_PI = 2.0 * math.pi


@njit(cache=True, error_model="numpy")
def wind_into(wind, mean_wind, axes, sigma, turbulence_u, turbulence_v, turbulence_w, time_s,
              start, duration, amplitude, direction):
    """Fill ``wind`` ``(B, N, 3)`` (w_x, w_z, w_up, m/s): episode b's mean wind
    ``mean_wind[b]`` (w_x, w_z), plus the turbulence (u along the mean wind, whose direction
    has cosine and sine ``axes[b]``, v across it, w up; ``sigma`` (3,) times the filters'
    outputs ``turbulence_*`` (B, N); left out when they are empty), plus each UAV's gust at
    ``time_s[b]`` s (``GustConfig``: speed amplitude (1 - cos(2 pi tau)) / 2 over its
    ``duration`` from ``start``, blowing toward ``direction`` rad; left out when ``start`` is
    empty)."""
    nb, nn = wind.shape[0], wind.shape[1]
    turbulence = turbulence_u.shape[0] > 0
    gusts = start.shape[0] > 0
    for b in range(nb):
        cos_a, sin_a = axes[b, 0], axes[b, 1]
        for i in range(nn):
            w_x, w_z, w_up = mean_wind[b, 0], mean_wind[b, 1], 0.0
            if turbulence:
                u = sigma[0] * turbulence_u[b, i]
                v = sigma[1] * turbulence_v[b, i]
                w_x += u * cos_a - v * sin_a
                w_z += u * sin_a + v * cos_a
                w_up += sigma[2] * turbulence_w[b, i]
            if gusts:
                local = time_s[b] - start[b, i]
                inside = local >= 0.0 and local <= duration[b, i]
                phase = min(max(local / duration[b, i], 0.0), 1.0)
                shape = 0.5 * (1.0 - math.cos(_TWO_PI * phase))
                speed = amplitude[b, i] * shape if inside else 0.0
                w_x += speed * math.cos(direction[b, i])
                w_z += speed * math.sin(direction[b, i])
            wind[b, i, 0], wind[b, i, 1], wind[b, i, 2] = w_x, w_z, w_up
