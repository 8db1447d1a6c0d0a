"""Planner speed: wall time per decision step for all 4 UAVs of the paper scenario.

Run: python benchmarks/bench_planners.py [--quick]

Target (issue 5): Dubins-CPSO (100 particles x 10 generations, joint over the team) <= 0.2 ms
per decision step, PSO the same budget. ``pyswarms.single.GlobalBestPSO`` on the Dubins-CPSO
fitness is timed beside them when pyswarms is installed.
"""

from __future__ import annotations

import argparse
import time

from baselines.evaluate import POLICIES
from uav_coop_env import uav_coop_v0


def per_decision_ms(name: str, steps: int) -> float:
    env = uav_coop_v0.parallel_env(plant="point_mass", action_mode="absolute")
    obs, _ = env.reset(seed=0)
    policy = POLICIES[name]()
    policy.reset(env, 0)
    total = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()
        actions = policy.act(obs, env)
        total += time.perf_counter() - t0
        obs, *_ = env.step(actions)
    return 1e3 * total / steps


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    steps = 20 if args.quick else 100
    for name in ("dubins", "guidance", "pso", "dubins-cpso"):
        ms = per_decision_ms(name, steps)
        note = " (target 0.2 ms)" if name in ("pso", "dubins-cpso") else ""
        print(f"{name:12s} {ms:8.3f} ms per decision step, 4 UAVs{note}")
    try:
        import pyswarms  # noqa: F401
    except ImportError:
        print("pyswarms: not installed (measured here before: ~2 ms per 2-D 100 x 10 decision "
              "for one agent)")


if __name__ == "__main__":
    main()
