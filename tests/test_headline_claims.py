"""The claims the README and docs/results.md publish, on the 6-DOF plant with the honest
metrics: reduced versions run in the default suite, the full ones under ``-m slow``.

- Table 3 (paper scenario, seed 0): the aims of docs/results.md for Dubins, PSO and
  Dubins-CPSO.
- Table A2's envelope for Dubins-CPSO: all arrived, spread < 5 s, heading < 1.5 deg,
  Δn <= 0.5 (the first command counted from trim), no collision, in every trial.
"""

from __future__ import annotations

import math
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from baselines.harness.monte_carlo import ENVELOPE, run_episode

TABLE3_PATH_M = {"dubins": 28924.5, "dubins-cpso": 29066.1}


@pytest.fixture(scope="module")
def paper_rows():
    return {p: run_episode(p, "paper", "six_dof", 0)[0] for p in ("dubins", "pso", "dubins-cpso")}


def test_table3_dubins(paper_rows):
    row = paper_rows["dubins"]
    assert row["all_arrived"]
    assert abs(row["mean_path_length_m"] / TABLE3_PATH_M["dubins"] - 1) <= 0.02
    assert row["arrival_time_spread_s"] >= 8.0  # wind acts on the predefined speed (12 s)
    assert row["max_terminal_heading_error_deg"] < 2.0
    # Its largest command change is its follower's rate limit, and it binds on few steps.
    assert row["max_command_overload_change"] == pytest.approx(row["rate_limit"], abs=1e-6)
    assert 0 < row["rate_limit_binding_fraction"] < 0.1


def test_table3_pso(paper_rows):
    row = paper_rows["pso"]
    assert row["all_arrived"] and row["arrival_time_spread_s"] < 3.0
    assert row["max_terminal_heading_error_deg"] > 10.0
    assert row["max_command_overload_change"] > 1.5
    assert math.isnan(row["rate_limit"])  # PSO has no limit of its own


def test_table3_dubins_cpso(paper_rows):
    row = paper_rows["dubins-cpso"]
    assert row["all_arrived"] and row["min_separation_m"] >= 50.0
    assert abs(row["mean_path_length_m"] / TABLE3_PATH_M["dubins-cpso"] - 1) <= 0.02
    assert row["arrival_time_spread_s"] <= 1.5
    assert row["max_terminal_heading_error_deg"] <= 1.9
    assert row["max_command_overload_change"] <= 0.4 + 1e-6


def _cpso_trial(seed: int) -> dict:
    return run_episode("dubins-cpso", "random", "six_dof", seed)[0]


def _assert_envelope(rows: list[dict]) -> None:
    failed = {row["seed"]: [label for label, test in ENVELOPE if not test(row)]
              for row in rows}
    assert not any(failed.values()), {k: v for k, v in failed.items() if v}


def _rows(seeds) -> list[dict]:
    with ProcessPoolExecutor(max_workers=2) as pool:
        rows = list(pool.map(_cpso_trial, seeds))
    for seed, row in zip(seeds, rows, strict=True):
        row["seed"] = seed
    return rows


def test_dubins_cpso_table_a2_envelope_five_random_trials():
    rows = _rows(range(5))
    _assert_envelope(rows)
    assert np.nanmax([r["max_command_overload_change"] for r in rows]) <= 0.4 + 1e-6


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1000, 2000])
def test_dubins_cpso_table_a2_envelope_fifty_random_trials(seed):
    """docs/results/envelope.md: 50/50 on every test, on each of the three seeds."""
    _assert_envelope(_rows(range(seed, seed + 50)))
