"""Deconfliction of the static plan (beyond the paper; ``PlannerConfig.deconflict``).

A plan is in conflict when two of its UAVs, each flying its reference path at the plan's
common pace, come closer than ``PlannerConfig.separation_m`` (Table 2's 500 m safety
distance). The search below looks for the equal-length plan of least conflict depth: the
sum over pairs of how far each falls short of the safety distance, or of what its starts
allow where that is less (``_Best``; ties: the larger closest approach), in three stages,
each only while such a shortfall is left:

1. other slot choices (ring rotations) of the traversal search;
2. slot swaps: the closest pair's two slots exchanged, then each of the two with every
   other UAV's, the swap that helps kept and the search continued from it. Paths that cross
   uncross when their ends are exchanged (the 2-opt move of tour planning);
3. departure legs: every UAV first flies the same time on a constant turn (left, straight or
   right at the planner's tightest radius), chosen so that the pairs in conflict out of the
   start turn apart (by coordinate descent, or among every combination:
   ``PlannerConfig.deconflict_departure_search``), then the plan (stages 1-2) from where
   the legs end. The legs are equally long, so the lengths stay equal.

Conflicts that no stage clears are often forced by the starts themselves: UAVs a few
hundred metres apart heading at each other cannot turn apart in time
(``separation.start_escape_m`` says which pairs).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from functools import partial
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.dubins_path import DubinsPath, advance_pose
from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.separation import (
    PLANNED_SEPARATION_DT_S,
    conflict_depth_m,
    pairwise_closest_m,
    start_escape_m,
)
from uav_coop_env.planning.slots import SlotChoice, assigned_choice, ring_slots
from uav_coop_env.reference import ReferencePath

if TYPE_CHECKING:
    from uav_coop_env.planning.plan import CooperativePlan

#: A plan's score: (conflict depth m, minus the closest approach m); lower is better.
Score = tuple[float, float]

#: Up to this many UAVs the "exhaustive" departure search scores all 3^N turn combinations
#: (3^10 = 59,049, a few milliseconds); beyond, coordinate descent.
EXHAUSTIVE_LEGS_MAX_N = 10


class _Best:
    """The best plan found so far, its score and the pair that falls shortest.

    A pair's shortfall is counted only down to what its starts allow: ``start_escape_m``
    with the planner's own turns (left, straight, right at R_min) caps the separation a
    pair can reach out of the start, so a pair the starts force inside ``separation_m``
    counts as clear once it keeps that cap. Without the cap the search would spend its whole
    budget on pairs no plan can separate.
    """

    def __init__(self, plan: CooperativePlan, s: NDArray[np.float64],
                 cfg: PlannerConfig) -> None:
        escape = start_escape_m(s, plan.nominal_speed_mps, cfg.min_turn_radius_m, levels=3)
        self.floor_m = np.minimum(cfg.separation_m, escape)
        self.clear_m = cfg.deconflict_clear_m
        self.upper = np.triu_indices(s.shape[0], 1)
        self.plan = plan
        self.score, self.pair = self._score(plan)

    def _score(self, plan: CooperativePlan) -> tuple[Score, tuple[int, int]]:
        closest, _ = pairwise_closest_m(plan)
        short = (self.floor_m - closest)[self.upper]
        k = int(np.argmax(short))
        depth = float(np.clip(short, 0.0, None).sum())
        return (depth, -float(closest[self.upper].min())), (int(self.upper[0][k]),
                                                             int(self.upper[1][k]))

    @property
    def clear(self) -> bool:
        """No pair falls short of what its starts allow (by more than
        ``PlannerConfig.deconflict_clear_m`` in all)."""
        return self.score[0] <= self.clear_m

    def offer(self, candidate: CooperativePlan | None) -> bool:
        """Keep ``candidate`` if it scores better; whether it was kept."""
        if candidate is None:
            return False
        score, pair = self._score(candidate)
        if score >= self.score:
            return False
        self.plan, self.score, self.pair = candidate, score, pair
        return True


def deconflicted(plan: CooperativePlan, s: NDArray[np.float64], cfg: PlannerConfig,
                 choices: list[SlotChoice],
                 plan_to: Callable[[SlotChoice], CooperativePlan],
                 plan_from: Callable[[NDArray[np.float64]], CooperativePlan] | None
                 ) -> CooperativePlan:
    """``plan`` itself if it has no conflict, else the least-conflict plan of the search.

    Args:
        plan: the planner's plan (its length spread is the bar for every candidate).
        s: ``(N, 3)`` start poses.
        cfg: planner configuration (``separation_m``, ``deconflict_swaps``,
            ``deconflict_departure_s``, ``min_turn_radius_m``).
        choices: further slot choices, best first (stage 1).
        plan_to: plans Eq. (3)-(4) to one slot choice (raises ValueError if not flyable).
        plan_from: plans the whole team (stages 1-2 included) from other start poses, for
            stage 3; None: no stage 3.
    """
    limit = max(cfg.length_tolerance_m, plan.length_spread_m)

    def equal_length(make: Callable[[], CooperativePlan]) -> CooperativePlan | None:
        try:
            other = make()
        except ValueError:  # an arc this candidate needs is not flyable: not a candidate
            return None
        return other if other.length_spread_m <= limit else None

    best = _Best(plan, s, cfg)
    if best.clear or -best.score[1] >= cfg.separation_m:  # nothing to do
        return plan
    choice = _choice_of(plan, s, cfg)
    for other in choices:  # stage 1
        if best.offer(equal_length(partial(plan_to, other))):
            choice = other
            if best.clear:
                return best.plan
    _swap_search(best, choice, s, cfg, lambda c: equal_length(partial(plan_to, c)))
    if plan_from is None:
        return best.plan
    for duration in cfg.deconflict_departure_s:  # stage 3
        if best.clear:
            break
        legs = _departure_legs(best.plan, s, cfg, duration)
        virtual = np.array([leg.end for leg in legs])
        after = equal_length(partial(plan_from, virtual))
        best.offer(None if after is None else _with_departures(after, legs, s))
    return best.plan


def _swap_search(best: _Best, choice: SlotChoice, s: NDArray[np.float64], cfg: PlannerConfig,
                 plan_to: Callable[[SlotChoice], CooperativePlan | None]) -> None:
    """Stage 2 on ``best`` (planned to ``choice``): swaps of the closest pair's slots."""
    n, swaps = s.shape[0], 0
    while not best.clear and swaps < cfg.deconflict_swaps:
        i, j = best.pair
        moves = [(i, j)] + [(a, k) for a in (i, j) for k in range(n) if k not in (i, j)]
        for a, b in moves[:cfg.deconflict_swaps - swaps]:
            swaps += 1
            swapped = _swapped(choice, a, b, s, cfg)
            if best.offer(plan_to(swapped)):
                choice = swapped
                break
        else:
            return  # no swap of the closest pair's slots helps


def _departure_legs(plan: CooperativePlan, s: NDArray[np.float64], cfg: PlannerConfig,
                    duration_s: float) -> list[DubinsPath]:
    """One constant-turn leg of ``duration_s`` at the plan's pace per UAV, turning the pairs
    that conflict during the legs apart.

    Each UAV starts from its own path's first turn (so that a UAV in no conflict departs as
    it would have). "greedy" (``PlannerConfig.deconflict_departure_search``): UAV by UAV,
    the turn (left, straight, right) that leaves the least conflict depth over the legs is
    kept, in two passes (a coordinate descent over the 3^N choices). "exhaustive": the
    combination of least depth among all 3^N (ties: the fewest UAVs off their own turn),
    up to ``EXHAUSTIVE_LEGS_MAX_N`` UAVs; beyond, the coordinate descent until no single
    change helps.
    """
    n = s.shape[0]
    radius = cfg.min_turn_radius_m
    options = np.array([1.0, 0.0, -1.0]) / radius
    own = np.array([u.path.segments[0].curvatures[0] for u in plan.uavs])
    pick = np.array([int(np.argmin(np.abs(options - k))) for k in own])
    arc = plan.nominal_speed_mps * np.arange(0.0, duration_s + PLANNED_SEPARATION_DT_S,
                                             PLANNED_SEPARATION_DT_S)
    # (N, 3 options, T) positions of every UAV on every leg option.
    x, z, _ = advance_pose(s[:, 0, None, None], s[:, 1, None, None], s[:, 2, None, None],
                           np.minimum(arc, plan.nominal_speed_mps * duration_s)[None, None, :],
                           options[None, :, None])

    def depth(choice: NDArray[np.intp]) -> float:
        px, pz = x[np.arange(n), choice], z[np.arange(n), choice]  # (N, T)
        d = np.hypot(px[:, None] - px[None, :], pz[:, None] - pz[None, :]).min(axis=-1)
        d[np.arange(n), np.arange(n)] = np.inf
        return conflict_depth_m(d, cfg.separation_m)

    if cfg.deconflict_departure_search == "greedy":
        pick = _descent(pick, depth, passes=2)
    elif n <= EXHAUSTIVE_LEGS_MAX_N:
        pick = _least_depth_combination(pick, x, z, cfg.separation_m)
    else:
        pick = _descent(pick, depth, passes=None)
    length = plan.nominal_speed_mps * duration_s
    legs = []
    for i in range(n):
        word, segments = {0: ("LSL", (length, 0.0, 0.0)), 1: ("LSL", (0.0, length, 0.0)),
                          2: ("RSR", (length, 0.0, 0.0))}[int(pick[i])]
        legs.append(DubinsPath(word=word, segment_lengths=segments, radius=radius,
                               start=(float(s[i, 0]), float(s[i, 1]), float(s[i, 2]))))
    return legs


def _descent(pick: NDArray[np.intp], depth: Callable[[NDArray[np.intp]], float],
             passes: int | None) -> NDArray[np.intp]:
    """Coordinate descent over the UAVs' turn options from ``pick``: each UAV in turn takes
    the option that lowers ``depth`` most, for ``passes`` passes (None: until a pass changes
    nothing)."""
    current = depth(pick)
    done = 0
    while passes is None or done < passes:
        before = current
        for i in range(pick.size):
            for option in range(3):
                trial = pick.copy()
                trial[i] = option
                if (value := depth(trial)) < current:
                    pick, current = trial, value
        done += 1
        if passes is None and current >= before:
            break
    return pick


def _least_depth_combination(pick: NDArray[np.intp], x: NDArray[np.float64],
                             z: NDArray[np.float64], separation_m: float) -> NDArray[np.intp]:
    """Of all 3^N turn combinations, the one of least conflict depth over the legs (ties:
    the fewest UAVs off ``pick``, then the first in lexicographic order). ``x``, ``z``:
    ``(N, 3 options, T)`` positions on the legs."""
    n = pick.size
    # short[i, j, a, b]: how far pair (i, j) falls short on options (a, b), m.
    closest = np.hypot(x[:, None, :, None, :] - x[None, :, None, :, :],
                       z[:, None, :, None, :] - z[None, :, None, :, :]).min(axis=-1)
    short = np.clip(separation_m - closest, 0.0, None)
    combos = np.stack(np.meshgrid(*[np.arange(3)] * n, indexing="ij"), -1).reshape(-1, n)
    total = np.zeros(combos.shape[0])
    for i in range(n):
        for j in range(i + 1, n):
            total += short[i, j][combos[:, i], combos[:, j]]
    changes = (combos != pick[None, :]).sum(axis=1)
    return combos[int(np.lexsort((changes, total))[0])]


def _with_departures(plan: CooperativePlan, legs: list[DubinsPath],
                     s: NDArray[np.float64]) -> CooperativePlan:
    """``plan`` (planned from the legs' ends) with each UAV's leg in front of its path."""
    uavs = tuple(dataclasses.replace(
        u, start=(float(s[i, 0]), float(s[i, 1]), float(s[i, 2])),
        path=ReferencePath((legs[i],) + u.path.segments)) for i, u in enumerate(plan.uavs))
    return dataclasses.replace(plan, uavs=uavs)


def _choice_of(plan: CooperativePlan, s: NDArray[np.float64], cfg: PlannerConfig) -> SlotChoice:
    """The ``SlotChoice`` ``plan`` was planned to (its ring, slots and assignment)."""
    slots = ring_slots(len(plan.uavs), plan.ring_radius_m, plan.ring_rotation_rad, plan.target)
    return assigned_choice(s, slots, plan.ring_radius_m, plan.ring_rotation_rad,
                           [u.slot_index for u in plan.uavs], cfg)


def _swapped(choice: SlotChoice, a: int, b: int, s: NDArray[np.float64],
             cfg: PlannerConfig) -> SlotChoice:
    """``choice`` with UAVs ``a`` and ``b`` exchanging their slots."""
    assignment = choice.assignment.copy()
    assignment[[a, b]] = assignment[[b, a]]
    return assigned_choice(s, choice.slots, choice.ring_radius_m, choice.rotation_rad,
                           assignment, cfg)
