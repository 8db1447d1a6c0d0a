"""How an agent's action in ``[-1, 1]^2`` becomes an (overload, airspeed) command.

- ``"absolute"``: ``n_z = a0 * n_max`` and ``V = V0 + a1 * (V_max - V0)``, so ``[-1, 1]``
  spans the whole overload range and (for the symmetric Table 2 range) ``[0.8, 1.2] V0``.
- ``"residual"``: the action is added to a nominal command (the reference-path follower at
  V0), scaled by ``residual_scale`` times those same half-ranges.

Either way the result is limited to the vehicle's overload and speed range.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.limits import VehicleLimits


def numeric_actions(value: object, what: str) -> NDArray[np.float64]:
    """``value`` as a float64 array, or a ``TypeError`` naming ``what``: only numbers are
    actions (numpy would turn the string "1" into 1.0 and fail on "x" deep inside)."""
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"{what} must be numbers (floats in [-1, 1]); got {value!r} "
                        f"(dtype {arr.dtype})")
    return arr.astype(np.float64, copy=False)


def commands_from_actions(actions: NDArray[np.float64], limits: VehicleLimits,
                          nominal: NDArray[np.float64] | None = None,
                          residual_scale: tuple[float, float] = (1.0, 1.0),
                          ) -> NDArray[np.float64]:
    """``(..., 2)`` (n_z, speed m/s) commands from ``(..., 2)`` actions in [-1, 1].

    Args:
        actions: the actions.
        limits: overload limit, V0 and speed range.
        nominal: ``(..., 2)`` the nominal command (residual mode); None: absolute mode.
        residual_scale: fractions of the overload and speed half-ranges one unit of a
            residual action spans.
    """
    n_max, v0 = limits.max_overload, limits.nominal_speed_mps
    v_min, v_max = limits.speed_range_mps
    cmd = np.empty_like(actions)
    if nominal is None:
        cmd[..., 0] = actions[..., 0] * n_max
        cmd[..., 1] = v0 + actions[..., 1] * (v_max - v0)
    else:
        scale_n, scale_v = residual_scale
        cmd[..., 0] = nominal[..., 0] + actions[..., 0] * (scale_n * n_max)
        cmd[..., 1] = nominal[..., 1] + actions[..., 1] * (scale_v * (v_max - v0))
    # ndarray.clip, not np.clip: this runs every step, and the wrapper doubles its cost.
    cmd[..., 0] = cmd[..., 0].clip(-n_max, n_max)
    cmd[..., 1] = cmd[..., 1].clip(v_min, v_max)
    return cmd
