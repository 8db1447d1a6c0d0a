"""Plant speed: agent-decision-steps per second (one UAV advanced 0.5 s), one thread.

Run: python benchmarks/bench_plants.py [--quick]

Targets: point-mass >= 5,000,000/s at B*N = 4096; 6-DOF >= 100,000/s at 4096 and
>= 10,000/s at 4 (the ParallelEnv case). Random commands within the limits, calm air; the
figures include the Python-side validation of every call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from uav_coop_env.plants import (
    PointMassConfig,
    PointMassPlant,
    SixDofConfig,
    SixDofPlant,
)

TARGETS = {("point_mass", 4096): 5e6, ("six_dof", 4096): 1e5, ("six_dof", 4): 1e4}


def rate(plant, bodies: int, seconds: float) -> float:
    """Agent-steps per second of ``plant`` stepping ``bodies`` UAVs."""
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-2e4, 2e4, (bodies, 2)), rng.uniform(0, 6, bodies)])
    state = plant.initial_state(poses.reshape(1, bodies, 3))
    cmd = np.stack([rng.uniform(-1, 1, bodies), rng.uniform(80, 120, bodies)], -1)[None]
    state = plant.step(state, cmd)  # compile / load the cache
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(10):
            state = plant.step(state, cmd)
        steps += 10
    return bodies * steps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    seconds = 0.5 if args.quick else 2.0
    plants = {
        "point_mass": PointMassPlant(),
        "six_dof": SixDofPlant(),
        "six_dof (internal step 0.02 s)": SixDofPlant(SixDofConfig(internal_dt_s=0.02)),
        "point_mass (internal step 0.1 s)": PointMassPlant(PointMassConfig(internal_dt_s=0.1)),
    }
    print(f"{'plant':34s} {'B*N':>6s} {'agent-steps/s':>15s}  target")
    for name, plant in plants.items():
        for bodies in (4, 256, 4096):
            r = rate(plant, bodies, seconds)
            target = TARGETS.get((name, bodies))
            note = "" if target is None else f"{target:,.0f} ({r / target:.2f}x)"
            print(f"{name:34s} {bodies:>6d} {r:>15,.0f}  {note}")


if __name__ == "__main__":
    main()
