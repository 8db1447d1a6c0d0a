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
angle with Taylor series (error < 1e-13 below 0.3 rad), so the step has no other
transcendental calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.angles import rotate_unit
from uav_coop_env.atmosphere import GRAVITY_MPS2 as G
from uav_coop_env.config_fields import require_positive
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


@njit(cache=True, fastmath=True, inline="always")
def _deriv(v, dpsi, n, c0, s0, n_target, v_target, wr0, wr1, p):
    """Derivatives of (V, psi offset, n) and the horizontal velocity of the air mass frame."""
    c, s = rotate_unit(c0, s0, dpsi)
    tau_n, k_v, a_acc, a_dec = p[0], p[1], p[2], p[3]
    dv = min(a_acc, max(-a_dec, k_v * (v_target - v))) - (wr0 * c + wr1 * s)
    dpsi_dt = (G * n - (-wr0 * s + wr1 * c)) / v
    dn = (n_target - n) / tau_n
    return dv, dpsi_dt, dn, v * c, v * s


# State columns by name (numba reads module-level ints as compile-time constants).
_X, _ALT, _Z = int(PointMass.X), int(PointMass.ALT), int(PointMass.Z)
_V, _PSI, _N = int(PointMass.V), int(PointMass.PSI_V), int(PointMass.N_Z)


@njit(cache=True, fastmath=True)
def step_bodies(state, command, wind, wind_rate, bias, p, n_sub, h, out):
    """One decision step for every body (see module doc); layout ``PointMass``.

    ``p`` = (tau_n, K_V, a_acc, a_dec, n_max, V_min, V_max).
    """
    for m in range(state.shape[0]):
        n_target = min(p[4], max(-p[4], command[m, 0])) * (1.0 + bias[m])
        v_target = min(p[6], max(p[5], command[m, 1]))
        psi0 = state[m, _PSI]
        c0, s0 = math.cos(psi0), math.sin(psi0)
        x, z, v, dpsi, n = state[m, _X], state[m, _Z], state[m, _V], 0.0, state[m, _N]
        wr0, wr1 = wind_rate[m, 0], wind_rate[m, 1]
        t = 0.0
        for _ in range(n_sub):
            # The wind's own displacement is integrated exactly (it is linear in time).
            v1, p1, n1, x1, z1 = _deriv(v, dpsi, n, c0, s0, n_target, v_target, wr0, wr1, p)
            v2, p2, n2, x2, z2 = _deriv(v + 0.5 * h * v1, dpsi + 0.5 * h * p1, n + 0.5 * h * n1,
                                        c0, s0, n_target, v_target, wr0, wr1, p)
            v3, p3, n3, x3, z3 = _deriv(v + 0.5 * h * v2, dpsi + 0.5 * h * p2, n + 0.5 * h * n2,
                                        c0, s0, n_target, v_target, wr0, wr1, p)
            v4, p4, n4, x4, z4 = _deriv(v + h * v3, dpsi + h * p3, n + h * n3,
                                        c0, s0, n_target, v_target, wr0, wr1, p)
            k = h / 6.0
            v += k * (v1 + 2.0 * v2 + 2.0 * v3 + v4)
            dpsi += k * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
            n += k * (n1 + 2.0 * n2 + 2.0 * n3 + n4)
            x += k * (x1 + 2.0 * x2 + 2.0 * x3 + x4)
            z += k * (z1 + 2.0 * z2 + 2.0 * z3 + z4)
            t += h
        # Wind: w(t) = w0 + w' t over the step.
        out[m, _X] = x + wind[m, 0] * t + 0.5 * wr0 * t * t
        out[m, _Z] = z + wind[m, 1] * t + 0.5 * wr1 * t * t
        out[m, _ALT] = state[m, _ALT]
        out[m, _V] = v
        out[m, _PSI] = psi0 + dpsi
        out[m, _N] = n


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
