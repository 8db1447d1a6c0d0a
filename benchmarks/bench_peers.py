"""Ours beside MPE2 and VMAS, in one process, interleaved: the ratios the speed targets are
stated in (``pip install -e ".[bench]"`` for the peers; torch 2.13.0 first).

Run: python benchmarks/bench_peers.py [--repeats 5] [--seconds 1.0] [--large]

Each round measures every row once, in turn, for ``--seconds``; the table gives the median
over ``--repeats`` rounds, so a machine that slows down mid-run slows every column alike.
Random actions; one torch thread for VMAS; our point mass unless the row says 6-DOF.

| row | ours | peer | target |
|---|---|---|---|
| ParallelEnv, point mass | env-steps/s, N = 4 | MPE2 ``simple_spread`` N = 4, continuous | >= 4x |
| ParallelEnv, 6-DOF | env-steps/s, N = 4 | the same | >= 2x |
| ParallelEnv, 6-DOF, Heun (``six_dof_heun``) | env-steps/s, N = 4 | the same | >= 2x |
| ParallelEnv, 6-DOF, Adams-Bashforth (``six_dof_ab2``) | env-steps/s, N = 4 | the same | >= 2x |
| ParallelEnv, 6-DOF, RK4 over 8 lanes (``six_dof_lanes``) | env-steps/s, N = 4 | the same | >= 2x |
| CoopVecEnv, 256 agents | agent-steps/s | VMAS ``simple_spread``, 4 agents x 64 envs | >= 2x |
| CoopVecEnv, 4096 agents | agent-steps/s | VMAS, 1024 envs | >= 1x |
| CoopVecEnv, 16,384 agents (``--large``) | agent-steps/s | VMAS, 4096 envs | >= 1x |
| CoopVecEnv, 4096 agents, moderate turbulence, 1 gust/min | agent-steps/s | ours, calm | >= 0.5x |

MPE2's module is found by whatever version suffix the installed mpe2 uses
(``bench_env.simple_spread_module``).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_env import simple_spread_module, steps_per_second  # noqa: E402
from bench_vecenv import rate_vec  # noqa: E402

from uav_coop_env import uav_coop_v0  # noqa: E402
from uav_coop_env.envs.vector import CoopVecEnv  # noqa: E402
from uav_coop_env.plants import PLANTS  # noqa: E402
from uav_coop_env.sim.plan_pool import PlanPool  # noqa: E402
from uav_coop_env.tasks import make_config

KWARGS = {"scenario": "random", "plant": "point_mass"}


def ours_parallel(plant: str) -> Callable[[float], float]:
    env = uav_coop_v0.parallel_env(scenario="random", plant=plant)
    return lambda seconds: steps_per_second(env, seconds)


def mpe2_parallel() -> Callable[[float], float] | None:
    spread = simple_spread_module()
    if spread is None:
        return None
    env = spread.parallel_env(N=4, continuous_actions=True)
    return lambda seconds: steps_per_second(env, seconds)


#: The disturbed row's air: the ``windy`` task's turbulence and gusts.
DISTURBED = {"turbulence": "moderate", "gust_rate_per_min": 1.0}


def ours_vec(agents: int, **extra: object) -> Callable[[float], float]:
    teams = agents // 4
    kwargs = {**KWARGS, **extra}
    pool = PlanPool.build(make_config(**kwargs), min(256, 4 * teams),
                          np.random.default_rng(0))
    env = CoopVecEnv(n_teams=teams, seed=0, plan_pool=pool, **kwargs)
    return lambda seconds: rate_vec(env, seconds)


def vmas_vec(n_envs: int) -> Callable[[float], float] | None:
    try:
        import torch
        import vmas
    except ImportError:
        return None
    torch.set_num_threads(1)
    env = vmas.make_env("simple_spread", num_envs=n_envs, device="cpu",
                        continuous_actions=True, n_agents=4, seed=0)
    env.reset()
    gen = torch.Generator().manual_seed(0)
    pool = [[torch.rand(n_envs, 2, generator=gen) * 2 - 1 for _ in env.agents]
            for _ in range(8)]

    def rate(seconds: float) -> float:
        steps, t0 = 0, time.perf_counter()
        while steps < 3 or time.perf_counter() - t0 < seconds:
            env.step(pool[steps % 8])
            steps += 1
        return steps * n_envs * len(env.agents) / (time.perf_counter() - t0)

    rate(0.2)  # warm-up
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seconds", type=float, default=1.0)
    parser.add_argument("--large", action="store_true", help="add the 16,384-agent row")
    args = parser.parse_args()
    rows = [("ParallelEnv N=4, point mass (env-steps/s)", ours_parallel("point_mass"),
             mpe2_parallel(), "MPE2 simple_spread N=4", 4.0),
            ("ParallelEnv N=4, 6-DOF (env-steps/s)", ours_parallel("six_dof"),
             mpe2_parallel(), "MPE2 simple_spread N=4", 2.0),
            ("CoopVecEnv 256 agents (agent-steps/s)", ours_vec(256), vmas_vec(64),
             "VMAS simple_spread 64 envs", 2.0),
            ("CoopVecEnv 4096 agents (agent-steps/s)", ours_vec(4096), vmas_vec(1024),
             "VMAS 1024 envs", 1.0),
            ("CoopVecEnv 4096 agents, turbulence + gusts (agent-steps/s)",
             ours_vec(4096, **DISTURBED), ours_vec(4096), "ours without them", 0.5)]
    cheaper = (("six_dof_heun", "Heun's integrator"), ("six_dof_ab2", "Adams-Bashforth"),
               ("six_dof_lanes", "RK4 over 8 lanes"))
    for k, (plant, integrator) in enumerate(c for c in cheaper if c[0] in PLANTS):
        # (the package measured may predate them: before_after.sh)
        rows.insert(2 + k, (f"ParallelEnv N=4, 6-DOF with {integrator} (env-steps/s)",
                            ours_parallel(plant), mpe2_parallel(), "MPE2 simple_spread N=4",
                            2.0))
    if args.large:
        rows.append(("CoopVecEnv 16384 agents (agent-steps/s)", ours_vec(16384),
                     vmas_vec(4096), "VMAS 4096 envs", 1.0))
    samples: dict[int, tuple[list[float], list[float]]] = {k: ([], []) for k in range(len(rows))}
    for _ in range(args.repeats):
        for k, (_, ours, peer, _, _) in enumerate(rows):
            samples[k][0].append(ours(args.seconds))
            if peer is not None:
                samples[k][1].append(peer(args.seconds))
    print(f"medians of {args.repeats} interleaved rounds, {args.seconds:g} s each")
    print("| what | ours | peer | peer figure | ratio | target |")
    print("|---|---|---|---|---|---|")
    for k, (name, _, peer, peer_name, target) in enumerate(rows):
        ours_median = statistics.median(samples[k][0])
        if peer is None:
            print(f"| {name} | {ours_median:,.0f} | {peer_name}: not installed | – | – | "
                  f">= {target:g}x |")
            continue
        peer_median = statistics.median(samples[k][1])
        ratio = ours_median / peer_median
        print(f"| {name} | {ours_median:,.0f} | {peer_name} | {peer_median:,.0f} | "
              f"{ratio:.2f}x | >= {target:g}x ({'met' if ratio >= target else 'not met'}) |")


if __name__ == "__main__":
    main()
