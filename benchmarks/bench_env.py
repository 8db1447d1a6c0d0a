"""ParallelEnv speed: env-steps per second with random actions, and reset time (one thread).

Run: python benchmarks/bench_env.py [--quick]

Targets: point-mass >= 10,000 env-steps/s, 6-DOF (RK4, Heun's method: ``six_dof_heun``,
two-step Adams-Bashforth: ``six_dof_ab2``, RK4 in SIMD lanes: ``six_dof_lanes``)
>= 2,500 env-steps/s (N = 4), reset
including planning <= 5 ms at N = 4 and <= 20 ms at N = 16. PettingZoo's
``performance_benchmark`` runs too, and MPE2's ``simple_spread`` (N = 4, continuous) beside
it when ``mpe2`` is installed.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import statistics
import time

from uav_coop_env import uav_coop_v0
from uav_coop_env.plants import PLANTS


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


def reset_ms(env, repeats: int = 20, rounds: int = 1) -> float:
    """Median over ``rounds`` of the mean time of ``repeats`` resets (new seeds), ms."""
    env.reset(seed=0)
    times = []
    for r in range(rounds):
        t0 = time.perf_counter()
        for k in range(repeats):
            env.reset(seed=1000 + r * repeats + k)
        times.append((time.perf_counter() - t0) / repeats * 1e3)
    return float(statistics.median(times))


#: Reset with its plan, 6-DOF: (task, resets per round, target ms).
RESET_CASES = (("random-v0", 60, 5.0), ("crowded-n16-v0", 20, 20.0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    seconds = 1.0 if args.quick else 5.0
    targets = {"point_mass": 10_000, "six_dof": 2_500, "six_dof_heun": 2_500,
               "six_dof_ab2": 2_500, "six_dof_lanes": 2_500}
    for plant in (p for p in targets if p in PLANTS):  # the package measured may predate one
        env = uav_coop_v0.parallel_env(plant=plant)
        rate = steps_per_second(env, seconds)
        print(f"uav_coop_v0 {plant:13s} N=4: {rate:8,.0f} env-steps/s "
              f"(target {targets[plant]:,}: {rate / targets[plant]:.2f}x); "
              f"reset {reset_ms(env):.1f} ms (target 20 ms)")
        from pettingzoo.test import performance_benchmark

        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            performance_benchmark(uav_coop_v0.env(plant=plant))
        print("  pettingzoo performance_benchmark (AEC):", " ".join(buf.getvalue().split()))
    for task, repeats, target in RESET_CASES:
        env = uav_coop_v0.parallel_env(task=task, plant="six_dof")
        ms = reset_ms(env, repeats if not args.quick else 5, rounds=3)
        print(f"reset incl. plan, {task} (N = {env.config.n_uavs}, 6-DOF), median of 3 "
              f"rounds: {ms:.1f} ms (target {target:g} ms)")
    spread = simple_spread_module()
    if spread is None:
        print("MPE2 simple_spread: mpe2 not installed")
    else:
        env = spread.parallel_env(N=4, continuous_actions=True)
        print(f"MPE2 {spread.__name__.rsplit('.', 1)[-1]} N=4: "
              f"{steps_per_second(env, seconds):8,.0f} env-steps/s")


def simple_spread_module():
    """MPE2's ``simple_spread`` module under whatever version suffix the installed mpe2 uses
    (``simple_spread_v3`` up to mpe2 1.1, ``simple_spread_v4`` from 1.2), or None."""
    import importlib
    import pkgutil

    try:
        import mpe2
    except ImportError:
        return None
    names = [m.name for m in pkgutil.iter_modules(mpe2.__path__)
             if m.name.startswith("simple_spread_v") and m.name[len("simple_spread_v"):].isdigit()]
    if not names:
        return None
    newest = max(names, key=lambda n: int(n[len("simple_spread_v"):]))
    return importlib.import_module(f"mpe2.{newest}")


if __name__ == "__main__":
    main()
