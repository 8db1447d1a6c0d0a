"""``CoopVecEnv``: B teams x N agents as one Stable-Baselines3 ``VecEnv`` of B*N sub-envs.

Parameter sharing: every agent of every team is one sub-env (index ``b * N + i`` is agent
``uav_i`` of team b), and one policy acts for all of them. A step is one call into the
batched core (``CoopCore``): no Python loop over agents or teams, no subprocesses.

**Agents that end before their team** (arrival, collision): the step where an agent ends is
a true terminal transition for it (``done``; ``infos[k]["terminal_observation"]`` is its
final observation; at the time limit also ``"TimeLimit.truncated"`` so SB3 bootstraps).
SB3 must keep stepping every sub-env, so until the whole team has ended that sub-env
returns *padding* steps: observation all zeros (never a real observation: its heading
features are sin = cos = 0), reward 0, ``done=True`` and ``infos[k]["padding"] = True``.
Each padding step is a one-step episode of reward 0 that bootstraps from nothing, so it
never enters the return or value target of a real transition; a learner that wants to drop
them (a custom buffer) finds them flagged. ``padding_fraction`` says how much of the
experience they were. Actions given for a padding step are ignored.

**Team auto-reset**: when every agent of team b has ended, all its sub-envs return the first
observation of the team's next episode (SB3's convention), the infos of that step carry
``"team_metrics"`` (``CoopCore.online_metrics``: arrival spread, heading error, max overload
change, min separation, success; None where undefined: spread and heading unless every UAV
arrived) and agent 0's info ``"is_success"``.

**Infos**: a sub-env that flies on gets ``FLYING_INFO``, one empty dict shared by all of
them that refuses changes (``TypeError``; copy it to add keys); a sub-env that is done gets a
dict of its own, which SB3's wrappers may write into.

**Seeding**: ``seed(s)`` (or ``seed=`` at construction) makes team b's episodes those of
``uav_coop_v0`` reset with ``seed=s + b`` and then without a seed (the VecEnv/ParallelEnv
equivalence test holds this). ``plan_pool > 0`` draws each episode's geometry from a pool
of that many pre-planned ones (``plan_pool.py``): needed for speed at large B (a plan costs
more than a whole batched step), but it breaks the one-to-one match with the ParallelEnv.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces

try:
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv
except ImportError as err:  # pragma: no cover - exercised only without the extra
    raise ImportError("uav_coop_env.envs.vector needs stable-baselines3: "
                      "pip install 'uav_coop_env[train]'") from err

import uav_coop_env.envs.registration  # noqa: F401  (importing any face registers the Gymnasium ids)
from uav_coop_env.common.config_fields import check_seed
from uav_coop_env.sim._step_kernels import first_nonfinite_row, vector_step_tally, zero_inactive
from uav_coop_env.sim.actions import numeric_actions
from uav_coop_env.sim.core import CoopCore
from uav_coop_env.sim.metrics import finite_or_none
from uav_coop_env.sim.plan_pool import PlanPool
from uav_coop_env.tasks import make_config


class FlyingInfo(dict):
    """The info of a sub-env that flies on this step: empty, and one object shared by all of
    them, so it refuses every change (``TypeError``); ``dict(info)`` or ``info.copy()`` is a
    plain dict to add to. Read like any empty dict (``get``, ``in``, ``len``, iteration).

    Why shared: at 16,384 sub-envs a fresh dict each, made and freed every step, cost a tenth
    of the step. Stable-Baselines3's wrappers write only into the infos of sub-envs that are
    done (``terminal_observation``, ``episode``), and those get dicts of their own."""

    __slots__ = ()

    def _refuse(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError("CoopVecEnv: the info of a sub-env that flies on is one read-only empty "
                        "dict shared by all of them; copy it first (dict(info)) to add keys")

    __setitem__ = __delitem__ = __ior__ = _refuse
    update = setdefault = pop = popitem = clear = _refuse

    def __reduce__(self) -> tuple[Any, ...]:
        return (_flying_info, ())


def _flying_info() -> FlyingInfo:
    """The one ``FlyingInfo`` (what an unpickled one becomes)."""
    return FLYING_INFO


#: Every flying sub-env's info, every step.
FLYING_INFO = FlyingInfo()


class CoopVecEnv(VecEnv):
    """B teams of ``uav_coop_v0`` as ``B * N`` parameter-shared SB3 sub-envs.

    Args:
        n_teams: B, teams (episodes) stepped together; ``num_envs = B * N``.
        seed: base seed (team b uses ``seed + b``); None draws fresh entropy.
        plan_pool: 0 plans every episode (exact ParallelEnv semantics); P > 0 draws the
            geometry from P pre-planned ones (fast resets), or pass a ``PlanPool``.
        **env_kwargs: any ``EnvConfig`` field (as for ``uav_coop_v0.parallel_env``).
    """

    def __init__(self, n_teams: int = 1, seed: int | None = None,
                 plan_pool: int | PlanPool = 0, **env_kwargs: Any) -> None:
        if not isinstance(n_teams, int | np.integer) or isinstance(n_teams, bool) \
                or not 1 <= n_teams <= 1_000_000:
            raise ValueError(f"n_teams must be an int in [1, 1000000]; got {n_teams!r}")
        self.config = make_config(**env_kwargs)
        if self.config.render_mode is not None:
            raise ValueError("CoopVecEnv does not render; use uav_coop_v0 for render_mode")
        seed = check_seed(seed)
        pool: PlanPool | None
        if isinstance(plan_pool, PlanPool):
            pool = plan_pool
        elif isinstance(plan_pool, int | np.integer) and not isinstance(plan_pool, bool) \
                and plan_pool >= 0:
            pool = (PlanPool.build(self.config, int(plan_pool),
                                   np.random.default_rng([seed if seed is not None else 0,
                                                          0x9001]),
                                   progress=plan_pool >= 256) if plan_pool else None)
        else:
            raise ValueError(f"plan_pool must be an int >= 0 or a PlanPool; got {plan_pool!r}")
        self.n_teams, self.n_agents = int(n_teams), self.config.n_uavs
        self.core = CoopCore(self.config, batch=self.n_teams, record=False, pool=pool)
        low, high = self.core.layout.bounds()
        super().__init__(self.n_teams * self.n_agents, spaces.Box(low, high, dtype=np.float32),
                         spaces.Box(-1.0, 1.0, (2,), np.float32))
        self.render_mode = None
        self.possible_agents = [f"uav_{i}" for i in range(self.n_agents)]
        self._base_seed = seed
        self._team_rngs: list[np.random.Generator] = []
        self._actions: np.ndarray | None = None
        self._started = time.perf_counter()
        self._steps_total = 0
        self._steps_padding = 0

    # ----- seeding and reset ------------------------------------------------------------------
    def seed(self, seed: int | None = None) -> Sequence[int | None]:
        """Seed the next ``reset()``: team b gets ``seed + b`` (one entry per sub-env)."""
        self._base_seed = check_seed(seed)
        if self._base_seed is None:
            return [None] * self.num_envs
        return [self._base_seed + k // self.n_agents for k in range(self.num_envs)]

    def reset(self) -> np.ndarray:
        """Start every team afresh; returns ``(B * N, obs)`` float32."""
        if self._base_seed is None:
            entropy = int(np.random.SeedSequence().entropy)  # type: ignore[arg-type]
            self._team_rngs = [np.random.default_rng([entropy, b]) for b in range(self.n_teams)]
        else:
            self._team_rngs = [np.random.default_rng(self._base_seed + b)
                               for b in range(self.n_teams)]
            self._base_seed = None  # later resets continue the streams (as env.reset() does)
        # Episode k of a team uses its k-th spawned generator, like uav_coop_v0's reset().
        obs = self.core.reset([rng.spawn(1)[0] for rng in self._team_rngs])
        self._returns = np.zeros((self.n_teams, self.n_agents))
        self._lengths = np.zeros((self.n_teams, self.n_agents), dtype=np.int64)
        self.reset_infos = [{} for _ in range(self.num_envs)]
        return obs.reshape(self.num_envs, -1)

    # ----- stepping ---------------------------------------------------------------------------
    def step_async(self, actions: np.ndarray) -> None:
        a = numeric_actions(actions, "actions")
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2); got {a.shape}")
        k = first_nonfinite_row(a)
        if k >= 0:
            raise ValueError(f"action of sub-env {k} (team {k // self.n_agents}, "
                             f"{self.possible_agents[k % self.n_agents]}) must be finite; "
                             f"got {a[k].tolist()}")
        self._actions = a

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._actions is None:
            raise RuntimeError("call step_async (or step) before step_wait")
        core, n = self.core, self.n_agents
        flying = core.active.copy()
        res = core.step(self._actions.reshape(self.n_teams, n, 2))
        self._actions = None
        rewards = np.empty((self.n_teams, n), dtype=np.float32)
        dones = np.empty((self.n_teams, n), dtype=bool)
        self._steps_padding += vector_step_tally(flying, res.rewards,
                                                 res.terminated | res.truncated,
                                                 self._returns, self._lengths, rewards, dones)
        self._steps_total += self.num_envs
        # A fresh array each step: the agents that ended take their copies below, then the
        # ones no longer flying read zeros, in place (np.where would copy every agent's).
        obs = res.observations

        # Sub-envs that fly on share one read-only empty info (FlyingInfo); each that is done
        # gets a dict of its own below.
        infos: list[dict[str, Any]] = [FLYING_INFO] * self.num_envs
        zeros = np.zeros(obs.shape[2], dtype=np.float32)
        elapsed = round(time.perf_counter() - self._started, 6)
        ended = np.flatnonzero(dones)
        was_flying = flying.reshape(-1)[ended]
        # Padding (agents that had ended before): most of the ends in a long run, so sorted
        # out by one array operation and given their dicts whole.
        for k in ended[~was_flying].tolist():
            infos[k] = {"terminal_observation": zeros, "padding": True}
        for k in ended[was_flying].tolist():
            b, i = divmod(k, n)
            info = infos[k] = {}
            info["terminal_observation"] = obs[b, i].copy()
            if res.truncated[b, i]:
                info["TimeLimit.truncated"] = True
            info["episode"] = {"r": float(self._returns[b, i]),
                               "l": int(self._lengths[b, i]), "t": elapsed}
        ended_teams = np.empty(self.n_teams, dtype=bool)
        zero_inactive(obs, core.active, ended_teams)
        team_done = np.flatnonzero(ended_teams)
        if team_done.size:
            for b in team_done.tolist():
                metrics = finite_or_none(core.online_metrics(b))  # no NaN in infos
                for i in range(n):
                    infos[b * n + i]["team_metrics"] = metrics
                infos[b * n]["is_success"] = metrics["success"]
            core.reset_episodes(team_done, [self._team_rngs[b].spawn(1)[0]
                                            for b in team_done.tolist()])
            obs[team_done] = core.observations_of(team_done)
            self._returns[team_done] = 0.0
            self._lengths[team_done] = 0
        return obs.reshape(self.num_envs, -1), rewards.reshape(-1), dones.reshape(-1), infos

    @property
    def padding_fraction(self) -> float:
        """Share of all sub-env steps so far that were padding (agent already ended)."""
        return self._steps_padding / max(self._steps_total, 1)

    # ----- the rest of the VecEnv interface -----------------------------------------------------
    def close(self) -> None:
        pass

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        """The attribute, shared by every sub-env (they are one batched environment)."""
        value = getattr(self.config, attr_name) if hasattr(self.config, attr_name) \
            else getattr(self, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        raise AttributeError(f"CoopVecEnv sub-envs share one configuration; cannot set "
                             f"{attr_name!r} per sub-env (build a new CoopVecEnv)")

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        raise AttributeError(f"CoopVecEnv has no per-sub-env methods ({method_name!r}); its "
                             f"sub-envs are agents of one batched environment")

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]
