"""uav_coop_env: cooperative time-on-target flight of fixed-wing UAVs (Liu, Fan, Hao,
"Dubins-CPSO", Appl. Sci. 2026, 16(4), 1880).

- ``from uav_coop_env import uav_coop_v0``: the PettingZoo environment (parallel and AEC);
- ``gymnasium.make("UAVCoop-v0")``: the centralized single-agent form (registered here);
- ``dubins``, ``planning``, ``plants``, ``disturbances``, ``metrics``: the building blocks.

Geometry, planning, plants and disturbances import no RL library themselves; the Gymnasium
registration below is the package's only import of one at import time.
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

from gymnasium.envs.registration import register, registry

try:
    __version__ = version("uav_coop_env")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"

if "UAVCoop-v0" not in registry:
    register(id="UAVCoop-v0", entry_point="uav_coop_env.centralized_env:UAVCoopCentralEnv")


def __getattr__(name: str):
    # Lazy: importing the geometry does not build the environment modules.
    if name == "uav_coop_v0":
        return import_module("uav_coop_env.uav_coop_v0")
    raise AttributeError(f"module 'uav_coop_env' has no attribute {name!r}")


__all__ = ["__version__", "uav_coop_v0"]
