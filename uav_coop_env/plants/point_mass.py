"""Point-mass (3-DOF) plant: the 6-DOF plant's command interface at a fraction of the cost.

Per UAV (level flight, docs/design.md conventions; V is airspeed, psi the air-relative heading):

    dn/dt   = ((1 + b) clip(n_cmd) - n) / tau_n               first-order overload lag
    dV/dt   = clip(K_V (clip(V_cmd) - V), -a_dec, a_acc) - w'.t  first-order speed response
    dpsi/dt = g n / V - w'.n / V                               turn rate = g n / V
    dx/dt   = V cos psi + w_x,   dz/dt = V sin psi + w_z

with t = (cos psi, sin psi), n = (-sin psi, cos psi) and w' the wind rate (turbulence and
gusts; a constant wind only moves the ground track). The lags are fitted to the 6-DOF plant's
closed-loop response (overload t90 ~ 0.55 s; autothrottle gain 0.15 /s; acceleration limits
from its thrust limit and drag at V0), so the two plants agree on paths (tests check < 2 %).

Integration is RK4. Every stage needs cos/sin of a heading within a fraction of a radian of
the step's start heading; they come from one sin/cos per decision step rotated by that small
angle with Taylor series (``angles.small_turn``: error < 1e-12 below 0.3 rad; a larger turn
within one decision step is done exactly), so the step has no other transcendental calls.
The arithmetic is plain IEEE (no fast-math: no multiply-adds fused or terms reordered by
the compiler, so the bits do not depend on the CPU's instruction set), the start heading's
cos and sin are our own (``_sincos_kernel.sincos``: within two units in the last place of
the C library's, and the same on every platform below 1e5 rad), and the loop over bodies
runs in SIMD lanes (``step_bodies``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.common._sincos_kernel import sincos, sincos_into
from uav_coop_env.common.angles import SMALL_TURN_RAD, small_turn
from uav_coop_env.common.atmosphere import GRAVITY_MPS2 as G
from uav_coop_env.common.config_fields import require_positive
from uav_coop_env.plants.base import BatchedPlant, CommandLimits
from uav_coop_env.plants.layout import PointMass


@dataclass(frozen=True)
class PointMassConfig:
    """Point-mass plant parameters."""

    limits: CommandLimits = field(default_factory=CommandLimits)
    overload_time_constant_s: float = 0.25
    """First-order overload lag; the 6-DOF overload step reaches 90 % in ~0.55 s = 2.3 tau."""
    speed_gain_per_s: float = 0.15
    """Speed response 1 / time constant: the 6-DOF autothrottle's gain."""
    max_acceleration_mps2: float = 2.25
    """(P_max - D(V0)) / m of the 6-DOF vehicle: (450 - 180) N / 120 kg."""
    max_deceleration_mps2: float = 1.5
    """D(V0) / m at idle thrust: 180 N / 120 kg."""
    internal_dt_s: float = 0.25
    """RK4 step, s; a decision step must be a whole multiple of it. Over a 120 s sequence of
    turns and speed changes, 0.25 s stays within 6 mm of a 0.01 s reference (0.5 s: 7 cm)."""

    def __post_init__(self) -> None:
        require_positive(self, ("overload_time_constant_s", "speed_gain_per_s",
                                "max_acceleration_mps2", "max_deceleration_mps2",
                                "internal_dt_s"))
        if self.internal_dt_s > 0.5:
            raise ValueError(f"internal_dt_s must be <= 0.5 s; got {self.internal_dt_s}")


# error_model="numpy": a float division without the zero check that raises
# ZeroDivisionError (a branch that stops the loops over bodies from vectorising); a zero
# airspeed gives a non-finite state, which the environment reports by name.
@njit(cache=True, error_model="numpy", inline="always")
def _deriv(v, dpsi, n, c0, s0, n_target, v_target, wr0, wr1, rates, exact):
    """Derivatives of (V, psi offset, n) and the horizontal velocity of the air mass frame.

    The heading is the decision step's start heading (cos ``c0``, sin ``s0``) turned by
    ``dpsi``: by ``small_turn``'s series, or, with ``exact`` and a turn over
    ``SMALL_TURN_RAD``, by the angle addition."""
    if exact and abs(dpsi) > SMALL_TURN_RAD:
        sin_a, cos_a = math.sin(dpsi), math.cos(dpsi)
    else:
        sin_a, cos_a = small_turn(dpsi)
    c, s = c0 * cos_a - s0 * sin_a, s0 * cos_a + c0 * sin_a
    tau_n, k_v, a_acc, a_dec = rates
    dv = min(a_acc, max(-a_dec, k_v * (v_target - v))) - (wr0 * c + wr1 * s)
    dpsi_dt = (G * n - (-wr0 * s + wr1 * c)) / v
    dn = (n_target - n) / tau_n
    return dv, dpsi_dt, dn, v * c, v * s


@njit(cache=True, error_model="numpy", inline="always")
def _rk4_step(v, dpsi, n, x, z, c0, s0, n_target, v_target, wr0, wr1, rates, h, exact):
    """One RK4 step of ``h`` seconds of (V, psi offset, n, x, z), and whether any of its
    stages turned the heading by more than ``SMALL_TURN_RAD`` from the decision step's
    start (where, without ``exact``, the series was used beyond its range). ``rates`` is
    (tau_n, K_V, a_acc, a_dec): a tuple, not an array (an array passed into an inlined
    function gets reference counts, calls that stop the loop from vectorising)."""
    v1, p1, n1, x1, z1 = _deriv(v, dpsi, n, c0, s0, n_target, v_target, wr0, wr1, rates, exact)
    d2 = dpsi + 0.5 * h * p1
    v2, p2, n2, x2, z2 = _deriv(v + 0.5 * h * v1, d2, n + 0.5 * h * n1,
                                c0, s0, n_target, v_target, wr0, wr1, rates, exact)
    d3 = dpsi + 0.5 * h * p2
    v3, p3, n3, x3, z3 = _deriv(v + 0.5 * h * v2, d3, n + 0.5 * h * n2,
                                c0, s0, n_target, v_target, wr0, wr1, rates, exact)
    d4 = dpsi + h * p3
    v4, p4, n4, x4, z4 = _deriv(v + h * v3, d4, n + h * n3,
                                c0, s0, n_target, v_target, wr0, wr1, rates, exact)
    large = (abs(dpsi) > SMALL_TURN_RAD) | (abs(d2) > SMALL_TURN_RAD) \
        | (abs(d3) > SMALL_TURN_RAD) | (abs(d4) > SMALL_TURN_RAD)
    k = h / 6.0
    return (v + k * (v1 + 2.0 * v2 + 2.0 * v3 + v4), dpsi + k * (p1 + 2.0 * p2 + 2.0 * p3 + p4),
            n + k * (n1 + 2.0 * n2 + 2.0 * n3 + n4), x + k * (x1 + 2.0 * x2 + 2.0 * x3 + x4),
            z + k * (z1 + 2.0 * z2 + 2.0 * z3 + z4), large)


# State columns by name (numba reads module-level ints as compile-time constants).
_X, _ALT, _Z = int(PointMass.X), int(PointMass.ALT), int(PointMass.Z)
_V, _PSI, _N = int(PointMass.V), int(PointMass.PSI_V), int(PointMass.N_Z)


@njit(cache=True, error_model="numpy", inline="always")
def _targets(command, bias, p, m):
    """Body ``m``'s overload (clipped, times 1 + bias) and speed (clipped) targets."""
    return (min(p[4], max(-p[4], command[m, 0])) * (1.0 + bias[m]),
            min(p[6], max(p[5], command[m, 1])))


@njit(cache=True, error_model="numpy", inline="always")
def _write_body(state, wind, wind_rate, m, v, dpsi, n, x, z, t, out):
    """Body ``m``'s state after the step; the wind, w(t) = w0 + w' t, is integrated exactly
    (its displacement is linear and quadratic in time)."""
    out[m, _X] = x + wind[m, 0] * t + 0.5 * wind_rate[m, 0] * t * t
    out[m, _Z] = z + wind[m, 1] * t + 0.5 * wind_rate[m, 1] * t * t
    out[m, _ALT] = state[m, _ALT]
    out[m, _V] = v
    out[m, _PSI] = state[m, _PSI] + dpsi
    out[m, _N] = n


@njit(cache=True, error_model="numpy")
def step_one_body(state, command, wind, wind_rate, bias, p, n_sub, h, m, out):
    """Body ``m``'s decision step, one body at a time (turns over ``SMALL_TURN_RAD`` exact):
    what ``step_bodies`` gives every body, and its reference in the tests."""
    n_target, v_target = _targets(command, bias, p, m)
    rates = (p[0], p[1], p[2], p[3])
    c0, s0 = sincos(state[m, _PSI])
    x, z, v, dpsi, n = state[m, _X], state[m, _Z], state[m, _V], 0.0, state[m, _N]
    t = 0.0
    for _ in range(n_sub):
        v, dpsi, n, x, z, _large = _rk4_step(v, dpsi, n, x, z, c0, s0, n_target, v_target,
                                             wind_rate[m, 0], wind_rate[m, 1], rates, h, True)
        t += h
    _write_body(state, wind, wind_rate, m, v, dpsi, n, x, z, t, out)


#: Bodies integrated together: their states are gathered into columns of this length, so
#: the integration's loop over them vectorises (SIMD lanes; numba compiles to the host CPU).
_CHUNK = 64


@njit(cache=True, error_model="numpy")
def step_bodies(state, command, wind, wind_rate, bias, p, n_sub, h, out):
    """One decision step for every body (see module doc); layout ``PointMass``.

    ``p`` = (tau_n, K_V, a_acc, a_dec, n_max, V_min, V_max). Bodies go in chunks of
    ``_CHUNK``: gathered into columns (with the start heading's cos and sin, in SIMD lanes
    too), integrated with the series for every turn in a loop that vectorises,
    written back; a body whose heading turned more than ``SMALL_TURN_RAD`` within the step
    is integrated again alone with the exact turn (``step_one_body``). Every body's state is
    therefore ``step_one_body``'s to the bit (IEEE arithmetic in one order, no fast-math),
    whatever the chunking."""
    total = state.shape[0]
    rates = (p[0], p[1], p[2], p[3])
    c0, s0, n_target, v_target = (np.empty(_CHUNK), np.empty(_CHUNK), np.empty(_CHUNK),
                                  np.empty(_CHUNK))
    wr0, wr1, v, dpsi = np.empty(_CHUNK), np.empty(_CHUNK), np.empty(_CHUNK), np.empty(_CHUNK)
    n, x, z = np.empty(_CHUNK), np.empty(_CHUNK), np.empty(_CHUNK)
    large, psi0 = np.empty(_CHUNK, dtype=np.bool_), np.empty(_CHUNK)
    for first in range(0, total, _CHUNK):
        lanes = min(_CHUNK, total - first)
        for j in range(lanes):
            m = first + j
            n_target[j], v_target[j] = _targets(command, bias, p, m)
            psi0[j] = state[m, _PSI]
            x[j], z[j], v[j], dpsi[j], n[j] = (state[m, _X], state[m, _Z], state[m, _V], 0.0,
                                               state[m, _N])
            wr0[j], wr1[j], large[j] = wind_rate[m, 0], wind_rate[m, 1], False
        # The start heading's cos and sin in SIMD lanes (C-library calls took over a third
        # of the step), ``step_one_body``'s values to the bit.
        sincos_into(psi0[:lanes], c0[:lanes], s0[:lanes])
        t = 0.0
        for _ in range(n_sub):
            for j in range(lanes):
                v[j], dpsi[j], n[j], x[j], z[j], turned = _rk4_step(
                    v[j], dpsi[j], n[j], x[j], z[j], c0[j], s0[j], n_target[j], v_target[j],
                    wr0[j], wr1[j], rates, h, False)
                large[j] = large[j] | turned
            t += h
        for j in range(lanes):
            if large[j]:
                step_one_body(state, command, wind, wind_rate, bias, p, n_sub, h, first + j,
                              out)
            else:
                _write_body(state, wind, wind_rate, first + j, v[j], dpsi[j], n[j], x[j],
                            z[j], t, out)


class PointMassPlant(BatchedPlant):
    """Batched point-mass plant. State layout: ``layout.PointMass``."""

    layout = PointMass
    name = "point_mass"
    _kernel = staticmethod(step_bodies)

    def __init__(self, config: PointMassConfig | None = None) -> None:
        self.config = PointMassConfig() if config is None else config
        if not isinstance(self.config, PointMassConfig):
            raise TypeError(f"config must be a PointMassConfig; got {type(config).__name__}")
        c = self.config
        v_min, v_max = c.limits.speed_range_mps
        self._params = np.array([c.overload_time_constant_s, c.speed_gain_per_s,
                                 c.max_acceleration_mps2, c.max_deceleration_mps2,
                                 c.limits.max_overload, v_min, v_max])

    def initial_state(self, poses: ArrayLike, speed_mps: ArrayLike | None = None,
                      altitude_m: ArrayLike | None = None) -> NDArray[np.float64]:
        """States at the given plane poses ``(B, N, 3)`` (or ``(N, 3)``), flying straight."""
        q, v = self._initial_poses_and_speeds(poses, speed_mps)
        s = np.zeros(q.shape[:2] + (len(PointMass),))
        s[..., PointMass.X], s[..., PointMass.Z] = q[..., 0], q[..., 1]
        s[..., PointMass.PSI_V] = q[..., 2]
        s[..., PointMass.V] = v
        s[..., PointMass.ALT] = (self.config.limits.altitude_m if altitude_m is None
                                 else altitude_m)
        return s
