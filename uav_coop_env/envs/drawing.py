"""The matplotlib primitives every picture of a flight shares: the terminal ring and target,
a reference path, kilometre axes (the renderer and the harness's plots draw with these).

matplotlib is imported lazily, with the Agg backend unless one is already chosen, so that
importing the package never needs a display.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes

    from uav_coop_env.geometry.reference_path import ReferencePath


def pyplot():
    """matplotlib.pyplot, with the Agg backend unless one is chosen (no display needed)."""
    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


KM = 1e-3
"""Plots draw kilometres."""


def draw_ring(ax: Axes, target: tuple[float, float], radius_m: float,
              label: bool = False) -> None:
    """The terminal ring (dashed) and the target (star) of a plan, in km."""
    tx, tz = target
    bearing = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot((tx + radius_m * np.cos(bearing)) * KM, (tz + radius_m * np.sin(bearing)) * KM,
            "k--", lw=0.7, label=f"terminal ring ({radius_m:.0f} m)" if label else None)
    ax.plot(tx * KM, tz * KM, "k*", ms=10, label="target" if label else None)


def draw_reference_path(ax: Axes, path: ReferencePath, color: str, lw: float = 0.8,
                        alpha: float = 0.4, label: str | None = None) -> None:
    """A reference path sampled along its length, in km."""
    x, z, _, _ = path.sample(np.linspace(0.0, path.length, 600))
    ax.plot(x * KM, z * KM, color=color, lw=lw, alpha=alpha, label=label)
