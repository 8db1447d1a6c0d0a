"""Reference-path following laws, batched over ``(B, N)``: the nominal command of
``action_mode="residual"`` and the followers of the scripted baselines.

``vector_field_overload`` (the default nominal) is the vector-field law of Nelson, Barber,
McLain & Beard (IEEE T-RO 2007; the family of the paper's Ref. [23]) on the ground course chi:

    chi_d    = psi_path - chi_inf * (2 / pi) * atan(e / e_scale)     desired course
    dchi/dt  = V_g * kappa_path + k_chi * wrap(chi_d - chi)          curvature feed-forward
    n_z      = V * dchi/dt / g                                       (clipped to n_max)

with e the signed cross-track error (positive left of the path) and kappa_path the
reference curvature (previewed, see ``FollowerGains``). Acting on the ground course makes it
hold the path in wind; the last stretch steers the air heading instead (the mission asks for
the heading). Callers limit its rate (``rate_limit``).

``l1_overload``: the L1 guidance law (Park, Deyst & How, 2004; the family of the paper's
Ref. [23] path followers): aim at the point L1 metres further along the path and command the lateral
acceleration ``a = 2 V_g^2 sin(eta) / L1``, where eta is the angle from the ground track to
the aim point. It follows arcs and lines, and because it acts on the ground track it holds the
path in wind. Pure numpy over ``(B, N)`` arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.angles import wrap_to_pi
from uav_coop_env.common.atmosphere import GRAVITY_MPS2
from uav_coop_env.common.config_fields import bounded, check_declared
from uav_coop_env.common.limits import TRIM_OVERLOAD
from uav_coop_env.geometry.reference_table import Projection, ReferenceTable

#: Where the curvature feed-forward samples the path, in units of half the preview
#: (``FollowerGains.curvature_preview_s``): ``(9, 1, 1)``, to broadcast over ``(B, N)``.
_PREVIEW_OFFSETS = np.linspace(-1.0, 1.0, 9)[:, None, None]

#: L1 distance, m: half the smallest turning radius (1 km) tracks its arcs with a small lag
#: and gives a straight-line response damped at 0.707 (the law's property).
L1_DISTANCE_M = 500.0


def l1_overload(table: ReferenceTable, proj: Projection, pos: NDArray[np.float64],
                ground_velocity: NDArray[np.float64], max_overload: float,
                l1_m: float = L1_DISTANCE_M) -> NDArray[np.float64]:
    """Overload command ``(B, N)`` that steers each UAV onto its reference path.

    Args:
        table: the reference paths.
        proj: where each UAV is on them.
        pos: ``(B, N, 2)`` positions, m.
        ground_velocity: ``(B, N, 2)``, m/s.
        max_overload: |n_z| limit.
        l1_m: the L1 look-ahead distance, m.
    """
    aim_x, aim_z, _ = table.point(proj.s + l1_m)
    los = np.arctan2(aim_z - pos[..., 1], aim_x - pos[..., 0])
    track = np.arctan2(ground_velocity[..., 1], ground_velocity[..., 0])
    eta = wrap_to_pi(los - track)
    vg2 = np.sum(ground_velocity * ground_velocity, axis=-1)
    n = 2.0 * vg2 * np.sin(eta) / (GRAVITY_MPS2 * l1_m)
    # Beyond 90 deg off the aim point the law would ease off; turn as hard as allowed instead.
    n = np.where(np.abs(eta) > np.pi / 2, np.sign(eta) * max_overload, n)
    return np.clip(n, -max_overload, max_overload)


@dataclass(frozen=True)
class FollowerGains:
    """Vector-field path follower (values ours; the paper gives none for its Dubins run)."""

    course_gain_per_s: float = bounded(0.8, 0.0, 100.0)
    """k_chi: course error decays at 0.8 /s, well inside the ~4 rad/s bank loop."""
    approach_angle_deg: float = bounded(60.0, 0.0, 90.0, low_open=True)
    """chi_inf: course offset far from the path (Nelson et al.: < 90 deg for convergence)."""
    cross_track_scale_m: float = bounded(250.0, 0.0, 1e6, low_open=True)
    """e_scale: at 250 m off the path the commanded offset is half of chi_inf."""
    max_overload_change: float = bounded(0.25, 0.0, 10.0, low_open=True)
    """Largest command change per decision step: the smoothness the paper asks of commands
    (Table 3: Dubins 0.28, Dubins-CPSO 0.4)."""
    curvature_preview_s: float = bounded(2.0, 0.0, 60.0)
    """The curvature feed-forward is the path's mean curvature over +-1 s of flight around
    the UAV, so the rate-limited ramp is centred on each arc/line joint."""
    terminal_distance_m: float = bounded(1500.0, 0.0, 1e6)
    """In the last 1.5 km the follower compares the *air heading* (not the ground course) with
    the path tangent: the mission asks for the heading at the centre, and in a crosswind the
    course and the heading differ by the crab angle (3.3 deg at 5.7 m/s)."""
    terminal_cross_track_scale_m: float = bounded(2000.0, 0.0, 1e6, low_open=True)
    """e_scale in that final stretch: a gentle pull back to the path, so that the crosswind
    drift (< 90 m over 15 s at 5.7 m/s) is traded against heading error, not removed. Given
    the wind, the drift is flown out in the air mass instead (``terminal_wind_compensation``)
    and this is the scale of the air-frame cross-track error: turbulence moves the UAVs
    +-20-40 m sideways, and a stiffer pull turns each metre into heading error at arrival."""
    terminal_wind_compensation: bool = True
    """Given the mean wind, track the path in the air mass in that final stretch
    (``vector_field_overload``); False: steer the heading and accept the drift."""
    wind_offset_ramp_m: float = bounded(0.0, 0.0, 1e6)
    """With ``terminal_wind_compensation``: 0 holds the air-mass shift (the upwind offset of
    up to 150 m at 10 m/s) at its entry value over the whole path, from the first step on;
    > 0 flies the ground path itself until this far before the final stretch and grows the
    shift to its entry value over that distance (a smoothstep), m. Held from the start, the
    shift is a cross-track error at the start: on a departure leg planned at the tightest radius
    the follower first turns the wrong way to meet it and then cannot catch the leg (a
    collision under ``windy``: a UAV 500 m off its leg 16 s in)."""

    def __post_init__(self) -> None:
        check_declared(self)  # the scales divide and the rate limit must move: both > 0


def vector_field_overload(table: ReferenceTable, proj: Projection,
                          airspeed: NDArray[np.float64], ground_velocity: NDArray[np.float64],
                          heading: NDArray[np.float64], max_overload: float,
                          gains: FollowerGains, wind: NDArray[np.float64] | None = None
                          ) -> NDArray[np.float64]:
    """Overload command ``(B, N)`` of the vector-field follower, before rate limiting.

    In the last ``gains.terminal_distance_m`` the law steers the *air heading* along the path
    tangent, because the mission scores the heading at arrival. Given the mean ``wind`` it
    tracks the path in the air mass: the UAV's air-frame position ``q = p + w tau`` (tau its
    time to go) moves with the air velocity and meets the ground position at arrival, so
    holding ``q`` on the path with the heading on the tangent arrives at the slot on the slot
    heading whatever the crosswind (the cross-track error of ``q`` is ``e + tau w . n``, n
    the path's left normal). Before the stretch the shift is held at its entry value, so the
    UAV flies the ground path offset upwind by the drift to come and the switch to the air
    heading injects no cross-track error. Without ``wind`` the crosswind drift of that
    stretch is left uncorrected (``terminal_cross_track_scale_m`` only pulls gently). The
    near-misses this removes: under ``windy`` (wind to 10 m/s) UAVs drifted past their slot
    100-154 m off, beyond the 100 m capture radius.

    Args:
        table: the reference paths.
        proj: where each UAV is on them.
        airspeed: ``(B, N)`` m/s.
        ground_velocity: ``(B, N, 2)`` m/s.
        heading: ``(B, N)`` air-relative heading psi, rad.
        max_overload: |n_z| limit.
        gains: the law's constants.
        wind: mean wind (w_x, w_z), m/s, broadcastable to ``(B, N, 2)``; None: not known.
    """
    chi = np.arctan2(ground_velocity[..., 1], ground_velocity[..., 0])
    speed_g = np.hypot(ground_velocity[..., 0], ground_velocity[..., 1])
    remaining = table.lengths - proj.s
    near = remaining < gains.terminal_distance_m
    s_ref, psi_ref, cross = proj.s, proj.psi, proj.cross
    along_speed = speed_g  # the curvature feed-forward's speed: ground, or air in the air mass
    if wind is not None and gains.terminal_wind_compensation:
        # The air-frame position q = p + w tau, its foot on the path and its cross-track
        # error, to first order (tau w is <= 150 m against arcs of >= 1 km). Before the final
        # stretch tau is held at its entry value, so the UAV already flies the upwind-offset
        # ground path and the switch to the air heading injects no error.
        w = np.broadcast_to(wind, ground_velocity.shape)
        time_to_go = (np.clip(remaining, 0.0, gains.terminal_distance_m)
                      / np.maximum(speed_g, 1.0))
        if gains.wind_offset_ramp_m > 0.0:
            # A smoothstep: the shift starts and ends its growth at zero rate, so that the
            # follower has caught up with it when it enters the final stretch.
            x = np.clip((gains.terminal_distance_m + gains.wind_offset_ramp_m - remaining)
                        / gains.wind_offset_ramp_m, 0.0, 1.0)
            time_to_go = time_to_go * x * x * (3.0 - 2.0 * x)
        c, sn = np.cos(proj.psi), np.sin(proj.psi)
        s_ref = proj.s + time_to_go * (w[..., 0] * c + w[..., 1] * sn)
        cross = proj.cross + time_to_go * (w[..., 1] * c - w[..., 0] * sn)
        psi_ref = proj.psi + wrap_to_pi(table.point(s_ref)[2] - table.point(proj.s)[2])
        along_speed = np.where(near, airspeed, speed_g)
    half = 0.5 * gains.curvature_preview_s * speed_g
    kappa = np.mean(table.curvature(s_ref + _PREVIEW_OFFSETS * half), axis=0)
    scale = np.where(near, gains.terminal_cross_track_scale_m, gains.cross_track_scale_m)
    chi_d = psi_ref - np.deg2rad(gains.approach_angle_deg) * (2 / np.pi) * np.arctan(
        cross / scale)
    # Near the slot, steer the air heading (not the ground course) along the path tangent:
    # the tangent ends on the slot heading, so the heading at arrival points at the centre.
    steered = np.where(near, heading, chi)
    chi_rate = along_speed * kappa + gains.course_gain_per_s * wrap_to_pi(chi_d - steered)
    return np.clip(airspeed * chi_rate / GRAVITY_MPS2, -max_overload, max_overload)


def rate_limit(command: NDArray[np.float64], last: NDArray[np.float64] | None,
               max_change: float) -> NDArray[np.float64]:
    """``command`` moved at most ``max_change`` from ``last``. ``last`` None means the
    episode's first step: the previous command is then the trim command of level flight
    (``common.limits.TRIM_OVERLOAD``), so a controller ramps onto its first arc like onto any
    other."""
    previous = np.full_like(command, TRIM_OVERLOAD) if last is None else last
    return previous + np.clip(command - previous, -max_change, max_change)
