"""The benchmark scripts still run (they print figures; nothing here checks speed)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(script: str) -> str:
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / script), "--quick"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def test_bench_planners_runs():
    out = _run("bench_planners.py")
    assert "dubins-cpso-fast" in out and "pyswarms" in out


def test_bench_vecenv_runs():
    pytest.importorskip("stable_baselines3")
    out = _run("bench_vecenv.py")
    assert "CoopVecEnv" in out and "timesteps/s" in out


def test_bench_dubins_runs():
    assert "plan_cooperative" in _run("bench_dubins.py")


@pytest.mark.slow
@pytest.mark.parametrize("script", ["bench_plants.py", "bench_env.py"])
def test_slow_benchmarks_run(script):
    assert "/s" in _run(script)


def test_bench_memory_runs():
    pytest.importorskip("stable_baselines3")
    out = subprocess.run([sys.executable, "-m", "benchmarks.bench_memory", "--agents", "16",
                          "--steps", "20", "--trials", "2", "--pool", "4"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "CoopVecEnv, 16 agents" in out.stdout and "evaluate, 2 trials" in out.stdout


def test_bench_projection_runs():
    # Small: 64 agents, a few steps. The script itself checks that both projections agree.
    out = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_projection.py"),
                          "--agents", "64", "--steps", "20", "--repeats", "2", "--flush"],
                         capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "| 64 |" in out.stdout
