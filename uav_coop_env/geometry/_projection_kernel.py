"""Compiled projection of positions onto the sampled reference paths of ``ReferenceTable``
(the formula is documented there; this is its only implementation), and the compiled twin
of ``ReferenceTable.point``'s interpolation (``interpolate``).

The projection is defined by a scan: the first sample of least squared distance in the
window. A reference path is lines and arcs, so the samples fall into runs of constant
curvature that lie on one line or one circle (``index_runs`` finds them, and checks each
sample against the run's geometry); on such a run the squared distance to a point has a
single minimum (a line's is a parabola in the sample index; an arc's, over less than
2.5 rad, falls to the point's foot on the circle and rises after it, or is monotone), so
the run's nearest samples are its two ends and the few around the foot point. ``project``
evaluates only those, with the scan's own arithmetic and its first-index rule on ties, so it
returns the scan's sample to the bit (``project(..., scan_only=True)`` is the scan, kept as
its twin; ``tests/test_kernel_twins.py`` holds the two equal).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import NDArray

from uav_coop_env.common._prefetch import prefetch

#: Run kinds: samples on a line, on a circle, or neither (every sample is scanned).
LINE, ARC, SCAN = 0, 1, 2
#: A run's record: its geometry (4 values, ``index_runs``), then its kind (as a float), side
#: by side, so the projection reads both from one cache line of a table far larger than the
#: cache.
KIND, RECORD_SIZE = 4, 5
#: A run whose samples stray further than this from its line or circle is scanned, m.
GEOMETRY_TOLERANCE_M = 1e-6
#: Arcs over more than this within the window are scanned (below pi: one minimum), rad.
MAX_ARC_SPAN_RAD = 2.5
#: Points this close to an arc's centre are scanned (every sample nearly as far), m; to it
#: is added 10 GEOMETRY_TOLERANCE_M (R / ds)^2, about 9 times the distance within which a
#: sample just outside the margin below could be as near as one beside the foot, given the
#: samples' own errors (next comment).
MIN_CENTRE_DISTANCE_M = 1.0
#: Samples on each side of the foot point's two neighbours evaluated (the minimum is one of
#: those two). A sample outside is (1 + FOOT_MARGIN) ds or more from the foot, the nearer
#: neighbour ds / 2 or less: on a line their squared distances differ by at least
#: 3.75 ds^2 (94 m^2 at ds = 5 m), on an arc of radius R, seen from r off its centre, by at
#: least 3.75 r ds^2 / R; a sample's error of GEOMETRY_TOLERANCE_M moves a squared distance
#: by 2 d GEOMETRY_TOLERANCE_M, under 0.1 m^2 at d = 30 km, and the arc's bound holds for
#: r above ~1.1 GEOMETRY_TOLERANCE_M (R / ds)^2.
FOOT_MARGIN = 1
#: Windows or runs of at most this many samples are scanned whole.
SHORT_RUN = 12
#: ``ReferenceTable.point``'s error for a NaN arc length (the compiled and the numpy path).
NAN_ARC_LENGTH = "ReferenceTable.point: arc lengths must not be NaN"


@njit(cache=True)
def interpolate(samples, rows, ds, s, out_x, out_z, out_psi):
    """``ReferenceTable.point`` for ``(B, N)`` arc lengths ``s`` (episode b reads stored row
    ``rows[b]`` of ``samples`` ``(P, N, K, 4)``: x, z, psi, kappa): the same operations in the
    same order as its numpy form, so the same bits. Writes the three ``(B, N)`` outputs.
    Raises ValueError on a NaN arc length (numpy's form would index with garbage)."""
    b_count, n = s.shape
    top = samples.shape[2] - 1.000001
    for b in range(b_count):
        row = rows[b]
        for k in range(n):
            f = s[b, k] / ds
            if f != f:
                raise ValueError(NAN_ARC_LENGTH)
            f = min(max(f, 0.0), top)  # np.clip: the maximum, then the minimum
            j = int(f)
            w = f - j
            lo, hi = samples[row, k, j], samples[row, k, j + 1]
            out_x[b, k] = lo[0] + w * (hi[0] - lo[0])
            out_z[b, k] = lo[1] + w * (hi[1] - lo[1])
            out_psi[b, k] = lo[2] + w * (hi[2] - lo[2])


@njit(cache=True)
def index_runs(x, z, psi, kappa, ds, starts, records):
    """Split one sampled path ``(K,)`` into runs of constant curvature (and, on lines,
    constant heading) and check each against its geometry.

    Writes run r's first sample index to ``starts[r]`` (and ``K`` after the last), and its
    record ``records[r]`` ``(RECORD_SIZE,)``: its geometry, a line's first sample and
    direction (x0, z0, u_x, u_z) or an arc's centre, signed curvature and the angle of the
    radius to its first sample (c_x, c_z, kappa, a0), then at ``KIND`` its kind (``LINE``,
    ``ARC`` or ``SCAN``). Returns the number of runs, or -1 when ``records`` has no room for
    them (the caller grows it and calls again)."""
    k = x.shape[0]
    capacity = records.shape[0]
    n_runs = 0
    first = 0
    while first < k:
        last = first + 1
        # A line ends where its heading changes too: straight segments joined at a kink
        # (a turn of zero length between them) are two lines.
        while last < k and kappa[last] == kappa[first] and (
                kappa[first] != 0.0 or psi[last] == psi[first]):
            last += 1
        if n_runs >= capacity:
            return -1
        starts[n_runs] = first
        kap = kappa[first]
        g = records[n_runs]
        kind = LINE if kap == 0.0 else ARC
        if kind == LINE:
            ux, uz = math.cos(psi[first]), math.sin(psi[first])
            g[0], g[1], g[2], g[3] = x[first], z[first], ux, uz
            for q in range(first, last):
                along = (q - first) * ds
                ex = x[q] - (x[first] + along * ux)
                ez = z[q] - (z[first] + along * uz)
                if not ex * ex + ez * ez <= GEOMETRY_TOLERANCE_M ** 2:
                    kind = SCAN
                    break
        else:
            # The centre lies 1/kappa along the left normal (-sin psi, cos psi).
            cx = x[first] - math.sin(psi[first]) / kap
            cz = z[first] + math.cos(psi[first]) / kap
            g[0], g[1], g[2] = cx, cz, kap
            g[3] = math.atan2(z[first] - cz, x[first] - cx)
            # The radius to each sample, turned by kappa ds from the last (a rotation, no
            # trigonometry per sample: its rounding drifts by ~1e-9 m over a whole path).
            c_step, s_step = math.cos(kap * ds), math.sin(kap * ds)
            rx, rz = x[first] - cx, z[first] - cz
            for q in range(first, last):
                ex, ez = x[q] - (cx + rx), z[q] - (cz + rz)
                if not ex * ex + ez * ez <= GEOMETRY_TOLERANCE_M ** 2:
                    kind = SCAN
                    break
                rx, rz = rx * c_step - rz * s_step, rx * s_step + rz * c_step
        g[KIND] = kind
        n_runs += 1
        first = last
    starts[n_runs] = k
    return n_runs


@njit(cache=True, inline="always")
def _squared_distance(px, pz, tx, tz, row, i, q):
    """The scan's squared distance from (px, pz) to sample ``q`` of path ``(row, i)``."""
    dx, dz = px - tx[row, i, q], pz - tz[row, i, q]
    return dx * dx + dz * dz


@njit(cache=True, inline="always")
def _consider(px, pz, tx, tz, row, i, lo, hi, best, best_d):
    """The scan's squared distances of samples ``[lo, hi)`` of path ``(row, i)``, each kept
    if less than the best so far (or equal at an earlier index: the scan keeps the first
    minimum)."""
    if hi - lo == 4:  # the usual candidates (FOOT_MARGIN = 1): a tournament, no branches
        d0 = _squared_distance(px, pz, tx, tz, row, i, lo)
        d1 = _squared_distance(px, pz, tx, tz, row, i, lo + 1)
        d2 = _squared_distance(px, pz, tx, tz, row, i, lo + 2)
        d3 = _squared_distance(px, pz, tx, tz, row, i, lo + 3)
        # The later of two only where strictly nearer, or where the earlier is NaN: the
        # scan's first minimum, which a NaN never is (it loses every comparison).
        q01, d01 = (lo + 1, d1) if d1 < d0 or d0 != d0 else (lo, d0)
        q23, d23 = (lo + 3, d3) if d3 < d2 or d2 != d2 else (lo + 2, d2)
        q, d = (q23, d23) if d23 < d01 or d01 != d01 else (q01, d01)
        if d < best_d or (d == best_d and q < best):
            return q, d
        return best, best_d
    for q in range(lo, hi):
        d = _squared_distance(px, pz, tx, tz, row, i, q)
        if d < best_d or (d == best_d and q < best):
            best, best_d = q, d
    return best, best_d


@njit(cache=True, inline="always")
def _wrap(angle):
    """``angle`` wrapped to [-pi, pi) (to rounding), rad. A floor, not Python's ``%``,
    which numba computes through ``fmod``: only which samples are evaluated depends on it,
    never the answer (their margins are samples wide)."""
    return angle - 2.0 * math.pi * math.floor((angle + math.pi) * (0.5 / math.pi))


#: Odd Taylor coefficients of atan (1, -1/3, 1/5, ...) to a^15, for ``rough_atan2``.
_ATAN_TERMS = (1.0, -1.0 / 3.0, 1.0 / 5.0, -1.0 / 7.0, 1.0 / 9.0, -1.0 / 11.0, 1.0 / 13.0,
               -1.0 / 15.0)
_TAN_PI_8 = math.sqrt(2.0) - 1.0
#: ``rough_atan2``'s largest error, rad: the first term of the series left out, a^17 / 17
#: at a = tan(pi / 8), ~1.8e-8 (a test holds it to that).
ROUGH_ATAN2_ERROR_RAD = _TAN_PI_8 ** 17 / 17.0


@njit(cache=True, inline="always")
def rough_atan2(y, x):
    """``atan2(y, x)`` within ``ROUGH_ATAN2_ERROR_RAD``, without a library call: the ratio
    of the smaller to the larger magnitude, taken below tan(pi/8) by a quarter-turn shift
    where it is above, then the series to a^15, then the octant. The projection uses it
    only to choose which samples to evaluate; their margins are samples wide (a sample
    spans ds / R rad, ~5e-4 rad on an arc of 9 km), so no answer depends on its error.
    NaN in, NaN out."""
    if x != x or y != y:
        return math.nan
    ax, ay = abs(x), abs(y)
    big, small = max(ax, ay), min(ax, ay)
    # atan(s / b) = pi/4 + atan((s - b) / (s + b)) above tan(pi/8): one division either way
    # (it is on the projection's longest chain of dependent operations).
    shift = small > _TAN_PI_8 * big
    numerator, denominator = (small - big, small + big) if shift else (small, big)
    a = numerator / denominator if denominator > 0.0 else 0.0
    a2 = a * a
    series = _ATAN_TERMS[7]
    for k in range(6, -1, -1):
        series = series * a2 + _ATAN_TERMS[k]
    angle = a * series + (0.25 * math.pi if shift else 0.0)
    angle = 0.5 * math.pi - angle if ay > ax else angle
    angle = math.pi - angle if x < 0.0 else angle
    return -angle if y < 0.0 else angle


@njit(cache=True, inline="always")
def _around(centre, lo, hi):
    """Samples within ``FOOT_MARGIN`` of ``centre`` (clamped into the run), as a range."""
    c = min(max(centre, lo), hi - 1)
    return max(lo, c - FOOT_MARGIN), min(hi, c + FOOT_MARGIN + 2)


@njit(cache=True, inline="always")
def _nearest_by_runs(px, pz, tx, tz, row, i, ds, start, stop, starts, records):
    """The scan's nearest sample in ``[start, stop)`` of path ``(row, i)``, from each run's
    candidates (every array is indexed by the path, not sliced: a view costs reference
    counts, per UAV and run): on a
    line the samples around the point's foot (clamped into the run); on an arc those around
    the foot where the point's radius falls within the run's angles, else around the end
    of least angle to it (both ends where the two are close: the distance grows with the
    angle, so the ends hold the minimum)."""
    best, best_d = start, math.inf
    per_ds = 1.0 / ds
    r = 0
    while starts[row, i, r + 1] <= start:
        r += 1
    while starts[row, i, r] < stop:
        first = starts[row, i, r]
        lo, hi = max(first, start), min(starts[row, i, r + 1], stop)
        kind = int(records[row, i, r, KIND])
        g0, g1 = records[row, i, r, 0], records[row, i, r, 1]
        g2, g3 = records[row, i, r, 2], records[row, i, r, 3]
        scanned = kind == SCAN or hi - lo <= SHORT_RUN
        if not scanned and kind == LINE:
            foot = first + ((px - g0) * g2 + (pz - g1) * g3) * per_ds
            if abs(foot) < 1e15:  # not NaN
                a, b = _around(int(math.floor(foot)), lo, hi)
                best, best_d = _consider(px, pz, tx, tz, row, i, a, b, best, best_d)
            else:
                scanned = True
        elif not scanned:
            cx, cz, kap = g0, g1, g2
            qx, qz = px - cx, pz - cz
            # (The divisions by the run's numbers alone run beside the arctangent, not
            # after it: only which samples are evaluated depends on their rounding.)
            step = kap * ds  # the radius turns by kappa ds a sample
            per_step = 1.0 / step
            turns = abs(per_step)  # samples a radian: R / ds
            near = MIN_CENTRE_DISTANCE_M + 10.0 * GEOMETRY_TOLERANCE_M * turns * turns
            if (hi - lo <= MAX_ARC_SPAN_RAD * turns and qx * qx + qz * qz >= near * near):
                # Angles (rad) from the point's radius to the run's ends, signed along it.
                to_lo = _wrap(g3 + step * (lo - first) - rough_atan2(qz, qx))
                to_hi = to_lo + step * (hi - 1 - lo)
                foot = lo - to_lo * per_step
                if lo <= foot <= hi - 1:
                    a, b = _around(int(math.floor(foot)), lo, hi)
                    best, best_d = _consider(px, pz, tx, tz, row, i, a, b, best, best_d)
                else:
                    sep_lo, sep_hi = abs(to_lo), abs(_wrap(to_hi))
                    margin = 10.0 * abs(step)
                    if sep_lo <= sep_hi + margin:
                        a, b = _around(lo, lo, hi)
                        best, best_d = _consider(px, pz, tx, tz, row, i, a, b, best, best_d)
                    if sep_hi <= sep_lo + margin:
                        a, b = _around(hi - 1, lo, hi)
                        best, best_d = _consider(px, pz, tx, tz, row, i, a, b, best, best_d)
            else:
                scanned = True
        if scanned:
            best, best_d = _consider(px, pz, tx, tz, row, i, lo, hi, best, best_d)
        r += 1
    return best


@njit(cache=True, inline="always")
def _window(s_prev, ds, back, window, k):
    start = min(max(int(s_prev / ds) - back, 0), max(k - window - 1, 0))
    return start, min(start + window, k - 1)


@njit(cache=True, inline="always")
def _foot(tx, tz, tpsi, row, i, best, px, pz, k, ds):
    """Foot point on the segment (j, j+1) or (j-1, j) of path ``(row, i)`` that holds the
    nearest sample: (s, signed cross-track, path heading)."""
    j = min(best, k - 2)
    ex, ez = tx[row, i, j + 1] - tx[row, i, j], tz[row, i, j + 1] - tz[row, i, j]
    seg2 = max(ex * ex + ez * ez, 1e-12)
    t = ((px - tx[row, i, j]) * ex + (pz - tz[row, i, j]) * ez) / seg2
    if t < 0.0 and j > 0:
        j -= 1
        ex, ez = tx[row, i, j + 1] - tx[row, i, j], tz[row, i, j + 1] - tz[row, i, j]
        seg2 = max(ex * ex + ez * ez, 1e-12)
    rx, rz = px - tx[row, i, j], pz - tz[row, i, j]
    t = min(1.0, max(0.0, (rx * ex + rz * ez) / seg2))
    return ((j + t) * ds, (ex * rz - ez * rx) / math.sqrt(seg2),
            tpsi[row, i, j] + t * (tpsi[row, i, j + 1] - tpsi[row, i, j]))


@njit(cache=True)
def _scan(px, pz, tx, tz, row, i, start, stop):
    """The first sample of path ``(row, i)`` of least squared distance in ``[start, stop)``
    (``start`` when none is less than infinity)."""
    best, best_d = start, math.inf
    for q in range(start, stop):
        d = _squared_distance(px, pz, tx, tz, row, i, q)
        if d < best_d:
            best_d, best = d, q
    return best


#: How many UAVs ahead ``project`` asks for a UAV's table lines (far enough that they
#: arrive while the UAVs between are projected), and how many samples before the
#: extrapolated foot it asks for, and after it plus two (the candidates run from one before
#: the foot's sample to two after, and the extrapolation is nearly always within a sample).
#: Tuned in random flight at 16,384 agents, where the UAVs of the episodes that share a
#: pool row have spread along it and nearly every UAV's samples are a cache miss.
PREFETCH_AHEAD = 4
PREFETCH_SAMPLES = 2


@njit(cache=True)
def project(tx_all, tz_all, tpsi_all, starts_all, records_all, rows, ds, pos, s_prev,
            s_earlier, back, window, out_s, out_cross, out_psi, scan_only):
    """Project positions onto sampled paths in a window around ``s_prev`` (see
    ``ReferenceTable.project``): the scan's nearest sample, found from the runs of
    ``index_runs`` (module docstring), then the foot point on the segment (j, j+1) or
    (j-1, j) that holds it. Episode b reads stored row ``rows[b]``. ``s_earlier`` (B, N),
    the arc lengths a step before ``s_prev``, serves only the prefetch hints (extrapolated
    from the two: where the foot will be); pass ``s_prev`` where there is none. With
    ``scan_only`` every sample of the window is scanned: the definition, which the twin
    test holds the runs' answer to."""
    nb, nn = s_prev.shape
    k = tx_all.shape[2]
    # The UAV PREFETCH_AHEAD after this one, (episode, UAV), stepped along with it.
    ahead_b, ahead_i = divmod(PREFETCH_AHEAD, nn)
    for b in range(nb):
        row = rows[b]
        for i in range(nn):
            if ahead_b < nb:
                # The lines it reads first (``_prefetch.prefetch``, which changes no result):
                # its samples around where its foot will be, extrapolated from its last two
                # arc lengths (nearly always within a sample, even in random flight), and
                # its first runs. One hint a line: in ReferenceTable's layout a sample's x, z
                # and psi share a cache line, two samples a line, and hints for the same
                # line cost time for nothing.
                ahead_row = rows[ahead_b]
                at = (2.0 * s_prev[ahead_b, ahead_i] - s_earlier[ahead_b, ahead_i]) / ds
                q = int(min(at, k - 1.0)) if at >= 0.0 else 0  # (NaN: 0)
                for offset in range(-PREFETCH_SAMPLES, PREFETCH_SAMPLES + 3, 2):
                    prefetch(tx_all, (ahead_row, ahead_i, min(max(q + offset, 0), k - 1)))
                prefetch(starts_all, (ahead_row, ahead_i, 0))
                prefetch(records_all, (ahead_row, ahead_i, 0, 0))
                ahead_i += 1
                if ahead_i == nn:
                    ahead_b, ahead_i = ahead_b + 1, 0
            px, pz = pos[b, i, 0], pos[b, i, 1]
            start, stop = _window(s_prev[b, i], ds, back, window, k)
            if scan_only or stop - start <= SHORT_RUN:
                best = _scan(px, pz, tx_all, tz_all, row, i, start, stop)
            else:
                best = _nearest_by_runs(px, pz, tx_all, tz_all, row, i, ds, start, stop,
                                        starts_all, records_all)
            out_s[b, i], out_cross[b, i], out_psi[b, i] = _foot(tx_all, tz_all, tpsi_all, row,
                                                                i, best, px, pz, k, ds)


def empty_runs(shape: tuple[int, ...], capacity: int
               ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Run arrays for ``shape`` paths with room for ``capacity`` runs each: first sample
    indices ``shape + (capacity + 1,)`` and records ``shape + (capacity, RECORD_SIZE)``
    (``index_runs``; every kind ``SCAN``, every geometry 0)."""
    records = np.zeros(shape + (capacity, RECORD_SIZE))
    records[..., KIND] = SCAN
    return np.zeros(shape + (capacity + 1,), dtype=np.int64), records
