"""Matplotlib figures of static plans (paths, ring, slots, target, start poses).

matplotlib is imported lazily, with the Agg backend unless one is already chosen, so that
importing the package never needs a display.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING

import numpy as np

from uav_coop_env.atomic_io import atomic_write

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from uav_coop_env.planning import CooperativePlan
    from uav_coop_env.reference import ReferencePath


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


def plot_plan(plan: CooperativePlan, ax: Axes | None = None, title: str | None = None) -> Figure:
    """Draw a plan in the (x, z) plane: x to the right, z up (docs/design.md conventions).

    Args:
        plan: the static plan.
        ax: axes to draw into; a new 8 x 8 inch figure when None.
        title: figure title.

    Returns:
        The figure drawn into.
    """
    plt = pyplot()
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 8))
    else:
        fig = ax.figure
    km = KM
    tx, tz = plan.target
    ring = plan.ring_radius_m
    draw_ring(ax, plan.target, ring, label=True)
    arrow = 0.08 * max(np.ptp([u.start[0] for u in plan.uavs] + [tx]),
                       np.ptp([u.start[1] for u in plan.uavs] + [tz]), 4 * ring) * km
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, uav in enumerate(plan.uavs):
        c = colors[i % len(colors)]
        draw_reference_path(ax, uav.path, c, lw=1.6, alpha=1.0,
                            label=f"UAV {i + 1}: {'+'.join(uav.path.words)}, "
                                  f"R={uav.turn_radius_m:.0f} m, {uav.length_m:.1f} m")
        for pose, marker in ((uav.start, "o"), (uav.slot, "s")):
            ax.plot(pose[0] * km, pose[1] * km, marker, color=c, ms=6)
            ax.arrow(pose[0] * km, pose[1] * km, arrow * np.cos(pose[2]),
                     arrow * np.sin(pose[2]), color=c, width=arrow * 0.04,
                     length_includes_head=True)
        if uav.intermediate is not None:
            ax.plot(uav.intermediate[0] * km, uav.intermediate[1] * km, "x", color=c, ms=8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("z (km)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"Static cooperative plan: spread {plan.length_spread_m:.3g} m, "
                          f"arrival {plan.arrival_time_s:.1f} s")
    return fig


def save_figure(fig: Figure, path: str | os.PathLike, dpi: int = 120) -> None:
    """Save ``fig`` atomically (format from the file suffix) and close it."""
    fmt = os.path.splitext(os.fspath(path))[1].lstrip(".") or "png"
    atomic_write(path, lambda f: fig.savefig(f, format=fmt, dpi=dpi, bbox_inches="tight"))
    pyplot().close(fig)
