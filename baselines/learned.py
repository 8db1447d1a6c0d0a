"""Learned comparators: a trained SB3 policy (``uav-coop train``) acting for the whole team.

One parameter-shared network acts for every agent: each step the live agents' observations
are stacked and passed through it in one batch (deterministic actions). The policy flies the
``action_mode`` it was trained in (read from ``model.json`` beside the ``.zip``); the harness
builds the environment accordingly (``action_mode`` attribute).

Shipped models live in ``training/models/`` (``SHIPPED_MODELS``: ``ppo``, ``sac``,
``ppo-windy``, ``ppo-crowded``, ``sac-windy``); those names in ``uav-coop evaluate
--policies`` load them, ``ppo:path/to/model.zip`` loads another.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

#: Folder of the shipped models.
MODELS_DIR = Path(__file__).resolve().parent.parent / "training" / "models"
ALGOS = ("ppo", "sac")
#: The shipped models by name: name -> (algorithm, file in ``MODELS_DIR``). ``docs/learned.md``
#: says how each was trained.
SHIPPED_MODELS = {
    "ppo": ("ppo", "ppo.zip"),
    "sac": ("sac", "sac.zip"),
    "ppo-windy": ("ppo", "ppo_windy.zip"),
    "ppo-crowded": ("ppo", "ppo_crowded_n8.zip"),
    "sac-windy": ("sac", "sac_windy.zip"),
}
#: The env keywords that make a policy's interface (what its actions mean, what its
#: observations hold, how long a step is): a model is flown with the values it was trained
#: with. Everything else (task, scenario, disturbances, team size) is the test's to choose.
INTERFACE_KEYS = ("action_mode", "residual_scale", "residual_nominal", "n_neighbors", "dt")


def is_learned(spec: str) -> bool:
    """Whether ``spec`` names a learned policy (a shipped model or ``ALGO:PATH``)."""
    return spec in SHIPPED_MODELS or spec.partition(":")[0] in ALGOS


def resolve_model(spec: str) -> tuple[str, Path]:
    """A shipped model's name (``SHIPPED_MODELS``) or ``"ALGO:path.zip"`` -> (algo, path)."""
    if spec in SHIPPED_MODELS:
        algo, file = SHIPPED_MODELS[spec]
        model = MODELS_DIR / file
    else:
        algo, _, path = spec.partition(":")
        if algo not in ALGOS or not path:
            raise ValueError(f"learned policy must be one of {sorted(SHIPPED_MODELS)} (shipped) "
                             f"or 'ppo:PATH' / 'sac:PATH'; got {spec!r}")
        model = Path(path)
    if model.suffix != ".zip":
        model = model.with_suffix(".zip")
    if not model.exists():
        raise ValueError(f"no model file {model} for policy {spec!r}")
    return algo, model


class LearnedPolicy:
    """A trained SB3 model as a ``Policy`` (``baselines.policy``).

    Args:
        spec: a shipped model's name (``SHIPPED_MODELS``) or ``"ALGO:path/to/model.zip"``.
    """

    def __init__(self, spec: str = "ppo") -> None:
        self.algo, self.path = resolve_model(spec)
        self.name = spec
        meta_path = self.path.with_suffix(".json")
        self.metadata: dict[str, Any] = (json.loads(meta_path.read_text())
                                         if meta_path.exists() else {})
        config = self.metadata.get("config", {})
        self.action_mode = config.get("action_mode", "absolute")
        #: The interface keywords the policy was trained with (``INTERFACE_KEYS``).
        self.env_kwargs = {**{k: v for k, v in config.get("env", {}).items()
                              if k in INTERFACE_KEYS}, "action_mode": self.action_mode}
        self._model = None

    def _load(self) -> Any:
        if self._model is None:
            try:
                import torch
                from stable_baselines3 import PPO, SAC
            except ImportError as exc:
                raise ImportError(f"learned policy {self.name!r} needs the train extra: "
                                  f"pip install torch==2.13.0 && pip install -e '.[train]'"
                                  ) from exc

            torch.set_num_threads(1)  # one decision is tiny; workers run in parallel
            cls: Any = {"ppo": PPO, "sac": SAC}[self.algo]
            self._model = cls.load(self.path, device="cpu")
        return self._model

    def reset(self, env: Any, seed: int | None = None) -> None:
        config = env.unwrapped.config
        for key, want in self.env_kwargs.items():
            have = getattr(config, key)
            if (tuple(have) if isinstance(have, list | tuple) else have) != (
                    tuple(want) if isinstance(want, list | tuple) else want):
                raise ValueError(f"{self.name} was trained with {key}={want!r}; the env has "
                                 f"{have!r} (build it with policy.env_kwargs)")
        self._load()

    def act(self, observations: dict[str, np.ndarray], env: Any) -> dict[str, np.ndarray]:
        agents = [a for a in env.agents]
        batch = np.stack([observations[a] for a in agents])
        actions, _ = self._load().predict(batch, deterministic=True)
        return {a: np.asarray(actions[k], dtype=np.float32) for k, a in enumerate(agents)}
