"""The resume point of a training run, in one file that loading cannot turn into code execution.

``checkpoint.pt`` is a ``torch.save`` of plain containers, tensors and numbers only: SB3's
state dicts (``model.get_parameters()``: the networks and their optimisers), its extra torch
variables (SAC's entropy coefficient), the timestep and update counters, SAC's replay buffer
as arrays, and the history of checkpoint timesteps. It is read back with
``torch.load(weights_only=True)``, which refuses anything but those, and written atomically,
so a run killed at any moment leaves either the previous checkpoint or the new one whole.
A resume builds a fresh model from the run's ``TrainConfig`` and loads the state into it (SB3's
own ``.zip``, which unpickles Python objects, is not used).
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np

from baselines.results_io import atomic_write

#: Version of the checkpoint layout; a reader refuses any other.
CHECKPOINT_FORMAT = 1
#: The replay buffer's arrays (SB3 ``ReplayBuffer``) carried by a SAC checkpoint.
_BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones",
                  "timeouts")


class CheckpointError(ValueError):
    """A checkpoint that is cut, corrupt, of another format or of another model; the message
    names the file."""


def _variables(model: Any) -> dict[str, Any]:
    """SB3's torch variables saved beside the state dicts (e.g. SAC's ``log_ent_coef``)."""
    names = model._get_torch_save_params()[1]
    return {name: _attr(model, name) for name in names}


def _attr(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = getattr(obj, part)
    return obj


def _buffer_state(model: Any) -> dict[str, Any] | None:
    """SAC's replay buffer (filled part only) as torch tensors; None without one."""
    import torch

    buffer = getattr(model, "replay_buffer", None)
    if buffer is None:
        return None
    stop = buffer.buffer_size if buffer.full else buffer.pos
    arrays = {name: torch.from_numpy(np.ascontiguousarray(getattr(buffer, name)[:stop]))
              for name in _BUFFER_ARRAYS if getattr(buffer, name, None) is not None}
    return {"pos": int(buffer.pos), "full": bool(buffer.full), "arrays": arrays}


def save_checkpoint(model: Any, path: str | os.PathLike, history: list[int]) -> None:
    """Write the resume point of ``model`` to ``path`` atomically; ``history`` lists the
    timesteps of the checkpoints before this one (the file's history ends with this one's)."""
    import torch

    state = {"format": CHECKPOINT_FORMAT, "num_timesteps": int(model.num_timesteps),
             "n_updates": int(getattr(model, "_n_updates", 0)),
             "parameters": model.get_parameters(),
             "variables": {k: v.detach().clone() for k, v in _variables(model).items()},
             "replay_buffer": _buffer_state(model),
             "history": [*history, int(model.num_timesteps)]}
    buf = io.BytesIO()
    torch.save(state, buf)
    atomic_write(path, lambda f: f.write(buf.getvalue()))


def read_checkpoint(path: str | os.PathLike) -> dict[str, Any]:
    """The state in a checkpoint file, checked for its format.

    Raises:
        CheckpointError: the file is cut, corrupt, holds anything but plain data, or is of
            another format.
    """
    import torch

    path = Path(path)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several kinds (EOF, unpickling, zip, runtime)
        raise CheckpointError(f"checkpoint {path} cannot be read ({type(exc).__name__}: "
                              f"{str(exc).splitlines()[0][:200] if str(exc) else ''}); it is "
                              f"cut, corrupt or not a checkpoint of this trainer. Move it "
                              f"away to start the run over") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT or not all(
            k in state for k in ("num_timesteps", "parameters", "history")):
        raise CheckpointError(f"checkpoint {path} is not of format {CHECKPOINT_FORMAT} of "
                              f"this trainer")
    return state


def restore(model: Any, state: dict[str, Any], path: str | os.PathLike) -> None:
    """Load ``state`` (``read_checkpoint``) into a freshly built ``model`` of the same config.

    Raises:
        CheckpointError: the state does not fit the model (another architecture).
    """
    import torch

    try:
        model.set_parameters(state["parameters"], exact_match=True, device="cpu")
        with torch.no_grad():
            for name, value in state["variables"].items():
                _attr(model, name).copy_(value)
    except (RuntimeError, ValueError, KeyError, AttributeError) as exc:
        raise CheckpointError(f"checkpoint {path} does not fit the model of this run's "
                              f"config: {str(exc)[:300]}") from None
    model.num_timesteps = int(state["num_timesteps"])
    model._n_updates = int(state["n_updates"])
    buffer_state = state.get("replay_buffer")
    if buffer_state is not None:
        buffer = model.replay_buffer
        for name, value in buffer_state["arrays"].items():
            target = getattr(buffer, name)
            if tuple(value.shape[1:]) != target.shape[1:] or value.shape[0] > target.shape[0]:
                raise CheckpointError(f"checkpoint {path}: replay buffer {name} has shape "
                                      f"{tuple(value.shape)}; the run's is {target.shape}")
            target[:value.shape[0]] = value.numpy()
        buffer.pos, buffer.full = int(buffer_state["pos"]), bool(buffer_state["full"])
