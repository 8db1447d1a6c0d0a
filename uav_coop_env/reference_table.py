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
        self.kappa = np.empty((b, n, k))
        for i, row in enumerate(paths):
            for j, path in enumerate(row):  # reset only: once per path
                self.x[i, j], self.z[i, j], self.psi[i, j], self.kappa[i, j] = path.sample(grid)
        self._window = int(np.ceil((_BACK_M + _AHEAD_M) / ds))
        self._back = int(np.ceil(_BACK_M / ds))

    @property
    def n_samples(self) -> int:
        return self.x.shape[2]

    def curvature(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        """Signed curvature (1/m) at arc lengths ``s`` (B, N): that of the sample at or
        before s (curvature is piecewise constant along a Dubins path)."""
        j = np.clip((s / self.ds).astype(np.intp), 0, self.n_samples - 1)
        return np.take_along_axis(self.kappa, j[..., None], axis=2)[..., 0]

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
        """Project ``(B, N, 2)`` positions onto the paths near ``s_prev`` (B, N): the nearest
        sample in the window, then the foot point on the segment beside it that holds it."""
        from uav_coop_env._env_kernels import project

        out = [np.empty(s_prev.shape) for _ in range(3)]
        project(self.x, self.z, self.psi, self.ds, np.ascontiguousarray(pos, dtype=np.float64),
                np.ascontiguousarray(s_prev, dtype=np.float64), self._back, self._window, *out)
        return Projection(s=out[0], cross=out[1], psi=out[2])
