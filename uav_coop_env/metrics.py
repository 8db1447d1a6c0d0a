"""Episode metrics (DESIGN.md "Metrics"), pure functions over a recorded trajectory.

Within a decision step positions are interpolated linearly between the recorded states, so
an arrival's time and pose and the closest approach of two UAVs are found inside the step,
not rounded to it. ``closest_approach`` is the one place that geometry lives; the
environment uses it online to detect arrivals, the functions here use it offline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

SUCCESS_SPREAD_S = 5.0
"""Sec. 2.1: arrival time difference must not exceed 5 s."""
SUCCESS_HEADING_DEG = 5.0
"""Sec. 2.1: terminal heading deviation below 5 deg."""


def closest_approach(p0: NDArray[np.float64], p1: NDArray[np.float64],
                     goal: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Closest approach to ``goal`` of points moving linearly from ``p0`` to ``p1``.

    Args:
        p0, p1, goal: ``(..., 2)`` positions, m.

    Returns:
        ``(tau, distance)``, shaped ``(...)``: the fraction of the step in [0, 1] where the
        distance is smallest, and that distance, m.
    """
    d = p1 - p0
    r = p0 - goal
    dd = np.sum(d * d, axis=-1)
    tau = np.clip(-np.sum(r * d, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
    tau = np.where(dd > 0, tau, 0.0)
    closest = r + tau[..., None] * d
    return tau, np.sqrt(np.sum(closest * closest, axis=-1))


def pairwise_closest(p0: NDArray[np.float64], p1: NDArray[np.float64],
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Closest approach of every pair of UAVs within one step.

    Args:
        p0, p1: ``(..., N, 2)`` positions at the start and end of the step.

    Returns:
        ``(tau, distance)``, each ``(..., N, N)`` (the diagonal is meaningless).
    """
    r0 = p0[..., :, None, :] - p0[..., None, :, :]
    r1 = p1[..., :, None, :] - p1[..., None, :, :]
    return closest_approach(r0, r1, np.zeros(2))


@dataclass(frozen=True)
class Trajectory:
    """One recorded episode of N UAVs over T decision steps.

    Attributes:
        time_s: ``(T + 1,)`` times of the recorded states, s.
        positions_m: ``(T + 1, N, 2)`` plane positions (frozen after an agent ends).
        headings_rad: ``(T + 1, N)`` air-relative headings (continuous).
        speeds_mps: ``(T + 1, N)`` airspeeds.
        commands: ``(T, N, 2)`` executed commands (n_z, speed m/s) after limits, before bias.
        active: ``(T, N)`` whether each UAV was flying during each step.
        slots: ``(N, 3)`` terminal slot poses. target: ``(2,)`` ring centre.
        arrival_time_s: ``(N,)`` interpolated arrival times (NaN: did not arrive).
        arrival_pose: ``(N, 3)`` interpolated (x, z, psi) at arrival (NaN if none).
        collisions: ``(time_s, i, j, distance_m)`` for each collision.
    """

    time_s: NDArray[np.float64]
    positions_m: NDArray[np.float64]
    headings_rad: NDArray[np.float64]
    speeds_mps: NDArray[np.float64]
    commands: NDArray[np.float64]
    active: NDArray[np.bool_]
    slots: NDArray[np.float64]
    target: NDArray[np.float64]
    arrival_time_s: NDArray[np.float64]
    arrival_pose: NDArray[np.float64]
    collisions: tuple[tuple[float, int, int, float], ...] = ()


def arrival_time_spread_s(traj: Trajectory) -> float:
    """Max minus min arrival time over the agents that arrived (NaN if none did)."""
    t = traj.arrival_time_s[np.isfinite(traj.arrival_time_s)]
    return float(np.ptp(t)) if t.size else float("nan")


def terminal_heading_errors_deg(traj: Trajectory) -> NDArray[np.float64]:
    """``(N,)`` |heading at arrival - bearing from the arrival point to the centre|, deg."""
    pose = traj.arrival_pose
    bearing = np.arctan2(traj.target[1] - pose[:, 1], traj.target[0] - pose[:, 0])
    err = np.mod(pose[:, 2] - bearing + np.pi, 2 * np.pi) - np.pi
    return np.degrees(np.abs(err))


def max_terminal_heading_error_deg(traj: Trajectory) -> float:
    """Max over arrived agents of the terminal heading error, deg (NaN if none arrived)."""
    err = terminal_heading_errors_deg(traj)
    err = err[np.isfinite(err)]
    return float(err.max()) if err.size else float("nan")


def max_command_overload_change(traj: Trajectory) -> float:
    """Max over agents and consecutive steps of |n_z,cmd(k) - n_z,cmd(k-1)| while flying.

    The first command has no predecessor and is not counted (as in Table 3, where a Dubins
    path that starts on a 1 km arc would otherwise show a jump of ~1 from straight flight).
    """
    n = traj.commands[..., 0]
    both = traj.active[1:] & traj.active[:-1]
    if not both.any():
        return 0.0
    return float(np.abs(np.diff(n, axis=0))[both].max())


def path_lengths_m(traj: Trajectory) -> NDArray[np.float64]:
    """``(N,)`` ground path flown by each agent until it arrived (interpolated) or ended."""
    steps = np.linalg.norm(np.diff(traj.positions_m, axis=0), axis=-1)  # (T, N)
    weight = traj.active.astype(float)
    t0 = traj.time_s[:-1, None]
    dt = np.diff(traj.time_s)[:, None]
    # Steps from the arrival on count for the part flown before it (0 after it).
    frac = np.clip((traj.arrival_time_s[None, :] - t0) / dt, 0.0, 1.0)
    weight = np.where(np.isfinite(traj.arrival_time_s)[None, :], weight * frac, weight)
    return (steps * weight).sum(axis=0)


def mean_path_length_m(traj: Trajectory) -> float:
    """Mean over agents of the flown path length, m (Table 3's "mean path length")."""
    return float(path_lengths_m(traj).mean())


def min_separation_m(traj: Trajectory) -> float:
    """Smallest distance between two flying UAVs at any time (within-step interpolation)."""
    n = traj.positions_m.shape[1]
    if n < 2:
        return float("inf")
    _, dist = pairwise_closest(traj.positions_m[:-1], traj.positions_m[1:])  # (T, N, N)
    both = traj.active[:, :, None] & traj.active[:, None, :]
    both &= ~np.eye(n, dtype=bool)[None]
    return float(dist[both].min()) if both.any() else float("inf")


def terminal_miss_distance_m(traj: Trajectory) -> float:
    """Max over agents of its closest approach to its slot while flying, m."""
    _, dist = closest_approach(traj.positions_m[:-1], traj.positions_m[1:], traj.slots[:, :2])
    dist = np.where(traj.active, dist, np.inf)
    return float(dist.min(axis=0).max())


def episode_metrics(traj: Trajectory, collision_distance_m: float = 50.0) -> dict[str, float]:
    """Every metric of DESIGN.md for one episode (Python floats and bools)."""
    spread = arrival_time_spread_s(traj)
    heading = max_terminal_heading_error_deg(traj)
    all_arrived = bool(np.isfinite(traj.arrival_time_s).all())
    separation = min_separation_m(traj)
    no_collision = not traj.collisions and separation >= collision_distance_m
    return {
        "arrival_time_spread_s": spread,
        "max_terminal_heading_error_deg": heading,
        "max_command_overload_change": max_command_overload_change(traj),
        "mean_path_length_m": mean_path_length_m(traj),
        "min_separation_m": separation,
        "terminal_miss_distance_m": terminal_miss_distance_m(traj),
        "all_arrived": all_arrived,
        "success": bool(all_arrived and no_collision and spread < SUCCESS_SPREAD_S
                        and heading < SUCCESS_HEADING_DEG),
    }
