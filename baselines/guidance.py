"""Reference-path following baselines: ``DubinsPolicy`` (the paper's pure static planning) and
``GuidancePolicy`` (a vector-field follower with arrival-time consensus, beyond the paper).

The follower is the vector-field law of Nelson, Barber, McLain & Beard (IEEE T-RO 2007; the
family of the paper's Ref. [23]) on the ground course chi:

    chi_d    = psi_path - chi_inf * (2 / pi) * atan(e / e_scale)     desired course
    dchi/dt  = V_g * kappa_path + k_chi * wrap(chi_d - chi)          curvature feed-forward
    n_z      = V * dchi/dt / g                                       (clipped to n_max)

with e the signed cross-track error (positive left of the path) and kappa_path the
reference curvature (previewed, see ``FollowerGains``). Acting on the ground course makes it
hold the path in wind. Commands are rate-limited, and the last stretch steers the heading.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from baselines.policy import actions_from_commands
from uav_coop_env.atmosphere import GRAVITY_MPS2


@dataclass(frozen=True)
class FollowerGains:
    """Vector-field path follower (values ours; the paper gives none for its Dubins run)."""

    course_gain_per_s: float = 0.8
    """k_chi: course error decays at 0.8 /s, well inside the ~4 rad/s bank loop."""
    approach_angle_deg: float = 60.0
    """chi_inf: course offset far from the path (Nelson et al.: < 90 deg for convergence)."""
    cross_track_scale_m: float = 250.0
    """e_scale: at 250 m off the path the commanded offset is half of chi_inf."""
    max_overload_change: float = 0.25
    """Largest command change per decision step: the smoothness the paper asks of commands
    (Table 3: Dubins 0.28, Dubins-CPSO 0.4)."""
    curvature_preview_s: float = 2.0
    """The curvature feed-forward is the path's mean curvature over +-1 s of flight around
    the UAV, so the rate-limited ramp is centred on each arc/line joint."""
    terminal_distance_m: float = 1500.0
    """In the last 1.5 km the follower compares the *air heading* (not the ground course) with
    the path tangent: the mission asks for the heading at the centre, and in a crosswind the
    course and the heading differ by the crab angle (3.3 deg at 5.7 m/s)."""
    terminal_cross_track_scale_m: float = 2000.0
    """e_scale in that final stretch: a gentle pull back to the path, so that the crosswind
    drift (< 90 m over 15 s at 5.7 m/s) is traded against heading error, not removed."""


class PathFollower:
    """Stateful follower: remembers the last commands to limit their rate."""

    def __init__(self, gains: FollowerGains) -> None:
        self.gains = gains
        self._last: np.ndarray | None = None

    def reset(self) -> None:
        self._last = None

    def overload(self, env: Any) -> np.ndarray:
        """``(N,)`` overload commands (see the module docstring)."""
        g = self.gains
        prog = env.path_progress
        table = env.reference_table
        v = env.airspeeds
        vg = env.ground_velocities
        chi = np.arctan2(vg[:, 1], vg[:, 0])
        speed_g = np.hypot(vg[:, 0], vg[:, 1])
        half = 0.5 * g.curvature_preview_s * speed_g
        offsets = np.linspace(-1.0, 1.0, 9)[:, None] * half
        kappa = np.mean([table.curvature((prog.s + o)[None])[0] for o in offsets], axis=0)
        # Near the slot, steer the air heading (not the ground course) along the path tangent,
        # with a softer cross-track pull: the tangent ends on the slot heading, so the heading
        # at arrival points at the centre whatever the crosswind; the drift it costs is small.
        near = table.lengths[0] - prog.s < g.terminal_distance_m
        psi = env.poses[:, 2]
        scale = np.where(near, g.terminal_cross_track_scale_m, g.cross_track_scale_m)
        chi_d = prog.psi - np.deg2rad(g.approach_angle_deg) * (2 / np.pi) * np.arctan(
            prog.cross / scale)
        heading = np.where(near, psi, chi)
        chi_rate = speed_g * kappa + g.course_gain_per_s * _wrap(chi_d - heading)
        n = v * chi_rate / GRAVITY_MPS2
        n_max = env.limits.max_overload
        n = np.clip(n, -n_max, n_max)
        if self._last is not None:
            n = self._last + np.clip(n - self._last, -g.max_overload_change,
                                     g.max_overload_change)
        self._last = n
        return n


def _wrap(angle: np.ndarray) -> np.ndarray:
    return np.mod(angle + np.pi, 2 * np.pi) - np.pi


@dataclass(frozen=True)
class DubinsConfig:
    """Pure static planning (Sec. 4.2.1's "Dubins" row of Table 3)."""

    speed_mps: float = 100.0
    """Commanded airspeed: V0 (Table 2: initial velocity 100 m/s), constant."""
    follower: FollowerGains = field(default_factory=FollowerGains)


class DubinsPolicy:
    """Fly the static Dubins reference at constant airspeed V0, no timing feedback."""

    name = "dubins"

    def __init__(self, config: DubinsConfig | None = None) -> None:
        self.config = DubinsConfig() if config is None else config
        self.follower = PathFollower(self.config.follower)

    def reset(self, env: Any, seed: int | None = None) -> None:
        del env, seed  # the plan comes with the env
        self.follower.reset()

    def act(self, observations: dict, env: Any) -> dict[str, np.ndarray]:
        n = self.follower.overload(env)
        return actions_from_commands(env, n, np.full(n.shape, self.config.speed_mps))


@dataclass(frozen=True)
class GuidanceConfig:
    """Vector-field follower plus arrival-time consensus."""

    follower: FollowerGains = field(default_factory=FollowerGains)
    min_time_to_go_s: float = 1.0
    """Floor on the time left when computing the speed that arrives on time, s."""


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

    def reset(self, env: Any, seed: int | None = None) -> None:
        del env, seed
        self.follower.reset()

    def act(self, observations: dict, env: Any) -> dict[str, np.ndarray]:
        n = self.follower.overload(env)
        prog = env.path_progress
        lengths = env.reference_table.lengths[0]
        remaining = np.maximum(lengths - prog.s, 0.0)
        w = env.wind_estimate
        tail = w[0] * np.cos(prog.psi) + w[1] * np.sin(prog.psi)  # wind along the path
        v_min, v_max = env.limits.speed_range_mps
        t = env.time_s
        flying = np.array([a in env.agents for a in env.possible_agents])
        arrival = env.arrival_times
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
