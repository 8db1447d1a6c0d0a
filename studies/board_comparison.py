"""Shared by the scripts that fly a variant of the board's set-up (another plant, another
kernel) on the board tasks' evaluation seeds and set its cells beside the board's: one
table row per (task, policy, variant), scored as the board scores
(``leaderboard.board_entry``)."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from baselines.harness.leaderboard import board_entry
from baselines.harness.monte_carlo import EvalConfig, evaluate, read_rows
from baselines.results_io import atomic_write_text

ROOT = Path(__file__).resolve().parent.parent


def _median(cell: dict[str, Any], key: str) -> str:
    stats = cell[key]
    return "–" if stats is None else f"{stats['median']:.3g}"


def _row(task: str, policy: str, variant: str, cell: dict[str, Any]) -> str:
    n = cell["trials"]
    return (f"| {task} | {policy} | {variant} | {cell['successes']}/{n} | "
            f"{cell['all_arrived']}/{n} | {cell['goal']}/{n} | {cell['collisions']} | "
            f"{_median(cell, 'arrival_time_spread_s')} | "
            f"{_median(cell, 'max_terminal_heading_error_deg')} |")


def write_board_comparison(out: Path, header: Sequence[str], column: str,
                           tasks: Sequence[str], pairs: Sequence[tuple[str, str]],
                           board_label: str, variant_label: str, plant: str) -> None:
    """Evaluate each pair's variant policy (``(board policy, variant policy)``) on each
    task's evaluation seeds, flown by ``plant``, into ``out/<task>/`` (an
    evaluation resumes: committed rows are kept), and write ``out/comparison.md``
    (atomically): ``header`` lines, then the table, whose third column is ``column``
    (``board_label`` for the board's cell, ``variant_label`` for ours). Fails if the seeds
    are not the board's."""
    board = json.loads((ROOT / "docs" / "leaderboard.json").read_text())
    lines = [*header, "",
             f"| task | policy | {column} | success | all arrived | goal | collisions | "
             "spread (s) | heading (deg) |",
             "|---|---|---|---|---|---|---|---|---|"]
    variants = tuple(variant for _, variant in pairs)
    for task in tasks:
        run = EvalConfig(policies=variants, task=task, plant=plant, out=str(out / task))
        evaluate(run, progress=True, plots=False)
        rows = read_rows(Path(run.out) / "episodes.csv")
        collision = run.env_config().collision_distance_m
        for policy, variant in pairs:
            ours = board_entry([r for r in rows if r["policy"] == variant], collision)
            theirs = board["tasks"][task]["policies"][policy]
            if ours["seeds"] != theirs["seeds"] or ours["trials"] != theirs["trials"]:
                raise SystemExit(f"{task}/{variant}: not the board's seeds "
                                 f"({ours['seeds']} against {theirs['seeds']})")
            lines += [_row(task, policy, board_label, theirs),
                      _row(task, variant, variant_label, ours)]
    atomic_write_text(out / "comparison.md", "\n".join(lines) + "\n")
    print(f"wrote {out / 'comparison.md'}")
