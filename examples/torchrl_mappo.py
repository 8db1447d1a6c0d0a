"""MAPPO and IPPO on uav_coop_env with TorchRL (``pip install -e ".[torchrl]"``).

The env goes to TorchRL's own ``PettingZooWrapper`` with no wrapper of ours in between:

- ``use_mask=True``: UAVs leave the episode when they arrive, collide or are lost, so each
  step carries ``("uav", "mask")``, True for the agents still flying. The loss reads it
  (``loss_mask_key``) so departed agents' placeholder steps never enter the gradients.
- ``done_on_any=False``: the episode ends when every agent is done, not at the first
  arrival (TorchRL's default for a parallel env would cut the episode there).
- ``return_state=True``: the global state (``ParallelEnv.state()``, one vector for the
  team) at the root of each step; MAPPO's centralised critic reads it, IPPO's critics read
  each agent's own observation.

One parameter-shared Gaussian actor (tanh-squashed into the [-1, 1] action box) acts for
every UAV from its own observation in both variants.

    python examples/torchrl_mappo.py --critic mappo --iterations 10
    python examples/torchrl_mappo.py --critic ippo --plant six_dof --iterations 5
"""

from __future__ import annotations

import argparse
from typing import Any

import torch
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.modules import MultiAgentMLP, ProbabilisticActor, TanhNormal
from torchrl.objectives import ClipPPOLoss, ValueEstimators

from uav_coop_env import uav_coop_v0

GROUP = "uav"  # TorchRL groups agents by name prefix: uav_0 ... uav_{N-1}


def make_env(seed: int = 0, **env_kwargs: Any) -> PettingZooWrapper:
    """The ParallelEnv in TorchRL's wrapper, with the three options the module docstring
    explains. ``env_kwargs`` go to ``uav_coop_v0.parallel_env`` (e.g. ``task="windy"``)."""
    env = PettingZooWrapper(uav_coop_v0.parallel_env(**env_kwargs), use_mask=True,
                            done_on_any=False, return_state=True)
    env.set_seed(seed)
    return env


class StateCritic(nn.Module):
    """MAPPO's centralised critic: the global state ``(..., S)`` -> one value per agent
    ``(..., N, 1)``."""

    def __init__(self, state_size: int, n_agents: int, hidden: int = 128) -> None:
        super().__init__()
        self.n_agents = n_agents
        self.net = nn.Sequential(nn.Linear(state_size, hidden), nn.Tanh(),
                                 nn.Linear(hidden, hidden), nn.Tanh(), nn.Linear(hidden, n_agents))

    def forward(self, state: torch.Tensor) -> torch.Tensor:
        return self.net(state).unsqueeze(-1)


def make_modules(env: PettingZooWrapper, critic: str) -> tuple[ProbabilisticActor,
                                                               TensorDictModule]:
    """The shared actor and the critic (``"mappo"``: on the state; ``"ippo"``: per agent on
    its own observation)."""
    n_agents = len(env.group_map[GROUP])
    obs_size = env.observation_spec[GROUP, "observation"].shape[-1]
    action_spec = env.full_action_spec[GROUP, "action"]
    actor_net = nn.Sequential(
        MultiAgentMLP(n_agent_inputs=obs_size, n_agent_outputs=2 * action_spec.shape[-1],
                      n_agents=n_agents, centralised=False, share_params=True, depth=2,
                      num_cells=64, activation_class=nn.Tanh),
        NormalParamExtractor())
    actor = ProbabilisticActor(
        TensorDictModule(actor_net, in_keys=[(GROUP, "observation")],
                         out_keys=[(GROUP, "loc"), (GROUP, "scale")]),
        spec=action_spec, in_keys=[(GROUP, "loc"), (GROUP, "scale")],
        out_keys=[(GROUP, "action")], distribution_class=TanhNormal,
        distribution_kwargs={"low": action_spec.space.low, "high": action_spec.space.high},
        return_log_prob=True, log_prob_key=(GROUP, "sample_log_prob"))
    if critic == "mappo":
        state_size = env.observation_spec["state"].shape[-1]
        value = TensorDictModule(StateCritic(state_size, n_agents), in_keys=["state"],
                                 out_keys=[(GROUP, "state_value")])
    elif critic == "ippo":
        value = TensorDictModule(
            MultiAgentMLP(n_agent_inputs=obs_size, n_agent_outputs=1, n_agents=n_agents,
                          centralised=False, share_params=True, depth=2, num_cells=64,
                          activation_class=nn.Tanh),
            in_keys=[(GROUP, "observation")], out_keys=[(GROUP, "state_value")])
    else:
        raise ValueError(f"critic must be 'mappo' or 'ippo'; got {critic!r}")
    return actor, value


def train(critic: str = "mappo", iterations: int = 20, frames_per_batch: int = 2048,
          epochs: int = 4, minibatch_size: int = 512, lr: float = 3e-4, seed: int = 0,
          **env_kwargs: Any) -> tuple[list[dict[str, float]], ProbabilisticActor]:
    """PPO with the chosen critic; returns one record per iteration (frames, mean reward
    of the flying agents' steps, losses) and the trained actor."""
    torch.manual_seed(seed)
    env = make_env(seed, **env_kwargs)
    actor, value = make_modules(env, critic)
    loss = ClipPPOLoss(actor_network=actor, critic_network=value, clip_epsilon=0.2,
                       entropy_coeff=1e-3, normalize_advantage=True)
    loss.set_keys(reward=(GROUP, "reward"), action=(GROUP, "action"),
                  sample_log_prob=(GROUP, "sample_log_prob"), value=(GROUP, "state_value"),
                  done=(GROUP, "done"), terminated=(GROUP, "terminated"))
    loss.loss_mask_key = (GROUP, "mask")  # departed agents' placeholder steps are not data
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.95)
    optimiser = torch.optim.Adam(loss.parameters(), lr)
    collector = Collector(env, actor, frames_per_batch=frames_per_batch,
                          total_frames=frames_per_batch * iterations, device="cpu",
                          auto_register_policy_transforms=True)
    history = []
    for batch in collector:
        with torch.no_grad():
            loss.value_estimator(batch, params=loss.critic_network_params,
                                 target_params=loss.target_critic_network_params)
        flat = batch.reshape(-1)
        for _ in range(epochs):
            for idx in torch.randperm(flat.numel()).split(minibatch_size):
                terms = loss(flat[idx])
                total = terms["loss_objective"] + terms["loss_critic"] + terms["loss_entropy"]
                optimiser.zero_grad()
                total.backward()
                nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
                optimiser.step()
        collector.update_policy_weights_()
        mask = batch[GROUP, "mask"]
        reward = batch["next", GROUP, "reward"].squeeze(-1)
        history.append({"frames": float(flat.numel()),
                        "mean_reward": float(reward[mask].mean()),
                        "loss_objective": float(terms["loss_objective"].detach()),
                        "loss_critic": float(terms["loss_critic"].detach())})
    collector.shutdown()
    return history, actor


def main() -> None:
    """Command line: ``--critic``, ``--iterations``, ``--plant``, ``--task``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--critic", choices=("mappo", "ippo"), default="mappo")
    parser.add_argument("--iterations", type=int, default=20)
    parser.add_argument("--plant", default="point_mass")
    parser.add_argument("--task", default=None)
    args = parser.parse_args()
    kwargs = {"plant": args.plant} | ({"task": args.task} if args.task else {})
    history, _ = train(args.critic, args.iterations, **kwargs)
    for k, record in enumerate(history):
        print(f"iteration {k}: mean reward of flying agents {record['mean_reward']:.3f}, "
              f"policy loss {record['loss_objective']:.4f}, "
              f"critic loss {record['loss_critic']:.4f}")


if __name__ == "__main__":
    main()
