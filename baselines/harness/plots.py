"""Figures of plans and evaluations: a static plan (paths, ring, slots, target, start
poses), trajectories on the paper scenario (Fig. 6-8) and the distributions of arrival
spread and heading error over trials (Fig. 10-11). Every figure is saved atomically."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from baselines.results_io import atomic_write
from uav_coop_env.envs.drawing import KM, draw_reference_path, draw_ring, pyplot

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from uav_coop_env.planning.plan_types import CooperativePlan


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


def plot_paper_trajectories(flown: Sequence[tuple[str, dict, Any]], plant: str,
                            path: Path) -> None:
    """Draw the ground tracks of episodes flown on the paper scenario: ``flown`` holds
    (policy name, its row of metrics, the env after the episode) for each policy."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(flown), figsize=(5.5 * len(flown), 5.5), squeeze=False)
    for ax, (name, row, env) in zip(axes[0], flown, strict=True):
        traj = env.unwrapped.trajectory
        plan = env.unwrapped.plan
        draw_ring(ax, plan.target, plan.ring_radius_m)
        for i, uav in enumerate(plan.uavs):
            draw_reference_path(ax, uav.path, f"C{i}", alpha=0.35)
            last = int(np.argmax(~traj.active[:, i])) if (~traj.active[:, i]).any() else None
            track = traj.positions_m[: None if last is None else last + 1, i]
            ax.plot(track[:, 0] / 1e3, track[:, 1] / 1e3, color=f"C{i}", lw=1.5,
                    label=f"UAV {i + 1}")
        ax.set_title(f"{name}: spread {row['arrival_time_spread_s']:.2f} s, heading "
                     f"{row['max_terminal_heading_error_deg']:.2f} deg, Δn "
                     f"{row['max_command_overload_change']:.2f}", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (km)")
        ax.set_ylabel("z (km)")
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"Paper scenario (Table 2), {plant} plant; faint: reference paths")
    save_figure(fig, path)


def plot_distributions(rows: list[dict], policies: Sequence[str], path: Path) -> None:
    """Box plots over trials of arrival-time spread and max terminal heading error."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    for ax, key, label, limit in ((axes[0], "arrival_time_spread_s", "arrival spread (s)", 5.0),
                                  (axes[1], "max_terminal_heading_error_deg",
                                   "max terminal heading error (deg)", 5.0)):
        # Defined only where every UAV arrived (NaN otherwise): those trials only.
        data = [[v for r in rows if r["policy"] == p
                 and math.isfinite(v := float(r[key]) if r[key] != "" else math.nan)]
                for p in policies]
        ax.boxplot(data, tick_labels=list(policies))
        ax.tick_params(axis="x", labelrotation=25)
        ax.axhline(limit, color="r", ls="--", lw=0.8, label="mission limit (Sec. 2.1)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"{len({r['trial'] for r in rows})} trials (spread and heading: trials in "
                 f"which every UAV arrived)")
    save_figure(fig, path)
