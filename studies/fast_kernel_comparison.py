"""The swarm planners decided by their fast kernel (``SwarmPlannerConfig(kernel="fast")``:
other draws and last bits, so other decisions) on every board task, beside the board's own
cells, which the exact kernel decided: is the fast kernel a stand-in for the planners?

Run from the repository root:

    python studies/fast_kernel_comparison.py

For each board task it evaluates "dubins-cpso-fast" and "pso-fast" on the task's evaluation
seeds with the board's plant into ``docs/results/fast_kernel/<task>/`` (an evaluation
resumes: committed rows are kept), scores them as the board does
(``leaderboard.board_entry``) and writes ``docs/results/fast_kernel/comparison.md``
(atomically) against the "dubins-cpso" and "pso" cells of ``docs/leaderboard.json``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from board_comparison import write_board_comparison  # noqa: E402

PAIRS = [("dubins-cpso", "dubins-cpso-fast"), ("pso", "pso-fast")]
OUT = ROOT / "docs" / "results" / "fast_kernel"


def main() -> None:
    board = json.loads((ROOT / "docs" / "leaderboard.json").read_text())
    header = ["# The swarm planners' fast kernel beside the board's exact one",
              "",
              "Written by `python studies/fast_kernel_comparison.py`. The same evaluation "
              f"seeds of each board task and the board's plant (`{board['plant']}`), decided "
              "by the planners' exact kernel (the board, `docs/leaderboard.json`) and by "
              "their fast kernel (this run, `docs/results/fast_kernel/<task>/episodes.csv`), "
              "which draws other random numbers and so flies other trajectories. Spread and "
              "heading: medians over the trials in which every UAV arrived."]
    write_board_comparison(OUT, header, "kernel", tuple(board["tasks"]), PAIRS, "exact",
                           "fast", board["plant"])


if __name__ == "__main__":
    main()
