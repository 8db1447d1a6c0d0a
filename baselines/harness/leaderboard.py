"""The leaderboard: every policy on every task, on the tasks' fixed evaluation trials.

``uav-coop leaderboard`` runs ``evaluate`` once per task (each run in its own folder under
``runs``, so an interrupted build resumes where it stopped) and writes ``OUT.md`` and
``OUT.json`` (default ``docs/leaderboard``). Per policy and task:

- success: trials in which every UAV arrived, spread < 5 s, heading < 5 deg and no
  collision (``metrics.success_of``), with the 95 % Wilson score interval;
- all arrived: trials in which every UAV arrived;
- spread and heading, median and worst, over the all-arrived trials (undefined otherwise);
- max Δn (the largest command change of a trial, from trim), median and worst over all
  trials; a worst value equal to a policy's rate limit is that limit, not a result;
- collisions: trials with a pair closer than the collision distance;
- goal: trials that succeed with spread <= 1 s, heading <= 1 deg and Δn <= 0.3, the suite's
  target (``GOAL``); a trial with a UAV missing meets none of it;
- decision time: median ms per decision step on the machine that built the board.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.harness.monte_carlo import EvalConfig, as_float, evaluate, read_rows
from baselines.learned import SHIPPED_MODELS
from baselines.results_io import atomic_write_text
from uav_coop_env.tasks import get_task, task_names

#: The policies a board shows by default: the scripted baselines and the shipped models.
DEFAULT_POLICIES = ("dubins", "pso", "dubins-cpso", "guidance", *SHIPPED_MODELS)
#: The suite's target for one trial: success, and these bounds.
GOAL = {"arrival_time_spread_s": 1.0, "max_terminal_heading_error_deg": 1.0,
        "max_command_overload_change": 0.3}
#: z of a two-sided 95 % interval.
_Z95 = 1.959963984540054


def wilson_interval(successes: int, trials: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``successes`` of ``trials``).

    Unlike the normal approximation it stays inside [0, 1] and is not degenerate at 0 or
    n successes (0/100 gives [0, 0.037], not [0, 0]).
    """
    if trials <= 0 or not 0 <= successes <= trials:
        raise ValueError(f"need 0 <= successes <= trials and trials > 0; "
                         f"got {successes} of {trials}")
    p = successes / trials
    denom = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class LeaderboardConfig:
    """One build of the board.

    Attributes:
        policies: policy names (as ``uav-coop evaluate --policies``).
        tasks: task names (bare: newest version); empty: every task's newest version.
        plant: the plant every trial flies.
        trials: trials per task (None: each task's ``eval_trials``, from its eval seed).
        workers: worker processes per evaluation.
        runs: folder of the per-task evaluation runs (kept: the build resumes from them).
        out: the board's path without suffix; ``.md`` and ``.json`` are written.
        update: run only ``tasks`` and keep every other task's entry from the board already
            at ``out`` (same plant and policies), so that a new task or version joins the
            board without re-running the rest; the board then holds every task's newest
            version, in ladder order. A full build (no ``update``) gives the same entries.
    """

    policies: tuple[str, ...] = DEFAULT_POLICIES
    tasks: tuple[str, ...] = ()
    plant: str = "six_dof"
    trials: int | None = None
    workers: int = 2
    runs: str = "leaderboard_runs"
    out: str = "docs/leaderboard"
    update: bool = False

    def __post_init__(self) -> None:
        if self.update and not self.tasks:
            raise ValueError("update needs the tasks to run (the others come from the board)")
        names = self.tasks or task_names()
        object.__setattr__(self, "tasks", tuple(get_task(t).full_name for t in names))

    def eval_config(self, task: str) -> EvalConfig:
        """The evaluation run of one task."""
        return EvalConfig(policies=self.policies, task=task, plant=self.plant,
                          trials=self.trials, workers=self.workers,
                          out=str(Path(self.runs) / f"{task}_{self.plant}"))


def _stats(values: list[float]) -> dict[str, float] | None:
    v = np.array([x for x in values if math.isfinite(x)])
    return None if v.size == 0 else {"median": float(np.median(v)), "worst": float(v.max())}


def board_entry(rows: Sequence[dict[str, Any]], collision_distance_m: float) -> dict[str, Any]:
    """The board's cell of one policy on one task from its ``episodes.csv`` rows."""
    rows = [{k: as_float(v) if k not in ("policy", "task", "overrides", "scenario", "plant")
             else v for k, v in r.items()} for r in rows]
    n = len(rows)
    wins = sum(r["success"] > 0 for r in rows)
    arrived = [r for r in rows if r["all_arrived"] > 0]
    goal = sum(r["success"] > 0 and all(r[k] <= bound + 1e-9 for k, bound in GOAL.items())
               for r in rows)
    lo, hi = wilson_interval(wins, n)
    return {
        "trials": n, "successes": wins, "success_rate": wins / n, "success_ci95": [lo, hi],
        "all_arrived": len(arrived),
        "arrival_time_spread_s": _stats([r["arrival_time_spread_s"] for r in arrived]),
        "max_terminal_heading_error_deg": _stats(
            [r["max_terminal_heading_error_deg"] for r in arrived]),
        "max_command_overload_change": _stats([r["max_command_overload_change"] for r in rows]),
        "collisions": sum(r["min_separation_m"] < collision_distance_m for r in rows),
        "goal": goal,
        "decision_ms": _stats([r["decision_ms"] for r in rows]),
        "seeds": [int(min(r["seed"] for r in rows)), int(max(r["seed"] for r in rows))],
    }


def build_leaderboard(config: LeaderboardConfig, progress: bool = True) -> dict[str, Any]:
    """Run (or resume) every task's evaluation, then write the board; returns it."""
    board: dict[str, Any] = {"plant": config.plant, "goal": GOAL, "tasks": {}}
    kept = _kept_entries(config) if config.update else {}
    for task in config.tasks:
        run = config.eval_config(task)
        evaluate(run, progress=progress, plots=False)
        rows = read_rows(Path(run.out) / "episodes.csv")
        collision = run.env_config().collision_distance_m
        spec = get_task(task)
        board["tasks"][task] = {
            "description": spec.description, "eval_seed": run.seed, "trials": run.trials,
            "policies": {p: board_entry([r for r in rows if r["policy"] == p], collision)
                         for p in config.policies},
        }
    if config.update:  # every newest task, in ladder order
        board["tasks"] = {t: board["tasks"].get(t) or kept[t] for t in task_names()}
    atomic_write_text(f"{config.out}.json", json.dumps(board, indent=2) + "\n")
    atomic_write_text(f"{config.out}.md", board_markdown(board))
    return board


def _kept_entries(config: LeaderboardConfig) -> dict[str, Any]:
    """The entries an ``update`` keeps: those of the board at ``config.out`` for the newest
    tasks it does not run. ValueError if that board is missing, of another plant or other
    policies, or lacks one of them."""
    path = Path(f"{config.out}.json")
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"update: cannot read the board {path}: {exc}") from exc
    if old.get("plant") != config.plant:
        raise ValueError(f"update: {path} is of plant {old.get('plant')!r}, this build of "
                         f"{config.plant!r}")
    kept = {}
    for task in task_names():
        if task in config.tasks:
            continue
        entry = old.get("tasks", {}).get(task)
        if entry is None:
            raise ValueError(f"update: {path} has no entry for {task}; run it too (--tasks)")
        if set(entry["policies"]) != set(config.policies):
            raise ValueError(f"update: {path}'s {task} has policies "
                             f"{sorted(entry['policies'])}, this build {sorted(config.policies)}")
        kept[task] = entry
    return kept


def _pair(stats: dict[str, float] | None, digits: int = 2) -> str:
    return "-" if stats is None else f"{stats['median']:.{digits}f} / {stats['worst']:.{digits}f}"


def headline_markdown(board: dict[str, Any]) -> str:
    """Success (%, with the 95 % interval) of every policy on every task: one table."""
    tasks = list(board["tasks"])
    policies = list(next(iter(board["tasks"].values()))["policies"]) if tasks else []
    lines = ["| policy | " + " | ".join(f"`{t}`" for t in tasks) + " |",
             "|---|" + "---|" * len(tasks)]
    for p in policies:
        cells = []
        for t in tasks:
            e = board["tasks"][t]["policies"][p]
            lo, hi = e["success_ci95"]
            cells.append(f"{100 * e['success_rate']:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}]")
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def board_markdown(board: dict[str, Any]) -> str:
    """The whole board: the headline, then one table per task."""
    parts = [f"# Leaderboard\n\nEvery policy on every task's fixed evaluation trials, plant "
             f"`{board['plant']}`. Success in % with its 95 % Wilson interval. Regenerate with "
             f"`uav-coop leaderboard` (see `docs/tasks.md` for the tasks).\n",
             headline_markdown(board),
             "Per task: spread and heading over the trials in which every UAV arrived "
             "(median / worst); max Δn over all trials (a worst value equal to a policy's "
             "rate limit is that limit; Δn counts the executed commands, so where an "
             "authority loss, `faults`, limits a command the moment it strikes, it can "
             "exceed a policy's own limit); goal: trials that succeed with spread <= 1 s, "
             "heading <= 1° and Δn <= 0.3.\n"]
    for task, t in board["tasks"].items():
        parts.append(f"## `{task}`: {t['description']}\n\n{t['trials']} trials, seeds "
                     f"{t['eval_seed']} to {t['eval_seed'] + t['trials'] - 1}.\n")
        lines = ["| policy | success | all arrived | spread (s) | heading (°) | max Δn | "
                 "collisions | goal | ms / decision |", "|---|" + "---|" * 8]
        for p, e in t["policies"].items():
            n = e["trials"]
            lines.append(
                f"| {p} | {e['successes']}/{n} | {e['all_arrived']}/{n} | "
                f"{_pair(e['arrival_time_spread_s'])} | "
                f"{_pair(e['max_terminal_heading_error_deg'])} | "
                f"{_pair(e['max_command_overload_change'])} | {e['collisions']} | "
                f"{e['goal']}/{n} | {_pair(e['decision_ms'], 2)} |")
        parts.append("\n".join(lines) + "\n")
    return "\n".join(parts)
