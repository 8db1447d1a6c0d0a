"""Planned separation of the static planner over many random plans, with and without its
deconfliction (``PlannerConfig.deconflict``).

For each team size (the tasks ``random`` for N = 4, ``crowded-n8`` and ``crowded-n16``), plan
the scenarios of ``--plans`` seeds four ways (``MODES``: the paper's planner, the v1 tasks'
deconfliction, and the deconfliction with the exhaustive and with the joint departure
search) and record the closest planned approach of two UAVs flown at the plan's common pace
(``planning.separation.planned_separation``), beside three estimates of what the starts
allow and two proofs of what they rule out. Run from the repository root:

    python studies/planned_separation.py            # 1,000 plans per team size
    python studies/planned_separation.py --plans 100

Writes ``docs/results/planned_separation/planned_separation.md`` and ``.json`` (atomically).
"""

from __future__ import annotations

import argparse
import dataclasses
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
from uav_coop_env.planning.separation import (  # noqa: E402
    pairwise_closest_m,
    planned_separation,
    start_escape_m,
    start_separation_bound_m,
    starts_jointly_allow,
)
from uav_coop_env.sim.plan_pool import draw_scenario, plan_for  # noqa: E402
from uav_coop_env.tasks import make_config  # noqa: E402

TASKS = ("random-v0", "crowded-n8-v0", "crowded-n16-v0")
#: Table 2's safety distance, m.
SAFETY_M = 500.0
#: Scenario seeds: away from every task's evaluation seeds (2,000,000 - 3,000,000).
FIRST_SEED = 5_000_000


#: The later window's start, s: after the first turns out of the start geometry.
LATER_S = 20.0
#: The planners compared: ``PlannerConfig`` fields over each task's own.
MODES = {"off": {},
         "on": {"deconflict": True},
         "on_exhaustive": {"deconflict": True, "deconflict_departure_search": "exhaustive",
                           "deconflict_clear_m": 0.0},
         "on_joint": {"deconflict": True, "deconflict_departure_search": "joint",
                      "deconflict_clear_m": 0.0}}
#: How each mode reads in the table.
MODE_LABELS = {"off": "off", "on": "on (v1)", "on_exhaustive": "on, exhaustive legs",
               "on_joint": "on, joint legs"}
#: The estimates of what the starts allow (``starts_allow``): key -> (its name in the JSON,
#: its column, the column of the plans that keep 500 m where it allows it).
ESTIMATES = {
    "starts": ("starts", "starts allow 500 m", "≥ 500 m where the starts allow"),
    "flyable": ("flyable_turns", "flyable turns allow 500 m",
                "≥ 500 m where flyable turns allow"),
    "joint": ("flyable_turns_jointly", "flyable turns allow 500 m jointly",
              "≥ 500 m where flyable turns allow jointly")}


def start_bound_m(starts: np.ndarray, vehicle: Any) -> np.ndarray:
    """``(N, N)`` what the starts allow each pair: min(500 m, the largest closest approach
    over the first 30 s that constant turns out of the start at the vehicle's tightest
    radius, V0^2 / (g n_max), give; ``separation.start_escape_m``)."""
    return np.minimum(start_escape_m(starts, vehicle.nominal_speed_mps,
                                     vehicle.tightest_turn_radius_m), SAFETY_M)


def starts_allow(starts: np.ndarray, bound: np.ndarray, vehicle: Any, planner: Any
                 ) -> dict[str, bool]:
    """Whether the starts allow 500 m for every pair, three ways (``ESTIMATES``);
    ``bound``: ``start_bound_m`` of ``starts``.

    - "starts": some pair of constant turns (7 curvatures each) up to the vehicle's tightest
      (``start_bound_m``), for each pair alone;
    - "flyable": the same with turns no tighter than the planner's ``min_turn_radius_m``,
      the turns a follower can hold in the tasks' wind;
    - "joint": one choice of left, straight or right at that radius for every UAV at once
      (``separation.starts_jointly_allow``), what the planner's departure legs can fly.
    """
    speed, radius = vehicle.nominal_speed_mps, planner.min_turn_radius_m
    return {"starts": bool((bound >= SAFETY_M).all()),
            "flyable": bool((start_escape_m(starts, speed, radius) >= SAFETY_M).all()),
            "joint": starts_jointly_allow(starts, speed, radius, SAFETY_M)}


#: What the starts rule out (``starts_rule_out``): key -> its name in the JSON, its column.
RULED_OUT = {"flight": ("any_flight", "no flight at V0 keeps 500 m"),
             "plan": ("any_plan", "no plan keeps 500 m")}


def starts_rule_out(starts: np.ndarray, vehicle: Any, planner: Any) -> dict[str, bool]:
    """Whether the starts rule 500 m out for some pair, proven
    (``separation.start_separation_bound_m``): "flight", for any flight at V0 with turns up
    to the vehicle's tightest, V0^2 / (g n_max); "plan", for any path of the planner's kind
    (no tighter than its ``min_turn_radius_m``) flown at V0."""
    speed = vehicle.nominal_speed_mps
    return {key: bool((start_separation_bound_m(starts, speed, radius) < SAFETY_M).any())
            for key, radius in (("flight", vehicle.tightest_turn_radius_m),
                                ("plan", planner.min_turn_radius_m))}


def write_results(stem: str, data: Any, lines: list[str]) -> None:
    """``docs/results/STEM/STEM.json`` and ``.md`` (atomically); the table printed too."""
    out = ROOT / "docs" / "results" / stem / stem
    atomic_write_text(out.with_suffix(".json"), json.dumps(data, indent=2) + "\n")
    atomic_write_text(out.with_suffix(".md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def _one(job: tuple[str, int]) -> dict[str, Any]:
    """Of one scenario: per mode of ``MODES`` its closest planned approach, that after
    ``LATER_S``, the plan time and the worst shortfall below what the starts allow (m); and
    whether the starts allow 500 m by each estimate (``starts_allow``)."""
    task, seed = job
    base = make_config(task=task, plant="point_mass")
    scenario = draw_scenario(base, np.random.default_rng(seed).spawn(3)[0])
    starts = np.asarray(scenario.starts)
    bound = start_bound_m(starts, base.vehicle)
    row: dict[str, Any] = {"allow": starts_allow(starts, bound, base.vehicle, base.planner),
                           "ruled_out": starts_rule_out(starts, base.vehicle, base.planner)}
    for mode, fields in MODES.items():
        config = make_config(task=task, plant="point_mass",
                                       planner=dataclasses.replace(base.planner, **fields))
        t0 = time.perf_counter()
        plan = plan_for(config, scenario)
        elapsed = time.perf_counter() - t0
        closest, _ = pairwise_closest_m(plan)
        row[mode] = (planned_separation(plan).distance_m, elapsed,
                     planned_separation(plan, after_s=LATER_S).distance_m,
                     float(np.max(bound - closest)))
    return row


def _share_where(sep: np.ndarray, where: np.ndarray) -> float:
    """The share of ``sep`` >= 500 m among the scenarios ``where`` (nan where there are none)."""
    return float((sep[where] >= SAFETY_M).mean()) if where.any() else float("nan")


def _stats(rows: np.ndarray, allow: dict[str, np.ndarray], ruled_out: dict[str, np.ndarray],
           deconflicted: bool) -> dict[str, float]:
    """The figures of one task and mode; ``rows``: ``(plans, 4)`` of ``_one``'s tuples;
    ``allow``, ``ruled_out``: per estimate, ``(plans,)`` verdicts of the starts."""
    sep, times, later, shortfall = rows.T
    within = {} if not deconflicted else {
        "share_within_50_m_of_what_starts_allow": float((shortfall <= 50.0).mean()),
        "worst_shortfall_below_what_starts_allow_m": float(shortfall.max())}
    estimates = {}
    for key, where in allow.items():
        name = ESTIMATES[key][0]
        estimates[f"share_{name}_allow_500_m"] = float(where.mean())
        estimates[f"share_at_least_500_m_where_{name}_allow"] = _share_where(sep, where)
    for key, where in ruled_out.items():
        name = RULED_OUT[key][0]
        estimates[f"share_starts_rule_out_500_m_for_{name}"] = float(where.mean())
        estimates[f"share_at_least_500_m_where_not_ruled_out_for_{name}"] = _share_where(
            sep, ~where)
    undecided = ~allow["joint"] & ~ruled_out["plan"]
    estimates["share_undecided"] = float(undecided.mean())
    return {**within, "plans": int(sep.size), "min_m": float(sep.min()),
            "share_at_least_500_m_after_20_s": float((later >= SAFETY_M).mean()),
            "p5_m": float(np.percentile(sep, 5)), "median_m": float(np.median(sep)),
            "share_at_least_500_m": float((sep >= SAFETY_M).mean()),
            "share_at_least_50_m": float((sep >= 50.0).mean()),
            **estimates, "median_plan_ms": float(1e3 * np.median(times))}


def _percent(share: float) -> str:
    """A share as a percentage, "–" where there was nothing to count."""
    return "–" if np.isnan(share) else f"{100 * share:.1f} %"


def _decided_table(results: dict[str, Any]) -> list[str]:
    """The second table: what the starts decide, proven either way, and the plans where 500 m
    is not ruled out."""
    lines = ["", "## What the starts decide", "",
             "Proven either way: \"no flight at V0 keeps 500 m\" and \"no plan keeps 500 m\" "
             "are the scenarios with a pair that no two paths flown at V0 keep 500 m apart "
             "over the first 30 s, whatever their turns and whenever they change (any turn "
             "up to the vehicle's tightest, V0^2 / (g n_max); any path no tighter than the "
             "planner's 1200 m: `separation.start_separation_bound_m`, an upper bound on "
             "what any such flight keeps); \"one turn each allows it\" is the joint estimate "
             "above (enough for 500 m: one such turn per UAV keeps every pair that far "
             "apart over the first 30 s); \"undecided\" is neither (no plan of one turn "
             "each keeps 500 m, and the bound does not rule it out). The last columns: the "
             "share of plans >= 500 m among the scenarios where no proof rules it out.", ""]
    columns = ["task", "N", *(heading for _, heading in RULED_OUT.values()),
               "one turn each allows it", "undecided",
               *(f"≥ 500 m where not ruled out, {MODE_LABELS[m]}" for m in MODES)]
    lines += ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for task, r in results.items():
        s = r["off"]  # the starts' verdicts are the same in every mode
        cells = [f"`{task}`", str(r["n_uavs"]),
                 *(_percent(s[f"share_starts_rule_out_500_m_for_{name}"])
                   for name, _ in RULED_OUT.values()),
                 _percent(s["share_flyable_turns_jointly_allow_500_m"]),
                 _percent(s["share_undecided"]),
                 *(_percent(r[m]["share_at_least_500_m_where_not_ruled_out_for_any_plan"])
                   for m in MODES)]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plans", type=int, default=1000, help="scenarios per team size")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    from tqdm import tqdm

    results = {}
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        for task in TASKS:
            jobs = [(task, FIRST_SEED + k) for k in range(args.plans)]
            rows = list(tqdm(pool.map(_one, jobs, chunksize=4), total=len(jobs), desc=task))
            allow = {key: np.array([r["allow"][key] for r in rows]) for key in ESTIMATES}
            ruled_out = {key: np.array([r["ruled_out"][key] for r in rows])
                         for key in RULED_OUT}
            results[task] = {"n_uavs": make_config(task=task).n_uavs} | {
                mode: _stats(np.array([r[mode] for r in rows]), allow, ruled_out,
                             mode != "off")
                for mode in MODES}
    columns = ["task", "N", "deconflict", "≥ 500 m", "≥ 500 m after 20 s", "≥ 50 m",
               "min (m)", "5th pct (m)", "median (m)"]
    for _, heading, where_heading in ESTIMATES.values():
        columns += [heading, where_heading]
    columns += ["within 50 m of what the starts allow", "median plan time (ms)"]
    lines = ["# Planned separation of the static planner", "",
             f"Closest planned approach of two UAVs, each flying its reference path at the "
             f"plan's common pace, over {args.plans} random scenarios per team size (seeds "
             f"from {FIRST_SEED:,}), planned four ways: the paper's planner (off), the "
             "deconfliction of `crowded-n8-v1` and `crowded-n16-v1` (`PlannerConfig("
             "deconflict=True)`), the same with `deconflict_departure_search="
             "\"exhaustive\"` and `deconflict_clear_m=0` (the planner of `crowded-n8-v2`: "
             "every combination of departure turns tried, and the search stopped only "
             "where no pair falls short of what its starts allow), and with "
             "`deconflict_departure_search=\"joint\"` (the planner of `crowded-n16-v2`: "
             "beyond that, combinations of turns that keep every pair apart over the legs, "
             "each planned on from the legs' ends, a pair's turns ruled out together where "
             "it still meets after them). "
             "Regenerate: `python studies/planned_separation.py`.", "",
             "- \"≥ 500 m after 20 s\" leaves out the first 20 s, in which starts 500 m "
             "apart with arbitrary headings decide most of the separation.",
             "- \"starts allow 500 m\": scenarios in which, for every pair, some pair of "
             "constant turns out of the start (7 curvatures each, from hard left to hard "
             "right at the vehicle's tightest turn, V0^2 / (g n_max)) keeps the two 500 m "
             "apart over the first 30 s (`separation.start_escape_m`). In the others, two "
             "UAVs start so close and so headed that no turn held from the start keeps "
             "them 500 m apart (an estimate: a plan that changes its turn within those 30 s "
             "is not covered); \"≥ 500 m where the starts allow\" is the share of the "
             "first kind.",
             "- \"flyable turns allow 500 m\": the same with turns no tighter than the "
             "planner's `min_turn_radius_m` (1200 m: n = 0.95 at V0 in the 5.7 m/s wind of "
             "Table 2, where the tightest turn above needs n_max in calm air), the turns a "
             "follower can hold in the tasks' wind.",
             "- \"flyable turns allow 500 m jointly\": one choice of left, straight or "
             "right at that radius for every UAV at once keeps every pair 500 m apart over "
             "the first 30 s (`separation.starts_jointly_allow`). The two estimates above "
             "ask each pair alone, so a UAV may need one turn for one neighbour and another "
             "for the next; the planner's departure legs fly one turn each.",
             "- \"within 50 m of what the starts allow\" (deconflicted plans): every pair "
             "keeps at least min(500 m, the separation its starts allow) less 50 m.", "",
             "| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for task, r in results.items():
        for mode in MODES:
            s = r[mode]
            cells = [f"`{task}`", str(r["n_uavs"]), MODE_LABELS[mode],
                     _percent(s["share_at_least_500_m"]),
                     _percent(s["share_at_least_500_m_after_20_s"]),
                     _percent(s["share_at_least_50_m"]), f"{s['min_m']:.0f}",
                     f"{s['p5_m']:.0f}", f"{s['median_m']:.0f}"]
            for name, _, _ in ESTIMATES.values():
                cells += [_percent(s[f"share_{name}_allow_500_m"]),
                          _percent(s[f"share_at_least_500_m_where_{name}_allow"])]
            cells += [_percent(s.get("share_within_50_m_of_what_starts_allow", np.nan)),
                      f"{s['median_plan_ms']:.0f}"]
            lines.append("| " + " | ".join(cells) + " |")
    lines += _decided_table(results)
    write_results("planned_separation", results, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
