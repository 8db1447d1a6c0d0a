"""``uav-coop evaluate --backend ray`` (``pip install -e ".[ray]"``; CI runs this in its own
venv): the same rows as the process pool for the same seeds, and a run stopped mid-way
resumes on either backend to the rows of an uninterrupted one."""

from __future__ import annotations

import csv

import pytest

from baselines.harness.monte_carlo import EvalConfig, evaluate

RUN = {"policies": ("dubins", "guidance"), "scenario": "random", "plant": "point_mass",
       "trials": 3, "seed": 7, "workers": 2}


def _rows(folder):
    with open(folder / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r.pop("decision_ms")  # wall time, the one column that may differ between runs
    return sorted(rows, key=lambda r: (r["policy"], int(r["trial"])))


@pytest.fixture(scope="module")
def process_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("process")
    evaluate(EvalConfig(**RUN, out=str(out)), progress=False, plots=False)
    return _rows(out)


def test_ray_backend_gives_the_process_pool_rows(tmp_path, process_rows):
    evaluate(EvalConfig(**RUN, out=str(tmp_path), backend="ray"), progress=False, plots=False)
    assert _rows(tmp_path) == process_rows
    assert len(process_rows) == 6


def test_a_run_stopped_mid_way_resumes_on_ray(tmp_path, process_rows):
    """The first trial on the process pool, as a run killed after it would leave the
    folder; the same command on Ray completes it to the same rows."""
    evaluate(EvalConfig(**{**RUN, "trials": 1}, out=str(tmp_path)), progress=False,
             plots=False)
    assert len(_rows(tmp_path)) == 2
    evaluate(EvalConfig(**RUN, out=str(tmp_path), backend="ray"), progress=False, plots=False)
    assert _rows(tmp_path) == process_rows


def test_address_needs_the_ray_backend():
    with pytest.raises(ValueError, match="address"):
        EvalConfig(**RUN, address="auto")
    with pytest.raises(ValueError, match="backend must be one of"):
        EvalConfig(**RUN, backend="dask")
