"""``uav_coop_v0``: the PettingZoo ParallelEnv over the batched core (B = 1).

Agents ``uav_0 ... uav_{N-1}`` fly from 20-22 km out to evenly spaced slots on a ring around
the target, each to arrive at the same time heading at the centre (Liu, Fan & Hao 2026).

**Action** (per agent, ``Box(-1, 1, (2,), float32)``), mode ``action_mode``:
- ``"absolute"``: overload command ``a0 * n_max`` (n_max = 1, Table 2) and speed command
  ``V0 (1 + 0.2 a1)``, i.e. a1 maps linearly onto [0.8, 1.2] V0 (an absolute speed, not a rate).
- ``"residual"``: the action is added to the reference-path follower's nominal command at
  V0 (``residual_nominal``: the vector-field follower of the scripted baselines by default,
  or L1 guidance; ``guidance.py``): ``n = n_nom + s0 a0 n_max``, ``V = V0 + 0.2 s1 V0 a1``
  with ``(s0, s1) = residual_scale`` (default 1, 1), so the zero action flies the plan.
Actions outside [-1, 1] are clipped, commands then clipped to the limits; NaN/inf or a wrong
shape raise ValueError naming the agent. An action for an agent that has already left is
ignored; a missing action for a live agent, or an unknown agent name, raises ValueError.

**Observation**: see ``observation.py`` (fixed size for any N, float32, inside its bounds).
``state()`` concatenates, for every possible agent in order, an alive flag and its
observation (zeros once it has left).

**Reward**: see ``rewards.py``; each term is in the infos (``reward_<term>``).

**Infos** (``info_level="flat"``, the default): every agent's info has the keys
``FLAT_INFO_KEYS`` at reset and at every step, each a finite Python number: ``arrived``,
``collided``, ``lost`` (this step; ``lost``: a "lost" fault, ``faults.py``),
``arrival_time_s`` and ``terminal_heading_error_deg`` (-1 until the agent arrived),
``planned_arrival_s``, ``overload_bias``, ``observation_clipped`` (components
of this observation clipped to their bounds) and one ``reward_<term>`` per reward term (0 at
reset). Nothing is NaN, so infos compare with ``==`` and stack into tensors.
``info_level="full"`` adds the nested forms: ``reward_terms``, ``arrival_pose`` and, at the
last step, ``episode_metrics`` (None where a metric is undefined).

**Episode end**: an agent terminates when it arrives (first closest approach to its slot
within ``capture_radius_m``, time and pose interpolated inside the step), collides (< 50 m,
both agents) or is lost (``fault="lost"``); all are truncated after ``max_cycles`` steps.
Agents that end leave ``env.agents``. ``env.unwrapped.episode_metrics`` holds the episode
metrics after the end (over the UAVs not lost; spread and heading NaN unless every one of
them arrived), and ``env.unwrapped.trajectory`` the
recorded trajectory.

**Arguments**: every field of ``EnvConfig`` (unknown keywords raise ValueError).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from uav_coop_env.common.config_fields import check_seed
from uav_coop_env.sim._step_kernels import first_nonfinite_row
from uav_coop_env.sim.actions import absolute_actions_for_commands, numeric_actions
from uav_coop_env.sim.core import CoopCore
from uav_coop_env.sim.metrics import finite_or_none
from uav_coop_env.sim.rewards import TERMS
from uav_coop_env.sim.team_view import TeamView
from uav_coop_env.tasks import make_config

_REWARD_KEYS = tuple(f"reward_{name}" for name in TERMS)
#: The keys of every agent's info with ``info_level="flat"``, at reset and at every step.
FLAT_INFO_KEYS = ("arrived", "collided", "lost", "arrival_time_s",
                  "terminal_heading_error_deg",
                  "planned_arrival_s", "overload_bias", "observation_clipped") + _REWARD_KEYS
#: What a flat info holds for a value that does not exist yet (no NaN in infos).
NOT_YET = -1.0


class raw_env(ParallelEnv):  # noqa: N801, D101 (PettingZoo naming; its __doc__ is the module's)
    __doc__ = __doc__
    metadata = {"name": "uav_coop_v0", "render_modes": ["human", "rgb_array"],
                "render_fps": 10, "is_parallelizable": True}

    def __init__(self, **kwargs: Any) -> None:
        self.config = make_config(**kwargs)
        self.render_mode = self.config.render_mode
        self.possible_agents = [f"uav_{i}" for i in range(self.config.n_uavs)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self.core = CoopCore(self.config, batch=1)
        self._team = TeamView(self.core)
        self.max_cycles = self.config.max_cycles
        low, high = self.core.layout.bounds()
        obs_space = spaces.Box(low, high, dtype=np.float32)
        self.observation_spaces = {a: obs_space for a in self.possible_agents}
        self.action_spaces = {a: spaces.Box(-1.0, 1.0, (2,), np.float32)
                              for a in self.possible_agents}
        n = self.config.n_uavs
        self.state_space = spaces.Box(np.tile(np.concatenate([[0.0], low]), n).astype(np.float32),
                                      np.tile(np.concatenate([[1.0], high]), n).astype(np.float32),
                                      dtype=np.float32)
        self._np_random: np.random.Generator | None = None
        self._renderer = None
        self._episode_metrics: dict[str, float] | None = None
        self._metrics_due = False  # the episode ended and its metrics are not computed yet
        self._obs = None

    # PettingZoo asks for these by agent; they are built once (an lru_cache would keep
    # every env alive).
    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Box:
        return self.action_spaces[agent]

    @property
    def observation_layout(self):
        """``ObservationLayout``: feature names, slices and bounds."""
        return self.core.layout

    @property
    def plan(self):
        """The static cooperative plan of the current episode."""
        return self.core.plans[0]

    @property
    def reference_paths(self):
        """Each agent's reference path (``ReferencePath``), in agent order."""
        return self.core.plans[0].reference_paths

    @property
    def trajectory(self):
        """``metrics.Trajectory`` recorded so far."""
        return self.core.trajectory(0)

    # What scripted planners read of the team (sim/team_view.py) ------------------------
    @property
    def team(self) -> TeamView:
        """The team as a scripted policy may read it: poses, airspeeds, ground velocities,
        the wind estimate, the plan, the reference paths and the progress along them, each
        read-only, in agent order (``TeamView``)."""
        return self._team

    def agent_index(self, agent: str) -> int:
        """Index of ``agent`` in ``possible_agents`` (and in the team's arrays)."""
        return self._index[agent]

    @property
    def scenario(self):
        """The ``Scenario`` of the current episode (starts, target, wind)."""
        return self.core.scenarios[0]

    @property
    def overload_bias(self) -> np.ndarray:
        """``(N,)`` actuator bias b drawn for this episode (executed = (1 + b) command)."""
        return self.core.bias[0].copy()

    def action_for_command(self, n_z: np.ndarray, speed_mps: np.ndarray) -> np.ndarray:
        """``(N, 2)`` absolute-mode actions that command overload ``n_z`` and airspeed
        ``speed_mps`` (the inverse of the action mapping; clipped to [-1, 1])."""
        if self.config.action_mode != "absolute":
            raise ValueError("action_for_command needs action_mode='absolute'")
        return absolute_actions_for_commands(n_z, speed_mps, self.core.limits)

    def reset(self, seed: int | None = None, options: dict | None = None):
        seed = check_seed(seed)
        if seed is not None or self._np_random is None:
            self._np_random = np.random.default_rng(seed)
        # Unknown option keys are tolerated (pettingzoo's parallel_api_test sends some).
        self.core.max_cycles = self.max_cycles = self._checked_max_cycles()
        obs = self.core.reset([self._np_random.spawn(1)[0]])[0]
        self.agents = list(self.possible_agents)
        self._episode_metrics, self._metrics_due = None, False
        self._obs = obs
        observations = {a: obs[i] for i, a in enumerate(self.agents)}
        n = len(self.possible_agents)
        nobody = [False] * n
        infos = self._infos(self.agents, [[0.0] * len(TERMS)] * n, nobody, nobody, nobody)
        return observations, infos

    @property
    def episode_metrics(self) -> dict[str, float] | None:
        """The ended episode's metrics (``metrics.episode_metrics``: over the UAVs not lost;
        spread and heading NaN unless every one of them arrived); None before its end and
        after the next reset. Computed on first reading (a few milliseconds from the record),
        so a loop that never reads them does not pay for them."""
        if self._metrics_due:
            self._episode_metrics, self._metrics_due = self.core.metrics(0), False
        return self._episode_metrics

    def _infos(self, agents: list[str], term_rows: list[list[float]], arrived: list[bool],
               collided: list[bool], lost: list[bool]) -> dict[str, dict[str, Any]]:
        """Each of ``agents``' info (``FLAT_INFO_KEYS``; the nested extras with "full"), from
        per-agent rows (index i of ``uav_i``); each array is turned into Python numbers once."""
        core = self.core
        heading = core.terminal_heading_errors_deg()[0].tolist() if any(arrived) else None
        arrival_time, bias = core.arrival_time[0].tolist(), core.bias[0].tolist()
        clipped, planned = core.obs_clipped[0].tolist(), float(core.planned_arrival_s[0])
        full = self.config.info_level == "full"
        infos = {}
        for agent in agents:
            i = self._index[agent]
            info: dict[str, Any] = {
                "arrived": arrived[i], "collided": collided[i], "lost": lost[i],
                "arrival_time_s": arrival_time[i] if arrived[i] else NOT_YET,
                "terminal_heading_error_deg": heading[i] if heading and arrived[i] else NOT_YET,
                "planned_arrival_s": planned, "overload_bias": bias[i],
                "observation_clipped": clipped[i],
            }
            # No strict= (the row is len(TERMS) long by construction): a keyword argument
            # to zip costs a fifth of the info, which is built for every agent at every step.
            info.update(zip(_REWARD_KEYS, term_rows[i]))  # noqa: B905
            if full:
                info["reward_terms"] = dict(zip(TERMS, term_rows[i], strict=True))
                if arrived[i]:
                    info["arrival_pose"] = tuple(float(v) for v in core.arrival_pose[0, i])
            infos[agent] = info
        return infos

    def _checked_max_cycles(self) -> int:
        """``max_cycles`` (wrappers may set the attribute) as an int, or the ValueError that
        says it must be at least 1 (the time feature is steps / max_cycles)."""
        cycles = int(self.max_cycles)
        if cycles < 1:
            raise ValueError(f"max_cycles must be >= 1; got {self.max_cycles!r}")
        return cycles

    def check_action(self, agent: str, action: object) -> np.ndarray:
        """``action`` of live ``agent`` as a float64 (2,) array, or the ``TypeError`` /
        ``ValueError`` naming the agent (numbers only, shape (2,), finite). Changes nothing."""
        a = numeric_actions(action, f"action of {agent}")
        if a.shape != (2,):
            raise ValueError(f"action of {agent} must have shape (2,); got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"action of {agent} must be finite; got {a.tolist()}")
        return a

    def _action_array(self, actions: dict) -> np.ndarray:
        if not isinstance(actions, dict):
            raise TypeError(f"actions must be a dict agent -> action; got {type(actions).__name__}")
        fast = self._checked_together(actions)
        if fast is not None and len(fast) == len(self.possible_agents):
            return fast[None]  # everyone flies: in their order
        arr = np.zeros((1, len(self.possible_agents), 2))
        if fast is not None:
            arr[0, [self._index[a] for a in self.agents]] = fast
            return arr
        for agent, action in actions.items():
            if agent not in self._index:
                raise ValueError(f"unknown agent {agent!r}; agents are {self.possible_agents}")
            if agent not in self.agents:
                continue  # documented: actions for agents that have left are ignored
            arr[0, self._index[agent]] = self.check_action(agent, action)
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise ValueError(f"missing actions for live agents {missing}")
        return arr

    def _checked_together(self, actions: dict) -> np.ndarray | None:
        """The live agents' actions as one float64 ``(live, 2)`` array when they are exactly
        the live agents', numeric numpy arrays, and pass ``check_action``'s checks taken all
        at once (shape (2,), finite); else None, and ``_action_array`` checks them one by
        one, so an error names its agent."""
        if len(actions) != len(self.agents):
            return None
        try:
            values = [actions[a] for a in self.agents]
        except KeyError:
            return None
        # Numeric arrays only: stacked together, booleans or strings would become numbers.
        # (A loop, and the compiled finiteness check: this runs at every step.)
        for v in values:
            if type(v) is not np.ndarray or v.dtype.kind not in "iuf":
                return None
        try:
            batch = np.array(values, dtype=np.float64)
        except ValueError:  # arrays of different shapes
            return None
        if batch.shape != (len(self.agents), 2) or first_nonfinite_row(batch) >= 0:
            return None
        return batch

    def step(self, actions: dict):
        if not self.agents:
            # SuperSuit's black_death calls step({}) once more after the last agent ended.
            return {}, {}, {}, {}, {}
        arr = self._action_array(actions)
        self.core.max_cycles = self._checked_max_cycles()
        res = self.core.step(arr)
        obs = res.observations[0]
        self._obs = obs
        observations, rewards, terms, truncs = {}, {}, {}, {}
        # One conversion to Python floats/bools per array (SB3/RLlib want Python scalars),
        # and the rows as views made at once: this runs at every step.
        obs_rows, reward_list = list(obs), res.rewards[0].tolist()
        term_list, trunc_list = res.terminated[0].tolist(), res.truncated[0].tolist()
        term_rows = res.terms[:, 0, :].T.tolist()  # per agent, in TERMS order
        staying = []
        for agent in self.agents:
            i = self._index[agent]
            observations[agent] = obs_rows[i]
            rewards[agent] = reward_list[i]
            terms[agent] = term_list[i]
            truncs[agent] = trunc_list[i]
            if not (term_list[i] or trunc_list[i]):
                staying.append(agent)
        infos = self._infos(self.agents, term_rows, res.arrived[0].tolist(),
                            res.collided[0].tolist(), res.lost[0].tolist())
        self.agents = staying
        if not self.agents:
            self._metrics_due = True  # computed when read, unless the infos carry them now
            if self.config.info_level == "full":
                metrics = self.core.metrics(0)
                self._episode_metrics, self._metrics_due = metrics, False
                for info in infos.values():
                    info["episode_metrics"] = finite_or_none(metrics)
        if self.render_mode == "human":
            self.render()
        return observations, rewards, terms, truncs, infos

    def state(self) -> np.ndarray:
        n, obs = len(self.possible_agents), self._obs
        if obs is None:
            raise RuntimeError("call reset() before state()")
        alive = np.array([a in self.agents for a in self.possible_agents], dtype=np.float32)
        body = np.where(alive[:, None] > 0, obs, 0.0).astype(np.float32)
        return np.concatenate([alive[:, None], body], axis=1).reshape(n * (obs.shape[1] + 1))

    def render(self):
        if self.render_mode is None:
            return None
        if self._obs is None:
            raise RuntimeError("call reset() before render()")
        if self._renderer is None:
            from uav_coop_env.envs.render import Renderer

            self._renderer = Renderer(self.render_mode)
        return self._renderer.frame(self.core)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_renderer"] = None  # figures do not pickle; a new one is made on demand
        return state
