"""What the starts of the tasks' evaluation trials allow, what their plans keep, and where
the leaderboard's collisions lie.

For every evaluation trial of ``crowded-n8`` and ``crowded-n16``, versions 2 to 4 (and
``crowded-n16-v5`` and ``-v6``), and of
the Table A2 tasks (``random``, ``windy``, ``faults``, ``faults-lost``, ``comms``) in v0,
the paper's planner, and v1, the deconflicting one (the scenario the environment's reset
draws for its seed): whether the starts rule 500 m out,
proven, and whether one constant turn per UAV allows it (``separation.start_verdict``), and
the plan's closest planned approach; for the v3 to v6 tasks also those of the same planner
with each single objective on the same trials (``PlannerConfig.deconflict_objective``: v2's
"sum", v3's "worst-first"; v4 takes the better of the two), so that the objectives compare
on the same starts. Where the leaderboard's runs are on disk
(``leaderboard_runs/``, from ``uav-coop leaderboard``), each policy's collisions beside the
planned closest approach of their trials. Run from the repository root (about 30 minutes on
one core, half of it the v4 tasks' three plans a trial at N = 16):

    python studies/crowded_trials.py
    python studies/crowded_trials.py --tasks crowded-n8-v4,crowded-n16-v4
    python studies/crowded_trials.py --collisions-only   # after a new leaderboard run

``--tasks`` plans only the tasks named and keeps the others' trials from the JSON already
written (plans take the time); ``--collisions-only`` plans none. Either way every task's
collisions and flown separation (each policy's closest pair per trial) are read again.

Writes ``docs/results/crowded_trials/crowded_trials.md`` and ``.json`` (atomically).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from baselines.results_io import atomic_write_text  # noqa: E402
from uav_coop_env.planning.separation import planned_separation, start_verdict  # noqa: E402
from uav_coop_env.sim.config import EnvConfig  # noqa: E402
from uav_coop_env.sim.plan_pool import draw_scenario, plan_for  # noqa: E402
from uav_coop_env.tasks import get_task, make_config  # noqa: E402

TASKS = ("crowded-n8-v2", "crowded-n16-v2", "crowded-n8-v3", "crowded-n16-v3", "crowded-n8-v4",
         "crowded-n16-v4", "crowded-n16-v5", "crowded-n16-v6",
         *(f"{name}-v{version}" for version in (0, 1)
           for name in ("random", "windy", "faults", "faults-lost", "comms")))
#: Table 2's safety distance and the environment's collision distance, m.
SAFETY_M, COLLISION_M = 500.0, 50.0
#: A plan this close counts as bringing a pair near collision, m.
NEAR_M = 75.0


#: The single objectives a task's planner is set beside on its own trials: the name of
#: its figures in the rows and the summary -> ``PlannerConfig.deconflict_objective``.
OTHER_OBJECTIVES = {"summed_objective": "sum", "worst_first_objective": "worst-first"}


def other_objectives(config: EnvConfig) -> dict[str, EnvConfig]:
    """``config`` with each single objective other than its planner's own (none for a
    planner of the summed objective, the v2 tasks')."""
    own = config.planner.deconflict_objective
    if own == "sum":
        return {}
    return {name: dataclasses.replace(config, planner=dataclasses.replace(
                config.planner, deconflict_objective=objective))
            for name, objective in OTHER_OBJECTIVES.items() if objective != own}


def trial_row(config: EnvConfig, seed: int) -> dict[str, Any]:
    """One evaluation trial: the starts' verdicts and the plan's closest approach (and, for a
    planner whose objective is not the sum, those of the other objectives' plans)."""
    episode_rng = np.random.default_rng(seed).spawn(1)[0]  # as ParallelEnv.reset draws it
    scenario = draw_scenario(config, episode_rng.spawn(3)[0])
    verdict = start_verdict(np.asarray(scenario.starts), config.vehicle,
                            config.planner.min_turn_radius_m, SAFETY_M)
    start = time.perf_counter()
    plan = plan_for(config, scenario)
    row: dict[str, Any] = {"seed": seed, **verdict._asdict(),
                           "plan_s": time.perf_counter() - start,
                           "planned_closest_m": planned_separation(plan).distance_m}
    for name, other in other_objectives(config).items():
        row[f"planned_closest_{name}_m"] = planned_separation(
            plan_for(other, scenario)).distance_m
    return row


def flown_by_policy(task: str) -> dict[str, list[tuple[int, float]]] | None:
    """Per policy, (seed, flown closest approach of its closest pair, m) for each trial of
    the leaderboard's 6-DOF runs of ``task`` (None where they are not on disk)."""
    path = ROOT / "leaderboard_runs" / f"{task}_six_dof" / "episodes.csv"
    if not path.exists():
        return None
    flown: dict[str, list[tuple[int, float]]] = {}
    with path.open(newline="") as f:
        for row in csv.DictReader(f):
            flown.setdefault(row["policy"], []).append(
                (int(row["seed"]), float(row["min_separation_m"])))
    return flown


def collisions_by_policy(task: str, planned: dict[int, float]) -> dict[str, list[float]] | None:
    """Per policy, the planned closest approach of each trial it collided in (None where the
    leaderboard's runs of ``task`` are not on disk)."""
    flown = flown_by_policy(task)
    if flown is None:
        return None
    found = {policy: sorted(planned[seed] for seed, d in v if d < COLLISION_M)
             for policy, v in flown.items()}
    return {policy: v for policy, v in found.items() if v}


def flown_separation(task: str) -> dict[str, dict[str, float]] | None:
    """Per policy, over the leaderboard's runs of ``task``: in how many trials the flown
    closest pair kept 500 m, and the closest and median flown closest approach, m (None
    where the runs are not on disk)."""
    flown = flown_by_policy(task)
    if flown is None:
        return None
    out = {}
    for policy, v in flown.items():
        d = np.array([m for _, m in v])
        out[policy] = {"trials": len(d), "kept_500_m": int((d >= SAFETY_M).sum()),
                       "closest_m": float(d.min()), "median_m": float(np.median(d))}
    return out


def plan_counts(closest: np.ndarray) -> dict[str, int]:
    """How many of the plans' closest approaches ``closest`` (m) keep 500 m, and how many
    come within 75 m and within 50 m."""
    return {"plans_at_least_500_m": int((closest >= SAFETY_M).sum()),
            "plans_within_75_m": int((closest < NEAR_M).sum()),
            "plans_within_50_m": int((closest < COLLISION_M).sum())}


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts over a task's trials."""
    closest = np.array([r["planned_closest_m"] for r in rows])
    bound = np.array([r["bound_for_any_plan_m"] for r in rows])
    flight = sum(r["ruled_out_for_any_flight"] for r in rows)
    plan = sum(r["ruled_out_for_any_plan"] for r in rows)
    joint = sum(r["one_turn_each_allows"] for r in rows)
    out: dict[str, Any] = {
        "trials": len(rows), "ruled_out_for_any_flight": flight,
        "ruled_out_for_any_plan": plan, "one_turn_each_allows": joint,
        "undecided": len(rows) - plan - joint, **plan_counts(closest),
        "bound_rules_out_100_m": int((bound < 100.0).sum()),
        "bound_rules_out_50_m": int((bound < COLLISION_M).sum()),
        "closest_planned_m": float(closest.min()),
        "median_planned_m": float(np.median(closest)),
        "median_plan_s": float(np.median([r["plan_s"] for r in rows]))}
    for name in OTHER_OBJECTIVES:
        if f"planned_closest_{name}_m" not in rows[0]:
            continue
        other = np.array([r[f"planned_closest_{name}_m"] for r in rows])
        out[name] = {**plan_counts(other), "closest_planned_m": float(other.min()),
                     "median_planned_m": float(np.median(other)),
                     "trials_closer_than_own": int((other < closest - 1e-6).sum()),
                     "trials_farther_than_own": int((other > closest + 1e-6).sum())}
    return out


def main(argv: list[str] | None = None) -> int:
    import argparse

    from tqdm import tqdm

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", default=",".join(TASKS),
                        help="comma-separated: plan these tasks' trials again and keep the "
                             "others' from the JSON already written (default: all)")
    parser.add_argument("--collisions-only", action="store_true",
                        help="plan no task again (keep every task's trials from the JSON); "
                             "read the leaderboard's collisions again")
    args = parser.parse_args(argv)
    replan = set() if args.collisions_only else {t for t in args.tasks.split(",") if t}
    if unknown := sorted(replan - set(TASKS)):
        raise SystemExit(f"--tasks: {', '.join(unknown)} not among {', '.join(TASKS)}")
    out = ROOT / "docs" / "results" / "crowded_trials" / "crowded_trials"
    kept = (json.loads(out.with_suffix(".json").read_text()) if replan != set(TASKS)
            else {})
    results: dict[str, Any] = {}
    for task in TASKS:
        if task not in replan:
            if task not in kept:
                raise SystemExit(f"{out}.json has no trials of {task}: plan it (--tasks "
                                 f"{task}, or no option)")
            rows = kept[task]["trials"]
        else:
            config = make_config(task=task)
            rows = [trial_row(config, seed)
                    for seed in tqdm(get_task(task).eval_seeds, desc=task)]
        planned = {r["seed"]: r["planned_closest_m"] for r in rows}
        results[task] = {"summary": summary(rows), "trials": rows,
                         "collisions": collisions_by_policy(task, planned),
                         "flown": flown_separation(task)}
    lines = ["# Planned separation on the tasks' evaluation trials", "",
             "Per task, over its 100 evaluation trials: how many starts rule 500 m out, proven "
             "(`separation.start_separation_bound_m`: no flight at V0 within n_max, no plan "
             "no tighter than R_min), how many one constant turn per UAV allows "
             "(`separation.starts_jointly_allow`), the closest planned approach of the "
             "task's plans and how long a plan takes (one core of the machine that ran it, "
             "the environment's reset; compare within this file only). Regenerate: "
             "`python studies/crowded_trials.py`.", "",
             "| task | proven out, any flight | proven out, any plan | one turn each allows "
             "| undecided | plans ≥ 500 m | plans within 75 m | plans within 50 m "
             "| bound rules out 100 m | bound rules out 50 m | closest plan (m) "
             "| median plan (m) | median time to plan (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for task, r in results.items():
        s = r["summary"]
        lines.append(f"| `{task}` | " + " | ".join(str(s[k]) for k in (
            "ruled_out_for_any_flight", "ruled_out_for_any_plan", "one_turn_each_allows",
            "undecided", "plans_at_least_500_m", "plans_within_75_m", "plans_within_50_m",
            "bound_rules_out_100_m", "bound_rules_out_50_m"))
            + f" | {s['closest_planned_m']:.0f} | {s['median_planned_m']:.0f} "
            f"| {s['median_plan_s']:.2f} |")
    lines += ["", "## The objectives on the same starts", "",
              "The v3 crowded tasks' planner puts the worst pair first "
              "(`deconflict_objective=\"worst-first\"`), the v4 crowded tasks' and the v1 "
              "Table A2 tasks' searches with v2's summed objective and, where that leaves a "
              "pair short, worst-first too (`\"sum-then-worst-first\"`); here the same "
              "planner with each single objective plans the same trials.", "",
              "| task | objective | plans ≥ 500 m | plans within 75 m | plans within 50 m "
              "| closest plan (m) | median plan (m) | trials it keeps less than the task's "
              "| trials it keeps more |",
              "|---|---|---|---|---|---|---|---|---|"]
    for task, r in results.items():
        s = r["summary"]
        others = [(OTHER_OBJECTIVES[name], s[name]) for name in OTHER_OBJECTIVES if name in s]
        if not others:
            continue
        own = make_config(task=task).planner.deconflict_objective
        for name, v, fewer, more in [(f"{own} (the task's)", s, "–", "–")] + [
                (objective, o, o["trials_closer_than_own"], o["trials_farther_than_own"])
                for objective, o in others]:
            lines.append(f"| `{task}` | {name} | {v['plans_at_least_500_m']} | "
                         f"{v['plans_within_75_m']} | {v['plans_within_50_m']} | "
                         f"{v['closest_planned_m']:.0f} | {v['median_planned_m']:.0f} | "
                         f"{fewer} | {more} |")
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
    lines += ["", "## Flown separation", "",
              "Per policy, the flown closest approach of each trial's closest pair on the "
              "6-DOF leaderboard runs (`min_separation_m` in `leaderboard_runs/`): the trials "
              "in which it kept 500 m, and the closest and median over the trials, m.", "",
              "| task | " + " | ".join(("policy", "kept 500 m", "closest (m)", "median (m)"))
              + " |", "|---|---|---|---|---|"]
    for task, r in results.items():
        for policy, v in (r["flown"] or {}).items():
            lines.append(f"| `{task}` | {policy} | {v['kept_500_m']} of {v['trials']} | "
                         f"{v['closest_m']:.0f} | {v['median_m']:.0f} |")
    atomic_write_text(out.with_suffix(".json"), json.dumps(results, indent=2) + "\n")
    atomic_write_text(out.with_suffix(".md"), "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
