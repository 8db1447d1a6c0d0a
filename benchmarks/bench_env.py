"""ParallelEnv speed: env-steps per second with random actions, and reset time (one thread).

Run: python benchmarks/bench_env.py [--quick]

Targets: point-mass >= 10,000 env-steps/s, 6-DOF >= 2,500 env-steps/s (N = 4),
reset including planning <= 20 ms. PettingZoo's ``performance_benchmark`` runs too, and
MPE2's ``simple_spread`` (N = 4, continuous) beside it when ``mpe2`` is installed.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import time

from uav_coop_env import uav_coop_v0


def steps_per_second(env, seconds: float) -> float:
    """Env-steps per second of a random-action loop, resetting when the episode ends."""
    env.reset(seed=0)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(i)
    pool = [{a: env.action_space(a).sample() for a in env.possible_agents} for _ in range(64)]
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if not env.agents:
            env.reset()
        actions = pool[steps % 64]
        env.step({a: actions[a] for a in env.agents})
        steps += 1
    return steps / (time.perf_counter() - t0)


def reset_ms(env, repeats: int = 20) -> float:
    env.reset(seed=0)
    t0 = time.perf_counter()
    for k in range(repeats):
        env.reset(seed=k)
    return (time.perf_counter() - t0) / repeats * 1e3


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    seconds = 1.0 if args.quick else 5.0
    targets = {"point_mass": 10_000, "six_dof": 2_500}
    for plant in ("point_mass", "six_dof"):
        env = uav_coop_v0.parallel_env(plant=plant)
        rate = steps_per_second(env, seconds)
        print(f"uav_coop_v0 {plant:10s} N=4: {rate:8,.0f} env-steps/s "
              f"(target {targets[plant]:,}: {rate / targets[plant]:.2f}x); "
              f"reset {reset_ms(env):.1f} ms (target 20 ms)")
        from pettingzoo.test import performance_benchmark

        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            performance_benchmark(uav_coop_v0.env(plant=plant))
        print("  pettingzoo performance_benchmark (AEC):", " ".join(buf.getvalue().split()))
    try:
        from mpe2 import simple_spread_v3
    except ImportError:
        print("MPE2 simple_spread: mpe2 not installed (measured here before: ~2,500 env-steps/s)")
    else:
        env = simple_spread_v3.parallel_env(N=4, continuous_actions=True)
        print(f"MPE2 simple_spread N=4: {steps_per_second(env, seconds):8,.0f} env-steps/s")


if __name__ == "__main__":
    main()
