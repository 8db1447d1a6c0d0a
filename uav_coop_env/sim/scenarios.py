"""Initial conditions: the paper's Table 2 scenario, the Monte Carlo of Sec. 4.1, a
``Scenario`` dataclass for anything custom, and ``SCENARIOS``, the one list of named
scenarios. Everything random takes an explicit Generator."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.angles import heading_vector
from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.separation import escape_from_m, starts_jointly_allow

#: Table 2: start positions (m) and headings (deg) of UAVs 1-4, target at the origin.
PAPER_START_POSITIONS_M = ((22348.5, 930.6), (13951.5, -17236.5), (21679.9, -4101.7),
                           (20983.9, 9504.7))
PAPER_START_HEADINGS_DEG = (185.7, 126.8, 136.5, 344.3)
PAPER_TARGET_M = (0.0, 0.0)
#: Table 2: wind 5.7 m/s blowing toward 7.6 deg (measured like heading, docs/design.md).
PAPER_WIND_SPEED_MPS = 5.7
PAPER_WIND_DIRECTION_DEG = 7.6

def paper_starts() -> NDArray[np.float64]:
    """``(4, 3)`` start poses ``(x_m, z_m, psi_rad)`` of Table 2."""
    pos = np.array(PAPER_START_POSITIONS_M)
    return np.column_stack([pos, np.deg2rad(PAPER_START_HEADINGS_DEG)])


#: Draws of one UAV's start before ``random_starts`` gives up on the separation rule.
_MAX_START_DRAWS = 1000


def random_starts(n: int, rng: np.random.Generator,
                  distance_range_m: tuple[float, float] = (20000.0, 22000.0),
                  bearing_range_deg: tuple[float, float] = (-45.0, 45.0),
                  target: tuple[float, float] = (0.0, 0.0),
                  min_separation_m: float = 500.0,
                  accept: Callable[[NDArray[np.float64], NDArray[np.float64]], bool] | None
                  = None) -> NDArray[np.float64]:
    """Random start poses as in the Monte Carlo of Sec. 4.1.

    Positions are uniform in area over the annular sector ``distance_range_m`` x
    ``bearing_range_deg`` (bearing from the target, measured like heading; the paper's Fig. 5
    draws one sector on the +x side, whose exact width it does not state); headings are
    uniform over 0-360 deg. No two UAVs start closer than ``min_separation_m`` (Table 2's
    safety distance; the paper's Fig. 9 shows separated starts): each UAV's position is drawn
    again until it is clear of those placed before it (without the rule, 6 % of 4-UAV sets
    have a pair inside 500 m, some inside 200 m: a collision the first seconds can hardly
    avoid).

    Args:
        n: number of UAVs.
        rng: the episode's generator (the only source of randomness).
        distance_range_m: (min, max) start distance from the target, m.
        bearing_range_deg: (min, max) bearing of the start from the target, deg.
        target: the target's plane position, m.
        min_separation_m: smallest start distance between two UAVs, m (0: no rule).
        accept: a further rule, ``accept(placed, pose) -> bool``: whether the ``(3,)`` pose
            may join the ``(i, 3)`` poses placed before it (i >= 1; asked only of poses
            clear of them by ``min_separation_m``). None: no further rule.

    Returns:
        ``(n, 3)`` poses ``(x_m, z_m, psi_rad)``.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
    if n < 1:
        raise ValueError(f"n must be >= 1; got {n}")
    r0, r1 = distance_range_m
    if not 0 < r0 <= r1:
        raise ValueError(f"distance_range_m must satisfy 0 < low <= high; got {distance_range_m}")
    starts = np.empty((n, 3))
    for i in range(n):  # one UAV at a time, each redrawn until clear of those placed
        for _ in range(_MAX_START_DRAWS):
            radius = np.sqrt(rng.uniform(r0 * r0, r1 * r1))
            bearing = np.deg2rad(rng.uniform(*bearing_range_deg))
            starts[i] = (target[0] + radius * np.cos(bearing),
                         target[1] + radius * np.sin(bearing), rng.uniform(0.0, 2.0 * np.pi))
            gaps = np.hypot(*(starts[:i, :2] - starts[i, :2]).T)
            if i == 0 or (gaps.min() >= min_separation_m
                          and (accept is None or accept(starts[:i], starts[i]))):
                break
        else:
            rule = "" if accept is None else " (and by the scenario's start rule)"
            raise ValueError(f"could not place UAV {i} of {n} at least {min_separation_m:g} m "
                             f"from the others{rule} in the start sector {distance_range_m} m "
                             f"x {bearing_range_deg} deg in {_MAX_START_DRAWS} draws: widen the "
                             f"sector or lower the separation")
    return starts


@dataclass(frozen=True)
class Scenario:
    """Initial conditions of one episode.

    Attributes:
        starts: ``(N, 3)`` start poses ``(x_m, z_m, psi_rad)``.
        target: target (ring centre) ``(x_m, z_m)``.
        wind_speed_mps: constant wind speed, m/s.
        wind_direction_deg: direction the wind blows toward, deg (measured like heading).
        terminal_radius_m: ring radius for this scenario; None keeps the planner's default.
        name: label for reports.
    """

    starts: NDArray[np.float64]
    target: tuple[float, float] = (0.0, 0.0)
    wind_speed_mps: float = 0.0
    wind_direction_deg: float = 0.0
    terminal_radius_m: float | None = None
    name: str = "custom"

    @property
    def mean_wind_mps(self) -> NDArray[np.float64]:
        """``(2,)`` the constant (mean) wind (w_x, w_z), m/s: what a wind estimator on board
        converges to (turbulence and gusts excluded)."""
        return heading_vector(self.wind_speed_mps, self.wind_direction_deg)

    def __post_init__(self) -> None:
        starts = np.asarray(self.starts, dtype=np.float64)
        if starts.ndim != 2 or starts.shape[1] != 3 or starts.shape[0] < 1:
            raise ValueError(f"Scenario.starts must have shape (N, 3); got {starts.shape}")
        if not np.isfinite(starts).all():
            raise ValueError("Scenario.starts must be finite")
        object.__setattr__(self, "starts", starts)
        if len(self.target) != 2 or not np.isfinite(self.target).all():
            raise ValueError(f"Scenario.target must be a finite (x, z) pair; got {self.target}")
        if not 0 <= self.wind_speed_mps <= 50:
            raise ValueError(f"Scenario.wind_speed_mps must be in [0, 50]; "
                             f"got {self.wind_speed_mps}")
        if self.terminal_radius_m is not None and not self.terminal_radius_m > 0:
            raise ValueError(f"Scenario.terminal_radius_m must be > 0; "
                             f"got {self.terminal_radius_m}")

    @property
    def n_uavs(self) -> int:
        return int(self.starts.shape[0])


def paper_scenario() -> Scenario:
    """Table 2 exactly: four UAVs, target at the origin, wind 5.7 m/s toward 7.6 deg."""
    return Scenario(starts=paper_starts(), target=PAPER_TARGET_M,
                    wind_speed_mps=PAPER_WIND_SPEED_MPS,
                    wind_direction_deg=PAPER_WIND_DIRECTION_DEG, name="paper")


def random_scenario(n: int, rng: np.random.Generator, wind_max_mps: float = 5.0,
                    distance_range_m: tuple[float, float] = (20000.0, 22000.0),
                    bearing_range_deg: tuple[float, float] = (-45.0, 45.0),
                    min_separation_m: float = 500.0) -> Scenario:
    """The Monte Carlo of Sec. 4.1: starts 20-22 km out in a sector, at least
    ``min_separation_m`` apart, headings 0-360 deg, wind speed uniform in [0, wind_max_mps]
    toward a uniform direction."""
    starts = random_starts(n, rng, distance_range_m, bearing_range_deg,
                           min_separation_m=min_separation_m)
    return with_random_wind(starts, rng, wind_max_mps, name="random")


def with_random_wind(starts: NDArray[np.float64], rng: np.random.Generator,
                     wind_max_mps: float, name: str) -> Scenario:
    """A scenario of ``starts`` whose wind is drawn as in Sec. 4.1: speed uniform in
    [0, wind_max_mps] m/s, toward a direction uniform in [0, 360) deg (drawn after the
    starts, from the same generator)."""
    return Scenario(starts=starts, wind_speed_mps=float(rng.uniform(0.0, wind_max_mps)),
                    wind_direction_deg=float(rng.uniform(0.0, 360.0)), name=name)


#: Whole teams ``separable_starts`` draws before it gives up (at N = 16 in a 20 deg sector
#: about 3 in 4 teams placed UAV by UAV pass the joint check).
MAX_SEPARABLE_TEAM_DRAWS = 200


def separable_starts(n: int, rng: np.random.Generator, speed_mps: float, min_radius_m: float,
                     distance_m: float, bearing_range_deg: tuple[float, float] = (-45.0, 45.0)
                     ) -> NDArray[np.float64]:
    """``(n, 3)`` start poses ``(x_m, z_m, psi_rad)`` drawn as ``random_starts`` draws them,
    restricted to teams that *can* keep ``distance_m`` apart: one constant turn per UAV out
    of the start (hard left, straight or hard right at ``min_radius_m``, flown at
    ``speed_mps`` for the first ``separation.START_ESCAPE_HORIZON_S`` seconds) keeps every
    pair that far apart (``separation.starts_jointly_allow``, exact). The scenario
    ``random_separable``.

    Why: with headings uniform over 0-360 deg, two UAVs 500 m apart may start nose to nose,
    and then no plan keeps them 500 m apart (``separation.start_separation_bound_m`` proves
    it for most 16-UAV teams in a 20 deg sector). A deconfliction test on such starts
    cannot tell a planner that keeps the distance from one that cannot; on these, a plan
    that brings a pair closer is the planner's shortfall.

    How: each UAV's start is redrawn until it is ``distance_m`` from those placed before it
    and some pair of the three turns keeps it that far from each of them
    (``separation.escape_from_m``: a condition every team that ``starts_jointly_allow``
    accepts meets); a team that still fails the joint check is drawn again whole, up to
    ``MAX_SEPARABLE_TEAM_DRAWS`` times. So the starts are ``random_starts``' conditioned on
    the rule (redrawing UAV by UAV, not whole teams, tilts the conditional distribution a
    little toward teams whose first UAVs left room for the last).

    Args:
        n: number of UAVs.
        rng: the episode's generator (the only source of randomness).
        speed_mps: the speed the turns are flown at, m/s (V0).
        min_radius_m: the turns' radius, m (the planner's tightest).
        distance_m: the separation the starts must allow, m (also their least distance).
        bearing_range_deg: (min, max) bearing of the starts from the target, deg.
    """
    def clear_of(placed: NDArray[np.float64], pose: NDArray[np.float64]) -> bool:
        escape = escape_from_m(pose, placed, speed_mps, min_radius_m)
        return bool((escape >= distance_m).all())

    for _ in range(MAX_SEPARABLE_TEAM_DRAWS):
        starts = random_starts(n, rng, bearing_range_deg=bearing_range_deg,
                               min_separation_m=distance_m, accept=clear_of)
        if starts_jointly_allow(starts, speed_mps, min_radius_m, distance_m):
            return starts
    raise ValueError(f"could not draw {n} starts in the bearing sector {bearing_range_deg} deg "
                     f"that one turn per UAV keeps {distance_m:g} m apart in "
                     f"{MAX_SEPARABLE_TEAM_DRAWS} teams: widen random_bearing_range_deg, or "
                     f"lower n_uavs or safety_distance_m")


def separable_scenario(config: Any, rng: np.random.Generator) -> Scenario:
    """The scenario ``random_separable`` of a new episode under the ``EnvConfig``
    ``config``: ``n_uavs`` starts in ``random_bearing_range_deg`` that allow
    ``safety_distance_m`` with the planner's tightest turns at the vehicle's V0
    (``separable_starts``), then a wind up to ``wind_max_mps`` (``with_random_wind``)."""
    starts = separable_starts(config.n_uavs, rng, config.vehicle.nominal_speed_mps,
                              config.planner.min_turn_radius_m, config.safety_distance_m,
                              bearing_range_deg=config.random_bearing_range_deg)
    return with_random_wind(starts, rng, config.wind_max_mps, name="random_separable")


# ----- the named scenarios ----------------------------------------------------------------------
@dataclass(frozen=True)
class ScenarioSpec:
    """What a scenario name means to the environment.

    Attributes:
        draw: ``draw(config, rng) -> Scenario``: the scenario of a new episode under the
            ``EnvConfig`` ``config``, drawing only from ``rng``.
        description: one line for the docs and the CLI.
        fixed: the geometry is the same every episode (reset draws only the actuator bias),
            so one plan serves every episode.
        wind_drawn: each episode's wind is drawn up to ``config.wind_max_mps`` (a plan pool
            redraws it per episode, and the planner must make arcs flyable in the strongest).
        n_uavs: the team size the scenario requires (None: any).
        planner: the planner it is planned with by default (``EnvConfig.planner`` None).
    """

    draw: Callable[[Any, np.random.Generator], Scenario]
    description: str
    fixed: bool = False
    wind_drawn: bool = False
    n_uavs: int | None = None
    planner: Callable[[], PlannerConfig] = PlannerConfig


#: The one list of named scenarios (``EnvConfig.scenario``): every choice by name (the env,
#: the plan pool, the harness, the CLI) reads it. A new scenario is a draw function plus one
#: ``register_scenario`` line (``CONTRIBUTING.md``).
SCENARIOS: dict[str, ScenarioSpec] = {}


def register_scenario(name: str, spec: ScenarioSpec) -> None:
    """Add a named scenario."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"scenario name must be a non-empty string; got {name!r}")
    if name in SCENARIOS:
        raise ValueError(f"scenario {name!r} is already registered")
    if not isinstance(spec, ScenarioSpec):
        raise TypeError(f"spec must be a ScenarioSpec; got {type(spec).__name__}")
    SCENARIOS[name] = spec


register_scenario("paper", ScenarioSpec(
    draw=lambda config, rng: paper_scenario(), fixed=True, n_uavs=4,
    description="Table 2's four UAVs and wind, the calibrated planner (docs/paper.md)"))
register_scenario("paper_table2", ScenarioSpec(
    draw=lambda config, rng: paper_scenario(), fixed=True, n_uavs=4,
    planner=PlannerConfig.table2_literal,
    description="Table 2 planned with its printed radii (1000-3000 m: arcs needing n > 1)"))
register_scenario("random", ScenarioSpec(
    draw=lambda config, rng: random_scenario(
        config.n_uavs, rng, config.wind_max_mps,
        bearing_range_deg=config.random_bearing_range_deg,
        min_separation_m=config.safety_distance_m),
    wind_drawn=True,
    description="Sec. 4.1 / Table A2: starts 20-22 km out, any heading, wind 0-wind_max_mps"))

register_scenario("random_separable", ScenarioSpec(
    draw=separable_scenario, wind_drawn=True,
    description="random, redrawn until one departure turn per UAV keeps every pair "
                "safety_distance_m apart (the starts allow the safety distance)"))
