"""Named, versioned, frozen tasks: the benchmark's difficulty ladder.

A task is a bundle of environment keywords (scenario, team size, disturbances, observation
limits) under a versioned name such as ``"windy-v0"``, with the seeds it is evaluated on.
``uav_coop_v0.parallel_env(task="windy")`` (and ``CoopVecEnv``, ``gymnasium.make``) build
the task's configuration; keywords given beside it override its fields, and the harness
records them (``overrides_of``). A bare name means the newest version.

Tasks are frozen: ``tests/test_tasks.py`` pins a digest of every task's *full* resolved
configuration (every ``EnvConfig`` field, defaults included, and the evaluation seeds), so a
change to a task, or to a default it relies on, fails that test until the task gets a new
version. ``docs/tasks.md`` has a card for each: what it tests, why it is hard, its seeds.

Evaluation trials: trial k of task T is the episode reset with seed ``T.eval_seed + k``
(k < ``T.eval_trials``). Train on other seeds: every task's evaluation seeds lie in
[2,000,000, 3,000,000).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

from uav_coop_env.common.config_fields import ACTS_ONLY_WITH, OMIT_AT_DEFAULT
from uav_coop_env.sim.config import EnvConfig

#: A versioned task name: letters, digits, hyphens, then "-v" and the version number.
_VERSIONED = re.compile(r"^(?P<base>[a-z][a-z0-9-]*?)-v(?P<version>\d+)$")
#: Fields that change how an environment is watched, not the task.
_NOT_PART_OF_A_TASK = ("render_mode", "info_level", "task")


@dataclass(frozen=True)
class TaskSpec:
    """One version of one task.

    Attributes:
        name: the task's name without version, e.g. ``"windy"``.
        version: its version; a changed task is a new version, never an edit.
        env: the ``EnvConfig`` keywords that define it (everything else is the default).
        description: one line for tables and the CLI.
        tests: what a policy must be able to do to pass it.
        why_hard: what makes it harder than the task below it on the ladder.
        eval_seed: the first evaluation seed.
        eval_trials: evaluation trials (the leaderboard runs all of them).
    """

    name: str
    version: int
    env: Mapping[str, Any]
    description: str
    tests: str
    why_hard: str
    eval_seed: int
    eval_trials: int = 100

    def __post_init__(self) -> None:
        if not re.fullmatch(r"[a-z][a-z0-9-]*", self.name) or _VERSIONED.match(self.name):
            raise ValueError(f"task name must be lower-case letters, digits and hyphens, "
                             f"without a version suffix; got {self.name!r}")
        if not isinstance(self.version, int) or self.version < 0:
            raise ValueError(f"task version must be an int >= 0; got {self.version!r}")
        if "task" in self.env:
            raise ValueError("a task's env may not name another task")
        if not 2_000_000 <= self.eval_seed < 3_000_000 - self.eval_trials:
            raise ValueError(f"eval_seed must leave its trials in [2,000,000, 3,000,000); "
                             f"got {self.eval_seed}")
        if not 1 <= self.eval_trials <= 100_000:
            raise ValueError(f"eval_trials must be in [1, 100000]; got {self.eval_trials}")
        object.__setattr__(self, "env", MappingProxyType(dict(self.env)))

    @property
    def full_name(self) -> str:
        """``name-vN``."""
        return f"{self.name}-v{self.version}"

    @property
    def eval_seeds(self) -> range:
        """The evaluation seeds, trial k first at ``eval_seed + k``."""
        return range(self.eval_seed, self.eval_seed + self.eval_trials)


#: The one list of tasks, by full name (``name-vN``).
TASKS: dict[str, TaskSpec] = {}


def register_task(spec: TaskSpec) -> None:
    """Add a task version (a full name can be registered once)."""
    if not isinstance(spec, TaskSpec):
        raise TypeError(f"spec must be a TaskSpec; got {type(spec).__name__}")
    if spec.full_name in TASKS:
        raise ValueError(f"task {spec.full_name!r} is already registered; a changed task "
                         f"is a new version")
    seeds = set(spec.eval_seeds)
    for other in TASKS.values():
        if seeds & set(other.eval_seeds):
            raise ValueError(f"task {spec.full_name!r}'s evaluation seeds overlap "
                             f"{other.full_name!r}'s")
    TASKS[spec.full_name] = spec


def get_task(name: str) -> TaskSpec:
    """The task of a full name (``"windy-v0"``) or the newest version of a bare one."""
    if not isinstance(name, str):
        raise TypeError(f"task must be a task name (str); got {type(name).__name__}")
    if name in TASKS:
        return TASKS[name]
    versions = [t for t in TASKS.values() if t.name == name]
    if not versions:
        raise ValueError(f"task must be one of {task_names()} (or a full name such as "
                         f"'windy-v0'); got {name!r}")
    return max(versions, key=lambda t: t.version)


def task_names() -> tuple[str, ...]:
    """The newest version of every task, in registration order."""
    newest: dict[str, TaskSpec] = {}
    for t in TASKS.values():
        if t.name not in newest or t.version > newest[t.name].version:
            newest[t.name] = t
    return tuple(t.full_name for t in newest.values())


def task_kwargs(name: str, **overrides: Any) -> dict[str, Any]:
    """The ``EnvConfig`` keywords of task ``name`` with ``overrides`` applied, and ``task``
    set to its full name. A dict given for a nested field the task also sets as a dict
    (``planner``, ``vehicle``, ``reward_weights``) updates the task's field by field:
    ``planner={"deconflict_swaps": 8}`` beside ``crowded-n8`` keeps the task's deconflicting
    planner. Anything else (a ``PlannerConfig`` itself, say) replaces the task's value."""
    spec = get_task(name)
    merged = {key: {**spec.env[key], **value}
              if isinstance(value, Mapping) and isinstance(spec.env.get(key), Mapping)
              else value for key, value in overrides.items()}
    return {**spec.env, **merged, "task": spec.full_name}


def make_config(**kwargs: Any) -> EnvConfig:
    """The ``EnvConfig`` of the environments' keyword arguments: with ``task`` (a bare name
    such as ``"windy"`` or a full one such as ``"windy-v0"``), the task's keywords with the
    others applied over them (``task_kwargs``) and the task's full name as its label;
    without, ``EnvConfig.from_kwargs(**kwargs)``."""
    task = kwargs.pop("task", None)
    if task is None:
        return EnvConfig.from_kwargs(**kwargs)
    resolved = task_kwargs(task, **kwargs)
    label = resolved.pop("task")
    return dataclasses.replace(EnvConfig.from_kwargs(**resolved), task=label)


def _plain(value: Any) -> Any:
    """A JSON-able form of a config value (dataclasses as dicts, tuples as lists; fields
    whose switch is off left out, ``config_fields.ACTS_ONLY_WITH``, and later fields at
    their default, ``config_fields.OMIT_AT_DEFAULT``)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)
                if getattr(value, f.metadata.get(ACTS_ONLY_WITH, ""), True)
                and not (f.metadata.get(OMIT_AT_DEFAULT)
                         and getattr(value, f.name) == f.default)}
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def task_fields(config: Any) -> dict[str, Any]:
    """Every field of an ``EnvConfig`` that defines the task (JSON-able, nested)."""
    return {f.name: _plain(getattr(config, f.name)) for f in dataclasses.fields(config)
            if f.name not in _NOT_PART_OF_A_TASK}


def config_digest(config: Any, spec: TaskSpec | None = None) -> str:
    """A digest (12 hex digits) of everything that defines ``config``'s task: its fields and,
    given ``spec``, the task's evaluation seeds."""
    fields = task_fields(config)
    if spec is not None:
        fields["_eval"] = [spec.eval_seed, spec.eval_trials]
    text = json.dumps(fields, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def overrides_of(config: Any) -> dict[str, Any]:
    """The fields in which ``config`` differs from its task's configuration (``{}``: none, or
    a config built without a task)."""
    if getattr(config, "task", None) is None:
        return {}
    reference = make_config(task=config.task)
    mine, theirs = task_fields(config), task_fields(reference)
    return {k: v for k, v in mine.items() if v != theirs[k]}


# ----- the ladder -------------------------------------------------------------------------
_RANDOM = {"scenario": "random", "n_uavs": 4, "wind_max_mps": 5.0, "bias_range": (0.0, 0.05)}

register_task(TaskSpec(
    name="paper", version=0, env={"scenario": "paper"}, eval_seed=2_000_000,
    description="Table 2: four UAVs, 5.7 m/s wind, the calibrated plan",
    tests="the reproduction: the paper's geometry, every trial a new actuator bias (0-5 %)",
    why_hard="the floor of the ladder: one geometry, a constant wind"))
register_task(TaskSpec(
    name="random", version=0, env=_RANDOM, eval_seed=2_100_000,
    description="Table A2: starts 20-22 km out, wind 0-5 m/s, bias 0-5 %",
    tests="the Monte Carlo of Sec. 4.1: any start geometry in a 90 deg sector, any heading",
    why_hard="new geometry every episode; wind from any direction"))
register_task(TaskSpec(
    name="windy", version=0, eval_seed=2_200_000,
    # Arcs flyable at V0 + 10 m/s: R >= (110 m/s)^2 / g = 1234 m at n_max = 1 (the plan is
    # refused otherwise); 1300 m leaves n = 0.95 of it.
    env={**_RANDOM, "wind_max_mps": 10.0, "turbulence": "moderate", "gust_rate_per_min": 1.0,
         "planner": {"min_turn_radius_m": 1300.0}},
    description="wind 0-10 m/s, moderate Dryden turbulence, 1-cosine gusts 1/min, bias 0-5 %",
    tests="holding the schedule and the final heading through a stochastic air mass",
    why_hard="turbulence and gusts move UAVs off their paths and ETAs near the slot, where "
             "there is the least room to correct; 10 m/s is 10 % of V0"))
for _n, _seed, _seed_v1 in ((8, 2_300_000, 2_800_000), (16, 2_400_000, 2_900_000)):
    register_task(TaskSpec(
        name=f"crowded-n{_n}", version=0, eval_seed=_seed,
        env={**_RANDOM, "n_uavs": _n, "random_bearing_range_deg": (-10.0, 10.0)},
        description=f"N = {_n} from a 20 deg start sector: planned paths cross",
        tests="separation: the team fans out from a narrow sector to slots all round the ring",
        why_hard=f"{_n} UAVs start in a 20 deg sector (500 m apart) and must reach slots "
                 f"{360 / _n:g} deg apart on the ring, so paths cross on the way in"))
    # v1: the same task with the deconflicting planner (PlannerConfig.deconflict), which
    # keeps the planned paths 500 m apart wherever the starts allow it.
    register_task(TaskSpec(
        name=f"crowded-n{_n}", version=1, eval_seed=_seed_v1,
        env={**_RANDOM, "n_uavs": _n, "random_bearing_range_deg": (-10.0, 10.0),
             "planner": {"deconflict": True}},
        description=f"N = {_n} from a 20 deg start sector, deconflicted plan",
        tests="separation: flying a plan whose paths keep 500 m apart where the starts allow",
        why_hard=f"{_n} UAVs start in a 20 deg sector (500 m apart) and must reach slots "
                 f"{360 / _n:g} deg apart on the ring; the plan turns them apart out of "
                 f"the start and uncrosses their paths, but some starts force a pair "
                 f"closer than 500 m whatever the plan"))
# v2 (N = 8): the planner's departure turns chosen among every combination, and the search
# stopped only where no pair falls short of what its starts allow. At N = 16 that changes
# none of the planned-separation study's shares
# (docs/results/planned_separation/planned_separation.md);
# crowded-n16-v2 below takes the "joint" search instead.
register_task(TaskSpec(
    name="crowded-n8", version=2, eval_seed=2_850_000,
    env={**_RANDOM, "n_uavs": 8, "random_bearing_range_deg": (-10.0, 10.0),
         "planner": {"deconflict": True, "deconflict_departure_search": "exhaustive",
                     "deconflict_clear_m": 0.0}},
    description="N = 8 from a 20 deg start sector, deconflicted plan (every departure "
                "combination)",
    tests="separation: flying a plan that keeps 500 m wherever one departure turn per UAV "
          "allows it",
    why_hard="8 UAVs start in a 20 deg sector (500 m apart) and must reach slots 45 deg apart "
             "on the ring; the plan keeps its paths 500 m apart wherever one constant turn "
             "per UAV out of the start can, but some starts force a pair closer whatever "
             "the plan"))
# v2 (N = 16): the "joint" departure search, which clears most scenarios v1's leaves short
# where the starts allow 500 m (each version's figures: docs/crowded.md).
register_task(TaskSpec(
    name="crowded-n16", version=2, eval_seed=2_950_000,
    env={**_RANDOM, "n_uavs": 16, "random_bearing_range_deg": (-10.0, 10.0),
         "planner": {"deconflict": True, "deconflict_departure_search": "joint",
                     "deconflict_clear_m": 0.0}},
    description="N = 16 from a 20 deg start sector, deconflicted plan (joint departures)",
    tests="separation: flying a plan whose departure turns keep every pair 500 m apart "
          "where one turn per UAV can, and the paths after them too where the search finds "
          "such turns",
    why_hard="16 UAVs start in a 20 deg sector (500 m apart) and must reach slots 22.5 deg "
             "apart on the ring; in most trials the starts alone force a pair closer than "
             "500 m whatever the plan (separation.start_separation_bound_m proves it)"))
# v3 (N = 8 and 16): the search puts the worst pair first (deconflict_objective=
# "worst-first"): v2's summed objective left some pairs planned within the collision
# distance where the starts allow more.
for _n, _seed in ((8, 2_350_000), (16, 2_450_000)):
    register_task(TaskSpec(
        name=f"crowded-n{_n}", version=3, eval_seed=_seed,
        env={**_RANDOM, "n_uavs": _n, "random_bearing_range_deg": (-10.0, 10.0),
             "planner": {"deconflict": True, "deconflict_departure_search": "joint",
                         "deconflict_objective": "worst-first", "deconflict_clear_m": 0.0}},
        description=f"N = {_n} from a 20 deg start sector, deconflicted plan (worst pair "
                    f"first)",
        tests="separation: flying a plan that keeps 500 m where one departure turn per UAV "
              "allows it and, where the starts rule 500 m out, keeps its closest pair as "
              "far apart as its search finds",
        why_hard=f"{_n} UAVs start in a 20 deg sector (500 m apart) and must reach slots "
                 f"{360 / _n:g} deg apart on the ring; "
                 + ("in about 4 of 10 trials" if _n == 8 else "in most trials")
                 + " the starts alone force a pair closer than 500 m whatever the plan "
                   "(separation.start_separation_bound_m proves it)"))
# v4 (N = 8 and 16): starts that allow the safety distance (the scenario random_separable):
# in many of v3's trials the starts alone ruled 500 m out, so 500 m could not be asked of
# the plan; here it can in every trial. The planner
# searches with the summed objective first and worst-first where that leaves a pair short
# ("sum-then-worst-first"): on these starts the summed search clears more plans.
for _n, _seed in ((8, 2_380_000), (16, 2_480_000)):
    register_task(TaskSpec(
        name=f"crowded-n{_n}", version=4, eval_seed=_seed,
        env={**_RANDOM, "scenario": "random_separable", "n_uavs": _n,
             "random_bearing_range_deg": (-10.0, 10.0),
             "planner": {"deconflict": True, "deconflict_departure_search": "joint",
                         "deconflict_objective": "sum-then-worst-first",
                         "deconflict_clear_m": 0.0}},
        description=f"N = {_n} from a 20 deg start sector the team can fly apart from, "
                    f"deconflicted plan",
        tests="separation: a plan that keeps every pair 500 m apart, from starts that "
              "allow it (one departure turn per UAV can)",
        why_hard=f"{_n} UAVs start in a 20 deg sector and must reach slots {360 / _n:g} deg "
                 f"apart on the ring, so their paths cross; the starts leave a way apart, "
                 f"often a narrow one, and the plan must find it for every pair at once"))
# v5 (N = 16): v4 with a retry where the searches leave a pair short: four times the swaps,
# on departure legs of 5-60 s (what it clears: docs/results/separable_separation/).
_V4_N16 = TASKS["crowded-n16-v4"]
register_task(dataclasses.replace(
    _V4_N16, version=5, eval_seed=2_490_000,
    env={**_V4_N16.env, "planner": {
        **_V4_N16.env["planner"], "deconflict_retry_swaps": 192,
        "deconflict_retry_departure_s": (5.0, 10.0, 15.0, 20.0, 30.0, 45.0, 60.0)}},
    description=_V4_N16.description + " with a retry"))
# v6 (N = 16): v5 with the retry on finer departure legs (every 2.5 s to 20 s, then 25, 30
# and every 7.5 s to 60 s), chosen on the few plans v5 leaves short and checked on teams
# they were not chosen on (docs/results/separable_separation/).
_V5_N16 = TASKS["crowded-n16-v5"]
register_task(dataclasses.replace(
    _V5_N16, version=6, eval_seed=2_495_000,
    env={**_V5_N16.env, "planner": {
        **_V5_N16.env["planner"],
        "deconflict_retry_departure_s": (5.0, 7.5, 10.0, 12.5, 15.0, 17.5, 20.0, 25.0, 30.0,
                                         37.5, 45.0, 52.5, 60.0)}},
    description=_V4_N16.description + " with a retry on fine departure legs"))
register_task(TaskSpec(
    name="faults", version=0, eval_seed=2_500_000,
    env={**_RANDOM, "fault": "degraded", "fault_time_range_s": (60.0, 180.0),
         "fault_authority": 0.6, "fault_bias": 0.15},
    description="one UAV's authority drops to 0.6 n_max or its bias jumps to 15 %, mid-flight",
    tests="arriving together when one UAV, unannounced, turns less or more than commanded",
    why_hard="the fault strikes 60-180 s in, on a UAV drawn at random; at 0.6 n_max the "
             "planned 1.2 km arcs are no longer flyable, and a 15 % bias skews every turn"))
register_task(TaskSpec(
    name="faults-lost", version=0, eval_seed=2_600_000,
    env={**_RANDOM, "fault": "lost", "fault_time_range_s": (60.0, 180.0)},
    description="one UAV is lost mid-flight; the others must still arrive together",
    tests="the team's timing without one member (metrics over the UAVs not lost)",
    why_hard="the team mean ETA jumps when a member leaves; policies that track it re-time"))
register_task(TaskSpec(
    name="comms", version=0, eval_seed=2_700_000,
    env={**_RANDOM, "comms_delay_steps": 4, "comms_drop_prob": 0.2},
    description="teammates' features 2 s late (4 steps), each message lost with p = 0.2",
    tests="cooperating on what the messages say: the team ETA and the neighbours as "
          "received, lost ones masked",
    why_hard="an agent's view of the team is 2 s old and a fifth of it missing each step; "
             "separation and timing must hold on that"))
# v1 of the Table A2 tasks (random, windy, faults, faults-lost, comms): the same conditions
# with the deconflicting planner of crowded-n8-v4 and crowded-n16-v4, and a retry with four
# times the swaps where its searches leave a pair short. The paper's planner (v0) leaves
# 29-50 of each of these tasks' 100 evaluation plans with a pair closer than 500 m, and 2-6
# within the 50 m collision distance (docs/results/crowded_trials/crowded_trials.md).
_DECONFLICTED = {"deconflict": True, "deconflict_departure_search": "joint",
                 "deconflict_objective": "sum-then-worst-first", "deconflict_clear_m": 0.0,
                 "deconflict_retry_swaps": 192}
_V1_TESTS = "; the plan keeps every pair 500 m apart wherever the starts allow it"
register_task(TaskSpec(
    name="random", version=1, eval_seed=2_150_000,
    env={**_RANDOM, "planner": _DECONFLICTED},
    description="Table A2: starts 20-22 km out, wind 0-5 m/s, bias 0-5 %, deconflicted plan",
    tests="the Monte Carlo of Sec. 4.1" + _V1_TESTS,
    why_hard="new geometry every episode; wind from any direction; in about three of ten "
             "trials the paper's plan brings a pair within 500 m, and this plan must find "
             "paths that keep them apart"))
register_task(TaskSpec(
    name="windy", version=1, eval_seed=2_250_000,
    env={**_RANDOM, "wind_max_mps": 10.0, "turbulence": "moderate", "gust_rate_per_min": 1.0,
         "planner": {"min_turn_radius_m": 1300.0, **_DECONFLICTED}},
    description="windy-v0's air (wind 0-10 m/s, moderate turbulence, gusts), deconflicted plan",
    tests="holding the schedule and the final heading through a stochastic air mass"
          + _V1_TESTS,
    why_hard="turbulence and gusts move UAVs off their paths and ETAs near the slot, where "
             "there is the least room to correct; 10 m/s is 10 % of V0"))
for _spec, _seed in ((TASKS["faults-v0"], 2_550_000), (TASKS["faults-lost-v0"], 2_650_000),
                     (TASKS["comms-v0"], 2_750_000)):
    register_task(dataclasses.replace(
        _spec, version=1, eval_seed=_seed, env={**_spec.env, "planner": _DECONFLICTED},
        description=_spec.description + ", deconflicted plan", tests=_spec.tests + _V1_TESTS))

