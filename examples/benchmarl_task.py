"""uav_coop_env as a BenchMARL task (BenchMARL 1.5; see ``docs/libraries.md`` for the install).

BenchMARL's tasks are enums of ``Task`` whose members build a ``TaskClass``; ours builds
TorchRL's ``PettingZooWrapper`` around the ParallelEnv with the options TorchRL needs for a
team whose agents leave mid-episode (``use_mask=True``, ``done_on_any=False``) and the
global state for the centralised critics (``return_state=True``). The members are our
tasks; the task config is ``uav_coop_v0.parallel_env``'s keywords.

    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig

    task = UAVCoopTask.WINDY.get_task({"plant": "six_dof"})
    Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(),
               model_config=MlpConfig.get_from_yaml(),
               critic_model_config=MlpConfig.get_from_yaml(),
               seed=0, config=ExperimentConfig.get_from_yaml()).run()
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from benchmarl.environments.common import Task, TaskClass
from torchrl.data import Composite
from torchrl.envs import EnvBase
from torchrl.envs.libs.pettingzoo import PettingZooWrapper

from uav_coop_env import uav_coop_v0
from uav_coop_env.sim.config import EnvConfig


def _keep(spec: Composite, groups: list[str], key: str) -> Composite:
    """``spec`` with only ``key`` left in each group (and no global state)."""
    spec = spec.clone()
    for group in groups:
        for name in list(spec[group].keys()):
            if name != key:
                del spec[group][name]
    if "state" in spec.keys():
        del spec["state"]
    return spec


class UAVCoopTaskClass(TaskClass):
    """A BenchMARL task over ``uav_coop_v0.parallel_env(task=..., **config)``."""

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None,
                    device: Any) -> Callable[[], EnvBase]:
        kwargs = {"task": self.name.lower().replace("_", "-"), **self.config}
        return lambda: PettingZooWrapper(uav_coop_v0.parallel_env(**kwargs), use_mask=True,
                                         done_on_any=False, return_state=True, seed=seed,
                                         device=device)

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_render(self, env: EnvBase) -> bool:
        return False

    def max_steps(self, env: EnvBase) -> int:
        return int(self.config.get("max_cycles", EnvConfig().max_cycles))

    def group_map(self, env: EnvBase) -> dict[str, list[str]]:
        return env.group_map

    def observation_spec(self, env: EnvBase) -> Composite:
        return _keep(env.observation_spec, list(env.group_map), "observation")

    def info_spec(self, env: EnvBase) -> Composite | None:
        return _keep(env.observation_spec, list(env.group_map), "info")

    def state_spec(self, env: EnvBase) -> Composite | None:
        return Composite({"state": env.observation_spec["state"].clone()})

    def action_spec(self, env: EnvBase) -> Composite:
        return env.full_action_spec

    def action_mask_spec(self, env: EnvBase) -> Composite | None:
        return None  # every action is always allowed

    @staticmethod
    def env_name() -> str:
        return "uav_coop"


class UAVCoopTask(Task):
    """Our tasks (``docs/tasks.md``) as BenchMARL task enum members (newest versions)."""

    PAPER = None
    RANDOM = None
    WINDY = None
    CROWDED_N8 = None
    CROWDED_N16 = None
    FAULTS = None
    FAULTS_LOST = None
    COMMS = None

    @staticmethod
    def associated_class() -> type[TaskClass]:
        return UAVCoopTaskClass
