"""Per-UAV turning radius that equalises path lengths at the least radius (Eq. (3)).

Eq. (3): with ``maxL = max_i L_i(R_min)``, choose each ``R_i`` in ``[R_min, R_max]`` so that
``|L_i(R_i) - maxL| < L_max`` while minimising ``sum_i R_i``. The longest UAV keeps R_min;
every other one takes the smallest radius at which its path grows to ``maxL``. Where no
radius gets there (short arcs: a bigger circle barely lengthens the path, the case that
motivates the intermediate point of Eq. (4)), it takes the smallest radius whose length is
within ``L_max`` of the longest it can reach, and Eq. (4) has to close the rest.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.atmosphere import GRAVITY_MPS2
from uav_coop_env.common.limits import flyable_radius_m
from uav_coop_env.geometry.dubins import (
    kernel_word_args,
    radius_grid_lengths,
    shortest_length_codes,
)
from uav_coop_env.planning.config import PlannerConfig

_BISECTION_STEPS = 40  # grid step / 2^40: far below a micrometre of radius


def _lengths(starts, goals, radii, words) -> NDArray[np.float64]:
    return shortest_length_codes(starts, goals, radii, words)[0]


def _bisect(starts, goals, lo, hi, target: float, words):
    """The radius bisection of Eq. (3) over ``[lo, hi]`` to ``target`` length, in one
    compiled call (``_bisection_kernel.bisect_radii``)."""
    from uav_coop_env.planning._bisection_kernel import bisect_radii

    allowed, paper = kernel_word_args(words)
    lo, hi = np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)
    bisect_radii(np.ascontiguousarray(starts, dtype=np.float64),
                 np.ascontiguousarray(goals, dtype=np.float64), lo, hi, target, allowed,
                 paper, _BISECTION_STEPS)
    return lo, hi


def optimise_turn_radii(starts: NDArray[np.float64], goals: NDArray[np.float64],
                        config: PlannerConfig) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Turning radius of each UAV by Eq. (3).

    Args:
        starts: ``(N, 3)`` start poses.
        goals: ``(N, 3)`` terminal slot poses.
        config: planner configuration (radius bounds, grid step, ``length_tolerance_m``).

    Returns:
        ``(radii, lengths)``: ``(N,)`` m each; ``lengths`` are the Dubins lengths at ``radii``.
    """
    n = starts.shape[0]
    r_min, r_max = config.min_turn_radius_m, config.max_turn_radius_m
    grid = np.arange(r_min, r_max, config.turn_radius_step_m)
    grid = np.append(grid, r_max) if grid.size == 0 or grid[-1] < r_max else grid
    grid_len = radius_grid_lengths(starts, goals, grid, config.words)
    target = grid_len[:, 0].max()
    tol = config.length_tolerance_m

    radii = np.full(n, r_min)
    reaches = grid_len >= target
    first = np.argmax(reaches, axis=1)
    crossing = reaches.any(axis=1) & (first > 0)
    # No grid radius reaches maxL: the smallest radius within tol of the best it can do.
    short = ~reaches.any(axis=1)
    best_reach = grid_len.max(axis=1, keepdims=True)
    radii[short] = grid[np.argmax(grid_len >= best_reach - tol, axis=1)][short]

    if crossing.any():
        idx = np.flatnonzero(crossing)
        lo, hi = grid[first[idx] - 1], grid[first[idx]]
        lo, hi = _bisect(starts[idx], goals[idx], lo, hi, float(target), config.words)
        # A jump in L(R) (the shortest word switching) can sit inside the bracket; then keep
        # whichever end is closer to maxL.
        l_lo = _lengths(starts[idx], goals[idx], lo, config.words)
        l_hi = _lengths(starts[idx], goals[idx], hi, config.words)
        radii[idx] = np.where(np.abs(l_hi - target) <= np.abs(l_lo - target), hi, lo)
    return radii, _lengths(starts, goals, radii, config.words)


def tightest_flyable_radius_m(config: PlannerConfig, design_wind_mps: float) -> float:
    """The tightest arc the vehicle can fly with a tailwind of ``design_wind_mps`` on it, m:
    at ground speed V0 + wind, n_max allows R = (V0 + w)^2 / (g n_max) (level turn)."""
    return flyable_radius_m(config.nominal_speed_mps + design_wind_mps, config.max_overload)


def check_flyable(radii_m: NDArray[np.float64], config: PlannerConfig,
                  design_wind_mps: float, wind_name: str = "design_wind_mps") -> None:
    """Raise ValueError if a planned radius needs more than ``config.max_overload`` at
    V0 + ``design_wind_mps`` (a tailwind on the arc), unless ``allow_infeasible_turns``.

    The one statement of the rule, for a plan's radii and for a configuration's tightest
    arc alike (``EnvConfig`` checks ``min_turn_radius_m`` against its strongest wind, named
    ``wind_name`` in the message)."""
    if config.allow_infeasible_turns:
        return
    speed = config.nominal_speed_mps + design_wind_mps
    need = tightest_flyable_radius_m(config, design_wind_mps)
    tight = float(np.min(radii_m))
    if tight < need:
        overload = speed * speed / (GRAVITY_MPS2 * tight)
        raise ValueError(
            f"a {tight:.0f} m arc needs n = {overload:.2f} > max_overload "
            f"{config.max_overload:g} at V0 + wind = {speed:.1f} m/s ({wind_name}="
            f"{design_wind_mps:g}); the tightest flyable radius is {need:.0f} m: raise "
            f"PlannerConfig.min_turn_radius_m (now {config.min_turn_radius_m:g} m), e.g. "
            f"planner={{'min_turn_radius_m': {math.ceil(need / 100) * 100}}}, lower "
            f"{wind_name}, or set allow_infeasible_turns=True")
