"""Terminal slots on a ring around the target, and the traversal search that places them.

Sec. 3.1.2: "The terminal point is selected using a traversal-based search strategy grounded
in Dubins curves": N slots evenly spaced on a ring, each heading at the centre (Sec. 2.1,
Fig. 1); the ring rotation, the ring radius within the annulus and the UAV-to-slot assignment
are chosen to minimise the variance of the UAVs' Dubins lengths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.common.angles import TWO_PI, wrap_to_pi
from uav_coop_env.geometry.dubins import all_pairs_lengths, shortest_length_codes
from uav_coop_env.planning.assignment import min_variance_assignments
from uav_coop_env.planning.config import PlannerConfig


def ring_slots(n: int, radius_m: ArrayLike, rotation_rad: ArrayLike,
               target: ArrayLike = (0.0, 0.0)) -> NDArray[np.float64]:
    """Poses of ``n`` slots evenly spaced on a ring, each heading at the ring's centre.

    Slot j sits at bearing ``rotation + 2*pi*j/n`` from the target; its heading is that
    bearing plus pi, in ``[0, 2*pi)``.

    Args:
        n: number of slots, >= 1.
        radius_m: ring radius, m; scalar or any shape S (broadcast with ``rotation_rad``).
        rotation_rad: bearing of slot 0, rad; scalar or shape S.
        target: ring centre ``(x_m, z_m)``.

    Returns:
        ``S + (n, 3)`` poses ``(x_m, z_m, psi_rad)``.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1 slot; got {n}")
    radius, rotation = np.broadcast_arrays(np.asarray(radius_m, dtype=np.float64),
                                           np.asarray(rotation_rad, dtype=np.float64))
    bearing = rotation[..., None] + TWO_PI * np.arange(n) / n
    centre = np.asarray(target, dtype=np.float64)
    slots = np.empty(bearing.shape + (3,))
    slots[..., 0] = centre[0] + radius[..., None] * np.cos(bearing)
    slots[..., 1] = centre[1] + radius[..., None] * np.sin(bearing)
    slots[..., 2] = np.mod(bearing + np.pi, TWO_PI)
    return slots


@dataclass(frozen=True)
class SlotChoice:
    """Outcome of the terminal-slot search.

    Attributes:
        ring_radius_m: chosen ring radius, m.
        rotation_rad: bearing of ring slot 0 from the target, rad.
        slots: ``(N, 3)`` ring slot poses in ring order.
        assignment: ``(N,)`` ring slot index of each UAV.
        lengths_m: ``(N,)`` Dubins length of each UAV to its slot at the minimum radius, m.
        variance_m2: variance of ``lengths_m``, m^2.
    """

    ring_radius_m: float
    rotation_rad: float
    slots: NDArray[np.float64]
    assignment: NDArray[np.intp]
    lengths_m: NDArray[np.float64]
    variance_m2: float

    @property
    def goals(self) -> NDArray[np.float64]:
        """``(N, 3)`` slot pose assigned to each UAV, in UAV order."""
        return self.slots[self.assignment]


def assigned_choice(starts: NDArray[np.float64], slots: NDArray[np.float64],
                    ring_radius_m: float, rotation_rad: float, assignment: ArrayLike,
                    config: PlannerConfig) -> SlotChoice:
    """The ``SlotChoice`` of a given ring and assignment (no search), its lengths at R_min.

    Args:
        starts: ``(M, 3)`` start poses of the UAVs assigned.
        slots: ``(N, 3)`` ring slot poses (``ring_slots``), N >= M.
        ring_radius_m: the ring's radius, m.
        rotation_rad: bearing of slot 0, rad.
        assignment: ``(M,)`` ring slot index of each UAV.
        config: planner configuration (R_min and the words).
    """
    index = np.asarray(assignment, dtype=np.intp)
    lengths, _ = shortest_length_codes(starts, slots[index], config.min_turn_radius_m,
                                       config.words)
    return SlotChoice(ring_radius_m=float(ring_radius_m), rotation_rad=float(rotation_rad),
                      slots=slots, assignment=index, lengths_m=lengths,
                      variance_m2=float(np.var(lengths)))


def candidate_ring_radii(config: PlannerConfig) -> NDArray[np.float64]:
    """Ring radii searched: the fixed radius, or the annulus in ``terminal_radius_step_m``."""
    if config.terminal_radius_range_m is None:
        return np.array([config.terminal_radius_m])
    low, high = config.terminal_radius_range_m
    n_steps = int(np.floor((high - low) / config.terminal_radius_step_m + 1e-9))
    radii = low + config.terminal_radius_step_m * np.arange(n_steps + 1)
    return np.asarray(radii if np.isclose(radii[-1], high) else np.append(radii, high),
                      dtype=np.float64)


def choose_terminal_slots(starts: NDArray[np.float64], target: NDArray[np.float64],
                          config: PlannerConfig) -> SlotChoice:
    """The best slot choice of the traversal search (``slot_candidates``' first)."""
    return slot_candidates(starts, target, config, 1)[0]


def slot_candidates(starts: NDArray[np.float64], target: NDArray[np.float64],
                    config: PlannerConfig, count: int,
                    min_separation_deg: float = 5.0) -> list[SlotChoice]:
    """Traversal search over ring rotation, ring radius and assignment (Sec. 3.1.2).

    Rotations run over ``[0, 2*pi/N)`` only: turning the ring by ``2*pi/N`` gives the same
    slots renumbered, which the assignment search already covers. Lengths use the minimum
    turning radius (the radius step, Eq. (3), comes after). Ties go to the first candidate
    (smallest rotation, then smallest radius). Returns the ``count`` best choices, best
    first, whose ring rotations differ pairwise by at least ``min_separation_deg`` (modulo
    the 2 pi / N symmetry): the alternatives ``plan_cooperative`` falls back on.

    Args:
        starts: ``(N, 3)`` start poses.
        target: ``(2,)`` ring centre, m.
        config: planner configuration.
        count: how many choices to return at most.
        min_separation_deg: least ring-rotation difference between two choices, deg.
    """
    n = starts.shape[0]
    step = np.deg2rad(config.ring_rotation_step_deg)
    rotations = np.arange(0.0, TWO_PI / n - 1e-12, step)
    radii = candidate_ring_radii(config)
    rot_grid, rad_grid = np.meshgrid(rotations, radii, indexing="ij")
    slots = ring_slots(n, rad_grid.ravel(), rot_grid.ravel(), target)  # (C, N, 3)
    n_cand = slots.shape[0]
    lengths = all_pairs_lengths(starts, slots, config.min_turn_radius_m, config.words)
    perms, variances = min_variance_assignments(lengths, config.exact_assignment_max_n)
    rot_flat, rad_flat = rot_grid.ravel(), rad_grid.ravel()
    picked: list[int] = []
    # Alternatives differ in rotation (a ring turned by 1 deg plans almost the same paths):
    # a candidate is open while its rotation is far enough from every one picked so far
    # (each pick closes its neighbours, in one array operation).
    still_open = np.ones(n_cand, dtype=bool)
    for c in np.argsort(variances, kind="stable").tolist():
        if not still_open[c]:
            continue
        picked.append(c)
        if len(picked) == count:
            break
        gap = np.degrees(np.abs(wrap_to_pi(n * (rot_flat - rot_flat[c]))))
        still_open &= gap / n >= min_separation_deg
    return [SlotChoice(ring_radius_m=float(rad_flat[c]), rotation_rad=float(rot_flat[c]),
                       slots=slots[c], assignment=perms[c],
                       lengths_m=lengths[c, np.arange(n), perms[c]],
                       variance_m2=float(variances[c])) for c in picked]
