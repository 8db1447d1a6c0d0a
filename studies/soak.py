"""Soak: many episodes over every task and both plants with random and extreme (bang-bang)
actions, then a CoopVecEnv auto-resetting for millions of agent-steps; counts exceptions and
non-finite values, checks the envelope (``studies.flight_checks``) and tracks resident memory.

    python -m studies.soak --episodes 10000 --vec-agent-steps 10000000 --follower-episodes 1000

Episodes are cut at ``--max-cycles`` decision steps (the tasks fly up to 600 s; the point is
many resets, faults and disturbances, not long flights); faults strike in the first 90 s so
that they happen inside every cut episode. A second set of episodes is flown whole by the path
follower with random residual actions (``--follower-episodes``), so that arrivals,
collisions and misses happen too. Memory growth per 1,000 episodes is the slope of a
line fitted to the resident memory sampled after the warm-up (the first 10 % of episodes).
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
from studies.flight_checks import Envelope, FlightStats, actions, resident_mib
from uav_coop_env import uav_coop_v0
from uav_coop_env.tasks import task_names

PLANTS = ("point_mass", "six_dof")


def _growth_per(samples: list[tuple[float, float]], per: float) -> float:
    """Slope of resident MiB against the sampled count, times ``per`` (least squares)."""
    if len(samples) < 2:
        return 0.0
    x, y = np.array(samples).T
    return float(np.polyfit(x, y, 1)[0] * per)


def soak_episodes(episodes: int, max_cycles: int = 200, seed: int = 0,
                  progress: bool = True, follower: bool = False) -> dict[str, Any]:
    """``episodes`` episodes cycling over every task x plant; one env per pair, reused (as a
    trainer would), reset with a new seed each time.

    ``follower``: the actions are residuals on the path follower instead (residual mode, the
    same random / bang-bang actions at a fifth of the authority), so that teams fly their
    plans to the end: arrivals, collisions and misses happen, which random absolute actions
    from 20 km out never reach within an episode."""
    pairs = [(t, p) for t in task_names() for p in PLANTS]
    envs = {}
    mode_kwargs = ({"action_mode": "residual", "residual_scale": (0.2, 0.2)} if follower
                   else {})
    for task, plant in pairs:
        strike = {"fault_time_range_s": (2.0, 90.0)} if task.startswith("faults") else {}
        envs[task, plant] = uav_coop_v0.parallel_env(task=task, plant=plant,
                                                     max_cycles=max_cycles, **strike,
                                                     **mode_kwargs)
    stats, exceptions, memory = FlightStats(), [], []
    rng = np.random.default_rng(seed)
    warm = max(episodes // 10, 1)
    started = time.perf_counter()
    for k in tqdm(range(episodes), desc="soak", unit="ep", disable=not progress):
        task, plant = pairs[k % len(pairs)]
        env = envs[task, plant]
        mode = "bang-bang" if (k // len(pairs)) % 2 else "random"
        envelope = Envelope.of(env.unwrapped.config)
        try:
            obs, infos = env.reset(seed=seed * 1_000_003 + k)
            step = 0
            while env.agents:
                obs, rewards, _, _, infos = env.step(actions(env, rng, mode, step))
                stats.check_step(env, obs, rewards, infos, f"{task} {plant} ep {k} step {step}",
                                 envelope)
                step += 1
            metrics = env.unwrapped.episode_metrics
            floats = [v for v in metrics.values() if isinstance(v, float)]
            # NaN only where a metric is undefined (a UAV that never arrived); never inf.
            if any(np.isinf(v) for v in floats):
                stats.non_finite += 1
                stats.note(f"infinite metric in {task} {plant} ep {k}: {metrics}")
            stats.episodes += 1
        except Exception as exc:  # counted and reported
            exceptions.append(f"{task} {plant} ep {k}: {type(exc).__name__}: {exc}")
        if (k + 1) % 100 == 0 and k + 1 >= warm:
            memory.append((k + 1, resident_mib()))
    return {**asdict(stats), "exceptions": len(exceptions),
            "exception_messages": exceptions[:20], "wall_s": time.perf_counter() - started,
            "pairs": len(pairs), "rss_mib_after_warmup": memory[0][1] if memory else None,
            "rss_mib_end": memory[-1][1] if memory else None,
            "rss_growth_mib_per_1000_episodes": _growth_per(memory, 1000.0)}


def soak_vecenv(agent_steps: int, n_agents: int = 1024, seed: int = 0,
                progress: bool = True) -> dict[str, Any]:
    """A CoopVecEnv of ``n_agents`` (teams of 4, point mass, random task geometry) with
    random actions, auto-resetting, for ``agent_steps`` agent-steps."""
    from uav_coop_env.envs.vector import CoopVecEnv

    env = CoopVecEnv(n_teams=n_agents // 4, seed=seed, plant="point_mass", scenario="random",
                     turbulence="moderate", gust_rate_per_min=1.0)
    rng = np.random.default_rng(seed)
    obs = env.reset()
    steps = agent_steps // env.num_envs
    non_finite = episodes = 0
    memory, widths = [], []
    started = time.perf_counter()
    for k in tqdm(range(steps), desc="vecenv soak", unit="step", disable=not progress):
        obs, rewards, dones, _ = env.step(rng.uniform(-1, 1, (env.num_envs, 2))
                                          .astype(np.float32))
        if not (np.isfinite(obs).all() and np.isfinite(rewards).all()):
            non_finite += 1
        episodes += int(dones.sum())
        if (k + 1) % max(steps // 50, 1) == 0:
            memory.append((k + 1, resident_mib()))
            widths.append(env.core.table.n_samples)
    later = memory[len(memory) // 10:]
    # The reference table holds every team's paths sampled every ds metres up to the longest
    # plan drawn so far (plus an extension); a longer plan widens it for every row. Its
    # growth is bounded by the longest plan the scenario can give, and is reported apart.
    table = env.core.table
    column_mib = 4 * table.x.shape[0] * table.x.shape[1] * 8 / 2**20  # x, z, psi, kappa
    start_width = widths[len(widths) // 10] if widths else table.n_samples
    return {"agents": env.num_envs, "agent_steps": steps * env.num_envs,
            "agent_episodes_ended": episodes, "non_finite_steps": non_finite,
            "wall_s": time.perf_counter() - started,
            "rss_mib_after_warmup": later[0][1] if later else None,
            "rss_mib_end": memory[-1][1] if memory else None,
            "rss_growth_mib_per_million_agent_steps":
                _growth_per(later, 1e6 / env.num_envs),
            "reference_table_samples_after_warmup": start_width,
            "reference_table_samples_end": table.n_samples,
            "reference_table_growth_mib": (table.n_samples - start_width) * column_mib,
            "rss_growth_mib_besides_the_table": (
                (memory[-1][1] - later[0][1]) - (table.n_samples - start_width) * column_mib
                if later else None)}


def main() -> None:
    """Command line: run, print the figures, write them as JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--max-cycles", type=int, default=200)
    parser.add_argument("--follower-episodes", type=int, default=1000,
                        help="episodes flown whole by the path follower with random residuals")
    parser.add_argument("--vec-agent-steps", type=int, default=10_000_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", default="soak.json")
    args = parser.parse_args()
    result = {}
    if args.episodes:
        result["parallel_env"] = soak_episodes(args.episodes, args.max_cycles, args.seed)
    if args.follower_episodes:  # whole flights: up to the tasks' own time limit
        result["parallel_env_follower"] = soak_episodes(
            args.follower_episodes, 1200, args.seed + 1, follower=True)
    if args.vec_agent_steps:
        result["vecenv"] = soak_vecenv(args.vec_agent_steps, seed=args.seed)
    atomic_write_text(args.out, json.dumps(result, indent=2) + "\n")
    for part, figures in result.items():
        print(part)
        for key, value in figures.items():
            if key not in ("problems", "exception_messages"):
                print(f"  {key:>40}: {value}")
        for problem in figures.get("problems", []) + figures.get("exception_messages", []):
            print("    ", problem[:300])


if __name__ == "__main__":
    main()
