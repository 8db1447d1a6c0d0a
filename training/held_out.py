"""Held-out evaluation of a learned policy during training: one batched episode per team.

A ``CoopVecEnv`` of E teams with fresh plans (no pool) seeded ``seed + k`` flies every team
once with the deterministic policy; each team's ``team_metrics`` (``CoopCore.online_metrics``)
are collected when it first ends. Seeds ``seed + k`` give the same trials as
``uav_coop_v0`` reset with those seeds, so these figures are reproducible with the harness.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uav_coop_env.envs.vector import CoopVecEnv

SUMMARY_KEYS = ("success_rate", "all_arrived_rate", "spread_median_s", "spread_max_s",
                "heading_median_deg", "heading_max_deg", "max_dn_median", "max_dn_max",
                "min_separation_m", "mean_return")


def evaluate_policy_batched(model: Any, env_kwargs: dict[str, Any], episodes: int,
                            seed: int) -> dict[str, float]:
    """Fly ``episodes`` held-out episodes at once; returns the summary of ``SUMMARY_KEYS``.

    Args:
        model: anything with SB3's ``predict(obs, deterministic=True)``.
        env_kwargs: ``EnvConfig`` keywords (plant, scenario, action_mode).
        episodes: number of teams (one episode each).
        seed: first seed.
    """
    env = CoopVecEnv(n_teams=episodes, seed=seed, plan_pool=0, **env_kwargs)
    n = env.n_agents
    obs = env.reset()
    metrics: dict[int, dict[str, float]] = {}
    returns = np.zeros(episodes)
    while len(metrics) < episodes:
        actions, _ = model.predict(obs, deterministic=True)
        step_obs, rewards, _, infos = env.step(np.asarray(actions))
        obs = np.asarray(step_obs)
        for b in range(episodes):
            if b not in metrics:
                returns[b] += float(rewards[b * n:(b + 1) * n].sum())
                if "team_metrics" in infos[b * n]:
                    metrics[b] = infos[b * n]["team_metrics"]
    rows = [metrics[b] for b in range(episodes)]

    def col(key: str) -> np.ndarray:
        # None: undefined (a UAV never arrived), which counts as infinitely bad below.
        return np.array([np.nan if r[key] is None else float(r[key]) for r in rows])

    spread = np.nan_to_num(col("arrival_time_spread_s"), nan=np.inf)
    heading = np.nan_to_num(col("max_terminal_heading_error_deg"), nan=np.inf)
    return {
        "success_rate": float(col("success").mean()),
        "all_arrived_rate": float(col("all_arrived").mean()),
        "spread_median_s": float(np.median(spread)),
        "spread_max_s": float(spread.max()),
        "heading_median_deg": float(np.median(heading)),
        "heading_max_deg": float(heading.max()),
        "max_dn_median": float(np.median(col("max_command_overload_change"))),
        "max_dn_max": float(col("max_command_overload_change").max()),
        "min_separation_m": float(col("min_separation_m").min()),
        "mean_return": float(returns.mean() / n),
    }
