"""The CoopVecEnv's step time as an episode goes on, and where it goes: random actions, point
mass, plan pool of 256 (as ``bench_peers.py``), for two commits' packages in alternation.

Run from the repository root:
    python benchmarks/bench_vecenv_by_step.py OLD_COMMIT NEW_COMMIT [--agents 16384]
        [--steps 450] [--rounds 3]

Why by step: ``bench_peers.py`` times about a second from a reset, and a step costs more as
the episode goes on. Right after a reset the UAVs of the teams that share a pool row sit at
the same place on it and read the same table lines; under random actions they spread along
their paths and far off them (median cross-track ~8 km after 250 steps), so each UAV's
samples are lines of their own and the observations' clip and heading trigonometry see
other values. Each commit runs in a fresh interpreter on its own worktree (removed at the
end); the commits alternate for ``--rounds`` rounds. Printed per round and commit: the mean
agent-steps/s over blocks of 50 steps, and the median time of the step's stages over the
last 200 steps (a wrapper times each call, which adds ~1 us a stage).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from commit_trees import commit_trees, run_script  # noqa: E402

#: Run in each commit's tree (its package first on the path), this checkout's benchmarks.
MEASURE = r"""
import sys, time
import numpy as np
sys.path.insert(0, sys.argv[1])
import uav_coop_env
assert uav_coop_env.__file__.startswith(sys.argv[1]), uav_coop_env.__file__
from bench_vecenv import KWARGS
import uav_coop_env.sim.core as core_mod
import uav_coop_env.sim.observations as core_obs
from uav_coop_env.envs.vector import CoopVecEnv
from uav_coop_env.sim.plan_pool import PlanPool
from uav_coop_env.tasks import make_config

agents, steps = int(sys.argv[2]), int(sys.argv[3])
pool = PlanPool.build(make_config(**KWARGS), 256, np.random.default_rng(0))
env = CoopVecEnv(n_teams=agents // 4, seed=0, plan_pool=pool, **KWARGS)
stages = {}

def timed(owner, name, label):
    inner = getattr(owner, name)
    def wrapper(*args, **kwargs):
        t0 = time.perf_counter()
        out = inner(*args, **kwargs)
        stages.setdefault(label, []).append(time.perf_counter() - t0)
        return out
    setattr(owner, name, wrapper)

timed(core_mod, "bookkeeping", "bookkeeping (projection, events, rewards)")
timed(core_obs, "observations", "observations")
timed(env.core.plant, "step_trusted", "plant")
timed(core_mod.CoopCore, "step", "core step")
rng = np.random.default_rng(0)
actions = rng.uniform(-1, 1, (16, env.num_envs, 2)).astype(np.float32)
env.reset()
for k in range(3):  # compilation and caches
    env.step(actions[k])
times, arcs = [], []
for s in range(steps):
    t0 = time.perf_counter()
    env.step(actions[s % 16])
    times.append(time.perf_counter() - t0)
    arcs = [*arcs[-2:], env.core.proj.s.copy()]
times = np.array(times)
blocks = [f"{agents / times[a:a + 50].mean() / 1e3:,.0f}" for a in range(0, steps - 49, 50)]
print("k agent-steps/s by 50 steps:", " ".join(blocks))
tail = min(200, steps)
print(f"  step {1e3 * np.median(times[-tail:]):.2f} ms (median, last {tail} steps); stages:",
      "; ".join(f"{k} {1e3 * np.median(v[-tail:]):.2f}" for k, v in stages.items()))
ds = env.core.table.ds
cross = np.abs(env.core.proj.cross)
moved = (arcs[2] - arcs[1]) / ds
missed_by = np.abs(arcs[2] - (2 * arcs[1] - arcs[0])) / ds
print(f"  at the end: median |cross-track| {np.median(cross):,.0f} m, beyond its 10 km bound "
      f"{np.mean(cross > 10000.0):.0%}; the last step's foot moved "
      f"{np.percentile(moved, 1):+.1f} to {np.percentile(moved, 99):+.1f} samples (1st-99th "
      f"percentile); extrapolated from the two before, within a sample for "
      f"{np.mean(missed_by <= 1.0):.1%}")
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--agents", type=int, default=16384)
    parser.add_argument("--steps", type=int, default=450)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    if args.rounds < 1 or args.steps < 50 or args.agents < 4 or args.agents % 4:
        raise SystemExit("--rounds >= 1, --steps >= 50, --agents a multiple of 4")
    with commit_trees({"old": args.old, "new": args.new}) as (trees, tmp):
        for round_ in range(1, args.rounds + 1):
            for name, tree in trees.items():
                out = run_script(MEASURE, [str(tree), str(args.agents), str(args.steps)], tmp,
                                 pythonpath=HERE)
                print(f"round {round_}, {name}: {out.strip()}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
