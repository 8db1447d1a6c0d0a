"""Two commits' CoopVecEnv speed without the peers, interleaved: the rate at 4,096 and
16,384 agents (point mass, plan pool of 256, as ``bench_peers.py``) and the projection alone
on that state (``bench_projection.py``), each commit's package in a fresh interpreter, the
two alternating.

Run from the repository root: python benchmarks/ab_vecenv.py OLD_COMMIT NEW_COMMIT [--rounds 3]

Each commit is checked out into a temporary worktree (removed at the end). Prints each
round and the medians over rounds (of each round's best of three 3 s runs).
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from commit_trees import commit_trees, run_script  # noqa: E402

#: Run in each commit's tree (its package first on the path); this checkout's benchmarks.
MEASURE = r"""
import sys
sys.path.insert(0, sys.argv[1])
from bench_peers import ours_vec
from bench_projection import measure
rates = []
for agents in (4096, 16384):
    run = ours_vec(agents)
    run(1.0)
    rates.append(max(run(3.0) for _ in range(3)))
print(*rates, measure(16384, 100, 15)[1])
"""
COLUMNS = ("4,096 agents (agent-steps/s)", "16,384 agents (agent-steps/s)",
           "projection of 16,384 UAVs (ms)")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    if args.rounds < 1:
        raise SystemExit("--rounds must be >= 1")
    with commit_trees({"old": args.old, "new": args.new}) as (trees, tmp):
        results: dict[str, list[list[float]]] = {"old": [], "new": []}
        for round_ in range(1, args.rounds + 1):
            for name, tree in trees.items():
                out = run_script(MEASURE, [str(HERE)], tmp, pythonpath=tree)
                results[name].append([float(v) for v in out.split()])
                print(f"round {round_}, {name}: " + ", ".join(
                    f"{c} {v:,.2f}" for c, v in zip(COLUMNS, results[name][-1], strict=True)),
                    flush=True)
        print("| what | old | new |\n|---|---|---|")
        for k, column in enumerate(COLUMNS):
            old, new = (statistics.median(r[k] for r in results[n]) for n in ("old", "new"))
            print(f"| {column}, median of rounds | {old:,.2f} | {new:,.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
