"""Flight plants behind one batched interface: the 6-DOF aircraft (paper Eq. (1)/(2)) and a
point-mass model for fast training.

Both take states ``(B, N, columns)`` and ``step(state, command, disturbance, dt)`` with
``command[..., :] = (n_z, airspeed_mps)``; ``make_plant("six_dof" | "point_mass")`` picks one.
"""

from __future__ import annotations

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
    trim_level,
)

PLANTS = {"six_dof": (SixDofPlant, SixDofConfig), "point_mass": (PointMassPlant, PointMassConfig)}


def make_plant(name: str, config: Any = None) -> SixDofPlant | PointMassPlant:
    """The plant called ``name`` ("six_dof" or "point_mass"), with its config (or default)."""
    if name not in PLANTS:
        raise ValueError(f"plant must be one of {sorted(PLANTS)}; got {name!r}")
    cls, _ = PLANTS[name]
    return cls(config)


__all__ = ["AeroModel", "ActuatorConfig", "AutopilotGains", "CommandLimits", "Disturbance",
           "PLANTS", "PointMass", "PointMassConfig", "PointMassPlant", "SixDof", "SixDofConfig",
           "SixDofPlant", "TrimPoint", "make_plant", "trim_level"]
