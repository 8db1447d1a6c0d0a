"""Monte Carlo evaluation of the comparators on the same seeded trials (Sec. 4, Table A2).

Trial k of a run with seed S resets the environment with seed S + k for every policy, so
each policy meets the same starts, wind and actuator bias. A run is either of a named
scenario or of a task (``uav_coop_env.tasks``: by default its evaluation seeds and trial
count), with any ``EnvConfig`` keywords as overrides; every row records the task (full,
versioned name) and the overrides. Results go to ``out/``:

- ``episodes.csv``: one row per trial x policy (every metric, the trial's wind and bias,
  compute time per decision). It is rewritten atomically after every finished trial, and a
  re-run with the same ``out`` resumes, skipping what is there (after checking the scenario,
  plant and seed match).
- ``summary.json`` / ``summary.md``: per policy, mean / median / max of each metric, success
  rate, compute time per decision step.
- ``trajectories_paper.png`` (every policy on the paper scenario, as Fig. 6-8) and
  ``distributions.png`` (arrival spread and heading error over the trials, as Fig. 10-11).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from baselines.harness.backends import BACKENDS, run_trials
from baselines.harness.episode import LIMIT_COLUMNS, METRICS, run_episode
from baselines.registry import POLICIES, make_policy
from baselines.results_io import FolderInUseError, atomic_write_text, exclusive_folder
from uav_coop_env.sim.config import EnvConfig
from uav_coop_env.sim.scenarios import SCENARIOS
from uav_coop_env.tasks import get_task, make_config

__all__ = ["COLUMNS", "ENVELOPE", "LIMIT_COLUMNS", "METRICS", "POLICIES", "EvalConfig",
           "CorruptResultsError", "FolderInUseError", "ResumeMismatchError",
           "evaluate", "make_policy", "run_episode", "summarise", "summary_markdown"]

#: Table A2's envelope (Appendix C, and the text of Sec. 4.2.2): each test per trial; a
#: trial in which a UAV never arrived fails every one (its spread and heading are undefined).
ENVELOPE = (("all arrived", lambda r: r["all_arrived"] > 0),
            ("spread < 5 s", lambda r: r["arrival_time_spread_s"] < 5.0),
            ("heading < 1.5°", lambda r: r["max_terminal_heading_error_deg"] < 1.5),
            ("Δn ≤ 0.5", lambda r: r["max_command_overload_change"] <= 0.5 + 1e-9),
            ("no collision", lambda r: r["min_separation_m"] >= 50.0))
COLUMNS = ("policy", "trial", "seed", "task", "overrides", "scenario", "plant", "wind_speed_mps",
           "wind_direction_deg", "bias_min", "bias_max") + METRICS + LIMIT_COLUMNS + (
           "decision_ms", "steps")


@dataclass(frozen=True)
class EvalConfig:
    """One evaluation run.

    Attributes:
        policies: names from ``baselines.registry`` (scripted) or learned (``ppo``,
            ``ppo:PATH``, ...).
        task: a task name (``tasks.TASKS``; bare names mean the newest version), or None.
        scenario: without a task, the named scenario (default "random"); with one, an
            override of the task's scenario (None: the task's).
        env: further ``EnvConfig`` keywords, as (name, value) pairs: overrides of the task's
            or the defaults' fields.
        trials: trials (default: the task's ``eval_trials``, else 50).
        seed: trial k uses env seed ``seed + k`` (default: the task's ``eval_seed``, else 0).
        plant: the plant (always recorded; the tasks' default is "six_dof").
        workers: worker processes (1: in this process), or the CPUs of a local Ray.
        out: output folder (a run resumes there).
        backend: where the trials run, "process" or "ray" (``baselines.harness.backends``); the
            rows are the same.
        address: with "ray": a running cluster's address; None: a local Ray.
    """

    policies: tuple[str, ...] = ("dubins", "pso", "dubins-cpso", "guidance")
    scenario: str | None = None
    trials: int | None = None
    seed: int | None = None
    plant: str = "six_dof"
    workers: int = 2
    out: str = "results"
    task: str | None = None
    env: tuple[tuple[str, Any], ...] = ()
    backend: str = "process"
    address: str | None = None

    def __post_init__(self) -> None:
        for name in self.policies:
            make_policy(name, load=False)  # raises ValueError naming what is available
        if not self.policies:
            raise ValueError("policies must name at least one policy")
        spec = None if self.task is None else get_task(self.task)  # ValueError names them
        if spec is not None:
            object.__setattr__(self, "task", spec.full_name)
        elif self.scenario is None:
            object.__setattr__(self, "scenario", "random")
        if self.scenario is not None and self.scenario not in SCENARIOS:
            raise ValueError(f"scenario must be one of {tuple(SCENARIOS)}; "
                             f"got {self.scenario!r}")
        if self.trials is None:
            object.__setattr__(self, "trials", 50 if spec is None else spec.eval_trials)
        if self.seed is None:
            object.__setattr__(self, "seed", 0 if spec is None else spec.eval_seed)
        object.__setattr__(self, "env", tuple(sorted((str(k), v) for k, v in self.env)))
        for key in ("task", "plant", "scenario"):
            if key in dict(self.env):
                raise ValueError(f"env may not set {key!r}: use the EvalConfig field")
        self.env_config()  # unknown or out-of-range keywords fail here, naming the field
        assert self.trials is not None and self.seed is not None
        if not 1 <= self.trials <= 100000:
            raise ValueError(f"trials must be in [1, 100000]; got {self.trials}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0; got {self.seed}")
        if not 1 <= self.workers <= 64:
            raise ValueError(f"workers must be in [1, 64]; got {self.workers}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}; got {self.backend!r}")
        if self.address is not None and self.backend != "ray":
            raise ValueError("address needs backend='ray'")

    def env_kwargs(self) -> dict[str, Any]:
        """The keywords every episode's env is built from (before the policy's own)."""
        kwargs: dict[str, Any] = {"plant": self.plant, **dict(self.env)}
        if self.task is not None:
            kwargs["task"] = self.task
        if self.scenario is not None:
            kwargs["scenario"] = self.scenario
        return kwargs

    def env_config(self) -> EnvConfig:
        """The environment configuration of the run (without the policies' own keywords)."""
        return make_config(**self.env_kwargs())

    @property
    def overrides(self) -> str:
        """The overrides as recorded in every row: JSON of the keywords given beside the
        task (or beside the scenario, without one)."""
        given = dict(self.env)
        if self.task is not None and self.scenario is not None:
            given["scenario"] = self.scenario
        return json.dumps(given, sort_keys=True, default=list)


def _scenario_name(config: EnvConfig) -> str:
    """A row's ``scenario``: the registered name, or "custom" for a ``Scenario`` given."""
    return config.scenario if isinstance(config.scenario, str) else "custom"


def _trial(job: tuple[str, int, int, dict[str, Any], str]) -> dict:
    policy, trial, seed, env_kwargs, overrides = job
    row, env = run_episode(policy, None, None, seed, env_kwargs)
    config = env.unwrapped.config
    return {"policy": policy, "trial": trial, "seed": seed, "task": config.task or "",
            "overrides": overrides,
            "scenario": _scenario_name(config),
            "plant": config.plant, **row}


class CorruptResultsError(ValueError):
    """An ``episodes.csv`` that this harness did not write, or that was cut or edited: it is
    never overwritten; the message names the file and the line."""


#: Columns that files written before tasks existed lack (read as "" and "{}").
_LATER_COLUMNS = {"task": "", "overrides": "{}"}


def read_rows(path: Path) -> list[dict]:
    """The rows of an ``episodes.csv`` (none if it does not exist).

    Raises:
        CorruptResultsError: the file is not one this harness wrote (its header lacks a
            column) or a row is cut short or has a trial/seed that is not an integer.
    """
    if not path.exists():
        return []
    try:
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            header = reader.fieldnames or []
            missing = [c for c in COLUMNS if c not in header and c not in _LATER_COLUMNS]
            if missing:
                raise CorruptResultsError(
                    f"{path} is not an episodes file of uav-coop evaluate (its header lacks "
                    f"{', '.join(missing[:4])}{', ...' if len(missing) > 4 else ''}); it is "
                    f"left as it is: move it away or use another output folder")
            rows = list(reader)
    except UnicodeDecodeError as exc:
        raise CorruptResultsError(f"{path} is not a text CSV file ({exc.reason}); it is left "
                                  f"as it is: move it away or use another output folder"
                                  ) from None
    for line, r in enumerate(rows, start=2):
        if None in r.values() or None in r:
            raise CorruptResultsError(f"{path}, line {line}: the row is cut short or has "
                                      f"extra cells; the file is left as it is")
        try:
            r["trial"], r["seed"] = int(r["trial"]), int(r["seed"])
        except ValueError:
            raise CorruptResultsError(f"{path}, line {line}: trial {r['trial']!r} / seed "
                                      f"{r['seed']!r} are not integers; the file is left as "
                                      f"it is") from None
        for column, default in _LATER_COLUMNS.items():
            r.setdefault(column, default)
    return rows


def _write_rows(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for r in sorted(rows, key=lambda r: (r["policy"], r["trial"])):
        writer.writerow({k: r[k] for k in COLUMNS})
    atomic_write_text(path, buf.getvalue())


def as_float(value: Any) -> float:
    """A CSV cell (or an in-memory value) as a float; booleans as 0/1, empty as NaN."""
    if isinstance(value, str):
        if value in ("True", "False"):
            return 1.0 if value == "True" else 0.0
        return float(value) if value else math.nan
    return float(value)


def summarise(rows: list[dict], policies: Sequence[str]) -> dict[str, dict]:
    """Per policy: mean / median / max of each metric, counts of all-arrived and successful
    trials, Table A2's envelope counts, how often limits bound, decision time.

    Spread and heading statistics are over the trials in which every UAV arrived (they are
    undefined otherwise); ``all_arrived`` says how many of ``trials`` that is. Every envelope
    count is out of all trials: a trial with a UAV missing fails each test."""
    out = {}
    for name in policies:
        mine = [{k: (as_float(v) if k in METRICS + LIMIT_COLUMNS + ("decision_ms",) else v)
                 for k, v in r.items()} for r in rows if r["policy"] == name]
        if not mine:
            continue
        stats: dict[str, Any] = {"trials": len(mine)}
        for key in METRICS[:6] + LIMIT_COLUMNS[1:] + ("decision_ms",):
            v = np.array([r[key] for r in mine])
            v = v[np.isfinite(v)]
            stats[key] = ({"mean": float(v.mean()), "median": float(np.median(v)),
                           "max": float(v.max()), "n": int(v.size)} if v.size else None)
        limits = {r["rate_limit"] for r in mine if math.isfinite(r["rate_limit"])}
        stats["rate_limit"] = limits.pop() if len(limits) == 1 else None
        stats["all_arrived"] = int(sum(r["all_arrived"] > 0 for r in mine))
        stats["successes"] = int(sum(r["success"] > 0 for r in mine))
        stats["all_arrived_rate"] = stats["all_arrived"] / len(mine)
        stats["success_rate"] = stats["successes"] / len(mine)
        stats["envelope"] = {label: int(sum(bool(test(r)) for r in mine))
                             for label, test in ENVELOPE}
        stats["envelope"]["all five"] = int(sum(all(test(r) for _, test in ENVELOPE)
                                                for r in mine))
        out[name] = stats
    return out


def _number(value: float) -> str:
    """3 significant digits, or whole numbers with thousands separators from 1000 up."""
    return f"{value:,.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def summary_markdown(summary: dict[str, dict], config: EvalConfig) -> str:
    """The summary as Markdown: the metrics table (mean / median / max), then Table A2's
    envelope as counts out of every trial."""
    what = (f"Task `{config.task}`" if config.task else f"Scenario `{config.scenario}`")
    extra = "" if config.overrides == "{}" else f", overrides {config.overrides}"
    head = (f"{what}, plant `{config.plant}`{extra}, {config.trials} trial(s), "
            f"seed {config.seed}.\n\n")
    cols = [("arrival_time_spread_s", "arrival spread (s)"),
            ("max_terminal_heading_error_deg", "max heading error (deg)"),
            ("max_command_overload_change", "max Δn"), ("mean_path_length_m", "mean path (m)"),
            ("min_separation_m", "min separation (m)"), ("decision_ms", "ms / decision")]
    lines = ["| policy | all arrived | success | " + " | ".join(c[1] for c in cols)
             + " | Δn limit: binding | n_max: binding |",
             "|---|---|---|" + "---|" * len(cols) + "---|---|"]
    for name, s in summary.items():
        cells = []
        for key, _ in cols:
            st = s[key]
            cells.append("-" if st is None else
                         " / ".join(_number(st[k]) for k in ("mean", "median", "max")))
        binding = s["rate_limit_binding_fraction"]
        limit = ("none" if s["rate_limit"] is None or binding is None else
                 f"{s['rate_limit']:g}: {100 * binding['mean']:.1f} % of steps")
        saturated = s["saturated_fraction"]
        sat = "-" if saturated is None else f"{100 * saturated['mean']:.1f} % of steps"
        lines.append(f"| {name} | {s['all_arrived']}/{s['trials']} | "
                     f"{s['successes']}/{s['trials']} | " + " | ".join(cells)
                     + f" | {limit} | {sat} |")
    env_labels = [label for label, _ in ENVELOPE] + ["all five"]
    envelope = ["| policy | " + " | ".join(env_labels) + " |",
                "|---|" + "---|" * len(env_labels)]
    for name, s in summary.items():
        envelope.append(f"| {name} | " + " | ".join(f"{s['envelope'][k]}/{s['trials']}"
                                                   for k in env_labels) + " |")
    return (head + "\n".join(lines)
            + "\n\nCells: mean / median / max; spread and heading over the trials in which "
              "every UAV arrived (undefined otherwise). A max Δn equal to a policy's own "
              "rate limit is that limit, not a result: the last columns say how often the "
              "limit decided the command.\n\nTable A2's envelope, trials passing each test "
              "(a trial with a UAV missing fails every test):\n\n"
            + "\n".join(envelope) + "\n")


class ResumeMismatchError(ValueError):
    """The output folder holds the episodes of a different run."""


def _check_resume(rows: list[dict], config: EvalConfig) -> None:
    expected = (("task", config.task or ""), ("overrides", config.overrides),
                ("scenario", _scenario_name(config.env_config())), ("plant", config.plant))
    for r in rows:
        mismatch = [k for k, v in expected if r[k] != v]
        if mismatch or r["seed"] != config.seed + r["trial"]:
            raise ResumeMismatchError(f"{config.out}/episodes.csv was written by a different run "
                             f"({', '.join(mismatch) or 'seed'} differ); use another --out")


def evaluate(config: EvalConfig, progress: bool = True, plots: bool = True) -> dict[str, dict]:
    """Run (or resume) an evaluation; returns the summary.

    Raises:
        FolderInUseError: another live run is writing to ``config.out``.
        ResumeMismatchError: ``config.out`` holds the rows of a different run.
        CorruptResultsError: its ``episodes.csv`` is not one this harness wrote, or is cut.
    """
    # One writer per folder (baselines.results_io): a second run on it refuses.
    with exclusive_folder(config.out, "uav-coop evaluate"):
        return _evaluate_locked(config, progress, plots)


def _evaluate_locked(config: EvalConfig, progress: bool, plots: bool) -> dict[str, dict]:
    from tqdm import tqdm

    out = Path(config.out)
    csv_path = out / "episodes.csv"
    rows = read_rows(csv_path)
    _check_resume(rows, config)
    done = {(r["policy"], r["trial"]) for r in rows}
    assert config.trials is not None and config.seed is not None  # resolved in __post_init__
    env_kwargs, overrides = config.env_kwargs(), config.overrides
    tasks = [(p, k, config.seed + k, env_kwargs, overrides)
             for k in range(config.trials) for p in config.policies if (p, k) not in done]
    bar = tqdm(total=len(tasks), desc="episodes", disable=not progress, unit="ep")

    def record(row: dict) -> None:
        rows.append(row)
        _write_rows(csv_path, rows)  # atomic: an interrupted run resumes from here
        bar.update()

    run_trials(_trial, tasks, record, config.backend, config.workers, config.address)
    bar.close()
    summary = summarise(rows, config.policies)
    atomic_write_text(out / "summary.json", json.dumps(
        {"config": config.__dict__ | {"policies": list(config.policies),
                                      "env": dict(config.env)},
         "policies": summary},
        indent=2, default=float) + "\n")
    atomic_write_text(out / "summary.md", summary_markdown(summary, config))
    if plots:
        from baselines.harness.plots import plot_distributions, plot_paper_trajectories

        # Every policy once on the paper scenario (seed 0), beside the trials' distributions.
        flown = [(name, *run_episode(name, "paper", config.plant, 0)) for name in config.policies]
        plot_paper_trajectories(flown, config.plant, out / "trajectories_paper.png")
        plot_distributions(rows, config.policies, out / "distributions.png")
    return summary

