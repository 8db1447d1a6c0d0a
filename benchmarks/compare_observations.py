"""How many observation features two commits give differently, to the bit: a CoopVecEnv of
1,024 teams of 8 UAVs (point mass, a plan pool of 64) under the same random actions.

Run from the repository root: python benchmarks/compare_observations.py OLD_COMMIT NEW_COMMIT
[--steps 800] [--teams 1024] [--uavs 8]

Each commit is checked out into a temporary worktree (removed at the end) and run in a fresh
interpreter; prints the number of float32 features compared, how many differ, and the first
few with their values and the distance between them in units of the last place.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from commit_trees import commit_trees, run_script  # noqa: E402

#: Run in each commit's tree: the observations of every step, saved to argv[2].
RUN = r"""
import sys
import numpy as np
sys.path.insert(0, sys.argv[1])
import uav_coop_env
assert uav_coop_env.__file__.startswith(sys.argv[1]), uav_coop_env.__file__
try:  # 1.0's tree
    from uav_coop_env.envs.vector import CoopVecEnv
    from uav_coop_env.sim.plan_pool import PlanPool
    from uav_coop_env.tasks import make_config
except ImportError:  # the flat package before it
    from uav_coop_env.env_config import EnvConfig
    from uav_coop_env.plan_pool import PlanPool
    from uav_coop_env.vector import CoopVecEnv
    make_config = EnvConfig.from_kwargs

steps, teams, uavs = (int(v) for v in sys.argv[3:6])
kwargs = {"scenario": "random", "plant": "point_mass", "n_uavs": uavs}
pool = PlanPool.build(make_config(**kwargs), 64, np.random.default_rng(1))
env = CoopVecEnv(n_teams=teams, seed=3, plan_pool=pool, **kwargs)
env.reset()
rng = np.random.default_rng(2)
out = np.lib.format.open_memmap(sys.argv[2], mode="w+", dtype=np.float32,
                                shape=(steps, env.num_envs, env.observation_space.shape[0]))
for s in range(steps):
    out[s] = env.step(rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32))[0]
out.flush()
"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--steps", type=int, default=800)
    parser.add_argument("--teams", type=int, default=1024)
    parser.add_argument("--uavs", type=int, default=8)
    args = parser.parse_args(argv)
    with commit_trees({"old": args.old, "new": args.new}) as (trees, tmp):
        observations = {}
        for name, tree in trees.items():
            path = tmp / f"{name}.npy"
            run_script(RUN, [str(tree), str(path), str(args.steps), str(args.teams),
                             str(args.uavs)], tmp)
            observations[name] = np.load(path, mmap_mode="r")
        old, new = observations["old"], observations["new"]
        differ = np.argwhere(old != new)
        print(f"{old.size:,} float32 features ({args.steps} steps x {old.shape[1]:,} agents "
              f"x {old.shape[2]}): {len(differ):,} differ")
        for step, agent, feature in differ[:10].tolist():
            a, b = old[step, agent, feature], new[step, agent, feature]
            ulps = abs(float(a) - float(b)) / float(np.spacing(np.abs(a)))
            print(f"  step {step}, agent {agent}, feature {feature}: {a!r} -> {b!r} "
                  f"({ulps:.0f} units in the last place)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
