"""The static cooperative planner (paper Sec. 3.1.2): slots, radii, intermediate points.

``plan_cooperative`` runs the paper's three steps in order, each in its own module:

1. ``slots.slot_candidates``: ring rotation / radius / assignment (traversal search).
2. ``radius.optimise_turn_radii``: per-UAV turning radius (Eq. (3)).
3. ``intermediate``: virtual intermediate point and its heading (Eq. (4)), then (beyond the
   paper, on by default) a continuous refinement to one common length.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uav_coop_env.geometry.dubins_path import shortest_paths
from uav_coop_env.geometry.reference_path import ReferencePath
from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.deconflict import better_plan, deconflicted, is_clear
from uav_coop_env.planning.intermediate import (
    min_variance_selection,
    refine_to_common_length,
    split_lengths,
)
from uav_coop_env.planning.plan_types import CooperativePlan, UAVPlan
from uav_coop_env.planning.radius import check_flyable, optimise_turn_radii
from uav_coop_env.planning.slots import (
    SlotChoice,
    assigned_choice,
    ring_slots,
    slot_candidates,
)


def _validate_inputs(starts: ArrayLike, target: ArrayLike):
    s = np.asarray(starts, dtype=np.float64)
    if s.ndim != 2 or s.shape[1] != 3 or s.shape[0] < 1:
        raise ValueError(f"starts must have shape (N, 3) as (x_m, z_m, psi_rad), N >= 1; "
                         f"got shape {np.shape(starts)}")
    if not np.isfinite(s).all():
        raise ValueError(f"starts must be finite; got {s.tolist()}")
    t = np.asarray(target, dtype=np.float64)
    if t.shape != (2,) or not np.isfinite(t).all():
        raise ValueError(f"target must be a finite (x_m, z_m) pair; got {target!r}")
    return s, t


def _pose(q: NDArray[np.float64]) -> tuple[float, float, float]:
    """A pose row as a tuple of floats ``(x_m, z_m, psi_rad)``."""
    return float(q[0]), float(q[1]), float(q[2])


def _midpoints(paths) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(N, 2)`` midpoint positions (by arc length) and ``(N,)`` tangent headings there."""
    samples = np.array([p.pose_at(0.5 * p.length)[:3] for p in paths])
    positions = samples[:, :2]
    tangents = np.mod(samples[:, 2], 2.0 * np.pi)
    return positions, tangents


def plan_cooperative(starts: ArrayLike, target: ArrayLike = (0.0, 0.0),
                     config: PlannerConfig | None = None,
                     rng: np.random.Generator | None = None,
                     design_wind_mps: float = 0.0) -> CooperativePlan:
    """Plan equal-length reference paths from ``starts`` to slots around ``target``.

    Args:
        starts: ``(N, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        target: ring centre ``(x_m, z_m)``.
        config: planner parameters (defaults: Table 2 and the choices in ``PlannerConfig``).
        rng: accepted so that every planner takes the same arguments; this planner is
            deterministic (exhaustive searches, ties broken by order) and draws nothing.
        design_wind_mps: the strongest mean wind the plan will be flown in, m/s: every arc
            must be flyable at V0 plus this (``radius.check_flyable``; ValueError if not).

    Returns:
        The ``CooperativePlan``.
    """
    cfg = PlannerConfig() if config is None else config
    if not isinstance(cfg, PlannerConfig):
        raise TypeError(f"config must be a PlannerConfig; got {type(config).__name__}")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator or None; got {type(rng).__name__}")
    s, t = _validate_inputs(starts, target)
    return _plan(s, t, cfg, design_wind_mps, departures=True)


def plan_to_assigned_slots(starts: ArrayLike, plan: CooperativePlan,
                           uav_indices: ArrayLike, config: PlannerConfig,
                           design_wind_mps: float = 0.0) -> CooperativePlan:
    """Equal-length paths from ``starts`` to the slots ``plan`` assigned to the UAVs
    ``uav_indices``: Eq. (3) and Eq. (4) for those slots as they are (no slot search), e.g.
    to re-plan a team in flight from where it is (``baselines.replan``).

    Args:
        starts: ``(M, 3)`` poses ``(x_m, z_m, psi_rad)`` of the UAVs ``uav_indices``.
        plan: the plan whose ring and assignment are kept.
        uav_indices: ``(M,)`` which of ``plan``'s UAVs, in the order of ``starts``.
        config: planner parameters (e.g. a larger ``min_turn_radius_m`` than the plan's).
        design_wind_mps: as for ``plan_cooperative``.

    Returns:
        A ``CooperativePlan`` of the M UAVs, in the order of ``starts``; ValueError where an
        arc it needs is not flyable.
    """
    s, t = _validate_inputs(starts, plan.target)
    index = np.asarray(uav_indices, dtype=np.intp)
    if index.shape != (s.shape[0],) or not ((index >= 0) & (index < len(plan.uavs))).all():
        raise ValueError(f"uav_indices must be {s.shape[0]} indices of the plan's "
                         f"{len(plan.uavs)} UAVs; got {np.asarray(uav_indices).tolist()}")
    slots = ring_slots(len(plan.uavs), plan.ring_radius_m, plan.ring_rotation_rad, plan.target)
    choice = assigned_choice(s, slots, plan.ring_radius_m, plan.ring_rotation_rad,
                             [plan.uavs[i].slot_index for i in index], config)
    return _plan_to_slots(s, t, choice, config, design_wind_mps)


def _plan(s: NDArray[np.float64], t: NDArray[np.float64], cfg: PlannerConfig,
          design_wind_mps: float, departures: bool) -> CooperativePlan:
    """``plan_cooperative`` on validated inputs (``departures``: whether deconfliction may
    put departure legs in front; not when planning from the end of those legs)."""
    # The paper's traversal search picks the slots of least length variance at R_min; when
    # Eq. (3) and Eq. (4) cannot then equalise the lengths (the Dubins length jumps where the
    # shortest word switches), the next-best slot choices are tried (beyond the paper).
    # One traversal search for every choice that may be planned (the list is prefix-stable:
    # its first ``slot_alternatives`` are those the paper's fallback tries).
    count = max(cfg.slot_alternatives, cfg.deconflict_alternatives if cfg.deconflict else 0)
    choices = slot_candidates(s, t, cfg, count)
    best: CooperativePlan | None = None
    used = 0
    for choice in choices[:cfg.slot_alternatives]:
        plan = _plan_to_slots(s, t, choice, cfg, design_wind_mps)
        used += 1
        if best is None or plan.length_spread_m < best.length_spread_m:
            best = plan
        if best.length_spread_m <= cfg.length_tolerance_m:
            break
    assert best is not None
    if cfg.deconflict:
        best = _deconflict(best, s, t, cfg, choices[used:], design_wind_mps, departures)
    return best


def _deconflict(plan: CooperativePlan, s: NDArray[np.float64], t: NDArray[np.float64],
                cfg: PlannerConfig, choices: list[SlotChoice], design_wind_mps: float,
                departures: bool) -> CooperativePlan:
    """``deconflict.deconflicted`` on ``plan`` with ``cfg``'s objective; for
    "sum-then-worst-first", the summed search, then, where its plan is not clear, the
    worst-first search too, and the plan whose worst pair keeps more of the two. With
    ``cfg.deconflict_retry_swaps``, where that plan is still not clear, all of it once more
    with that many swaps (and ``cfg.deconflict_retry_departure_s``'s legs where it names
    them), and the better plan of the two tries."""
    # The plans' judge: worst pair first for the combined objective, else the objective's own.
    judge = (dataclasses.replace(cfg, deconflict_objective="worst-first")
             if cfg.deconflict_objective == "sum-then-worst-first" else cfg)

    def search(objective: str, swaps: int, durations: tuple[float, ...]) -> CooperativePlan:
        c = dataclasses.replace(cfg, deconflict_objective=objective, deconflict_swaps=swaps,
                                deconflict_departure_s=durations, deconflict_retry_swaps=0,
                                deconflict_retry_departure_s=())
        # Plans from the departure legs' ends (stage 3) get a quarter of the swap budget
        # each, so that the legs' few tries cost about as much as the swaps before them.
        inner = dataclasses.replace(c, deconflict_swaps=swaps // 4)
        return deconflicted(
            plan, s, c, choices,
            plan_to=lambda choice: _plan_to_slots(s, t, choice, c, design_wind_mps),
            plan_from=(lambda virtual: _plan(virtual, t, inner, design_wind_mps, False))
            if departures else None)

    def attempt(swaps: int, durations: tuple[float, ...]) -> CooperativePlan:
        if cfg.deconflict_objective != "sum-then-worst-first":
            return search(cfg.deconflict_objective, swaps, durations)
        summed = search("sum", swaps, durations)
        if is_clear(summed, s, judge):
            return summed
        return better_plan(summed, search("worst-first", swaps, durations), s, judge)

    first = attempt(cfg.deconflict_swaps, cfg.deconflict_departure_s)
    if cfg.deconflict_retry_swaps == 0 or is_clear(first, s, judge):
        return first
    retry = attempt(cfg.deconflict_retry_swaps,
                    cfg.deconflict_retry_departure_s or cfg.deconflict_departure_s)
    return better_plan(first, retry, s, judge)


def _plan_to_slots(s: NDArray[np.float64], t: NDArray[np.float64], choice: SlotChoice,
                   cfg: PlannerConfig, design_wind_mps: float) -> CooperativePlan:
    """Eq. (3) and Eq. (4) for one choice of slots."""
    n = s.shape[0]
    goals = choice.goals
    spreads = {"slots": float(np.ptp(choice.lengths_m))}
    radii, lengths = optimise_turn_radii(s, goals, cfg)
    check_flyable(radii, cfg, design_wind_mps)
    spreads["radius"] = float(np.ptp(lengths))

    direct = shortest_paths(s, goals, radii, cfg.words)
    if not cfg.use_intermediate_point:
        paths = [ReferencePath((p,)) for p in direct]
        intermediates: list[tuple[float, float, float] | None] = [None] * n
    else:
        midpoints, tangents = _midpoints(direct)
        grid = np.deg2rad(np.arange(0.0, 360.0, cfg.intermediate_heading_step_deg))
        # Candidates: the paper's heading grid plus each path's own tangent at its midpoint,
        # whose split length is the unsplit path's; so Eq. (4) never undoes Eq. (3).
        candidates = np.column_stack([np.tile(grid, (n, 1)), tangents])
        cand_len = split_lengths(s, midpoints, goals, radii, candidates, cfg.words)
        picks, _ = min_variance_selection(cand_len)
        headings = candidates[np.arange(n), picks]
        picked_len = cand_len[np.arange(n), picks]
        spreads["intermediate_grid"] = float(np.ptp(picked_len))
        if cfg.refine_intermediate_heading:
            headings, refined = refine_to_common_length(s, midpoints, goals, radii, grid,
                                                        cand_len[:, :-1], headings, picked_len,
                                                        cfg.words)
            spreads["intermediate_refined"] = float(np.ptp(refined))
        points = [(float(midpoints[i, 0]), float(midpoints[i, 1]), float(headings[i]))
                  for i in range(n)]
        legs = np.array(points)
        # Both halves in one batch (the batched core is elementwise: the same paths).
        halves = shortest_paths(np.concatenate([s, legs]), np.concatenate([legs, goals]),
                                np.concatenate([radii, radii]), cfg.words)
        paths = [ReferencePath((halves[i], halves[n + i])) for i in range(n)]
        intermediates = [*points]

    uavs = tuple(UAVPlan(start=_pose(s[i]), slot=_pose(goals[i]),
                         slot_index=int(choice.assignment[i]), turn_radius_m=float(radii[i]),
                         intermediate=intermediates[i], path=paths[i]) for i in range(n))
    return CooperativePlan(uavs=uavs, target=(float(t[0]), float(t[1])),
                           ring_radius_m=choice.ring_radius_m,
                           ring_rotation_rad=choice.rotation_rad,
                           nominal_speed_mps=cfg.nominal_speed_mps, stage_spreads_m=spreads)
