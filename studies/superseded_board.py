"""The last leaderboard entries of the superseded task versions, from the repository's
history: for each task version that is no longer on ``docs/leaderboard.md``, its entry in the
newest committed ``docs/leaderboard.json`` that has it, with that commit. These are the
figures ``docs/tasks.md`` quotes for superseded versions ("Where the suite stands"), as the
board measured them then (with the policies of that commit).

Run from the repository root, in a git checkout with its history:

    python studies/superseded_board.py

Writes ``docs/results/superseded_board/superseded_board.json`` (atomically). To fly those versions
again with
today's policies: ``uav-coop leaderboard --tasks random-v0,... --out OTHER``.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from baselines.results_io import atomic_write_text  # noqa: E402

BOARD = "docs/leaderboard.json"


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, check=True, capture_output=True,
                          text=True).stdout


def superseded_entries() -> dict[str, dict[str, Any]]:
    """Task full name -> ``{"commit": ..., **its board entry}``, for every task once on the
    board and not on it now (newest commit first, so each entry is its last)."""
    current = set(json.loads((ROOT / BOARD).read_text())["tasks"])
    found: dict[str, dict[str, Any]] = {}
    for commit in _git("log", "--format=%H", "--", BOARD).split():
        try:
            tasks = json.loads(_git("show", f"{commit}:{BOARD}")).get("tasks", {})
        except (subprocess.CalledProcessError, json.JSONDecodeError):
            continue  # the file absent or not JSON at that commit
        for task, entry in tasks.items():
            if task not in current and task not in found:
                found[task] = {"commit": commit, **entry}
    return dict(sorted(found.items()))


def main() -> int:
    entries = superseded_entries()
    out = ROOT / "docs" / "results" / "superseded_board" / "superseded_board.json"
    atomic_write_text(out, json.dumps(entries, indent=2) + "\n")
    for task, e in entries.items():
        collisions = sum(p["collisions"] for p in e["policies"].values())
        print(f"{task}: commit {e['commit'][:10]}, {collisions} collisions over its policies")
    return 0


if __name__ == "__main__":
    sys.exit(main())
