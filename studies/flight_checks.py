"""What the soak and the extremes sweep check every step: finite values everywhere, and each
plant inside the vehicle's physical envelope.

The envelope (``Envelope.of``) is the airframe's, not the controller's: the commanded speed
stays in [0.8, 1.2] V0 (the plants clip commands), but gusts and turbulence move the air mass
and so the airspeed beyond that band. What must hold whatever the disturbance:

- airspeed above the 1 g stall speed of the aero model (``AeroModel``: lift never exceeds
  C_L,max = cl0 + cl_alpha * alpha_stall, so V_s = sqrt(2 m g / (rho S C_L,max))) and below
  1.5 V0 (no dive: thrust and drag balance near V0);
- |n_z| (the horizontal overload state) below 3.8, a normal-category structural limit load;
- altitude within 500 m of the commanded flight level (level flight, Eq. (2)).
"""

from __future__ import annotations

import math
import resource
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uav_coop_env.common.atmosphere import GRAVITY_MPS2, isa_density
from uav_coop_env.plants.aero import AeroModel

STRUCTURAL_LOAD_LIMIT = 3.8
ALTITUDE_BAND_M = 500.0


@dataclass(frozen=True)
class Envelope:
    """Bounds every UAV's state must stay in (module docstring)."""

    min_airspeed_mps: float
    max_airspeed_mps: float
    max_abs_overload: float
    altitude_m: float
    altitude_band_m: float

    @classmethod
    def of(cls, config: Any) -> Envelope:
        """The envelope of an ``EnvConfig``'s vehicle."""
        a, v = AeroModel(), config.vehicle
        cl_max = a.cl0 + a.cl_alpha * math.radians(a.alpha_stall_deg)
        rho = float(isa_density(v.altitude_m))
        stall = math.sqrt(2 * a.mass_kg * GRAVITY_MPS2 / (rho * a.ref_area_m2 * cl_max))
        return cls(stall, 1.5 * v.nominal_speed_mps, STRUCTURAL_LOAD_LIMIT, v.altitude_m,
                   ALTITUDE_BAND_M)


@dataclass
class FlightStats:
    """Running extremes and counts over many steps."""

    steps: int = 0
    episodes: int = 0
    non_finite: int = 0
    outside_envelope: int = 0
    min_airspeed: float = math.inf
    max_airspeed: float = -math.inf
    max_abs_overload: float = 0.0
    max_altitude_error: float = 0.0
    arrivals: int = 0
    collisions: int = 0
    problems: list[str] = field(default_factory=list)

    def note(self, what: str) -> None:
        if len(self.problems) < 20:
            self.problems.append(what)

    def check_step(self, env: Any, obs: dict, rewards: dict, infos: dict, where: str,
                   envelope: Envelope) -> None:
        """Check one ParallelEnv step's outputs and the plant state behind them."""
        self.steps += 1
        self.arrivals += sum(bool(info["arrived"]) for info in infos.values())
        self.collisions += sum(bool(info["collided"]) for info in infos.values())
        core = env.unwrapped.core
        values = [*obs.values(), np.fromiter(rewards.values(), float, len(rewards)),
                  np.asarray([v for info in infos.values() for v in info.values()
                              if isinstance(v, int | float)], dtype=float), core.state]
        if not all(np.isfinite(v).all() for v in values):
            self.non_finite += 1
            self.note(f"non-finite value at {where}")
            return
        flying = core.active[0] | _just_ended(infos, core)
        plant = core.plant
        v = plant.airspeeds(core.state)[0][flying]
        n = np.abs(plant.overloads(core.state)[0][flying])
        alt = np.abs(core.state[0, :, plant.layout.ALT][flying] - envelope.altitude_m)
        if v.size:
            self.min_airspeed = min(self.min_airspeed, float(v.min()))
            self.max_airspeed = max(self.max_airspeed, float(v.max()))
            self.max_abs_overload = max(self.max_abs_overload, float(n.max()))
            self.max_altitude_error = max(self.max_altitude_error, float(alt.max()))
            if (v.min() < envelope.min_airspeed_mps or v.max() > envelope.max_airspeed_mps
                    or n.max() > envelope.max_abs_overload
                    or alt.max() > envelope.altitude_band_m):
                self.outside_envelope += 1
                self.note(f"outside the envelope at {where}: V {v.min():.1f}-{v.max():.1f} "
                          f"m/s, |n| {n.max():.2f}, altitude error {alt.max():.0f} m")

    def merge(self, other: FlightStats) -> None:
        for name in ("steps", "episodes", "non_finite", "outside_envelope", "arrivals",
                     "collisions"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.min_airspeed = min(self.min_airspeed, other.min_airspeed)
        self.max_airspeed = max(self.max_airspeed, other.max_airspeed)
        self.max_abs_overload = max(self.max_abs_overload, other.max_abs_overload)
        self.max_altitude_error = max(self.max_altitude_error, other.max_altitude_error)
        for p in other.problems:
            self.note(p)


def _just_ended(infos: dict, core: Any) -> np.ndarray:
    """UAVs that ended this very step (their state is the last one flown)."""
    ended = np.zeros(core.n, dtype=bool)
    for agent in infos:
        ended[int(agent.rsplit("_", 1)[1])] = True
    return ended & ~core.active[0]


def actions(env: Any, rng: np.random.Generator, mode: str, step: int) -> dict:
    """Random actions, or full-authority bang-bang switching sign every step."""
    if mode == "bang-bang":
        sign = 1.0 if step % 2 == 0 else -1.0
        return {a: np.array([sign, -sign], np.float32) for a in env.agents}
    return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}


def resident_mib() -> float:
    """This process's resident memory now, MiB (``/proc``; peak RSS where it is missing)."""
    status = Path("/proc/self/status")
    if status.exists():
        for line in status.read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
