"""RLlib route (``pip install -e ".[rllib]"``; CI runs this in its own venv, where Ray pins
gymnasium 1.2.2): PPO through RLlib's ``ParallelPettingZooEnv`` trains two iterations with
one shared policy and with one policy per UAV, on one env runner."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import ray

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
import rllib_ppo  # noqa: E402

ENV = {"plant": "point_mass", "max_cycles": 60}


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def test_the_venv_has_rays_gymnasium():
    """The project runs on the gymnasium Ray pins (the main venv has the newest)."""
    print(f"gymnasium {gymnasium.__version__}, ray {ray.__version__}")
    assert tuple(int(x) for x in gymnasium.__version__.split(".")[:2]) < (1, 3)


@pytest.mark.parametrize("policies", ["shared", "per-agent"])
def test_ppo_trains_two_iterations(policies):
    algo = rllib_ppo.build_config(policies, num_env_runners=1, env_kwargs=ENV,
                                  train_batch_size=480).build_algo()
    try:
        results = [algo.train() for _ in range(2)]
        modules = set(algo.get_module().keys()) if hasattr(algo.get_module(), "keys") else set()
    finally:
        algo.stop()
    sampled = [r["env_runners"]["num_env_steps_sampled_lifetime"] for r in results]
    assert sampled[1] > sampled[0] >= 480
    learner = results[-1]["learners"]
    trained = {k for k in learner if k != "__all_modules__"}
    want = {"shared"} if policies == "shared" else {f"uav_{i}" for i in range(4)}
    assert want <= trained, (trained, modules)
    for name in want:
        assert np.isfinite(learner[name]["policy_loss"])
