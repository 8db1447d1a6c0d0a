"""How far two commits' evaluations of the same trials differ: ``uav-coop evaluate`` run in
each commit's checkout with the same arguments, then every ``episodes.csv`` row compared
(the decision time, a timing, left out) and the summary tables compared without their
timing column.

Run from the repository root: python benchmarks/compare_evaluations.py OLD_COMMIT NEW_COMMIT
[evaluate's arguments; default: --policies ppo,sac --scenario random --trials 100 --seed 0
--plant point_mass --workers 2]

or, for a change that must leave every result as it was (a refactor), with ``--every-task``
instead of evaluate's arguments: the README's main job (50 random 6-DOF trials of the four
scripted planners), the shipped PPO and SAC on 40 point-mass trials, and every task of the
board (``docs/leaderboard.json``) with every scripted policy and PPO and SAC on its first
4 evaluation trials, each compared in turn.

Each commit is checked out into a temporary worktree (removed at the end) and evaluated in
a fresh interpreter. Prints how many rows differ, the largest relative difference of each
numeric column that moved (with its policy and trial), how many yes/no cells changed, and
whether the two ``summary.md`` are the same but for the decision times.
"""

from __future__ import annotations

import csv
import json
import math
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from commit_trees import commit_trees, run_script  # noqa: E402

DEFAULT = ["--policies", "ppo,sac", "--scenario", "random", "--trials", "100", "--seed", "0",
           "--plant", "point_mass", "--workers", "2"]
#: Columns that are timings, not results.
TIMING_COLUMNS = {"decision_ms"}

#: Run in each commit's tree: its own ``uav-coop evaluate`` with argv[2:], out to argv[1].
RUN = r"""
import sys
tree = sys.argv[1]
sys.path.insert(0, tree)
import baselines, uav_coop_env
assert uav_coop_env.__file__.startswith(tree) and baselines.__file__.startswith(tree)
try:  # the command line's home since 1.0's tree; uav_coop_env.cli before
    from uav_coop_cli.main import main
except ImportError:
    from uav_coop_env.cli import main
sys.argv = ["uav-coop", "evaluate", "--out", *sys.argv[2:]]
raise SystemExit(main())
"""


def read_rows(folder: Path) -> list[dict[str, str]]:
    with open(folder / "episodes.csv", newline="") as f:
        return list(csv.DictReader(f))


def without_timings(summary: str) -> str:
    """``summary.md`` with the cells of its "ms / decision" column blanked."""
    lines, column = [], None
    for line in summary.splitlines():
        cells = line.split("|")
        names = [cell.strip() for cell in cells]
        if "ms / decision" in names:
            column = names.index("ms / decision")
        elif column is not None and len(cells) > column and re.search(r"\d", cells[column]):
            cells[column] = " "
        elif not line.startswith("|"):
            column = None
        lines.append("|".join(cells))
    return "\n".join(lines)


def compare(old: Path, new: Path) -> None:
    a, b = read_rows(old), read_rows(new)
    if len(a) != len(b):
        print(f"{len(a)} rows against {len(b)}: not the same trials")
        return
    moved_rows, flipped = 0, 0
    worst: dict[str, tuple[float, str, str]] = {}
    for x, y in zip(a, b, strict=True):
        moved = False
        for key in x:
            if key in TIMING_COLUMNS or x[key] == y[key]:
                continue
            moved = True
            try:
                u, v = float(x[key]), float(y[key])
            except ValueError:
                flipped += 1
                continue
            if math.isnan(u) or math.isnan(v):
                flipped += 1
                continue
            rel = abs(u - v) / max(abs(u), abs(v))
            if rel > worst.get(key, (0.0, "", ""))[0]:
                worst[key] = (rel, x["policy"], x["trial"])
        moved_rows += moved
    print(f"rows: {len(a)}; differing: {moved_rows}; yes/no or defined/undefined cells "
          f"changed: {flipped}")
    for key, (rel, policy, trial) in sorted(worst.items(), key=lambda kv: -kv[1][0]):
        print(f"  {key}: largest relative difference {rel:.2e} ({policy}, trial {trial})")
    same = without_timings((old / "summary.md").read_text()) == without_timings(
        (new / "summary.md").read_text())
    print(f"summary.md the same but for the decision times: {'yes' if same else 'no'}")
    if not same:
        print((new / "summary.md").read_text())


#: The README's main job, the shipped learned policies, then each board task (``--every-task``).
MAIN_JOB = ["--policies", "dubins,pso,dubins-cpso,guidance", "--scenario", "random", "--trials",
            "50", "--seed", "0", "--plant", "six_dof", "--workers", "2"]
LEARNED = ["--policies", "ppo,sac", "--scenario", "random", "--trials", "40", "--seed", "0",
           "--plant", "point_mass", "--workers", "2"]
EVERY_POLICY = "dubins,pso,dubins-cpso,guidance,pso-fast,dubins-cpso-fast,ppo,sac"


def every_task_runs() -> list[list[str]]:
    """The evaluations of ``--every-task``: the main job, the learned, each board task."""
    tasks = json.loads((HERE.parent / "docs" / "leaderboard.json").read_text())["tasks"]
    return [MAIN_JOB, LEARNED, *(["--policies", EVERY_POLICY, "--task", task, "--trials", "4",
                                  "--workers", "2"] for task in tasks)]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2:
        print(__doc__)
        return 2
    old, new = args[0], args[1]
    runs = every_task_runs() if args[2:] == ["--every-task"] else [args[2:] or DEFAULT]
    with commit_trees({"old": old, "new": new}) as (trees, tmp):
        for k, extra in enumerate(runs):
            print("evaluate", " ".join(extra), flush=True)
            for name, tree in trees.items():
                run_script(RUN, [str(tree), str(tmp / f"out_{name}_{k}"), "--no-plots",
                                 *extra], cwd=tmp, pythonpath=tree)
            compare(tmp / f"out_old_{k}", tmp / f"out_new_{k}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
