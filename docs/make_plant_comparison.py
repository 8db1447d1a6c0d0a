"""The scripted policies flown by ``six_dof_ab2`` (the 6-DOF integrated by the two-step
Adams-Bashforth method) on board tasks, beside the board's own ``six_dof`` (RK4) cells: is
the cheaper integrator a stand-in for the tasks' plant?

Run from the repository root:

    python docs/make_plant_comparison.py

For each task it evaluates Dubins, Dubins-CPSO and Guidance on the task's evaluation seeds
with ``plant=six_dof_ab2`` into ``docs/results/six_dof_ab2/<task>/`` (an evaluation resumes:
committed rows are kept), scores them as the board does (``leaderboard.board_entry``) and
writes ``docs/results/six_dof_ab2/comparison.md`` (atomically) against the cells of
``docs/leaderboard.json``, which flew the same seeds on ``six_dof``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from baselines.evaluate import EvalConfig, evaluate, read_rows  # noqa: E402
from baselines.leaderboard import board_entry  # noqa: E402
from uav_coop_env.atomic_io import atomic_write_text  # noqa: E402

PLANT = "six_dof_ab2"
TASKS = ("windy-v1", "random-v1", "crowded-n8-v4")
POLICIES = ("dubins", "dubins-cpso", "guidance")
OUT = ROOT / "docs" / "results" / PLANT


def _median(cell: dict[str, Any], key: str) -> str:
    stats = cell[key]
    return "–" if stats is None else f"{stats['median']:.3g}"


def _row(task: str, policy: str, plant: str, cell: dict[str, Any]) -> str:
    n = cell["trials"]
    return (f"| {task} | {policy} | {plant} | {cell['successes']}/{n} | "
            f"{cell['all_arrived']}/{n} | {cell['goal']}/{n} | {cell['collisions']} | "
            f"{_median(cell, 'arrival_time_spread_s')} | "
            f"{_median(cell, 'max_terminal_heading_error_deg')} |")


def main() -> None:
    board = json.loads((ROOT / "docs" / "leaderboard.json").read_text())
    lines = [f"# `{PLANT}` beside the board's `six_dof`",
             "",
             "Written by `python docs/make_plant_comparison.py`. The same evaluation seeds of "
             "each task, flown by the tasks' plant (`six_dof`, RK4: the board, "
             "`docs/leaderboard.json`) and by `six_dof_ab2` (this run, "
             f"`docs/results/{PLANT}/<task>/episodes.csv`). Spread and heading: medians over "
             "the trials in which every UAV arrived.",
             "",
             "| task | policy | plant | success | all arrived | goal | collisions | "
             "spread (s) | heading (deg) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for task in TASKS:
        run = EvalConfig(policies=POLICIES, task=task, plant=PLANT, out=str(OUT / task))
        evaluate(run, progress=True, plots=False)
        rows = read_rows(Path(run.out) / "episodes.csv")
        collision = run.env_config().collision_distance_m
        for policy in POLICIES:
            ours = board_entry([r for r in rows if r["policy"] == policy], collision)
            theirs = board["tasks"][task]["policies"][policy]
            if ours["seeds"] != theirs["seeds"] or ours["trials"] != theirs["trials"]:
                raise SystemExit(f"{task}/{policy}: not the board's seeds "
                                 f"({ours['seeds']} against {theirs['seeds']})")
            lines += [_row(task, policy, "six_dof", theirs), _row(task, policy, PLANT, ours)]
    atomic_write_text(OUT / "comparison.md", "\n".join(lines) + "\n")
    print(f"wrote {OUT / 'comparison.md'}")


if __name__ == "__main__":
    main()
