"""The scripted policies flown by ``six_dof_ab2`` (the 6-DOF integrated by the two-step
Adams-Bashforth method) on board tasks, beside the board's own ``six_dof`` (RK4) cells: is
the cheaper integrator a stand-in for the tasks' plant?

Run from the repository root:

    python studies/plant_comparison.py

For each task it evaluates Dubins, Dubins-CPSO and Guidance on the task's evaluation seeds
with ``plant=six_dof_ab2`` into ``docs/results/six_dof_ab2/<task>/`` (an evaluation resumes:
committed rows are kept), scores them as the board does (``leaderboard.board_entry``) and
writes ``docs/results/six_dof_ab2/comparison.md`` (atomically) against the cells of
``docs/leaderboard.json``, which flew the same seeds on ``six_dof``.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from board_comparison import write_board_comparison  # noqa: E402

PLANT = "six_dof_ab2"
TASKS = ("windy-v1", "random-v1", "crowded-n8-v4")
POLICIES = ("dubins", "dubins-cpso", "guidance")
OUT = ROOT / "docs" / "results" / PLANT


def main() -> None:
    header = [f"# `{PLANT}` beside the board's `six_dof`",
              "",
              "Written by `python studies/plant_comparison.py`. The same evaluation seeds of "
              "each task, flown by the tasks' plant (`six_dof`, RK4: the board, "
              "`docs/leaderboard.json`) and by `six_dof_ab2` (this run, "
              f"`docs/results/{PLANT}/<task>/episodes.csv`). Spread and heading: medians over "
              "the trials in which every UAV arrived."]
    write_board_comparison(OUT, header, "plant", TASKS, [(p, p) for p in POLICIES],
                           "six_dof", PLANT, PLANT)


if __name__ == "__main__":
    main()
