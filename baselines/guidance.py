"""Reference-path following baselines: ``DubinsPolicy`` (the paper's pure static planning) and
``GuidancePolicy`` (a vector-field follower with arrival-time consensus, beyond the paper).

The follower is the vector-field law of ``uav_coop_env.geometry.path_following`` (Nelson
et al. 2007, the family of the paper's Ref. [23]; formulas there), rate-limited; the last
stretch steers the air heading. The same law is the nominal command of the env's residual
action mode.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.policy import actions_from_commands
from baselines.replan import AuthorityReplanner, ReplanConfig
from uav_coop_env.geometry.path_following import FollowerGains, rate_limit, vector_field_overload

__all__ = ["DubinsConfig", "DubinsPolicy", "FollowerGains", "GuidanceConfig", "GuidancePolicy",
           "PathFollower"]


class PathFollower:
    """Stateful follower: remembers the last commands to limit their rate."""

    def __init__(self, gains: FollowerGains) -> None:
        self.gains = gains
        self._last: np.ndarray | None = None

    def reset(self) -> None:
        self._last = None  # the first command ramps from trim (``rate_limit``)

    def raw_overload(self, env: Any, table: Any = None, proj: Any = None,
                     agents: np.ndarray | None = None) -> np.ndarray:
        """Overload commands before the rate limit
        (``uav_coop_env.geometry.path_following.vector_field_overload``): ``(N,)`` on the env's
        reference paths, or, given a one-episode ``table`` and ``proj`` over the UAVs ``agents``,
        ``(len(agents),)`` on those paths instead."""
        if table is None:
            prog = env.team.path_progress
            table = env.team.reference_table
            proj = type(prog)(s=prog.s[None], cross=prog.cross[None], psi=prog.psi[None])
            agents = np.arange(len(env.possible_agents))
        assert agents is not None
        return vector_field_overload(table, proj, env.team.airspeeds_mps[None, agents],
                                     env.team.ground_velocities_mps[None, agents],
                                     env.team.poses[None, agents, 2], env.team.limits.max_overload,
                                     self.gains, env.team.wind_estimate_mps)[0]

    @property
    def last(self) -> np.ndarray | None:
        """The last ``(N,)`` rate-limited command (None before the first)."""
        return self._last

    def limited(self, n: np.ndarray) -> np.ndarray:
        """``n`` moved at most the rate limit from the last command (then remembered)."""
        self._last = rate_limit(n, self._last, self.gains.max_overload_change)
        return self._last

    def overload(self, env: Any) -> np.ndarray:
        """``(N,)`` rate-limited overload commands on the env's reference paths."""
        return self.limited(self.raw_overload(env))


@dataclass(frozen=True)
class DubinsConfig:
    """Pure static planning (Sec. 4.2.1's "Dubins" row of Table 3)."""

    speed_mps: float | None = None
    """Commanded airspeed, constant, m/s; None: the vehicle's V0 (Table 2: initial velocity
    100 m/s)."""
    follower: FollowerGains = field(
        default_factory=lambda: FollowerGains(terminal_wind_compensation=False))
    """The lateral loop; blind to the wind by default (its terminal wind compensation works
    from the time to go, and the pure static method looks at no time)."""


class DubinsPolicy:
    """The paper's pure static method: fly the static Dubins reference at the predefined
    airspeed V0, with no timing correction of any kind (Table 3's "Dubins").

    Speed: the command is V0 at every step, whatever the wind or the schedule.

    Lateral loop (``uav_coop_env.geometry.path_following.vector_field_overload``, then
    ``rate_limit``), each decision step, from the UAV's projection on its own reference path:

    1. curvature feed-forward: the path's curvature, averaged over +-1 s of flight around the
       UAV, times the ground speed, gives the course rate the path itself asks for;
    2. cross-track feedback: a desired course ``chi_d = path tangent - 60 deg (2/pi)
       atan(e / 250 m)``, e the signed cross-track error, and a course-error gain of 0.8 /s;
    3. ground-course steering: the error is taken against the *ground course* (the velocity
       over ground), so the UAV holds the ground path in a crosswind;
    4. terminal air-heading phase: in the last 1.5 km the error is taken against the *air
       heading* instead, with a soft cross-track pull (e_scale 2 km), because the mission
       scores the heading at arrival; the crab angle is traded for a little drift (the
       wind compensation ``GuidancePolicy`` uses is off: it works from the time to go);
    5. n_z = V dchi/dt / g, clipped to n_max, and moved at most 0.25 per decision step from
       the previous command (from the trim command on the first step).

    A path follower is needed because the plant is a 6-DOF aircraft in wind: replaying the
    plan's curvature open loop would drift off it. Nothing in this loop looks at time.
    """

    name = "dubins"

    def __init__(self, config: DubinsConfig | None = None) -> None:
        self.config = DubinsConfig() if config is None else config
        self.follower = PathFollower(self.config.follower)

    @property
    def overload_change_limit(self) -> float:
        """The follower's own rate limit on the overload command (per decision step)."""
        return self.config.follower.max_overload_change

    def reset(self, env: Any, seed: int | None = None) -> None:
        del env, seed  # the plan comes with the env
        self.follower.reset()

    def act(self, observations: dict, env: Any) -> dict[str, np.ndarray]:
        n = self.follower.overload(env)
        speed = (env.team.limits.nominal_speed_mps if self.config.speed_mps is None
                 else self.config.speed_mps)
        return actions_from_commands(env, n, np.full(n.shape, speed))


#: Guidance's follower: the air-mass shift of the terminal wind compensation grown over the
#: 3 km before the final stretch instead of held from the start (``FollowerGains.
#: wind_offset_ramp_m``). On windy-v1's trial 2,250,095 the held shift sent a UAV the wrong
#: way out of a departure leg planned at the tightest radius, into a collision (27 m; 503 m
#: with the ramp). On 30 trials each of windy-v1 and crowded-n8-v4 from seeds no task
#: evaluates on (6,100,000 and 6,300,000 up) the closest pair kept 500 m in 30 and 26
#: instead of 29 and 24, success and heading alike. The residual action mode's nominal
#: keeps the default (the learned policies were trained on it).
GUIDANCE_FOLLOWER = FollowerGains(wind_offset_ramp_m=3000.0)


@dataclass(frozen=True)
class GuidanceConfig:
    """Vector-field follower plus arrival-time consensus."""

    follower: FollowerGains = GUIDANCE_FOLLOWER
    """The lateral loop, with its terminal wind compensation (it knows the mean wind),
    ramped in before the final stretch (``GUIDANCE_FOLLOWER``)."""
    min_time_to_go_s: float = 1.0
    """Floor on the time left when computing the speed that arrives on time, s."""
    replan: ReplanConfig = field(default_factory=ReplanConfig)
    """Re-plan a UAV whose turn authority dropped (``baselines.replan``)."""


class GuidancePolicy:
    """Path follower with arrival-time consensus on the common arrival time T.

    Each step every flying UAV i can reach its slot between ``t + r_i / g_max`` and
    ``t + r_i / g_min`` (r_i: path left; g: ground speed along the path at the airspeed limits,
    with the wind's along-track part). T is the middle of the overlap of those windows (or of
    the gap, when they do not overlap); once a UAV has arrived, T is the mean arrival time of
    those that have. Each UAV then flies the airspeed whose ground speed covers r_i by T.
    """

    name = "guidance"

    def __init__(self, config: GuidanceConfig | None = None) -> None:
        self.config = GuidanceConfig() if config is None else config
        self.follower = PathFollower(self.config.follower)
        self.replanner = AuthorityReplanner(self.config.replan)

    @property
    def overload_change_limit(self) -> float:
        """The follower's own rate limit on the overload command (per decision step)."""
        return self.config.follower.max_overload_change

    def reset(self, env: Any, seed: int | None = None) -> None:
        del seed
        self.follower.reset()
        self.replanner.reset(len(env.possible_agents))

    def act(self, observations: dict, env: Any) -> dict[str, np.ndarray]:
        self.replanner.observe(env, self.follower.last)
        n = self.follower.raw_overload(env)
        prog = env.team.path_progress
        remaining = np.maximum(env.team.reference_table.lengths[0] - prog.s, 0.0)
        path_heading = prog.psi.copy()
        for i, (table, proj) in self.replanner.progress(env).items():
            n[i] = self.follower.raw_overload(env, table, proj, np.array([i]))[0]
            remaining[i] = max(float(table.lengths[0, 0] - proj.s[0, 0]), 0.0)
            path_heading[i] = proj.psi[0, 0]
        n = self.follower.limited(n)
        w = env.team.wind_estimate_mps
        tail = w[0] * np.cos(path_heading) + w[1] * np.sin(path_heading)  # along the path
        v_min = env.team.limits.speed_range_mps[0]
        v_max = self.replanner.speed_caps(env)  # V0 on a re-planned path
        t = env.team.time_s
        flying = np.array([a in env.agents for a in env.possible_agents])
        arrival = env.team.arrival_times_s
        arrived = np.isfinite(arrival)
        if arrived.any():
            target = float(np.mean(arrival[arrived]))
        else:
            early = t + remaining / np.maximum(v_max + tail, 1.0)
            late = t + remaining / np.maximum(v_min + tail, 1.0)
            target = 0.5 * (early[flying].max() + late[flying].min())
        time_left = np.maximum(target - t, self.config.min_time_to_go_s)
        speed = np.clip(remaining / time_left - tail, v_min, v_max)
        return actions_from_commands(env, n, speed)
