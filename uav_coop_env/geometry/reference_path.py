"""Reference paths: one or more Dubins paths flown end to end.

The static planner (Sec. 3.1.2) gives each UAV a path made of one Dubins path, or two joined
at the virtual "intermediate point" (Eq. (4)). Path followers and the environment only need
arc-length sampling of the whole thing, which this class provides.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.geometry._path_kernel import sample_grid
from uav_coop_env.geometry.dubins_path import DubinsPath


@dataclass(frozen=True)
class ReferencePath:
    """Dubins paths joined end to end (each starts where the previous ends).

    Attributes:
        segments: the Dubins paths in flight order (at least one).
    """

    segments: tuple[DubinsPath, ...]

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError("segments must hold at least one DubinsPath")
        for k in range(1, len(self.segments)):
            end = self.segments[k - 1].end
            start = self.segments[k].start
            gap = math.hypot(end[0] - start[0], end[1] - start[1])
            turn = abs((end[2] - start[2] + math.pi) % (2.0 * math.pi) - math.pi)
            if gap > 1e-6 or turn > 1e-9:
                raise ValueError(f"segment {k} starts {gap:.3g} m / {turn:.3g} rad away from "
                                 f"the end of segment {k - 1}")

    @property
    def length(self) -> float:
        """Total length, m."""
        return float(sum(seg.length for seg in self.segments))

    @property
    def start(self) -> tuple[float, float, float]:
        """Start pose ``(x_m, z_m, psi_rad)``."""
        return self.segments[0].start

    @property
    def end(self) -> tuple[float, float, float]:
        """End pose ``(x_m, z_m, psi_rad)`` (psi continuous, not wrapped)."""
        x, z, psi, _ = self.sample(np.array([self.length]))
        return float(x[0]), float(z[0]), float(psi[0])

    @property
    def words(self) -> tuple[str, ...]:
        """The Dubins word of each segment."""
        return tuple(seg.word for seg in self.segments)

    def sample(self, s: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Pose and curvature at arc lengths ``s`` along the whole path.

        Args:
            s: arc lengths from the start, m, any shape; beyond either end the path continues
                straight along its end tangent.

        Returns:
            ``(x, z, psi, curvature)`` shaped like ``s``: m, m, rad (continuous heading),
            1/m (signed, positive toward increasing psi).
        """
        s = np.asarray(s, dtype=np.float64)
        bounds = np.cumsum([0.0] + [seg.length for seg in self.segments])
        out = [np.empty(s.shape) for _ in range(4)]
        pieces = zip(self.segments, self._heading_offsets, strict=True)
        # (the table's grid is sampled by ``sample_grid``, compiled, to the same samples)
        index = np.clip(np.searchsorted(bounds, s, side="right") - 1, 0,
                        len(self.segments) - 1)
        for k, (seg, offset) in enumerate(pieces):
            mask = index == k
            if mask.any():
                x, z, psi, kappa = seg.sample(s[mask] - bounds[k])
                out[0][mask], out[1][mask], out[2][mask], out[3][mask] = x, z, psi + offset, kappa
        return tuple(out)

    def sample_grid(self, ds: float, out: NDArray[np.float64]) -> None:
        """Write ``sample(ds * arange(K))`` into ``out`` ``(K, 4)``, a sample's (x, z, psi,
        curvature) per row, in one compiled pass (a reset samples every path so, on the
        reference table's grid); the same samples to the bit.

        Args:
            ds: grid spacing, m, > 0.
            out: ``(K, 4)`` float64 array, written in place (its rows may be any stride).
        """
        segs = self.segments
        sample_grid(np.array([seg.segment_starts for seg in segs]),
                    np.array([seg.segment_bounds for seg in segs]),
                    np.array([seg.curvature_array for seg in segs]),
                    np.cumsum([0.0] + [seg.length for seg in segs]),
                    np.array(self._heading_offsets), float(ds), out)

    @cached_property
    def _heading_offsets(self) -> tuple[float, ...]:
        """Per segment, what to add to its own heading so that psi stays continuous.

        A segment's start heading may be stored wrapped (e.g. 350 deg where the previous one
        ended at -10 deg); the offset carries the turn flown so far across the joint
        (computed once: the path is frozen).
        """
        offsets = [0.0]
        for prev, seg in itertools.pairwise(self.segments):
            offsets.append(offsets[-1] + prev.end[2] - seg.start[2])
        return tuple(offsets)
