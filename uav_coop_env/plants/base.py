"""What every plant shares: command limits, the per-step disturbance input, validation.

Both plants advance states shaped ``(B, N, n_columns)`` (B episodes x N UAVs) by one decision
step with ``step(state, command, disturbance, dt)``; ``command[..., 0]`` is the horizontal
overload n_z (positive turns toward increasing psi) and ``command[..., 1]`` the airspeed, m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

COMMAND_FIELDS = ("n_z", "speed")


@dataclass(frozen=True)
class CommandLimits:
    """Limits applied to commands before the plant executes them (Table 2, Sec. 3.2.2)."""

    max_overload: float = 1.0
    """|n_z| <= n_max (Table 2: maximum command overload 1)."""
    nominal_speed_mps: float = 100.0
    """V0, m/s (Table 2: initial velocity 100 m/s)."""
    speed_ratio_range: tuple[float, float] = (0.8, 1.2)
    """Speed stays in [0.8, 1.2] V0 (Sec. 3.2.2, velocity adjustment constraint)."""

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

    @property
    def speed_range_mps(self) -> tuple[float, float]:
        """(V_min, V_max), m/s."""
        return (self.speed_ratio_range[0] * self.nominal_speed_mps,
                self.speed_ratio_range[1] * self.nominal_speed_mps)


@dataclass(frozen=True)
class Disturbance:
    """Disturbance input of one decision step, per UAV.

    Attributes:
        wind_mps: ``(B, N, 3)`` wind (w_x, w_z, w_up) at the start of the step, m/s, plane
            axes; it adds to the ground velocity.
        wind_rate_mps2: ``(B, N, 3)`` its rate of change, held over the step (turbulence and
            gusts; zero for a constant wind), m/s^2.
        overload_bias: ``(B, N)`` actuator bias b: the executed overload is (1 + b) times
            the command (Sec. 4.1).
    """

    wind_mps: NDArray[np.float64]
    wind_rate_mps2: NDArray[np.float64]
    overload_bias: NDArray[np.float64]

    @classmethod
    def calm(cls, batch: int, n_uavs: int) -> Disturbance:
        """No wind, no bias."""
        return cls(np.zeros((batch, n_uavs, 3)), np.zeros((batch, n_uavs, 3)),
                   np.zeros((batch, n_uavs)))

    @classmethod
    def constant(cls, batch: int, n_uavs: int, wind_xz_mps: ArrayLike = (0.0, 0.0),
                 bias: ArrayLike = 0.0) -> Disturbance:
        """A constant horizontal wind and bias, the same for every UAV (or broadcast)."""
        wind = np.zeros((batch, n_uavs, 3))
        wind[..., :2] = wind_xz_mps
        return cls(wind, np.zeros((batch, n_uavs, 3)),
                   np.broadcast_to(np.asarray(bias, dtype=np.float64), (batch, n_uavs)).copy())


def check_state(state: ArrayLike, n_columns: int, name: str) -> NDArray[np.float64]:
    """Return ``state`` as a float64 ``(B, N, n_columns)`` array or raise ValueError."""
    arr = np.asarray(state, dtype=np.float64)
    if arr.ndim != 3 or arr.shape[2] != n_columns:
        raise ValueError(f"{name} state must have shape (B, N, {n_columns}); got {arr.shape}")
    return arr


def check_command(command: ArrayLike, batch_shape: tuple[int, int]) -> NDArray[np.float64]:
    """Return the command as float64 ``(B, N, 2)``; NaN/inf raise ValueError naming the entry."""
    arr = np.asarray(command, dtype=np.float64)
    if arr.shape != batch_shape + (2,):
        raise ValueError(f"command must have shape {batch_shape + (2,)} as (n_z, speed_mps) "
                         f"per UAV; got {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        b, n, k = (int(i) for i in np.argwhere(bad)[0])
        raise ValueError(f"command[{b}, {n}, {k}] ({COMMAND_FIELDS[k]} of UAV {n} in episode "
                         f"{b}) is {arr[b, n, k]}; commands must be finite")
    return arr


def check_disturbance(disturbance: Disturbance | None,
                      batch_shape: tuple[int, int]) -> Disturbance:
    """Validate shapes and finiteness of a disturbance (None means calm air)."""
    if disturbance is None:
        return Disturbance.calm(*batch_shape)
    if not isinstance(disturbance, Disturbance):
        raise TypeError(f"disturbance must be a Disturbance or None; "
                        f"got {type(disturbance).__name__}")
    for field, shape in (("wind_mps", batch_shape + (3,)), ("wind_rate_mps2", batch_shape + (3,)),
                         ("overload_bias", batch_shape)):
        value = np.asarray(getattr(disturbance, field))
        if value.shape != shape:
            raise ValueError(f"disturbance.{field} must have shape {shape}; got {value.shape}")
        if not np.isfinite(value).all():
            raise ValueError(f"disturbance.{field} must be finite")
    return disturbance


def substeps(dt: float, internal_dt: float) -> int:
    """Number of internal steps in a decision step; ``dt`` must be a whole multiple."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a finite positive number of seconds; got {dt}")
    ratio = dt / internal_dt
    n = int(round(ratio))
    if n < 1 or abs(ratio - n) > 1e-9 * max(1.0, ratio):
        raise ValueError(f"dt = {dt} s must be a whole multiple of the internal step "
                         f"{internal_dt} s")
    return n
