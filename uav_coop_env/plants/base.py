"""What every plant shares: command limits, validation, the compiled step's driver. The
per-step disturbance input (``Disturbance``) lives with the disturbances.

Both plants advance states shaped ``(B, N, n_columns)`` (B episodes x N UAVs) by one decision
step with ``step(state, command, disturbance, dt)``; ``command[..., 0]`` is the horizontal
overload n_z (positive turns toward increasing psi) and ``command[..., 1]`` the airspeed, m/s.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.disturbances.sample import Disturbance

#: The plants' name for the vehicle limits they apply to commands.
CommandLimits = VehicleLimits

COMMAND_FIELDS = ("n_z", "speed")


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


class BatchedPlant:
    """What both plants share: input validation, the compiled step, reported quantities.

    Subclasses set ``layout`` (an IntEnum with at least X, Z, V, PSI_V, N_Z columns),
    ``name``, ``_kernel`` (the compiled ``step_bodies``), ``config`` (with ``limits`` and
    ``internal_dt_s``) and ``_params`` (the kernel's parameter vector).
    """

    layout: Any
    name: str
    _kernel: Any
    config: Any
    _params: NDArray[np.float64]

    @property
    def limits(self) -> CommandLimits:
        return self.config.limits

    @property
    def state_names(self) -> tuple[str, ...]:
        """Name of each state column, in order (from ``layout``)."""
        return tuple(m.name for m in sorted(self.layout, key=int))

    def _initial_poses_and_speeds(self, poses: ArrayLike, speed_mps: ArrayLike | None,
                                  ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Validated ``(B, N, 3)`` poses and ``(B, N)`` speeds (default V0) for a new state."""
        q = np.asarray(poses, dtype=np.float64)
        q = q[None] if q.ndim == 2 else q
        if q.ndim != 3 or q.shape[2] != 3 or not np.isfinite(q).all():
            raise ValueError(f"poses must be finite with shape (B, N, 3); got {np.shape(poses)}")
        v = np.broadcast_to(self.limits.nominal_speed_mps if speed_mps is None else speed_mps,
                            q.shape[:2]).astype(np.float64)
        v_min, v_max = self.limits.speed_range_mps
        if (v < v_min - 1e-9).any() or (v > v_max + 1e-9).any():
            raise ValueError(f"speed_mps must be in [{v_min}, {v_max}] m/s")
        return q, v

    def step(self, state: ArrayLike, command: ArrayLike, disturbance: Disturbance | None = None,
             dt: float = 0.5) -> NDArray[np.float64]:
        """Advance every UAV by one decision step of ``dt`` seconds.

        Args:
            state: ``(B, N, len(layout))``.
            command: ``(B, N, 2)``: (n_z, airspeed m/s); clipped to the ``CommandLimits``,
                then the overload is scaled by (1 + bias).
            disturbance: wind, wind rate and bias per UAV; None for calm air.
            dt: decision step, s, a whole multiple of ``config.internal_dt_s``.

        Returns:
            The new state (a new array).
        """
        s = check_state(state, len(self.layout), self.name)
        if not np.isfinite(s).all():
            b, n, k = (int(i) for i in np.argwhere(~np.isfinite(s))[0])
            raise ValueError(f"state[{b}, {n}, {k}] ({self.state_names[k]} of UAV {n} in "
                             f"episode {b}) is {s[b, n, k]}; states must be finite")
        v = self.airspeeds(s)
        if not (v > 0.0).all():  # the turn rate g n / V divides by it
            b, n = (int(i) for i in np.argwhere(~(v > 0.0))[0])
            raise ValueError(f"airspeed of UAV {n} in episode {b} is {v[b, n]} m/s; it must "
                             f"be > 0")
        shape = s.shape[:2]
        cmd = check_command(command, shape)
        d = check_disturbance(disturbance, shape)
        return self.step_trusted(s, cmd, d, substeps(dt, self.config.internal_dt_s))

    def step_trusted(self, state: NDArray[np.float64], command: NDArray[np.float64],
                     disturbance: Disturbance, n_sub: int) -> NDArray[np.float64]:
        """``step`` without input validation, for callers that built the inputs themselves
        (the environment core: float64 arrays); ``n_sub`` internal steps of
        ``config.internal_dt_s``."""
        m = state.shape[0] * state.shape[1]
        out = np.empty(state.shape)
        d = disturbance
        # Reshaped views (copies only where an array is not contiguous; the kernel reads any
        # layout), array methods rather than np.reshape: this runs every step.
        self._kernel(state.reshape(m, -1), command.reshape(m, 2), d.wind_mps.reshape(m, 3),
                     d.wind_rate_mps2.reshape(m, 3), d.overload_bias.reshape(m),
                     self._params, n_sub, self.config.internal_dt_s, out.reshape(m, -1))
        return out

    # Reported quantities, in the plane conventions of docs/design.md -------------------------
    def positions(self, state: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(B, N, 2)`` plane positions (x, z), m."""
        return state[..., [self.layout.X, self.layout.Z]]

    def headings(self, state: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(B, N)`` air-relative heading psi_V, rad (continuous, not wrapped)."""
        return state[..., self.layout.PSI_V]

    def airspeeds(self, state: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(B, N)`` airspeed, m/s."""
        return state[..., self.layout.V]

    def overloads(self, state: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(B, N)`` executed horizontal overload at the end of the last step."""
        return state[..., self.layout.N_Z]
