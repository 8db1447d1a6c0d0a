"""Initial conditions: the paper's Table 2 scenario and seeded random starts (Sec. 4.1).

The environment issue grows this into full scenario objects (wind, bias, turbulence); the
planner and CLI only need start poses and the target.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Table 2: start positions (m) and headings (deg) of UAVs 1-4, target at the origin.
PAPER_START_POSITIONS_M = ((22348.5, 930.6), (13951.5, -17236.5), (21679.9, -4101.7),
                           (20983.9, 9504.7))
PAPER_START_HEADINGS_DEG = (185.7, 126.8, 136.5, 344.3)
PAPER_TARGET_M = (0.0, 0.0)
#: Table 2: wind 5.7 m/s blowing toward 7.6 deg (measured like heading, DESIGN.md).
PAPER_WIND_SPEED_MPS = 5.7
PAPER_WIND_DIRECTION_DEG = 7.6


def paper_starts() -> NDArray[np.float64]:
    """``(4, 3)`` start poses ``(x_m, z_m, psi_rad)`` of Table 2."""
    pos = np.array(PAPER_START_POSITIONS_M)
    return np.column_stack([pos, np.deg2rad(PAPER_START_HEADINGS_DEG)])


def random_starts(n: int, rng: np.random.Generator,
                  distance_range_m: tuple[float, float] = (20000.0, 22000.0),
                  bearing_range_deg: tuple[float, float] = (-45.0, 45.0),
                  target: tuple[float, float] = (0.0, 0.0)) -> NDArray[np.float64]:
    """Random start poses as in the Monte Carlo of Sec. 4.1.

    Positions are uniform in area over the annular sector ``distance_range_m`` x
    ``bearing_range_deg`` (bearing from the target, measured like heading; the paper's Fig. 5
    draws one sector on the +x side, whose exact width it does not state); headings are
    uniform over 0-360 deg.

    Args:
        n: number of UAVs. rng: the episode's generator (the only source of randomness).

    Returns:
        ``(n, 3)`` poses ``(x_m, z_m, psi_rad)``.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
    if n < 1:
        raise ValueError(f"n must be >= 1; got {n}")
    r0, r1 = distance_range_m
    if not 0 < r0 <= r1:
        raise ValueError(f"distance_range_m must satisfy 0 < low <= high; got {distance_range_m}")
    radius = np.sqrt(rng.uniform(r0 * r0, r1 * r1, n))
    bearing = np.deg2rad(rng.uniform(*bearing_range_deg, n))
    heading = rng.uniform(0.0, 2.0 * np.pi, n)
    return np.column_stack([target[0] + radius * np.cos(bearing),
                            target[1] + radius * np.sin(bearing), heading])
