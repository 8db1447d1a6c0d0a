"""Configuration of the ``uav_coop_v0`` environment: keyword arguments -> frozen dataclasses.

``EnvConfig.from_kwargs`` rejects unknown keywords and out-of-range values with a ValueError
that names the field and the allowed range (a typo must never fall back to a default).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uav_coop_env.common.config_fields import (
    bounded,
    check_declared,
    check_range,
    one_of,
    reject_unknown,
)
from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.radius import check_flyable
from uav_coop_env.plants import PLANTS
from uav_coop_env.sim.faults import FAULTS
from uav_coop_env.sim.scenarios import SCENARIOS, Scenario, ScenarioSpec

ACTION_MODES = ("absolute", "residual")
RESIDUAL_NOMINALS = ("vector_field", "vector_field_wind", "l1")
RENDER_MODES = ("human", "rgb_array")
TURBULENCE = ("none", "light", "moderate", "severe")
INFO_LEVELS = ("flat", "full")


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the per-step and terminal reward terms (see ``rewards.py`` for the formula).

    Shaping defaults are ours (the paper trains nothing): the arrival bonus is what an
    episode is for, and the penalties for a late arrival, a heading error or a jerk cost
    about as much as the task's tolerances (5 s, 5 deg) suggest. Even the worst arrival
    (10 - 10 - 10) beats a miss (-20) and a collision (-50).
    """

    progress: float = 1.0
    """Per step: along-path progress per metre flown, in [-1, 1], up to the path's end
    (about +1 a step on the path, at any speed; ``rewards.py``)."""
    cross_track: float = 0.2
    """Per step: -|cross-track error| / 1 km."""
    timing: float = 0.5
    """Per step: -min(|own ETA - team mean ETA| / 10 s, 3) (ETA from ground speed)."""
    smoothness: float = 0.5
    """Per step: -|n_z command change| (the paper's command smoothness, Table 3). At 1.0 a
    residual learner fought the nominal follower's ramps onto the final arcs and missed."""
    separation: float = 1.0
    """Per step: -(intrusion into the 500 m safety distance) / 500 m, nearest teammate."""
    arrival_spread: float = 5.0
    """At arrival: -min(|own arrival time - team mean expected arrival| / 5 s, 2)."""
    heading_error: float = 5.0
    """At arrival: -min(terminal heading error / 5 deg, 2)."""
    arrival_bonus: float = 10.0
    """At arrival: +this. Below progress / (1 - gamma) (100 at gamma = 0.99) lingering can
    pay more than arriving, and a long run drifts that way (``rewards.py``); larger values
    (30, 150) made PPO learn slower and worse here."""
    collision: float = 50.0
    """At a collision (< 50 m): -this, to both agents."""
    miss: float = 20.0
    """Once per UAV that misses: when it first gets more than the capture radius past its
    path's end without arriving, or at truncation (``rewards.py``)."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            check_range(f"reward_weights.{f.name}", getattr(self, f.name), 0.0, 1e4)


@dataclass(frozen=True)
class EnvConfig:
    """Everything that defines a ``uav_coop_v0`` environment (one field per keyword)."""

    scenario: str | Scenario = "paper"
    """A name in ``scenarios.SCENARIOS`` ("paper": Table 2; "paper_table2": Table 2 with its
    literal turning radii; "random": the Sec. 4.1 Monte Carlo; "random_separable": the same,
    starts that one departure turn per UAV keeps ``safety_distance_m`` apart) or a
    ``Scenario``."""
    plant: str = "six_dof"
    """A name in ``plants.PLANTS``: "six_dof" (paper Eq. (1)/(2)), "six_dof_heun" and
    "six_dof_ab2" (the same, cheaper integrators: ~1.5-1.8x and ~4x the plant's speed),
    "six_dof_lanes" (the same RK4 to round-off, 8 bodies per vector instruction: ~4x on
    large batches, ~2x on 4 UAVs) or "point_mass" (fast)."""
    n_uavs: int = bounded(4, 1, 64, integer=True)
    """Team size N (the paper scenario has exactly 4)."""
    max_cycles: int = bounded(1200, 1, 100000, integer=True)
    """Decision steps before truncation: 600 s at dt = 0.5, enough for the longest random
    plan (~35 km) at 0.8 V0 (440 s) with margin."""
    dt: float = bounded(0.5, 0.05, 5.0)
    """Decision step, s (Table 2)."""
    wind_max_mps: float = bounded(5.0, 0.0, 30.0)
    """Random scenario: wind speed uniform in [0, this] (Sec. 4.1 / Table A2)."""
    bias_range: tuple[float, float] = (0.0, 0.05)
    """Per-UAV actuator bias b drawn uniformly (Sec. 4.1: 0-5 %), every scenario."""
    turbulence: str = one_of("none", TURBULENCE)
    """Dryden turbulence: "none", "light", "moderate", "severe" (beyond the paper)."""
    gust_rate_per_min: float = bounded(0.0, 0.0, 60.0)
    """1-cosine gusts per minute per UAV (beyond the paper); 0 = none."""
    action_mode: str = one_of("absolute", ACTION_MODES)
    """"absolute": the action is the command; "residual": it is added to the reference-path
    follower's nominal command."""
    residual_scale: tuple[float, float] = (1.0, 1.0)
    """Residual mode's authority: the action (a0, a1) adds a0 * s0 * n_max to the nominal
    overload and a1 * s1 * 0.2 V0 to V0. A small s0 (e.g. 0.2) keeps a learner's steering
    corrections, and its exploration noise, from pushing UAVs off the plan."""
    residual_nominal: str = one_of("vector_field", RESIDUAL_NOMINALS)
    """Residual mode's nominal follower: "vector_field" (the scripted baselines' rate-limited
    follower with its terminal heading phase, ``guidance.py``, blind to the wind: the zero
    action then flies like ``DubinsPolicy``), "vector_field_wind" (the same follower given
    the scenario's mean wind: it flies the last 1.5 km in the air mass and so arrives on
    the slot in a crosswind, ``FollowerGains.terminal_wind_compensation``; the lateral loop
    of ``GuidancePolicy``) or "l1" (L1 guidance, L1 = 500 m: cuts arcs, ~5 deg heading
    error at the slot)."""
    capture_radius_m: float = bounded(100.0, 1.0, 5000.0)
    """Arrival: first closest approach within this distance of the terminal slot."""
    collision_distance_m: float = bounded(50.0, 0.0, 1000.0)
    """Separation below this is a collision (Sec. 3.2.2)."""
    safety_distance_m: float = 500.0
    """Planners' separation margin (Table 2); the separation reward starts here."""
    n_neighbors: int = bounded(3, 0, 15, integer=True)
    """K nearest teammates in each observation (padded and masked when N - 1 < K)."""
    reward_weights: RewardWeights = field(default_factory=RewardWeights)
    vehicle: VehicleLimits = field(default_factory=VehicleLimits)
    """The vehicle's limits: n_max, V0, speed range, altitude (Table 2; ``limits.py``). The
    plant, the planner, the action mapping and the followers all read these."""
    planner: PlannerConfig | None = None
    """Static planner settings; None: the scenario's (``ScenarioSpec.planner``:
    ``PlannerConfig()``, or ``PlannerConfig.table2_literal()`` for "paper_table2")."""
    random_bearing_range_deg: tuple[float, float] = (-45.0, 45.0)
    """Random scenario: sector of start bearings from the target (Fig. 5 / Fig. 9)."""
    render_mode: str | None = one_of(None, RENDER_MODES, optional=True)
    """None, "human" or "rgb_array"."""
    fault: str = one_of("none", FAULTS)
    """Mid-flight faults (``faults.py``): "none"; "degraded" (one UAV's overload authority
    drops to ``fault_authority`` x n_max, or its bias jumps to ``fault_bias``, equal odds);
    "lost" (one UAV leaves the episode; the metrics are then over the others)."""
    fault_time_range_s: tuple[float, float] = (60.0, 180.0)
    """When the fault strikes, uniform in this range, s."""
    fault_authority: float = bounded(0.6, 0.05, 1.0)
    """Degraded authority, as a fraction of n_max."""
    fault_bias: float = bounded(0.15, -0.5, 0.5)
    """Jumped actuator bias b (executed overload = (1 + b) x command)."""
    comms_delay_steps: int = bounded(0, 0, 100, integer=True)
    """Teammates' features in each observation are this many decision steps old
    (``observation.py``, "Communication"; ``comms.py``)."""
    comms_drop_prob: float = bounded(0.0, 0.0, 0.99)
    """Probability that a teammate's message is lost on the way to an agent, per step and
    link: that teammate is then absent from the observation (masked), never shown stale."""
    task: str | None = None
    """The full name (``"windy-v0"``) of the task this configuration was built from, or None:
    a label set by ``uav_coop_env.tasks.make_config(task="windy", **overrides)``, which fills
    every field from the task and then the overrides; the fields, not this label, are the
    configuration (``tasks.overrides_of`` lists where they differ from the task's)."""
    info_level: str = one_of("flat", INFO_LEVELS)
    """"flat" (default): every agent's info has the same keys at reset and at every step, each
    a finite number (``parallel_env.FLAT_INFO_KEYS``), so infos stack into tensors (TorchRL)
    and compare with ``==`` (PettingZoo's seed test). "full": nested dicts (reward terms, the
    episode metrics at the end, arrival pose), with None for undefined values."""

    def _check_names(self) -> None:
        """The fields that name a registered thing: scenario, plant (and the task label's
        type: the task itself is resolved by ``uav_coop_env.tasks.make_config``)."""
        if isinstance(self.scenario, str):
            if self.scenario not in SCENARIOS:
                raise ValueError(f"scenario must be one of {tuple(SCENARIOS)} or a Scenario; "
                                 f"got {self.scenario!r}")
        elif isinstance(self.scenario, Scenario):
            if self.scenario.n_uavs != self.n_uavs:
                raise ValueError(f"n_uavs must equal the Scenario's {self.scenario.n_uavs} "
                                 f"starts; got {self.n_uavs}")
        else:
            raise ValueError(f"scenario must be one of {tuple(SCENARIOS)} or a Scenario; "
                             f"got {type(self.scenario).__name__}")
        if self.plant not in PLANTS:
            raise ValueError(f"plant must be one of {tuple(PLANTS)}; got {self.plant!r}")
        if self.task is not None and not isinstance(self.task, str):
            raise ValueError(f"task must be a full task name (str) or None; got "
                             f"{type(self.task).__name__}")

    def __post_init__(self) -> None:
        self._check_names()
        check_declared(self)  # every field declared with its range or choices
        required = self.scenario_spec.n_uavs if self.scenario_spec else None
        if required is not None and self.n_uavs != required:
            raise ValueError(f"n_uavs must be {required} for scenario {self.scenario!r}; "
                             f"got {self.n_uavs}")
        low, high = self.bias_range
        if not -0.5 <= low <= high <= 0.5:
            raise ValueError(f"bias_range must satisfy -0.5 <= low <= high <= 0.5; "
                             f"got {self.bias_range}")
        if (not isinstance(self.residual_scale, tuple | list) or len(self.residual_scale) != 2
                or not all(0.0 < float(v) <= 1.0 for v in self.residual_scale)):
            raise ValueError(f"residual_scale must be two numbers in (0, 1]; "
                             f"got {self.residual_scale!r}")
        object.__setattr__(self, "residual_scale", tuple(float(v) for v in self.residual_scale))
        times = self.fault_time_range_s
        if (not isinstance(times, tuple | list) or len(times) != 2
                or not 0.0 <= float(times[0]) <= float(times[1]) <= 1e5):
            raise ValueError(f"fault_time_range_s must be (low, high) with 0 <= low <= high "
                             f"<= 1e5 s (a fault after the episode's end never strikes); "
                             f"got {times!r}")
        object.__setattr__(self, "fault_time_range_s", (float(times[0]), float(times[1])))
        # Ranges that depend on another field stay here.
        check_range("safety_distance_m", self.safety_distance_m, self.collision_distance_m, 1e4)
        if not isinstance(self.reward_weights, RewardWeights):
            raise ValueError("reward_weights must be a RewardWeights (or a dict of its fields)")
        if self.planner is None:
            object.__setattr__(self, "planner", self.scenario_spec.planner()
                               if self.scenario_spec else PlannerConfig())
        if not isinstance(self.planner, PlannerConfig):
            raise ValueError("planner must be a PlannerConfig (or a dict of its fields)")
        if not isinstance(self.vehicle, VehicleLimits):
            raise ValueError("vehicle must be a VehicleLimits (or a dict of its fields)")
        # One vehicle: the planner plans for the env's (a planner given another is refused).
        if self.planner.vehicle != self.vehicle:
            if self.planner.vehicle != VehicleLimits():
                raise ValueError(f"planner.vehicle {self.planner.vehicle} differs from the "
                                 f"env's vehicle {self.vehicle}; set vehicle= on the env only")
            object.__setattr__(self, "planner", dataclasses.replace(self.planner,
                                                                    vehicle=self.vehicle))
        self._check_arcs_flyable_in_the_strongest_wind()

    def _check_arcs_flyable_in_the_strongest_wind(self) -> None:
        """Where each episode draws its wind up to ``wind_max_mps``, every plan's tightest arc
        (``planner.min_turn_radius_m``: the longest path keeps it, Eq. (3)) must be flyable
        at V0 + that wind (``planning.radius.check_flyable``), or every reset would refuse
        its plan; say so here, at configuration time."""
        spec, planner = self.scenario_spec, self.planner
        assert planner is not None
        if spec is None or not spec.wind_drawn:
            return
        check_flyable(np.array([planner.min_turn_radius_m]), planner, self.wind_max_mps,
                      wind_name="wind_max_mps")

    @property
    def scenario_spec(self) -> ScenarioSpec | None:
        """The registered ``ScenarioSpec`` of a named scenario (None for a ``Scenario``)."""
        return SCENARIOS[self.scenario] if isinstance(self.scenario, str) else None

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Build from keyword arguments; dicts are accepted for the nested dataclasses.

        A task is not resolved here: ``uav_coop_env.tasks.make_config(task="windy", ...)``
        (which the environments call) starts from the task's keywords."""
        reject_unknown(cls, kwargs, "keyword")
        if kwargs.get("task") is not None:
            raise ValueError(f"task={kwargs['task']!r}: EnvConfig does not know the tasks; "
                             f"build it with uav_coop_env.tasks.make_config(task=..., ...) "
                             f"(the environments do)")
        # A scenario that fixes the team size gives the default n_uavs.
        name = kwargs.get("scenario", cls.scenario)
        if "n_uavs" not in kwargs and isinstance(name, str) and name in SCENARIOS:
            required = SCENARIOS[name].n_uavs
            if required is not None:
                kwargs["n_uavs"] = required
        if "n_uavs" not in kwargs and isinstance(name, Scenario):
            kwargs["n_uavs"] = name.n_uavs
        if isinstance(kwargs.get("reward_weights"), dict):
            reject_unknown(RewardWeights, kwargs["reward_weights"], "reward weight")
            kwargs["reward_weights"] = RewardWeights(**kwargs["reward_weights"])
        if isinstance(kwargs.get("vehicle"), dict):
            reject_unknown(VehicleLimits, kwargs["vehicle"], "vehicle field")
            kwargs["vehicle"] = VehicleLimits(**kwargs["vehicle"])
        if isinstance(kwargs.get("planner"), dict):
            kwargs["planner"] = PlannerConfig.from_dict(kwargs["planner"])
        return cls(**kwargs)
