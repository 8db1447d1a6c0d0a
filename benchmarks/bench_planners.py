"""Planner speed: wall time per decision step for all 4 UAVs of the paper scenario.

Run: python benchmarks/bench_planners.py [--quick]

Target: Dubins-CPSO (100 particles x 10 generations, joint over the team) <= 0.2 ms
per decision step, PSO the same budget. ``pyswarms.single.GlobalBestPSO`` on the Dubins-CPSO
fitness is timed beside them when pyswarms is installed, and so is our compiled swarm alone
(its exact kernel and its fast one, ``SwarmPlannerConfig.kernel``) on the same problem
(without the policy's own work around it: the bounds, the reference waypoints, the
re-planner, the actions), which is what the ratio compares.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np

from baselines.harness.monte_carlo import POLICIES
from uav_coop_env import uav_coop_v0


def per_decision_ms(name: str, steps: int) -> float:
    """Mean wall time of ``policy.act`` over ``steps`` decisions of the paper scenario, ms,
    after one untimed decision (the first call of a compiled kernel in a process loads it
    from numba's cache: ~40 ms, which would add 2 ms to a 20-step mean)."""
    env = uav_coop_v0.parallel_env(plant="point_mass", action_mode="absolute")
    obs, _ = env.reset(seed=0)
    policy = POLICIES[name]()
    policy.reset(env, 0)
    obs, *_ = env.step(policy.act(obs, env))
    total = 0.0
    for _ in range(steps):
        t0 = time.perf_counter()
        actions = policy.act(obs, env)
        total += time.perf_counter() - t0
        obs, *_ = env.step(actions)
    return 1e3 * total / steps


def main() -> None:
    logging.getLogger("pyswarms").setLevel(logging.ERROR)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    steps = 20 if args.quick else 100
    for name in ("dubins", "guidance", "pso", "dubins-cpso", "pso-fast", "dubins-cpso-fast"):
        ms = per_decision_ms(name, steps)
        note = " (target 0.2 ms)" if "pso" in name else ""
        print(f"{name:16s} {ms:8.3f} ms per decision step, 4 UAVs{note}")
    try:
        import pyswarms
    except ImportError:
        print("pyswarms: not installed (measured here before: ~2 ms per 2-D 100 x 10 decision "
              "for one agent)")
    else:
        theirs = pyswarms_ms(pyswarms, steps)
        print(f"pyswarms.single.GlobalBestPSO, 100 x 10 on the same compiled Dubins-CPSO cost: "
              f"{theirs:.3f} ms per decision step")
        for kernel, function in (("exact", "optimise_team"), ("fast", "optimise_team_fast")):
            ours = optimiser_ms(steps, kernel)
            print(f"ours, the optimiser alone ({function}, 100 x 10, CPSO swarm, {kernel} "
                  f"kernel) on the same problem: {ours:.3f} ms; pyswarms / ours: "
                  f"{theirs / ours:.1f}x (target 10x)")


def first_decision_problem():
    """The Dubins-CPSO team problem of the paper scenario's first decision and its bounds
    (overload +-1, speed rate +-1.5 m/s^2): what both optimisers below solve."""
    from baselines.swarm._team_kernel import CPSO, TeamProblem

    env = uav_coop_v0.parallel_env(plant="point_mass", action_mode="absolute")
    env.reset(seed=0)
    n = len(env.possible_agents)
    table, dt = env.team.reference_table, env.config.dt
    target_s = np.full(n, 100.0 * 10 * dt)
    wx, wz, wpsi = table.point(target_s[None])
    args = (CPSO, TeamProblem(
        np.ascontiguousarray(env.team.poses), env.team.airspeeds_mps,
        env.team.wind_estimate_mps, float(dt), 10, 80.0,
        120.0, 1.0, np.stack([wx[0], wz[0]], -1), wpsi[0], np.zeros(n), np.ones(n, bool),
        np.zeros((10, n)), 500.0, 50.0, 200.0, 100.0, 1e6, 0.0,
        np.array([u.slot for u in env.plan.uavs]),
        np.zeros(2), np.zeros(n, bool)))
    bounds = (np.concatenate([np.full(n, -1.0), np.full(n, -1.5)]),
              np.concatenate([np.full(n, 1.0), np.full(n, 1.5)]))
    return args, bounds


def optimiser_ms(steps: int, kernel: str = "exact") -> float:
    """Our compiled swarm (Dubins-CPSO's configuration) on ``first_decision_problem``, by
    the exact or the fast kernel (``SwarmPlannerConfig.kernel``; the fast one draws a new
    key from the same Generator for each decision, as the policy does)."""
    from baselines.swarm._fast_team_kernel import optimise_team_fast
    from baselines.swarm._team_kernel import optimise_team
    from baselines.swarm.optimizer import SwarmConfig

    (mode, problem), (low, high) = first_decision_problem()
    config, rng = SwarmConfig(), np.random.default_rng(0)
    budget = (config.particles, config.generations, config.as_array(),
              np.zeros((0, low.size)), mode, problem)

    def solve():
        if kernel == "fast":
            return optimise_team_fast(int(rng.integers(0, 2**63 - 1)), low, high, *budget)
        return optimise_team(rng, low, high, *budget)

    solve()  # loads the compiled kernel
    t0 = time.perf_counter()
    for _ in range(steps):
        solve()
    return 1e3 * (time.perf_counter() - t0) / steps


def pyswarms_ms(pyswarms, steps: int) -> float:
    """GlobalBestPSO with the same budget on the Dubins-CPSO team cost of
    ``first_decision_problem`` (the cost is compiled; pyswarms' own loop is numpy)."""
    from baselines.swarm._team_kernel import team_cost

    args, bounds = first_decision_problem()
    n = bounds[0].size // 2
    opt_args = {"c1": 1.5, "c2": 1.5, "w": 0.7}
    cost = lambda x: team_cost(np.ascontiguousarray(x), *args)  # noqa: E731
    cost(np.zeros((2, 2 * n)))
    t0 = time.perf_counter()
    for _ in range(steps):
        optimizer = pyswarms.single.GlobalBestPSO(n_particles=100, dimensions=2 * n,
                                                  options=opt_args, bounds=bounds)
        optimizer.optimize(cost, iters=10, verbose=False)
    return 1e3 * (time.perf_counter() - t0) / steps


if __name__ == "__main__":
    main()
