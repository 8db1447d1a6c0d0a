"""One Dubins path as an object: its word, segments and radius, and exact sampling along it
(position, heading and curvature at any arc length). The batched geometry that finds the
words and lengths is ``dubins.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.geometry._path_kernel import advance_poses, pose_at, sample_path, segment_poses
from uav_coop_env.geometry.dubins import (
    WORDS,
    WordSelection,
    as_pose_array,
    as_radii,
    choose_words,
    word_segments_compiled,
)


def advance_pose(x, z, psi, length, curvature):
    """Pose after flying ``length`` metres at constant signed ``curvature`` (1/m).

    Exact for arcs (positive curvature turns toward increasing psi)::

        psi' = psi + kappa l,  x' = x + (sin psi' - sin psi) / kappa,
        z' = z - (cos psi' - cos psi) / kappa,

    and lines (curvature 0): ``x' = x + l cos psi, z' = z + l sin psi``. All arguments
    broadcast; returns ``(x, z, psi)`` arrays (computed by ``_path_kernel.advance_poses``).
    """
    arrays = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (x, z, psi, length, curvature)))
    shape = arrays[0].shape
    flat = [np.ascontiguousarray(a).ravel() for a in arrays]
    out = [np.empty(flat[0].shape) for _ in range(3)]
    advance_poses(*flat, *out)
    return tuple(o.reshape(shape) for o in out)


@dataclass(frozen=True)
class DubinsPath:
    """One Dubins path.

    Attributes:
        word: one of ``WORDS``; letter k is segment k's type (L: turn toward increasing psi,
            R: toward decreasing psi, S: straight).
        segment_lengths: three non-negative segment lengths, m.
        radius: turning radius of the arcs, m.
        start: start pose ``(x_m, z_m, psi_rad)``.
    """

    word: str
    segment_lengths: tuple[float, float, float]
    radius: float
    start: tuple[float, float, float]

    def __post_init__(self) -> None:
        if self.word not in WORDS:
            raise ValueError(f"word must be one of {WORDS}; got {self.word!r}")
        # (math.isfinite: a plan builds thousands of these, and numpy's scalar calls cost µs)
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"radius must be finite and > 0 m; got {self.radius}")
        if len(self.segment_lengths) != 3 or not all(
                math.isfinite(v) and v >= 0 for v in self.segment_lengths):
            raise ValueError("segment_lengths must be three finite lengths >= 0 m; got "
                             f"{self.segment_lengths}")

    @property
    def length(self) -> float:
        """Total length, m (the sum of ``segment_lengths``)."""
        return float(sum(self.segment_lengths))

    @property
    def curvatures(self) -> tuple[float, float, float]:
        """Signed curvature of each segment, 1/m (+1/R for L, -1/R for R, 0 for S)."""
        sign = {"L": 1.0, "R": -1.0, "S": 0.0}
        return tuple(sign[c] / self.radius for c in self.word)  # type: ignore[return-value]

    @cached_property
    def end(self) -> tuple[float, float, float]:
        """Pose at the end of the path, ``(x_m, z_m, psi_rad)``; psi is not wrapped (computed
        once: the path is frozen)."""
        x, z, psi, _ = self.pose_at(self.length)
        return x, z, psi

    def pose_at(self, s: float) -> tuple[float, float, float, float]:
        """``sample`` at one finite arc length ``s`` (m), as floats ``(x_m, z_m, psi_rad,
        curvature_per_m)``: the same values, in one compiled call (no arrays)."""
        if not math.isfinite(s):
            raise ValueError(f"s must be a finite arc length in metres; got {s}")
        return pose_at(self.segment_starts, self.segment_bounds, self.curvature_array, float(s))

    @cached_property
    def segment_starts(self) -> NDArray[np.float64]:
        """``(4, 3)`` poses at the start of each segment and at the end (computed once: the
        path is frozen, and planning samples it many times)."""
        poses = np.empty((4, 3))
        x, z, psi = self.start
        segment_poses(float(x), float(z), float(psi),
                      np.asarray(self.segment_lengths, dtype=np.float64),
                      self.curvature_array, poses)
        return poses

    def sample(self, s: ArrayLike) -> tuple[NDArray[np.float64], ...]:
        """Pose and curvature at arc lengths ``s``.

        Args:
            s: arc lengths from the start, m, any shape. Values below 0 or above ``length``
                extend the path along its start or end tangent (curvature 0 there), which is
                what a path follower looking ahead past the end needs.

        Returns:
            ``(x, z, psi, curvature)``, each shaped like ``s``: m, m, rad (continuous, not
            wrapped: start heading plus the turn flown so far), 1/m (signed).
        """
        s = np.asarray(s, dtype=np.float64)
        if not np.isfinite(s).all():
            raise ValueError("s must be finite arc lengths in metres")
        flat = np.ascontiguousarray(s).ravel()
        out = [np.empty(flat.shape) for _ in range(4)]
        sample_path(self.segment_starts, self.segment_bounds, self.curvature_array, flat, *out)
        return tuple(o.reshape(s.shape) for o in out)

    @cached_property
    def segment_bounds(self) -> NDArray[np.float64]:
        """``(4,)`` arc lengths at the segments' starts and at the end, m."""
        return np.cumsum((0.0,) + tuple(self.segment_lengths))

    @cached_property
    def curvature_array(self) -> NDArray[np.float64]:
        """``(3,)`` float64 ``curvatures``, 1/m (for the compiled samplers)."""
        return np.asarray(self.curvatures, dtype=np.float64)


def _path_from(q0, radius: float, word_code: int, seg_row) -> DubinsPath:
    a, b, c = (float(v) for v in seg_row)
    x, z, psi = (float(v) for v in q0)
    return DubinsPath(word=WORDS[word_code], segment_lengths=(a, b, c), radius=float(radius),
                      start=(x, z, psi))


def shortest_path(q0: ArrayLike, q1: ArrayLike, radius: float,
                  words: WordSelection = "all") -> DubinsPath:
    """The shortest Dubins path from pose ``q0`` to pose ``q1``.

    Args:
        q0: start pose ``(x_m, z_m, psi_rad)``.
        q1: goal pose.
        radius: turning radius, m, > 0.
        words: ``"all"``, ``"paper"`` (Table 1 rule) or a list of allowed word names.

    Returns:
        The chosen ``DubinsPath``; ``sample`` at its ``length`` reproduces ``q1``.
    """
    p0 = as_pose_array(q0, "q0")
    p1 = as_pose_array(q1, "q1")
    if p0.shape[0] != 1 or p1.shape[0] != 1:
        raise ValueError("shortest_path takes one pose pair; use shortest_lengths for many")
    r = as_radii(radius, 1)
    seg = word_segments_compiled(p0, p1, r)
    code = int(choose_words(seg, p0, p1, words)[0])
    return _path_from(p0[0], r[0], code, seg[code, 0])


def shortest_paths(q0s: ArrayLike, q1s: ArrayLike, radii: ArrayLike,
                   words: WordSelection = "all") -> list[DubinsPath]:
    """The shortest Dubins path of every pose pair, computed in one batch.

    The same paths as ``shortest_path`` pair by pair (the batched core is elementwise), for
    a fraction of the time when there are many.

    Args:
        q0s: ``(M, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        q1s: ``(M, 3)`` goal poses.
        radii: turning radius, m, scalar or ``(M,)``; > 0.
        words: as for ``shortest_path``.

    Returns:
        ``M`` ``DubinsPath`` objects, in pair order.
    """
    p0 = as_pose_array(q0s, "q0s")
    p1 = as_pose_array(q1s, "q1s")
    if p0.shape != p1.shape:
        raise ValueError(f"q0s and q1s must have the same shape; got {p0.shape} and {p1.shape}")
    r = as_radii(radii, p0.shape[0])
    seg = word_segments_compiled(p0, p1, r)
    codes = choose_words(seg, p0, p1, words)
    # As Python floats in one go (per-element numpy scalars cost more than the paths).
    chosen = seg[codes, np.arange(codes.size)].tolist()
    return [DubinsPath(word=WORDS[code], segment_lengths=(a, b, c), radius=radius,
                       start=(x, z, psi))
            for code, (a, b, c), radius, (x, z, psi)
            in zip(codes.tolist(), chosen, r.tolist(), p0.tolist(), strict=True)]


def path_of_word(q0: ArrayLike, q1: ArrayLike, radius: float, word: str) -> DubinsPath:
    """The Dubins path of one given word (for CCC words, the shorter of the two solutions).

    Raises:
        ValueError: unknown word, or the word has no path between these poses (LSR/RSL when
            the turning circles overlap; RLR/LRL when they are more than 4R apart).
    """
    if word not in WORDS:
        raise ValueError(f"word must be one of {WORDS}; got {word!r}")
    p0 = as_pose_array(q0, "q0")
    p1 = as_pose_array(q1, "q1")
    r = as_radii(radius, 1)
    code = WORDS.index(word)
    seg = word_segments_compiled(p0, p1, r)[code, 0]
    if not np.isfinite(seg).all():
        raise ValueError(f"word {word} has no path from {p0[0].tolist()} to {p1[0].tolist()} "
                         f"with radius {r[0]} m")
    return _path_from(p0[0], r[0], code, seg)
