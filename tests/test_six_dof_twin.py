"""Numpy twin of the compiled 6-DOF kernel (``plants/_six_dof_kernel.py``).

The twin writes the rigid-body part of Eq. (1) in vector form: the body axes from the
attitude's direction-cosine matrix, alpha and beta from the air velocity seen in body axes,
the lift direction as the normal to the velocity in the body's symmetry plane, and every force
projected on the trajectory axes by dot products. The kernel instead uses the closed-form
angle relations and force components of Eq. (1); the two meet only in the physics. The
integrator (RK4 or Heun's method, with the autopilot sampled once per substep and held, the
wind ramped over the step) is written again in numpy around the kernel's own autopilot law,
so a step of the twin and of the kernel must agree too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env.common.atmosphere import GRAVITY_MPS2 as G
from uav_coop_env.common.atmosphere import isa_density
from uav_coop_env.plants import _six_dof_kernel as k
from uav_coop_env.plants.six_dof import KERNELS, SixDofConfig, SixDofPlant


def _unit_rows(*components):
    return np.stack(components, axis=-1)


def _body_axes(pitch, yaw, roll):
    """Body x, y, z axes in the ground axes (x, y up, z), each ``(M, 3)``: the rows of the
    ground-to-body direction-cosine matrix for yaw, then pitch, then roll."""
    cp, sp, cy, sy, cg, sg = (np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw),
                              np.cos(roll), np.sin(roll))
    xb = _unit_rows(cp * cy, sp, -cp * sy)
    yb = _unit_rows(-sp * cy * cg + sy * sg, cp * cg, sp * sy * cg + cy * sg)
    zb = np.cross(xb, yb)
    return xb, yb, zb


def _trajectory_axes(th, pv):
    xt = _unit_rows(np.cos(th) * np.cos(pv), np.sin(th), -np.cos(th) * np.sin(pv))
    yt = _unit_rows(-np.sin(th) * np.cos(pv), np.cos(th), np.sin(th) * np.sin(pv))
    zt = np.cross(xt, yt)
    return xt, yt, zt


def _dot(a, b):
    return np.einsum("mi,mi->m", a, b)


def _soft_alpha(alpha, a_lin, a_stall):
    span = a_stall - a_lin
    bent = a_lin + span * (1.0 - np.exp(-(np.abs(alpha) - a_lin) / span))
    return np.where(np.abs(alpha) <= a_lin, alpha, np.sign(alpha) * bent)


def numpy_rigid_body(y, wind, wind_rate, rho, p):
    """``(M, NX)`` derivative of the rigid-body columns (actuator columns left 0)."""
    vel, th, pv = y[:, k.V], y[:, k.TH], y[:, k.PV]
    xb, yb, zb = _body_axes(y[:, k.PITCH], y[:, k.YAW], y[:, k.ROLL])
    xt, yt, zt = _trajectory_axes(th, pv)
    # The air velocity is along x_t; seen in body axes it gives alpha and beta.
    beta = np.arcsin(_dot(xt, zb))
    alpha = np.arcsin(-_dot(xt, yb) / np.cos(beta))
    # The velocity frame's y axis: normal to the velocity, in the body's symmetry plane
    # (normal to z_b), on the side of +y_b (the lift's direction).
    lift_dir = np.cross(zb, xt)
    lift_dir /= np.linalg.norm(lift_dir, axis=1)[:, None]
    side_dir = np.cross(xt, lift_dir)
    qs = 0.5 * rho * vel ** 2 * p[k.I_S]
    lv = p[k.I_L] / vel
    wx, wy, wz = y[:, k.WX], y[:, k.WY], y[:, k.WZ]
    cl = (p[k.I_CL0] + p[k.I_CLA] * _soft_alpha(alpha, p[k.I_ALIN], p[k.I_ASTALL])
          + p[k.I_CLD] * y[:, k.DZ])
    cz = p[k.I_CZB] * beta + p[k.I_CZD] * y[:, k.DY]
    cd = p[k.I_CD0] + p[k.I_K] * (cl ** 2 + cz ** 2)
    mx = p[k.I_MXB] * beta + p[k.I_MXD] * y[:, k.DX] + p[k.I_MXP] * wx * lv
    my = p[k.I_MYB] * beta + p[k.I_MYD] * y[:, k.DY] + p[k.I_MYR] * wy * lv
    mz = p[k.I_MZ0] + p[k.I_MZA] * alpha + p[k.I_MZD] * y[:, k.DZ] + p[k.I_MZQ] * wz * lv
    m = p[k.I_MASS]
    # Ground axes: y up, z = -(plane z); the time-varying wind adds an inertial force.
    accel_wind = np.column_stack([wind_rate[:, 0], wind_rate[:, 2], -wind_rate[:, 1]])
    force = (y[:, k.P, None] * xb + (cl * qs)[:, None] * lift_dir
             + (cz * qs)[:, None] * side_dir - (cd * qs)[:, None] * xt
             - m * G * np.array([0.0, 1.0, 0.0]) - m * accel_wind)
    level = p[k.I_LEVEL] > 0.5
    out = np.zeros((y.shape[0], k.NX))
    out[:, k.V] = _dot(force, xt) / m
    out[:, k.TH] = 0.0 if level else _dot(force, yt) / (m * vel)
    out[:, k.PV] = -_dot(force, zt) / (m * vel * np.cos(th))
    out[:, k.X] = vel * np.cos(th) * np.cos(pv) + wind[:, 0]
    out[:, k.Z] = vel * np.cos(th) * np.sin(pv) + wind[:, 1]
    out[:, k.ALT] = 0.0 if level else vel * np.sin(th) + wind[:, 2]
    jx, jy, jz = p[k.I_JX], p[k.I_JY], p[k.I_JZ]
    qsl = qs * p[k.I_L]
    # Euler's equations in body axes and the attitude kinematics (Eq. (1)).
    out[:, k.WX] = (mx * qsl - (jz - jy) * wz * wy) / jx
    out[:, k.WY] = (my * qsl - (jx - jz) * wx * wz) / jy
    out[:, k.WZ] = (mz * qsl - (jy - jx) * wy * wx) / jz
    pitch, roll = y[:, k.PITCH], y[:, k.ROLL]
    yaw_rate_part = wy * np.cos(roll) - wz * np.sin(roll)
    out[:, k.PITCH] = wy * np.sin(roll) + wz * np.cos(roll)
    out[:, k.YAW] = yaw_rate_part / np.cos(pitch)
    out[:, k.ROLL] = wx - np.tan(pitch) * yaw_rate_part
    return out, alpha, beta


def numpy_actuator_rates(y, u, p):
    out = np.zeros((y.shape[0], k.NX))
    rate = p[k.I_FRATE]
    for j, col in enumerate((k.DX, k.DY, k.DZ)):
        out[:, col] = np.clip((u[:, j] - y[:, col]) / p[k.I_TAUF], -rate, rate)
    out[:, k.P] = (u[:, 3] - y[:, k.P]) / p[k.I_TAUP]
    return out


def numpy_step(state, command, wind, wind_rate, bias, p, n_sub, h, integrator="rk4",
               autopilot_substeps=1):
    """One decision step of every body: RK4 (or Heun's method, or the two-step
    Adams-Bashforth method started by a Heun step, its previous slope taken under the input
    now held), the autopilot sampled every ``autopilot_substeps`` substeps and held."""
    y = state.copy()
    n_cmd = np.clip(command[:, 0], -p[k.I_NMAX], p[k.I_NMAX]) * (1.0 + bias)
    v_cmd = np.clip(command[:, 1], p[k.I_VMIN], p[k.I_VMAX])
    rho = isa_density(y[:, k.ALT])
    flow = np.empty(k.N_FLOW)
    scratch = np.empty(k.NX)
    u = np.empty((y.shape[0], 4))

    def deriv(yy, t):
        rigid, _, _ = numpy_rigid_body(yy, wind + wind_rate * t, wind_rate, rho, p)
        return rigid + numpy_actuator_rates(yy, u, p)

    t = 0.0
    previous = None  # AB2: the last substep's state
    for i in range(n_sub):
        # The control law, sampled at the start of every autopilot_substeps-th substep.
        for m in range(y.shape[0] if i % autopilot_substeps == 0 else 0):
            k.rigid_body(y[m], wind[m] + wind_rate[m] * t, wind_rate[m], rho[m], p, scratch,
                         flow, math.cos(y[m, k.TH]), math.sin(y[m, k.TH]))
            k.autopilot(y[m], flow, n_cmd[m], v_cmd[m], p, u[m],
                        *k.turn_demand(n_cmd[m], 1.0, p[k.I_BANK]))
        nx = k.NX
        k1 = deriv(y, t)
        yt = y.copy()
        if integrator == "ab2" and previous is not None:
            slope = 1.5 * k1 - 0.5 * deriv(previous, t - h)  # under the input held now
            previous = y.copy()
            y[:, :nx] += h * slope
            t += h
            continue
        if integrator in ("heun", "ab2"):  # the explicit trapezoid
            yt[:, :nx] = y[:, :nx] + h * k1
            previous = y.copy()
            y[:, :nx] += 0.5 * h * (k1 + deriv(yt, t + h))
            t += h
            continue
        yt[:, :nx] = y[:, :nx] + 0.5 * h * k1
        k2 = deriv(yt, t + 0.5 * h)
        yt[:, :nx] = y[:, :nx] + 0.5 * h * k2
        k3 = deriv(yt, t + 0.5 * h)
        yt[:, :nx] = y[:, :nx] + h * k3
        k4 = deriv(yt, t + h)
        y[:, :nx] += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t += h
    return y


def _flown_states(level_flight: bool, rng, integrator: str = "rk4", autopilot_substeps=1):
    """A batch of states that have manoeuvred: turning, banked, off trim, actuators moving."""
    plant = SixDofPlant(SixDofConfig(level_flight=level_flight, integrator=integrator,
                                     autopilot_substeps=autopilot_substeps))
    n = 12
    poses = np.column_stack([rng.uniform(-5e3, 5e3, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
    state = plant.initial_state(poses[None], speed_mps=rng.uniform(85.0, 115.0, n)[None],
                                altitude_m=rng.uniform(500.0, 3000.0, n)[None])[0]
    for _ in range(6):
        command = np.column_stack([rng.uniform(-1.0, 1.0, n), rng.uniform(80.0, 120.0, n)])
        state = plant.step(state[None], command[None])[0]
    return plant, state


@pytest.mark.parametrize("level_flight", [True, False])
def test_rigid_body_derivative_equals_the_vector_form(level_flight):
    rng = np.random.default_rng(3 + level_flight)
    plant, y = _flown_states(level_flight, rng)
    p = plant._params
    wind = rng.uniform(-8.0, 8.0, (len(y), 3))
    wind_rate = rng.uniform(-2.0, 2.0, (len(y), 3))
    rho = isa_density(y[:, k.ALT])
    expected, alpha, beta = numpy_rigid_body(y, wind, wind_rate, rho, p)
    assert np.abs(y[:, k.ROLL]).max() > 0.1  # the batch is banked, not in trim
    out, flow = np.zeros(k.NX), np.empty(k.N_FLOW)
    for m in range(len(y)):
        out[:] = 0.0
        k.rigid_body(y[m], wind[m], wind_rate[m], rho[m], p, out, flow,
                     math.cos(y[m, k.TH]), math.sin(y[m, k.TH]))
        rigid = [c for c in range(k.NX) if c not in (k.DX, k.DY, k.DZ, k.P)]
        np.testing.assert_allclose(out[rigid], expected[m, rigid], rtol=1e-9, atol=1e-9)
        assert flow[k.F_ALPHA] == pytest.approx(alpha[m], abs=1e-12)
        assert flow[k.F_BETA] == pytest.approx(beta[m], abs=1e-12)


@pytest.mark.parametrize(("integrator", "autopilot_substeps", "kernel"),
                         [("rk4", 1, "per_body"), ("heun", 1, "per_body"), ("ab2", 1, "per_body"),
                          ("rk4", 5, "per_body"), ("ab2", 5, "per_body"), ("rk4", 1, "lanes"),
                          ("rk4", 5, "lanes")])
@pytest.mark.parametrize("level_flight", [True, False])
def test_compiled_step_equals_the_numpy_integrator(level_flight, integrator,
                                                   autopilot_substeps, kernel):
    rng = np.random.default_rng(7 + level_flight)
    plant, state = _flown_states(level_flight, rng, integrator, autopilot_substeps)
    p = plant._params
    n = len(state)
    command = np.column_stack([rng.uniform(-1.2, 1.2, n), rng.uniform(75.0, 125.0, n)])
    wind = rng.uniform(-8.0, 8.0, (n, 3))
    wind_rate = rng.uniform(-1.0, 1.0, (n, 3))
    bias = rng.uniform(-0.05, 0.05, n)
    h = plant.config.internal_dt_s
    out = np.empty_like(state)
    KERNELS[kernel](state, command, wind, wind_rate, bias, p, 50, h, out)
    twin = numpy_step(state, command, wind, wind_rate, bias, p, 50, h, integrator,
                      autopilot_substeps)
    # Over 0.5 s of flight: positions to a millimetre, angles to micro-radians.
    np.testing.assert_allclose(out[:, [k.X, k.Z, k.ALT]], twin[:, [k.X, k.Z, k.ALT]],
                               atol=1e-3, rtol=0)
    np.testing.assert_allclose(out[:, :k.NX], twin[:, :k.NX], rtol=1e-6, atol=1e-6)
    assert np.abs(out[:, k.PV] - state[:, k.PV]).max() > 1e-3  # the bodies did turn
