"""BenchMARL route (its own venv: torch 2.13.0, torchvision 0.28.0, benchmarl 1.5.2, which
pins torchrl < 0.12): the task recipe builds and MAPPO runs two iterations on it."""

from __future__ import annotations

import sys
from pathlib import Path

from benchmarl.algorithms import MappoConfig
from benchmarl.experiment import Experiment, ExperimentConfig
from benchmarl.models.mlp import MlpConfig

from uav_coop_env.tasks import task_names

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
from benchmarl_task import UAVCoopTask  # noqa: E402


def test_every_task_is_a_member():
    members = {m.name.lower().replace("_", "-") for m in UAVCoopTask}
    assert members == {name.rsplit("-v", 1)[0] for name in task_names()}


def test_mappo_runs_two_iterations(tmp_path):
    config = ExperimentConfig.get_from_yaml()
    config.max_n_iters = 2
    config.on_policy_collected_frames_per_batch = 240
    config.on_policy_n_envs_per_worker = 2
    config.on_policy_minibatch_size = 120
    config.on_policy_n_minibatch_iters = 1
    config.evaluation = False
    config.render = False
    config.loggers = ["csv"]
    config.create_json = False
    config.checkpoint_interval = 0
    config.save_folder = str(tmp_path)
    config.sampling_device = config.train_device = "cpu"
    task = UAVCoopTask.RANDOM.get_task({"plant": "point_mass", "max_cycles": 60})
    experiment = Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(),
                            model_config=MlpConfig.get_from_yaml(),
                            critic_model_config=MlpConfig.get_from_yaml(), seed=0,
                            config=config)
    experiment.run()
    assert experiment.n_iters_performed == 2
    assert experiment.total_frames == 480
