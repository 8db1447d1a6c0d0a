"""Compiled 6-DOF step: Eq. (1) (and Eq. (2) in level flight), actuators, autopilot, and the
integrator (RK4, Heun's second-order method, or the two-step Adams-Bashforth method:
``SixDofConfig.integrator``).

Everything here works on one body at a time inside a loop over all B*N bodies, so numba
keeps the state in registers; the parameter vector is built from the frozen dataclasses by
``six_dof.pack_parameters`` (the dataclasses are the one source of every number).

Equations (paper Eq. (1), signs restored from the standard form of the trajectory-frame
equations, e.g. Qian, "Missile Flight Dynamics"; the text extraction lost the minus signs):

    m dV/dt            = P cos a cos b - X - m g sin th                      - m w'.x_t
    m V dth/dt         = P (sin a cos gV + cos a sin b sin gV) + Y cos gV - Z sin gV
                         - m g cos th                                        - m w'.y_t
    -m V cos th dpV/dt = P (sin a sin gV - cos a sin b cos gV) + Y sin gV + Z cos gV
                                                                             - m w'.z_t
    J_x dwx/dt + (J_z - J_y) wz wy = M_x   (and cyclic)
    dvartheta/dt = wy sin g + wz cos g
    dpsi/dt      = (wy cos g - wz sin g) / cos vartheta
    dgamma/dt    = wx - tan vartheta (wy cos g - wz sin g)

with alpha, beta and gamma_V from the angle relations of Eq. (1). Eq. (2) (level flight) sets
dth/dt = 0 and dy/dt = 0. V, theta and psi_V are relative to the air; the ``- m w'`` terms are
the inertial force of a time-varying wind (turbulence, gusts): a constant wind only moves the
ground track (dx/dt = V cos th cos pV + w_x, dz/dt = V cos th sin pV + w_z in plane axes).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from uav_coop_env.common.angles import rotate_unit
from uav_coop_env.common.atmosphere import GRAVITY_MPS2, isa_density_jit
from uav_coop_env.plants.layout import SIX_DOF_INTEGRATED, SixDof

G = GRAVITY_MPS2
NX = SIX_DOF_INTEGRATED

# State columns as plain ints (compile-time constants for numba).
X, ALT, Z, V, TH, PV, PITCH, YAW, ROLL, WX, WY, WZ, DX, DY, DZ, P, ALT_REF, N_Z, ALPHA, BETA = (
    int(c) for c in SixDof)

# Parameter vector layout (see six_dof.pack_parameters).
PARAM_NAMES = (
    "mass", "S", "L", "Jx", "Jy", "Jz", "max_thrust",
    "cl0", "cl_alpha", "cl_dz", "alpha_lin", "alpha_stall", "cd0", "k_ind",
    "cz_beta", "cz_dy", "mx_beta", "mx_dx", "mx_p", "my_beta", "my_dy", "my_r",
    "mz0", "mz_alpha", "mz_dz", "mz_q",
    "tau_fin", "fin_rate", "max_aileron", "max_rudder", "max_elevator", "tau_thrust",
    "roll_w", "roll_z", "pitch_w", "pitch_z", "yaw_w", "yaw_z", "speed_gain",
    "alt_gain", "alt_rate_gain", "max_bank", "max_alpha", "n_max", "v_min", "v_max",
    "level", "integrator", "autopilot_substeps",
)
(I_MASS, I_S, I_L, I_JX, I_JY, I_JZ, I_PMAX, I_CL0, I_CLA, I_CLD, I_ALIN, I_ASTALL, I_CD0,
 I_K, I_CZB, I_CZD, I_MXB, I_MXD, I_MXP, I_MYB, I_MYD, I_MYR, I_MZ0, I_MZA, I_MZD, I_MZQ,
 I_TAUF, I_FRATE, I_DXMAX, I_DYMAX, I_DZMAX, I_TAUP, I_RW, I_RZ, I_PW, I_PZ, I_YW, I_YZ,
 I_KV, I_KH, I_KHD, I_BANK, I_AMAX, I_NMAX, I_VMIN, I_VMAX, I_LEVEL, I_INTEGRATOR,
 I_AP_EVERY) = range(
    len(PARAM_NAMES))
# What rigid_body hands the autopilot (state-dependent quantities it would otherwise recompute).
(F_ALPHA, F_BETA, F_SA, F_CA, F_CB, F_SGV, F_CGV, F_CTH, F_STH, F_CP, F_SP, F_CG, F_SG, F_QS,
 F_DRAG) = range(15)
N_FLOW = 15
#: Integrator codes (``p[I_INTEGRATOR]``), in the order of ``six_dof.INTEGRATORS``.
RK4, HEUN, AB2 = 0, 1, 2


@njit(cache=True, fastmath=True, inline="always")
def effective_alpha(alpha, a_lin, a_stall):
    """Alpha seen by the lift curve: linear to a_lin, then bending smoothly (C^1) toward
    a_stall, which it never exceeds (soft stall)."""
    mag = abs(alpha)
    if mag <= a_lin:
        return alpha
    return bent_alpha(alpha, a_lin, a_stall, math.exp(-(mag - a_lin) / (a_stall - a_lin)))


@njit(cache=True, fastmath=True, inline="always")
def bent_alpha(alpha, a_lin, a_stall, decay):
    """``effective_alpha`` beyond a_lin, given ``decay`` = exp(-(|alpha| - a_lin) /
    (a_stall - a_lin))."""
    eff = a_lin + (a_stall - a_lin) * (1.0 - decay)
    return eff if alpha > 0 else -eff


@njit(cache=True, fastmath=True, inline="always")
def flow_ratios(cth, sth, cp, sp, cg, sg, cd, sd):
    """The sines and cosines of alpha, beta and gamma_V, ``(sa, ca, sb, cb, sgv, cgv)``
    (angle relations of Eq. (1)), from the cosines and sines of theta, pitch, roll and
    (yaw - psi_V)."""
    sb = min(1.0, max(-1.0, cth * (cg * sd + sp * sg * cd) - sth * cp * sg))
    cb = math.sqrt(1.0 - sb * sb)
    sa = min(1.0, max(-1.0, (cth * (sp * cg * cd - sg * sd) - sth * cp * cg) / cb))
    ca = math.sqrt(1.0 - sa * sa)
    sgv = min(1.0, max(-1.0, (ca * sb * sp - sa * sb * cg * cp + cb * sg * cp) / cth))
    cgv = math.sqrt(1.0 - sgv * sgv)
    return sa, ca, sb, cb, sgv, cgv


@njit(cache=True, fastmath=True, inline="always")
def flow_trig(cth, sth, cp, sp, cg, sg, cd, sd):
    """alpha, beta and the sines/cosines of alpha, beta, gamma_V (``flow_ratios``).

    Inputs are cos/sin of theta, pitch, roll and (yaw - psi_V); taking them precomputed lets
    the derivative evaluate each trigonometric function once.
    """
    sa, ca, sb, cb, sgv, cgv = flow_ratios(cth, sth, cp, sp, cg, sg, cd, sd)
    return math.asin(sa), math.asin(sb), sa, ca, sb, cb, sgv, cgv


@njit(cache=True, fastmath=True)
def flow_angles(th, pv, pitch, yaw, roll):
    """alpha, beta, gamma_V (rad) from the attitude and path angles."""
    d = yaw - pv
    alpha, beta, _, _, _, _, sgv, cgv = flow_trig(
        math.cos(th), math.sin(th), math.cos(pitch), math.sin(pitch), math.cos(roll),
        math.sin(roll), math.cos(d), math.sin(d))
    return alpha, beta, math.atan2(sgv, cgv)


@njit(cache=True, fastmath=True, inline="always")
def aero_coefficients(alpha, eff_alpha, beta, p, q_bar_x, q_bar_y, q_bar_z, dx, dy, dz):
    """Lift, side, drag and moment coefficients (see aero.AeroModel); ``eff_alpha`` is
    ``effective_alpha(alpha, ...)``."""
    cl = p[I_CL0] + p[I_CLA] * eff_alpha + p[I_CLD] * dz
    cz = p[I_CZB] * beta + p[I_CZD] * dy
    cd = p[I_CD0] + p[I_K] * (cl * cl + cz * cz)
    mx = p[I_MXB] * beta + p[I_MXD] * dx + p[I_MXP] * q_bar_x
    my = p[I_MYB] * beta + p[I_MYD] * dy + p[I_MYR] * q_bar_y
    mz = p[I_MZ0] + p[I_MZA] * alpha + p[I_MZD] * dz + p[I_MZQ] * q_bar_z
    return cl, cz, cd, mx, my, mz


@njit(cache=True, fastmath=True, inline="always")
def rigid_body(y, wind, wind_rate, rho, p, out, flow, cth, sth):
    """Rigid-body part of the derivative (columns X .. OMEGA_Z) into ``out``.

    Args:
        y: state row.
        wind: (w_x, w_z, w_up) at this instant, m/s (plane axes).
        wind_rate: its rate, m/s^2.
        rho: air density, kg/m^3 (the caller evaluates it once per decision step: the
            altitude changes by metres within one, density by < 0.1 %).
        p: parameter vector.
        out: receives the derivative (columns X .. OMEGA_Z).
        flow: receives what the autopilot needs at ``y`` (see the ``F_*`` indices), so it
            does not evaluate the trigonometry again.
        cth: cos of ``y[TH]`` (``path_angle_trig``).
        sth: sin of ``y[TH]``.
    """
    rigid_body_at(y, wind, wind_rate, rho, p, out, flow, cth, sth, attitude_trig(y))


@njit(cache=True, fastmath=True, inline="always")
def attitude_trig(y):
    """``(cos, sin)`` of psi_V, pitch, roll and yaw - psi_V at state row ``y``, as the tuple
    ``rigid_body_at`` takes."""
    pv = y[PV]
    d = y[YAW] - pv
    return (math.cos(pv), math.sin(pv), math.cos(y[PITCH]), math.sin(y[PITCH]),
            math.cos(y[ROLL]), math.sin(y[ROLL]), math.cos(d), math.sin(d))


@njit(cache=True, fastmath=True, inline="always")
def rigid_body_at(y, wind, wind_rate, rho, p, out, flow, cth, sth, trig):
    """``rigid_body`` with the cosines and sines of the angles given: ``trig`` =
    ``attitude_trig(y)`` (cos, sin of psi_V, pitch, roll, yaw - psi_V), or the same carried
    along by the angles' increments (``turn_trig``)."""
    _, _, cp, sp, cg, sg, cd, sd = trig
    alpha, beta, sa, ca, sb, cb, sgv, cgv = flow_trig(cth, sth, cp, sp, cg, sg, cd, sd)
    eff_alpha = effective_alpha(alpha, p[I_ALIN], p[I_ASTALL])
    rates, qs, drag = rigid_body_rates(y, wind, wind_rate, rho, p, cth, sth, trig, alpha,
                                       eff_alpha, beta, sa, ca, sb, cb, sgv, cgv)
    (out[X], out[ALT], out[Z], out[V], out[TH], out[PV], out[PITCH], out[YAW], out[ROLL],
     out[WX], out[WY], out[WZ]) = rates
    flow[F_ALPHA], flow[F_BETA], flow[F_SA], flow[F_CA], flow[F_CB] = alpha, beta, sa, ca, cb
    flow[F_SGV], flow[F_CGV], flow[F_CTH], flow[F_STH] = sgv, cgv, cth, sth
    flow[F_CP], flow[F_SP], flow[F_CG], flow[F_SG] = trig[2], trig[3], trig[4], trig[5]
    flow[F_QS], flow[F_DRAG] = qs, drag


@njit(cache=True, fastmath=True, inline="always")
def rigid_body_rates(y, wind, wind_rate, rho, p, cth, sth, trig, alpha, eff_alpha, beta, sa,
                     ca, sb, cb, sgv, cgv):
    """The rigid body's rates, columns X .. OMEGA_Z of the derivative as a tuple, then q S
    and the drag (N), given the flow angles, ``effective_alpha`` and the angles' cosines and
    sines: the arithmetic of Eq. (1), shared by ``rigid_body_at`` and the lane kernel
    (``_six_dof_lanes``), which take the transcendental functions in their own ways. ``y``,
    ``wind`` and ``wind_rate`` are anything indexed like a state row and 3-vectors (arrays
    or tuples)."""
    vel = y[V]
    cpv, spv, cp, sp, cg, sg, _, _ = trig
    qs = 0.5 * rho * vel * vel * p[I_S]
    qsl = qs * p[I_L]
    lv = p[I_L] / vel
    cl, cz, cd, mx, my, mz = aero_coefficients(alpha, eff_alpha, beta, p, y[WX] * lv,
                                               y[WY] * lv, y[WZ] * lv, y[DX], y[DY], y[DZ])
    lift, side, drag = cl * qs, cz * qs, cd * qs
    m = p[I_MASS]
    thrust = y[P]
    # Wind acceleration in the paper's ground axes (x, y up, z = -plane z), then trajectory
    # axes: x_t = (cth cpv, sth, -cth spv), y_t = (-sth cpv, cth, sth spv), z_t = (spv, 0, cpv).
    ax, ay, az = wind_rate[0], wind_rate[2], -wind_rate[1]
    w_xt = ax * cth * cpv + ay * sth - az * cth * spv
    w_yt = -ax * sth * cpv + ay * cth + az * sth * spv
    w_zt = ax * spv + az * cpv
    f_xt = thrust * ca * cb - drag - m * G * sth - m * w_xt
    f_yt = (thrust * (sa * cgv + ca * sb * sgv) + lift * cgv - side * sgv - m * G * cth
            - m * w_yt)
    f_zt = thrust * (sa * sgv - ca * sb * cgv) + lift * sgv + side * cgv - m * w_zt
    level = p[I_LEVEL] > 0.5
    jx, jy, jz = p[I_JX], p[I_JY], p[I_JZ]
    wx, wy, wz = y[WX], y[WY], y[WZ]
    yaw_part = wy * cg - wz * sg
    return ((vel * cth * cpv + wind[0],                               # X
             0.0 if level else vel * sth + wind[2],                   # ALT
             vel * cth * spv + wind[1],                               # Z
             f_xt / m,                                                # V
             0.0 if level else f_yt / (m * vel),                      # TH
             -f_zt / (m * vel * cth),                                 # PV
             wy * sg + wz * cg,                                       # PITCH
             yaw_part / cp,                                           # YAW
             wx - sp / cp * yaw_part,                                 # ROLL
             (mx * qsl - (jz - jy) * wz * wy) / jx,                   # WX
             (my * qsl - (jx - jz) * wx * wz) / jy,                   # WY
             (mz * qsl - (jy - jx) * wy * wx) / jz),                  # WZ
            qs, drag)


@njit(cache=True, fastmath=True, inline="always")
def path_angle_trig(y, level, cth0, sth0):
    """The cosine and sine of the path angle theta at state row ``y``. In level flight (Eq. (2))
    theta does not change (d theta/dt = 0), so ``cth0``, ``sth0``, taken once at the step's
    start, are the values, and two of the derivative's trigonometric functions are saved."""
    if level:
        return cth0, sth0
    return math.cos(y[TH]), math.sin(y[TH])


@njit(cache=True, fastmath=True, inline="always")
def actuator_rates(y, u, p, out):
    """Fin servos (first-order lag with a rate limit) and throttle (first-order lag), into
    ``out``."""
    out[DX], out[DY], out[DZ], out[P] = actuator_terms(y, u, p)


@njit(cache=True, fastmath=True, inline="always")
def actuator_terms(y, u, p):
    """``actuator_rates`` as the tuple (d DX, d DY, d DZ, d P)/dt (``u``: an array or a
    tuple of the four commands)."""
    tau, rate = p[I_TAUF], p[I_FRATE]
    return (min(rate, max(-rate, (u[0] - y[DX]) / tau)),
            min(rate, max(-rate, (u[1] - y[DY]) / tau)),
            min(rate, max(-rate, (u[2] - y[DZ]) / tau)),
            (u[3] - y[P]) / p[I_TAUP])


@njit(cache=True, fastmath=True, inline="always")
def derivatives(y, u, wind, wind_rate, rho, p, out, flow, cth, sth):
    """Time derivative of the integrated state ``y[:NX]`` into ``out`` (u: the four
    actuator commands, already limited); ``flow``, ``cth`` and ``sth`` as in
    ``rigid_body``."""
    rigid_body(y, wind, wind_rate, rho, p, out, flow, cth, sth)
    actuator_rates(y, u, p, out)


@njit(cache=True, fastmath=True, inline="always")
def _loop_gains(z_a, m_a, m_q, m_d, omega, zeta):
    """Gains (K_x, K_rate) placing a short-period-like loop at (omega, zeta).

    Plant: x' = r - z_a x, r' = m_a x + m_q r + m_d d, law d = -K_x x - K_rate r. The closed
    loop's characteristic polynomial s^2 + (z_a - m_q') s + (-z_a m_q' - m_a') with
    m_q' = m_q - m_d K_rate, m_a' = m_a - m_d K_x is matched to s^2 + 2 zeta omega s + omega^2.
    """
    mq_new = z_a - 2.0 * zeta * omega
    ma_new = -z_a * mq_new - omega * omega
    return (m_a - ma_new) / m_d, (m_q - mq_new) / m_d


@njit(cache=True, fastmath=True, inline="always")
def turn_demand(n_cmd, n_v, max_bank):
    """The velocity bank angle (within +-``max_bank``) and the total load factor that give
    the horizontal overload ``n_cmd`` with the vertical ``n_v`` (bank-to-turn)."""
    bank = -math.atan2(n_cmd, n_v)
    return min(max_bank, max(-max_bank, bank)), math.sqrt(n_cmd * n_cmd + n_v * n_v)


@njit(cache=True, fastmath=True, inline="always")
def autopilot(y, flow, n_cmd, v_cmd, p, u, level_bank, level_n_total):
    """``autopilot_commands`` into ``u``."""
    u[0], u[1], u[2], u[3] = autopilot_commands(
        y, flow, n_cmd, v_cmd, p, p[I_LEVEL] > 0.5, level_bank, level_n_total,
        math.atan2(flow[F_SGV], flow[F_CGV]))


@njit(cache=True, fastmath=True, inline="always")
def autopilot_commands(y, flow, n_cmd, v_cmd, p, level, level_bank, level_n_total, gv):
    """Inner loops: (horizontal overload, airspeed) commands -> fin and thrust commands,
    the tuple (aileron, rudder, elevator, thrust), each within its limit.

    Bank-to-turn: the overload is produced by banking the lift vector to
    gamma_V = -atan2(n_h, n_v) (negative bank turns toward increasing psi) with total load
    sqrt(n_h^2 + n_v^2); alpha is commanded by inverting the lift model; sideslip is driven to
    zero by the rudder. Each loop is model-based: feed-forward deflection that trims the
    coordinated-turn rates, plus feedback with gains scheduled on dynamic pressure so the
    closed loops keep the bandwidths and damping set in ``AutopilotGains``. Speed: the
    autothrottle cancels drag and gravity and adds ``speed_gain * (V_cmd - V)``. In the full
    mode n_v comes from an altitude-hold loop; in level flight n_v = 1.

    ``flow`` holds the flow angles, their trigonometry, q S and drag at ``y`` (from
    ``rigid_body``); ``level_bank``, ``level_n_total`` are ``turn_demand(n_cmd, 1, max
    bank)``, what level flight always needs (the caller takes them once per step).
    """
    vel = y[V]
    alpha, beta = flow[F_ALPHA], flow[F_BETA]
    sa, ca = flow[F_SA], flow[F_CA]
    qs = flow[F_QS]
    qsl = qs * p[I_L]
    lv = p[I_L] / vel
    m = p[I_MASS]
    if level:  # n_v = 1: the caller's once-per-step bank and total load
        bank, n_total = level_bank, level_n_total
    else:
        climb = vel * flow[F_STH]
        n_v = flow[F_CTH] + (p[I_KH] * (y[ALT_REF] - y[ALT]) - p[I_KHD] * climb) / G
        bank, n_total = turn_demand(n_cmd, min(2.0, max(0.3, n_v)), p[I_BANK])
    # Body rates of the coordinated turn (turn rate about the vertical, commanded).
    turn = G * n_cmd / vel
    cp, sp, cg, sg = flow[F_CP], flow[F_SP], flow[F_CG], flow[F_SG]
    wx_ref, wy_ref, wz_ref = turn * sp, turn * cp * cg, -turn * cp * sg
    # Moments that hold those rates steady against the gyroscopic coupling (omega x J omega),
    # as coefficients; each loop's feed-forward deflection supplies them.
    jx, jy, jz = p[I_JX], p[I_JY], p[I_JZ]
    gyro_x = (jz - jy) * wz_ref * wy_ref / qsl
    gyro_y = (jx - jz) * wx_ref * wz_ref / qsl
    gyro_z = (jy - jx) * wy_ref * wx_ref / qsl
    # Pitch: alpha for the total load (lift model inverted with the elevator that trims it).
    thrust = y[P]
    cl_req = (n_total * m * G - thrust * sa) / qs
    dz_bias = (gyro_z - p[I_MZ0] - p[I_MZQ] * wz_ref * lv) / p[I_MZD]
    dz_slope = -p[I_MZA] / p[I_MZD]
    alpha_cmd = (cl_req - p[I_CL0] - p[I_CLD] * dz_bias) / (p[I_CLA] + p[I_CLD] * dz_slope)
    alpha_cmd = min(p[I_AMAX], max(-p[I_AMAX], alpha_cmd))
    z_a = 0.0 if level else qs * p[I_CLA] / (m * vel)
    k_a, k_q = _loop_gains(z_a, qsl * p[I_MZA] / p[I_JZ], qsl * p[I_MZQ] * lv / p[I_JZ],
                           qsl * p[I_MZD] / p[I_JZ], p[I_PW], p[I_PZ])
    elevator = (dz_bias + dz_slope * alpha_cmd + k_a * (alpha_cmd - alpha)
                - k_q * (y[WZ] - wz_ref))
    # Yaw: sideslip to zero, yaw rate to the coordinated-turn rate.
    y_b = -qs * p[I_CZB] / (m * vel)
    k_b, k_r = _loop_gains(y_b, qsl * p[I_MYB] / p[I_JY], qsl * p[I_MYR] * lv / p[I_JY],
                           qsl * p[I_MYD] / p[I_JY], p[I_YW], p[I_YZ])
    # Roll about the velocity vector, not the body axis: at angle of attack alpha that needs
    # a body yaw rate of -omega_x tan(alpha), else rolling in trades alpha for sideslip.
    wy_roll = -y[WX] * sa / ca
    rudder = ((gyro_y - p[I_MYR] * wy_ref * lv) / p[I_MYD] - k_b * beta
              - k_r * (y[WY] - wy_ref - wy_roll))
    # Roll: velocity bank angle to the command (second-order loop on gamma_V).
    b_x = qsl * p[I_MXD] / p[I_JX]
    a_x = -qsl * p[I_MXP] * lv / p[I_JX]
    k_g = p[I_RW] * p[I_RW] / b_x
    k_p = (2.0 * p[I_RZ] * p[I_RW] - a_x) / b_x
    aileron = ((gyro_x - p[I_MXP] * wx_ref * lv) / p[I_MXD] + k_g * (bank - gv)
               - k_p * (y[WX] - wx_ref))
    # Speed: thrust = drag + gravity along the path + m * K_V * (V_cmd - V).
    thrust_cmd = (flow[F_DRAG] + m * G * flow[F_STH] + m * p[I_KV] * (v_cmd - vel)) / (
        ca * flow[F_CB])
    return (min(p[I_DXMAX], max(-p[I_DXMAX], aileron)),
            min(p[I_DYMAX], max(-p[I_DYMAX], rudder)),
            min(p[I_DZMAX], max(-p[I_DZMAX], elevator)),
            min(p[I_PMAX], max(0.0, thrust_cmd)))


@njit(cache=True, fastmath=True, inline="always")
def turn_trig(trig, turn_pv, turn_pitch, turn_roll, turn_d):
    """``attitude_trig``'s tuple after psi_V, pitch, roll and yaw - psi_V turned by the given
    increments (rad): each (cos, sin) pair rotated (``angles.rotate_unit``: a series below
    0.3 rad, round-off close), instead of eight trigonometric calls."""
    cpv, spv, cp, sp, cg, sg, cd, sd = trig
    cpv, spv = rotate_unit(cpv, spv, turn_pv)
    cp, sp = rotate_unit(cp, sp, turn_pitch)
    cg, sg = rotate_unit(cg, sg, turn_roll)
    cd, sd = rotate_unit(cd, sd, turn_d)
    return cpv, spv, cp, sp, cg, sg, cd, sd


@njit(cache=True, fastmath=True, inline="always")
def slope_at(y, yt, k_from, step, t_at, m, wind, wind_rate, u, rho, p, k_out, flow, w, level,
             cth0, sth0):
    """One stage of the integrator for body ``m``: ``k_out`` = the derivative at
    ``yt = y + step * k_from`` and time ``t_at`` s into the decision step (the wind ``w``
    ramped to then), the autopilot's output ``u`` held."""
    for j in range(NX):
        yt[j] = y[j] + step * k_from[j]
    for j in range(3):
        w[j] = wind[m, j] + wind_rate[m, j] * t_at
    cth, sth = path_angle_trig(yt, level, cth0, sth0)
    derivatives(yt, u, w, wind_rate[m], rho, p, k_out, flow, cth, sth)


@njit(cache=True, fastmath=True)
def step_bodies(state, command, wind, wind_rate, bias, p, n_sub, h, out):
    """Advance every body one decision step of ``n_sub`` substeps of ``h`` seconds by the
    integrator ``p[I_INTEGRATOR]``: RK4; Heun's method (the explicit trapezoid: two
    derivative evaluations a substep instead of four); or the two-step Adams-Bashforth method
    (AB2: y += h (3/2 f_i - 1/2 f_(i-1)), one evaluation a substep, the first substep a Heun
    step since it has no previous slope; the servos' and throttle's part of f_(i-1) is taken
    at the autopilot output now held, so the extrapolation does not run across the jump of
    that output; the cosines and sines of the attitude angles are carried from substep to
    substep by rotating them through each increment, so its evaluations take no
    trigonometric call for them). The digital autopilot samples the state at the start of
    every ``p[I_AP_EVERY]``-th substep (every one by default) and holds its output until the
    next sample, in every case; ``n_sub`` must be a whole multiple of that.

    Args:
        state: ``(M, NS)`` states (SixDof layout).
        command: ``(M, 2)`` (n_z, V) commands, finite.
        wind: ``(M, 3)`` plane-axis wind at the step start, m/s.
        wind_rate: ``(M, 3)`` its (constant) rate over the step, m/s^2.
        bias: ``(M,)`` actuator overload bias b.
        p: parameter vector.
        n_sub: substeps per decision step.
        h: substep, s.
        out: ``(M, NS)`` receives the new states.
    """
    nx = NX
    y = np.empty(state.shape[1])  # whole row: the autopilot reads ALT_REF too
    yt = np.empty(state.shape[1])
    k1 = np.empty(nx)
    k2 = np.empty(nx)
    k3 = np.empty(nx)
    k4 = np.empty(nx)
    u = np.empty(4)
    w = np.empty(3)
    kp = np.empty(nx)  # AB2: the previous substep's slope
    y_prev = np.empty(state.shape[1])  # AB2: the previous substep's state
    flow = np.empty(N_FLOW)
    level = p[I_LEVEL] > 0.5
    integrator = int(p[I_INTEGRATOR])
    autopilot_every = int(p[I_AP_EVERY])
    for m in range(state.shape[0]):
        for j in range(state.shape[1]):
            y[j] = state[m, j]
            yt[j] = state[m, j]
        # Table 2 limits on the command, then the actuator bias of Sec. 4.1.
        n_cmd = min(p[I_NMAX], max(-p[I_NMAX], command[m, 0])) * (1.0 + bias[m])
        v_cmd = min(p[I_VMAX], max(p[I_VMIN], command[m, 1]))
        rho = isa_density_jit(y[ALT])
        cth0, sth0 = math.cos(y[TH]), math.sin(y[TH])
        level_bank, level_n_total = turn_demand(n_cmd, 1.0, p[I_BANK])
        t = 0.0
        trig = attitude_trig(y)
        for i in range(n_sub):
            for j in range(3):
                w[j] = wind[m, j] + wind_rate[m, j] * t
            # The digital autopilot samples the state and holds its output; it reuses the
            # first stage's trigonometry (same state).
            cth, sth = path_angle_trig(y, level, cth0, sth0)
            if i > 0 and (integrator != AB2 or i == 1):  # AB2 carries them from then on
                trig = attitude_trig(y)
            rigid_body_at(y, w, wind_rate[m], rho, p, k1, flow, cth, sth, trig)
            if i % autopilot_every == 0:
                autopilot(y, flow, n_cmd, v_cmd, p, u, level_bank, level_n_total)
            actuator_rates(y, u, p, k1)
            if integrator == AB2 and i > 0:
                actuator_rates(y_prev, u, p, kp)  # the previous slope under the input held now
                turn_pv = h * (1.5 * k1[PV] - 0.5 * kp[PV])
                turn_yaw = h * (1.5 * k1[YAW] - 0.5 * kp[YAW])
                trig = turn_trig(trig, turn_pv, h * (1.5 * k1[PITCH] - 0.5 * kp[PITCH]),
                                 h * (1.5 * k1[ROLL] - 0.5 * kp[ROLL]), turn_yaw - turn_pv)
                for j in range(nx):
                    y_prev[j] = y[j]
                    y[j] += h * (1.5 * k1[j] - 0.5 * kp[j])
                    kp[j] = k1[j]
            elif integrator != RK4:  # Heun (and AB2's first substep): the explicit trapezoid,
                # the slope at the Euler predictor averaged with the slope at the start
                slope_at(y, yt, k1, h, t + h, m, wind, wind_rate, u, rho, p, k2, flow, w,
                         level, cth0, sth0)
                if integrator == AB2:  # what its next substep extrapolates from
                    for j in range(nx):
                        y_prev[j] = y[j]
                        kp[j] = k1[j]
                for j in range(nx):
                    y[j] += 0.5 * h * (k1[j] + k2[j])
            else:  # RK4
                slope_at(y, yt, k1, 0.5 * h, t + 0.5 * h, m, wind, wind_rate, u, rho, p, k2,
                         flow, w, level, cth0, sth0)
                slope_at(y, yt, k2, 0.5 * h, t + 0.5 * h, m, wind, wind_rate, u, rho, p, k3,
                         flow, w, level, cth0, sth0)
                slope_at(y, yt, k3, h, t + h, m, wind, wind_rate, u, rho, p, k4, flow, w,
                         level, cth0, sth0)
                for j in range(nx):
                    y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            t += h
        for j in range(nx):
            out[m, j] = y[j]
        out[m, ALT_REF] = state[m, ALT_REF]
        # Outputs: executed overload and flow angles at the end of the step.
        cth, sth = path_angle_trig(y, level, cth0, sth0)
        rigid_body(y, w, wind_rate[m], rho, p, k1, flow, cth, sth)
        out[m, N_Z] = y[V] * flow[F_CTH] * k1[PV] / G
        out[m, ALPHA] = flow[F_ALPHA]
        out[m, BETA] = flow[F_BETA]
