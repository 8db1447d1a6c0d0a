"""Planned separation over many starts: the deconflicting planner on 1,000 scenarios per
team size, seeds no task evaluates on.

For N = 4 (the ``random`` task's 90 deg sector), N = 8 (``crowded-n8-v4``) and N = 16
(``crowded-n16-v4``, both a 20 deg sector), on the scenario ``random_separable``: the starts
of each scenario allow 500 m (one constant turn per UAV keeps every pair that far apart;
the scenario redraws them until it does). Each is planned with the v4 planner (the joint
departure search; the summed objective, then worst-first where that leaves a pair short).
Beside them, two teams of the v1 planner (the same with ``deconflict_retry_swaps=192``: a
second try with four times the swaps where the first leaves a pair short): N = 16 on
1,000 further ``random_separable`` scenarios, and N = 4 on the starts of ``random`` itself
(``random-v1``), where some starts rule 500 m out. And ``crowded-n16-v5``'s planner, whose
retry also flies departure legs of its own (5-60 s; chosen on the five plans the v1
retry leaves short), on 1,000 more N = 16 scenarios; and ``crowded-n16-v6``'s, v5's retry
on finer legs (chosen on the three plans v5 leaves short), on 1,000 more. The plan's
closest planned approach is recorded (two UAVs flown along their reference paths at the
plan's common pace, ``separation.planned_separation``). Run from the repository root
(about an hour and a half on 2 cores, most of it the three N = 16 teams):

    python studies/separable_separation.py               # 1,000 scenarios per team
    python studies/separable_separation.py --plans 50

The run resumes: the per-scenario rows are written to the JSON as they come in (atomically,
every few dozen), and a new run plans only the seeds the JSON lacks (a team whose
configuration changed is planned again). Writes
``docs/results/separable_separation/separable_separation.md``
and ``.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from baselines.results_io import atomic_write_text  # noqa: E402
from uav_coop_env.planning.separation import planned_separation, start_verdict  # noqa: E402
from uav_coop_env.sim.config import EnvConfig  # noqa: E402
from uav_coop_env.sim.plan_pool import draw_scenario, plan_for  # noqa: E402
from uav_coop_env.tasks import config_digest, make_config  # noqa: E402

#: Table 2's safety distance, m.
SAFETY_M = 500.0
#: Scenario seeds: away from every task's evaluation seeds (2,000,000 - 3,000,000) and the
#: other studies' (5,000,000 and 6,000,000 up; 7,000,000 - 7,000,029).
FIRST_SEED = 8_000_000
#: The retry team's first seed: 1,000 on from the others', so that it is checked on
#: scenarios other than those whose short plans the retry was found on.
RETRY_FIRST_SEED = 8_001_000
#: crowded-n16-v5's team: 2,000 on, away from both teams its retry was found on (the
#: retry's legs of 5-60 s were chosen on the 5 plans the retry team leaves short).
V5_FIRST_SEED = 8_002_000
#: crowded-n16-v6's team: v5's retry on legs every 2.5-7.5 s from 5 to 60 s, chosen on the
#: three plans v5 leaves short (the two of its team here and one of its evaluation trials),
#: so checked on seeds 1,000 on from v5's.
V6_FIRST_SEED = 8_003_000
#: The teams: label -> (task, keywords over it, first seed).
TEAMS: dict[str, tuple[str, dict[str, Any], int]] = {
    "N = 4, 90 deg sector": ("crowded-n8-v4",
                             {"n_uavs": 4, "random_bearing_range_deg": (-45.0, 45.0)},
                             FIRST_SEED),
    "N = 8, 20 deg sector (crowded-n8-v4)": ("crowded-n8-v4", {}, FIRST_SEED),
    "N = 16, 20 deg sector (crowded-n16-v4)": ("crowded-n16-v4", {}, FIRST_SEED),
    "N = 16, 20 deg sector, with the retry (v1 planner)": (
        "crowded-n16-v4", {"planner": {"deconflict_retry_swaps": 192}}, RETRY_FIRST_SEED),
    "N = 4, the starts of random (random-v1)": ("random-v1", {}, FIRST_SEED),
    "N = 16, 20 deg sector (crowded-n16-v5: the retry on its own legs)": (
        "crowded-n16-v5", {}, V5_FIRST_SEED),
    "N = 16, 20 deg sector (crowded-n16-v6: v5's retry on finer legs)": (
        "crowded-n16-v6", {}, V6_FIRST_SEED),
}
OUT = ROOT / "docs" / "results" / "separable_separation" / "separable_separation"
#: Completed rows between two writes of the JSON.
SAVE_EVERY = 25


def team_config(label: str) -> EnvConfig:
    """The ``EnvConfig`` the team ``label`` plans with (point mass: only the plan counts)."""
    task, overrides, _ = TEAMS[label]
    return make_config(task=task, plant="point_mass", **overrides)


def _one(job: tuple[str, int]) -> dict[str, Any]:
    """One scenario: whether its starts allow 500 m (they must: the scenario's rule), the
    plan's closest planned approach (m) and how long the plan took (s)."""
    label, seed = job
    config = team_config(label)
    scenario = draw_scenario(config, np.random.default_rng(seed).spawn(3)[0])
    verdict = start_verdict(np.asarray(scenario.starts), config.vehicle,
                            config.planner.min_turn_radius_m, SAFETY_M)
    start = time.perf_counter()
    plan = plan_for(config, scenario)
    return {"seed": seed, "one_turn_each_allows": verdict.one_turn_each_allows,
            "plan_s": time.perf_counter() - start,
            "planned_closest_m": planned_separation(plan).distance_m}


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts and quantiles over a team's rows."""
    closest = np.array([r["planned_closest_m"] for r in rows])
    short = sorted((r for r in rows if r["planned_closest_m"] < SAFETY_M),
                   key=lambda r: r["planned_closest_m"])
    return {"scenarios": len(rows),
            "starts_allow_500_m": sum(r["one_turn_each_allows"] for r in rows),
            "plans_at_least_500_m": int((closest >= SAFETY_M).sum()),
            "plans_at_least_500_m_where_starts_allow": sum(
                r["one_turn_each_allows"] and r["planned_closest_m"] >= SAFETY_M for r in rows),
            "closest_planned_m": float(closest.min()),
            "p5_planned_m": float(np.percentile(closest, 5)),
            "median_planned_m": float(np.median(closest)),
            "median_plan_s": float(np.median([r["plan_s"] for r in rows])),
            "max_plan_s": float(max(r["plan_s"] for r in rows)),
            "short_of_500_m": [(r["seed"], round(r["planned_closest_m"], 1)) for r in short]}


def _save(results: dict[str, Any]) -> None:
    atomic_write_text(OUT.with_suffix(".json"), json.dumps(results, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plans", type=int, default=1000, help="scenarios per team size")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    if args.plans < 1 or args.workers < 1:
        raise SystemExit("--plans and --workers must be >= 1")
    from tqdm import tqdm

    old = json.loads(OUT.with_suffix(".json").read_text()) if OUT.with_suffix(
        ".json").exists() else {}
    results: dict[str, Any] = {}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for label in TEAMS:
            digest = config_digest(team_config(label))
            first = TEAMS[label][2]
            kept = old.get(label, {})
            rows = {r["seed"]: r for r in kept.get("rows", [])
                    if kept.get("config_digest") == digest
                    and first <= r["seed"] < first + args.plans}
            results[label] = {"config_digest": digest, "rows": list(rows.values())}
            jobs = [(label, first + k) for k in range(args.plans) if first + k not in rows]
            for done, row in enumerate(tqdm(pool.map(_one, jobs, chunksize=2),
                                            total=len(jobs), desc=label), start=1):
                rows[row["seed"]] = row
                if done % SAVE_EVERY == 0:
                    results[label]["rows"] = list(rows.values())
                    _save({**old, **results})
            results[label] = {"config_digest": digest,
                              "summary": summary(list(rows.values())),
                              "rows": sorted(rows.values(), key=lambda r: r["seed"])}
            _save({**old, **results})
    lines = ["# Planned separation over many starts", "",
             f"The crowded v4 tasks' planner (`deconflict_departure_search=\"joint\"`, "
             f"`deconflict_objective=\"sum-then-worst-first\"`, `deconflict_clear_m=0`) on "
             f"{args.plans} scenarios per team size of the scenario `random_separable` "
             f"(seeds from {FIRST_SEED:,}): starts 20–22 km out, 500 m apart, any heading, "
             "redrawn until one constant turn per UAV (hard left, straight or hard right at "
             "the planner's 1,200 m, V0, over the first 30 s) keeps every pair 500 m apart. "
             "The v1 planner (the Table A2 tasks' v1) adds `deconflict_retry_swaps=192`: "
             "where the searches leave a pair short, they run once more with four times the "
             "swaps and the better plan is kept; it was found on the N = 16 plans the v4 "
             f"planner leaves short here, so it is checked on {args.plans} other scenarios "
             f"(seeds from {RETRY_FIRST_SEED:,}), and on the starts of `random` itself, "
             "where some starts rule 500 m out (the \"starts allow 500 m\" column). "
             "`crowded-n16-v5`'s planner retries with those swaps and on departure legs of "
             "its own (`deconflict_retry_departure_s`: 5, 10, 15, 20, 30, 45 and 60 s, "
             "where the first search flies 10, 20 and 30 s), chosen on the five plans the "
             "v1 retry leaves short, so it is checked on "
             f"{args.plans} more scenarios (seeds from {V5_FIRST_SEED:,}). `crowded-n16-v6`'s "
             "planner retries on finer legs (5 to 60 s, every 2.5 s to 20 s, then 25, 30, "
             "37.5, 45, 52.5 and 60 s), chosen on the three plans v5 leaves short (two "
             f"here, one of its evaluation trials), and is checked on {args.plans} more "
             f"(seeds from {V6_FIRST_SEED:,}). "
             "A plan's closest approach: two UAVs flown along their reference paths at the "
             "plan's common pace. Regenerate: `python studies/separable_separation.py`.", "",
             "| team | scenarios | starts allow 500 m | plans ≥ 500 m | of those where the "
             "starts allow it | closest plan (m) "
             "| 5th pct (m) | median (m) | median / max time to plan (s) | plans short of "
             "500 m (seed: m) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for label, r in results.items():
        s = r["summary"]
        short = ", ".join(f"{seed:,}: {m:.0f}" for seed, m in s["short_of_500_m"][:10])
        more = len(s["short_of_500_m"]) - 10
        lines.append(f"| {label} | {s['scenarios']} | {s['starts_allow_500_m']} | "
                     f"{s['plans_at_least_500_m']} | "
                     f"{s['plans_at_least_500_m_where_starts_allow']} | "
                     f"{s['closest_planned_m']:.0f} | "
                     f"{s['p5_planned_m']:.0f} | {s['median_planned_m']:.0f} | "
                     f"{s['median_plan_s']:.2f} / {s['max_plan_s']:.2f} | "
                     + (short or "–") + (f" and {more} more" if more > 0 else "") + " |")
    atomic_write_text(OUT.with_suffix(".md"), "\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
