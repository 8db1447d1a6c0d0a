"""A pool of pre-planned episode geometries, so fast vectorised training does not plan at reset.

Planning one random scenario (``plan_cooperative``) costs milliseconds. A VecEnv of 1,024
teams whose episodes last ~500 steps resets about two teams per step, which would cost more
than the whole step. The pool plans P geometries (starts, target, plan) once; each new episode draws
one of them and draws its own wind (speed uniform in [0, ``wind_max_mps``], direction
uniform) and its own actuator bias, so episodes still differ in every disturbance. Wind does
not enter the plan (the plan is geometric: paper Sec. 3.1), so a pooled episode is exactly an
episode of that geometry under that wind.

The pooled reference paths are sampled once into one ``ReferenceTable`` of P rows, which
every core using the pool reads through its own row selection (no copies).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace

import numpy as np
from tqdm.auto import tqdm

from uav_coop_env.geometry.reference_table import ReferenceTable
from uav_coop_env.planning.plan import plan_cooperative
from uav_coop_env.planning.plan_types import CooperativePlan
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.sim.scenarios import Scenario


def draw_scenario(config: EnvConfig, rng: np.random.Generator) -> Scenario:
    """The scenario of a new episode under ``config`` (a named one, or the fixed one given)."""
    spec = config.scenario_spec
    if spec is None:  # a Scenario given as such
        assert isinstance(config.scenario, Scenario)
        return config.scenario
    return spec.draw(config, rng)


def _wind_drawn(config: EnvConfig) -> bool:
    spec = config.scenario_spec
    return spec is not None and spec.wind_drawn


def _fixed(config: EnvConfig) -> bool:
    spec = config.scenario_spec
    return spec is None or spec.fixed


def design_wind_mps(config: EnvConfig, scenario: Scenario) -> float:
    """The strongest mean wind an episode of ``config`` can have, m/s: the plan's arcs must be
    flyable in it (where the wind is drawn per episode, up to ``wind_max_mps``)."""
    if _wind_drawn(config):
        return max(config.wind_max_mps, scenario.wind_speed_mps)
    return scenario.wind_speed_mps


def plan_for(config: EnvConfig, scenario: Scenario) -> CooperativePlan:
    """The static cooperative plan of ``scenario`` with ``config``'s planner."""
    planner = config.planner
    assert planner is not None  # EnvConfig resolves None to the scenario's planner
    if scenario.terminal_radius_m is not None:
        planner = replace(planner, terminal_radius_m=scenario.terminal_radius_m)
    return plan_cooperative(scenario.starts, scenario.target, planner,
                            design_wind_mps=design_wind_mps(config, scenario))


@dataclass
class PlanPool:
    """P planned geometries (build with ``PlanPool.build``).

    Attributes:
        config: the environment configuration the geometries were drawn under.
        scenarios: P scenarios (their wind is redrawn per episode for random scenarios).
        plans: P cooperative plans.
        table: their reference paths, one stored row each.
    """

    config: EnvConfig
    scenarios: list[Scenario]
    plans: list[CooperativePlan]
    table: ReferenceTable

    @classmethod
    def build(cls, config: EnvConfig, size: int, rng: np.random.Generator,
              progress: bool = False) -> PlanPool:
        """Plan ``size`` geometries drawn with ``rng``."""
        if not isinstance(size, int | np.integer) or isinstance(size, bool) or size < 1:
            raise ValueError(f"plan pool size must be an int >= 1; got {size!r}")
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"rng must be a numpy.random.Generator; got {type(rng).__name__}")
        if _fixed(config):
            size = 1  # a fixed scenario has one geometry
        scenarios, plans = [], []
        for _ in tqdm(range(int(size)), desc="planning pool", disable=not progress, leave=False):
            scenario = draw_scenario(config, rng)
            scenarios.append(scenario)
            plans.append(plan_for(config, scenario))
        table = ReferenceTable([list(p.reference_paths) for p in plans])
        return cls(config, scenarios, plans, table)

    @property
    def size(self) -> int:
        return len(self.plans)

    def table_view(self) -> ReferenceTable:
        """A table object of its own (own row selection) over the pool's shared samples."""
        return copy.copy(self.table)

    def draw(self, rng: np.random.Generator) -> tuple[int, Scenario, CooperativePlan]:
        """A geometry for a new episode: (pool row, scenario with fresh wind, plan)."""
        row = int(rng.integers(self.size))
        scenario = self.scenarios[row]
        if _wind_drawn(self.config):
            scenario = replace(scenario,
                               wind_speed_mps=float(rng.uniform(0.0, self.config.wind_max_mps)),
                               wind_direction_deg=float(rng.uniform(0.0, 360.0)))
        return row, scenario, self.plans[row]
