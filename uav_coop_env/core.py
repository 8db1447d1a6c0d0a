"""The batched simulation core behind every face of ``uav_coop_v0``.

State is held as arrays ``(B, N, ...)``: B episodes x N UAVs. ``step`` reads as the issue's
orchestration: actions -> commands -> disturbances -> plant -> events (arrival, collision)
-> projection on the reference paths -> observations, rewards, terminations. Nothing in it
loops over UAVs; the only loop over episodes draws stochastic disturbances (each episode owns
its generator, so it replays bit for bit whatever it is batched with).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from uav_coop_env._env_kernels import observations, step_events
from uav_coop_env.disturbances import DisturbanceConfig, DisturbanceModel, GustConfig
from uav_coop_env.env_config import EnvConfig
from uav_coop_env.guidance import l1_overload
from uav_coop_env.metrics import Trajectory, episode_metrics
from uav_coop_env.observation import ObservationLayout
from uav_coop_env.planning import CooperativePlan, plan_cooperative
from uav_coop_env.plants import CommandLimits, Disturbance, make_plant
from uav_coop_env.plants.base import substeps
from uav_coop_env.plants.point_mass import PointMassConfig
from uav_coop_env.plants.six_dof import SixDofConfig
from uav_coop_env.reference_table import ReferenceTable
from uav_coop_env.rewards import reward_terms
from uav_coop_env.scenarios import Scenario, paper_scenario, random_scenario


@dataclass
class StepResult:
    """What one core step produced, all ``(B, N)`` unless noted."""

    observations: NDArray[np.float32]  # (B, N, obs)
    rewards: NDArray[np.float64]
    terms: dict[str, NDArray[np.float64]]
    terminated: NDArray[np.bool_]  # ended this step by arrival or collision
    truncated: NDArray[np.bool_]   # ended this step by the time limit
    arrived: NDArray[np.bool_]     # arrived this step
    collided: NDArray[np.bool_]    # collided this step


class CoopCore:
    """B episodes of the cooperative arrival task.

    Args:
        config: the environment configuration.
        batch: number of episodes B stepped together.
    """

    def __init__(self, config: EnvConfig, batch: int = 1) -> None:
        self.config = config
        self.batch = batch
        self.n = config.n_uavs
        limits = CommandLimits(max_overload=1.0, nominal_speed_mps=100.0)  # Table 2
        plant_cfg = (SixDofConfig(limits=limits) if config.plant == "six_dof"
                     else PointMassConfig(limits=limits))
        self.plant = make_plant(config.plant, plant_cfg)
        self.limits = limits
        self.layout = ObservationLayout(config.n_neighbors)
        self._n_sub = substeps(config.dt, self.plant.config.internal_dt_s)
        self._obs_bounds = self.layout.bounds()
        self._obs_size = self.layout.size
        self.max_cycles = config.max_cycles
        self.plans: list[CooperativePlan] = []

    # ----- reset ---------------------------------------------------------------------------
    def _scenario(self, rng: np.random.Generator) -> Scenario:
        c = self.config
        if isinstance(c.scenario, Scenario):
            return c.scenario
        if c.scenario == "paper":
            return paper_scenario()
        return random_scenario(self.n, rng, c.wind_max_mps,
                               bearing_range_deg=c.random_bearing_range_deg)

    def reset(self, rngs: list[np.random.Generator]) -> NDArray[np.float32]:
        """Start B new episodes, one generator each; returns ``(B, N, obs)``."""
        if len(rngs) != self.batch:
            raise ValueError(f"need {self.batch} generators, got {len(rngs)}")
        c = self.config
        self.scenarios, self.plans, self._disturbances = [], [], []
        for rng in rngs:
            scenario_rng, disturbance_rng = rng.spawn(2)
            scenario = self._scenario(scenario_rng)
            planner = c.planner if scenario.terminal_radius_m is None else replace(
                c.planner, terminal_radius_m=scenario.terminal_radius_m)
            self.scenarios.append(scenario)
            self.plans.append(plan_cooperative(scenario.starts, scenario.target, planner))
            self._disturbances.append(DisturbanceModel(
                DisturbanceConfig(wind_speed_mps=scenario.wind_speed_mps,
                                  wind_direction_deg=scenario.wind_direction_deg,
                                  overload_bias_range=c.bias_range, turbulence=c.turbulence,
                                  turbulence_altitude_m=1000.0,
                                  gusts=GustConfig(rate_per_min=c.gust_rate_per_min)),
                1, self.n, disturbance_rng, dt=c.dt))
        self._stochastic_wind = c.turbulence != "none" or c.gust_rate_per_min > 0
        self.table = ReferenceTable([list(p.reference_paths) for p in self.plans])
        starts = np.stack([s.starts for s in self.scenarios])
        self.targets = np.array([s.target for s in self.scenarios], dtype=float)  # (B, 2)
        self.slots = np.array([[u.slot for u in p.uavs] for p in self.plans])  # (B, N, 3)
        self.planned_arrival_s = np.array([p.arrival_time_s for p in self.plans])
        self.bias = np.concatenate([d.overload_bias for d in self._disturbances])  # (B, N)
        self.state = self.plant.initial_state(starts)
        b, n = self.batch, self.n
        self.time_s = 0.0
        self.steps = 0
        self.active = np.ones((b, n), dtype=bool)
        self.arrival_time = np.full((b, n), np.nan)
        self.arrival_pose = np.full((b, n, 3), np.nan)
        self.collided = np.zeros((b, n), dtype=bool)
        self.last_action = np.zeros((b, n, 2))
        self.last_command = np.zeros((b, n, 2))
        self.last_command[..., 1] = self.limits.nominal_speed_mps
        self._next_disturbance(new_episode=True)
        self.pos = self.plant.positions(self.state).copy()
        self.ground_velocity = self._air_velocity() + self._disturbance.wind_mps[..., :2]
        self.proj = self.table.project(self.pos, np.zeros((b, n)))
        self._collisions: list[list[tuple[float, int, int, float]]] = [[] for _ in range(b)]
        self._record = {"time": [0.0], "pos": [self.pos.copy()],
                        "psi": [self.plant.headings(self.state).copy()],
                        "speed": [self.plant.airspeeds(self.state).copy()],
                        "cmd": [], "active": []}
        return self.observations()

    def _next_disturbance(self, new_episode: bool = False) -> None:
        """The disturbance of the coming step; a constant wind and bias are built once per
        episode (the per-episode loop only runs every step for turbulence and gusts)."""
        if self._stochastic_wind or new_episode:
            parts = [m.step() for m in self._disturbances]
            self._disturbance = Disturbance(
                np.concatenate([p.wind_mps for p in parts]),
                np.concatenate([p.wind_rate_mps2 for p in parts]),
                np.concatenate([p.overload_bias for p in parts]))

    def _air_velocity(self) -> NDArray[np.float64]:
        psi, v = self.plant.headings(self.state), self.plant.airspeeds(self.state)
        return np.stack([v * np.cos(psi), v * np.sin(psi)], axis=-1)

    # ----- commands ------------------------------------------------------------------------
    def nominal_command(self) -> NDArray[np.float64]:
        """``(B, N, 2)`` reference-path follower command: L1 guidance at V0."""
        cmd = np.empty((self.batch, self.n, 2))
        cmd[..., 0] = l1_overload(self.table, self.proj, self.pos, self.ground_velocity,
                                  self.limits.max_overload)
        cmd[..., 1] = self.limits.nominal_speed_mps
        return cmd

    def commands_from_actions(self, actions: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map actions in [-1, 1] to (n_z, speed) commands (see the env docstring)."""
        n_max, v0 = self.limits.max_overload, self.limits.nominal_speed_mps
        v_min, v_max = self.limits.speed_range_mps
        cmd = np.empty_like(actions)
        if self.config.action_mode == "absolute":
            cmd[..., 0] = actions[..., 0] * n_max
            cmd[..., 1] = v0 + actions[..., 1] * (v_max - v0)  # [-1, 1] -> [0.8, 1.2] V0
        else:
            nominal = self.nominal_command()
            cmd[..., 0] = nominal[..., 0] + actions[..., 0] * n_max
            cmd[..., 1] = nominal[..., 1] + actions[..., 1] * (v_max - v0)
        cmd[..., 0] = np.clip(cmd[..., 0], -n_max, n_max)
        cmd[..., 1] = np.clip(cmd[..., 1], v_min, v_max)
        return cmd

    # ----- step ----------------------------------------------------------------------------
    def step(self, actions: NDArray[np.float64]) -> StepResult:
        """Advance every episode one decision step; ``actions`` ``(B, N, 2)`` in [-1, 1]."""
        c, dt = self.config, self.config.dt
        actions = np.clip(actions, -1.0, 1.0)
        cmd = self.commands_from_actions(actions)
        flying = self.active.copy()
        cmd = np.where(flying[..., None], cmd, self.last_command)
        overload_change = np.where(flying, np.abs(cmd[..., 0] - self.last_command[..., 0]), 0.0)
        if self.steps == 0:
            overload_change[:] = 0.0  # the first command has no predecessor (metrics.py)
        new_state = self.plant.step_trusted(self.state, cmd, self._disturbance, self._n_sub)
        self.state = np.where(flying[..., None], new_state, self.state)
        pos0, pos1 = self.pos, self.plant.positions(self.state)
        t0 = self.time_s

        # Events inside the step: arrival = first closest approach within the capture radius.
        b, n = self.batch, self.n
        tau, dist = np.empty((b, n)), np.empty((b, n))
        tau_pair, d_pair = np.empty((b, n, n)), np.empty((b, n, n))
        step_events(pos0, pos1, self.slots, flying, tau, dist, tau_pair, d_pair)
        arrived = flying & (dist <= c.capture_radius_m) & (tau < 1.0)
        crash_pair = d_pair < c.collision_distance_m
        collided = crash_pair.any(axis=2)
        if collided.any():
            crash_tau = np.where(crash_pair, tau_pair, np.inf).min(axis=2)
            arrived &= ~collided | (tau < crash_tau)  # whichever happened first
            collided &= ~arrived
            for eb, i, j in np.argwhere(np.triu(crash_pair)):
                self._collisions[eb].append((t0 + float(tau_pair[eb, i, j]) * dt, int(i),
                                             int(j), float(d_pair[eb, i, j])))
        psi0, psi1 = self._record["psi"][-1], self.plant.headings(self.state)
        if arrived.any():
            at = pos0 + tau[..., None] * (pos1 - pos0)
            heading = psi0 + tau * (psi1 - psi0)
            pose = np.concatenate([at, heading[..., None]], axis=-1)
            self.arrival_time = np.where(arrived, t0 + tau * dt, self.arrival_time)
            self.arrival_pose = np.where(arrived[..., None], pose, self.arrival_pose)
        self.collided |= collided
        self.time_s = t0 + dt
        self.steps += 1
        done_now = arrived | collided
        truncated = flying & ~done_now & (self.steps >= self.max_cycles)

        # Geometry for observations and rewards.
        self.ground_velocity = np.where(flying[..., None], (pos1 - pos0) / dt,
                                        self.ground_velocity)
        self.pos = pos1.copy()
        s_prev = self.proj.s
        self.proj = self.table.project(self.pos, s_prev)
        self.last_action = np.where(flying[..., None], actions, self.last_action)
        self.last_command = cmd
        self.active = flying & ~done_now & ~truncated
        eta = self.expected_arrival()
        team = self._team_mean(eta, flying | np.isfinite(self.arrival_time))
        heading_err = (self._terminal_heading_error_deg() if arrived.any()
                       else np.zeros((self.batch, self.n)))
        nearest = d_pair.min(axis=2)
        terms = reward_terms(
            c.reward_weights, progress_m=np.where(flying, self.proj.s - s_prev, 0.0),
            nominal_step_m=self.limits.nominal_speed_mps * dt,
            cross_track_m=np.where(flying, self.proj.cross, 0.0),
            timing_s=np.where(flying, eta - team[:, None], 0.0),
            overload_change=overload_change, nearest_m=nearest, safety_m=c.safety_distance_m,
            arrived=arrived, arrival_offset_s=self.arrival_time - team[:, None],
            heading_error_deg=heading_err, collided=collided, missed=truncated)
        rewards = np.sum(list(terms.values()), axis=0)

        self._record["time"].append(self.time_s)
        self._record["pos"].append(self.pos.copy())
        self._record["psi"].append(psi1.copy())
        self._record["speed"].append(self.plant.airspeeds(self.state).copy())
        self._record["cmd"].append(cmd.copy())
        self._record["active"].append(flying)
        self._next_disturbance()
        # Observations take the team mean over agents still flying (or arrived); it equals the
        # step's unless someone left by collision or truncation.
        same_team = not (collided | truncated).any()
        obs = self.observations(eta, team) if same_team else self.observations()
        return StepResult(obs, rewards, terms, done_now, truncated, arrived, collided)

    # ----- derived quantities ----------------------------------------------------------------
    def expected_arrival(self) -> NDArray[np.float64]:
        """``(B, N)`` arrival time: actual where arrived, else now + distance to go / airspeed."""
        to_go = np.maximum(self.table.lengths - self.proj.s, 0.0)
        eta = self.time_s + to_go / self.plant.airspeeds(self.state)
        return np.where(np.isfinite(self.arrival_time), self.arrival_time, eta)

    @staticmethod
    def _team_mean(eta: NDArray[np.float64], known: NDArray[np.bool_]) -> NDArray[np.float64]:
        """``(B,)`` mean of ``eta`` over ``known`` agents (their own ETA where none is)."""
        count = known.sum(axis=1)
        total = np.where(known, eta, 0.0).sum(axis=1)
        return np.where(count > 0, total / np.maximum(count, 1), eta.mean(axis=1))

    def _terminal_heading_error_deg(self) -> NDArray[np.float64]:
        pose = self.arrival_pose
        bearing = np.arctan2(self.targets[:, None, 1] - pose[..., 1],
                             self.targets[:, None, 0] - pose[..., 0])
        return np.degrees(np.abs(np.mod(pose[..., 2] - bearing + np.pi, 2 * np.pi) - np.pi))

    def observations(self, eta: NDArray[np.float64] | None = None,
                     team: NDArray[np.float64] | None = None) -> NDArray[np.float32]:
        """``(B, N, obs)`` per-agent observations (see ``observation.py``); ``eta`` and the
        team mean may be passed in when the caller already has them."""
        if eta is None or team is None:
            eta = self.expected_arrival()
            team = self._team_mean(eta, self.active | np.isfinite(self.arrival_time))
        out = np.empty((self.batch, self.n, self._obs_size), dtype=np.float32)
        low, high = self._obs_bounds
        observations(out, low, high, self.limits.nominal_speed_mps,
                     np.ascontiguousarray(self.plant.headings(self.state)),
                     np.ascontiguousarray(self.plant.airspeeds(self.state)),
                     self.proj.s, self.proj.cross, self.proj.psi, self.table.lengths,
                     self.slots, self.pos, self.ground_velocity, eta, team, self.last_action,
                     min(self.steps / self.max_cycles, 1.0), self.active,
                     self.layout.n_neighbors)
        return out

    # ----- records -------------------------------------------------------------------------
    def trajectory(self, b: int = 0) -> Trajectory:
        """The recorded trajectory of episode ``b`` so far."""
        r = self._record
        t = len(r["cmd"])
        cmd = np.array(r["cmd"])[:, b] if t else np.zeros((0, self.n, 2))
        act = np.array(r["active"])[:, b] if t else np.zeros((0, self.n), dtype=bool)
        return Trajectory(time_s=np.array(r["time"]), positions_m=np.array(r["pos"])[:, b],
                          headings_rad=np.array(r["psi"])[:, b],
                          speeds_mps=np.array(r["speed"])[:, b], commands=cmd, active=act,
                          slots=self.slots[b], target=self.targets[b],
                          arrival_time_s=self.arrival_time[b].copy(),
                          arrival_pose=self.arrival_pose[b].copy(),
                          collisions=tuple(self._collisions[b]))

    def metrics(self, b: int = 0) -> dict[str, float]:
        """Episode metrics of episode ``b`` (DESIGN.md)."""
        return episode_metrics(self.trajectory(b), self.config.collision_distance_m)
