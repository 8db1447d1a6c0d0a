"""The projection onto the reference paths alone: from the paths' runs (what the env runs)
against the scan of the whole window (its definition), on the positions of a ``CoopVecEnv``
under random actions.

Run: python benchmarks/bench_projection.py [--agents 4096 16384] [--steps 100] [--repeats 15]
[--flush]

For each team size the VecEnv (point mass, plan pool of 256, as in ``bench_peers.py``) takes
``--steps`` random steps; then both projections run on the same positions and previous
along-track positions, interleaved, and the medians are printed (with the median
cross-track distance: under random actions the UAVs drift far from their paths). The two
give the same projection to the bit (``tests/test_kernel_twins.py``); this checks it too.
With ``--flush`` 64 MiB are read through the cache before each projection, as the env's
other stages and its other UAVs' table rows do between one step's projection and the next:
the table's reads then come from memory, as in a step.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_vecenv import KWARGS  # noqa: E402

from uav_coop_env.envs.vector import CoopVecEnv  # noqa: E402
from uav_coop_env.sim.plan_pool import PlanPool  # noqa: E402
from uav_coop_env.tasks import make_config

#: Bytes read before each projection with ``--flush``: twice the last-level cache of most
#: CPUs.
FLUSH_BYTES = 64 * 2**20


def measure(agents: int, steps: int, repeats: int,
            flush: bool = False) -> tuple[float, float, float]:
    """(median cross-track m, ms by runs, ms by the scan) for ``agents`` agents."""
    teams = agents // 4
    pool = PlanPool.build(make_config(**KWARGS), min(256, 4 * teams),
                          np.random.default_rng(0))
    env = CoopVecEnv(n_teams=teams, seed=0, plan_pool=pool, **KWARGS)
    env.reset()
    rng = np.random.default_rng(0)
    for _ in range(steps):
        env.step(rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32))
    core = env.core
    table, pos, s_prev = core.table, core.pos.copy(), core.proj.s.copy()
    runs, scan = table.project(pos, s_prev), table.project(pos, s_prev, scan_only=True)
    for a, b in ((runs.s, scan.s), (runs.cross, scan.cross), (runs.psi, scan.psi)):
        if not np.array_equal(a, b):
            raise SystemExit("the projection by runs differs from the scan")
    times: dict[bool, list[float]] = {False: [], True: []}
    sweep = np.ones(FLUSH_BYTES // 8) if flush else None
    for _ in range(repeats):
        for scan_only in (False, True):
            if sweep is not None:
                sweep.sum()
            start = time.perf_counter()
            table.project(pos, s_prev, scan_only=scan_only)
            times[scan_only].append(time.perf_counter() - start)
    return (float(np.median(np.abs(core.proj.cross))),
            1e3 * statistics.median(times[False]), 1e3 * statistics.median(times[True]))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--agents", type=int, nargs="+", default=[4096, 16384])
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--flush", action="store_true",
                        help="read 64 MiB through the cache before each projection")
    args = parser.parse_args(argv)
    if min(args.agents) < 4 or args.steps < 0 or args.repeats < 1:
        raise SystemExit("--agents must be >= 4, --steps >= 0 and --repeats >= 1")
    print("| agents | median cross-track (m) | by runs (ms) | by the scan (ms) | scan / runs |")
    print("|---|---|---|---|---|")
    for agents in args.agents:
        cross, runs_ms, scan_ms = measure(agents, args.steps, args.repeats, args.flush)
        print(f"| {agents:,} | {cross:,.0f} | {runs_ms:.2f} | {scan_ms:.2f} | "
              f"{scan_ms / runs_ms:.2f}x |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
