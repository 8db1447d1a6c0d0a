"""VecEnv speed: agent-steps per second with random actions (point-mass plant, one process).

Run: python benchmarks/bench_vecenv.py [--quick]

Compares, at B*N = 4, 256 and 4096 agents (N = 4):
- ``CoopVecEnv`` (plan pool of 256 geometries, team auto-reset);
- the same env through SuperSuit (``black_death_v3`` + ``pettingzoo_env_to_vec_env_v1`` +
  ``concat_vec_envs_v1``), when supersuit is installed;
- a plain loop over B ParallelEnvs (dict actions), the baseline every user can write.
Then SB3 PPO's end-to-end training throughput (timesteps per second) on ``CoopVecEnv``.

Targets: >= 1,000,000 agent-steps/s at 4096 agents and >= 20x SuperSuit's.
"""

from __future__ import annotations

import argparse
import time
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

from uav_coop_env import uav_coop_v0
from uav_coop_env.envs.vector import CoopVecEnv
from uav_coop_env.sim.plan_pool import PlanPool
from uav_coop_env.tasks import make_config

KWARGS = {"scenario": "random", "plant": "point_mass"}


def rate_vec(env, seconds: float, min_steps: int = 3) -> float:
    """Agent-steps/s of an SB3-style VecEnv under random actions."""
    env.reset()
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, (16, env.num_envs, 2)).astype(np.float32)
    for k in range(3):  # warm-up (numba compilation, caches)
        env.step(pool[k])
    steps, t0 = 0, time.perf_counter()
    while steps < min_steps or time.perf_counter() - t0 < seconds:
        env.step(pool[steps % 16])
        steps += 1
    return steps * env.num_envs / (time.perf_counter() - t0)


def rate_parallel_loop(teams: int, seconds: float, min_steps: int = 3) -> float:
    """Agent-steps/s of a Python loop over ``teams`` ParallelEnvs."""
    envs = [uav_coop_v0.parallel_env(**KWARGS) for _ in range(teams)]
    for k, e in enumerate(envs):
        e.reset(seed=k)
    rng = np.random.default_rng(0)
    pool = rng.uniform(-1, 1, (16, 4, 2)).astype(np.float32)
    agent_steps, steps, t0 = 0, 0, time.perf_counter()
    while steps < min_steps or time.perf_counter() - t0 < seconds:
        for e in envs:
            if not e.agents:
                e.reset()
            a = pool[steps % 16]
            e.step({ag: a[i] for i, ag in enumerate(e.possible_agents) if ag in e.agents})
            agent_steps += 4
        steps += 1
    return agent_steps / (time.perf_counter() - t0)


def ppo_throughput(timesteps: int) -> float:
    """SB3 PPO timesteps per second on CoopVecEnv (16 teams = 64 sub-envs, torch 1 thread)."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    env = CoopVecEnv(n_teams=16, seed=0, plan_pool=64, action_mode="residual", **KWARGS)
    model = PPO("MlpPolicy", env, n_steps=256, batch_size=2048, n_epochs=5, seed=0,
                device="cpu", policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}})
    t0 = time.perf_counter()
    model.learn(timesteps)
    return model.num_timesteps / (time.perf_counter() - t0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    seconds = 0.5 if args.quick else 3.0
    sizes = (4, 256) if args.quick else (4, 256, 4096)
    make_supersuit_vec_env: Callable[..., Any] | None
    try:
        from training.supersuit_route import make_supersuit_vec_env
    except ImportError:
        make_supersuit_vec_env = None
    print("agents | CoopVecEnv | SuperSuit concat | ParallelEnv loop | vs SuperSuit")
    for agents in sizes:
        teams = agents // 4
        pool = PlanPool.build(make_config(**KWARGS), min(256, 4 * teams),
                              np.random.default_rng(0))
        vec = rate_vec(CoopVecEnv(n_teams=teams, seed=0, plan_pool=pool, **KWARGS), seconds)
        ss = float("nan")
        if make_supersuit_vec_env is not None:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ss = rate_vec(make_supersuit_vec_env(teams, **KWARGS), seconds)
        loop = rate_parallel_loop(teams, seconds)
        print(f"{agents:6d} | {vec:12,.0f} /s | {ss:12,.0f} /s | {loop:12,.0f} /s | "
              f"{vec / ss:6.1f}x", flush=True)
    if agents >= 4096:
        print(f"target >= 1,000,000 agent-steps/s at 4096: {vec / 1e6:.2f}x")
    tps = ppo_throughput(16_384 if args.quick else 163_840)
    print(f"SB3 PPO on CoopVecEnv (64 sub-envs, n_steps 256, 5 epochs): {tps:,.0f} timesteps/s")


if __name__ == "__main__":
    main()
