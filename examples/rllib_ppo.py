r"""PPO on uav_coop_env with RLlib (``pip install -e ".[rllib]"``), on a machine or a cluster.

RLlib's ``ParallelPettingZooEnv`` takes the ParallelEnv as it is. Two set-ups:

- ``--policies shared`` (default): one policy for every UAV (parameter sharing: the UAVs
  are interchangeable, and every step of every UAV trains the same network);
- ``--policies per-agent``: one policy per UAV (``uav_0`` ... ``uav_{N-1}``), mapped by
  agent id, the multi-agent form for heterogeneous teams.

UAVs leave the episode when they arrive (their own ``terminated``); RLlib stops asking them
for actions and the episode ends when the last one is done.

To scale out, change three settings (the rest is the same on a laptop and on a cluster):

    ray start --head              # on the head node; the other nodes join it
    python examples/rllib_ppo.py --address auto --num-env-runners 16 \
        --num-envs-per-env-runner 4 --iterations 200

``--address`` goes to ``ray.init(address=...)`` ("auto": the running cluster; none: a
local Ray started for this run), ``--num-env-runners`` is how many rollout workers (one CPU
each) and ``--num-envs-per-env-runner`` how many envs each steps in a batch.
"""

from __future__ import annotations

import argparse
from typing import Any

from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.env.wrappers.pettingzoo_env import ParallelPettingZooEnv
from ray.tune.registry import register_env

from uav_coop_env import uav_coop_v0

ENV_NAME = "uav_coop_v0"


def build_config(policies: str = "shared", num_env_runners: int = 1,
                 num_envs_per_env_runner: int = 1, env_kwargs: dict[str, Any] | None = None,
                 train_batch_size: int = 4000, seed: int = 0) -> PPOConfig:
    """The PPO configuration: ``policies`` "shared" or "per-agent" (module docstring);
    ``env_kwargs`` go to ``uav_coop_v0.parallel_env`` (e.g. ``{"task": "windy"}``)."""
    env_kwargs = dict(env_kwargs or {})
    # A closure, not a module-level function: Ray ships it to the env runners by value, so
    # they need not import this script.
    register_env(ENV_NAME, lambda config: ParallelPettingZooEnv(uav_coop_v0.parallel_env(**config)))
    agents = uav_coop_v0.parallel_env(**env_kwargs).possible_agents
    if policies == "shared":
        names, mapping = {"shared"}, (lambda agent_id, episode, **kwargs: "shared")
    elif policies == "per-agent":
        names, mapping = set(agents), (lambda agent_id, episode, **kwargs: agent_id)
    else:
        raise ValueError(f"policies must be 'shared' or 'per-agent'; got {policies!r}")
    return (PPOConfig()
            .environment(ENV_NAME, env_config=env_kwargs)
            .env_runners(num_env_runners=num_env_runners,
                         num_envs_per_env_runner=num_envs_per_env_runner)
            .multi_agent(policies=names, policy_mapping_fn=mapping)
            .training(train_batch_size_per_learner=train_batch_size,
                      minibatch_size=min(512, train_batch_size),
                      num_epochs=4, lr=3e-4, gamma=0.99)
            .debugging(seed=seed))


def main() -> None:
    """Command line (module docstring)."""
    import ray

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policies", choices=("shared", "per-agent"), default="shared")
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--address", default=None, help="ray.init(address=...): 'auto' or "
                        "host:port of a running cluster; default: a local Ray")
    parser.add_argument("--num-env-runners", type=int, default=1)
    parser.add_argument("--num-envs-per-env-runner", type=int, default=1)
    parser.add_argument("--task", default=None)
    parser.add_argument("--plant", default="point_mass")
    args = parser.parse_args()
    ray.init(address=args.address)
    env_kwargs = {"plant": args.plant} | ({"task": args.task} if args.task else {})
    algo = build_config(args.policies, args.num_env_runners, args.num_envs_per_env_runner,
                        env_kwargs).build_algo()
    for k in range(args.iterations):
        result = algo.train()
        runners = result.get("env_runners", {})
        print(f"iteration {k}: episode return mean {runners.get('episode_return_mean')}, "
              f"env steps {runners.get('num_env_steps_sampled_lifetime')}")
    algo.stop()
    ray.shutdown()


if __name__ == "__main__":
    main()
