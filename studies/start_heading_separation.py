"""What stands between the deconflicting planner and "never within 500 m": the start
headings, or the search? A study on the ``crowded`` tasks' positions.

The ``crowded`` tasks draw start headings uniformly over 0-360 deg, so many scenarios put two
UAVs 500-700 m apart heading at each other, and no plan keeps them 500 m apart. Here the same
start positions are planned with two heading rules and two search budgets of the
deconfliction (``PlannerConfig.deconflict``):

- headings "any": the task's own (uniform over the circle);
- headings "toward ±30°": each UAV heads at the target, give or take up to 30 deg (uniform),
  as a formation inbound would; drawn from a generator of its own, so the positions and the
  wind are the task's;
- budget "task": the task's ``deconflict_swaps``, ``deconflict_alternatives`` and departure
  legs (48 swaps, 16 slot choices, legs of 10, 20, 30 s);
- budget "large": 400 swaps, 64 slot choices, legs of 10, 20, 30, 45 and 60 s.

For each scenario: whether its starts allow 500 m (``separation.start_escape_m`` at the
vehicle's tightest turn: ``make_planned_separation.start_bound_m``), and the plan's closest
planned approach. Run from the repository root:

    python studies/start_heading_separation.py                 # 200 plans at N = 8, 50 at N = 16
    python studies/start_heading_separation.py --plans 40

Writes ``docs/results/start_heading_separation/start_heading_separation.md`` and ``.json``
(atomically).
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

sys.path.insert(0, str(ROOT / "studies"))

from planned_separation import SAFETY_M, start_bound_m, write_results  # noqa: E402

from uav_coop_env.planning.separation import planned_separation  # noqa: E402
from uav_coop_env.sim.plan_pool import draw_scenario, plan_for  # noqa: E402
from uav_coop_env.tasks import make_config  # noqa: E402

#: Scenario seeds: away from every task's evaluation seeds (2,000,000 - 3,000,000) and from
#: ``make_planned_separation.py``'s (5,000,000 on).
FIRST_SEED = 6_000_000
#: The "toward" rule's largest heading offset from the bearing to the target, deg.
TOWARD_SPREAD_DEG = 30.0
#: The large budget's deconfliction settings.
LARGE_BUDGET = {"deconflict_swaps": 400, "deconflict_alternatives": 64,
                "deconflict_departure_s": (10.0, 20.0, 30.0, 45.0, 60.0)}
HEADINGS = ("any", "toward")
BUDGETS = ("task", "large")


def _one(job: tuple[str, int, str, str]) -> tuple[float, float, float]:
    """Of one scenario: (starts allow 500 m: 1.0 or 0.0, closest planned approach m, plan
    time s)."""
    task, seed, headings, budget = job
    config = make_config(task=task, plant="point_mass")
    if budget == "large":
        config = make_config(task=task, plant="point_mass",
                                       planner=dataclasses.replace(config.planner,
                                                                   **LARGE_BUDGET))
    scenario = draw_scenario(config, np.random.default_rng(seed).spawn(3)[0])
    starts = np.array(scenario.starts, dtype=np.float64)
    if headings == "toward":
        offsets = np.random.default_rng([seed, 1]).uniform(
            -TOWARD_SPREAD_DEG, TOWARD_SPREAD_DEG, len(starts))
        target = np.asarray(scenario.target, dtype=np.float64)
        starts[:, 2] = (np.arctan2(target[1] - starts[:, 1], target[0] - starts[:, 0])
                        + np.deg2rad(offsets))
        scenario = dataclasses.replace(scenario, starts=starts)
    allowed = bool((start_bound_m(starts, config.vehicle) >= SAFETY_M).all())
    t0 = time.perf_counter()
    plan = plan_for(config, scenario)
    elapsed = time.perf_counter() - t0
    return float(allowed), planned_separation(plan).distance_m, elapsed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plans", type=int, default=200,
                        help="scenarios at N = 8 (a quarter of them at N = 16)")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    from tqdm import tqdm

    cases = [(task, plans, h, b) for task, plans in (("crowded-n8-v1", args.plans),
                                                     ("crowded-n16-v1", max(args.plans // 4, 1)))
             for h in HEADINGS for b in BUDGETS]
    rows = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for task, plans, headings, budget in cases:
            jobs = [(task, FIRST_SEED + k, headings, budget) for k in range(plans)]
            r = np.array(list(tqdm(pool.map(_one, jobs), total=plans,
                                   desc=f"{task} {headings} {budget}")))
            allowed, closest = r[:, 0] > 0.5, r[:, 1]
            rows.append({"task": task, "n_uavs": make_config(task=task).n_uavs,
                         "headings": headings, "budget": budget, "plans": plans,
                         "starts_allow": int(allowed.sum()),
                         "clear_where_allowed": int((closest[allowed] >= SAFETY_M).sum()),
                         "clear": int((closest >= SAFETY_M).sum()),
                         "median_closest_m": float(np.median(closest)),
                         "median_plan_ms": float(1e3 * np.median(r[:, 2]))})
    lines = ["# Start headings, search budget and planned separation", "",
             f"The `crowded` tasks' start positions (seeds from {FIRST_SEED:,}), planned by "
             "the deconflicting planner of `crowded-n8-v1` and `crowded-n16-v1` with two "
             "heading rules and two search budgets (the script's doc says which). "
             "Regenerate: `python studies/start_heading_separation.py`.", "",
             "- \"starts allow 500 m\": for every pair some pair of constant turns out of the "
             "start keeps the two 500 m apart over the first 30 s (`separation.start_escape_m`"
             ", as in `planned_separation.md`).",
             "- \"clear\": the plan's closest planned approach is at least 500 m.", "",
             "| task | N | headings | budget | plans | starts allow 500 m | clear where "
             "allowed | clear | median closest (m) | median plan time (ms) |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        share = (f"{r['clear_where_allowed']} of {r['starts_allow']}" if r["starts_allow"]
                 else "–")
        heading = "any" if r["headings"] == "any" else f"toward ±{TOWARD_SPREAD_DEG:g}°"
        lines.append(f"| `{r['task']}` | {r['n_uavs']} | {heading} | {r['budget']} | "
                     f"{r['plans']} | {r['starts_allow']} | {share} | {r['clear']} | "
                     f"{r['median_closest_m']:.0f} | {r['median_plan_ms']:.0f} |")
    write_results("start_heading_separation", rows, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
