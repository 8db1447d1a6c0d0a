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


def pyplot():
    """matplotlib.pyplot, with the Agg backend unless one is chosen (no display needed)."""
    import matplotlib

    if "MPLBACKEND" not in os.environ:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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
    km = 1e-3
    tx, tz = plan.target
    bearing = np.linspace(0.0, 2.0 * np.pi, 361)
    ring = plan.ring_radius_m
    ax.plot((tx + ring * np.cos(bearing)) * km, (tz + ring * np.sin(bearing)) * km, "k--",
            lw=0.8, label=f"terminal ring ({ring:.0f} m)")
    ax.plot(tx * km, tz * km, "k*", ms=12, label="target")
    arrow = 0.08 * max(np.ptp([u.start[0] for u in plan.uavs] + [tx]),
                       np.ptp([u.start[1] for u in plan.uavs] + [tz]), 4 * ring) * km
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, uav in enumerate(plan.uavs):
        c = colors[i % len(colors)]
        x, z, _, _ = uav.path.sample(np.linspace(0.0, uav.length_m, 600))
        ax.plot(x * km, z * km, color=c, lw=1.6,
                label=f"UAV {i + 1}: {'+'.join(uav.path.words)}, R={uav.turn_radius_m:.0f} m, "
                      f"{uav.length_m:.1f} m")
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
