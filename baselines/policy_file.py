"""Learned policies in a file format that cannot run code: weights as safetensors, the rest as JSON.

A model is two files side by side:

- ``NAME.safetensors``: the actor's layers, ``layer{k}.weight`` (out, in) and ``layer{k}.bias``
  (out,), float32. The safetensors format is a JSON header plus raw little-endian arrays, so
  reading one parses numbers and nothing else.
- ``NAME.json``: the run's metadata (``uav-coop train`` writes it) with a ``"network"`` entry
  (``NETWORK_FORMAT`` below): the activation after each hidden layer, how the last layer's
  output becomes an action, the action bounds and the observation layout the policy reads.

The deterministic action is computed here in numpy, so a shipped policy flies with neither
torch nor stable-baselines3 installed. SB3's own ``.zip`` files unpickle Python objects on
load; they are read only when the user says they trust the file (``baselines.learned``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from baselines.results_io import atomic_write, atomic_write_text

#: Version of the ``"network"`` entry; a reader refuses any other.
NETWORK_FORMAT = 1
def _relu(x: NDArray[np.float32]) -> NDArray[np.float32]:
    return np.maximum(x, np.float32(0.0))


#: Hidden-layer activations a file may name (what SB3's MlpPolicy builds).
ACTIVATIONS: dict[str, Callable[[NDArray[np.float32]], NDArray[np.float32]]] = {
    "tanh": np.tanh, "relu": _relu}
#: How the last layer's output becomes the action: "clip" (PPO: a Gaussian's mean clipped
#: into the action box) or "tanh" (SAC: squashed by tanh into [-1, 1], then scaled to it).
OUTPUTS = ("clip", "tanh")


class ModelFileError(ValueError):
    """A model file that is missing, malformed, or describes a network we cannot fly; the
    message names the file."""


@dataclass(frozen=True)
class PolicyNetwork:
    """A feed-forward actor: ``act(obs)`` is its deterministic action.

    Attributes:
        weights: per layer, (out, in) float32.
        biases: per layer, (out,) float32.
        activations: per hidden layer (all but the last), a name in ``ACTIVATIONS``.
        output: a name in ``OUTPUTS``.
        action_low, action_high: (A,) action box.
        observation_fields: the observation layout it reads, as ``[name, size]`` pairs
            (``uav_coop_env.sim.observation_layout.ObservationLayout.fields``).
    """

    weights: tuple[NDArray[np.float32], ...]
    biases: tuple[NDArray[np.float32], ...]
    activations: tuple[str, ...]
    output: str
    action_low: NDArray[np.float32]
    action_high: NDArray[np.float32]
    observation_fields: tuple[tuple[str, int], ...]

    @property
    def observation_size(self) -> int:
        """Length of the observation vector the first layer takes."""
        return int(self.weights[0].shape[1])

    def act(self, observations: NDArray[np.floating]) -> NDArray[np.float32]:
        """(B, obs) observations -> (B, A) actions inside the action box (float32)."""
        x = np.asarray(observations, dtype=np.float32)
        for k, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            x = x @ w.T + b
            if k < len(self.activations):
                x = ACTIVATIONS[self.activations[k]](x)
        if self.output == "tanh":
            x = self.action_low + 0.5 * (np.tanh(x) + 1.0) * (self.action_high - self.action_low)
        return np.clip(x, self.action_low, self.action_high).astype(np.float32)

    def describe(self) -> dict[str, Any]:
        """The ``"network"`` entry of the model's JSON file."""
        return {"format": NETWORK_FORMAT, "activations": list(self.activations),
                "output": self.output, "action_low": self.action_low.tolist(),
                "action_high": self.action_high.tolist(),
                "observation_fields": [list(f) for f in self.observation_fields]}


def save_policy(path: str | os.PathLike, network: PolicyNetwork,
                metadata: dict[str, Any]) -> Path:
    """Write ``network`` to ``path`` (``.safetensors``) and ``metadata`` plus its ``"network"``
    entry to the ``.json`` beside it, each atomically. Returns the ``.safetensors`` path."""
    from safetensors.numpy import save

    path = Path(path).with_suffix(".safetensors")
    tensors: dict[str, NDArray[np.float32]] = {}
    for k, (w, b) in enumerate(zip(network.weights, network.biases, strict=True)):
        tensors[f"layer{k}.weight"] = np.ascontiguousarray(w, dtype=np.float32)
        tensors[f"layer{k}.bias"] = np.ascontiguousarray(b, dtype=np.float32)
    blob = save(tensors)
    atomic_write(path, lambda f: f.write(blob))
    atomic_write_text(path.with_suffix(".json"), json.dumps(
        {**metadata, "network": network.describe()}, indent=2) + "\n")
    return path


def read_metadata(path: str | os.PathLike) -> dict[str, Any]:
    """The JSON beside a model file (``path`` with suffix ``.json``) as a dict.

    Raises:
        ModelFileError: the file is missing, not JSON or not a JSON object.
    """
    meta_path = Path(path).with_suffix(".json")
    try:
        meta = json.loads(meta_path.read_text())
    except FileNotFoundError:
        raise ModelFileError(f"model metadata {meta_path} is missing (a model is a "
                             f".safetensors file and a .json beside it)") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelFileError(f"model metadata {meta_path} is not valid JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise ModelFileError(f"model metadata {meta_path} must hold a JSON object")
    return meta


def load_policy(path: str | os.PathLike) -> tuple[PolicyNetwork, dict[str, Any]]:
    """Read a model written by ``save_policy``: (network, metadata).

    Every field is checked: the layer names, dtypes and shapes must chain from the observation
    layout's size to the action size, the values must be finite and the ``"network"`` entry
    must be of this format.

    Raises:
        ModelFileError: naming the file and what is wrong with it.
    """
    from safetensors import SafetensorError
    from safetensors.numpy import load

    path = Path(path)
    meta = read_metadata(path)
    spec = meta.get("network")
    where = path.with_suffix(".json")
    if not isinstance(spec, dict) or spec.get("format") != NETWORK_FORMAT:
        raise ModelFileError(f"{where}: 'network' must be an object with format "
                             f"{NETWORK_FORMAT}; got {spec!r:.200}")
    try:
        tensors = load(path.read_bytes())
    except FileNotFoundError:
        raise ModelFileError(f"model weights {path} are missing") from None
    except (SafetensorError, ValueError) as exc:
        raise ModelFileError(f"{path} is not a safetensors file: {exc}") from None
    activations = spec.get("activations")
    if not isinstance(activations, list) or not all(a in ACTIVATIONS for a in activations):
        raise ModelFileError(f"{where}: 'activations' must list names from "
                             f"{sorted(ACTIVATIONS)}; got {activations!r:.200}")
    n_layers = len(activations) + 1
    expected = {f"layer{k}.{part}" for k in range(n_layers) for part in ("weight", "bias")}
    if set(tensors) != expected:
        raise ModelFileError(f"{path}: tensors must be {sorted(expected)} for "
                             f"{len(activations)} hidden layers; got {sorted(tensors)}")
    weights: list[NDArray[np.float32]] = []
    biases: list[NDArray[np.float32]] = []
    for k in range(n_layers):
        w, b = tensors[f"layer{k}.weight"], tensors[f"layer{k}.bias"]
        if w.dtype != np.float32 or b.dtype != np.float32 or w.ndim != 2 or \
                b.shape != (w.shape[0],) or (k and w.shape[1] != weights[-1].shape[0]):
            raise ModelFileError(f"{path}: layer {k} has weight {w.dtype}{w.shape} and bias "
                                 f"{b.dtype}{b.shape}; expected float32 (out, in) and (out,) "
                                 f"chaining from the layer before")
        if not (np.isfinite(w).all() and np.isfinite(b).all()):
            raise ModelFileError(f"{path}: layer {k} holds non-finite values")
        weights.append(w)
        biases.append(b)
    output = spec.get("output")
    if output not in OUTPUTS:
        raise ModelFileError(f"{where}: 'output' must be one of {OUTPUTS}; got {output!r:.100}")
    try:
        low = np.asarray(spec["action_low"], dtype=np.float32)
        high = np.asarray(spec["action_high"], dtype=np.float32)
        fields = tuple((str(name), int(size)) for name, size in spec["observation_fields"])
    except (KeyError, TypeError, ValueError) as exc:
        raise ModelFileError(f"{where}: 'action_low', 'action_high' and 'observation_fields' "
                             f"must be number lists and [name, size] pairs ({exc})") from None
    if low.shape != (weights[-1].shape[0],) or low.shape != high.shape or \
            not np.all(np.isfinite(low) & np.isfinite(high) & (low < high)):
        raise ModelFileError(f"{where}: the action bounds must be finite, low < high, one per "
                             f"output of the last layer ({weights[-1].shape[0]})")
    if sum(size for _, size in fields) != weights[0].shape[1]:
        raise ModelFileError(f"{where}: the observation layout has "
                             f"{sum(s for _, s in fields)} entries; the first layer takes "
                             f"{weights[0].shape[1]}")
    return PolicyNetwork(tuple(weights), tuple(biases), tuple(activations), output, low, high,
                         fields), meta
