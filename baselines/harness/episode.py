"""One episode of one policy, and the row of metrics the harness records for it."""

from __future__ import annotations

import math
import time
from typing import Any

from baselines.registry import make_policy
from uav_coop_env.envs.parallel import raw_env
from uav_coop_env.sim.metrics import fraction_of_steps_at

METRICS = ("arrival_time_spread_s", "max_terminal_heading_error_deg",
           "max_command_overload_change", "mean_path_length_m", "min_separation_m",
           "terminal_miss_distance_m", "all_arrived", "success")
#: How often a limit decided the command (``metrics.fraction_of_steps_at``): the policy's own
#: rate limit (empty for a policy without one) and the overload limit n_max.
LIMIT_COLUMNS = ("rate_limit", "rate_limit_binding_fraction", "saturated_fraction")


def run_episode(policy_name: str, scenario: str | None, plant: str | None, seed: int,
                env_kwargs: dict[str, Any] | None = None) -> tuple[dict, Any]:
    """Fly one episode; returns (row without the run fields, the env after the episode).

    ``env_kwargs`` (any ``EnvConfig`` keyword, ``task`` included) go to the env beside the
    policy's own; ``scenario`` and ``plant`` (None: left to ``env_kwargs`` or the
    defaults) are two of them."""
    policy = make_policy(policy_name)
    given = {k: v for k, v in (("scenario", scenario), ("plant", plant)) if v is not None}
    kwargs = {**getattr(policy, "env_kwargs", {"action_mode": "absolute"}), **given,
              **(env_kwargs or {})}
    env = raw_env(**kwargs)
    obs, _ = env.reset(seed=seed)
    policy.reset(env, seed)
    compute, steps = 0.0, 0
    while env.agents:
        t0 = time.perf_counter()
        actions = policy.act(obs, env)
        compute += time.perf_counter() - t0
        obs, *_ = env.step(actions)
        steps += 1
    metrics = env.unwrapped.episode_metrics
    scen, bias = env.unwrapped.scenario, env.unwrapped.overload_bias
    traj = env.unwrapped.trajectory
    limit = getattr(policy, "overload_change_limit", None)
    row = {"wind_speed_mps": scen.wind_speed_mps, "wind_direction_deg": scen.wind_direction_deg,
           "bias_min": float(bias.min()), "bias_max": float(bias.max()),
           **{k: metrics[k] for k in METRICS},
           "rate_limit": math.nan if limit is None else float(limit),
           "rate_limit_binding_fraction": (math.nan if limit is None else
                                           fraction_of_steps_at(traj, overload_change_limit=limit)),
           "saturated_fraction": fraction_of_steps_at(
               traj, max_overload=env.unwrapped.team.limits.max_overload),
           "decision_ms": 1e3 * compute / max(steps, 1), "steps": steps}
    return row, env
