"""The peers benchmark (``pip install -e ".[bench]"``; CI runs this in its own venv): MPE2's
``simple_spread`` is found under the installed version's name, and every row of
``benchmarks/bench_peers.py`` prints both figures and their ratio (no "not installed")."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"


def test_simple_spread_is_found_under_the_installed_name():
    sys.path.insert(0, str(BENCHMARKS))
    from bench_env import simple_spread_module

    module = simple_spread_module()
    assert module is not None
    assert re.fullmatch(r"mpe2\.simple_spread_v\d+", module.__name__)
    env = module.parallel_env(N=4, continuous_actions=True)
    env.reset(seed=0)
    assert len(env.agents) == 4


def test_every_row_has_ours_the_peer_and_the_ratio():
    out = subprocess.run([sys.executable, str(BENCHMARKS / "bench_peers.py"), "--repeats", "1",
                          "--seconds", "0.05"], capture_output=True, text=True, check=True,
                         timeout=600).stdout
    rows = [line for line in out.splitlines() if line.startswith("| ") and "---" not in line
            and not line.startswith("| what")]
    assert len(rows) == 8, out
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert "not installed" not in row, row
        ours, peer, ratio = (float(cells[k].rstrip("x").replace(",", "")) for k in (1, 3, 4))
        assert ours > 0 and peer > 0
        assert abs(ratio - ours / peer) <= 0.01 * ratio + 0.005, row
