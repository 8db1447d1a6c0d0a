"""Flight plants behind one batched interface: the 6-DOF aircraft (paper Eq. (1)/(2)) and a
point-mass model for fast training.

Both take states ``(B, N, columns)`` and ``step(state, command, disturbance, dt)`` with
``command[..., :] = (n_z, airspeed_mps)``; ``make_plant(name)`` picks one of ``PLANTS``:
"six_dof", "six_dof_heun" and "six_dof_ab2" (the same aircraft, cheaper integrators),
"six_dof_lanes" (the same RK4, 8 bodies per vector instruction) or "point_mass".
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from uav_coop_env.disturbances.sample import Disturbance  # the plants' input, re-exported
from uav_coop_env.plants.aero import AeroModel
from uav_coop_env.plants.base import CommandLimits
from uav_coop_env.plants.layout import PointMass, SixDof
from uav_coop_env.plants.point_mass import PointMassConfig, PointMassPlant
from uav_coop_env.plants.six_dof import (
    ActuatorConfig,
    AutopilotGains,
    SixDofConfig,
    SixDofPlant,
    TrimPoint,
    integrator_config,
    lanes_config,
    trim_level,
)

#: The one list of plants: name -> (plant class, config class or maker). Every choice of a plant by
#: name (``EnvConfig.plant``, the CLI, the training config) reads it. A new plant is its own
#: module plus one ``register_plant`` line (``CONTRIBUTING.md``).
PLANTS: dict[str, tuple[type, Callable[..., Any]]] = {}


def register_plant(name: str, plant_class: type, config_class: Callable[..., Any]) -> None:
    """Add a plant: ``plant_class(config)`` must be a ``BatchedPlant`` and ``config_class``
    (a config class, or a function that makes one) take a ``limits=`` keyword
    (``CommandLimits``)."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"plant name must be a non-empty string; got {name!r}")
    if name in PLANTS:
        raise ValueError(f"plant {name!r} is already registered")
    PLANTS[name] = (plant_class, config_class)


register_plant("six_dof", SixDofPlant, SixDofConfig)
register_plant("point_mass", PointMassPlant, PointMassConfig)
#: The 6-DOF with cheaper integrators, about as close to a fine RK4 flight as RK4 at the same
#: step: Heun's method (~1.5-1.8x the speed) and two-step Adams-Bashforth (~4x). Neither is
#: the tasks' default (their published results use RK4).
for _integrator in ("heun", "ab2"):
    register_plant(f"six_dof_{_integrator}", SixDofPlant, integrator_config(_integrator))
#: The same RK4 6-DOF over 8 bodies per vector instruction: the tasks' ``six_dof`` to
#: round-off, ~4x its speed on large batches (not yet the tasks' default: their published
#: results were made by the per-body kernel, and round-off moves a chaotic flight's digits).
register_plant("six_dof_lanes", SixDofPlant, lanes_config)


def make_plant(name: str, config: Any = None, limits: CommandLimits | None = None) -> Any:
    """The plant called ``name`` with ``config`` (default: its config class's defaults, with
    ``limits`` if given)."""
    if name not in PLANTS:
        raise ValueError(f"plant must be one of {tuple(PLANTS)}; got {name!r}")
    cls, config_cls = PLANTS[name]
    if config is None:
        config = config_cls() if limits is None else config_cls(limits=limits)
    return cls(config)


__all__ = ["AeroModel", "ActuatorConfig", "AutopilotGains", "CommandLimits", "Disturbance",
           "PLANTS", "PointMass", "PointMassConfig", "PointMassPlant", "SixDof", "SixDofConfig",
           "SixDofPlant", "TrimPoint", "make_plant", "register_plant", "trim_level"]
