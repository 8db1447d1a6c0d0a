"""Planned separation of the static planner over many random plans, with and without its
deconfliction (``PlannerConfig.deconflict``).

For each team size (the tasks ``random`` for N = 4, ``crowded-n8`` and ``crowded-n16``), plan
the scenarios of ``--plans`` seeds both ways and record the closest planned approach of two
UAVs flown at the plan's common pace (``planning.separation.planned_separation``). Run from
the repository root:

    python docs/make_planned_separation.py            # 1,000 plans per team size
    python docs/make_planned_separation.py --plans 100

Writes ``docs/results/planned_separation.md`` and ``.json`` (atomically).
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

from uav_coop_env.atmosphere import GRAVITY_MPS2  # noqa: E402
from uav_coop_env.atomic_io import atomic_write_text  # noqa: E402
from uav_coop_env.env_config import EnvConfig  # noqa: E402
from uav_coop_env.plan_pool import draw_scenario, plan_for  # noqa: E402
from uav_coop_env.planning.separation import (  # noqa: E402
    pairwise_closest_m,
    planned_separation,
    start_escape_m,
)

TASKS = ("random-v0", "crowded-n8-v0", "crowded-n16-v0")
#: Table 2's safety distance, m.
SAFETY_M = 500.0
#: Scenario seeds: away from every task's evaluation seeds (2,000,000 - 3,000,000).
FIRST_SEED = 5_000_000


#: The later window's start, s: after the first turns out of the start geometry.
LATER_S = 20.0


def start_bound_m(starts: np.ndarray, vehicle: Any) -> np.ndarray:
    """``(N, N)`` what the starts allow each pair: min(500 m, the largest closest approach
    over the first 30 s that constant turns out of the start at the vehicle's tightest
    radius, V0^2 / (g n_max), give; ``separation.start_escape_m``)."""
    tightest = vehicle.nominal_speed_mps ** 2 / (GRAVITY_MPS2 * vehicle.max_overload)
    return np.minimum(start_escape_m(starts, vehicle.nominal_speed_mps, tightest), SAFETY_M)


def write_results(stem: str, data: Any, lines: list[str]) -> None:
    """``docs/results/STEM.json`` and ``.md`` (atomically); the table printed too."""
    out = ROOT / "docs" / "results" / stem
    atomic_write_text(out.with_suffix(".json"), json.dumps(data, indent=2) + "\n")
    atomic_write_text(out.with_suffix(".md"), "\n".join(lines) + "\n")
    print("\n".join(lines))


def _one(job: tuple[str, int]) -> tuple[float, ...]:
    """Of one scenario: (separation off, on, plan time off, on, separation after ``LATER_S``
    off, on, whether its starts allow 500 m: 1.0 or 0.0)."""
    task, seed = job
    off = EnvConfig.from_kwargs(task=task, plant="point_mass")
    on = EnvConfig.from_kwargs(task=task, plant="point_mass",
                               planner=dataclasses.replace(off.planner, deconflict=True))
    scenario = draw_scenario(off, np.random.default_rng(seed).spawn(3)[0])
    out = []
    for config in (off, on):
        t0 = time.perf_counter()
        plan = plan_for(config, scenario)
        out.append((planned_separation(plan).distance_m, time.perf_counter() - t0,
                    planned_separation(plan, after_s=LATER_S).distance_m))
    starts = np.array([u.start for u in plan.uavs])
    bound = start_bound_m(starts, off.vehicle)
    allowed = bool((bound >= SAFETY_M).all())
    # How far the deconflicted plan's worst pair falls short of what its starts allow.
    closest, _ = pairwise_closest_m(plan)
    shortfall = float(np.max(bound - closest))
    return (out[0][0], out[1][0], out[0][1], out[1][1], out[0][2], out[1][2], float(allowed),
            shortfall)


def _stats(sep: np.ndarray, times: np.ndarray, later: np.ndarray,
           allowed: np.ndarray, shortfall: np.ndarray | None) -> dict[str, float]:
    within = {} if shortfall is None else {
        "share_within_50_m_of_what_starts_allow": float((shortfall <= 50.0).mean()),
        "worst_shortfall_below_what_starts_allow_m": float(shortfall.max())}
    return {**within, "plans": int(sep.size), "min_m": float(sep.min()),
            "share_at_least_500_m_after_20_s": float((later >= SAFETY_M).mean()),
            "p5_m": float(np.percentile(sep, 5)), "median_m": float(np.median(sep)),
            "share_at_least_500_m": float((sep >= SAFETY_M).mean()),
            "share_at_least_50_m": float((sep >= 50.0).mean()),
            "share_starts_allow_500_m": float(allowed.mean()),
            "share_at_least_500_m_where_starts_allow":
                float((sep[allowed] >= SAFETY_M).mean()) if allowed.any() else float("nan"),
            "median_plan_ms": float(1e3 * np.median(times))}


def _percent(share: float) -> str:
    """A share as a percentage, "–" where there was nothing to count."""
    return "–" if np.isnan(share) else f"{100 * share:.1f} %"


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
            rows = np.array(list(tqdm(pool.map(_one, jobs, chunksize=4), total=len(jobs),
                                      desc=task)))
            allowed = rows[:, 6] > 0.5
            results[task] = {"n_uavs": EnvConfig.from_kwargs(task=task).n_uavs,
                             "off": _stats(rows[:, 0], rows[:, 2], rows[:, 4], allowed, None),
                             "on": _stats(rows[:, 1], rows[:, 3], rows[:, 5], allowed,
                                          rows[:, 7])}
    lines = ["# Planned separation of the static planner", "",
             f"Closest planned approach of two UAVs, each flying its reference path at the "
             f"plan's common pace, over {args.plans} random scenarios per team size (seeds "
             f"from {FIRST_SEED:,}); without and with `PlannerConfig(deconflict=True)` (the "
             "planner of `crowded-n8-v1` and `crowded-n16-v1`). Regenerate: "
             "`python docs/make_planned_separation.py`.", "",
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
             "- \"within 50 m of what the starts allow\" (deconflicted plans): every pair "
             "keeps at least min(500 m, the separation its starts allow) less 50 m.", "",
             "| task | N | deconflict | ≥ 500 m | ≥ 500 m after 20 s | ≥ 50 m | min (m) | "
             "5th pct (m) | median (m) | starts allow 500 m | ≥ 500 m where the starts "
             "allow | within 50 m of what the starts allow | median plan time (ms) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for task, r in results.items():
        for mode in ("off", "on"):
            s = r[mode]
            lines.append(f"| `{task}` | {r['n_uavs']} | {mode} | "
                         f"{100 * s['share_at_least_500_m']:.1f} % | "
                         f"{100 * s['share_at_least_500_m_after_20_s']:.1f} % | "
                         f"{100 * s['share_at_least_50_m']:.1f} % | {s['min_m']:.0f} | "
                         f"{s['p5_m']:.0f} | {s['median_m']:.0f} | "
                         f"{100 * s['share_starts_allow_500_m']:.1f} % | "
                         f"{_percent(s['share_at_least_500_m_where_starts_allow'])} | "
                         + (f"{100 * s['share_within_50_m_of_what_starts_allow']:.1f} % | "
                            if mode == "on" else "– | ")
                         + f"{s['median_plan_ms']:.0f} |")
    write_results("planned_separation", results, lines)
    return 0


if __name__ == "__main__":
    sys.exit(main())
