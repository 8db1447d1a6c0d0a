"""Planned separation: how close two UAVs of a plan come when each flies its reference path
at the plan's common pace (every path flown in the planned arrival time T, so UAV i is at
arc length L_i t / T at time t; with the lengths equalised that is V0 for every UAV).

The static planner uses it to deconflict (``PlannerConfig.deconflict``); the flown
separation differs from it by how far each follower strays from its path and its schedule.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from uav_coop_env.planning.plan import CooperativePlan

#: Time step of the check, s: at 100 m/s two UAVs close at most 100 m between samples on
#: crossing tracks, well under the 500 m the check is for.
PLANNED_SEPARATION_DT_S = 0.5


class PlannedSeparation(NamedTuple):
    """The closest planned approach of any two UAVs of a plan."""

    distance_m: float   #: their distance then, m (inf for a single UAV)
    time_s: float       #: when, s from the start
    pair: tuple[int, int]  #: which two (-1, -1 for a single UAV)


def planned_separation(plan: CooperativePlan, dt_s: float = PLANNED_SEPARATION_DT_S,
                       after_s: float = 0.0) -> PlannedSeparation:
    """The closest approach of two UAVs of ``plan`` (a ``CooperativePlan``) flown at the
    plan's common pace, sampled every ``dt_s`` seconds from ``after_s`` up to the planned
    arrival (``after_s`` > 0 leaves out the first seconds, where starts a few hundred metres
    apart with arbitrary headings decide the separation whatever the plan)."""
    paths = list(plan.reference_paths)
    n = len(paths)
    if n < 2:
        return PlannedSeparation(float("inf"), 0.0, (-1, -1))
    arrival = plan.arrival_time_s
    t = np.arange(min(after_s, arrival), arrival + dt_s, dt_s)
    pos = np.empty((n, t.size, 2))
    for i, path in enumerate(paths):
        x, z, _, _ = path.sample(np.minimum(t * path.length / arrival, path.length))
        pos[i, :, 0], pos[i, :, 1] = x, z
    d = np.linalg.norm(pos[:, None] - pos[None, :], axis=-1)  # (N, N, T)
    d[np.arange(n), np.arange(n)] = np.inf
    i, j, k = (int(v) for v in np.unravel_index(int(np.argmin(d)), d.shape))
    return PlannedSeparation(float(d[i, j, k]), float(t[k]), (min(i, j), max(i, j)))
