"""The SuperSuit route to SB3, for users who already build their vec envs with it.

``make_supersuit_vec_env`` wraps ``uav_coop_v0`` as SuperSuit expects:
``black_death_v3`` (an agent that has ended keeps a slot with zero observations and zero
reward until the team ends: SuperSuit's vec conversion needs a fixed agent set), then
``pettingzoo_env_to_vec_env_v1`` and ``concat_vec_envs_v1`` (SB3 base class), then a thin
wrapper that gives the result the ``seed()`` SB3 calls (``PPO(..., seed=N)`` fails without).

Known limits of this route (``docs/design.md``, "Known traps"), and why ``CoopVecEnv`` is the
recommended face: the black-death steps of an agent that has ended are *unflagged*
non-terminal zero-reward transitions, time-limit truncation does not reach SB3 (no bootstrap at
the limit), and every env steps in a Python loop (see ``benchmarks/bench_vecenv.py``).
"""

from __future__ import annotations

from typing import Any

try:
    import supersuit
    from stable_baselines3.common.vec_env import VecEnvWrapper
except ImportError as err:  # pragma: no cover - exercised only without the extra
    raise ImportError("the SuperSuit route needs supersuit and stable-baselines3: "
                      "pip install 'uav_coop_env[train,supersuit]'") from err

from uav_coop_env import uav_coop_v0


class SeedableVecEnv(VecEnvWrapper):
    """Forwards ``seed(s)`` to the next ``reset(seed=s)`` of SuperSuit's concat env."""

    def __init__(self, venv: Any) -> None:
        super().__init__(venv)
        self._seed: int | None = None

    def seed(self, seed: int | None = None) -> list[int | None]:
        self._seed = seed
        return [seed] * self.num_envs

    def reset(self) -> Any:
        if self._seed is None:
            return self.venv.reset()
        # SuperSuit's SB3 wrapper would call the concat env's missing seed(); its concat env
        # itself takes reset(seed=...) (copy k gets seed + k).
        concat: Any = self.venv.venv  # type: ignore[attr-defined]  # SuperSuit's concat env
        obs, self.venv.reset_infos = concat.reset(seed=self._seed)
        self._seed = None
        return obs

    def step_wait(self) -> Any:
        return self.venv.step_wait()


def make_supersuit_vec_env(n_copies: int = 1, **env_kwargs: Any) -> SeedableVecEnv:
    """``n_copies`` ParallelEnvs of ``uav_coop_v0`` as one SB3 VecEnv through SuperSuit
    (``n_copies * N`` sub-envs, stepped in one process)."""
    env = supersuit.black_death_v3(uav_coop_v0.parallel_env(**env_kwargs))
    vec = supersuit.pettingzoo_env_to_vec_env_v1(env)
    vec = supersuit.concat_vec_envs_v1(vec, n_copies, num_cpus=0, base_class="stable_baselines3")
    return SeedableVecEnv(vec)
