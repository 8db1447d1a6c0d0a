"""Plant speed: agent-decision-steps per second (one UAV advanced 0.5 s), one thread.

Run: python benchmarks/bench_plants.py [--quick]

Targets: point-mass >= 5,000,000/s at B*N = 4096; 6-DOF >= 100,000/s at 4096 and
>= 10,000/s at 4 (the ParallelEnv case). Random commands within the limits, calm air; the
figures include the Python-side validation of every call. "six_dof_heun" and "six_dof_ab2"
are the 6-DOF with Heun's and the two-step Adams-Bashforth integrator instead of RK4;
"six_dof_lanes" the same RK4 as "six_dof", 8 bodies per vector instruction.

Then the 6-DOF's accuracy for each integrator and internal step: the largest position
difference over 12 km of flight (turns both ways at up to the overload limit, speed changes,
in moderate turbulence) from the same flight integrated by RK4 at 0.0025 s, whose autopilot
samples at 400 Hz (the targets' measure); and, at 0.01 s, from the same aircraft with its
100 Hz autopilot integrated by RK4 at 0.0025 s (the integrator's own error).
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
    make_plant,
)

TARGETS = {("point_mass", 4096): 5e6,
           **{(name, bodies): target
              for name in ("six_dof", "six_dof_heun", "six_dof_ab2", "six_dof_lanes")
              for bodies, target in ((4096, 1e5), (4, 1e4))}}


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


def position_error_m(internal_dt_s: float, integrator: str = "rk4",
                     reference_dt_s: float = 0.0025, distance_m: float = 12_000.0,
                     reference_autopilot_substeps: int = 1, kernel: str = "per_body") -> float:
    """Largest distance, over ``distance_m`` of flight of 4 UAVs, between the 6-DOF flown
    by ``integrator`` (and ``kernel``) at ``internal_dt_s`` and by RK4 at ``reference_dt_s``
    with its autopilot sampled every ``reference_autopilot_substeps`` substeps (the same
    commands and air), m."""
    from uav_coop_env.disturbances import DisturbanceConfig, DisturbanceModel

    plants = [SixDofPlant(SixDofConfig(internal_dt_s=internal_dt_s, integrator=integrator,
                                       kernel=kernel)),
              SixDofPlant(SixDofConfig(internal_dt_s=reference_dt_s,
                                       autopilot_substeps=reference_autopilot_substeps))]
    v0, n_max = plants[0].limits.nominal_speed_mps, plants[0].limits.max_overload
    steps = int(distance_m / (v0 * 0.5))
    rng = np.random.default_rng(1)
    # A command schedule held 10 s at a time: turns both ways and speed changes.
    hold = 20
    n_cmd = rng.uniform(-n_max, n_max, (steps // hold + 1, 4)).repeat(hold, axis=0)
    v_cmd = rng.uniform(0.85 * v0, 1.15 * v0, (steps // hold + 1, 4)).repeat(hold, axis=0)
    air = DisturbanceModel(DisturbanceConfig(wind_speed_mps=5.0, turbulence="moderate"), 1, 4,
                           np.random.default_rng(2), dt=0.5)
    winds = [air.step() for _ in range(steps)]
    poses = np.column_stack([np.arange(4) * 3000.0, np.zeros(4), np.zeros(4)])[None]
    states = [plant.initial_state(poses) for plant in plants]
    worst = 0.0
    for k in range(steps):
        cmd = np.stack([n_cmd[k], v_cmd[k]], -1)[None]
        states = [plant.step(x, cmd, winds[k]) for plant, x in zip(plants, states, strict=True)]
        a, b = (plant.positions(x) for plant, x in zip(plants, states, strict=True))
        worst = max(worst, float(np.hypot(*(a - b).reshape(-1, 2).T).max()))
    return worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    seconds = 0.5 if args.quick else 2.0
    plants = {
        "point_mass": PointMassPlant(),
        "six_dof": SixDofPlant(),
        "six_dof_heun": make_plant("six_dof_heun"),
        "six_dof_ab2": make_plant("six_dof_ab2"),
        "six_dof_lanes": make_plant("six_dof_lanes"),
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
    for integrator, h in (("rk4", 0.01), ("rk4", 0.02), ("heun", 0.01), ("heun", 0.02),
                          ("ab2", 0.01), ("ab2", 0.02)):
        print(f"six_dof, {integrator} at {h:g} s: largest position error over 12 km against "
              f"RK4 at 0.0025 s (autopilot at 400 Hz): {position_error_m(h, integrator):.3g} m")
    for integrator in ("rk4", "heun", "ab2"):
        error = position_error_m(0.01, integrator, reference_autopilot_substeps=4)
        print(f"six_dof, {integrator} at 0.01 s: largest position error over 12 km against "
              f"RK4 at 0.0025 s with the same 100 Hz autopilot: {error:.3g} m")
    for reference_autopilot_substeps, against in ((1, "(autopilot at 400 Hz)"),
                                                  (4, "with the same 100 Hz autopilot")):
        error = position_error_m(0.01, kernel="lanes",
                                 reference_autopilot_substeps=reference_autopilot_substeps)
        print(f"six_dof_lanes (rk4) at 0.01 s: largest position error over 12 km against RK4 "
              f"at 0.0025 s {against}: {error:.3g} m")
    lanes, per_body = (position_error_m(0.01, kernel=kernel, reference_dt_s=0.01)
                       for kernel in ("lanes", "per_body"))
    print(f"six_dof_lanes against six_dof (both RK4 at 0.01 s) over 12 km: {lanes:.3g} m "
          f"(six_dof against itself: {per_body:.3g} m)")


if __name__ == "__main__":
    main()
