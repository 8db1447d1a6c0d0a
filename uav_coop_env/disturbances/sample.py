"""``Disturbance``: what the disturbances hand a plant for one decision step (the plants'
input type; ``model.DisturbanceModel`` produces them)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray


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
