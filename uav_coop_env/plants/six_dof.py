"""The 6-DOF plant: paper Eq. (1), level-flight form Eq. (2), with actuators and autopilot.

Physics lives in ``_six_dof_kernel`` (compiled); this module holds the configuration
dataclasses (one source for every number), trims the initial state and validates input.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import uav_coop_env.plants._six_dof_kernel as kernel
import uav_coop_env.plants._six_dof_lanes as lanes
from uav_coop_env.common.atmosphere import GRAVITY_MPS2, isa_density
from uav_coop_env.common.config_fields import bounded, check_declared, one_of, require_positive
from uav_coop_env.disturbances.sample import Disturbance
from uav_coop_env.plants.aero import AeroModel
from uav_coop_env.plants.base import BatchedPlant, CommandLimits
from uav_coop_env.plants.layout import SixDof


@dataclass(frozen=True)
class ActuatorConfig:
    """Fin servos (first-order lag, rate and position limits) and throttle lag."""

    fin_time_constant_s: float = 0.04
    """Servo lag: 25 rad/s, four times the fastest autopilot loop (6 rad/s)."""
    fin_rate_limit_deg_s: float = 150.0
    """Typical of small electric fin servos (0.1 s per 15 deg)."""
    max_aileron_deg: float = 15.0
    max_rudder_deg: float = 20.0
    max_elevator_deg: float = 20.0
    throttle_time_constant_s: float = 0.5
    """Engine spool-up lag of a small turbojet/turbofan."""

    def __post_init__(self) -> None:
        require_positive(self)


@dataclass(frozen=True)
class AutopilotGains:
    """Closed-loop targets of the inner loops; feedback gains are computed from them and the
    aero model at every step (scheduled on dynamic pressure), so they hold across 0.8-1.2 V0.
    """

    roll_bandwidth_rps: float = 5.0
    """Bank loop natural frequency: 45 deg of bank in ~0.7 s, so an overload step reaches 90 %
    within ~1 s (the aim was 1.5 s) while staying 5x below the servo bandwidth."""
    roll_damping: float = 0.8
    """Near-critical damping: < 2 % overshoot of bank (overload overshoot target 15 %)."""
    pitch_bandwidth_rps: float = 6.0
    """Alpha loop: a bit faster than roll so the load builds while the bank does."""
    pitch_damping: float = 0.7
    yaw_bandwidth_rps: float = 6.0
    """Sideslip loop, as fast as the alpha loop: rolling in at 8 deg alpha couples into
    sideslip, and at 4 rad/s the transient reached 1.6 deg (0.6 deg at 6 rad/s)."""
    yaw_damping: float = 0.7
    speed_gain_per_s: float = 0.15
    """Autothrottle: airspeed error decays with a 6.7 s time constant (settles in ~30 s when
    the thrust limit does not bind)."""
    altitude_gain_per_s2: float = 0.04
    """Altitude hold (full mode): 0.2 rad/s natural frequency ..."""
    altitude_rate_gain_per_s: float = 0.4
    """... critically damped (2 * 1.0 * 0.2)."""
    max_bank_deg: float = 60.0
    """Bank limit: 1.73 g horizontal, above any n_max the env allows by default."""
    max_alpha_deg: float = 11.0
    """Alpha command limit, below the end of the linear lift range (12 deg)."""

    def __post_init__(self) -> None:
        require_positive(self)


#: The 6-DOF plant's integrators (``SixDofConfig.integrator``) and their kernel codes.
INTEGRATOR_CODES = {"rk4": kernel.RK4, "heun": kernel.HEUN, "ab2": kernel.AB2}
INTEGRATORS = tuple(INTEGRATOR_CODES)
#: The 6-DOF plant's compiled steps (``SixDofConfig.kernel``).
KERNELS = {"per_body": kernel.step_bodies, "lanes": lanes.step_bodies_lanes}


@dataclass(frozen=True)
class SixDofConfig:
    """Everything the 6-DOF plant needs."""

    aero: AeroModel = field(default_factory=AeroModel)
    actuators: ActuatorConfig = field(default_factory=ActuatorConfig)
    autopilot: AutopilotGains = field(default_factory=AutopilotGains)
    limits: CommandLimits = field(default_factory=CommandLimits)
    level_flight: bool = True
    """Eq. (2), the paper's simulated mode: theta = 0 and altitude constant. False: the full
    Eq. (1) with altitude held by the autopilot."""
    internal_dt_s: float = 0.01
    """Integrator substep, s, which is also the autopilot's sample period unless
    ``autopilot_substeps`` says otherwise (it samples the state and holds its output); a
    decision step must be a whole multiple of it."""
    integrator: str = one_of("rk4", INTEGRATORS)
    """"rk4" (classical Runge-Kutta, four derivative evaluations a substep; what every
    published 6-DOF result used), "heun" (Heun's second-order method, two evaluations:
    ~1.5-1.8x the plant's speed) or "ab2" (the two-step Adams-Bashforth method, one
    evaluation a substep and no trigonometric call for the attitude: ~4x the plant's speed).
    At 0.01 s all three stay about as close to a 0.0025 s RK4 flight (whose autopilot runs at
    400 Hz) as each other, because sampling the autopilot at 100 Hz, not the integrator,
    sets most of that error; against the same 100 Hz aircraft integrated finely, RK4 is
    closest, then Heun, then AB2 (``docs/speed.md``). The plants ``"six_dof_heun"`` and
    ``"six_dof_ab2"`` are this plant with "heun" and "ab2"."""
    autopilot_substeps: int = bounded(1, 1, 100, integer=True)
    """The autopilot samples the state every this many substeps and holds its output in
    between (its period is ``autopilot_substeps * internal_dt_s``); a decision step must be
    a whole multiple of that period. Above 1 only to integrate the aircraft more finely than
    its autopilot is sampled, as the accuracy reference of ``benchmarks/bench_plants.py``
    does (RK4 at 0.0025 s with the autopilot at 100 Hz: 4)."""

    kernel: str = one_of("per_body", tuple(KERNELS), omit_at_default=True)
    """"per_body" (one body at a time, libm's trigonometry: what every published 6-DOF
    result used) or "lanes" (8 bodies per vector instruction, polynomial trigonometry within
    two ulp of libm's: the same RK4 flight to round-off, ~4x as fast on 4,096 bodies and
    ~2x on 4; RK4 only). ``"six_dof_lanes"`` is this plant with "lanes"."""

    def __post_init__(self) -> None:
        if not 1e-4 <= self.internal_dt_s <= 0.05:
            raise ValueError(f"internal_dt_s must be in [1e-4, 0.05] s; got {self.internal_dt_s}")
        check_declared(self)  # integrator, autopilot_substeps, kernel
        if self.kernel == "lanes" and self.integrator != "rk4":
            raise ValueError(f"kernel 'lanes' integrates by 'rk4' only; got integrator "
                             f"{self.integrator!r} (use kernel='per_body' for it)")


def pack_parameters(config: SixDofConfig) -> NDArray[np.float64]:
    """The kernel's parameter vector (layout ``_six_dof_kernel.PARAM_NAMES``)."""
    a, act, ap, lim = config.aero, config.actuators, config.autopilot, config.limits
    v_min, v_max = lim.speed_range_mps
    values = {
        "mass": a.mass_kg, "S": a.ref_area_m2, "L": a.ref_length_m,
        "Jx": a.inertia_kgm2[0], "Jy": a.inertia_kgm2[1], "Jz": a.inertia_kgm2[2],
        "max_thrust": a.max_thrust_n, "cl0": a.cl0, "cl_alpha": a.cl_alpha,
        "cl_dz": a.cl_delta_z, "alpha_lin": np.deg2rad(a.alpha_linear_deg),
        "alpha_stall": np.deg2rad(a.alpha_stall_deg), "cd0": a.cd0, "k_ind": a.cd_induced_k,
        "cz_beta": a.cz_beta, "cz_dy": a.cz_delta_y, "mx_beta": a.mx_beta,
        "mx_dx": a.mx_delta_x, "mx_p": a.mx_p, "my_beta": a.my_beta, "my_dy": a.my_delta_y,
        "my_r": a.my_r, "mz0": a.mz0, "mz_alpha": a.mz_alpha, "mz_dz": a.mz_delta_z,
        "mz_q": a.mz_q, "tau_fin": act.fin_time_constant_s,
        "fin_rate": np.deg2rad(act.fin_rate_limit_deg_s),
        "max_aileron": np.deg2rad(act.max_aileron_deg),
        "max_rudder": np.deg2rad(act.max_rudder_deg),
        "max_elevator": np.deg2rad(act.max_elevator_deg),
        "tau_thrust": act.throttle_time_constant_s,
        "roll_w": ap.roll_bandwidth_rps, "roll_z": ap.roll_damping,
        "pitch_w": ap.pitch_bandwidth_rps, "pitch_z": ap.pitch_damping,
        "yaw_w": ap.yaw_bandwidth_rps, "yaw_z": ap.yaw_damping,
        "speed_gain": ap.speed_gain_per_s, "alt_gain": ap.altitude_gain_per_s2,
        "alt_rate_gain": ap.altitude_rate_gain_per_s, "max_bank": np.deg2rad(ap.max_bank_deg),
        "max_alpha": np.deg2rad(ap.max_alpha_deg), "n_max": lim.max_overload,
        "v_min": v_min, "v_max": v_max, "level": 1.0 if config.level_flight else 0.0,
        "integrator": float(INTEGRATOR_CODES[config.integrator]),
        "autopilot_substeps": float(config.autopilot_substeps),
    }
    return np.array([float(values[name]) for name in kernel.PARAM_NAMES])


@dataclass(frozen=True)
class TrimPoint:
    """Straight and level trim: alpha (rad), thrust (N), fin deflections (rad); each a float or
    an array (``trim_level`` broadcasts)."""

    speed_mps: float | NDArray[np.float64]
    altitude_m: float | NDArray[np.float64]
    alpha_rad: float | NDArray[np.float64]
    thrust_n: float | NDArray[np.float64]
    elevator_rad: float | NDArray[np.float64]
    aileron_rad: float | NDArray[np.float64] = 0.0
    rudder_rad: float | NDArray[np.float64] = 0.0


def trim_level(aero: AeroModel, speed_mps: ArrayLike, altitude_m: ArrayLike) -> TrimPoint:
    """Straight and level trim (arrays broadcast): lift + thrust sin(alpha) = m g with the
    elevator that zeroes the pitching moment, and thrust = drag / cos(alpha).

    Solved by fixed-point iteration on the thrust term (it converges in a few passes: thrust
    contributes ~1 % of the lift).
    """
    v = np.asarray(speed_mps, dtype=np.float64)
    qs = 0.5 * isa_density(np.asarray(altitude_m, dtype=np.float64)) * v * v * aero.ref_area_m2
    weight = aero.mass_kg * GRAVITY_MPS2
    # With delta_z = -(mz0 + mz_alpha alpha) / mz_dz, C_L is linear in alpha:
    c1 = aero.cl_alpha - aero.cl_delta_z * aero.mz_alpha / aero.mz_delta_z
    c0 = aero.cl0 - aero.cl_delta_z * aero.mz0 / aero.mz_delta_z
    thrust = np.full_like(qs, aero.nominal_thrust_n)
    alpha = np.zeros_like(qs)
    for _ in range(30):
        alpha = ((weight - thrust * np.sin(alpha)) / qs - c0) / c1
        cl = c0 + c1 * alpha
        thrust = (aero.cd0 + aero.cd_induced_k * cl * cl) * qs / np.cos(alpha)
    elevator = -(aero.mz0 + aero.mz_alpha * alpha) / aero.mz_delta_z
    return TrimPoint(speed_mps=v, altitude_m=np.asarray(altitude_m), alpha_rad=alpha,
                     thrust_n=thrust, elevator_rad=elevator)


def integrator_config(integrator: str) -> Callable[..., SixDofConfig]:
    """The config maker of the plant ``"six_dof_<integrator>"``: ``SixDofConfig`` with that
    integrator, the other fields as given."""

    def config(**fields: Any) -> SixDofConfig:
        return SixDofConfig(**{"integrator": integrator, **fields})

    return config


def lanes_config(**fields: Any) -> SixDofConfig:
    """The config maker of the plant ``"six_dof_lanes"``: ``SixDofConfig`` with
    ``kernel="lanes"``, the other fields as given."""
    return SixDofConfig(**{"kernel": "lanes", **fields})


class SixDofPlant(BatchedPlant):
    """Batched 6-DOF plant (paper Eq. (1)/(2)). State layout: ``layout.SixDof``."""

    layout = SixDof
    name = "six_dof"
    _kernel = staticmethod(kernel.step_bodies)

    def __init__(self, config: SixDofConfig | None = None) -> None:
        self.config = SixDofConfig() if config is None else config
        if not isinstance(self.config, SixDofConfig):
            raise TypeError(f"config must be a SixDofConfig; got {type(config).__name__}")
        self._params = pack_parameters(self.config)
        self._kernel = KERNELS[self.config.kernel]
        #: Trims of one speed and altitude (the usual reset: every UAV at V0 and one height),
        #: by (speed m/s, altitude m); the aero model is frozen, so a trim never changes.
        self._trims: dict[tuple[float, float], TrimPoint] = {}

    def step_trusted(self, state: NDArray[np.float64], command: NDArray[np.float64],
                     disturbance: Disturbance, n_sub: int) -> NDArray[np.float64]:
        """``BatchedPlant.step_trusted``; ``n_sub`` must hold whole autopilot periods."""
        if n_sub % self.config.autopilot_substeps:
            raise ValueError(
                f"a decision step of {n_sub} substeps is not a whole multiple of the autopilot "
                f"period of autopilot_substeps = {self.config.autopilot_substeps} substeps")
        return super().step_trusted(state, command, disturbance, n_sub)

    def initial_state(self, poses: ArrayLike, speed_mps: ArrayLike | None = None,
                      altitude_m: ArrayLike | None = None) -> NDArray[np.float64]:
        """Trimmed straight-and-level states at the given poses.

        Args:
            poses: ``(B, N, 3)`` (or ``(N, 3)``) plane poses ``(x_m, z_m, psi_rad)``.
            speed_mps: airspeed, broadcast to ``(B, N)``; default V0.
            altitude_m: altitude, broadcast; default ``config.limits.altitude_m``.

        Returns:
            ``(B, N, len(SixDof))`` states.
        """
        q, v = self._initial_poses_and_speeds(poses, speed_mps)
        shape = q.shape[:2]
        h = np.broadcast_to(self.config.limits.altitude_m if altitude_m is None else altitude_m,
                            shape).astype(np.float64)
        if (v == v.flat[0]).all() and (h == h.flat[0]).all():  # one trim serves all (usual)
            key = (float(v.flat[0]), float(h.flat[0]))
            if key not in self._trims:
                if len(self._trims) >= 64:  # a sweep over many speeds: keep the memory bounded
                    self._trims.clear()
                self._trims[key] = trim_level(self.config.aero, v.flat[:1], h.flat[:1])
            trim = self._trims[key]
        else:
            trim = trim_level(self.config.aero, v, h)
        s = np.zeros(shape + (len(SixDof),))
        s[..., SixDof.X], s[..., SixDof.Z] = q[..., 0], q[..., 1]
        s[..., SixDof.ALT] = s[..., SixDof.ALT_REF] = h
        s[..., SixDof.V] = v
        s[..., SixDof.PSI_V] = s[..., SixDof.YAW] = q[..., 2]
        s[..., SixDof.PITCH] = s[..., SixDof.ALPHA] = trim.alpha_rad
        s[..., SixDof.ELEVATOR] = trim.elevator_rad
        s[..., SixDof.THRUST] = trim.thrust_n
        return s
