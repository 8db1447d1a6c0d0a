"""What the starts of the crowded tasks' evaluation trials allow, what their plans keep, and
where the leaderboard's collisions lie.

For every evaluation trial of ``crowded-n8-v2`` and ``crowded-n16-v2`` (the scenario the
environment's reset draws for its seed): whether the starts rule 500 m out, proven
(``separation.start_separation_bound_m``, for any flight at V0 within n_max and for any plan
no tighter than R_min), whether one constant turn per UAV allows it
(``separation.starts_jointly_allow``), and the plan's closest planned approach. Where the
leaderboard's runs are on disk (``leaderboard_runs/``, from ``uav-coop leaderboard``), each
policy's collisions beside the planned closest approach of their trials. Run from the
repository root (about 3 minutes):

    python docs/make_crowded_trials.py

Writes ``docs/results/crowded_trials.md`` and ``.json`` (atomically).
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from uav_coop_env.atmosphere import GRAVITY_MPS2  # noqa: E402
from uav_coop_env.atomic_io import atomic_write_text  # noqa: E402
from uav_coop_env.env_config import EnvConfig  # noqa: E402
from uav_coop_env.plan_pool import draw_scenario, plan_for  # noqa: E402
from uav_coop_env.planning.separation import (  # noqa: E402
    planned_separation,
    start_separation_bound_m,
    starts_jointly_allow,
)
from uav_coop_env.tasks import get_task  # noqa: E402

TASKS = ("crowded-n8-v2", "crowded-n16-v2")
#: Table 2's safety distance and the environment's collision distance, m.
SAFETY_M, COLLISION_M = 500.0, 50.0
#: A plan this close counts as bringing a pair near collision, m.
NEAR_M = 75.0


def trial_row(config: EnvConfig, seed: int) -> dict[str, Any]:
    """One evaluation trial: the starts' verdicts and the plan's closest approach."""
    episode_rng = np.random.default_rng(seed).spawn(1)[0]  # as ParallelEnv.reset draws it
    scenario = draw_scenario(config, episode_rng.spawn(3)[0])
    starts = np.asarray(scenario.starts)
    speed, r_min = config.vehicle.nominal_speed_mps, config.planner.min_turn_radius_m
    tightest = speed ** 2 / (GRAVITY_MPS2 * config.vehicle.max_overload)
    upper = np.triu_indices(starts.shape[0], 1)
    bound_plan = float(start_separation_bound_m(starts, speed, r_min)[upper].min())
    ruled_out = bound_plan < SAFETY_M
    return {
        "seed": seed,
        "ruled_out_for_any_flight": bool(
            start_separation_bound_m(starts, speed, tightest)[upper].min() < SAFETY_M),
        "ruled_out_for_any_plan": bool(ruled_out),
        "bound_for_any_plan_m": bound_plan,
        # Ruled out for any plan means ruled out for one turn each: no search needed.
        "one_turn_each_allows": bool(not ruled_out
                                     and starts_jointly_allow(starts, speed, r_min, SAFETY_M)),
        "planned_closest_m": planned_separation(plan_for(config, scenario)).distance_m,
    }


def collisions_by_policy(task: str, planned: dict[int, float]) -> dict[str, list[float]] | None:
    """Per policy, the planned closest approach of each trial it collided in (None where the
    leaderboard's runs of ``task`` are not on disk)."""
    path = ROOT / "leaderboard_runs" / f"{task}_six_dof" / "episodes.csv"
    if not path.exists():
        return None
    found: dict[str, list[float]] = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            if float(row["min_separation_m"]) < COLLISION_M:
                found.setdefault(row["policy"], []).append(planned[int(row["seed"])])
    return {policy: sorted(v) for policy, v in found.items()}


def summary(rows: list[dict[str, Any]]) -> dict[str, int]:
    """Counts over a task's trials."""
    closest = np.array([r["planned_closest_m"] for r in rows])
    bound = np.array([r["bound_for_any_plan_m"] for r in rows])
    flight = sum(r["ruled_out_for_any_flight"] for r in rows)
    plan = sum(r["ruled_out_for_any_plan"] for r in rows)
    joint = sum(r["one_turn_each_allows"] for r in rows)
    return {"trials": len(rows), "ruled_out_for_any_flight": flight,
            "ruled_out_for_any_plan": plan, "one_turn_each_allows": joint,
            "undecided": len(rows) - plan - joint,
            "plans_at_least_500_m": int((closest >= SAFETY_M).sum()),
            "plans_within_75_m": int((closest < NEAR_M).sum()),
            "plans_within_50_m": int((closest < COLLISION_M).sum()),
            "bound_rules_out_100_m": int((bound < 100.0).sum()),
            "bound_rules_out_50_m": int((bound < COLLISION_M).sum())}


def main() -> int:
    from tqdm import tqdm

    results: dict[str, Any] = {}
    for task in TASKS:
        config = EnvConfig.from_kwargs(task=task)
        rows = [trial_row(config, seed) for seed in tqdm(get_task(task).eval_seeds, desc=task)]
        planned = {r["seed"]: r["planned_closest_m"] for r in rows}
        results[task] = {"summary": summary(rows), "trials": rows,
                         "collisions": collisions_by_policy(task, planned)}
    lines = ["# The crowded tasks' evaluation trials", "",
             "Per task, over its 100 evaluation trials: how many starts rule 500 m out, proven "
             "(`separation.start_separation_bound_m`: no flight at V0 within n_max, no plan "
             "no tighter than R_min), how many one constant turn per UAV allows "
             "(`separation.starts_jointly_allow`), and the closest planned approach of the "
             "task's plans. Regenerate: `python docs/make_crowded_trials.py`.", "",
             "| task | proven out, any flight | proven out, any plan | one turn each allows "
             "| undecided | plans ≥ 500 m | plans within 75 m | plans within 50 m "
             "| bound rules out 100 m | bound rules out 50 m |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for task, r in results.items():
        s = r["summary"]
        lines.append(f"| `{task}` | " + " | ".join(str(s[k]) for k in (
            "ruled_out_for_any_flight", "ruled_out_for_any_plan", "one_turn_each_allows",
            "undecided", "plans_at_least_500_m", "plans_within_75_m", "plans_within_50_m",
            "bound_rules_out_100_m", "bound_rules_out_50_m")) + " |")
    lines += ["", "## The leaderboard's collisions", "",
              "Each policy's collisions (a pair within 50 m) on the 6-DOF leaderboard runs, "
              "by the closest planned approach of the trial's plan, m (from "
              "`leaderboard_runs/`; run `uav-coop leaderboard` first).", ""]
    for task, r in results.items():
        if r["collisions"] is None:
            lines.append(f"- `{task}`: no runs on disk.")
            continue
        for policy, planned in r["collisions"].items():
            near = sum(p < NEAR_M for p in planned)
            lines.append(f"- `{task}`, {policy}: {len(planned)} collision(s), {near} on trials "
                         f"planned within {NEAR_M:g} m; planned closest "
                         + ", ".join(f"{p:.0f}" for p in planned))
    out = ROOT / "docs" / "results" / "crowded_trials"
    atomic_write_text(out.with_suffix(".json"), json.dumps(results, indent=2) + "\n")
    atomic_write_text(out.with_suffix(".md"), "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
