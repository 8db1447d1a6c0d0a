"""SB3 model -> ``baselines.policy_file.PolicyNetwork``: the actor's layers, read off the torch
modules (so the activations are the ones the model was built with, not assumed).

``uav-coop export-model ALGO MODEL.zip`` converts a trusted SB3 zip (loading it unpickles
Python objects) into the safe ``.safetensors`` + ``.json`` pair once.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from baselines.policy_file import PolicyNetwork, save_policy
from uav_coop_env.sim.observation_layout import ObservationLayout

#: torch activation class name -> ``policy_file.ACTIVATIONS`` name.
_ACTIVATION_NAMES = {"Tanh": "tanh", "ReLU": "relu"}


def _linear_stack(modules: list[Any], last: Any) -> tuple[list[Any], list[str]]:
    """Linear layers and the activations between them of ``Sequential`` ``modules`` followed by
    the output layer ``last``."""
    import torch

    linears, activations = [], []
    for module in modules:
        if isinstance(module, torch.nn.Linear):
            linears.append(module)
        elif type(module).__name__ in _ACTIVATION_NAMES:
            activations.append(_ACTIVATION_NAMES[type(module).__name__])
        elif not isinstance(module, torch.nn.Flatten):
            raise ValueError(f"cannot export a {type(module).__name__} layer")
    if len(activations) != len(linears):
        raise ValueError("expected one activation after every hidden layer")
    return [*linears, last], activations


def network_from_sb3(model: Any, n_neighbors: int) -> PolicyNetwork:
    """The deterministic actor of an SB3 PPO or SAC ``MlpPolicy`` (flat Box observations) as a
    ``PolicyNetwork`` reading the layout for ``n_neighbors``. Observation normalisation
    (SB3's ``VecNormalize``) lives outside the model file and is not carried: ``uav-coop
    train`` does not use it, and an exported policy trained with it would need it applied."""
    policy = model.policy
    if hasattr(policy, "actor"):  # SAC: tanh(mu(latent_pi(obs))), scaled to the action box
        extractor = policy.actor.features_extractor
        layers, activations = _linear_stack(list(policy.actor.latent_pi), policy.actor.mu)
        output = "tanh"
    else:  # PPO: action_net(policy_net(obs)), the Gaussian's mean, clipped to the box
        extractor = policy.pi_features_extractor
        layers, activations = _linear_stack(list(policy.mlp_extractor.policy_net),
                                            policy.action_net)
        output = "clip"
    # The exported network starts at the first Linear layer: anything the features
    # extractor computes before it would be lost, so only SB3's plain flatten is accepted.
    if type(extractor).__name__ != "FlattenExtractor":
        raise ValueError(f"cannot export a policy with a {type(extractor).__name__} features "
                         f"extractor (only SB3's FlattenExtractor on flat observations)")
    fields = tuple((name, size) for name, size, _, _ in ObservationLayout(n_neighbors).fields)
    weights = tuple(np.ascontiguousarray(lay.weight.detach().cpu().numpy(), dtype=np.float32)
                    for lay in layers)
    biases = tuple(np.ascontiguousarray(lay.bias.detach().cpu().numpy(), dtype=np.float32)
                   for lay in layers)
    space = model.action_space
    return PolicyNetwork(weights, biases, tuple(activations), output,
                         np.asarray(space.low, np.float32), np.asarray(space.high, np.float32),
                         fields)


def export_sb3_zip(algo: str, zip_path: str | os.PathLike, n_neighbors: int,
                   metadata: dict[str, Any]) -> Path:
    """Load a trusted SB3 zip and write ``zip_path`` with suffix ``.safetensors`` + ``.json``.

    Loading the zip unpickles whatever it holds: call this only on files you trust."""
    from stable_baselines3 import PPO, SAC

    cls: Any = {"ppo": PPO, "sac": SAC}[algo]
    model = cls.load(zip_path, device="cpu")
    return save_policy(Path(zip_path).with_suffix(".safetensors"),
                       network_from_sb3(model, n_neighbors), metadata)
