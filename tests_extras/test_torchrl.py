"""TorchRL route (``pip install -e ".[torchrl]"``; CI runs this in its own venv).

TorchRL's ``PettingZooWrapper`` takes the ParallelEnv as it is: specs check on both plants,
agents leave mid-episode under the mask, the global state is there for a centralised
critic, and the MAPPO / IPPO example trains.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from torchrl.envs.utils import check_env_specs

from uav_coop_env import uav_coop_v0

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
import torchrl_mappo  # noqa: E402


@pytest.mark.parametrize("plant", ["point_mass", "six_dof"])
def test_wrapper_passes_check_env_specs(plant):
    env = torchrl_mappo.make_env(0, plant=plant, max_cycles=40)
    check_env_specs(env)
    state = env.reset()["state"]
    raw = uav_coop_v0.parallel_env(plant=plant)
    raw.reset(seed=0)
    assert state.shape[-1] == raw.state().shape[-1]


def test_agents_leave_under_the_mask_and_the_episode_goes_on():
    """``faults-lost``: one UAV leaves at 60-180 s. Its mask turns False and stays False,
    its own done is set, and the episode runs on for the others (``done_on_any=False``)."""
    env = torchrl_mappo.make_env(3, task="faults-lost", plant="point_mass", max_cycles=420)
    data = env.rollout(420, break_when_any_done=True)
    mask = data["uav", "mask"].numpy()                      # (T, N) flying at step t
    done = data["next", "uav", "done"].squeeze(-1).numpy()  # (T, N)
    left = ~mask[-1]
    assert left.sum() == 1, "one UAV is lost in this window"
    k = int(np.argmax(left))
    t_out = int(np.argmax(done[:, k]))
    assert not mask[t_out + 1:, k].any() and mask[: t_out + 1, k].all()
    assert mask[-1].sum() == 3 and len(data) > t_out + 1  # the others fly on
    assert float(data["next", "uav", "info", "lost"][t_out, k]) == 1.0


@pytest.mark.parametrize("critic", ["mappo", "ippo"])
def test_example_trains(critic):
    """Two PPO iterations run, every loss is finite and the actor moved from its start."""
    torch.manual_seed(0)
    start, _ = torchrl_mappo.make_modules(torchrl_mappo.make_env(0, max_cycles=60), critic)
    history, actor = torchrl_mappo.train(critic, iterations=2, frames_per_batch=256,
                                         epochs=2, minibatch_size=128, seed=0,
                                         plant="point_mass", max_cycles=60)
    assert len(history) == 2 and history[0]["frames"] == 256
    assert all(np.isfinite(list(h.values())).all() for h in history)
    moved = [not torch.equal(a, b) for a, b in zip(start.parameters(), actor.parameters(),
                                                   strict=True)]
    assert any(moved)
