"""Figures of the evaluation: trajectories on the paper scenario (Fig. 6-8) and the
distributions of arrival spread and heading error over trials (Fig. 10-11)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from uav_coop_env.plotting import draw_reference_path, draw_ring, pyplot, save_figure


def plot_paper_trajectories(policies: Sequence[str], plant: str, path: Path) -> None:
    """Fly every policy once on the paper scenario (seed 0) and draw the ground tracks."""
    from baselines.episode import run_episode

    plt = pyplot()
    fig, axes = plt.subplots(1, len(policies), figsize=(5.5 * len(policies), 5.5), squeeze=False)
    for ax, name in zip(axes[0], policies, strict=True):
        row, env = run_episode(name, "paper", plant, 0)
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
