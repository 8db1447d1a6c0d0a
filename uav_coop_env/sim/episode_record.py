"""The record of a block of lock-step episodes, step by step: what ``metrics.Trajectory``
is built from (``CoopCore.trajectory``) and the renderer draws (``CoopCore.track``)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


class EpisodeRecord:
    """Per decision step: time (s), positions ``(B, N, 2)``, headings and airspeeds
    ``(B, N)``, executed commands ``(B, N, 2)`` and who flew ``(B, N)``.

    Args:
        pos, psi, speed: the state at reset (time 0).
    """

    def __init__(self, pos: NDArray[np.float64], psi: NDArray[np.float64],
                 speed: NDArray[np.float64]) -> None:
        self.n = pos.shape[1]
        self.time: list[float] = [0.0]
        self.pos = [pos.copy()]
        self.psi = [psi.copy()]
        self.speed = [speed.copy()]
        self.cmd: list[NDArray[np.float64]] = []
        self.active: list[NDArray[np.bool_]] = []

    def append(self, time_s: float, pos: NDArray[np.float64], psi: NDArray[np.float64],
               speed: NDArray[np.float64], cmd: NDArray[np.float64],
               active: NDArray[np.bool_]) -> None:
        """Add one step: the state after it, and the commands and flags during it."""
        self.time.append(float(time_s))
        self.pos.append(pos.copy())
        self.psi.append(psi.copy())
        self.speed.append(speed.copy())
        self.cmd.append(cmd.copy())
        self.active.append(active)

    def track(self, b: int) -> NDArray[np.float64]:
        """``(T + 1, N, 2)`` positions of episode ``b``, m."""
        return np.array(self.pos)[:, b]

    def arrays(self, b: int) -> dict[str, NDArray]:
        """Episode ``b``'s record as arrays: ``time_s`` (T + 1,), ``positions_m``
        (T + 1, N, 2), ``headings_rad`` and ``speeds_mps`` (T + 1, N), ``commands``
        (T, N, 2) and ``active`` (T, N)."""
        steps = len(self.cmd)
        return {
            "time_s": np.array(self.time), "positions_m": self.track(b),
            "headings_rad": np.array(self.psi)[:, b], "speeds_mps": np.array(self.speed)[:, b],
            "commands": np.array(self.cmd)[:, b] if steps else np.zeros((0, self.n, 2)),
            "active": (np.array(self.active)[:, b] if steps
                       else np.zeros((0, self.n), dtype=bool)),
        }
