"""Reference-path following: the nominal command of ``action_mode="residual"``.

The L1 guidance law (Park, Deyst & How, 2004; the family of the paper's Ref. [23] path
followers): aim at the point L1 metres further along the path and command the lateral
acceleration ``a = 2 V_g^2 sin(eta) / L1``, where eta is the angle from the ground track to
the aim point. It follows arcs and lines, and because it acts on the ground track it holds the
path in wind. Pure numpy over ``(B, N)`` arrays.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.atmosphere import GRAVITY_MPS2
from uav_coop_env.reference_table import Projection, ReferenceTable

#: L1 distance, m: half the smallest turning radius (1 km) tracks its arcs with a small lag
#: and gives a straight-line response damped at 0.707 (the law's property).
L1_DISTANCE_M = 500.0


def l1_overload(table: ReferenceTable, proj: Projection, pos: NDArray[np.float64],
                ground_velocity: NDArray[np.float64], max_overload: float,
                l1_m: float = L1_DISTANCE_M) -> NDArray[np.float64]:
    """Overload command ``(B, N)`` that steers each UAV onto its reference path.

    Args:
        table, proj: reference paths and where each UAV is on them.
        pos: ``(B, N, 2)`` positions, m. ground_velocity: ``(B, N, 2)``, m/s.
        max_overload: |n_z| limit.
    """
    aim_x, aim_z, _ = table.point(proj.s + l1_m)
    los = np.arctan2(aim_z - pos[..., 1], aim_x - pos[..., 0])
    track = np.arctan2(ground_velocity[..., 1], ground_velocity[..., 0])
    eta = np.mod(los - track + np.pi, 2 * np.pi) - np.pi
    vg2 = np.sum(ground_velocity * ground_velocity, axis=-1)
    n = 2.0 * vg2 * np.sin(eta) / (GRAVITY_MPS2 * l1_m)
    # Beyond 90 deg off the aim point the law would ease off; turn as hard as allowed instead.
    n = np.where(np.abs(eta) > np.pi / 2, np.sign(eta) * max_overload, n)
    return np.clip(n, -max_overload, max_overload)
