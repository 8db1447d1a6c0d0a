"""Aerodynamic and mass model of the paper's vehicle (Table A1: P = 180 N, m = 120 kg,
S = 0.1 m^2), in the force/moment notation of the paper's Eq. (1).

The paper's interpolation tables are not public, so this is a representative linear model
with a soft stall, built to meet three checks that Table A1 and Table 2 imply: it trims in
straight and level flight at V0 = 100 m/s at the default altitude (1000 m) with thrust close
to 180 N; it can hold |n_z| = 1 turns (45 deg bank, load factor 1.41) from 0.8 to 1.2 V0
within the thrust limit; and it stays below stall while doing so.

Why the numbers look like a missile's: S = 0.1 m^2 for 120 kg is a body cross-section, not a
wing area, so every coefficient is large when referenced to it. Level flight at 100 m/s and
1000 m needs C_L = m g / (q S) = 2.12, and the trim drag of 180 N means C_D = 0.324. A
winged cruise body with lift slope 30 /rad (about 3 /rad on a 1 m^2 wing, times S_wing / S)
reaches that at 3.5 deg.

Axes (Eq. (1)): body x forward, y up in the symmetry plane, z to starboard. Lift Y acts along
the velocity frame's y axis, side force Z along its z axis, drag X against the velocity.
Moments M_x (roll, positive = right wing down), M_y (yaw, positive = nose left, i.e. toward
increasing path azimuth) and M_z (pitch, positive = nose up). Control deflections are signed
so that a positive deflection gives a positive moment. Damping derivatives use the
non-dimensional rate ``omega * L / V``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class AeroModel:
    """Mass, inertia and aerodynamic coefficients (per rad unless named otherwise)."""

    mass_kg: float = 120.0
    """Table A1."""
    ref_area_m2: float = 0.1
    """Characteristic area S, Table A1."""
    ref_length_m: float = 1.0
    """Reference length for moments, m (ours: about a third of a 3 m body)."""
    inertia_kgm2: tuple[float, float, float] = (6.0, 60.0, 60.0)
    """(J_x, J_y, J_z), kg m^2: a slender 3 m, 120 kg body with 2 m span (m l^2 / 12 = 90
    about the transverse axes, less for the tapered mass distribution; roll ~ m b^2 / 80)."""
    nominal_thrust_n: float = 180.0
    """Table A1's thrust; the trim thrust at V0 lands near it (see module doc)."""
    max_thrust_n: float = 450.0
    """Engine limit, N: 2.5x cruise, enough for a 45 deg bank at 0.8 V0 (needs ~360 N)."""

    cl0: float = 0.3
    """Lift at zero alpha (wing camber / incidence)."""
    cl_alpha: float = 30.0
    """Lift slope per rad on S = 0.1 m^2 (see module doc)."""
    cl_delta_z: float = -1.5
    """Lift from elevator (tail download when pitching up), per rad."""
    alpha_linear_deg: float = 12.0
    """Lift is linear in alpha up to here; beyond it the lift curve bends over smoothly."""
    alpha_stall_deg: float = 18.0
    """Asymptotic effective alpha of the lift curve (soft stall; lift never exceeds
    cl0 + cl_alpha * this)."""
    cd0: float = 0.145
    """Zero-lift drag (body, fins, intake) on S."""
    cd_induced_k: float = 0.04
    """Induced drag factor: C_D = cd0 + k (C_L^2 + C_Z^2). With cd0 it puts trim drag at
    V0, 1000 m at 179 N."""

    cz_beta: float = -8.0
    """Side force per rad of sideslip (body side + fin), negative: it opposes the slip."""
    cz_delta_y: float = 1.0
    """Side force from rudder, per rad."""
    mx_beta: float = -0.3
    """Dihedral effect: sideslip to starboard rolls away from it (stable, negative)."""
    mx_delta_x: float = 0.6
    """Roll control power per rad of aileron."""
    mx_p: float = -0.8
    """Roll damping, per unit of omega_x L / V."""
    my_beta: float = -2.0
    """Weathercock stability: the nose yaws toward the relative wind (negative)."""
    my_delta_y: float = 1.5
    """Yaw control power per rad of rudder."""
    my_r: float = -20.0
    """Yaw damping, per unit of omega_y L / V (tail arm ~ 1.5 L)."""
    mz0: float = 0.0
    """Pitching moment at zero alpha and zero elevator."""
    mz_alpha: float = -2.0
    """Pitch stiffness: static margin -mz_alpha / cl_alpha = 6.7 % of L (stable)."""
    mz_delta_z: float = 2.5
    """Pitch control power per rad of elevator."""
    mz_q: float = -20.0
    """Pitch damping, per unit of omega_z L / V."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            values = value if isinstance(value, tuple) else (value,)
            if not all(np.isfinite(v) for v in values):
                raise ValueError(f"AeroModel.{f.name} must be finite; got {value}")
        for name in ("mass_kg", "ref_area_m2", "ref_length_m", "max_thrust_n", "cl_alpha",
                     "cd0", "alpha_linear_deg"):
            if getattr(self, name) <= 0:
                raise ValueError(f"AeroModel.{name} must be > 0; got {getattr(self, name)}")
        if len(self.inertia_kgm2) != 3 or min(self.inertia_kgm2) <= 0:
            raise ValueError(f"AeroModel.inertia_kgm2 must be three values > 0; "
                             f"got {self.inertia_kgm2}")
        if self.alpha_stall_deg <= self.alpha_linear_deg:
            raise ValueError("AeroModel.alpha_stall_deg must exceed alpha_linear_deg; got "
                             f"{self.alpha_stall_deg} <= {self.alpha_linear_deg}")
        for name in ("mz_alpha", "my_beta", "mx_p", "my_r", "mz_q", "cz_beta"):
            if getattr(self, name) >= 0:
                raise ValueError(f"AeroModel.{name} must be < 0 (stable/damped); "
                                 f"got {getattr(self, name)}")
        for name in ("mx_delta_x", "my_delta_y", "mz_delta_z"):
            if getattr(self, name) <= 0:
                raise ValueError(f"AeroModel.{name} must be > 0 (the sign convention: a "
                                 f"positive deflection gives a positive moment)")
