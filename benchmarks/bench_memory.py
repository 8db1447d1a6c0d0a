"""Resident memory: a CoopVecEnv of 16,384 agents stepped for many steps, and a 1,000-trial
``uav-coop evaluate`` run; each sampled as it runs, to show whether it grows with the steps.

Run from the repository root: python -m benchmarks.bench_memory [--agents 16384] [--steps 1000]
[--trials 1000] [--pool 512] (it reads resident memory with ``studies.flight_checks``).

The VecEnv draws its geometries from a plan pool of 512 (planning 4,096 teams at every
reset would take minutes); its reference table holds the pool's paths sampled every 5 m.
The evaluate run is one policy (Guidance) on one worker in this process, so its memory is
this process's.
"""

from __future__ import annotations

import argparse
import tempfile
import threading
import time

import numpy as np

from studies.flight_checks import resident_mib


def vecenv_memory(agents: int, steps: int, pool: int) -> None:
    from uav_coop_env.envs.vector import CoopVecEnv

    before = resident_mib()
    env = CoopVecEnv(n_teams=agents // 4, seed=0, plan_pool=pool, plant="point_mass",
                     scenario="random")
    rng = np.random.default_rng(0)
    env.reset()
    table = env.core.table
    table_mib = 4 * table.x.size * 8 / 2**20
    print(f"CoopVecEnv, {env.num_envs} agents: {resident_mib() - before:.0f} MiB after reset "
          f"(reference table {table_mib:.0f} MiB: {table.x.shape[0]} pooled plans x "
          f"{table.x.shape[1]} UAVs x {table.n_samples} samples x 4 arrays)")
    marks = []
    t0 = time.perf_counter()
    for k in range(1, steps + 1):
        env.step(rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32))
        if k % max(steps // 10, 1) == 0:
            marks.append((k, resident_mib()))
    wall = time.perf_counter() - t0
    first, last = marks[0], marks[-1]
    print(f"  resident {first[1]:.1f} MiB after {first[0]} steps -> {last[1]:.1f} MiB after "
          f"{last[0]} steps ({(last[0] - first[0]) * env.num_envs / 1e6:.1f} M agent-steps "
          f"between; {steps * env.num_envs / wall / 1e3:.0f} k agent-steps/s)")


def evaluate_memory(trials: int) -> None:
    from baselines.harness.monte_carlo import EvalConfig, evaluate

    samples: list[float] = []
    done = threading.Event()

    def sample() -> None:
        # One sample at the start and one at the end besides the periodic ones, so a short
        # run (one under the period) still has its figures.
        samples.append(resident_mib())
        while not done.wait(0.5):
            samples.append(resident_mib())
        samples.append(resident_mib())

    sampler = threading.Thread(target=sample, daemon=True)
    with tempfile.TemporaryDirectory() as out:
        sampler.start()
        t0 = time.perf_counter()
        evaluate(EvalConfig(policies=("guidance",), trials=trials, workers=1, out=out,
                            plant="six_dof"), progress=False, plots=False)
        done.set()
        sampler.join()
    wall = time.perf_counter() - t0
    tenth = samples[len(samples) // 10]
    print(f"evaluate, {trials} trials (Guidance, 6-DOF, one worker): resident {tenth:.1f} MiB "
          f"a tenth of the way in -> {samples[-1]:.1f} MiB at the end (peak "
          f"{max(samples):.1f}), {wall:.0f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", type=int, default=16_384)
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--trials", type=int, default=1000)
    parser.add_argument("--pool", type=int, default=512, help="pre-planned geometries")
    args = parser.parse_args()
    vecenv_memory(args.agents, args.steps, args.pool)
    evaluate_memory(args.trials)


if __name__ == "__main__":
    main()
