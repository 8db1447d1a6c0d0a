"""uav_coop_env: cooperative time-on-target flight of fixed-wing UAVs (Liu, Fan, Hao,
"Dubins-CPSO", Appl. Sci. 2026, 16(4), 1880).

Modules so far: ``dubins`` (exact batched Dubins geometry), ``reference`` (reference paths),
``planning`` (the static cooperative planner of Sec. 3.1.2), ``scenarios``, ``plotting``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("uav_coop_env")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.1.0"

__all__ = ["__version__"]
