"""Extremes sweep: randomized episodes with every fault and disturbance option at the ends of
its range; every step must stay finite and inside the vehicle's envelope
(``studies.flight_checks``).

Each episode draws, independently: the plant; turbulence none or severe; gusts 0 or 60 per
minute; wind up to 0 or 30 m/s (the latter with the 1,800 m arcs it needs, which the
configuration demands); an actuator bias of 0-5 %, +-20 % or +-50 % (the allowed ends); a
fault none, degraded to 5 % authority with a +-50 % bias jump, or a lost UAV, striking in the
first minute; comms delayed 0 or 100 steps and dropped with probability 0 or 0.99; a decision
step of 0.5 or 5 s; 4 or 16 UAVs; random or bang-bang actions.

    python -m studies.extremes --episodes 1000        # figures printed and written as JSON

Options beyond their ends are refused when the environment is built (the tests check each).
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import asdict
from typing import Any

import numpy as np
from tqdm import tqdm

from baselines.results_io import atomic_write_text
from studies.flight_checks import Envelope, FlightStats, actions
from uav_coop_env import uav_coop_v0

BIASES = ((0.0, 0.05), (0.2, 0.2), (-0.2, -0.2), (0.5, 0.5), (-0.5, -0.5))


def draw_options(rng: np.random.Generator, max_cycles: int) -> dict[str, Any]:
    """One episode's environment keywords, each option at an end of its range."""
    kw: dict[str, Any] = {
        "scenario": "random", "plant": str(rng.choice(["point_mass", "six_dof"])),
        "turbulence": str(rng.choice(["none", "severe"])),
        "gust_rate_per_min": float(rng.choice([0.0, 60.0])),
        "bias_range": BIASES[int(rng.integers(len(BIASES)))],
        "fault": str(rng.choice(["none", "degraded", "lost"])),
        "fault_time_range_s": (0.0, 60.0), "fault_authority": 0.05,
        "fault_bias": float(rng.choice([-0.5, 0.5])),
        "comms_delay_steps": int(rng.choice([0, 100])),
        "comms_drop_prob": float(rng.choice([0.0, 0.99])),
        "dt": float(rng.choice([0.5, 5.0])), "n_uavs": int(rng.choice([4, 16])),
        "max_cycles": max_cycles}
    if rng.random() < 0.5:
        kw.update(wind_max_mps=30.0, planner={"min_turn_radius_m": 1800.0})
    else:
        kw["wind_max_mps"] = 0.0
    if kw["dt"] == 5.0:
        kw["max_cycles"] = max(1, max_cycles // 10)  # the same flight time
    return kw


def run_episode(kw: dict[str, Any], seed: int, mode: str, stats: FlightStats) -> None:
    """Fly one episode, checking every step into ``stats``."""
    env = uav_coop_v0.parallel_env(**kw)
    envelope = Envelope.of(env.unwrapped.config)
    rng = np.random.default_rng(seed)
    obs, infos = env.reset(seed=seed)
    step = 0
    while env.agents:
        obs, rewards, _, _, infos = env.step(actions(env, rng, mode, step))
        stats.check_step(env, obs, rewards, infos, f"seed {seed} step {step} {kw}", envelope)
        step += 1
    stats.episodes += 1


def sweep(episodes: int, seed: int = 0, max_cycles: int = 600,
          progress: bool = True) -> dict[str, Any]:
    """Run the sweep; returns the figures (exceptions counted, not raised)."""
    rng = np.random.default_rng(seed)
    stats, exceptions, started = FlightStats(), [], time.perf_counter()
    for k in tqdm(range(episodes), desc="extremes", unit="ep", disable=not progress):
        kw = draw_options(rng, max_cycles)
        mode = "bang-bang" if k % 2 else "random"
        try:
            run_episode(kw, seed * 1_000_003 + k, mode, stats)
        except Exception as exc:  # counted and reported: the sweep's point is to find them
            exceptions.append(f"episode {k} {kw}: {type(exc).__name__}: {exc}")
    out = asdict(stats)
    out.update(exceptions=len(exceptions), exception_messages=exceptions[:20],
               wall_s=time.perf_counter() - started, envelope=asdict(Envelope.of(
                   uav_coop_v0.parallel_env().unwrapped.config)))
    return out


def main() -> None:
    """Command line: run, print the figures, write them as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-cycles", type=int, default=600,
                        help="decision steps per episode at dt = 0.5 s (300 s of flight)")
    parser.add_argument("--out", default="extremes.json")
    args = parser.parse_args()
    result = sweep(args.episodes, args.seed, args.max_cycles)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")
    keys = ("episodes", "steps", "exceptions", "non_finite", "outside_envelope",
            "min_airspeed", "max_airspeed", "max_abs_overload", "max_altitude_error", "wall_s")
    for key in keys:
        print(f"{key:>20}: {result[key]}")
    for problem in result["problems"] + result["exception_messages"]:
        print("  ", problem[:300])


if __name__ == "__main__":
    main()
