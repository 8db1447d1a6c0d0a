"""What happens inside one decision step: arrivals and collisions.

Positions move linearly within a step (the plants' 0.5 s step is short against every turn),
so each event has a time inside it: the fraction ``tau`` of the step at the closest approach.

- **Arrival**: a flying UAV's closest approach to its slot within the step is within the
  capture radius (and not at the step's very end, which the next step sees first).
- **Collision**: two flying UAVs come closer than the collision distance.
- Where both happen to one UAV in a step, whichever came first counts.

The environments compute them inside the step's compiled bookkeeping
(``_bookkeeping_kernel.py``); ``detect_events`` is the same rule in numpy, the reference the
tests hold the kernel to (and a readable statement of it).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.sim._step_kernels import step_events


class StepEvents(NamedTuple):
    """Events of one step for B episodes x N UAVs."""

    arrived: NDArray[np.bool_]          #: (B, N) arrived in this step
    collided: NDArray[np.bool_]         #: (B, N) collided in this step (and did not arrive)
    arrival_tau: NDArray[np.float64]    #: (B, N) fraction of the step at the slot approach
    #: (B, N, 3) pose (x, z, psi) at the arrival (NaN where none); None: nobody arrived
    arrival_pose: NDArray[np.float64] | None
    nearest_m: NDArray[np.float64]      #: (B, N) closest approach to any flying UAV, m
    #: (episode, tau, i, j, distance m) of every pair closer than the collision distance
    collisions: list[tuple[int, float, int, int, float]]


def detect_events(pos0: NDArray[np.float64], pos1: NDArray[np.float64],
                  psi0: NDArray[np.float64], psi1: NDArray[np.float64],
                  slots: NDArray[np.float64], flying: NDArray[np.bool_],
                  capture_radius_m: float, collision_distance_m: float) -> StepEvents:
    """The step's events (module docstring).

    Args:
        pos0: ``(B, N, 2)`` positions at the step's start, m.
        pos1: ``(B, N, 2)`` positions at its end, m.
        psi0: ``(B, N)`` headings at the start, rad.
        psi1: ``(B, N)`` headings at the end, rad (interpolated for the arrival pose).
        slots: ``(B, N, 3)`` slot poses.
        flying: ``(B, N)`` UAVs flying during the step.
        capture_radius_m: arrival radius around the slot, m.
        collision_distance_m: collision distance, m.
    """
    b, n = flying.shape
    tau, dist = np.empty((b, n)), np.empty((b, n))
    tau_pair, d_pair = np.empty((b, n, n)), np.empty((b, n, n))
    step_events(pos0, pos1, slots, flying, tau, dist, tau_pair, d_pair)
    arrived = flying & (dist <= capture_radius_m) & (tau < 1.0)
    crash_pair = d_pair < collision_distance_m
    collided = crash_pair.any(axis=2)
    collisions: list[tuple[int, float, int, int, float]] = []
    if collided.any():
        crash_tau = np.where(crash_pair, tau_pair, np.inf).min(axis=2)
        arrived &= ~collided | (tau < crash_tau)  # whichever happened first
        collided &= ~arrived
        collisions = [(int(e), float(tau_pair[e, i, j]), int(i), int(j), float(d_pair[e, i, j]))
                      for e, i, j in np.argwhere(np.triu(crash_pair))]
    pose = None
    if arrived.any():
        at = pos0 + tau[..., None] * (pos1 - pos0)
        heading = psi0 + tau * (psi1 - psi0)
        pose = np.where(arrived[..., None], np.concatenate([at, heading[..., None]], -1), np.nan)
    return StepEvents(np.asarray(arrived), np.asarray(collided), tau, pose,
                      d_pair.min(axis=2), collisions)
