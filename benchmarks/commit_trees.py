"""Two commits side by side, for the scripts that compare them (``ab_vecenv.py``,
``bench_vecenv_by_step.py``, ``benchmarks/compare_observations.py``,
``benchmarks/compare_evaluations.py``): each checked out into a temporary git worktree, and a
script run in a fresh interpreter against one of them.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

#: The repository these scripts compare commits of.
ROOT = Path(__file__).resolve().parent.parent


@contextmanager
def commit_trees(commits: dict[str, str]) -> Iterator[tuple[dict[str, Path], Path]]:
    """Check out each ``{name: commit}`` into a worktree of its own, print ``name: hash
    subject`` for each, and yield ``({name: tree}, scratch folder)``; the worktrees and the
    folder are removed at the end, whatever happens in between."""
    with tempfile.TemporaryDirectory() as tmp:
        trees: dict[str, Path] = {}
        try:
            for name, commit in commits.items():
                tree = Path(tmp) / name
                subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-f", "--detach",
                                str(tree), commit], check=True, capture_output=True)
                trees[name] = tree
                log = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%h %s",
                                      commit], check=True, capture_output=True, text=True)
                print(f"{name}: {log.stdout.strip()[:80]}", flush=True)
            yield trees, Path(tmp)
        finally:
            for tree in trees.values():
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                                str(tree)], capture_output=True)


def run_script(code: str, args: list[str], cwd: Path, pythonpath: Path | str = "") -> str:
    """Run ``python -c code *args`` in ``cwd`` with only ``pythonpath`` on the path (no
    checkout's package but the one the script puts first), in this process's environment
    otherwise (variables such as ``OPENBLAS_CORETYPE`` choose the BLAS kernels, whose
    rounding the learned policies' evaluations depend on); its stdout, or SystemExit with
    the end of its stderr."""
    env = {**os.environ, "PYTHONPATH": str(pythonpath)}
    done = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          cwd=cwd, env=env)
    if done.returncode:
        raise SystemExit(done.stderr[-2000:])
    return done.stdout
