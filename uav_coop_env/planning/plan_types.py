"""What the static planner hands everyone else: one UAV's plan (``UAVPlan``) and the
team's (``CooperativePlan``). Data only, below every algorithm that reads or makes a plan."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.geometry.reference_path import ReferencePath


@dataclass(frozen=True)
class UAVPlan:
    """One UAV's part of the plan.

    Attributes:
        start: start pose ``(x_m, z_m, psi_rad)``.
        slot: terminal slot pose (on the ring, heading at the target centre).
        slot_index: index of that slot on the ring (slot 0 at ``ring_rotation_rad``).
        turn_radius_m: turning radius of every arc of the path (Eq. (3)) after the departure
            leg, if any, m.
        intermediate: pose at the virtual intermediate point, or None without one.
        path: the reference path: one Dubins path, or two joined at the intermediate point;
            with a deconflicted plan's departure leg (a constant turn at R_min, or a line)
            in front (``deconflict``).
    """

    start: tuple[float, float, float]
    slot: tuple[float, float, float]
    slot_index: int
    turn_radius_m: float
    intermediate: tuple[float, float, float] | None
    path: ReferencePath

    @property
    def length_m(self) -> float:
        """Reference path length, m."""
        return self.path.length


@dataclass(frozen=True)
class CooperativePlan:
    """Static plan for the whole team.

    Attributes:
        uavs: per-UAV plans, in the order of the ``starts`` given to the planner.
        target: target (ring centre) ``(x_m, z_m)``.
        ring_radius_m: radius of the terminal ring, m.
        ring_rotation_rad: bearing of ring slot 0 from the target, rad.
        nominal_speed_mps: speed the arrival time is planned at, m/s.
        stage_spreads_m: length spread (max - min, m) after each planning stage, in order:
            "slots" (at R_min), "radius" (Eq. (3)), "intermediate_grid" (Eq. (4), 1 deg) and
            "intermediate_refined" (when refinement is on).
    """

    uavs: tuple[UAVPlan, ...]
    target: tuple[float, float]
    ring_radius_m: float
    ring_rotation_rad: float
    nominal_speed_mps: float
    stage_spreads_m: Mapping[str, float] = field(default_factory=dict)

    @property
    def lengths_m(self) -> NDArray[np.float64]:
        """``(N,)`` reference path lengths, m."""
        return np.array([u.length_m for u in self.uavs])

    @property
    def length_spread_m(self) -> float:
        """Longest minus shortest reference path, m."""
        return float(np.ptp(self.lengths_m))

    @property
    def length_variance_m2(self) -> float:
        """Variance of the reference path lengths, m^2 (the objective of Eq. (4))."""
        return float(np.var(self.lengths_m))

    @property
    def arrival_time_s(self) -> float:
        """Planned common arrival time, s: the longest path at the nominal speed (the others
        can make it by flying slightly slower; none would need to fly faster than V0)."""
        return float(self.lengths_m.max() / self.nominal_speed_mps)

    @property
    def reference_paths(self) -> tuple[ReferencePath, ...]:
        """Each UAV's reference path, in UAV order."""
        return tuple(u.path for u in self.uavs)
