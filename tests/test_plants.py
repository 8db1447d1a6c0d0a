"""Flight plants against closed-form physics, geometry and each other."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env.common.atmosphere import GRAVITY_MPS2 as G
from uav_coop_env.plants import (
    Disturbance,
    PointMass,
    PointMassPlant,
    SixDof,
    SixDofConfig,
    SixDofPlant,
    make_plant,
    trim_level,
)
from uav_coop_env.plants._six_dof_kernel import flow_angles

LEVEL = SixDofPlant(SixDofConfig(level_flight=True))
FULL = SixDofPlant(SixDofConfig(level_flight=False))
HEUN = make_plant("six_dof_heun")  # level flight, Heun's integrator
AB2 = make_plant("six_dof_ab2")  # level flight, two-step Adams-Bashforth
FULL_AB2 = SixDofPlant(SixDofConfig(level_flight=False, integrator="ab2"))
LANES = make_plant("six_dof_lanes")  # level flight, RK4 over 8 bodies per vector
FULL_LANES = SixDofPlant(SixDofConfig(level_flight=False, kernel="lanes"))
POINT = PointMassPlant()


def _fly(plant, state, commands, disturbance=None, dt=0.5):
    """Fly a command sequence ``(T, B, N, 2)`` (or one command repeated T times)."""
    history = []
    for cmd in commands:
        state = plant.step(state, cmd, disturbance, dt)
        history.append(state)
    return np.array(history)


def _constant(n_z, speed, steps, shape=(1, 1)):
    cmd = np.empty(shape + (2,))
    cmd[..., 0], cmd[..., 1] = n_z, speed
    return [cmd] * steps


def _circle_radius(x, z):
    """Least-squares (Kasa) circle fit through points: radius, m."""
    a = np.column_stack([2 * x, 2 * z, np.ones_like(x)])
    cx, cz, c = np.linalg.lstsq(a, x * x + z * z, rcond=None)[0]
    return math.sqrt(c + cx * cx + cz * cz)


# ----- trim ----------------------------------------------------------------------------------
def test_trim_point_is_plausible():
    trim = trim_level(LEVEL.config.aero, 100.0, 1000.0)
    assert float(trim.thrust_n) == pytest.approx(180.0, rel=0.03)  # Table A1: P = 180 N
    assert 0 < math.degrees(float(trim.alpha_rad)) < LEVEL.config.aero.alpha_linear_deg
    assert abs(math.degrees(float(trim.elevator_rad))) < LEVEL.config.actuators.max_elevator_deg


@pytest.mark.parametrize("plant", [LEVEL, FULL, LANES, FULL_LANES],
                         ids=["level", "full", "lanes", "full_lanes"])
def test_straight_and_level_for_60_s(plant):
    s0 = plant.initial_state(np.array([[0.0, 0.0, 0.7]]))
    hist = _fly(plant, s0, _constant(0.0, 100.0, 120))[:, 0, 0]
    assert np.abs(hist[:, SixDof.V] - 100.0).max() < 0.5
    assert abs(math.degrees(hist[-1, SixDof.PSI_V] - 0.7)) < 0.1
    assert np.abs(np.degrees(hist[:, SixDof.BETA])).max() < 0.5
    assert np.abs(hist[:, SixDof.ALT] - 1000.0).max() < 5.0
    travelled = np.hypot(hist[-1, SixDof.X], hist[-1, SixDof.Z])
    assert travelled == pytest.approx(6000.0, rel=1e-3)


def test_recovers_from_an_upset_to_straight_and_level():
    s = FULL.initial_state(np.array([[0.0, 0.0, 0.0]]), speed_mps=95.0)
    s[..., SixDof.ROLL] = math.radians(10.0)
    s[..., SixDof.YAW] += math.radians(2.0)  # 2 deg of sideslip
    s[..., SixDof.OMEGA_Z] = 0.1
    hist = _fly(FULL, s, _constant(0.0, 100.0, 120))[:, 0, 0]
    last = hist[-20:]
    assert np.abs(last[:, SixDof.V] - 100.0).max() < 0.5
    assert np.abs(np.degrees(last[:, SixDof.BETA])).max() < 0.1
    assert np.abs(np.degrees(last[:, SixDof.ROLL])).max() < 0.1
    assert np.abs(hist[:, SixDof.ALT] - 1000.0).max() < 5.0


# ----- steady turns -------------------------------------------------------------------------
@pytest.mark.parametrize("plant", [LEVEL, FULL, HEUN, AB2, FULL_AB2, LANES, FULL_LANES, POINT],
                         ids=["level", "full", "heun", "ab2", "full_ab2", "lanes", "full_lanes",
                              "point_mass"])
@pytest.mark.parametrize("speed", [80.0, 100.0, 120.0])
@pytest.mark.parametrize("n_z", [0.5, 1.0, -1.0])
def test_steady_turn_rate_and_radius_match_closed_form(plant, speed, n_z):
    s0 = plant.initial_state(np.array([[0.0, 0.0, 0.0]]), speed_mps=speed)
    hist = _fly(plant, s0, _constant(n_z, speed, 120))[:, 0, 0]
    lay = plant.layout
    steady = hist[40:]  # after a 20 s transient
    t = 0.5 * np.arange(steady.shape[0])
    rate = np.polyfit(t, steady[:, lay.PSI_V], 1)[0]
    v = steady[:, lay.V].mean()
    assert rate == pytest.approx(G * n_z / v, rel=0.03)
    radius = _circle_radius(steady[:, lay.X], steady[:, lay.Z])
    assert radius == pytest.approx(v * v / (G * abs(n_z)), rel=0.03)
    if plant is not POINT:
        # Coordinated: no steady sideslip, below stall, thrust within its limit.
        assert np.abs(np.degrees(steady[:, SixDof.BETA])).max() < 0.1
        alpha_max = np.degrees(np.abs(steady[:, SixDof.ALPHA])).max()
        assert alpha_max < plant.config.aero.alpha_linear_deg
        assert steady[:, SixDof.THRUST].max() < plant.config.aero.max_thrust_n


# ----- step responses -----------------------------------------------------------------------
@pytest.mark.parametrize("plant", [LEVEL, FULL, HEUN, AB2, FULL_AB2, LANES, FULL_LANES],
                         ids=["level", "full", "heun", "ab2", "full_ab2", "lanes", "full_lanes"])
@pytest.mark.parametrize("n_z", [0.5, 1.0, -1.0])
def test_overload_step_response(plant, n_z):
    # Read every substep; AB2's steps of several substeps (a one-substep step of it is a
    # Heun step), every fifth.
    dt = 0.05 if plant.config.integrator == "ab2" else 0.01
    s0 = plant.initial_state(np.array([[0.0, 0.0, 0.0]]))
    hist = _fly(plant, s0, _constant(n_z, 100.0, round(10.0 / dt)), dt=dt)[:, 0, 0]
    n = hist[:, SixDof.N_Z] / n_z
    t = dt * np.arange(1, n.size + 1)
    rise = t[np.argmax(n >= 0.9)]
    assert rise <= 1.5
    assert n.max() <= 1.15
    tail = n[t > 5.0]
    assert np.ptp(tail) < 0.01  # settled: no limit cycle
    assert tail.mean() == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("plant", [LEVEL, HEUN, AB2, LANES, POINT],
                         ids=["six_dof", "heun", "ab2", "lanes", "point_mass"])
@pytest.mark.parametrize("target", [80.0, 120.0])
def test_speed_steps_settle_within_60_s(plant, target):
    s0 = plant.initial_state(np.array([[0.0, 0.0, 0.0]]))
    hist = _fly(plant, s0, _constant(0.0, target, 120))[:, 0, 0]
    v = hist[:, plant.layout.V]
    assert abs(v[-1] - target) < 0.5
    assert np.abs(v[-20:] - target).max() < 0.5  # and stays
    assert v.min() > 80.0 - 0.5 and v.max() < 120.0 + 0.5  # never beyond the envelope


def test_point_mass_speed_response_is_first_order():
    """Small step (no acceleration limit): V(t) - Vc = (V0 - Vc) exp(-K t)."""
    s0 = POINT.initial_state(np.array([[0.0, 0.0, 0.0]]))
    hist = _fly(POINT, s0, _constant(0.0, 105.0, 40))[:, 0, 0]
    t = 0.5 * np.arange(1, 41)
    expected = 105.0 - 5.0 * np.exp(-POINT.config.speed_gain_per_s * t)
    np.testing.assert_allclose(hist[:, PointMass.V], expected, atol=1e-6)


# ----- disturbances -------------------------------------------------------------------------
@pytest.mark.parametrize("plant", [LEVEL, HEUN, AB2, LANES, POINT],
                         ids=["six_dof", "heun", "ab2", "lanes", "point_mass"])
def test_constant_wind_displaces_the_track_by_wind_times_time(plant):
    wind = np.array([3.0, -4.0])
    s0 = plant.initial_state(np.array([[0.0, 0.0, 1.0]]))
    calm = _fly(plant, s0, _constant(0.0, 100.0, 120))[-1, 0, 0]
    windy = _fly(plant, s0, _constant(0.0, 100.0, 120),
                 Disturbance.constant(1, 1, wind))[-1, 0, 0]
    lay = plant.layout
    shift = np.array([windy[lay.X] - calm[lay.X], windy[lay.Z] - calm[lay.Z]])
    np.testing.assert_allclose(shift, wind * 60.0, rtol=0.01)
    assert windy[lay.V] == pytest.approx(calm[lay.V], abs=1e-6)  # airspeed unaffected


@pytest.mark.parametrize("plant", [LEVEL, HEUN, AB2, LANES, POINT],
                         ids=["six_dof", "heun", "ab2", "lanes", "point_mass"])
@pytest.mark.parametrize("bias", [0.02, 0.05])
def test_actuator_bias_scales_the_turn_rate(plant, bias):
    s0 = plant.initial_state(np.array([[0.0, 0.0, 0.0]]))
    rates = []
    for b in (0.0, bias):
        hist = _fly(plant, s0, _constant(0.5, 100.0, 100),
                    Disturbance.constant(1, 1, bias=b))[40:, 0, 0]
        rates.append(np.polyfit(0.5 * np.arange(hist.shape[0]), hist[:, plant.layout.PSI_V], 1)[0])
    assert rates[1] / rates[0] == pytest.approx(1.0 + bias, rel=0.01)


def test_time_varying_wind_acts_through_inertia():
    """A head-wind that grows at 0.2 m/s^2 for 2 s adds ~0.4 m/s of airspeed at once."""
    s0 = POINT.initial_state(np.array([[0.0, 0.0, 0.0]]))
    d = Disturbance(np.zeros((1, 1, 3)), np.array([[[-0.2, 0.0, 0.0]]]), np.zeros((1, 1)))
    s = s0
    for _ in range(4):
        s = POINT.step(s, _constant(0.0, 100.0, 1)[0], d)
    assert s[0, 0, PointMass.V] > 100.3


# ----- equivalence and batching -------------------------------------------------------------
def test_six_dof_and_point_mass_paths_agree_within_2_percent():
    rng = np.random.default_rng(0)
    commands = []
    for _ in range(6):  # 6 legs of 20 s: turns both ways and speed changes, 120 s in all
        commands += _constant(rng.uniform(-1, 1), rng.uniform(85, 115), 40)
    pose = np.array([[1000.0, -500.0, 0.5]])
    a = _fly(LEVEL, LEVEL.initial_state(pose), commands)[:, 0, 0]
    b = _fly(POINT, POINT.initial_state(pose), commands)[:, 0, 0]
    flown = 0.5 * a[:, SixDof.V].sum()
    gap = np.hypot(a[:, SixDof.X] - b[:, PointMass.X], a[:, SixDof.Z] - b[:, PointMass.Z])
    assert gap.max() < 0.02 * flown


@pytest.mark.parametrize("plant", [LEVEL, FULL, AB2, LANES, FULL_LANES, POINT],
                         ids=["level", "full", "ab2", "lanes", "full_lanes", "point_mass"])
def test_batch_of_8_equals_each_alone(plant):
    rng = np.random.default_rng(1)
    poses = np.column_stack([rng.uniform(-2e4, 2e4, (8, 2)), rng.uniform(0, 6, 8)])
    s = plant.initial_state(poses.reshape(8, 1, 3))
    cmds = rng.uniform([-1.2, 70.0], [1.2, 130.0], size=(20, 8, 1, 2))
    d = Disturbance(rng.normal(0, 3, (8, 1, 3)), rng.normal(0, 0.2, (8, 1, 3)),
                    rng.uniform(0, 0.05, (8, 1)))
    together = _fly(plant, s, cmds, d)
    for b in range(8):
        db = Disturbance(d.wind_mps[b:b + 1], d.wind_rate_mps2[b:b + 1], d.overload_bias[b:b + 1])
        alone = _fly(plant, s[b:b + 1], cmds[:, b:b + 1], db)
        np.testing.assert_allclose(alone[:, 0], together[:, b], atol=1e-9, rtol=0)


def _turning_flight(level_flight: bool):
    """60 s of turns both ways and speed changes in a ramping wind, 4 UAVs: a function of
    the plant config's fields that returns the ``(T, 1, 4, 2)`` positions flown."""
    rng = np.random.default_rng(11)
    commands = []
    for _ in range(6):  # 6 legs of 10 s
        cmd = np.empty((1, 4, 2))
        cmd[..., 0], cmd[..., 1] = rng.uniform(-1.5, 1.5, 4), rng.uniform(85, 115, 4)
        commands += [cmd] * 20
    wind = Disturbance(rng.normal(0, 4, (1, 4, 3)), rng.normal(0, 0.2, (1, 4, 3)),
                       np.zeros((1, 4)))
    poses = np.column_stack([np.arange(4) * 3000.0, np.zeros(4), rng.uniform(0, 6, 4)])[None]

    def flown(**fields):
        plant = SixDofPlant(SixDofConfig(level_flight=level_flight, **fields))
        hist = _fly(plant, plant.initial_state(poses), commands, wind)
        return hist[..., [SixDof.X, SixDof.Z]]

    return flown


def _largest_gap(a, b):
    return float(np.hypot(*np.moveaxis(a - b, -1, 0)).max())


@pytest.mark.parametrize(("integrator", "within"), [("heun", 1.25), ("ab2", 1.5)])
@pytest.mark.parametrize("level_flight", [True, False])
def test_cheaper_integrators_are_about_as_close_to_a_fine_rk4_flight_as_rk4_is(
        level_flight, integrator, within):
    """Heun's and the Adams-Bashforth method at 0.01 s against RK4 at 0.0025 s (its autopilot
    at 400 Hz) over ``_turning_flight``: within a quarter (Heun) or a half (AB2) more than
    RK4 at 0.01 s is (the errors come mostly from sampling the autopilot at 100 Hz), and
    further off at 0.02 s."""
    flown = _turning_flight(level_flight)
    fine = flown(integrator="rk4", internal_dt_s=0.0025)
    rk4 = _largest_gap(flown(integrator="rk4"), fine)
    cheap = _largest_gap(flown(integrator=integrator), fine)
    coarse = _largest_gap(flown(integrator=integrator, internal_dt_s=0.02), fine)
    assert 0.0 < cheap <= within * rk4
    assert coarse > 1.5 * cheap


@pytest.mark.parametrize("level_flight", [True, False])
def test_integrators_converge_on_the_aircraft_with_its_100_hz_autopilot(level_flight):
    """The integrators' own error: against the same aircraft and 100 Hz autopilot integrated
    by RK4 at 0.0025 s (``autopilot_substeps`` = 4), RK4 at 0.01 s is the closest, then Heun,
    then AB2 (under a metre in 60 s), and halving the step with the autopilot kept at 100 Hz
    cuts each error by more than 2.5x."""
    flown = _turning_flight(level_flight)
    fine = flown(integrator="rk4", internal_dt_s=0.0025, autopilot_substeps=4)
    errors = {}
    for integrator in ("rk4", "heun", "ab2"):
        errors[integrator] = _largest_gap(flown(integrator=integrator), fine)
        half = _largest_gap(flown(integrator=integrator, internal_dt_s=0.005,
                                  autopilot_substeps=2), fine)
        assert half < errors[integrator] / 2.5, integrator
    assert 0.0 < errors["rk4"] < errors["heun"] < errors["ab2"] < 1.0


def test_the_autopilot_period_is_checked():
    for bad in (0, 101, 2.0, True):
        with pytest.raises(ValueError, match=r"autopilot_substeps must be (an int )?in "
                                             r"\[1, 100\]"):
            SixDofConfig(autopilot_substeps=bad)
    plant = SixDofPlant(SixDofConfig(autopilot_substeps=4))
    s = plant.initial_state(np.zeros((1, 1, 3)))
    plant.step(s, _constant(0.5, 100.0, 1)[0], dt=0.04)
    with pytest.raises(ValueError, match="not a whole multiple of the autopilot period"):
        plant.step(s, _constant(0.5, 100.0, 1)[0], dt=0.05)


# ----- robustness -----------------------------------------------------------------------------
@pytest.mark.parametrize("plant", [LEVEL, FULL, HEUN, AB2, FULL_AB2, LANES, FULL_LANES, POINT],
                         ids=["level", "full", "heun", "ab2", "full_ab2", "lanes", "full_lanes",
                              "point_mass"])
def test_random_commands_beyond_limits_stay_finite_and_in_envelope(plant):
    rng = np.random.default_rng(2)
    m = 1000
    poses = np.column_stack([rng.uniform(-2e4, 2e4, (m, 2)), rng.uniform(0, 6, m)])
    s = plant.initial_state(poses.reshape(1, m, 3))
    # Worst case: 10 m/s wind (Sec. 4.1), strong random gust rates, 5 % bias.
    wind = np.zeros((1, m, 3))
    wind[..., :2] = 10.0 * np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    lim = plant.limits
    v_min, v_max = lim.speed_range_mps
    for k in range(60):
        cmd = np.empty((1, m, 2))
        cmd[..., 0] = rng.choice([-3.0, -1.0, 1.0, 3.0], m) * rng.uniform(0.5, 1.5, m)
        cmd[..., 1] = rng.choice([0.0, v_min, v_max, 300.0], m)
        d = Disturbance(wind, rng.normal(0, 0.5, (1, m, 3)), np.full((1, m), 0.05))
        s = plant.step(s, cmd, d)
        assert np.isfinite(s).all(), f"non-finite state at step {k}"
    lay = plant.layout
    assert (s[..., lay.V] > v_min - 5).all() and (s[..., lay.V] < v_max + 5).all()
    assert (np.abs(s[..., lay.N_Z]) < 1.05 * lim.max_overload * 1.3).all()
    if plant is not POINT:
        a = plant.config.aero
        assert (np.degrees(np.abs(s[..., SixDof.ALPHA])) < a.alpha_stall_deg).all()
        bank_limit = plant.config.autopilot.max_bank_deg
        assert (np.degrees(np.abs(s[..., SixDof.ROLL])) < bank_limit + 10).all()
        assert (s[..., SixDof.THRUST] <= a.max_thrust_n + 1e-6).all()
        assert (np.abs(s[..., SixDof.ALT] - 1000.0) < 100.0).all()


@pytest.mark.parametrize("name", ["six_dof", "point_mass"])
@pytest.mark.parametrize(("index", "value", "field"), [((0, 1, 0), np.nan, "n_z"),
                                                        ((1, 0, 1), np.inf, "speed")])
def test_non_finite_command_names_the_entry(name, index, value, field):
    plant = make_plant(name)
    s = plant.initial_state(np.zeros((2, 2, 3)))
    cmd = np.tile([0.0, 100.0], (2, 2, 1))
    cmd[index] = value
    entry = rf"command\[{index[0]}, {index[1]}, {index[2]}\].*{field}"
    with pytest.raises(ValueError, match=entry):
        plant.step(s, cmd)


@pytest.mark.parametrize("integrator", ["heun", "ab2"])
def test_the_cheaper_plants_are_the_six_dof_with_their_integrator(integrator):
    plant = make_plant(f"six_dof_{integrator}")
    assert isinstance(plant, SixDofPlant)
    assert plant.config == SixDofConfig(integrator=integrator)
    assert make_plant("six_dof").config.integrator == "rk4"
    with pytest.raises(ValueError,
                       match=r"integrator must be one of \('rk4', 'heun', 'ab2'\); got 'euler'"):
        SixDofConfig(integrator="euler")


def test_bad_inputs_raise():
    s = LEVEL.initial_state(np.zeros((1, 2, 3)))
    cmd = np.tile([0.0, 100.0], (1, 2, 1))
    with pytest.raises(ValueError, match="whole multiple"):
        LEVEL.step(s, cmd, dt=0.505)
    with pytest.raises(ValueError, match="command must have shape"):
        LEVEL.step(s, cmd[:, :1])
    with pytest.raises(ValueError, match="state must have shape"):
        LEVEL.step(s[..., :5], cmd)
    for plant in (LEVEL, make_plant("point_mass")):
        good = plant.initial_state(np.zeros((1, 2, 3)))
        bad = good.copy()
        bad[0, 1, 0] = np.nan
        with pytest.raises(ValueError, match=r"state\[0, 1, 0\] .* of UAV 1 in episode 0\) "
                                             r"is nan; states must be finite"):
            plant.step(bad, cmd)
        stopped = good.copy()
        stopped[0, 0, plant.layout.V] = 0.0
        with pytest.raises(ValueError, match="airspeed of UAV 0 in episode 0 is 0.0 m/s"):
            plant.step(stopped, cmd)
    with pytest.raises(ValueError, match="wind_mps"):
        LEVEL.step(s, cmd, Disturbance(np.zeros((1, 3, 3)), np.zeros((1, 2, 3)), np.zeros((1, 2))))
    with pytest.raises(ValueError, match="plant must be one of"):
        make_plant("jet")
    with pytest.raises(ValueError, match="internal_dt_s"):
        SixDofConfig(internal_dt_s=1.0)
    with pytest.raises(ValueError, match="speed_mps"):
        LEVEL.initial_state(np.zeros((1, 1, 3)), speed_mps=50.0)


# ----- geometry of the angle relations -------------------------------------------------------
def _ry(a):
    return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])


def _rz(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


def _rx(a):
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def test_flow_angles_match_rotation_matrices():
    """Eq. (1)'s angle relations against direction cosines built from rotations.

    Ground frame y up; body = Ry(psi) Rz(pitch) Rx(roll); trajectory = Ry(psi_V) Rz(theta).
    alpha and beta from the velocity in body axes; gamma_V as the roll between trajectory and
    velocity frames.
    """
    rng = np.random.default_rng(3)
    for _ in range(200):
        th, pv = rng.uniform(-0.4, 0.4), rng.uniform(-np.pi, np.pi)
        pitch, roll = th + rng.uniform(-0.2, 0.2), rng.uniform(-1.2, 1.2)
        yaw = pv + rng.uniform(-0.2, 0.2)
        body = _ry(yaw) @ _rz(pitch) @ _rx(roll)
        traj = _ry(pv) @ _rz(th)
        v_body = body.T @ traj[:, 0]
        alpha_ref = math.atan2(-v_body[1], v_body[0])
        beta_ref = math.asin(v_body[2])
        velocity_frame = body @ (_ry(beta_ref) @ _rz(alpha_ref)).T
        rel = traj.T @ velocity_frame
        gamma_v_ref = math.atan2(rel[2, 1], rel[1, 1])
        alpha, beta, gamma_v = flow_angles(th, pv, pitch, yaw, roll)
        assert alpha == pytest.approx(alpha_ref, abs=1e-9)
        assert beta == pytest.approx(beta_ref, abs=1e-9)
        assert gamma_v == pytest.approx(gamma_v_ref, abs=1e-9)
