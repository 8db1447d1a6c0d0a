"""What the core keeps of its episodes and reports after them: the recorded trajectory, the
metrics computed from it, and the metrics kept online (``CoopCore`` inherits these)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.sim.metrics import (
    Trajectory,
    episode_metrics,
    heading_errors_of,
    online_episode_metrics,
)

if TYPE_CHECKING:
    from uav_coop_env.sim.config import EnvConfig
    from uav_coop_env.sim.episode_record import EpisodeRecord
    from uav_coop_env.sim.faults import EpisodeFaults


class EpisodeRecords:
    """The record-reading half of ``CoopCore`` (the arrays are the core's, ``(B, N, ...)``)."""

    config: EnvConfig
    record: bool
    _record: EpisodeRecord
    slots: NDArray[np.float64]
    targets: NDArray[np.float64]
    arrival_time: NDArray[np.float64]
    arrival_pose: NDArray[np.float64]
    min_separation: NDArray[np.float64]
    max_overload_change: NDArray[np.float64]
    faults: EpisodeFaults
    _collisions: list[list[tuple[float, int, int, float]]]

    def terminal_heading_errors_deg(self) -> NDArray[np.float64]:
        """``(B, N)`` terminal heading errors so far, deg (NaN: not arrived)."""
        return heading_errors_of(self.arrival_pose, self.targets)

    def trajectory(self, b: int = 0) -> Trajectory:
        """The recorded trajectory of episode ``b`` so far (needs ``record=True``)."""
        if not self.record:
            raise RuntimeError("trajectory needs a core built with record=True")
        return Trajectory(**self._record.arrays(b), slots=self.slots[b],
                          target=self.targets[b], arrival_time_s=self.arrival_time[b].copy(),
                          arrival_pose=self.arrival_pose[b].copy(),
                          collisions=tuple(self._collisions[b]),
                          lost=self.faults.lost[b].copy())

    def track(self, b: int = 0) -> NDArray[np.float64]:
        """``(T + 1, N, 2)`` recorded positions of episode ``b`` so far, m (needs
        ``record=True``; cheaper than the whole ``trajectory``)."""
        if not self.record:
            raise RuntimeError("track needs a core built with record=True")
        return self._record.track(b)

    def metrics(self, b: int = 0) -> dict[str, float]:
        """Episode metrics of episode ``b`` (docs/design.md)."""
        return episode_metrics(self.trajectory(b), self.config.collision_distance_m)

    def online_metrics(self, b: int) -> dict[str, float]:
        """The metrics of episode ``b`` that need no recorded trajectory, by the same rules as
        ``metrics.episode_metrics`` (path length and terminal miss distance need the record
        and are left out). Valid once the episode has ended."""
        separation = float(self.min_separation[b])
        collided = bool(self._collisions[b]) or separation < self.config.collision_distance_m
        counted = ~self.faults.lost[b]  # the metrics are over the UAVs not lost (faults.py)
        return online_episode_metrics(self.arrival_time[b][counted],
                                      self.terminal_heading_errors_deg()[b][counted],
                                      float(self.max_overload_change[b]), separation, collided)
