"""A killed ``uav-coop evaluate``: its pool workers die with it, and the same command resumes
to the rows of a run that was never interrupted."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

RUN = ["--policies", "dubins,guidance", "--scenario", "random", "--plant", "point_mass",
       "--trials", "8", "--seed", "11", "--workers", "2", "--no-plots"]


def _command(out: Path, trials: int = 8) -> list[str]:
    run = [*RUN[:RUN.index("--trials") + 1], str(trials), *RUN[RUN.index("--trials") + 2:]]
    return [sys.executable, "-m", "uav_coop_cli.main", "evaluate", *run, "--out", str(out)]


def _rows(out: Path) -> list[dict]:
    with open(out / "episodes.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        r.pop("decision_ms")  # wall time
    return sorted(rows, key=lambda r: (r["policy"], int(r["trial"])))


def _children(pid: int) -> list[int]:
    found = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        text = (task / "children").read_text().split()
        found += [int(c) for c in text]
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except FileNotFoundError:
        return False
    return state != "Z"  # a zombie has exited; only its entry waits to be reaped


def test_sigkill_leaves_no_worker_and_the_run_resumes(tmp_path):
    whole = tmp_path / "whole"
    subprocess.run(_command(whole), check=True, capture_output=True)
    killed = tmp_path / "killed"
    proc = subprocess.Popen(_command(killed), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    workers: list[int] = []
    while time.monotonic() < deadline:  # until some rows are written, not all
        workers = _children(proc.pid) or workers
        csv_path = killed / "episodes.csv"
        if csv_path.exists() and len(csv_path.read_text().splitlines()) >= 3:
            break
        time.sleep(0.05)
    workers = _children(proc.pid) or workers
    assert len(workers) == 2, "the pool's two workers were running"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    written = len(_rows(killed))
    assert 2 <= written < 16, "killed mid-way"
    end = time.monotonic() + 10
    while any(_alive(w) for w in workers) and time.monotonic() < end:
        time.sleep(0.1)
    assert not [w for w in workers if _alive(w)], "a pool worker outlived its parent"
    subprocess.run(_command(killed), check=True, capture_output=True)  # the same command
    assert _rows(killed) == _rows(whole)


def test_a_second_run_on_a_busy_folder_refuses_and_a_killed_one_leaves_no_lock(tmp_path):
    """Two runs on one folder at once: the second exits with a message naming the folder
    and writes nothing. The lock is the kernel's (flock): once the first is killed the
    folder is free, and the same command resumes there."""
    out = tmp_path / "shared"
    # 2 x 40 trials: long enough that the first run still holds the folder when the second
    # has started up, even on a loaded machine.
    first = subprocess.Popen(_command(out, trials=40), stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not (out / "episodes.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    second = subprocess.run(_command(out, trials=40), capture_output=True, text=True)
    assert second.returncode != 0
    assert f"{out} is in use: another uav-coop evaluate is writing there" in second.stderr
    first.send_signal(signal.SIGKILL)
    first.wait()
    subprocess.run(_command(out, trials=40), check=True, capture_output=True)
    assert len(_rows(out)) == 80


def test_a_cut_or_foreign_results_file_is_refused_and_left_as_it_is(tmp_path):
    """A results file cut short, edited, foreign or binary: an error naming the file (and
    the line), never a traceback from the CSV reader, and the file is not overwritten."""
    import pytest

    from baselines.harness.monte_carlo import CorruptResultsError, EvalConfig, evaluate

    whole = tmp_path / "whole"
    config = EvalConfig(policies=("dubins",), scenario="random", plant="point_mass",
                        trials=2, seed=3, workers=1, out=str(whole))
    evaluate(config, progress=False, plots=False)
    good = (whole / "episodes.csv").read_text()
    cut = good[: good.index("\n", good.index("\n") + 1) + 40]  # header, a row, part of one
    cases = {"cut": (cut.encode(), "line 3: the row is cut short"),
             "foreign": (b"name,score\nx,1\n", "is not an episodes file"),
             "binary": (b"\xff\xfe\x00garbage", "is not a text CSV file"),
             "bad trial": (good.replace("\ndubins,0,", "\ndubins,zero,", 1).encode(),
                           "line 2: trial 'zero'")}
    for name, (content, message) in cases.items():
        folder = tmp_path / name.replace(" ", "_")
        folder.mkdir()
        (folder / "episodes.csv").write_bytes(content)
        with pytest.raises(CorruptResultsError, match=message) as info:
            evaluate(EvalConfig(**{**config.__dict__, "out": str(folder)}), progress=False,
                     plots=False)
        assert str(folder / "episodes.csv") in str(info.value), name
        assert (folder / "episodes.csv").read_bytes() == content, name
    cli = subprocess.run([sys.executable, "-m", "uav_coop_cli.main", "evaluate", "--policies",
                          "dubins", "--plant", "point_mass", "--trials", "2", "--seed", "3",
                          "--workers", "1", "--no-plots", "--out", str(tmp_path / "foreign")],
                         capture_output=True, text=True)
    assert cli.returncode != 0 and "Traceback" not in cli.stderr
    assert "is not an episodes file of uav-coop evaluate" in cli.stderr
