"""Calibrate the parameters the paper leaves open or contradicts against all of Table 3.

The paper's Table 2 and its text disagree on the turning-radius range (Table 2: 1000-3000 m;
Sec. 3.1.2: 2000-4000 m), and it never states the terminal ring's radius or which Dubins words
its planner used (Table 1's four-word rule, or the shortest of all six). Each candidate set of
those is flown on the paper scenario (Table 2's starts and wind, 6-DOF plant) by the three
methods of Table 3 (Dubins, PSO, Dubins-CPSO) on three actuator-bias draws (seeds 0, 1, 2),
and scored by its distance to the twelve numbers of Table 3:

    distance = mean over the 12 numbers of |ln(max(ours, floor) / paper)|

(a symmetric, scale-free error: 0.1 is about 10 % off; floors of 0.1 s, 0.1 deg and 0.01
keep a near-zero figure from dominating). The PSO row is read as 33,217.6 m, 1 s, 19.0 deg,
1.87 (the extraction runs it together; see ``docs/paper.md``).

Run from the repository root (about 5 minutes on 2 cores; it resumes if stopped):

    python studies/calibrate_paper.py

Writes ``docs/results/calibration/candidates.csv`` (every candidate, every number, its
distance) and ``docs/results/calibration/calibration.md`` (the table, best first).
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from tqdm import tqdm

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from baselines.harness.monte_carlo import run_episode  # noqa: E402
from baselines.results_io import atomic_write_text  # noqa: E402

OUT = ROOT / "docs" / "results" / "calibration"
SEEDS = (0, 1, 2)
METHODS = ("dubins", "pso", "dubins-cpso")
#: Table 3: mean path (m), arrival spread (s), max heading deviation (deg), max change in
#: command overload, per method.
TABLE3 = {"dubins": (28924.5, 12.0, 1.62, 0.28), "pso": (33217.6, 1.0, 19.0, 1.87),
          "dubins-cpso": (29066.1, 1.5, 1.90, 0.4)}
FIELDS = ("mean_path_length_m", "arrival_time_spread_s", "max_terminal_heading_error_deg",
          "max_command_overload_change")
FLOORS = (1.0, 0.1, 0.1, 0.01)
#: Candidates: turning-radius range (Table 2's, the text's, and between/around them),
#: ring radius, Dubins words.
RADIUS_RANGES = ((1000.0, 3000.0), (1200.0, 3200.0), (1500.0, 3500.0), (2000.0, 3000.0),
                 (2000.0, 4000.0), (2500.0, 4500.0))
RING_RADII = (2000.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0)
WORDS = ("all", "paper")
COLUMNS = (("candidate", "r_min_m", "r_max_m", "ring_m", "words", "flyable")
           + tuple(f"{m}:{f}" for m in METHODS for f in FIELDS) + ("all_arrived", "distance"))


def planner_kwargs(r_min: float, r_max: float, ring: float, words: str) -> dict:
    """The ``PlannerConfig`` fields of a candidate (an arc tighter than the vehicle can fly
    is allowed here, and flagged in the table, so that Table 2's literal values are scored)."""
    return {"min_turn_radius_m": r_min, "max_turn_radius_m": r_max, "terminal_radius_m": ring,
            "words": words, "allow_infeasible_turns": True}


def flyable(r_min: float) -> bool:
    """Whether R_min is flyable at V0 + Table 2's 5.7 m/s wind with n_max = 1."""
    from uav_coop_env.planning.radius import flyable_radius_m

    return r_min >= flyable_radius_m(105.7, 1.0)


def run_candidate(candidate: tuple) -> dict:
    """Fly the three methods on every seed; the mean of each Table 3 number."""
    name, r_min, r_max, ring, words = candidate
    planner = planner_kwargs(r_min, r_max, ring, words)
    row: dict = {"candidate": name, "r_min_m": r_min, "r_max_m": r_max, "ring_m": ring,
                 "words": words, "flyable": flyable(r_min)}
    errors, arrived = [], True
    for method in METHODS:
        values = np.zeros(len(FIELDS))
        for seed in SEEDS:
            metrics, _ = run_episode(method, "paper", "six_dof", seed, {"planner": planner})
            arrived &= bool(metrics["all_arrived"])
            values += [metrics[f] for f in FIELDS]
        values /= len(SEEDS)
        for f, v, paper, floor in zip(FIELDS, values, TABLE3[method], FLOORS, strict=True):
            row[f"{method}:{f}"] = float(v)
            errors.append(abs(math.log(max(v, floor) / paper)) if math.isfinite(v) else 10.0)
    row["all_arrived"] = arrived
    row["distance"] = float(np.mean(errors))
    return row


def _write(rows: list[dict]) -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for r in sorted(rows, key=lambda r: r["distance"]):
        writer.writerow(r)
    atomic_write_text(OUT / "candidates.csv", buf.getvalue())


def _markdown(rows: list[dict], top: int = 15) -> str:
    rows = sorted(rows, key=lambda r: r["distance"])
    head = ("| R range (m) | ring (m) | words | flyable | distance | Dubins path / spread / "
            "heading / Δn | PSO path / spread / heading / Δn | Dubins-CPSO path / spread / "
            "heading / Δn |\n|---|---|---|---|---|---|---|---|\n")
    paper = ("| **Table 3** | | | | 0 | "
             + " | ".join(f"{p[0]:,.0f} / {p[1]:g} / {p[2]:g} / {p[3]:g}"
                          for p in TABLE3.values()) + " |\n")

    def cell(r: dict, m: str) -> str:
        v = [float(r[f"{m}:{f}"]) for f in FIELDS]
        return f"{v[0]:,.0f} / {v[1]:.2f} / {v[2]:.2f} / {v[3]:.2f}"

    lines = [f"| {float(r['r_min_m']):.0f}–{float(r['r_max_m']):.0f} | {float(r['ring_m']):.0f} | "
             f"{r['words']} | {'yes' if str(r['flyable']) == 'True' else 'no'} | "
             f"{float(r['distance']):.3f} | "
             + " | ".join(cell(r, m) for m in METHODS) + " |" for r in rows[:top]]
    return (f"Paper scenario, 6-DOF, mean over actuator-bias seeds {SEEDS}; distance = mean "
            f"|ln(ours / paper)| over Table 3's 12 numbers (`studies/calibrate_paper.py`). "
            f"Best {top} of {len(rows)} candidates; all in `candidates.csv`.\n\n"
            + head + paper + "\n".join(lines) + "\n")


def main() -> int:
    candidates = [(f"R{a:.0f}-{b:.0f}_ring{c:.0f}_{w}", a, b, c, w)
                  for (a, b), c, w in itertools.product(RADIUS_RANGES, RING_RADII, WORDS)]
    path = OUT / "candidates.csv"
    rows = list(csv.DictReader(path.open())) if path.exists() else []
    done = {r["candidate"] for r in rows}
    todo = [c for c in candidates if c[0] not in done]
    with ProcessPoolExecutor(max_workers=2) as pool:
        for row in tqdm(pool.map(run_candidate, todo), total=len(todo), desc="candidates"):
            rows.append(row)
            _write(rows)
    for r in rows:
        r["distance"] = float(r["distance"])
    _write(rows)
    atomic_write_text(OUT / "calibration.md", _markdown(rows))
    best = min(rows, key=lambda r: r["distance"])
    print(f"best: {best['candidate']} (distance {best['distance']:.3f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
