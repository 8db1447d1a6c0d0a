"""Reference paths sampled on a common arc-length grid, for fast batched projection.

At reset each UAV's reference path (planner output) is sampled every ``ds`` metres, past
its end along the final tangent so all paths share one grid. Each step, every UAV's position
is projected onto its path in a window around its last along-track position: one gather and
one argmin over ``(B, N, W)`` arrays, no Python loop over UAVs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.reference import ReferencePath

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

    Args:
        paths: ``B`` sequences of ``N`` ``ReferencePath``.
        ds: sample spacing, m.
        extension_m: how far past the longest path the grid runs (straight extension).
    """

    def __init__(self, paths: list[list[ReferencePath]], ds: float = 5.0,
                 extension_m: float = 3000.0) -> None:
        self.ds = float(ds)
        self.lengths = np.array([[p.length for p in row] for row in paths])  # (B, N)
        k = int(np.ceil((self.lengths.max() + extension_m) / ds)) + 1
        grid = ds * np.arange(k)
        b, n = self.lengths.shape
        self.x = np.empty((b, n, k))
        self.z = np.empty((b, n, k))
        self.psi = np.empty((b, n, k))
        for i, row in enumerate(paths):
            for j, path in enumerate(row):  # reset only: once per path
                self.x[i, j], self.z[i, j], self.psi[i, j], _ = path.sample(grid)
        self._window = int(np.ceil((_BACK_M + _AHEAD_M) / ds))
        self._back = int(np.ceil(_BACK_M / ds))

    @property
    def n_samples(self) -> int:
        return self.x.shape[2]

    def point(self, s: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
        """Position and tangent heading at arc lengths ``s`` (B, N), linearly interpolated."""
        f = np.clip(s / self.ds, 0.0, self.n_samples - 1.000001)
        j = f.astype(np.intp)
        w = f - j
        take = (np.arange(s.shape[0])[:, None], np.arange(s.shape[1])[None, :])
        out = []
        for table in (self.x, self.z, self.psi):
            lo, hi = table[take + (j,)], table[take + (j + 1,)]
            out.append(lo + w * (hi - lo))
        return tuple(out)

    def project(self, pos: NDArray[np.float64], s_prev: NDArray[np.float64]) -> Projection:
        """Project ``(B, N, 2)`` positions onto the paths near ``s_prev`` (B, N)."""
        b, n, k = self.x.shape
        start = np.clip((s_prev / self.ds).astype(np.intp) - self._back, 0,
                        max(k - self._window - 1, 0))
        idx = start[..., None] + np.arange(min(self._window, k - 1))  # (B, N, W)
        px = np.take_along_axis(self.x, idx, axis=2)
        pz = np.take_along_axis(self.z, idx, axis=2)
        dx, dz = pos[..., 0:1] - px, pos[..., 1:2] - pz
        best = np.argmin(dx * dx + dz * dz, axis=2)
        j = np.take_along_axis(idx, best[..., None], axis=2)[..., 0]
        # Refine on the segment (j, j+1) or (j-1, j), whichever holds the foot point.
        j = np.clip(j, 0, k - 2)
        b_i, n_i = np.arange(b)[:, None], np.arange(n)[None, :]
        x0, z0 = self.x[b_i, n_i, j], self.z[b_i, n_i, j]
        x1, z1 = self.x[b_i, n_i, j + 1], self.z[b_i, n_i, j + 1]
        ex, ez = x1 - x0, z1 - z0
        seg2 = np.maximum(ex * ex + ez * ez, 1e-12)
        t = ((pos[..., 0] - x0) * ex + (pos[..., 1] - z0) * ez) / seg2
        back = (t < 0) & (j > 0)
        j = np.where(back, j - 1, j)
        x0, z0 = self.x[b_i, n_i, j], self.z[b_i, n_i, j]
        x1, z1 = self.x[b_i, n_i, j + 1], self.z[b_i, n_i, j + 1]
        ex, ez = x1 - x0, z1 - z0
        seg2 = np.maximum(ex * ex + ez * ez, 1e-12)
        rx, rz = pos[..., 0] - x0, pos[..., 1] - z0
        t = np.clip((rx * ex + rz * ez) / seg2, 0.0, 1.0)
        seg = np.sqrt(seg2)
        cross = (ex * rz - ez * rx) / seg
        psi0, psi1 = self.psi[b_i, n_i, j], self.psi[b_i, n_i, j + 1]
        return Projection(s=(j + t) * self.ds, cross=cross, psi=psi0 + t * (psi1 - psi0))
