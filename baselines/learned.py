"""Learned comparators: a trained policy (``uav-coop train``) acting for the whole team.

One parameter-shared network acts for every agent: each step the live agents' observations
are stacked and passed through it in one batch (deterministic actions). The policy flies the
``action_mode`` it was trained in (read from the ``.json`` beside the weights); the harness
builds the environment accordingly (``env_kwargs``).

How a policy is named (``uav-coop evaluate --policies``):

- a shipped model (``SHIPPED_MODELS``: ``ppo``, ``sac``, ``ppo-windy``, ``ppo-crowded``,
  ``sac-windy``, in ``training/models/``);
- ``ppo:PATH`` / ``sac:PATH``: a model in the safe format of ``baselines.policy_file``
  (``PATH.safetensors`` + ``PATH.json``, what ``uav-coop train`` writes). Reading one parses
  numbers and JSON; it cannot run code.
- ``ppo-zip:PATH`` / ``sac-zip:PATH``: an SB3 ``.zip``, loaded by SB3. Loading a zip unpickles
  Python objects, so a file from someone else can run code on this machine: this spelling is
  the explicit opt-in for files you trust. ``ppo:FILE.zip`` is refused, and says how to convert
  the file (``uav-coop export-model``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from baselines.policy_file import ModelFileError, load_policy, read_metadata

#: Folder of the shipped models: package data of ``baselines`` (``pyproject.toml``), found
#: through the installed package, so a wheel's install finds them as a checkout does.
MODELS_DIR = Path(str(resources.files("baselines") / "models"))
ALGOS = ("ppo", "sac")
#: Prefix of the opt-in spelling for trusted SB3 zips ("ppo-zip:PATH").
TRUSTED_ZIP = "-zip"
#: The shipped models by name: name -> (algorithm, file in ``MODELS_DIR``). ``docs/learned.md``
#: says how each was trained.
SHIPPED_MODELS = {
    "ppo": ("ppo", "ppo.safetensors"),
    "sac": ("sac", "sac.safetensors"),
    "ppo-windy": ("ppo", "ppo_windy.safetensors"),
    "ppo-crowded": ("ppo", "ppo_crowded_n8.safetensors"),
    "sac-windy": ("sac", "sac_windy.safetensors"),
}
#: The env keywords that make a policy's interface (what its actions mean, what its
#: observations hold, how long a step is): a model is flown with the values it was trained
#: with. Everything else (task, scenario, disturbances, team size) is the test's to choose.
INTERFACE_KEYS = ("action_mode", "residual_scale", "residual_nominal", "n_neighbors", "dt")


def is_learned(spec: str) -> bool:
    """Whether ``spec`` names a learned policy (a shipped model, ``ALGO:PATH`` or
    ``ALGO-zip:PATH``)."""
    prefix = spec.partition(":")[0]
    return spec in SHIPPED_MODELS or prefix in ALGOS or \
        prefix.removesuffix(TRUSTED_ZIP) in ALGOS


def resolve_model(spec: str) -> tuple[str, Path, bool]:
    """A policy spec (module docstring) -> (algo, model file, whether it is a trusted SB3 zip).

    Raises:
        ValueError: an unknown spelling, a missing file, or an SB3 zip not named as trusted.
    """
    if spec in SHIPPED_MODELS:
        algo, file = SHIPPED_MODELS[spec]
        return algo, MODELS_DIR / file, False
    prefix, _, path = spec.partition(":")
    algo = prefix.removesuffix(TRUSTED_ZIP)
    if algo not in ALGOS or not path:
        raise ValueError(f"learned policy must be one of {sorted(SHIPPED_MODELS)} (shipped), "
                         f"'ppo:PATH' / 'sac:PATH' (.safetensors + .json) or "
                         f"'ppo-zip:PATH' / 'sac-zip:PATH' (an SB3 zip you trust); got {spec!r}")
    zipped = prefix.endswith(TRUSTED_ZIP)
    model = Path(path)
    if zipped:
        model = model if model.suffix == ".zip" else model.with_suffix(".zip")
    elif model.suffix == ".zip":
        raise ModelFileError(
            f"{model} is an SB3 zip: loading one unpickles Python objects, so a file from "
            f"someone else can run code on this machine. Convert a file you trust once with "
            f"'uav-coop export-model {algo} {model}' (writes {model.with_suffix('.safetensors')}"
            f" + .json), or name it '{algo}{TRUSTED_ZIP}:{model}' to load it as trusted")
    else:
        model = model.with_suffix(".safetensors")
    if not model.exists():
        raise ModelFileError(f"no model file {model} for policy {spec!r}")
    return algo, model, zipped


class LearnedPolicy:
    """A trained policy as a ``Policy`` (``baselines.policy``).

    Args:
        spec: how the policy is named (module docstring).
    """

    def __init__(self, spec: str = "ppo") -> None:
        self.algo, self.path, self.trusted_zip = resolve_model(spec)
        self.name = spec
        if self.trusted_zip:
            meta_path = self.path.with_suffix(".json")
            self.metadata: dict[str, Any] = read_metadata(meta_path) if meta_path.exists() \
                else {}
            self._network = None
        else:
            self._network, self.metadata = load_policy(self.path)
        config = self.metadata.get("config", {})
        self.action_mode = config.get("action_mode", "absolute")
        #: The interface keywords the policy was trained with (``INTERFACE_KEYS``).
        self.env_kwargs = {**{k: v for k, v in config.get("env", {}).items()
                              if k in INTERFACE_KEYS}, "action_mode": self.action_mode}
        self._sb3_model = None

    def _sb3(self) -> Any:
        """The trusted zip, loaded by SB3 on first use."""
        if self._sb3_model is None:
            try:
                import torch
                from stable_baselines3 import PPO, SAC
            except ImportError as exc:
                raise ImportError(f"SB3 zip {self.path} needs the train extra: pip install "
                                  f"torch==2.13.0 && pip install -e '.[train]'") from exc

            torch.set_num_threads(1)  # one decision is tiny; workers run in parallel
            cls: Any = {"ppo": PPO, "sac": SAC}[self.algo]
            self._sb3_model = cls.load(self.path, device="cpu")
        return self._sb3_model

    def reset(self, env: Any, seed: int | None = None) -> None:
        config = env.unwrapped.config
        for key, want in self.env_kwargs.items():
            have = getattr(config, key)
            if (tuple(have) if isinstance(have, list | tuple) else have) != (
                    tuple(want) if isinstance(want, list | tuple) else want):
                raise ValueError(f"{self.name} was trained with {key}={want!r}; the env has "
                                 f"{have!r} (build it with policy.env_kwargs)")
        if self._network is not None:
            layout = tuple((name, size) for name, size, _, _ in
                           env.unwrapped.observation_layout.fields)
            if layout != self._network.observation_fields:
                raise ValueError(f"{self.name} reads the observation layout "
                                 f"{self._network.observation_fields}; the env's is {layout}")
        else:
            self._sb3()

    def act(self, observations: dict[str, np.ndarray], env: Any) -> dict[str, np.ndarray]:
        agents = list(env.agents)
        batch = np.stack([observations[a] for a in agents])
        if self._network is not None:
            actions = self._network.act(batch)
        else:
            actions, _ = self._sb3().predict(batch, deterministic=True)
        return {a: np.asarray(actions[k], dtype=np.float32) for k, a in enumerate(agents)}
