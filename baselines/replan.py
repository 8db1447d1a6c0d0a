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

from dataclasses import dataclass
from typing import Any

import numpy as np

from uav_coop_env.atmosphere import GRAVITY_MPS2
from uav_coop_env.dubins_path import shortest_path
from uav_coop_env.reference import ReferencePath
from uav_coop_env.reference_table import Projection, ReferenceTable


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
        caps = np.full(len(env.possible_agents), env.limits.speed_range_mps[1])
        caps[list(self._paths)] = env.limits.nominal_speed_mps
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
        executed = env.executed_commands[:, 0]
        limited = flying & (np.abs(executed) < np.abs(commanded) - c.detect_margin)
        self._limited_steps = np.where(limited, self._limited_steps + 1, 0)
        for i in np.flatnonzero(self._limited_steps >= c.detect_steps).tolist():
            authority = float(abs(executed[i]))
            if i not in self._paths and self._plan_unflyable(env, i, authority):
                self._paths[i] = (self._new_path(env, i, authority), 0.0)

    def _design_speed(self, env: Any) -> float:
        return (env.limits.nominal_speed_mps + float(np.hypot(*env.wind_estimate))
                + self.config.speed_margin_mps)

    def _plan_unflyable(self, env: Any, i: int, authority: float) -> bool:
        """Whether the rest of UAV i's static path has an arc tighter than the authority
        left can hold at the design speed (if not, it flies on; re-planning would only
        lengthen its way)."""
        table = env.reference_table
        start = int(env.path_progress.s[i] / table.ds)
        kappa = np.abs(table.kappa[table.rows[0], i, start:])
        need = self._design_speed(env) ** 2 * (kappa.max() if kappa.size else 0.0) / GRAVITY_MPS2
        return bool(need > self.config.load_fraction * authority)

    def _new_path(self, env: Any, i: int, authority: float) -> ReferenceTable:
        radius = self._design_speed(env) ** 2 / (
            GRAVITY_MPS2 * self.config.load_fraction * authority)
        path = shortest_path(env.poses[i], env.plan.uavs[i].slot, radius)
        return ReferenceTable([[ReferencePath((path,))]])

    def progress(self, env: Any) -> dict[int, tuple[ReferenceTable, Projection]]:
        """Each re-planned UAV's table and its projection on it now (remembered for the next
        step's projection window)."""
        out = {}
        for i, (table, s_prev) in self._paths.items():
            proj = table.project(env.poses[None, None, i, :2], np.array([[s_prev]]))
            self._paths[i] = (table, float(proj.s[0, 0]))
            out[i] = (table, proj)
        return out
