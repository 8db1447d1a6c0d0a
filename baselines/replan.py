"""Re-planning a UAV whose turn authority dropped mid-flight (the ``faults`` task).

When a UAV's overload authority falls (``faults.AUTHORITY_LOSS``: commands beyond 0.6 n_max
are limited before the plant), the arcs of its static plan, sized for the full n_max, are no
longer flyable: it slides outward on every turn and misses its slot by hundreds of metres.
The autopilot sees it happen: the command its actuators executed
(``ParallelEnv.executed_commands``) stays below the one it was given. Once that has held for
``detect_steps`` steps, the UAV gets a new reference path: the shortest Dubins path from its
pose to its own slot with arcs it can fly on the authority it has left,

    R = (V0 + |w| + speed margin)^2 / (g * load_fraction * n_available),

and the follower and the arrival-time consensus use that path for it from then on, with its
airspeed held at most V0 so the arcs stay flyable (the team re-times around its longer
path; the slots stay where they are). A UAV struck close to its slot may need a loop to get
there at that radius: the others then wait for it as far as their slowest speed allows.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from uav_coop_env.common.atmosphere import GRAVITY_MPS2
from uav_coop_env.geometry.dubins_path import shortest_path
from uav_coop_env.geometry.reference_path import ReferencePath
from uav_coop_env.geometry.reference_table import Projection, ReferenceTable
from uav_coop_env.planning.plan import plan_to_assigned_slots

#: The end of a team re-plan's path where it may come near its slot, m; before it, a pass
#: within three capture radii of the slot would count as the arrival.
_FINAL_APPROACH_M = 500.0


@dataclass(frozen=True)
class ReplanConfig:
    """When and how a UAV with reduced authority is re-planned."""

    enabled: bool = True
    """False: never re-plan (the static plan to the end)."""
    detect_steps: int = 2
    """Consecutive decision steps with the executed |n_z| below the commanded one."""
    detect_margin: float = 0.02
    """By more than this (the command path itself is exact to ~1e-7)."""
    load_fraction: float = 0.85
    """The new arcs need at most this share of the authority left (room to correct)."""
    speed_margin_mps: float = 5.0
    """Above V0 + |wind| in the radius (gusts, turbulence)."""
    team: bool = True
    """When the re-planned UAV, flying its new path at V0, would arrive after the latest
    another can make at the slowest airspeed (struck close to its slot, it needs a loop),
    re-plan the whole team instead: equal-length paths from where each UAV is to its own
    slot, every arc at the struck UAV's radius (``planning.plan_to_assigned_slots``), so
    that they still arrive together. False (or where that plan fails): the struck UAV alone,
    the others waiting as far as their slowest speed allows."""
    team_length_tolerance_m: float = 50.0
    """A team re-plan is used only if its path lengths agree to within this, m (the arrival
    consensus absorbs the rest: 50 m is 0.5 s at V0)."""


class AuthorityReplanner:
    """Detects authority loss per UAV and holds the re-planned paths (one episode)."""

    def __init__(self, config: ReplanConfig | None = None) -> None:
        self.config = ReplanConfig() if config is None else config
        self._limited_steps = np.zeros(0, dtype=np.int64)
        self._paths: dict[int, tuple[ReferenceTable, float]] = {}

    def reset(self, n_agents: int) -> None:
        self._limited_steps = np.zeros(n_agents, dtype=np.int64)
        self._paths = {}

    def speed_caps(self, env: Any) -> np.ndarray:
        """``(N,)`` the highest airspeed each UAV may fly, m/s: V0 on a re-planned path (its
        arcs were sized for it), the vehicle's limit otherwise."""
        caps = np.full(len(env.possible_agents), env.team.limits.speed_range_mps[1])
        caps[list(self._paths)] = env.team.limits.nominal_speed_mps
        return caps

    @property
    def replanned(self) -> tuple[int, ...]:
        """Indices of the UAVs flying a re-planned path."""
        return tuple(self._paths)

    def observe(self, env: Any, commanded: np.ndarray | None) -> None:
        """Compare last step's ``(N,)`` commanded overloads with what the plants executed,
        and re-plan each UAV found limited for ``detect_steps`` steps."""
        if commanded is None or not self.config.enabled:
            return
        c = self.config
        flying = np.array([a in env.agents for a in env.possible_agents])
        executed = env.team.executed_commands[:, 0]
        if not _count_limited_steps(self._limited_steps, flying, executed,
                                    np.ascontiguousarray(commanded, dtype=np.float64),
                                    float(c.detect_margin), int(c.detect_steps)):
            return
        for i in np.flatnonzero(self._limited_steps >= c.detect_steps).tolist():
            authority = float(abs(executed[i]))
            if i not in self._paths and self._plan_unflyable(env, i, authority):
                table, radius = self._new_path(env, i, authority)
                team = (self._team_paths(env, radius, flying)
                        if c.team and self._others_cannot_wait(env, i, table, flying) else None)
                if team is None:
                    self._paths[i] = (table, 0.0)
                else:
                    self._paths = {j: (t, 0.0) for j, t in team.items()}

    def _design_speed(self, env: Any) -> float:
        return (env.team.limits.nominal_speed_mps + float(np.hypot(*env.team.wind_estimate_mps))
                + self.config.speed_margin_mps)

    def _plan_unflyable(self, env: Any, i: int, authority: float) -> bool:
        """Whether the rest of UAV i's static path has an arc tighter than the authority
        left can hold at the design speed (if not, it flies on; re-planning would only
        lengthen its way)."""
        table = env.team.reference_table
        start = int(env.team.path_progress.s[i] / table.ds)
        kappa = np.abs(table.kappa[table.rows[0], i, start:])
        need = self._design_speed(env) ** 2 * (kappa.max() if kappa.size else 0.0) / GRAVITY_MPS2
        return bool(need > self.config.load_fraction * authority)

    def _new_path(self, env: Any, i: int, authority: float) -> tuple[ReferenceTable, float]:
        """UAV i's own new path (one row, one UAV) and its arcs' radius, m."""
        radius = self._design_speed(env) ** 2 / (
            GRAVITY_MPS2 * self.config.load_fraction * authority)
        path = shortest_path(env.team.poses[i], env.team.plan.uavs[i].slot, radius)
        return ReferenceTable([[ReferencePath((path,))]]), radius

    def _remaining(self, env: Any, j: int) -> float:
        """Path left to UAV j, m (on its re-planned path if it has one)."""
        if j in self._paths:
            table, s_prev = self._paths[j]
            return max(float(table.lengths[0, 0]) - s_prev, 0.0)
        return max(float(env.team.reference_table.lengths[0, j] - env.team.path_progress.s[j]), 0.0)

    def _others_cannot_wait(self, env: Any, i: int, table: ReferenceTable,
                            flying: np.ndarray) -> bool:
        """Whether UAV i at V0 on its new path arrives after another flying UAV can at the
        slowest airspeed (both in still air: the wind moves both alike)."""
        others = [j for j in np.flatnonzero(flying).tolist() if j != i]
        if not others:
            return False
        v_min = env.team.limits.speed_range_mps[0]
        latest = min(self._remaining(env, j) / v_min for j in others)
        return float(table.lengths[0, 0]) / env.team.limits.nominal_speed_mps > latest

    def _team_paths(self, env: Any, radius: float,
                    flying: np.ndarray) -> dict[int, ReferenceTable] | None:
        """Equal-length paths for every flying UAV from where it is to its slot, every arc at
        ``radius`` or wider; None if no such plan is found."""
        index = np.flatnonzero(flying)
        base = env.team.planner
        config = dataclasses.replace(
            base, min_turn_radius_m=radius,
            max_turn_radius_m=max(base.max_turn_radius_m, radius + base.max_turn_radius_m
                                  - base.min_turn_radius_m),
            deconflict=False)
        try:
            plan = plan_to_assigned_slots(env.team.poses[index], env.team.plan, index, config,
                                          float(np.hypot(*env.team.wind_estimate_mps)))
        except ValueError:
            return None
        if plan.length_spread_m > self.config.team_length_tolerance_m:
            return None
        capture = env.team.capture_radius_m
        for u in plan.uavs:  # a path that passes its own slot on the way would end there
            s = np.arange(0.0, max(u.path.length - _FINAL_APPROACH_M, 0.0), 50.0)
            x, z, _, _ = u.path.sample(s)
            if s.size and np.hypot(x - u.slot[0], z - u.slot[1]).min() < 3.0 * capture:
                return None
        return {int(j): ReferenceTable([[u.path]]) for j, u in zip(index, plan.uavs,
                                                                   strict=True)}

    def progress(self, env: Any) -> dict[int, tuple[ReferenceTable, Projection]]:
        """Each re-planned UAV's table and its projection on it now (remembered for the next
        step's projection window)."""
        out = {}
        for i, (table, s_prev) in self._paths.items():
            proj = table.project(env.team.poses[None, None, i, :2], np.array([[s_prev]]))
            self._paths[i] = (table, float(proj.s[0, 0]))
            out[i] = (table, proj)
        return out


# Compiled: this runs every decision step of Guidance and Dubins-CPSO, where numpy's per-call
# overhead on a handful of numbers would be a sizeable share of the decision.
@njit(cache=True)
def _count_limited_steps(steps, flying, executed, commanded, margin, detect_steps):
    """Count, per UAV, the consecutive steps in which a flying UAV's executed |n_z| was below
    its commanded |n_z| by more than ``margin``, in ``steps`` ``(N,)`` int64 (in place; reset
    to 0 by a step that was not limited). Returns whether any count reached
    ``detect_steps``."""
    due = False
    for i in range(steps.size):
        limited = flying[i] and abs(executed[i]) < abs(commanded[i]) - margin
        steps[i] = steps[i] + 1 if limited else 0
        due |= steps[i] >= detect_steps
    return due
