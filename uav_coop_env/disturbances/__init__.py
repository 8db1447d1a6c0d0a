"""Disturbances: constant wind, actuator bias, Dryden turbulence, 1-cosine gusts."""

from uav_coop_env.disturbances.dryden import DrydenParameters, dryden_parameters
from uav_coop_env.disturbances.model import DisturbanceConfig, DisturbanceModel, GustConfig
from uav_coop_env.disturbances.sample import Disturbance

__all__ = ["Disturbance", "DisturbanceConfig", "DisturbanceModel", "DrydenParameters",
           "GustConfig", "dryden_parameters"]
