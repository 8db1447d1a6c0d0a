"""``TeamView``: what a scripted policy may read of the team it flies, in one documented,
read-only place (``ParallelEnv.team``).

The scripted baselines are privileged: they read the true state, not the observations.
This view is the whole of that privilege. Every array is a read-only view of the core's
live arrays (or a read-only array made for the call), in agent order: read it during a
decision and copy what must outlast the step. Nothing here can change the simulation.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.geometry.reference_table import Projection, ReferenceTable
from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.plan_types import CooperativePlan
from uav_coop_env.plants.base import BatchedPlant
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.sim.scenarios import Scenario


class TeamSource(Protocol):
    """What the view reads of the core (``core.CoopCore`` is one): B episodes of N UAVs."""

    config: EnvConfig
    limits: VehicleLimits
    plant: BatchedPlant
    state: NDArray[np.float64]
    time_s: NDArray[np.float64]
    pos: NDArray[np.float64]
    ground_velocity: NDArray[np.float64]
    mean_wind: NDArray[np.float64]
    plans: list[CooperativePlan]
    scenarios: list[Scenario]
    table: ReferenceTable
    proj: Projection
    last_command: NDArray[np.float64]
    arrival_time: NDArray[np.float64]


def _read_only(array: NDArray) -> NDArray:
    view = array.view()
    view.flags.writeable = False
    return view


class TeamView:
    """One episode's team as a scripted policy sees it (episode ``b`` of ``core``).

    Positions in m in the plane (x right, z up), headings in rad from +x toward +z (the
    air-relative heading psi_V), speeds in m/s, times in s since the reset.
    """

    def __init__(self, core: TeamSource, b: int = 0) -> None:
        self._core, self._b = core, b

    @property
    def time_s(self) -> float:
        """Simulated time since the reset, s."""
        return float(self._core.time_s[self._b])

    @property
    def poses(self) -> NDArray[np.float64]:
        """``(N, 3)`` plane poses (x_m, z_m, psi_rad)."""
        c = self._core
        return _read_only(np.column_stack([c.pos[self._b], c.plant.headings(c.state)[self._b]]))

    @property
    def airspeeds_mps(self) -> NDArray[np.float64]:
        """``(N,)`` airspeeds, m/s."""
        return _read_only(self._core.plant.airspeeds(self._core.state)[self._b])

    @property
    def ground_velocities_mps(self) -> NDArray[np.float64]:
        """``(N, 2)`` ground velocity over the last step, m/s."""
        return _read_only(self._core.ground_velocity[self._b])

    @property
    def wind_estimate_mps(self) -> NDArray[np.float64]:
        """``(2,)`` the scenario's mean wind (w_x, w_z), m/s: what a wind estimator on board
        would converge to (turbulence and gusts excluded)."""
        return _read_only(self._core.mean_wind[self._b])

    @property
    def plan(self) -> CooperativePlan:
        """The static cooperative plan of the episode (slots, reference paths, arrival)."""
        return self._core.plans[self._b]

    @property
    def target_m(self) -> NDArray[np.float64]:
        """``(2,)`` the target (ring centre), m."""
        return _read_only(np.asarray(self._core.scenarios[self._b].target, dtype=np.float64))

    @property
    def reference_table(self) -> ReferenceTable:
        """Every agent's reference path sampled on one arc-length grid (row ``b`` of the
        core's table is this episode's; read it, never write it)."""
        return self._core.table

    @property
    def path_progress(self) -> Projection:
        """Each agent's projection on its path: along-track ``s`` (m), cross-track (m),
        the path's tangent ``psi`` (rad); ``(N,)`` each."""
        p, b = self._core.proj, self._b
        return Projection(s=_read_only(p.s[b]), cross=_read_only(p.cross[b]),
                          psi=_read_only(p.psi[b]))

    @property
    def executed_commands(self) -> NDArray[np.float64]:
        """``(N, 2)`` the (n_z, V m/s) commands the plants executed at the last step: what
        was commanded, after any actuator limit (an authority-loss fault); before the first
        step the trim command. An autopilot knows these (its actuators' saturation)."""
        return _read_only(self._core.last_command[self._b])

    @property
    def arrival_times_s(self) -> NDArray[np.float64]:
        """``(N,)`` interpolated arrival times so far, s (NaN: not arrived)."""
        return _read_only(self._core.arrival_time[self._b])

    @property
    def limits(self) -> VehicleLimits:
        """The vehicle's limits (n_max, V0, speed range, altitude)."""
        return self._core.limits

    @property
    def dt_s(self) -> float:
        """The decision step, s."""
        return float(self._core.config.dt)

    @property
    def capture_radius_m(self) -> float:
        """The arrival radius around a slot, m."""
        return float(self._core.config.capture_radius_m)

    @property
    def planner(self) -> PlannerConfig:
        """The planner configuration the plan was made with (for a re-plan)."""
        planner = self._core.config.planner
        assert planner is not None  # EnvConfig always fills it
        return planner
