"""Angle helpers shared by geometry, planning and (later) the plants.

All angles are radians, measured from +x toward +z (docs/design.md "Conventions").
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

TWO_PI = 2.0 * np.pi

#: Arcs shorter than this (radians, on the unit circle) are snapped to zero so that
#: round-off never turns "no turn" into a full 2*pi loop.
ARC_SNAP_RAD = 1e-10


def mod_2pi(angle: ArrayLike) -> NDArray[np.float64]:
    """Map angles into ``[0, 2*pi)``, snapping values within ``ARC_SNAP_RAD`` of 2*pi to 0.

    Used for arc lengths on the unit circle: a turn of ``2*pi - 1e-14`` rad is round-off for
    "no turn", and treating it as a full loop would add ``2*pi*R`` to a path.

    Args:
        angle: any shape, radians.

    Returns:
        Same shape, float64, in ``[0, 2*pi)``.
    """
    wrapped = np.mod(np.asarray(angle, dtype=np.float64), TWO_PI)
    return np.where(wrapped > TWO_PI - ARC_SNAP_RAD, 0.0, wrapped)


def wrap_to_pi(angle: ArrayLike) -> NDArray[np.float64]:
    """Map angles into ``[-pi, pi)`` (for heading errors and differences).

    Args:
        angle: any shape, radians.

    Returns:
        Same shape, float64.
    """
    return np.mod(np.asarray(angle, dtype=np.float64) + np.pi, TWO_PI) - np.pi


@njit(cache=True, inline="always")
def mod_2pi_scalar(angle: float) -> float:
    """``mod_2pi`` for one float, for compiled kernels, to the bit (Python's float ``%`` is
    ``np.mod``'s floor modulo: the same ``fmod`` and sign fix, signed zero included)."""
    wrapped = angle % TWO_PI
    return 0.0 if wrapped > TWO_PI - ARC_SNAP_RAD else wrapped


@njit(cache=True, inline="always")
def wrap_scalar_to_pi(angle: float) -> float:
    """``wrap_to_pi`` for one float, for compiled kernels (Python's ``%`` is a floor modulo,
    as ``np.mod``)."""
    shifted = angle + math.pi
    # Inside one turn the modulo returns its argument exactly, so skipping the library call
    # there gives the same result to the bit, and the common case of a small angle is cheap.
    inside = 0.0 <= shifted < 2.0 * math.pi
    return (shifted if inside else shifted % (2.0 * math.pi)) - math.pi


@njit(cache=True, inline="always")
def wrap_to_pi_into(angles, out) -> None:
    """``wrap_scalar_to_pi`` of each of the ``(K,)`` ``angles`` (rad) into ``out`` ``(K,)``,
    to the bit, in a loop that vectorises: one pass takes every value as inside one turn
    (``wrap_scalar_to_pi``'s cheap case, no branch) and counts those that are not, and only
    when there are any a second pass wraps each by ``wrap_scalar_to_pi`` itself."""
    outside = 0
    for k in range(angles.shape[0]):
        shifted = angles[k] + math.pi
        outside += not (0.0 <= shifted < 2.0 * math.pi)  # (NaN counts as outside)
        out[k] = shifted - math.pi
    if outside:
        for k in range(angles.shape[0]):
            out[k] = wrap_scalar_to_pi(angles[k])


# The reciprocals of the series' divisors, for ``small_turn`` (multiplying by them is
# cheaper than dividing, and vectorises to more lanes a cycle).
_S6, _S20, _S42, _S72 = 1.0 / 6.0, 1.0 / 20.0, 1.0 / 42.0, 1.0 / 72.0
_C12, _C30, _C56, _C90 = 1.0 / 12.0, 1.0 / 30.0, 1.0 / 56.0, 1.0 / 90.0


@njit(cache=True, inline="always")
def small_turn(angle: float) -> tuple[float, float]:
    """``(sin, cos)`` of a small ``angle`` (rad) by the Taylor series to the 9th and 10th
    power, multiplying by the reciprocals of the divisors: error < 1e-12 at 0.3 rad, at
    round-off below 0.1 rad. No branch and no library call, so loops of it vectorise; the
    caller keeps to ``|angle| <= SMALL_TURN_RAD`` (``rotate_unit`` divides instead, other last
    bits)."""
    a2 = angle * angle
    return (angle * (1.0 - a2 * _S6 * (1.0 - a2 * _S20 * (1.0 - a2 * _S42 * (1.0 - a2 * _S72)))),
            1.0 - a2 * 0.5 * (1.0 - a2 * _C12 * (1.0 - a2 * _C30 * (
                1.0 - a2 * _C56 * (1.0 - a2 * _C90)))))


#: Largest turn ``small_turn`` is used for, rad (``rotate_unit``'s switch too).
SMALL_TURN_RAD = 0.3


@njit(cache=True, inline="always")
def rotate_unit(c0: float, s0: float, angle: float) -> tuple[float, float]:
    """``(cos, sin)`` of ``psi0 + angle`` from ``c0 = cos psi0``, ``s0 = sin psi0``.

    For compiled integrators that turn a heading by a small step every sub-step: below
    0.3 rad the Taylor series of cos and sin (to the 10th and 9th power, error < 1e-12 at
    0.3 rad, at round-off below 0.1 rad) replaces two transcendental calls; above it the
    angle addition is done exactly. The result stays on the unit circle to the series' error,
    so headings do not drift in magnitude over long flights.
    """
    if abs(angle) > SMALL_TURN_RAD:
        ca, sa = math.cos(angle), math.sin(angle)
        return c0 * ca - s0 * sa, s0 * ca + c0 * sa
    a2 = angle * angle
    sin_a = angle * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0))))
    cos_a = 1.0 - a2 / 2.0 * (1.0 - a2 / 12.0 * (1.0 - a2 / 30.0 * (1.0 - a2 / 56.0
                                                                     * (1.0 - a2 / 90.0))))
    return c0 * cos_a - s0 * sin_a, s0 * cos_a + c0 * sin_a


def heading_vector(magnitude: float, heading_deg: float) -> NDArray[np.float64]:
    """``(2,)`` vector of ``magnitude`` pointing along ``heading_deg`` (measured like heading:
    (cos, sin) in the (x, z) plane), e.g. a wind from its speed and the direction it blows
    toward."""
    a = np.deg2rad(heading_deg)
    return magnitude * np.array([np.cos(a), np.sin(a)])
