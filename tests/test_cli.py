"""The ``uav-coop`` command line, run as a user runs it (a subprocess)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

from uav_coop_env import __version__


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uav_coop_cli.main", *args], capture_output=True,
                          text=True, timeout=120)


def test_version():
    out = _run("--version")
    assert out.returncode == 0
    assert out.stdout.strip() == f"uav-coop {__version__}"


def test_console_script_is_installed():
    exe = shutil.which("uav-coop", path=str(__import__("pathlib").Path(sys.executable).parent))
    assert exe is not None, "pip install -e . should put uav-coop beside the interpreter"
    assert subprocess.run([exe, "--version"], capture_output=True, timeout=60).returncode == 0


def test_plan_paper_prints_writes_json_and_plot(tmp_path):
    png, js = tmp_path / "plan.png", tmp_path / "out" / "plan.json"
    out = _run("plan", "--scenario", "paper", "--plot", str(png), "--json", str(js))
    assert out.returncode == 0, out.stderr
    assert "length spread" in out.stdout and "Table 2" in out.stdout
    data = json.loads(js.read_text())
    lengths = [u["length_m"] for u in data["uavs"]]
    assert len(lengths) == 4
    assert max(lengths) - min(lengths) < 1.0
    assert data["length_spread_m"] == pytest.approx(max(lengths) - min(lengths), abs=1e-9)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob("**/*.tmp"))  # atomic writes leave no temporaries


def test_plan_random_and_bad_arguments():
    out = _run("plan", "--scenario", "random", "--n-uavs", "6", "--seed", "3", "--no-refine")
    assert out.returncode == 0, out.stderr
    assert "6 UAVs" in out.stdout
    bad = _run("plan", "--terminal-radius-m", "-5")
    assert bad.returncode != 0 and "terminal_radius_m" in bad.stderr
    bad = _run("plan", "--scenario", "nowhere")
    assert bad.returncode != 0 and "invalid choice" in bad.stderr
