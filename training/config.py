"""``TrainConfig``: everything one ``uav-coop train`` run depends on, one docstring per field.

Defaults are the shipped comparators' settings. The run's config is written to
``out/config.json`` and checked on resume (a resumed run must be the same experiment).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from uav_coop_env.common.config_fields import bounded, check_declared, reject_unknown
from uav_coop_env.plants import PLANTS
from uav_coop_env.sim.config import ACTION_MODES
from uav_coop_env.sim.scenarios import SCENARIOS
from uav_coop_env.tasks import make_config

ALGOS = ("ppo", "sac")


@dataclass(frozen=True)
class TrainConfig:
    """One training run of a parameter-shared policy on ``CoopVecEnv``."""

    algo: str = "ppo"
    """"ppo" or "sac" (stable-baselines3)."""
    plant: str = "point_mass"
    """Training plant; evaluation also flies the 6-DOF plant (sim-to-sim transfer)."""
    scenario: str = "random"
    """"random" (Sec. 4.1 Monte Carlo geometry) or "paper"."""
    action_mode: str = "residual"
    """"residual" (the action corrects the reference path follower) or "absolute"."""
    env: dict[str, Any] = field(default_factory=dict)
    """Further ``EnvConfig`` keywords for training and evaluation (e.g. reward_weights)."""
    timesteps: int = bounded(2_000_000, 1, 10**10, integer=True)
    """Agent-steps of experience (SB3 timesteps: one per sub-env per step)."""
    n_envs: int = bounded(16, 1, 100_000, integer=True)
    """Teams B stepped together; the VecEnv has B * N sub-envs (one per agent)."""
    seed: int = bounded(0, 0, 2**31 - 1, integer=True)
    """Seeds SB3 (torch, action noise), the VecEnv's team streams and the plan pool."""
    out: str = "runs/ppo"
    """Run folder: config, checkpoints, TensorBoard logs, evaluation CSV, curves, model."""
    plan_pool: int = bounded(512, 0, 100_000, integer=True)
    """Pre-planned training geometries (0: plan every episode; slower, exact)."""
    eval_freq: int = bounded(100_000, 0, 10**10, integer=True)
    """Timesteps between evaluations on held-out seeds (0: only at the end)."""
    eval_episodes: int = bounded(40, 0, 10_000, integer=True)
    """Episodes per evaluation, each plant."""
    eval_seed: int = bounded(1_000_000, 0, 2**31 - 1, integer=True)
    """First held-out seed: evaluation episodes use fresh plans from seeds eval_seed + k
    (the pool is drawn from its own stream, so these geometries are never trained on)."""
    eval_plants: tuple[str, ...] = ("point_mass", "six_dof")
    """Plants each evaluation flies."""
    checkpoint_freq: int = bounded(200_000, 1, 10**10, integer=True)
    """Timesteps between checkpoints (resume point)."""
    learning_rate: float = 3e-4
    """Adam step size (both algorithms), at the start of training."""
    lr_schedule: str = "linear"
    """"linear": decays to 0 at ``timesteps`` (PPO's late-training drift, seen here as a
    success rate that peaked at 6 M steps and fell after, settles); "constant"."""
    select_best: bool = True
    """Ship the checkpoint with the best held-out evaluation on ``select_plant`` (success
    rate, then lower median spread) instead of the last one (``model.json`` says which)."""
    select_plant: str = "point_mass"
    """Plant whose evaluation picks the best checkpoint: the training plant, so that the
    6-DOF figures stay a transfer test."""
    gamma: float = 0.99
    """Discount per 0.5 s step (horizon ~100 steps = 50 s)."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layers of the actor and of the critic (separate networks)."""
    log_std_init: float = -1.6
    """Initial log std of the Gaussian policy (exp(-1.6) = 0.2: an overload noise of 0.2 g
    and a speed noise of 4 m/s, gentle enough to still pass through the 100 m capture)."""
    n_steps: int = bounded(256, 2, 100_000, integer=True)
    """PPO: steps per sub-env per rollout (rollout = n_steps * B * N timesteps)."""
    batch_size: int = bounded(2048, 2, 10**7, integer=True)
    """Minibatch size (PPO) / sampled batch (SAC)."""
    n_epochs: int = bounded(5, 1, 1000, integer=True)
    """PPO: passes over each rollout."""
    gae_lambda: float = 0.95
    """PPO: GAE lambda."""
    clip_range: float = 0.2
    """PPO: clipping of the probability ratio."""
    ent_coef: float = 0.0
    """PPO: entropy bonus."""
    buffer_size: int = bounded(300_000, 1, 10**8, integer=True)
    """SAC: replay buffer transitions."""
    learning_starts: int = bounded(10_000, 0, 10**9, integer=True)
    """SAC: random-action timesteps before learning."""
    gradient_steps: int = bounded(4, 1, 1000, integer=True)
    """SAC: gradient steps per VecEnv step (each step adds B * N transitions)."""
    tau: float = 0.005
    """SAC: target network soft update."""
    torch_threads: int = bounded(1, 1, 256, integer=True)
    """torch intra-op threads (1 leaves the other core to a second run)."""

    def __post_init__(self) -> None:
        check_declared(self)  # the int fields, each declared with its range
        if self.lr_schedule not in ("linear", "constant"):
            raise ValueError(f"lr_schedule must be 'linear' or 'constant'; "
                             f"got {self.lr_schedule!r}")
        if self.select_plant not in self.eval_plants:
            raise ValueError(f"select_plant must be one of eval_plants {self.eval_plants}; "
                             f"got {self.select_plant!r}")
        if self.algo not in ALGOS:
            raise ValueError(f"algo must be one of {ALGOS}; got {self.algo!r}")
        if self.plant not in PLANTS:
            raise ValueError(f"plant must be one of {tuple(PLANTS)}; got {self.plant!r}")
        for plant in self.eval_plants:
            if plant not in PLANTS:
                raise ValueError(f"eval_plants entries must be in {tuple(PLANTS)}; "
                                 f"got {plant!r}")
        if self.scenario not in SCENARIOS:
            raise ValueError(f"scenario must be one of {tuple(SCENARIOS)}; "
                             f"got {self.scenario!r}")
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {ACTION_MODES}; "
                             f"got {self.action_mode!r}")
        for name, low, high in (("learning_rate", 1e-7, 1.0), ("gamma", 0.0, 1.0),
                                ("gae_lambda", 0.0, 1.0), ("clip_range", 0.01, 1.0),
                                ("ent_coef", 0.0, 1.0), ("tau", 1e-5, 1.0),
                                ("log_std_init", -10.0, 2.0)):
            if not low <= getattr(self, name) <= high:
                raise ValueError(f"{name} must be in [{low}, {high}]; got {getattr(self, name)}")
        if not isinstance(self.env, dict):
            raise ValueError(f"env must be a dict of EnvConfig keywords; got {self.env!r}")

        try:
            make_config(**self.env_kwargs())
        except (TypeError, ValueError) as exc:
            raise ValueError(f"env: {exc}") from exc
        if not self.net_arch or any(not isinstance(w, int) or w < 1 for w in self.net_arch):
            raise ValueError(f"net_arch must be positive ints; got {self.net_arch}")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        reject_unknown(cls, data, "TrainConfig field")
        data = dict(data)
        for name in ("eval_plants", "net_arch"):
            if name in data:
                data[name] = tuple(data[name])
        return cls(**data)

    def env_kwargs(self, plant: str | None = None) -> dict[str, Any]:
        """``EnvConfig`` keywords of the training (or an evaluation) environment."""
        return {**self.env, "scenario": self.scenario, "plant": plant or self.plant,
                "action_mode": self.action_mode}
