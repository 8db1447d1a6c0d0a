"""Env-steps per second through each training library's own PettingZoo route, beside the
bare ParallelEnv in the same process (point mass, N = 4, one thread).

Run it in the venv of the library to measure (``docs/libraries.md`` gives the installs); the
routes whose library is not installed are reported as such:

    python benchmarks/bench_libraries.py [--seconds 10]

- ``bare``: ``uav_coop_v0.parallel_env`` stepped with random actions;
- ``torchrl rollout``: TorchRL's ``PettingZooWrapper`` (mask on, ``done_on_any=False``),
  random actions through ``env.rollout``;
- ``torchrl mappo``: frames per second of ``examples/torchrl_mappo.py`` training
  (collection and PPO updates);
- ``rllib ppo``: env steps sampled per second of wall time over ``algo.train()`` with one
  env runner (``examples/rllib_ppo.py``, shared policy; sampling and updates).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

from uav_coop_env import uav_coop_v0

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
ENV = {"plant": "point_mass", "max_cycles": 200}


def bare(seconds: float) -> float:
    env = uav_coop_v0.parallel_env(**ENV)
    env.reset(seed=0)
    for i, a in enumerate(env.possible_agents):
        env.action_space(a).seed(i)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        if not env.agents:
            env.reset()
        env.step({a: env.action_space(a).sample() for a in env.agents})
        steps += 1
    return steps / (time.perf_counter() - t0)


def torchrl_rollout(seconds: float) -> float:
    import torchrl_mappo

    env = torchrl_mappo.make_env(0, **ENV)
    env.rollout(10)  # warm
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        steps += len(env.rollout(200, break_when_any_done=True))
    return steps / (time.perf_counter() - t0)


def torchrl_mappo_fps(seconds: float) -> float:
    import torchrl_mappo

    iterations = max(1, int(seconds // 4))
    t0 = time.perf_counter()
    history, _ = torchrl_mappo.train("mappo", iterations=iterations, frames_per_batch=1024,
                                     epochs=2, minibatch_size=512, **ENV)
    return sum(h["frames"] for h in history) / (time.perf_counter() - t0)


def rllib_ppo(seconds: float) -> float:
    import ray
    import rllib_ppo

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        algo = rllib_ppo.build_config("shared", num_env_runners=1, env_kwargs=ENV,
                                      train_batch_size=2000).build_algo()
        algo.train()  # warm
        start = algo.train()["env_runners"]["num_env_steps_sampled_lifetime"]
        t0, sampled = time.perf_counter(), start
        while time.perf_counter() - t0 < seconds:
            sampled = algo.train()["env_runners"]["num_env_steps_sampled_lifetime"]
        rate = (sampled - start) / (time.perf_counter() - t0)
        algo.stop()
    finally:
        ray.shutdown()
    return rate


ROUTES = (("bare", None, bare), ("torchrl rollout", "torchrl", torchrl_rollout),
          ("torchrl mappo (frames/s, training)", "torchrl", torchrl_mappo_fps),
          ("rllib ppo (env-steps/s, training)", "ray", rllib_ppo))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    sys.path.insert(0, str(EXAMPLES))
    for name, module, fn in ROUTES:
        if module is not None and importlib.util.find_spec(module) is None:
            print(f"{name:40s} {module} not installed in this venv")
            continue
        print(f"{name:40s} {fn(args.seconds):10,.0f} env-steps/s")


if __name__ == "__main__":
    main()
