"""How an agent's action in ``[-1, 1]^2`` becomes an (overload, airspeed) command.

- ``"absolute"``: ``n_z = a0 * n_max`` and ``V = V0 + a1 * (V_max - V0)``, so ``[-1, 1]``
  spans the whole overload range and (for the symmetric Table 2 range) ``[0.8, 1.2] V0``.
- ``"residual"``: the action is added to a nominal command (the reference-path follower at
  V0), scaled by ``residual_scale`` times those same half-ranges.

Either way the result is limited to the vehicle's overload and speed range.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from uav_coop_env.common.limits import VehicleLimits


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


def absolute_actions_for_commands(n_z: NDArray[np.float64], speed_mps: NDArray[np.float64],
                                  limits: VehicleLimits) -> NDArray[np.float32]:
    """``(N, 2)`` float32 absolute-mode actions that command the ``(N,)`` overloads ``n_z``
    and airspeeds ``speed_mps`` (m/s): the inverse of ``commands_from_actions``' absolute
    mode, each action clipped to [-1, 1] in float64 (NaN stays NaN), then rounded to
    float32."""
    n_z = np.ascontiguousarray(n_z, dtype=np.float64)
    speed_mps = np.ascontiguousarray(speed_mps, dtype=np.float64)
    if n_z.ndim != 1 or speed_mps.shape != n_z.shape:
        raise ValueError(f"n_z and speed_mps must be (N,) arrays of one shape; got "
                         f"{n_z.shape} and {speed_mps.shape}")
    out = np.empty((n_z.size, 2), dtype=np.float32)
    _absolute_actions_into(n_z, speed_mps, float(limits.max_overload),
                           float(limits.nominal_speed_mps), float(limits.speed_range_mps[1]),
                           out)
    return out


# Compiled: scripted planners call this every step, and numpy's per-call overhead on a few
# numbers would outweigh the work.
@njit(cache=True)
def _absolute_actions_into(n_z, speed_mps, n_max, v0, v_max, out):
    for i in range(n_z.size):
        out[i, 0] = _clip_unit(n_z[i] / n_max)
        out[i, 1] = _clip_unit((speed_mps[i] - v0) / (v_max - v0))


@njit(cache=True, inline="always")
def _clip_unit(a):
    """``a`` clipped to [-1, 1] as ``numpy.clip`` does it (NaN stays NaN)."""
    if a < -1.0:
        return -1.0
    if a > 1.0:
        return 1.0
    return a
