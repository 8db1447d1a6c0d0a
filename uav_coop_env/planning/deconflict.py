"""Deconfliction of the static plan (beyond the paper; ``PlannerConfig.deconflict``).

A plan is in conflict when two of its UAVs, each flying its reference path at the plan's
common pace, come closer than ``PlannerConfig.separation_m`` (Table 2's 500 m safety
distance). The search below looks for the equal-length plan of least conflict depth: the
sum over pairs of how far each falls short of the safety distance, or of what its starts
allow where that is less (``_Best``; ties: the larger closest approach), or, with
``PlannerConfig.deconflict_objective="worst-first"``, first the plan whose worst pair keeps
the most (``separation_key``), in three stages, each only while such a shortfall is left
(``"sum-then-worst-first"`` runs the search with each objective in turn and keeps the better
plan: ``plan._deconflict``, with ``is_clear`` and ``better_plan`` below):

1. other slot choices (ring rotations) of the traversal search;
2. slot swaps: the closest pair's two slots exchanged, then each of the two with every
   other UAV's, the swap that helps kept and the search continued from it. Paths that cross
   uncross when their ends are exchanged (the 2-opt move of tour planning);
3. departure legs: every UAV first flies the same time on a constant turn (left, straight or
   right at the planner's tightest radius), chosen so that the pairs in conflict out of the
   start turn apart (by coordinate descent, or among every combination, or jointly with
   what follows the legs: ``PlannerConfig.deconflict_departure_search``), then the plan
   (stages 1-2) from where the legs end. The legs are equally long, so the lengths stay
   equal.

Conflicts that no stage clears are often forced by the starts themselves: UAVs a few
hundred metres apart heading at each other cannot turn apart in time
(``separation.start_escape_m`` estimates which pairs; ``separation.start_separation_bound_m``
proves it for those no flight can keep apart).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from functools import partial

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.geometry.dubins_path import DubinsPath, advance_pose
from uav_coop_env.geometry.reference_path import ReferencePath
from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.plan_types import CooperativePlan
from uav_coop_env.planning.separation import (
    PLANNED_SEPARATION_DT_S,
    conflict_depth_m,
    joint_choice,
    max_min_choice,
    pairwise_closest_m,
    start_escape_m,
)
from uav_coop_env.planning.slots import SlotChoice, assigned_choice, ring_slots

#: A plan's score, lower is better: ``separation_key`` (the objective: minus the worst
#: pair's capped closest approach or 0, then the conflict depth, m), then minus the closest
#: approach, m.
Score = tuple[float, float, float]


def separation_key(depth_m: float, worst_m: float, worst_first: bool) -> tuple[float, float]:
    """The search's objective (``PlannerConfig.deconflict_objective``) as a key to minimise,
    written once for every stage: ``(0, depth_m)`` for "sum"; ``(-worst_m, depth_m)`` for
    "worst-first".

    Args:
        depth_m: the conflict depth, the pairs' shortfalls below their floors summed, m.
        worst_m: the worst pair's closest approach, capped at the safety distance (a plan
            that keeps it everywhere counts as keeping no more), m.
        worst_first: ``deconflict_objective == "worst-first"``.
    """
    return (-worst_m if worst_first else 0.0, depth_m)


def _worst_first(cfg: PlannerConfig) -> bool:
    # "sum-then-worst-first" runs the search once per objective (plan._deconflict), each
    # with its own objective in cfg; a cfg that still names both scores worst first.
    return cfg.deconflict_objective in ("worst-first", "sum-then-worst-first")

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
        self.cfg = cfg
        self.upper = np.triu_indices(s.shape[0], 1)
        self.plan = plan
        self.score, self.pair = self._score(plan)

    def _score(self, plan: CooperativePlan) -> tuple[Score, tuple[int, int]]:
        """``plan``'s score and the pair the swaps work on: the one that falls shortest of its
        floor ("sum"), or the closest of those that fall short ("worst-first")."""
        closest, _ = pairwise_closest_m(plan)
        pairs, floor = closest[self.upper], self.floor_m[self.upper]
        short = floor - pairs
        k = int(np.argmax(short))
        if _worst_first(self.cfg) and short[k] > 0:
            k = int(np.argmin(np.where(short > 0, pairs, np.inf)))
        depth = float(np.clip(short, 0.0, None).sum())
        key = separation_key(depth, min(float(pairs.min()), self.cfg.separation_m),
                             _worst_first(self.cfg))
        return (*key, -float(pairs.min())), (int(self.upper[0][k]), int(self.upper[1][k]))

    @property
    def depth_m(self) -> float:
        """The best plan's conflict depth, m."""
        return self.score[1]

    @property
    def clear(self) -> bool:
        """No pair falls short of what its starts allow (by more than
        ``PlannerConfig.deconflict_clear_m`` in all)."""
        return self.depth_m <= self.cfg.deconflict_clear_m

    def offer(self, candidate: CooperativePlan | None) -> bool:
        """Keep ``candidate`` if it scores better; whether it was kept."""
        if candidate is None:
            return False
        score, pair = self._score(candidate)
        if score >= self.score:
            return False
        self.plan, self.score, self.pair = candidate, score, pair
        return True


def is_clear(plan: CooperativePlan, s: NDArray[np.float64], cfg: PlannerConfig) -> bool:
    """Whether no pair of ``plan`` falls short of what its starts allow (by more than
    ``cfg.deconflict_clear_m`` in all): the search's own stopping rule (``_Best.clear``)."""
    return _Best(plan, s, cfg).clear


def better_plan(a: CooperativePlan, b: CooperativePlan, s: NDArray[np.float64],
                cfg: PlannerConfig) -> CooperativePlan:
    """The better of two plans by the search's score under ``cfg``'s objective (``a`` on a
    tie)."""
    best = _Best(a, s, cfg)
    best.offer(b)
    return best.plan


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
    if best.clear or -best.score[2] >= cfg.separation_m:  # nothing to do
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
        legs = _DepartureLegs(best.plan, s, cfg, duration)
        for pick in legs.searched():
            _offer_departures(best, legs.legs(pick), s, plan_from, equal_length)
        if cfg.deconflict_departure_search == "joint" and not best.clear:
            _joint_departures(best, legs, s, cfg, plan_from, equal_length)
    return best.plan


def _offer_departures(best: _Best, legs: list[DubinsPath], s: NDArray[np.float64],
                      plan_from: Callable[[NDArray[np.float64]], CooperativePlan],
                      equal_length: Callable[[Callable[[], CooperativePlan]],
                                             CooperativePlan | None]
                      ) -> CooperativePlan | None:
    """Offer ``best`` the plan that flies ``legs`` first and then plans the team from their
    ends; that plan (None where it is not an equal-length plan)."""
    virtual = np.array([leg.end for leg in legs])
    after = equal_length(partial(plan_from, virtual))
    candidate = None if after is None else _with_departures(after, legs, s)
    best.offer(candidate)
    return candidate


#: Cap on each step of the "worst-first" search for the departure combination whose worst
#: pair keeps the most, beyond ``EXHAUSTIVE_LEGS_MAX_N`` UAVs (``separation.max_min_choice``;
#: a node is one UAV's turn chosen): uncapped, a crowded N = 16 start can take minutes.
#: Like ``JOINT_DEPARTURE_TRIES``, it shapes the plans of the tasks that use it.
MAX_MIN_NODES = 5000

#: How many departure combinations the "joint" search tries after the first (each one plan
#: of the team from the legs' ends). The plans of ``crowded-n16-v2`` and of the v3 crowded
#: tasks depend on it, and a task's digest covers its fields, not this: changing it means a
#: new task version.
JOINT_DEPARTURE_TRIES = 8


def _joint_departures(best: _Best, legs: _DepartureLegs, s: NDArray[np.float64],
                      cfg: PlannerConfig,
                      plan_from: Callable[[NDArray[np.float64]], CooperativePlan],
                      equal_length: Callable[[Callable[[], CooperativePlan]],
                                             CooperativePlan | None]) -> None:
    """The "joint" departure search (``PlannerConfig.deconflict_departure_search``): a
    combination of turns that keeps every pair apart over the legs
    (``separation.joint_choice``), planned on from the legs' ends; where that plan still
    brings a pair closer than its floor after the legs, that pair's two turns are ruled out
    together and another combination is sought, up to ``JOINT_DEPARTURE_TRIES`` times.

    What follows the legs depends on where they end: a pair that meets later on one pair of
    turns may not on another.
    """
    keeps = legs.closest >= cfg.separation_m  # (N, N, 3, 3), ruled out as tries fail
    for _ in range(JOINT_DEPARTURE_TRIES + 1):
        choice = joint_choice(keeps, preferred=legs.own)
        if choice is None:
            return
        candidate = _offer_departures(best, legs.legs(choice), s, plan_from, equal_length)
        if best.clear or candidate is None:
            return
        closest, when = pairwise_closest_m(candidate)
        later = (closest < best.floor_m - 1e-6) & (when > legs.duration_s)
        if not later.any():
            return  # no pair falls short after the legs: nothing to rule out
        for i, j in zip(*np.nonzero(later), strict=True):
            keeps[i, j, choice[i], choice[j]] = keeps[j, i, choice[j], choice[i]] = False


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


class _DepartureLegs:
    """The departure legs of one duration (stage 3): every UAV's three options (left,
    straight, right at the planner's tightest radius) flown for ``duration_s`` at the plan's
    pace from its start, and the combinations the search picks (``searched``).

    Each UAV starts from its own path's first turn (``own``: so that a UAV in no conflict
    departs as it would have). "greedy" (``PlannerConfig.deconflict_departure_search``): UAV
    by UAV, the turn that leaves the least conflict depth over the legs is kept, in two
    passes (a coordinate descent over the 3^N choices). "exhaustive" and "joint": the
    combination of least depth among all 3^N (ties: the fewest UAVs off their own turn), up
    to ``EXHAUSTIVE_LEGS_MAX_N`` UAVs; beyond, the coordinate descent until no single change
    helps ("joint" then searches on: ``_joint_departures``). Under "worst-first"
    (``PlannerConfig.deconflict_objective``) the combination whose worst pair keeps the most
    over the legs (``separation_key``'s order) is offered too: the legs alone do not tell
    which of the two the plan after them keeps better.
    """

    OPTIONS = np.array([1.0, 0.0, -1.0])  #: curvatures of the options, times R_min

    def __init__(self, plan: CooperativePlan, s: NDArray[np.float64], cfg: PlannerConfig,
                 duration_s: float) -> None:
        self.s, self.cfg, self.duration_s = s, cfg, duration_s
        self.radius = cfg.min_turn_radius_m
        options = self.OPTIONS / self.radius
        first = np.array([u.path.segments[0].curvatures[0] for u in plan.uavs])
        self.own = np.array([int(np.argmin(np.abs(options - k))) for k in first])
        self.length = plan.nominal_speed_mps * duration_s
        arc = plan.nominal_speed_mps * np.arange(0.0, duration_s + PLANNED_SEPARATION_DT_S,
                                                 PLANNED_SEPARATION_DT_S)
        # (N, 3 options, T) positions of every UAV on every option.
        self.x, self.z, _ = advance_pose(s[:, 0, None, None], s[:, 1, None, None],
                                         s[:, 2, None, None],
                                         np.minimum(arc, self.length)[None, None, :],
                                         options[None, :, None])
        self._closest: NDArray[np.float64] | None = None

    @property
    def closest(self) -> NDArray[np.float64]:
        """``(N, N, 3, 3)``: the closest approach of UAVs i and j over the legs when i flies
        option a and j option b, m."""
        if self._closest is None:
            x, z = self.x, self.z
            self._closest = np.hypot(x[:, None, :, None, :] - x[None, :, None, :, :],
                                     z[:, None, :, None, :] - z[None, :, None, :, :]
                                     ).min(axis=-1)
        return self._closest

    def key(self, choice: NDArray[np.intp], worst_first: bool) -> tuple[float, float]:
        """``separation_key`` over the legs of one combination ``choice`` (``(N,)`` options),
        every pair's floor the safety distance."""
        n = choice.size
        rows = np.arange(n)
        # (N, N): d[i, j] = closest[i, j, choice[i], choice[j]], the legs' table read again.
        d = self.closest[rows[:, None], rows[None, :], choice[:, None], choice[None, :]]
        d[rows, rows] = np.inf
        separation = self.cfg.separation_m
        return separation_key(conflict_depth_m(d, separation),
                              min(float(d.min()), separation), worst_first)

    def searched(self) -> list[NDArray[np.intp]]:
        """The ``(N,)`` options of the combinations the search picks: the least-depth one,
        and under "worst-first" also the one whose worst pair keeps the most, where it
        differs."""
        picks = [self._searched(worst_first=False)]
        if _worst_first(self.cfg):
            other = self._searched(worst_first=True)
            if not np.array_equal(other, picks[0]):
                picks.append(other)
        return picks

    def _searched(self, worst_first: bool) -> NDArray[np.intp]:
        key = partial(self.key, worst_first=worst_first)
        if self.cfg.deconflict_departure_search == "greedy":
            return _descent(self.own, key, passes=2)
        if self.own.size <= EXHAUSTIVE_LEGS_MAX_N:
            return _least_depth_combination(self.own, self.closest, self.cfg.separation_m,
                                            worst_first)
        start = self.own
        if worst_first:  # the descent alone stalls where no one UAV's turn moves the worst pair
            start, _ = max_min_choice(self.closest, self.cfg.separation_m, self.own,
                                      max_nodes=MAX_MIN_NODES)
        return _descent(start, key, passes=None)

    def legs(self, choice: NDArray[np.intp]) -> list[DubinsPath]:
        """The legs of one combination ``choice`` (``(N,)`` option indices)."""
        words = {0: ("LSL", (self.length, 0.0, 0.0)), 1: ("LSL", (0.0, self.length, 0.0)),
                 2: ("RSR", (self.length, 0.0, 0.0))}
        s = self.s
        return [DubinsPath(word=words[int(k)][0], segment_lengths=words[int(k)][1],
                           radius=self.radius,
                           start=(float(s[i, 0]), float(s[i, 1]), float(s[i, 2])))
                for i, k in enumerate(choice)]


def _descent(pick: NDArray[np.intp],
             key: Callable[[NDArray[np.intp]], tuple[float, float]],
             passes: int | None) -> NDArray[np.intp]:
    """Coordinate descent over the UAVs' turn options from ``pick``: each UAV in turn takes
    the option that lowers ``key`` most, for ``passes`` passes (None: until a pass changes
    nothing)."""
    current = key(pick)
    done = 0
    while passes is None or done < passes:
        before = current
        for i in range(pick.size):
            for option in range(3):
                trial = pick.copy()
                trial[i] = option
                if (value := key(trial)) < current:
                    pick, current = trial, value
        done += 1
        if passes is None and current >= before:
            break
    return pick


def _least_depth_combination(pick: NDArray[np.intp], closest: NDArray[np.float64],
                             separation_m: float, worst_first: bool) -> NDArray[np.intp]:
    """Of all 3^N turn combinations, the one of least ``separation_key`` over the legs
    (every pair's floor ``separation_m``; ties: the fewest UAVs off ``pick``, then the
    first in lexicographic order). ``closest``: ``_DepartureLegs.closest``."""
    n, separation = pick.size, separation_m
    # short[i, j, a, b]: how far pair (i, j) falls short on options (a, b), m.
    short = np.clip(separation - closest, 0.0, None)
    combos = np.stack(np.meshgrid(*[np.arange(3)] * n, indexing="ij"), -1).reshape(-1, n)
    total = np.zeros(combos.shape[0])
    worst = np.full(combos.shape[0], separation)
    for i in range(n):
        for j in range(i + 1, n):
            total += short[i, j][combos[:, i], combos[:, j]]
            worst = np.minimum(worst, closest[i, j][combos[:, i], combos[:, j]])
    # separation_key over every combination at once.
    first = -worst if worst_first else np.zeros_like(worst)
    changes = (combos != pick[None, :]).sum(axis=1)
    return combos[int(np.lexsort((changes, total, first))[0])]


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
