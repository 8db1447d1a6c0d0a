"""The batched simulation core behind every face of ``uav_coop_v0``.

State is held as arrays ``(B, N, ...)``: B episodes x N UAVs. ``step`` reads as the
orchestration: actions -> commands -> disturbances -> plant -> events (arrival, collision)
-> projection on the reference paths -> observations, rewards, terminations. No step
loops over UAVs or episodes (the stochastic disturbances are stepped as one batch,
``disturbances/batch.py``, each episode still drawing from its own generator, so it replays
bit for bit whatever it is batched with).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.limits import TRIM_OVERLOAD
from uav_coop_env.disturbances import (
    Disturbance,
    DisturbanceConfig,
    DisturbanceModel,
    GustConfig,
)
from uav_coop_env.disturbances.batch import EpisodeDisturbances
from uav_coop_env.geometry.path_following import (
    FollowerGains,
    l1_overload,
    rate_limit,
    vector_field_overload,
)
from uav_coop_env.geometry.reference_table import Projection, ReferenceTable
from uav_coop_env.planning.plan_types import CooperativePlan
from uav_coop_env.plants import make_plant
from uav_coop_env.plants.base import substeps
from uav_coop_env.sim._bookkeeping_kernel import bookkeeping, expected_arrivals
from uav_coop_env.sim._step_kernels import held_commands, settle_states, step_commands
from uav_coop_env.sim.comms import TeamComms
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.sim.episode_record import EpisodeRecord
from uav_coop_env.sim.faults import EpisodeFaults, draw_fault
from uav_coop_env.sim.observation_layout import ObservationLayout
from uav_coop_env.sim.observations import build_observations, check_finite_state, team_mean
from uav_coop_env.sim.plan_pool import PlanPool, draw_scenario, plan_for
from uav_coop_env.sim.records import EpisodeRecords
from uav_coop_env.sim.rewards import TERMS
from uav_coop_env.sim.step_types import NewEpisode, StepResult, StepWork

#: The residual mode's nominal followers (``EnvConfig.residual_nominal``): the scripted
#: baselines' gains (``FollowerGains``), blind to the wind or given the mean wind.
NOMINAL_FOLLOWERS = {"vector_field": FollowerGains(terminal_wind_compensation=False),
                     "vector_field_wind": FollowerGains()}
#: "No nominal command": the absolute action mode (``step_commands`` reads an empty one so).
_NO_NOMINAL = np.zeros((0, 2))


class CoopCore(EpisodeRecords):
    """B episodes of the cooperative arrival task.

    Episodes keep their own clocks, so any subset can be restarted (``reset_episodes``)
    while the others fly on: the VecEnv face restarts each team as soon as it ends.

    Args:
        config: the environment configuration.
        batch: number of episodes B stepped together.
        record: keep the full trajectory of every episode (``trajectory``, ``metrics``);
            off for training, where ``online_metrics`` gives the metrics that need no record.
        pool: draw each episode's geometry from this ``PlanPool`` instead of planning it.
    """

    def __init__(self, config: EnvConfig, batch: int = 1, record: bool = True,
                 pool: PlanPool | None = None) -> None:
        self.config = config
        self.batch = batch
        self.n = config.n_uavs
        self.record = record
        self.pool = pool
        limits = config.vehicle  # Table 2's n_max and V0 by default
        self.plant = make_plant(config.plant, limits=limits)
        self.limits = limits
        self.layout = ObservationLayout(config.n_neighbors)
        self._n_sub = substeps(config.dt, self.plant.config.internal_dt_s)
        # Plain ints and floats read at every step (attribute chains and IntEnum conversions
        # cost a microsecond or two a step at N = 4).
        pl = self.plant.layout
        self.state_columns = (int(pl.X), int(pl.Z), int(pl.PSI_V), int(pl.V))
        v_min, v_max = limits.speed_range_mps
        self._command_limits = (*config.residual_scale, limits.max_overload,
                                limits.nominal_speed_mps, v_min, v_max)
        self.obs_bounds = self.layout.bounds()
        self.obs_size = self.layout.size
        self.max_cycles = config.max_cycles
        self.plans: list[CooperativePlan] = []
        #: Per observation component: how often a finite value was clipped to its bound
        #: since the last ``reset`` (``ObservationLayout.component_names`` names them).
        self.clip_counts = np.zeros(self.obs_size, dtype=np.int64)
        #: ``(B, N)`` components clipped in the latest observation of each agent.
        self.obs_clipped = np.zeros((batch, self.n), dtype=np.int32)
        self._stochastic_wind = config.turbulence != "none" or config.gust_rate_per_min > 0
        # What the bookkeeping kernel reads: dt, capture radius, collision and safety
        # distances, then (set each step) max cycles and the path table's sample spacing.
        self._settings = np.array([config.dt, config.capture_radius_m,
                                   config.collision_distance_m, config.safety_distance_m,
                                   0.0, 0.0])
        rw = config.reward_weights  # in the order the bookkeeping kernel reads them
        self._weights = np.array([rw.progress, rw.cross_track, rw.timing, rw.smoothness,
                                  rw.separation, rw.arrival_bonus, rw.arrival_spread,
                                  rw.heading_error, rw.collision, rw.miss], dtype=np.float64)
        self.comms: TeamComms | None = None  # delayed, lossy teammate messages (comms.py)

    # ----- reset ---------------------------------------------------------------------------
    def _new_episode(self, rng: np.random.Generator) -> NewEpisode:
        """Scenario, plan, pool row (-1: none), disturbance model, fault and event generator
        of a new episode."""
        c = self.config
        # Three streams: adding one never shifts another (children 0 and 1 of spawn(3) are
        # those of spawn(2)), so a seed's scenario and air mass stay what they were.
        scenario_rng, disturbance_rng, event_rng = rng.spawn(3)
        if self.pool is None:
            scenario = draw_scenario(c, scenario_rng)
            plan, row = plan_for(c, scenario), -1
        else:
            row, scenario, plan = self.pool.draw(scenario_rng)
        model = DisturbanceModel(
            DisturbanceConfig(wind_speed_mps=scenario.wind_speed_mps,
                              wind_direction_deg=scenario.wind_direction_deg,
                              overload_bias_range=c.bias_range, turbulence=c.turbulence,
                              turbulence_altitude_m=self.limits.altitude_m,
                              turbulence_airspeed_mps=self.limits.nominal_speed_mps,
                              gusts=GustConfig(rate_per_min=c.gust_rate_per_min)),
            1, self.n, disturbance_rng, dt=c.dt)
        fault = draw_fault(c.fault, c.fault_time_range_s, self.n, event_rng)
        return NewEpisode(scenario, plan, row, model, fault, event_rng)

    def reset(self, rngs: list[np.random.Generator]) -> NDArray[np.float32]:
        """Start B new episodes, one generator each; returns ``(B, N, obs)``."""
        if len(rngs) != self.batch:
            raise ValueError(f"need {self.batch} generators, got {len(rngs)}")
        episodes = [self._new_episode(rng) for rng in rngs]
        self.scenarios = [e.scenario for e in episodes]
        self.plans = [e.plan for e in episodes]
        # Every episode's stochastic wind in one batch (each still draws from its own
        # generator, the numbers those of its own model: disturbances/batch.py).
        self._winds = EpisodeDisturbances(episodes[0].disturbance, self.batch, self.n)
        for k, e in enumerate(episodes):
            self._winds.install(k, e.disturbance)
        self._event_rngs = [e.events for e in episodes]
        self.faults = EpisodeFaults(self.batch, self.n, self.config.fault_authority,
                                    self.config.fault_bias)
        c = self.config
        self.comms = (TeamComms(self.batch, self.n, c.comms_delay_steps, c.comms_drop_prob)
                      if c.comms_delay_steps > 0 or c.comms_drop_prob > 0 else None)
        for k, e in enumerate(episodes):
            self.faults.install(k, e.fault)
        if self.pool is None:
            self.table = ReferenceTable([list(p.reference_paths) for p in self.plans])
        else:
            self.table = self.pool.table_view()
            self.table.select(np.array([e.pool_row for e in episodes]))
        b, n = self.batch, self.n
        self.targets = np.empty((b, 2))
        #: ``(B, 2)`` each episode's mean wind (``Scenario.mean_wind_mps``), m/s.
        self.mean_wind = np.zeros((b, 2))
        self.slots = np.empty((b, n, 3))
        #: ``(B, N, 2)`` (cos, sin) of each slot's heading ``slots[..., 2]`` (observations).
        self.slot_unit = np.empty((b, n, 2))
        self.planned_arrival_s = np.empty(b)
        self.bias = np.empty((b, n))
        self.state = self.plant.initial_state(np.stack([s.starts for s in self.scenarios]))
        self.time_s = np.zeros(b)
        self.steps = np.zeros(b, dtype=np.int64)
        self.active = np.ones((b, n), dtype=bool)
        self.arrival_time = np.full((b, n), np.nan)
        self.arrival_pose = np.full((b, n, 3), np.nan)
        self.collided = np.zeros((b, n), dtype=bool)
        self.miss_counted = np.zeros((b, n), dtype=bool)
        self._last_nominal = np.full((b, n), TRIM_OVERLOAD)
        self.last_action = np.zeros((b, n, 2))
        self.last_command = np.zeros((b, n, 2))
        self.max_overload_change = np.zeros(b)
        self.min_separation = np.full(b, np.inf)
        self._nobody = np.zeros((b, n), dtype=bool)  # "lost this step" without faults; read-only
        self._nobody.flags.writeable = False
        self._disturbance = Disturbance.calm(b, n)
        self.pos = np.zeros((b, n, 2))
        self.ground_velocity = np.zeros((b, n, 2))
        self.proj = Projection(np.zeros((b, n)), np.zeros((b, n)), np.zeros((b, n)))
        # The arc lengths a step before ``proj.s``: the projection extrapolates the two to
        # where each UAV's foot will be and asks for those samples early (a hint only: after
        # a reset it is stale, and nothing but the speed depends on it).
        self._s_earlier = self.proj.s
        self._collisions: list[list[tuple[float, int, int, float]]] = [[] for _ in range(b)]
        self.clip_counts[:] = 0
        self.obs_clipped[:] = 0
        self._install(np.arange(b))
        self._record = EpisodeRecord(self.pos, self.plant.headings(self.state),
                                     self.plant.airspeeds(self.state))
        return self.observations()

    def reset_episodes(self, episodes: NDArray[np.intp], rngs: list[np.random.Generator]) -> None:
        """Restart episodes ``episodes`` (indices into B), one generator each; the others are
        untouched. Needs ``record=False`` (a record is one block of lock-step episodes)."""
        if self.record:
            raise RuntimeError("reset_episodes needs a core built with record=False")
        episodes = np.asarray(episodes, dtype=np.intp)
        if len(rngs) != len(episodes):
            raise ValueError(f"need {len(episodes)} generators, got {len(rngs)}")
        rows = self.table.rows.copy()
        for e, rng in zip(episodes.tolist(), rngs, strict=True):
            new = self._new_episode(rng)
            plan, row = new.plan, new.pool_row
            self.scenarios[e], self.plans[e] = new.scenario, plan
            self._winds.install(e, new.disturbance)
            self._event_rngs[e] = new.events
            self.faults.install(e, new.fault)
            if self.pool is None:
                self.table.set_row(e, list(plan.reference_paths))
            else:
                rows[e] = row
            self._collisions[e] = []
        if self.pool is not None:
            self.table.select(rows)
        self.state[episodes] = self.plant.initial_state(
            np.stack([self.scenarios[e].starts for e in episodes.tolist()]))
        self._install(episodes)

    def _install(self, idx: NDArray[np.intp]) -> None:
        """Write the per-episode arrays of freshly drawn episodes ``idx`` (state excluded)."""
        for e in idx.tolist():
            self.targets[e] = self.scenarios[e].target
            self.mean_wind[e] = self.scenarios[e].mean_wind_mps
            self.slots[e] = [u.slot for u in self.plans[e].uavs]
            # math's cos/sin, the kernels' libm (numpy's SIMD ones may differ in a last bit)
            self.slot_unit[e] = [(math.cos(u.slot[2]), math.sin(u.slot[2]))
                                 for u in self.plans[e].uavs]
            self.planned_arrival_s[e] = self.plans[e].arrival_time_s
        part = self._winds.step(idx)  # the first step's disturbance
        self._disturbance.wind_mps[idx] = part.wind_mps
        self._disturbance.wind_rate_mps2[idx] = part.wind_rate_mps2
        self._disturbance.overload_bias[idx] = part.overload_bias
        self.bias[idx] = part.overload_bias
        self.time_s[idx] = 0.0
        self.steps[idx] = 0
        self.active[idx] = True
        self.arrival_time[idx] = np.nan
        self.arrival_pose[idx] = np.nan
        self.collided[idx] = False
        self.miss_counted[idx] = False
        # Trimmed level flight: the nominal's rate limit and the command-change metric both
        # start from the trim command (the first command is a change like any other).
        self._last_nominal[idx] = TRIM_OVERLOAD
        self.last_action[idx] = 0.0
        self.last_command[idx] = (TRIM_OVERLOAD, self.limits.nominal_speed_mps)
        self.max_overload_change[idx] = 0.0
        self.min_separation[idx] = np.inf
        self.pos[idx] = self.plant.positions(self.state[idx])
        self.ground_velocity[idx] = (self._air_velocity()[idx]
                                     + self._disturbance.wind_mps[idx, :, :2])
        p = self.table.project(self.pos[idx], np.zeros((len(idx), self.n)), self.table.rows[idx])
        self.proj.s[idx], self.proj.cross[idx], self.proj.psi[idx] = p.s, p.cross, p.psi
        if self.comms is not None:
            flying = self.active[idx]
            self.comms.start(idx, self.pos[idx], self.ground_velocity[idx],
                             self.expected_arrival(idx), flying, flying,
                             [self._event_rngs[e] for e in idx.tolist()])

    def _next_disturbance(self) -> None:
        """The disturbance of the coming step; a constant wind and bias are set once per
        episode (only turbulence and gusts change them step by step)."""
        if self._stochastic_wind:
            self._disturbance = self._winds.step()

    def _air_velocity(self) -> NDArray[np.float64]:
        psi, v = self.plant.headings(self.state), self.plant.airspeeds(self.state)
        return np.stack([v * np.cos(psi), v * np.sin(psi)], axis=-1)

    # ----- commands ------------------------------------------------------------------------
    def nominal_command(self) -> NDArray[np.float64]:
        """``(B, N, 2)`` reference-path follower command at V0 (``config.residual_nominal``):
        the rate-limited vector-field follower, or L1 guidance. Call once per step (the
        vector field's rate limit remembers the last nominal)."""
        cmd = np.empty((self.batch, self.n, 2))
        n_max = self.limits.max_overload
        if self.config.residual_nominal == "l1":
            cmd[..., 0] = l1_overload(self.table, self.proj, self.pos, self.ground_velocity,
                                      n_max)
        else:
            gains = NOMINAL_FOLLOWERS[self.config.residual_nominal]
            n = vector_field_overload(self.table, self.proj, self.plant.airspeeds(self.state),
                                      self.ground_velocity, self.plant.headings(self.state),
                                      n_max, gains, self.mean_wind[:, None, :])
            self._last_nominal = rate_limit(n, self._last_nominal, gains.max_overload_change)
            cmd[..., 0] = self._last_nominal
        cmd[..., 1] = self.limits.nominal_speed_mps
        return cmd

    def commands_from_actions(self, actions: NDArray[np.float64]
                              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(B, N, 2)`` actions clipped to [-1, 1] and the commands they give
        (``action_mapping.commands_from_actions``, in one compiled pass: ``step_commands``)."""
        a = np.asarray(actions, dtype=np.float64)
        nominal = (self.nominal_command().reshape(-1, 2)
                   if self.config.action_mode == "residual" else _NO_NOMINAL)
        m = a.shape[0] * a.shape[1]
        clipped, cmd = np.empty((m, 2)), np.empty((m, 2))
        step_commands(a.reshape(m, 2), nominal, *self._command_limits, clipped, cmd)
        return clipped.reshape(a.shape), cmd.reshape(a.shape)

    # ----- step ----------------------------------------------------------------------------
    def step(self, actions: NDArray[np.float64]) -> StepResult:
        """Advance every episode one decision step; ``actions`` ``(B, N, 2)`` in [-1, 1].

        The stages, in order: commands and the plant (``_advance``); the bookkeeping
        (``_bookkeep``: the events inside the step, the clock, progress along the paths and
        who is still flying, the ETAs, the online metrics, the reward terms); the record, the
        next disturbance, and the observations."""
        w = self._advance(actions)
        rewards, terms = self._bookkeep(w)
        self._record_step(w)
        if self.comms is not None:  # this step's messages, read from the next observation on
            self.comms.broadcast(self.pos, self.ground_velocity, w.eta, self.active,
                                 self.active | np.isfinite(self.arrival_time), self._event_rngs)
        self._next_disturbance()
        # Observations take the team mean over agents still flying (or arrived); it equals the
        # step's unless someone left by collision or truncation.
        obs = self.observations() if w.n_left else self.observations(w.eta, w.team)
        terminated = w.arrived | w.collided
        if self.config.fault != "none":  # else nobody is lost (one array operation less)
            terminated |= w.lost
        return StepResult(obs, rewards, terms, terminated, w.truncated, w.arrived, w.collided,
                          w.lost)

    def _advance(self, actions: NDArray[np.float64]) -> StepWork:
        """Actions -> commands (held for agents that left) -> the plant, one decision step."""
        actions, cmd = self.commands_from_actions(actions)
        flying = self.active.copy()
        disturbance, lost_now = self._disturbance, self._nobody
        if self.config.fault != "none":
            flying, cmd, bias, lost_now = self.faults.apply(
                self.time_s, flying, cmd, disturbance.overload_bias, self.limits.max_overload)
            disturbance = Disturbance(disturbance.wind_mps, disturbance.wind_rate_mps2, bias)
        # Agents that left hold their last command; the change is against the previous
        # command, on the first step the trim command (metrics.py).
        held, overload_change = np.empty(cmd.shape), np.empty(flying.shape)
        held_commands(flying, np.ascontiguousarray(cmd), self.last_command, held,
                      overload_change)
        cmd = held
        x_col, z_col, psi_col, _ = self.state_columns
        psi0 = self.state[:, :, psi_col]  # the state array is replaced, not mutated
        new_state = self.plant.step_trusted(self.state, cmd, disturbance, self._n_sub)
        settled = np.empty(new_state.shape)
        pos1, psi1 = np.empty(self.pos.shape), np.empty(flying.shape)
        bad = settle_states(new_state, self.state, flying, x_col, z_col, psi_col, settled,
                            pos1, psi1)
        self.state = settled
        if bad >= 0:
            check_finite_state(self.state, self.plant, self.steps)  # raises, naming it
        # Positional (in StepWork's field order): keywords cost a fifth of a microsecond.
        return StepWork(actions, cmd, flying, lost_now, overload_change, psi0, psi1, self.pos,
                        pos1, self.time_s)

    def _bookkeep(self, w: StepWork) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Everything the step changes after the plant, in one compiled pass
        (``_bookkeeping_kernel.bookkeeping``): the events (``events.py``) and the collision
        log, the clock and the time limit; ground velocity, progress along the paths, a miss
        penalised once (on first passing the path's end without arriving, or at truncation),
        who flies on, the ETAs (``expected_arrival``) and their team mean; the online metrics;
        every reward term (``rewards.py``). Returns the rewards ``(B, N)`` and the terms
        ``(len(TERMS), B, N)``, in ``TERMS`` order.

        It writes the episode state arrays (arrival times and poses, ground velocity, ...) in
        place: what keeps a step's values (the record, the delayed messages) copies them."""
        c, (b, n) = self.config, w.flying.shape
        pos = w.pos1  # a new array of _advance's, which the kernel reads only
        s = self.proj.s.copy()
        cross, path_psi = np.empty((b, n)), np.empty((b, n))
        time_s = np.empty(b)
        flags = np.empty((5, b, n), dtype=bool)  # arrived, collided, truncated, missed, active
        nearest, eta, team = np.empty((b, n)), np.empty((b, n)), np.empty(b)
        terms, rewards = np.empty((len(TERMS), b, n)), np.empty((b, n))
        pair_tau, pair_dist = np.empty((b, n, n)), np.empty((b, n, n))
        t = self.table
        # The ParallelEnv may change max_cycles; items, not a slice: this runs every step.
        self._settings[4], self._settings[5] = self.max_cycles, t.ds
        n_crash_pairs, n_arrived, w.n_left = bookkeeping(
            w.pos0, pos, w.psi0, w.psi1, self.slots, w.flying, w.actions, w.overload_change,
            w.t0, self.steps, self._settings, self._weights, t.x, t.z, t.psi, *t.runs, t.rows,
            t._back, t._window, t.lengths, self._s_earlier, self.arrival_time,
            self.arrival_pose, self.collided, self.ground_velocity, s, cross, path_psi,
            self.miss_counted, self.last_action,
            self.min_separation, self.max_overload_change, time_s, flags, nearest, eta, team,
            terms, rewards, pair_tau, pair_dist)
        if n_crash_pairs:  # every pair closer than the collision distance, as events.py logs
            crash = np.triu(pair_dist < c.collision_distance_m)
            for e, i, j in np.argwhere(crash).tolist():
                self._collisions[e].append((float(w.t0[e] + pair_tau[e, i, j] * c.dt), i, j,
                                            float(pair_dist[e, i, j])))
        w.arrived, w.collided, w.truncated, w.missed, active = flags
        w.s_prev, w.nearest, w.eta, w.team = self.proj.s, nearest, eta, team
        self._s_earlier = self.proj.s  # (read by the next step's prefetch hints only)
        self.time_s, self.pos, self.active = time_s, pos, active.copy()
        self.proj = Projection(s, cross, path_psi)  # positional: s, cross, psi
        self.last_command = w.cmd
        if n_arrived:  # the heading-error term needs the arrival's heading error
            heading = self.terminal_heading_errors_deg()
            terms[TERMS.index("heading_error")] = np.where(
                w.arrived, -c.reward_weights.heading_error * np.minimum(heading / 5.0, 2.0),
                0.0)
            rewards = terms.sum(axis=0)  # in TERMS order, as the kernel adds them
        return rewards, terms

    def _record_step(self, w: StepWork) -> None:
        if self.record:
            self._record.append(float(self.time_s[0]), self.pos, w.psi1,
                                self.state[:, :, self.state_columns[3]], w.cmd, w.flying)

    # ----- derived quantities ----------------------------------------------------------------
    def expected_arrival(self, episodes: NDArray[np.intp] | slice = slice(None)
                         ) -> NDArray[np.float64]:
        """``(B, N)`` arrival time (of ``episodes`` only, if given): actual where arrived,
        else now + distance to go / ground speed. Ground speed, not airspeed: along the path
        a headwind or tailwind is what makes arrival times drift apart, so the timing
        feature and reward must see it."""
        idx = np.arange(self.batch)[episodes]
        eta = np.empty((len(idx), self.n))
        expected_arrivals(self.time_s[idx], self.table.lengths[idx], self.proj.s[idx],
                          self.ground_velocity[idx], self.arrival_time[idx], eta)
        return eta

    def observations(self, eta: NDArray[np.float64] | None = None,
                     team: NDArray[np.float64] | None = None) -> NDArray[np.float32]:
        """``(B, N, obs)`` per-agent observations (see ``observation.py``); ``eta`` and the
        team mean may be passed in when the caller already has them."""
        if eta is None or team is None:
            eta = self.expected_arrival()
            team = team_mean(eta, self.active | np.isfinite(self.arrival_time))
        return build_observations(self, slice(None), eta, team)

    def observations_of(self, episodes: NDArray[np.intp]) -> NDArray[np.float32]:
        """``(len(episodes), N, obs)`` observations of some episodes only (after a partial
        reset: the cost scales with the episodes asked for)."""
        idx = np.asarray(episodes, dtype=np.intp)
        eta = self.expected_arrival(idx)
        team = team_mean(eta, self.active[idx] | np.isfinite(self.arrival_time[idx]))
        return build_observations(self, idx, eta, team)
