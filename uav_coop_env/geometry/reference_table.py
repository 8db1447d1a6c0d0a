"""Reference paths sampled on a common arc-length grid, for fast batched projection.

At reset each UAV's reference path (planner output) is sampled every ``ds`` metres, past
its end along the final tangent so all paths share one grid, and split into runs of
constant curvature (lines and arcs). Each step, every UAV's position is projected onto its
path in a window around its last along-track position: the first nearest sample of the
window, found from the few samples each run's geometry leaves in question (the same sample
as a scan of the whole window, ``_reference_kernel``), in one compiled pass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.geometry._projection_kernel import (
    NAN_ARC_LENGTH,
    empty_runs,
    index_runs,
    interpolate,
    project,
)
from uav_coop_env.geometry.reference_path import ReferencePath

#: Window searched around the last along-track position: this far back and ahead, m.
_BACK_M, _AHEAD_M = 250.0, 750.0


@dataclass
class Projection:
    """Where each UAV is relative to its reference path (all ``(B, N)``).

    Attributes:
        s: along-track position, m. cross: signed cross-track error, m (positive left of the
            path, toward increasing psi). psi: path tangent heading at s, rad (continuous).
    """

    s: NDArray[np.float64]
    cross: NDArray[np.float64]
    psi: NDArray[np.float64]


class ReferenceTable:
    """Sampled reference paths of B episodes x N UAVs.

    The table stores P rows of paths (``(P, N, K)`` samples) and serves B episodes through
    ``rows`` ``(B,)``: episode b reads stored row ``rows[b]``. By default P = B and
    ``rows = arange(B)``; a plan pool shares P rows among many episodes (``select``).

    Args:
        paths: ``P`` sequences of ``N`` ``ReferencePath``.
        ds: sample spacing, m.
        extension_m: how far past the longest path the grid runs (straight extension).
    """

    def __init__(self, paths: list[list[ReferencePath]], ds: float = 5.0,
                 extension_m: float = 3000.0) -> None:
        self.ds = float(ds)
        self.extension_m = float(extension_m)
        self._paths = [list(row) for row in paths]
        self._all_lengths = np.array([[p.length for p in row] for row in paths])  # (P, N)
        self._allocate(self._samples_for(self._all_lengths.max()))
        for i in range(len(self._paths)):
            self._sample_row(i)
        self._window = int(np.ceil((_BACK_M + _AHEAD_M) / ds))
        self._back = int(np.ceil(_BACK_M / ds))
        self.select(np.arange(len(self._paths)))

    def _samples_for(self, length_m: float) -> int:
        return int(np.ceil((length_m + self.extension_m) / self.ds)) + 1

    def _allocate(self, k: int) -> None:
        p, n = self._all_lengths.shape
        # One array, a sample's x, z, psi and kappa side by side (32 bytes): the projection
        # reads a few samples around each UAV's foot in a table far larger than the cache,
        # and so finds all four of a sample in one cache line instead of four.
        self._samples = np.empty((p, n, k, 4))
        self.x, self.z, self.psi, self.kappa = (self._samples[..., c] for c in range(4))
        self._runs = empty_runs((p, n), 8)  # see ``runs``

    def _sample_row(self, i: int) -> None:
        for j, path in enumerate(self._paths[i]):  # reset only: once per path
            path.sample_grid(self.ds, self._samples[i, j])
            self._index_runs(i, j)

    def _index_runs(self, i: int, j: int) -> None:
        """Find path (i, j)'s runs, growing the run arrays when it has more than they hold."""
        while True:
            starts, records = (a[i, j] for a in self._runs)
            starts[:] = self.n_samples  # past the last run: no sample
            if index_runs(self.x[i, j], self.z[i, j], self.psi[i, j], self.kappa[i, j],
                          self.ds, starts, records) >= 0:
                return
            old_starts, old_records = self._runs
            held = old_records.shape[2]
            self._runs = empty_runs(old_records.shape[:2], 2 * held)
            new_starts, new_records = self._runs
            new_starts[:, :, :held + 1] = old_starts
            new_starts[:, :, held + 1:] = self.n_samples
            new_records[:, :, :held] = old_records

    def select(self, rows: NDArray[np.intp]) -> None:
        """Make the table's B episodes rows ``rows`` (B,) of the stored paths: a pool of P
        sampled plans serves any number of episodes without copying samples."""
        rows = np.ascontiguousarray(rows, dtype=np.intp)
        if rows.ndim != 1 or (rows.size and not 0 <= rows.min() <= rows.max() < len(self._paths)):
            raise ValueError(f"rows must be a 1-D array of indices in [0, {len(self._paths)}); "
                             f"got {rows}")
        self.rows = rows
        self.lengths = self._all_lengths[rows]  # (B, N)

    def set_row(self, i: int, paths: list[ReferencePath]) -> None:
        """Replace stored row ``i`` with new paths (one episode's reset); the grid grows
        (every row re-sampled) when a path is longer than it covers."""
        self._paths[i] = list(paths)
        self._all_lengths[i] = [p.length for p in paths]
        k = self._samples_for(self._all_lengths[i].max())
        if k > self.n_samples:
            self._allocate(k)
            for row in range(len(self._paths)):
                self._sample_row(row)
        else:
            self._sample_row(i)
        self.lengths = self._all_lengths[self.rows]

    @property
    def runs(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Each stored path's runs of constant curvature, as the compiled projection reads
        them: first sample indices ``(P, N, R + 1)`` (``n_samples`` past the last run) and
        records ``(P, N, R, RECORD_SIZE)``, geometry and kind (``_reference_kernel.index_runs``)."""
        return self._runs

    @property
    def n_samples(self) -> int:
        return self.x.shape[2]

    def curvature(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed curvature (1/m) at arc lengths ``s`` (B, N), or ``(K, B, N)`` (K arc
        lengths per UAV at once): that of the sample at or before s (curvature is piecewise
        constant along a Dubins path)."""
        j = np.clip((s / self.ds).astype(np.intp), 0, self.n_samples - 1)
        return self.kappa[self._take(s) + (j,)]

    def _take(self, s: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Row and UAV indices for arc lengths ``s`` (..., B, N) (they broadcast)."""
        return self.rows[:, None], np.arange(s.shape[-1])[None, :]

    def point(self, s: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """Position and tangent heading at arc lengths ``s`` (B, N), linearly interpolated
        (clipped to the sampled range); ValueError on NaN. One compiled pass
        (``_reference_kernel.interpolate``) where ``s`` is one arc length per episode and
        UAV, else ``point_numpy``: the same bits."""
        s = np.asarray(s, dtype=np.float64)
        if s.ndim == 2 and s.shape == (self.rows.size, self.x.shape[1]):
            out = [np.empty(s.shape) for _ in range(3)]
            interpolate(self._samples, self.rows, self.ds, s, out[0], out[1], out[2])
            return tuple(out)
        if np.isnan(s).any():
            raise ValueError(NAN_ARC_LENGTH)
        return self.point_numpy(s)

    def point_numpy(self, s: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """``point``'s definition in numpy, for any ``s`` (..., B, N) that broadcasts
        against the episodes and UAVs."""
        f = np.clip(s / self.ds, 0.0, self.n_samples - 1.000001)
        j = f.astype(np.intp)
        w = f - j
        take = self._take(s)
        out = []
        for table in (self.x, self.z, self.psi):
            lo, hi = table[take + (j,)], table[take + (j + 1,)]
            out.append(lo + w * (hi - lo))
        return tuple(out)

    def project(self, pos: NDArray[np.float64], s_prev: NDArray[np.float64],
                rows: NDArray[np.intp] | None = None, scan_only: bool = False) -> Projection:
        """Project ``(B, N, 2)`` positions onto the paths near ``s_prev`` (B, N): the nearest
        sample in the window, then the foot point on the segment beside it that holds it.
        ``rows`` (default: the selected ones) says which stored row each episode reads, so a
        subset of episodes can be projected alone. ``scan_only`` scans every sample of the
        window, the definition (the same answer, slower: for tests)."""
        out = [np.empty(s_prev.shape) for _ in range(3)]
        rows = self.rows if rows is None else np.ascontiguousarray(rows, dtype=np.intp)
        s_prev = np.ascontiguousarray(s_prev, dtype=np.float64)
        project(self.x, self.z, self.psi, *self.runs, rows, self.ds,
                np.ascontiguousarray(pos, dtype=np.float64), s_prev, s_prev, self._back,
                self._window, out[0], out[1], out[2], scan_only)
        return Projection(s=out[0], cross=out[1], psi=out[2])
