"""Frames of a running episode drawn with matplotlib (Agg unless a GUI backend is chosen).

Target, terminal ring and slots, reference paths, flown tracks, UAV glyphs pointing along
their heading, the wind arrow and the clock. matplotlib is imported on the first frame only.
"""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.envs.drawing import KM, draw_reference_path, draw_ring


class Renderer:
    """Draws frames of episode 0 of a ``CoopCore``; ``close()`` is idempotent."""

    def __init__(self, mode: str, size_px: int = 640) -> None:
        self.mode = mode
        self.size_px = size_px
        self._fig = None

    def _setup(self):
        import matplotlib

        dpi = 100
        size = (self.size_px / dpi, self.size_px / dpi)
        gui = self.mode == "human" and bool(os.environ.get("DISPLAY") or
                                            os.environ.get("MPLBACKEND"))
        if gui:
            import matplotlib.pyplot as plt

            self._plt = plt
            self._fig = plt.figure(figsize=size, dpi=dpi)
            if matplotlib.get_backend().lower() != "agg":
                plt.ion()
                self._fig.show()
        else:
            # A figure pyplot does not know: it goes with the env when the env is garbage
            # (pickled copies and envs dropped without close() leave nothing open), and the
            # process's matplotlib backend is left as it was.
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self._plt = None
            self._fig = Figure(figsize=size, dpi=dpi)
            FigureCanvasAgg(self._fig)

    def frame(self, core) -> NDArray[np.uint8] | None:
        """Draw the current state; returns ``(H, W, 3)`` uint8 for "rgb_array"."""
        if self._fig is None:
            self._setup()
        fig = self._fig
        assert fig is not None
        fig.clf()
        ax = fig.add_axes((0.11, 0.08, 0.86, 0.86))
        km = KM
        plan = core.plans[0]
        draw_ring(ax, tuple(core.targets[0]), plan.ring_radius_m)
        import matplotlib

        colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
        track = core.track(0)  # (T, N, 2)
        psi = core.plant.headings(core.state)[0]
        span = max(np.ptp(track[..., 0]), np.ptp(track[..., 1]), 4 * plan.ring_radius_m) * km
        for i, uav in enumerate(plan.uavs):
            col = colors[i % len(colors)]
            draw_reference_path(ax, uav.path, col)
            ax.plot(track[:, i, 0] * km, track[:, i, 1] * km, color=col, lw=1.6)
            ax.plot(uav.slot[0] * km, uav.slot[1] * km, "s", color=col, ms=5)
            px, pz = core.pos[0, i] * km
            glyph = 0.03 * span
            c, s = np.cos(psi[i]), np.sin(psi[i])
            tri = np.array([[1.0, 0.0], [-0.6, 0.5], [-0.6, -0.5]]) * glyph
            pts = np.column_stack([px + tri[:, 0] * c - tri[:, 1] * s,
                                   pz + tri[:, 0] * s + tri[:, 1] * c])
            ax.fill(pts[:, 0], pts[:, 1], color=col, alpha=1.0 if core.active[0, i] else 0.35)
        scen = core.scenarios[0]
        w = np.deg2rad(scen.wind_direction_deg)
        lim_x, lim_z = ax.get_xlim(), ax.get_ylim()
        ox, oz = lim_x[0] + 0.08 * np.ptp(lim_x), lim_z[1] - 0.1 * np.ptp(lim_z)
        ax.annotate("", xy=(ox + 0.06 * span * np.cos(w), oz + 0.06 * span * np.sin(w)),
                    xytext=(ox, oz), arrowprops={"arrowstyle": "->", "lw": 1.5})
        ax.text(ox, oz - 0.05 * np.ptp(lim_z), f"wind {scen.wind_speed_mps:.1f} m/s", fontsize=8)
        ax.set_title(f"uav_coop_v0  t = {core.time_s[0]:6.1f} s  "
                     f"(planned arrival {core.planned_arrival_s[0]:.0f} s)", fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (km)")
        ax.set_ylabel("z (km)")
        ax.grid(alpha=0.3)
        fig.canvas.draw()
        if self.mode == "human":
            if self._plt is not None and self._plt.get_backend().lower() != "agg":
                self._plt.pause(0.001)
            return None
        rgba = np.asarray(fig.canvas.buffer_rgba())
        return rgba[..., :3].copy()

    def close(self) -> None:
        if self._fig is not None and self._plt is not None:
            self._plt.close(self._fig)
        self._fig = None
