"""Configuration of the static cooperative planner (paper Sec. 3.1.2, Eq. (3), Eq. (4))."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from uav_coop_env.common.config_fields import (
    ACTS_ONLY_WITH,
    OMIT_AT_DEFAULT,
    bounded,
    check_declared,
    check_range,
    one_of,
    reject_unknown,
)
from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.geometry.dubins import WORDS


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of ``plan_cooperative``.

    Values from the paper cite their source; the paper leaves the terminal ring and the search
    resolutions unstated, so those defaults are ours and say so.
    """

    terminal_radius_m: float = bounded(6000.0, 0.0, 1e6, low_open=True)
    """Radius of the ring of terminal slots around the target, m. Not stated in the paper
    (Fig. 1 shows slots "uniformly distributed within a specified area"); 6 km is the
    calibration's (``studies/calibrate_paper.py``, ``docs/paper.md``): with it the flown paths
    and the Dubins run's wind-driven spread come near Table 3's (28.9 km, 12 s), where 2 km
    gives 25.0 km and 4.7 s."""

    terminal_radius_range_m: tuple[float, float] | None = None
    """Optional annulus ``(r_min, r_max)``, m: the ring radius is then searched over it in
    steps of ``terminal_radius_step_m`` (Sec. 3.1.2 "target annular region") instead of fixed
    at ``terminal_radius_m``."""

    terminal_radius_step_m: float = bounded(100.0, 0.0, 1e6, low_open=True)
    """Step of the ring-radius search inside the annulus, m (ours)."""

    ring_rotation_step_deg: float = bounded(1.0, 0.0, 360.0, low_open=True)
    """Step of the traversal search over ring rotation, deg (the paper's 1 deg resolution,
    as for the intermediate headings of Eq. (4))."""

    min_turn_radius_m: float = bounded(1200.0, 0.0, 1e6, low_open=True)
    """R_min of Eq. (3), m. Table 2 says 1000 m, the text of Sec. 3.1.2 2000 m. 1000 m needs
    n = V^2 / (g R) = 1.02 > n_max at V0 in calm air, so it cannot be what the paper flew;
    1200 m (n = 0.95 at V0 + 5.7 m/s of wind) is the calibration's nearest flyable fit to
    Table 3 (``docs/paper.md``). ``table2_literal()`` keeps the printed value."""

    max_turn_radius_m: float = 3200.0
    """R_max of Eq. (3), m. Table 2: 3000 m, the text 4000 m; 3200 m keeps Table 2's 2 km
    width above the calibrated R_min."""

    turn_radius_step_m: float = bounded(10.0, 0.0, 1e6, low_open=True)
    """Grid step of the Eq. (3) radius search, m; the crossing is then refined by bisection."""

    length_tolerance_m: float = bounded(1.0, 0.0, 1e6, low_open=True)
    """L_max of Eq. (3): a radius is accepted when its path is within this of the longest
    path, m (the paper gives no value)."""

    slot_alternatives: int = bounded(8, 1, 64, integer=True)
    """Beyond the paper: if the best slot choice's lengths cannot be equalised to within
    ``length_tolerance_m`` (Eq. (3) and (4) can fail where the Dubins length jumps), up to
    this many next-best slot choices (ring rotations at least 5 deg apart) are planned and the
    one with the least length spread is kept. 1 is the paper's single choice."""

    deconflict: bool = False
    """Beyond the paper (off in the v0 tasks, which keep the paper's planner): when the chosen
    plan's UAVs, flown at the plan's common pace, would come closer than ``separation_m``
    (``separation.pairwise_closest_m``), search for the equal-length plan of least conflict
    depth (``separation.conflict_depth_m``): first over ``deconflict_alternatives`` slot
    choices, then over up to ``deconflict_swaps`` slot swaps of the closest pair
    (``plan._deconflicted``), stopping as soon as no pair is closer than ``separation_m``.
    A plan without a conflict is the plan without this option."""

    separation_m: float = bounded(500.0, 0.0, 1e5)
    """The planned separation to keep, m (Table 2's safety distance)."""

    deconflict_alternatives: int = bounded(16, 1, 256, integer=True)
    """Slot choices tried when deconflicting (the best first, as for ``slot_alternatives``)."""

    deconflict_swaps: int = bounded(48, 0, 4096, integer=True, acts_only_with="deconflict")
    """Most swapped-slot plans tried when deconflicting, after the slot choices (each is a
    full Eq. (3)-(4) plan, the search's main cost)."""

    deconflict_departure_s: tuple[float, ...] = field(
        default=(10.0, 20.0, 30.0), metadata={ACTS_ONLY_WITH: "deconflict"})
    """Departure-leg durations tried, s, shortest first, when slot choices and swaps leave a
    conflict (``deconflict`` stage 3): every UAV first flies this long on a constant turn
    that turns the pairs in conflict out of the start apart. Empty: no departure legs."""

    deconflict_departure_search: str = one_of("greedy", ("greedy", "exhaustive", "joint"),
                                              omit_at_default=True)
    """How stage 3 picks each UAV's departure turn (left, straight, right): "greedy", two
    passes of coordinate descent over the UAVs (the v1 tasks); "exhaustive", the combination
    of least conflict depth over the legs among all 3^N (up to ``EXHAUSTIVE_LEGS_MAX_N``
    UAVs; beyond, coordinate descent until no single change helps); "joint", the same and
    then combinations that keep every pair apart over the legs, each planned on from the
    legs' ends, the turns of a pair that still meets later ruled out together for the next
    (``deconflict._joint_departures``)."""

    deconflict_objective: str = one_of(
        "sum", ("sum", "worst-first", "sum-then-worst-first"), omit_at_default=True)
    """What the search minimises: "sum", the conflict depth (the pairs' shortfalls summed;
    the v1 and v2 tasks); "worst-first" (the v3 tasks), first the closest pair's closest
    approach (up to ``separation_m``), maximised, and only then the conflict depth, in every
    stage (``deconflict.separation_key``). Summed, one pair left 40 m apart can cost less
    than ten pairs at 450 m; worst first, it cannot. "sum-then-worst-first" (the v4 tasks):
    the summed search, and where its plan leaves a pair short, the worst-first search too,
    and of the two plans the one whose worst pair keeps more (``plan._deconflict``): where
    the starts allow the safety distance the summed search reaches it more often, and where
    they do not, the worst pair still comes first."""

    deconflict_clear_m: float = bounded(1.0, 0.0, 100.0, acts_only_with="deconflict",
                                        omit_at_default=True)
    """A plan counts as clear, and the search stops, when its pairs fall short of what their
    starts allow by at most this much in all, m (1 m in the v1 tasks: a pair at 499.5 m
    stops the search there)."""

    deconflict_retry_swaps: int = bounded(0, 0, 4096, integer=True, acts_only_with="deconflict",
                                          omit_at_default=True)
    """0 (the default, and the crowded tasks up to v4): no retry. Otherwise, where the search
    (both searches, for "sum-then-worst-first") leaves a pair short of what its starts allow,
    it runs once more with this many swaps in place of ``deconflict_swaps`` (the plans from
    the departure legs' ends a quarter of them, as always), and the better of the two plans
    is kept (``plan._deconflict``). It can change only plans that are not clear without it,
    so a retry costs time only where the first search fell short (the v1 Table A2 tasks:
    192)."""

    deconflict_retry_departure_s: tuple[float, ...] = field(
        default=(), metadata={ACTS_ONLY_WITH: "deconflict", OMIT_AT_DEFAULT: True})
    """Departure-leg durations the retry (``deconflict_retry_swaps``) tries in place of
    ``deconflict_departure_s``, s, shortest first; empty (the default, and the v1 Table A2
    tasks): the same as the first search's. A pair the first search leaves short just after
    its longest legs end may part on longer ones, and one that meets inside them on shorter
    ones (``crowded-n16-v5``: 5-60 s; ``crowded-n16-v6``: the same span every 2.5-7.5 s)."""

    use_intermediate_point: bool = True
    """Apply the virtual intermediate point of Eq. (4) after the radius step."""

    intermediate_heading_step_deg: float = bounded(1.0, 0.0, 180.0, low_open=True)
    """Heading grid at the intermediate point, deg (Eq. (4): 0, 1, ..., 359 deg)."""

    refine_intermediate_heading: bool = True
    """Beyond the paper: after the exact 1-deg search, move each intermediate heading
    continuously (bisection between neighbouring grid headings) so that every path hits the
    common length exactly. The 1-deg grid alone leaves metres to tens of metres of spread."""

    words: str = "all"
    """Dubins words: "all" (shortest of six) or "paper" (Table 1's CSC quadrant rule)."""

    vehicle: VehicleLimits = field(default_factory=VehicleLimits)
    """The vehicle's limits (``limits.VehicleLimits``; inside an env, the env's own). V0 sets
    the planned arrival time; with n_max and the design wind it sets the tightest arc the
    vehicle can fly: an arc of radius R flown at ground speed V0 + w needs
    n = (V0 + w)^2 / (g R) (level turn, Sec. 3.2.2)."""

    allow_infeasible_turns: bool = False
    """Plan arcs tighter than the vehicle can fly (``flyable_radius_m``) instead of raising
    ValueError. Off by default; on only for ``table2_literal()``, which reproduces Table 2
    as printed (its 1000 m minimum radius needs n = 1.02 at V0 even in calm air)."""

    exact_assignment_max_n: int = bounded(6, 1, 8, integer=True)
    """Up to this many UAVs the UAV-to-slot assignment enumerates all permutations (exact);
    beyond it, an iterated Hungarian assignment on squared deviation from the mean length."""

    def __post_init__(self) -> None:
        check_declared(self)  # every field declared with its range
        if self.terminal_radius_range_m is not None:
            if len(self.terminal_radius_range_m) != 2:
                raise ValueError("terminal_radius_range_m must be (r_min, r_max) in metres")
            low, high = self.terminal_radius_range_m
            check_range("terminal_radius_range_m[0]", low, 0.0, 1e6, low_open=True)
            check_range("terminal_radius_range_m[1]", high, low, 1e6)
        for name in ("deconflict_departure_s", "deconflict_retry_departure_s"):
            durations = getattr(self, name)
            if not isinstance(durations, tuple) or not all(
                    isinstance(v, int | float) and not isinstance(v, bool)
                    and 0.0 < v <= 600.0 for v in durations):
                raise ValueError(f"{name} must be a tuple of durations in (0, 600] s; "
                                 f"got {durations!r}")
        if self.deconflict_retry_departure_s and self.deconflict_retry_swaps == 0:
            raise ValueError("deconflict_retry_departure_s needs deconflict_retry_swaps > 0 "
                             "(they are the retry's durations, and there is no retry); got "
                             f"{self.deconflict_retry_departure_s!r}")
        # Ranges that depend on another field, and the words, stay here.
        if 0 < self.deconflict_retry_swaps <= self.deconflict_swaps:
            raise ValueError(
                "deconflict_retry_swaps must be 0 (no retry) or more than deconflict_swaps "
                f"({self.deconflict_swaps}): a retry with no more swaps repeats the search; "
                f"got {self.deconflict_retry_swaps}")
        check_range("max_turn_radius_m", self.max_turn_radius_m, self.min_turn_radius_m, 1e6)
        if self.words not in ("all", "paper"):
            raise ValueError(f"words must be 'all' or 'paper'; got {self.words!r} "
                             f"(the six words are {WORDS})")
        if not isinstance(self.vehicle, VehicleLimits):
            raise ValueError(f"vehicle must be a VehicleLimits; got {type(self.vehicle).__name__}")

    @property
    def nominal_speed_mps(self) -> float:
        """V0, m/s (from ``vehicle``)."""
        return self.vehicle.nominal_speed_mps

    @property
    def max_overload(self) -> float:
        """n_max (from ``vehicle``)."""
        return self.vehicle.max_overload

    @classmethod
    def table2_literal(cls) -> PlannerConfig:
        """Table 2 as printed: R_min = 1000 m, R_max = 3000 m, on our unstated 2 km ring.
        Its tightest arcs need more overload than n_max (kept to show what that costs)."""
        return cls(terminal_radius_m=2000.0, min_turn_radius_m=1000.0, max_turn_radius_m=3000.0,
                   allow_infeasible_turns=True)

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> PlannerConfig:
        """Build from a mapping, rejecting unknown keys (a typo must not fall back silently)."""
        reject_unknown(cls, values, "PlannerConfig field")
        for name in ("deconflict_departure_s", "deconflict_retry_departure_s"):
            if isinstance(values.get(name), list):  # from JSON
                values = {**values, name: tuple(values[name])}
        if isinstance(values.get("vehicle"), dict):
            values = {**values, "vehicle": VehicleLimits(**values["vehicle"])}
        return cls(**values)
