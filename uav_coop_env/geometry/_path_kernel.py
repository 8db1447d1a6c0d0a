"""Compiled sampling of Dubins paths: the pose after a constant-curvature flight, and the
pose and curvature of one path at many arc lengths (``dubins_path.advance_pose`` and
``DubinsPath.sample`` call these; the formulas are documented there).

A reset samples every reference path on the table's 5 m grid (some 20,000 points per plan);
in numpy each sample pays for both the arc and the line formula and for the sines of the
segment's start heading again. Per sample here, with the same floating-point operations in
the same order, so the samples are the numpy formula's to the bit
(``tests/test_path_kernel.py`` holds them equal).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _advance_from(x, z, psi, sin_psi, cos_psi, length, curvature):
    """Pose after ``length`` m at signed ``curvature`` 1/m from (x, z, psi), given the sine
    and cosine of psi (a caller advancing many times from one pose takes them once)."""
    psi_end = psi + curvature * length
    if curvature == 0.0:
        return x + length * cos_psi, z + length * sin_psi, psi_end
    return (x + (math.sin(psi_end) - sin_psi) / curvature,
            z - (math.cos(psi_end) - cos_psi) / curvature, psi_end)


@njit(cache=True, inline="always")
def _advance(x, z, psi, length, curvature):
    """Pose after ``length`` m at signed ``curvature`` 1/m from (x, z, psi)."""
    return _advance_from(x, z, psi, math.sin(psi), math.cos(psi), length, curvature)


@njit(cache=True)
def advance_poses(x, z, psi, length, curvature, out_x, out_z, out_psi):
    """Elementwise ``_advance`` over 1-D arrays of one length."""
    for k in range(x.shape[0]):
        out_x[k], out_z[k], out_psi[k] = _advance(x[k], z[k], psi[k], length[k], curvature[k])


@njit(cache=True, inline="always")
def _locate(bounds, sk):
    """``(o, local, kappa)`` for arc length ``sk``: which pose of ``starts`` to advance from,
    how far, and at what curvature (before the start and past the end the path goes on
    straight along the nearest end's tangent)."""
    # numpy.searchsorted(bounds, sk, side="right") - 1, clipped to a segment.
    seg = -1
    for q in range(4):
        if bounds[q] <= sk:
            seg = q
    seg = min(max(seg, 0), 2)
    if sk > bounds[3]:
        return 3, sk - bounds[3], -1
    return seg, sk - bounds[seg], (-1 if sk < 0.0 else seg)


@njit(cache=True)
def sample_path(starts, bounds, curvatures, s, out_x, out_z, out_psi, out_kappa):
    """Pose and curvature of one Dubins path at 1-D arc lengths ``s``.

    ``starts`` (4, 3): the poses at the start of each segment and at the end; ``bounds``
    (4,): the arc lengths there; ``curvatures`` (3,). Before the start and past the end the
    path goes on straight along the nearest end's tangent (curvature 0)."""
    # The sine and cosine of each segment's start heading, once (not once per sample).
    sin0, cos0 = np.empty(4), np.empty(4)
    for o in range(4):
        sin0[o], cos0[o] = math.sin(starts[o, 2]), math.cos(starts[o, 2])
    for k in range(s.shape[0]):
        o, local, curved = _locate(bounds, s[k])
        kappa = 0.0 if curved < 0 else curvatures[curved]
        out_x[k], out_z[k], out_psi[k] = _advance_from(starts[o, 0], starts[o, 1], starts[o, 2],
                                                       sin0[o], cos0[o], local, kappa)
        out_kappa[k] = kappa


@njit(cache=True)
def pose_at(starts, bounds, curvatures, s):
    """``sample_path`` at one arc length ``s``: ``(x, z, psi, kappa)`` as floats, the same to
    the bit (one call, for a caller that wants one point)."""
    o, local, curved = _locate(bounds, s)
    kappa = 0.0 if curved < 0 else curvatures[curved]
    psi = starts[o, 2]
    x, z, psi_end = _advance_from(starts[o, 0], starts[o, 1], psi, math.sin(psi), math.cos(psi),
                                  local, kappa)
    return x, z, psi_end, kappa


@njit(cache=True)
def segment_poses(x, z, psi, lengths, curvatures, out):
    """``out`` (4, 3): the start pose (x, z, psi) and the pose after each of the three
    segments of ``lengths`` (3,) m at ``curvatures`` (3,) 1/m, flown in turn."""
    out[0, 0], out[0, 1], out[0, 2] = x, z, psi
    for k in range(3):
        out[k + 1, 0], out[k + 1, 1], out[k + 1, 2] = _advance(
            out[k, 0], out[k, 1], out[k, 2], lengths[k], curvatures[k])


@njit(cache=True)
def sample_grid(starts, bounds, curvatures, joints, offsets, ds, out):
    """Samples ``k = 0 .. K-1`` of a chain of S Dubins paths flown end to end (a
    ``ReferencePath``) at arc lengths ``ds * k``, into ``out`` (K, 4) as (x, z, psi, kappa).

    ``starts`` (S, 4, 3), ``bounds`` (S, 4) and ``curvatures`` (S, 3) are each path's
    (``sample_path``); ``joints`` (S + 1,) the arc lengths where each path starts and the
    last ends; ``offsets`` (S,) what each path's heading gets added to stay continuous. A
    sample belongs to the last path that starts at or before it (a path of zero length
    gets none), the first path's line runs on before the start and the last's past the end:
    ``ReferencePath.sample`` at those arc lengths, sample for sample and to the bit."""
    n_paths, n_samples = starts.shape[0], out.shape[0]
    first = 0
    for m in range(n_paths):
        last = n_samples
        if m + 1 < n_paths:  # the first sample at or past the next path's start
            last = first
            while last < n_samples and ds * last < joints[m + 1]:
                last += 1
        if last > first:
            local = np.empty(last - first)
            for k in range(first, last):
                local[k - first] = ds * k - joints[m]
            sample_path(starts[m], bounds[m], curvatures[m], local, out[first:last, 0],
                        out[first:last, 1], out[first:last, 2], out[first:last, 3])
            for k in range(first, last):
                out[k, 2] += offsets[m]
        first = last
