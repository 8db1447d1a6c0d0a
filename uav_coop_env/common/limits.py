"""The vehicle's limits (V0, n_max, speed range, altitude), defined in one place."""

from __future__ import annotations

from dataclasses import dataclass

from uav_coop_env.common.atmosphere import GRAVITY_MPS2


def flyable_radius_m(speed_mps: float, max_overload: float) -> float:
    """Smallest arc radius flyable at ground speed ``speed_mps`` with ``|n_z| <= max_overload``:
    R = V^2 / (g n_max) (level turn: n = V dpsi/dt / g and dpsi/dt = V / R, Sec. 3.2.2)."""
    return speed_mps * speed_mps / (GRAVITY_MPS2 * max_overload)


TRIM_OVERLOAD = 0.0
"""The overload command of trimmed level flight, n_z,cmd(-1): every episode starts there, so
the first command's change is counted against it."""


@dataclass(frozen=True)
class VehicleLimits:
    """The vehicle's limits, defined once: the plants apply them to commands, the planner
    plans arcs flyable within them, the env maps actions onto them, the followers and the
    disturbances read V0 and the altitude from them (Table 2, Sec. 3.2.2)."""

    max_overload: float = 1.0
    """|n_z| <= n_max (Table 2: maximum command overload 1)."""
    nominal_speed_mps: float = 100.0
    """V0, m/s (Table 2: initial velocity 100 m/s)."""
    speed_ratio_range: tuple[float, float] = (0.8, 1.2)
    """Speed stays in [0.8, 1.2] V0 (Sec. 3.2.2, velocity adjustment constraint)."""
    altitude_m: float = 1000.0
    """Flight altitude, m (level flight, Eq. (2); the paper does not state it)."""

    def __post_init__(self) -> None:
        if not 0 < self.max_overload <= 5:
            raise ValueError(f"max_overload must be in (0, 5]; got {self.max_overload}")
        if not 1 <= self.nominal_speed_mps <= 1000:
            raise ValueError(f"nominal_speed_mps must be in [1, 1000] m/s; "
                             f"got {self.nominal_speed_mps}")
        low, high = self.speed_ratio_range
        if not 0 < low <= 1 <= high <= 3:
            raise ValueError(f"speed_ratio_range must satisfy 0 < low <= 1 <= high <= 3; "
                             f"got {self.speed_ratio_range}")
        if not 0 <= self.altitude_m <= 11000:
            raise ValueError(f"altitude_m must be in [0, 11000] m (ISA troposphere); "
                             f"got {self.altitude_m}")

    @property
    def speed_range_mps(self) -> tuple[float, float]:
        """(V_min, V_max), m/s."""
        return (self.speed_ratio_range[0] * self.nominal_speed_mps,
                self.speed_ratio_range[1] * self.nominal_speed_mps)

    @property
    def tightest_turn_radius_m(self) -> float:
        """The tightest turn at V0 in still air, V0^2 / (g n_max), m (``flyable_radius_m``):
        what any flight at V0 can do, where the planner's R_min is what its plans do."""
        return flyable_radius_m(self.nominal_speed_mps, self.max_overload)
