"""Regenerate every results table and figure the README and the docs quote.

Run from the repository root, in an environment with the train extra (the learned
comparators need stable-baselines3 and torch):

    python studies/results.py            # resumes whatever an interrupted run left
    python studies/results.py --clean    # start over (after changing any code)

About 15 minutes on 2 cores. Writes, under ``docs/results/``:

- ``calibration/``: the Table 3 calibration study (``studies/calibrate_paper.py``);
- ``paper/``, ``paper_table2/``: every policy on the paper scenario (calibrated planner, and
  Table 2's literal radii), 6-DOF, seed 0: ``episodes.csv``, ``summary.json``/``.md``,
  ``trajectories_paper.png``;
- ``random_seed{0,1000,2000}/``: every policy on 50 random 6-DOF trials from each of three
  seeds (trial k uses seed S + k); ``random_seed0/distributions.png``;
- ``table3.md``: the paper scenario beside Table 3, with the aims met or not;
- ``envelope.md``: Table A2's envelope for every policy on the three seeds;
- ``headline.md``: every policy over all 150 random trials (the README's table);

and ``docs/paper_frame.png`` (``studies/paper_frame.py``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import calibrate_paper  # noqa: E402  (beside this script: python puts docs/ on the path)

from baselines.harness.monte_carlo import ENVELOPE, EvalConfig, evaluate  # noqa: E402
from baselines.results_io import atomic_write_text  # noqa: E402

RESULTS = ROOT / "docs" / "results"
TABLE3 = calibrate_paper.TABLE3  # Table 3's numbers, written once
POLICIES = ("dubins", "pso", "dubins-cpso", "guidance", "ppo", "sac")
RANDOM_SEEDS = (0, 1000, 2000)
TRIALS = 50
#: The aims on the paper scenario (6-DOF, honest metrics): (label, test on the summary row).
AIMS = {
    "dubins": (("mean path within 2 % of Table 3",
                lambda m: abs(m["mean_path_length_m"] / TABLE3["dubins"][0] - 1) <= 0.02),
               ("spread ≥ 8 s", lambda m: m["arrival_time_spread_s"] >= 8.0),
               ("heading < 2°", lambda m: m["max_terminal_heading_error_deg"] < 2.0)),
    "pso": (("heading > 10°", lambda m: m["max_terminal_heading_error_deg"] > 10.0),
            ("Δn > 1.5", lambda m: m["max_command_overload_change"] > 1.5)),
    "dubins-cpso": (("mean path within 2 % of Table 3",
                     lambda m: abs(m["mean_path_length_m"] / TABLE3["dubins-cpso"][0] - 1)
                     <= 0.02),
                    ("spread ≤ 1.5 s", lambda m: m["arrival_time_spread_s"] <= 1.5),
                    ("heading ≤ 1.9°", lambda m: m["max_terminal_heading_error_deg"] <= 1.9),
                    # float32 actions carry the command to ~1e-8 of the window
                    ("Δn ≤ 0.4", lambda m: m["max_command_overload_change"] <= 0.4 + 1e-6)),
}


def _run(name: str, scenario: str, seed: int, trials: int, plots: bool) -> dict:
    config = EvalConfig(policies=POLICIES, scenario=scenario, trials=trials, seed=seed,
                        plant="six_dof", workers=2,
                        out=str((RESULTS / name).relative_to(ROOT)))
    print(f"--- {name}: {scenario}, {trials} trial(s) from seed {seed}", flush=True)
    return evaluate(config, progress=True, plots=plots)


def _episode_rows(name: str) -> dict[str, dict]:
    import csv

    with (RESULTS / name / "episodes.csv").open() as f:
        return {r["policy"]: r for r in csv.DictReader(f)}


def table3_markdown() -> str:
    """The paper scenario (one episode per policy) beside Table 3, with the aims."""
    rows = _episode_rows("paper")
    literal = _episode_rows("paper_table2")
    keys = ("mean_path_length_m", "arrival_time_spread_s", "max_terminal_heading_error_deg",
            "max_command_overload_change")

    def fmt(r: dict) -> str:
        v = [float(r[k]) for k in keys]
        limit = r.get("rate_limit", "")
        dn = f"{v[3]:.2f}" + (" (its limit)" if limit not in ("", "nan") and
                              abs(v[3] - float(limit)) < 1e-6 else "")
        cells = ["–" if math.isnan(x) else f"{x:,.0f}" if i == 0 else f"{x:.2f}"
                 for i, x in enumerate(v[:3])]
        return " | ".join(cells + [dn])

    lines = ["| method | source | mean path (m) | arrival spread (s) | max heading dev. (°) | "
             "max Δn | aims |", "|---|---|---|---|---|---|---|"]
    for policy in POLICIES:
        if policy in TABLE3:
            p = TABLE3[policy]
            lines.append(f"| {policy} | Table 3 | {p[0]:,.1f} | {p[1]:g} | {p[2]:g} | {p[3]:g} "
                         f"| |")
        r = rows[policy]
        m = {k: float(r[k]) for k in keys}
        aims = "; ".join(f"{label} {'✓' if test(m) else '✗'}"
                         for label, test in AIMS.get(policy, ()))
        arrived = "" if r["all_arrived"] == "True" else " (not all arrived)"
        lines.append(f"| {policy} | ours{arrived} | {fmt(r)} | {aims} |")
        if policy in TABLE3:
            lines.append(f"| {policy} | ours, Table 2 radii | {fmt(literal[policy])} | |")
    return ("Paper scenario (Table 2's starts, wind 5.7 m/s toward 7.6°), 6-DOF plant, seed 0 "
            "(actuator bias drawn from it). \"ours\": the calibrated planner (the `paper` "
            "scenario); \"Table 2 radii\": `paper_table2` (R 1000–3000 m, arcs tighter than "
            "the vehicle can fly). Δn counts the first command against trim; \"(its limit)\" "
            "marks a Δn equal to the policy's own rate limit.\n\n" + "\n".join(lines) + "\n")


def envelope_markdown() -> str:
    """Table A2's envelope, every policy, every seed: trials passing each test."""
    labels = [label for label, _ in ENVELOPE] + ["all five"]
    lines = ["| policy | seed | " + " | ".join(labels) + " |", "|---|---|" + "---|" * len(labels)]
    for policy in POLICIES:
        for seed in RANDOM_SEEDS:
            summary = json.loads((RESULTS / f"random_seed{seed}" / "summary.json").read_text())
            s = summary["policies"][policy]
            lines.append(f"| {policy} | {seed} | "
                         + " | ".join(f"{s['envelope'][k]}/{s['trials']}" for k in labels) + " |")
    return (f"Table A2's envelope on {TRIALS} random 6-DOF trials (wind 0–5 m/s, bias 0–5 %, "
            f"starts 20–22 km out) from each seed; trial k uses seed S + k. A trial in which a "
            f"UAV never arrived fails every test. The paper reports all 50 of its trials inside "
            f"every bound for Dubins-CPSO.\n\n" + "\n".join(lines) + "\n")


def headline_markdown() -> str:
    """One table over all random trials of the three seeds: the README's headline."""
    import csv

    from baselines.harness.monte_carlo import summarise

    rows = []
    for seed in RANDOM_SEEDS:
        with (RESULTS / f"random_seed{seed}" / "episodes.csv").open() as f:
            rows += [{**r, "trial": int(r["trial"]) + seed} for r in csv.DictReader(f)]
    summary = summarise(rows, POLICIES)
    lines = ["| policy | success | all arrived | spread (s), median / max | heading (°), median "
             "/ max | max Δn (its own limit: share of steps it bound) | Table A2 envelope |",
             "|---|---|---|---|---|---|---|"]
    for policy, s in summary.items():
        n = s["trials"]

        def stat(key: str, s: dict = s) -> str:
            st = s[key]
            return "–" if st is None else f"{st['median']:.2f} / {st['max']:.2f}"

        dn = s["max_command_overload_change"]["max"]
        limit = s["rate_limit"]
        binding = s["rate_limit_binding_fraction"]
        dn_cell = f"{dn:.2f}" + ("" if limit is None else
                                 f" (limit {limit:g}: {100 * binding['mean']:.1f} %)")
        lines.append(f"| {policy} | {s['successes']}/{n} | {s['all_arrived']}/{n} | "
                     f"{stat('arrival_time_spread_s')} | "
                     f"{stat('max_terminal_heading_error_deg')} | {dn_cell} | "
                     f"{s['envelope']['all five']}/{n} |")
    return (f"{len(RANDOM_SEEDS) * TRIALS} random 6-DOF trials ({TRIALS} from each of seeds "
            f"{', '.join(map(str, RANDOM_SEEDS))}). Success: all arrived, spread < 5 s, heading "
            f"< 5°, no collision. Spread and heading over the trials in which every UAV "
            f"arrived. Table A2 envelope: all arrived, spread < 5 s, heading < 1.5°, Δn ≤ 0.5 "
            f"(first command counted from trim), no collision.\n\n" + "\n".join(lines) + "\n")


def main() -> int:
    os.chdir(ROOT)  # the runs record their folders relative to the repository
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clean", action="store_true", help="start over (delete docs/results)")
    parser.add_argument("--skip-calibration", action="store_true",
                        help="keep docs/results/calibration as it is")
    args = parser.parse_args()
    if args.clean:
        for child in RESULTS.glob("*"):
            if child.is_dir() and not (args.skip_calibration and child.name == "calibration"):
                shutil.rmtree(child)
    if not args.skip_calibration:
        calibrate_paper.main()
    _run("paper", "paper", 0, 1, plots=True)
    _run("paper_table2", "paper_table2", 0, 1, plots=False)
    for seed in RANDOM_SEEDS:
        _run(f"random_seed{seed}", "random", seed, TRIALS, plots=seed == 0)
    # Each figure once: the paper's trajectories, seed 0's distributions.
    for extra in (RESULTS / "random_seed0" / "trajectories_paper.png",
                  RESULTS / "paper" / "distributions.png"):
        extra.unlink(missing_ok=True)
    atomic_write_text(RESULTS / "table3.md", table3_markdown())
    atomic_write_text(RESULTS / "envelope.md", envelope_markdown())
    atomic_write_text(RESULTS / "headline.md", headline_markdown())
    import paper_frame

    paper_frame.main()
    print((RESULTS / "table3.md").read_text())
    print((RESULTS / "envelope.md").read_text())
    print((RESULTS / "headline.md").read_text())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
