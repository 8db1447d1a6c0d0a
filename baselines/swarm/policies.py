"""The paper's two swarm planners: ``DubinsCPSOPolicy`` (Sec. 3.2) and ``PSOPolicy``.

Both choose, every decision step and jointly for the whole team (one particle = every UAV's
decision, since the fitness couples them), each UAV's overload n (equivalently
dpsi_V/dt = g n / V, Sec. 3.2.2) and airspeed rate dV/dt. Each particle's decision is held
over a prediction horizon of H decision steps and flown with Sec. 3.2.2's model (the wind
estimate added to the ground velocity):

    psi(k+1) = psi(k) + dt g n / V(k)          V(k+1) = V(k) + dt dV/dt
    X(k+1)   = X(k) + dt (V(k) cos psi(k+1) + w_x),   Z likewise with sin and w_z

The paper predicts one step (H = 1). We found that too myopic to steer: in 0.5 s the heading
changes by at most 0.05 rad, so the distance to a waypoint 50 m ahead hardly depends on n and
the chaotic search lets the heading wander off the path (56 km flown on the paper scenario).
With H = 10 (5 s, ``horizon_steps``) the heading's effect on the predicted position grows
~H^2 and the planner re-plans every step (receding horizon), as a 250 m lookahead would.

Constraints (Sec. 3.2.2): |n| <= n_max, 0.8 V0 <= V <= 1.2 V0, predicted separation > 50 m,
with the 500 m safety distance of Table 2 as a (quadratic) penalty margin.

**Dubins-CPSO** fitness (Sec. 3.2.2): mean over UAVs of the distance from the predicted
position to the reference waypoint the UAV should reach then, plus the mean deviation of the
predicted speeds from their mean. The paper's waypoint is i + 1, i the waypoint nearest the UAV
(waypoints one decision step of flight at V0 apart along the static Dubins reference); ours is
the plan's schedule at t + H dt by default (``schedule``). Reaching one waypoint per step is a
ground speed of V0 whatever the wind, which (with the equal-length plan) synchronises the
arrivals. The search for each UAV's overload is confined to within ``max_overload_change`` of
its previous command (ours: the paper reports Delta n <= 0.5 without saying how).

**PSO** is the paper's pure dynamic planning with *traditional* PSO (Sec. 3.2.1 introduces
CPSO as traditional PSO plus a chaotic perturbation). Its fitness is the predicted distance to
the terminal point plus the spread of predicted arrival times; it has no reference path and
knows nothing of the terminal heading. Its swarm (``PURE_PSO``) keeps the velocity update
(inertia, cognitive and social terms) and CPSO's budget (100 particles x 10 generations),
bounds, constraints, prediction model and horizon, so that the comparison isolates what
Dubins-CPSO adds. It drops the chaotic perturbation and the crossover and mutation operators:
those are not part of traditional PSO (Kennedy & Eberhart), and Table 2 gives them as CPSO's
parameters. It has no overload search window (the window is ours, and part of Dubins-CPSO).
Its terminal points are the slots of the static plan (ring, rotation and assignment of
Sec. 3.1.2): the paper gives PSO the same mission, and without them it would not know where
to go.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.policy import actions_from_commands
from baselines.replan import AuthorityReplanner, ReplanConfig
from baselines.swarm._decision_kernel import solve_team_exact, solve_team_fast
from baselines.swarm._team_kernel import CPSO, PSO
from baselines.swarm.optimizer import SwarmConfig
from uav_coop_env.common.atmosphere import GRAVITY_MPS2
from uav_coop_env.common.config_fields import check_range, require_positive

#: The compiled swarms a planner can decide with (``SwarmPlannerConfig.kernel``).
KERNELS = ("exact", "fast")

#: Speed-loop gain of the plants' autothrottle (1/s): a commanded rate a is obtained by
#: commanding the airspeed V + a / K_V.
_SPEED_GAIN = 0.15


@dataclass(frozen=True)
class SwarmPlannerConfig:
    """Shared parameters of the two swarm planners (Table 2 where it has them)."""

    swarm: SwarmConfig = field(default_factory=SwarmConfig)
    max_speed_rate_mps2: float = 1.5
    """|dV/dt| bound, m/s^2: what the vehicle's thrust margin gives (ours)."""
    safety_distance_m: float = 300.0
    """Predicted separations below this are penalised (ours; Table 2's safety distance is
    500 m). With the penalty starting at 500 m, two UAVs whose reference paths run side by
    side 300-500 m apart for a minute push each other kilometres off their paths and miss
    their slots; a weaker penalty at 500 m lets pairs collide instead."""
    collision_distance_m: float = 50.0
    """Sec. 3.2.2: predicted separation must exceed 50 m."""
    separation_weight: float = 200.0
    """Cost of a predicted intrusion into the safety distance d_s: weight * (1 - d / d_s)^2
    per pair (quadratic, ours). A linear penalty pushed UAVs whose paths merge near the ring
    (300-500 m apart, far from the 50 m collision distance) off their paths: 4/50 random
    trials missed a slot; quadratic: 1/50 (with d_s = 500 m and the earlier planner)."""
    spread_weight_m_per_s: float = 100.0
    """Traditional PSO (Sec. 4.2): cost of the predicted arrival-time spread of the team,
    metres of mean slot distance per second of spread (ours; the paper gives no weight). At
    100 the spread term dominates the distance term once the UAVs are within a few km, which
    is why PSO equalises arrival times (0.05 s on the paper scenario) and not headings."""
    crash_penalty: float = 1e6
    """Cost of a particle whose predicted paths bring a pair within ``collision_distance_m``:
    larger than any other term can reach over a horizon (metres-scale), so a colliding
    decision is never the best while any other exists (Sec. 3.2.2's hard constraint)."""
    max_overload_change: float = 0.4
    """Dubins-CPSO: search window half-width around the previous overload command."""
    horizon_steps: int = 10
    """H: decision steps each particle's decision is held and predicted for (see above)."""
    heading_weight_m_per_rad: float = 0.0
    """Dubins-CPSO, experimental (ours, off): cost of the predicted heading's deviation from
    the reference tangent at the target waypoint, metres of miss per radian. Alone it breaks
    arrivals (a decision held over the horizon cannot match position and heading on a curve).
    With ``curvature_feedforward`` and 300 it gives 0.3-1.5 deg on the paper scenario, but on
    12 random point-mass trials only 8 then arrive (without the heading term, 4): with the
    path's turn fed forward, a decision held over the horizon is a weak lateral corrector (a
    0.1 overload offset moves the UAV 12 m in 5 s) and UAVs settle 100-140 m beside the path.
    Both stay off by default (then: 12/12 arrive, terminal heading 5-7 deg)."""
    terminal_heading_distance_m: float = 800.0
    """Dubins-CPSO (ours): UAVs within this (straight-line) distance of their slot are scored
    on their
    predicted closest approach to it and the heading error there (the mission's terminal
    condition), instead of on the waypoint. Beyond the horizon's reach (~500 m; 1.5 km tried)
    the closest approach degenerates to the horizon's end and arrivals fail (0-1/12)."""
    terminal_heading_weight_m_per_rad: float = 3000.0
    """Cost of that terminal heading error, metres of slot miss per radian (ours). The error
    is the metric's: heading against the bearing from the predicted closest-approach point to
    the centre (not against the slot's heading: 60 m beside the slot those differ by 1.7 deg).
    With Table 2's 1000 m radii on a 2 km ring, on 50 random 6-DOF trials (seed 0), heading
    < 1.5 deg: 0/50 without terminal cost, 9/50 at weight 300, 34/50 at 3000 against the slot
    heading, 47/50 at 3000 against the bearing (the three left flew their last 8 s at
    |n| = 1: a 1 km final arc needs n = 1.02 at V0). With the calibrated, flyable planner and
    the terminal phase started by straight-line distance: 150/150 on seeds 0, 1000, 2000."""
    curvature_feedforward: bool = False
    """Dubins-CPSO, experimental (ours, off): predict with the reference path's own turn
    (n = V V0 kappa / g along the predicted progress) plus the particle's overload as an
    offset, so the prediction follows arcs instead of cutting them like a 250 m pure-pursuit
    lookahead (the cause of the default's 5-8 deg terminal heading errors on 1 km arcs).
    See ``heading_weight_m_per_rad`` for what it gave."""
    schedule: str = "time"
    """Which reference waypoint Dubins-CPSO aims at. "position" (the paper): H waypoints past
    the one nearest the UAV; a UAV that falls behind (a headwind it cannot fully cancel while
    the speed-equality term holds it near the team's speed) never catches up: 452 m = 4.5 s of
    lag on the paper scenario. "time" (ours, default): where the plan's schedule puts it at
    t + H dt (its path length L times (t + H dt) / T, T the planned common arrival), so it
    does."""

    kernel: str = "exact"
    """Which compiled swarm decides. "exact" (default): ``_team_kernel``, which draws from the
    policy's ``numpy.random.Generator`` itself; every published Dubins-CPSO and PSO figure
    comes from it. "fast": ``_fast_team_kernel``, the same swarm, model and cost with
    counter-based draws (one key a decision from that Generator) and its arithmetic
    rearranged, its optimiser ~1.8x faster (the decision ~1.6x); it decides differently for
    the same seed (other draws, other last bits), so its figures are its own (registered as
    "dubins-cpso-fast" and "pso-fast")."""

    replan: ReplanConfig = field(default_factory=ReplanConfig)
    """Dubins-CPSO: re-plan a UAV whose turn authority dropped (``baselines.replan``, as
    Guidance does) and re-time the team's schedule around its new path."""

    def __post_init__(self) -> None:
        require_positive(self, ("max_speed_rate_mps2", "safety_distance_m",
                                "collision_distance_m", "spread_weight_m_per_s", "crash_penalty",
                                "max_overload_change", "horizon_steps"))
        check_range("separation_weight", self.separation_weight, 0.0, 1e9)
        if self.kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {KERNELS}; got {self.kernel!r}")
        if self.schedule not in ("time", "position"):
            raise ValueError(f"schedule must be 'time' or 'position'; got {self.schedule!r}")


class _SwarmPolicy:
    name = "swarm"
    _mode = -1

    def __init__(self, config: SwarmPlannerConfig | None = None) -> None:
        self.config = SwarmPlannerConfig() if config is None else config
        if self.config.kernel == "fast":  # its decisions are its own: so is its name
            self.name = f"{type(self).name}-fast"

    def reset(self, env: Any, seed: int | None = None) -> None:
        self.rng = np.random.default_rng(seed)
        self._last: np.ndarray | None = None
        #: ``(N, 3)`` terminal slot poses of the episode's plan (read once, not every step).
        self._slots = np.array([u.slot for u in env.team.plan.uavs])
        #: The plan's common arrival time, s (the plan adds up its paths' lengths to give it).
        self._planned_arrival_s = env.team.plan.arrival_time_s
        #: ``(2,)`` the ring's centre, m, and the swarm's parameters (``SwarmConfig``).
        self._centre = np.array(env.team.target_m, dtype=float)
        self._swarm_params = self.config.swarm.as_array()
        # What a decision without a feed-forward or a speed cap passes (read-only to the
        # kernel; made once, not every step).
        n_uav = len(env.possible_agents)
        self._no_feedforward = np.zeros((self.config.horizon_steps, n_uav))
        self._no_offset = np.zeros(n_uav)
        self._speed_limit = np.full(n_uav, float(env.team.limits.speed_range_mps[1]))

    def _solve(self, env: Any, target: np.ndarray, tangent: np.ndarray,
               heading_weight: np.ndarray,
               feedforward: np.ndarray | None, window: float | None, t_end: float,
               terminal: np.ndarray, speed_cap: np.ndarray | None = None,
               pose: np.ndarray | None = None, speed: np.ndarray | None = None
               ) -> dict[str, np.ndarray]:
        """Optimise (compiled: ``_decision_kernel``), remember the commanded decision (for
        the search window and the warm start), and turn it into actions. The search box's
        overloads lie within ``window`` of the previous command (from the first step on:
        the episode starts from trim) and, with ``feedforward``, are offsets to its first
        row. ``pose`` ``(N, 3)`` and ``speed`` ``(N,)``: ``env.team.poses`` and
        ``env.team.airspeeds_mps`` where the caller has read them already."""
        cfg = self.config
        lim = env.team.limits
        n_uav = len(env.possible_agents)
        v_min, v_max = lim.speed_range_mps
        pose = np.ascontiguousarray(env.team.poses if pose is None else pose)
        speed = env.team.airspeeds_mps if speed is None else speed
        has_offset = feedforward is not None
        fast = cfg.kernel == "fast"
        # The fast kernel takes one key a decision from the policy's Generator, the exact
        # one the Generator itself.
        stream = int(self.rng.integers(0, 2**63 - 1)) if fast else self.rng
        solve = solve_team_fast if fast else solve_team_exact
        command, speed_cmd = solve(
            stream, np.zeros(0) if self._last is None else self._last,
            math.nan if window is None else float(window),
            self._no_offset if feedforward is None else feedforward[0], has_offset,
            self._speed_limit if speed_cap is None else speed_cap,
            float(cfg.max_speed_rate_mps2), _SPEED_GAIN, cfg.swarm.particles,
            cfg.swarm.generations, self._swarm_params, self._mode, pose, speed,
            env.team.wind_estimate_mps, float(env.team.dt_s), int(cfg.horizon_steps),
            float(v_min), float(v_max), float(lim.max_overload),
            np.ascontiguousarray(target), tangent, heading_weight,
            np.array([a in env.agents for a in env.possible_agents]),
            self._no_feedforward if feedforward is None else feedforward,
            float(cfg.safety_distance_m), float(cfg.collision_distance_m),
            float(cfg.separation_weight), float(cfg.spread_weight_m_per_s),
            float(cfg.crash_penalty), float(t_end), self._slots, self._centre, terminal)
        self._last = command
        return actions_from_commands(env, command[:n_uav], speed_cmd)


class DubinsCPSOPolicy(_SwarmPolicy):
    """The paper's method (Sec. 3.2): chaotic PSO tracking the static Dubins reference."""

    name = "dubins-cpso"
    _mode = CPSO

    @property
    def overload_change_limit(self) -> float:
        """Its own limit: the overload search window around the previous command."""
        return self.config.max_overload_change

    def reset(self, env: Any, seed: int | None = None) -> None:
        super().reset(env, seed)
        self.replanner = AuthorityReplanner(self.config.replan)
        self.replanner.reset(len(env.possible_agents))
        #: After a re-plan: (time it happened s, new common arrival s, ``(N,)`` progress
        #: then m, ``(N,)`` path lengths m, the re-planned UAV's on its new path).
        self._retimed: tuple[float, float, np.ndarray, np.ndarray] | None = None

    def _retime(self, env: Any, replanned: dict) -> None:
        """A UAV was re-planned: from now on every UAV's schedule runs from where it is to
        its path's end at a common arrival no earlier than the planned one, and no earlier
        than the re-planned UAVs can make at V0 (the others then fly slower: the same
        consensus as Guidance's, on the schedule)."""
        t = env.team.time_s
        progress = env.team.path_progress.s.copy()
        lengths = env.team.reference_table.lengths[0].copy()
        arrival = self._planned_arrival_s if self._retimed is None else self._retimed[1]
        v0 = env.team.limits.nominal_speed_mps
        for i, (table, proj) in replanned.items():
            progress[i], lengths[i] = float(proj.s[0, 0]), float(table.lengths[0, 0])
            arrival = max(arrival, t + (lengths[i] - progress[i]) / v0)
        self._retimed = (t, arrival, progress, lengths)

    def act(self, observations: dict, env: Any) -> dict[str, np.ndarray]:
        cfg = self.config
        dt = env.team.dt_s
        table = env.team.reference_table
        v0 = env.team.limits.nominal_speed_mps
        spacing = v0 * dt
        h = cfg.horizon_steps
        n_uav = len(env.possible_agents)
        before = set(self.replanner.replanned)
        self.replanner.observe(env, None if self._last is None else self._last[:n_uav])
        replanned = self.replanner.progress(env)
        if set(replanned) != before:
            self._retime(env, replanned)
        if cfg.schedule == "time":
            # Where the plan's schedule puts the UAV at t + H dt: every path flown so as to
            # end at the common planned arrival T (at V0 when the lengths are equal, as the
            # planner makes them; a path left shorter is flown a little slower).
            if self._retimed is None:
                lengths = table.lengths[0]
                target_s = lengths * (env.team.time_s + h * dt) / self._planned_arrival_s
            else:
                t_r, arrival, progress, lengths = self._retimed
                share = (env.team.time_s + h * dt - t_r) / max(arrival - t_r, dt)
                target_s = progress + (lengths - progress) * share
        else:  # the paper's: H waypoints past the nearest one
            target_s = (np.round(env.team.path_progress.s / spacing) + h) * spacing
        wx, wz, wpsi = (v[0] for v in table.point(target_s[None]))  # new arrays
        for i, (own, proj) in replanned.items():  # a re-planned UAV aims along its new path
            aim = target_s[i] if cfg.schedule == "time" else (
                (np.round(proj.s[0, 0] / spacing) + h) * spacing)
            x, z, psi = own.point(np.array([[aim]]))
            wx[i], wz[i], wpsi[i] = x[0, 0], z[0, 0], psi[0, 0]
        pose, speed = np.ascontiguousarray(env.team.poses), env.team.airspeeds_mps
        feedforward = None
        if cfg.curvature_feedforward:
            # The path's own turn along the predicted progress: n = V V0 kappa / g.
            ahead = env.team.path_progress.s[None, :] + spacing * np.arange(h)[:, None]
            kappa = table.curvature(ahead[:, None, :])[:, 0, :]  # (H, N)
            for i, (own, proj) in replanned.items():
                kappa[:, i] = [own.curvature(np.array([[proj.s[0, 0] + spacing * k]]))[0, 0]
                               for k in range(h)]
            feedforward = speed * v0 * kappa / GRAVITY_MPS2
        # The terminal phase starts by the distance to the slot itself, not along the path:
        # a UAV pushed far off its path (the projection then follows no longer) still gets it.
        to_slot = pose[:, :2] - self._slots[:, :2]
        near = np.hypot(to_slot[:, 0], to_slot[:, 1]) < cfg.terminal_heading_distance_m
        weight = np.where(near, cfg.terminal_heading_weight_m_per_rad,
                          cfg.heading_weight_m_per_rad)
        return self._solve(env, np.stack([wx, wz], axis=-1), wpsi, weight,
                           feedforward, cfg.max_overload_change, 0.0, near,
                           speed_cap=self.replanner.speed_caps(env) if replanned else None,
                           pose=pose, speed=speed)


#: Traditional PSO: CPSO's swarm without chaos, crossover or mutation (module docstring).
PURE_PSO = SwarmConfig(chaos_factor=0.0, crossover_probability=0.0, mutation_probability=0.0)


class PSOPolicy(_SwarmPolicy):
    """Pure dynamic planning with traditional PSO: no reference path, no terminal heading,
    no chaos (Table 3's "PSO")."""

    name = "pso"
    _mode = PSO

    def __init__(self, config: SwarmPlannerConfig | None = None) -> None:
        super().__init__(SwarmPlannerConfig(swarm=PURE_PSO) if config is None else config)

    def act(self, observations: dict, env: Any) -> dict[str, np.ndarray]:
        n_uav = len(env.possible_agents)
        t_end = env.team.time_s + self.config.horizon_steps * env.team.dt_s
        return self._solve(env, np.ascontiguousarray(self._slots[:, :2]), np.zeros(n_uav),
                           np.zeros(n_uav), None, None, t_end, np.zeros(n_uav, dtype=bool))
