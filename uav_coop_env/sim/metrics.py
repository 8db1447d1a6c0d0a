"""Episode metrics, pure functions: one definition of each, used online by the core and
offline on a recorded trajectory (definitions in ``docs/design.md``, "Metrics").

- An arrival is the first closest approach within the capture radius; its time and pose are
  interpolated inside the step (``closest_approach`` is the one place that geometry lives).
- Arrival spread and terminal heading error are defined only when every UAV arrived (NaN
  otherwise), and such an episode fails.
- The largest command change counts the first command against the trim command
  (``TRIM_OVERLOAD``): the UAVs start in trimmed level flight.

The array-level functions (``spread_of``, ``heading_errors_of``, ``max_heading_error_of``,
``success_of``, ``overload_changes``) are the rules; the trajectory functions apply them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.angles import wrap_to_pi
from uav_coop_env.common.limits import TRIM_OVERLOAD

SUCCESS_SPREAD_S = 5.0
"""Sec. 2.1: arrival time difference must not exceed 5 s."""
SUCCESS_HEADING_DEG = 5.0
"""Sec. 2.1: terminal heading deviation below 5 deg."""


def closest_approach(p0: NDArray[np.float64], p1: NDArray[np.float64],
                     goal: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Closest approach to ``goal`` of points moving linearly from ``p0`` to ``p1``.

    Args:
        p0: ``(..., 2)`` positions at the start of the step, m.
        p1: ``(..., 2)`` positions at its end, m.
        goal: ``(..., 2)`` the point approached, m.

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
        p0: ``(..., N, 2)`` positions at the start of the step, m.
        p1: ``(..., N, 2)`` positions at its end, m.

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
        lost: ``(N,)`` UAVs lost to a fault (``faults.py``); None: none. The metrics are
            over the UAVs not lost.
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
    lost: NDArray[np.bool_] | None = None

    @property
    def counted(self) -> NDArray[np.bool_]:
        """``(N,)`` the UAVs the metrics are over: those not lost."""
        n = self.arrival_time_s.shape[0]
        return np.ones(n, dtype=bool) if self.lost is None else ~np.asarray(self.lost, bool)


# ----- array-level definitions: the one place each rule lives (the core uses them online) ---
def spread_of(arrival_time_s: NDArray[np.float64]) -> NDArray[np.float64]:
    """Arrival time spread, s: max - min over the N agents, defined only when every agent
    arrived (NaN otherwise: a team with a UAV missing has no arrival spread).

    Args:
        arrival_time_s: ``(..., N)`` arrival times (NaN: did not arrive).

    Returns:
        ``(...)`` spreads.
    """
    t = np.asarray(arrival_time_s, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        spread = t.max(axis=-1) - t.min(axis=-1)
    return np.where(np.isfinite(t).all(axis=-1), spread, np.nan)


def heading_errors_of(arrival_pose: NDArray[np.float64], target: NDArray[np.float64]
                      ) -> NDArray[np.float64]:
    """``(..., N)`` |heading at arrival - bearing from the arrival point to the centre|, deg
    (NaN where the agent did not arrive).

    Args:
        arrival_pose: ``(..., N, 3)`` interpolated (x, z, psi) at arrival.
        target: ``(..., 2)`` ring centre, m.
    """
    pose = np.asarray(arrival_pose, dtype=np.float64)
    centre = np.asarray(target, dtype=np.float64)[..., None, :]
    bearing = np.arctan2(centre[..., 1] - pose[..., 1], centre[..., 0] - pose[..., 0])
    return np.degrees(np.abs(wrap_to_pi(pose[..., 2] - bearing)))


def max_heading_error_of(errors_deg: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(...)`` max over agents of ``errors_deg`` ``(..., N)``, defined only when every agent
    arrived (NaN otherwise)."""
    e = np.asarray(errors_deg, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        worst = e.max(axis=-1)
    return np.where(np.isfinite(e).all(axis=-1), worst, np.nan)


def success_of(all_arrived: bool, collided: bool, spread_s: float, heading_deg: float) -> bool:
    """Sec. 2.1's mission: every UAV arrived, spread < 5 s, heading error < 5 deg, and no
    collision. Undefined (NaN) spread or heading fails."""
    return bool(all_arrived and not collided and spread_s < SUCCESS_SPREAD_S
                and heading_deg < SUCCESS_HEADING_DEG)


def overload_changes(commands: NDArray[np.float64], active: NDArray[np.bool_]
                     ) -> NDArray[np.float64]:
    """``(T, N)`` |n_z,cmd(k) - n_z,cmd(k-1)| of each flying step (0 where not flying), with
    n_z,cmd(-1) = ``TRIM_OVERLOAD``: the first command counts against trimmed flight.

    Args:
        commands: ``(T, N, 2)`` executed (n_z, speed) commands.
        active: ``(T, N)`` bool, the UAV was flying at that step.
    """
    n = np.asarray(commands, dtype=np.float64)[..., 0]
    previous = np.concatenate([np.full((1,) + n.shape[1:], TRIM_OVERLOAD), n[:-1]], axis=0)
    return np.where(active, np.abs(n - previous), 0.0)


# ----- metrics of a recorded trajectory --------------------------------------------------------
def arrival_time_spread_s(traj: Trajectory) -> float:
    """Max minus min arrival time, s; NaN unless every agent (not lost) arrived."""
    return float(spread_of(traj.arrival_time_s[traj.counted]))


def terminal_heading_errors_deg(traj: Trajectory) -> NDArray[np.float64]:
    """``(N,)`` |heading at arrival - bearing from the arrival point to the centre|, deg
    (NaN for an agent that did not arrive)."""
    errors = heading_errors_of(traj.arrival_pose, traj.target)
    return np.where(np.isfinite(traj.arrival_time_s), errors, np.nan)


def max_terminal_heading_error_deg(traj: Trajectory) -> float:
    """Max over agents (not lost) of the terminal heading error, deg; NaN unless every one
    of them arrived."""
    return float(max_heading_error_of(terminal_heading_errors_deg(traj)[traj.counted]))


def max_command_overload_change(traj: Trajectory) -> float:
    """Max over agents and flying steps of |n_z,cmd(k) - n_z,cmd(k-1)|, the first step
    included (against the trim command ``TRIM_OVERLOAD``): a controller that opens with a
    jump onto an arc shows that jump."""
    changes = overload_changes(traj.commands, traj.active)
    return float(changes.max()) if changes.size else 0.0


def fraction_of_steps_at(traj: Trajectory, overload_change_limit: float | None = None,
                         max_overload: float | None = None, tol: float = 1e-6) -> float:
    """Share of the flying steps (agents x steps) at which a limit was binding: the command
    change reached ``overload_change_limit`` (a controller's own rate limit), or the command
    reached ``max_overload`` in magnitude (saturation). Give exactly one of them.

    A metric that equals a controller's limit is that limit, not a result; this says how
    often the limit decided the command.
    """
    if (overload_change_limit is None) == (max_overload is None):
        raise ValueError("give exactly one of overload_change_limit and max_overload")
    flying = np.asarray(traj.active, dtype=bool)
    if not flying.any():
        return 0.0
    if overload_change_limit is not None:
        hit = overload_changes(traj.commands, flying) >= overload_change_limit - tol
    elif max_overload is not None:
        hit = np.abs(np.asarray(traj.commands)[..., 0]) >= max_overload - tol
    return float((hit & flying).sum() / flying.sum())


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
    """Mean over agents (not lost) of the flown path length, m (Table 3's "mean path
    length")."""
    return float(path_lengths_m(traj)[traj.counted].mean())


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
    """Max over agents (not lost) of its closest approach to its slot while flying, m."""
    _, dist = closest_approach(traj.positions_m[:-1], traj.positions_m[1:], traj.slots[:, :2])
    dist = np.where(traj.active, dist, np.inf)
    return float(dist.min(axis=0)[traj.counted].max())


def episode_metrics(traj: Trajectory, collision_distance_m: float = 50.0) -> dict[str, float]:
    """Every episode metric (``docs/design.md``) for one episode, as Python floats and bools.

    Spread and heading error are NaN unless every UAV arrived; such an episode fails. UAVs
    lost to a fault (``traj.lost``) are left out of every metric but the separation and
    the command change (which count while they flew)."""
    spread = arrival_time_spread_s(traj)
    heading = max_terminal_heading_error_deg(traj)
    all_arrived = bool(np.isfinite(traj.arrival_time_s[traj.counted]).all())
    separation = min_separation_m(traj)
    collided = bool(traj.collisions) or separation < collision_distance_m
    return {
        "arrival_time_spread_s": spread,
        "max_terminal_heading_error_deg": heading,
        "max_command_overload_change": max_command_overload_change(traj),
        "mean_path_length_m": mean_path_length_m(traj),
        "min_separation_m": separation,
        "terminal_miss_distance_m": terminal_miss_distance_m(traj),
        "all_arrived": all_arrived,
        "success": success_of(all_arrived, collided, spread, heading),
    }


def online_episode_metrics(arrival_time_s: NDArray[np.float64],
                           heading_errors_deg: NDArray[np.float64], max_overload_change: float,
                           min_separation_m: float, collided: bool) -> dict[str, float]:
    """The episode metrics that need no recorded trajectory, by the rules above.

    Args:
        arrival_time_s: ``(N,)`` arrival times (NaN: not arrived), s.
        heading_errors_deg: ``(N,)`` terminal heading errors (NaN: not arrived), deg.
        max_overload_change: largest |command change| of the episode (from trim).
        min_separation_m: smallest distance between two UAVs, m.
        collided: a pair came within the collision distance.
    """
    spread = float(spread_of(arrival_time_s))
    heading = float(max_heading_error_of(heading_errors_deg))
    all_arrived = bool(np.isfinite(arrival_time_s).all())
    return {
        "arrival_time_spread_s": spread,
        "max_terminal_heading_error_deg": heading,
        "max_command_overload_change": float(max_overload_change),
        "min_separation_m": float(min_separation_m),
        "all_arrived": all_arrived,
        "success": success_of(all_arrived, collided, spread, heading),
    }


def finite_or_none(metrics: dict[str, Any]) -> dict[str, Any]:
    """``metrics`` with NaN (an undefined metric) replaced by None: None == None, NaN != NaN."""
    return {k: (None if isinstance(v, float) and v != v else v) for k, v in metrics.items()}
