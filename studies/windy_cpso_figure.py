"""Why Dubins-CPSO once missed its slots under moderate turbulence, and what fixed it.

The set-up (random starts, wind 0-10 m/s, moderate Dryden turbulence, one 1-cosine gust a
minute, 6-DOF) flown by Dubins-CPSO as of commit 6a2ebea, before three changes to it and
the planner, and as it is now on the ``windy`` task (its 1300 m smallest radius):

1. the planner refuses arcs the vehicle cannot fly in the strongest wind (the old default
   radius, Table 2's 1000 m on a 2 km ring, needs n = V^2 / (g R) = 1.02 > n_max = 1 at
   V0 even in still air, more with a tailwind: the UAV saturates on the arc, slides
   outward and must recover near the slot, where turbulence leaves no margin; hence
   misses at every wind speed, not only strong ones);
2. the waypoint schedule ends every path at the common planned arrival;
3. the terminal phase starts by straight-line distance to the slot, so a UAV pushed off its
   path (a gust near the end) still turns for the slot.

One command (run from the repository root; needs the git history for the old commit):

    python studies/windy_cpso_figure.py           # about 10 minutes on 2 cores

writes ``docs/results/windy_cpso/arrivals.csv`` (every trial of both versions) and
``arrivals.png``: each trial's worst closest approach to a slot against its wind speed, with
the 100 m capture radius.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "results" / "windy_cpso"
OLD_COMMIT = "6a2ebea"
SEED, TRIALS = 7_000_000, 30
AIR = {"scenario": "random", "plant": "six_dof", "wind_max_mps": 10.0,
       "turbulence": "moderate", "gust_rate_per_min": 1.0}


def fly(version: str) -> list[dict]:
    """Fly the trials with the code on ``sys.path`` (the old commit's or today's)."""
    import uav_coop_env
    from uav_coop_env import uav_coop_v0

    here = Path(uav_coop_env.__file__).resolve().parent.parent
    if here != Path.cwd().resolve():
        raise RuntimeError(f"flying the {version!r} code needs its checkout first on the "
                           f"path; got the package from {here}")
    if version == "old":
        from baselines.harness.monte_carlo import make_policy
        kwargs = dict(AIR)
    else:
        from baselines.registry import make_policy
        kwargs = {"task": "windy", "plant": "six_dof"}  # the same air mass, 1300 m arcs
    rows = []
    for k in range(TRIALS):
        policy = make_policy("dubins-cpso")
        env = uav_coop_v0.parallel_env(**kwargs, **getattr(policy, "env_kwargs", {}))
        obs, _ = env.reset(seed=SEED + k)
        policy.reset(env, SEED + k)
        while env.agents:
            obs, *_ = env.step(policy.act(obs, env))
        m = env.unwrapped.episode_metrics
        rows.append({"version": version, "trial": k,
                     "wind_speed_mps": env.unwrapped.scenario.wind_speed_mps,
                     "miss_m": float(m["terminal_miss_distance_m"]),
                     "all_arrived": bool(m["all_arrived"])})
    return rows


def _old_rows() -> list[dict]:
    """Run ``fly("old")`` in a checkout of the old commit, in a fresh interpreter."""
    with tempfile.TemporaryDirectory() as tmp:
        tree = Path(tmp) / "old"
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree),
                        OLD_COMMIT], check=True, capture_output=True)
        try:
            out = subprocess.run(
                [sys.executable, str(Path(__file__).resolve()), "--fly", "old"],
                cwd=tree, check=True, capture_output=True, text=True,
                env={**os.environ, "PYTHONPATH": str(tree)}).stdout
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force",
                            str(tree)], check=True)
    return json.loads(out.strip().splitlines()[-1])


def plot(rows: list[dict], path: Path) -> None:
    """Worst closest approach per trial against wind speed, both versions."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.8))
    for version, colour, label in (("old", "tab:red", f"Dubins-CPSO at {OLD_COMMIT}"),
                                   ("now", "tab:blue", "Dubins-CPSO now, windy task")):
        sel = [r for r in rows if r["version"] == version]
        missed = sum(not r["all_arrived"] for r in sel)
        ax.scatter([r["wind_speed_mps"] for r in sel], [r["miss_m"] for r in sel], s=18,
                   color=colour, label=f"{label}: {missed}/{len(sel)} trials with a UAV "
                                       f"not arrived")
    ax.axhline(100.0, color="k", lw=0.8, ls="--")
    ax.text(0.2, 110.0, "capture radius 100 m", fontsize=8)
    ax.set_yscale("log")
    ax.set_ylim(10.0, 3.0 * max(r["miss_m"] for r in rows))
    ax.set_xlabel("wind speed (m/s)")
    ax.set_ylabel("worst closest approach to a slot (m)")
    ax.set_title("Moderate turbulence, gusts 1/min, 6-DOF: 30 random trials each")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.18), ncol=1)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fly", choices=("old", "now"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.fly:  # the worker mode: print the rows as JSON on the last line
        sys.path.insert(0, str(Path.cwd()))
        print(json.dumps(fly(args.fly)))
        return 0
    sys.path.insert(0, str(ROOT))
    from baselines.results_io import atomic_write_text

    os.chdir(ROOT)
    rows = _old_rows() + fly("now")
    OUT.mkdir(parents=True, exist_ok=True)
    lines = [",".join(rows[0])] + [",".join(str(v) for v in r.values()) for r in rows]
    atomic_write_text(OUT / "arrivals.csv", "\n".join(lines) + "\n")
    plot(rows, OUT / "arrivals.png")
    for version in ("old", "now"):
        sel = [r for r in rows if r["version"] == version]
        print(version, f"{sum(r['all_arrived'] for r in sel)}/{len(sel)} all arrived")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
