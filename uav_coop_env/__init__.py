"""uav_coop_env: cooperative time-on-target flight of fixed-wing UAVs (Liu, Fan, Hao,
"Dubins-CPSO", Appl. Sci. 2026, 16(4), 1880).

- ``from uav_coop_env import uav_coop_v0``: the PettingZoo environment (parallel and AEC);
- ``gymnasium.make("UAVCoop-v0")``: the centralized single-agent form, once any environment
  face or ``uav_coop_env.envs.registration`` is imported (or, in one line,
  ``gymnasium.make("uav_coop_env.envs.registration:UAVCoop-v0")``);
- ``uav_coop_env.envs.vector.CoopVecEnv``: many teams batched, as a stable-baselines3 VecEnv;
- the blocks below them, each a folder (``docs/design.md``, "Architecture"): ``common``,
  ``geometry``, ``planning``, ``plants``, ``disturbances``, ``sim`` (the batched core), and
  ``envs`` (the faces); ``tasks`` names the benchmark's tasks.

Importing the package loads no RL library, not even gymnasium: the building blocks are
usable without one, and the environment modules load on first use.
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("uav_coop_env")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"


def __getattr__(name: str):
    # Lazy: importing the geometry does not build the environment modules.
    if name == "uav_coop_v0":
        return import_module("uav_coop_env.uav_coop_v0")
    raise AttributeError(f"module 'uav_coop_env' has no attribute {name!r}")


__all__ = ["__version__", "uav_coop_v0"]
