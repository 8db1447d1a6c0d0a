"""API fuzzing: Hypothesis state machines over the four public faces (ParallelEnv, AEC,
Gymnasium, CoopVecEnv) drive random sequences of resets, steps with valid, clipped, missing,
extra, NaN, wrong-shape, wrong-type and departed-agent actions, render, state, pickling
mid-episode and close (then use after close, which is allowed: ``close`` only releases the
renderer).

Invariants:
- every rejected call raises ``ValueError`` / ``TypeError`` whose message names the agent or
  the field, and leaves the environment byte-for-byte as it was (its pickle is unchanged);
- every accepted call returns observations inside their spaces;
- the same seed and call sequence gives the same results: replayed on a fresh environment at
  the end of every run, and in a fresh interpreter for fixed sequences.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import subprocess
import sys
import textwrap
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, precondition, rule

from uav_coop_env import uav_coop_v0
from uav_coop_env.envs.centralized import UAVCoopCentralEnv

pytest.importorskip("stable_baselines3")
from uav_coop_env.envs.vector import CoopVecEnv  # noqa: E402

#: The lost-UAV task with its fault early: one agent departs mid-episode, so departed-agent
#: calls are reached; turbulence and lossy links are left to the soak.
ENV = {"task": "faults-lost", "plant": "point_mass", "max_cycles": 25,
       "fault_time_range_s": (1.0, 6.0)}
#: Kinds of step call; the first three are accepted, the rest refused.
KINDS = ("valid", "clipped", "departed", "missing", "extra", "nan", "wrong_shape",
         "wrong_type")
ACCEPTED = KINDS[:3]
WRONG_TYPES = ("x", "1", None, ["0.5", "0"], {"n": 0.0}, [True, False])


def _digest(*parts: Any) -> str:
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, dict):
            for k in sorted(part):
                h.update(str(k).encode())
                h.update(np.asarray(part[k], dtype=np.float64).tobytes())
        else:
            h.update(np.asarray(part, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def _action(kind: str, value: float) -> Any:
    """One agent's action of ``kind`` (``value`` in [-1, 1] picks among the variants)."""
    k = int((value + 1) * 2.5) % 6
    return {"valid": np.array([value, -value / 2], np.float32),
            "clipped": np.array([5 * value + np.sign(value) * 1.5, -3.0], np.float32),
            "nan": np.array([[np.nan, 0.0], [0.0, np.inf], [-np.inf, 1.0]][k % 3]),
            "wrong_shape": [np.zeros(3), np.zeros((1, 2)), np.zeros(0), 0.5][k % 4],
            "wrong_type": WRONG_TYPES[k]}[kind]


class Face:
    """One public face behind one interface: calls built from a kind and a value."""

    name = ""

    def __init__(self) -> None:
        self.env = self.make()

    def make(self) -> Any:
        raise NotImplementedError

    def reset(self, seed: int) -> Any:
        raise NotImplementedError

    def can_step(self) -> bool:
        raise NotImplementedError

    def step(self, kind: str, value: float) -> Any:
        """The call for ``kind``; returns what must be inside the observation space."""
        raise NotImplementedError

    def applies(self, kind: str) -> bool:
        """Whether ``kind`` can be formed now (e.g. "departed" needs a departed agent)."""
        return True

    def check_observation(self, obs: Any) -> None:
        raise NotImplementedError

    def state(self) -> Any:
        return None

    def render(self) -> Any:
        return self.env.render()

    def snapshot(self) -> bytes:
        return pickle.dumps(self.env)

    #: What a refusal of the last call must name (the agent, or the field), set by ``step``.
    expect = ""

    @property
    def raw(self) -> Any:
        return self.env


class ParallelFace(Face):
    name = "parallel"

    def make(self) -> Any:
        return uav_coop_v0.parallel_env(render_mode="rgb_array", **ENV)

    def reset(self, seed: int) -> Any:
        obs, _ = self.env.reset(seed=seed)
        return obs

    def can_step(self) -> bool:
        return bool(self.env.agents)

    def applies(self, kind: str) -> bool:
        return kind != "departed" or len(self.env.agents) < len(self.env.possible_agents)

    def step(self, kind: str, value: float) -> Any:
        env = self.env
        live = list(env.agents)
        acts = {a: _action("valid", value * (k + 1) / len(live)) for k, a in enumerate(live)}
        victim = live[int(abs(value) * 97) % len(live)]
        self.expect = "uav_99" if kind == "extra" else victim
        if kind == "clipped":
            acts[victim] = _action("clipped", value)
        elif kind == "departed":
            gone = [a for a in env.possible_agents if a not in live]
            acts[gone[0]] = _action("nan", value)  # ignored, whatever it holds
        elif kind == "missing":
            del acts[victim]
        elif kind == "extra":
            acts["uav_99"] = _action("valid", value)
        elif kind in ("nan", "wrong_shape", "wrong_type"):
            acts[victim] = _action(kind, value)
        obs, rewards, *_ = env.step(acts)
        return obs, rewards

    def check_observation(self, out: Any) -> None:
        obs = out[0] if isinstance(out, tuple) else out
        for agent, o in obs.items():
            assert self.env.observation_space(agent).contains(o), agent

    def state(self) -> Any:
        s = self.env.state()
        assert self.env.state_space.contains(s)
        return s


class AECFace(ParallelFace):
    name = "aec"

    def make(self) -> Any:
        return uav_coop_v0.env(render_mode="rgb_array", **ENV)

    @property
    def raw(self) -> Any:
        return self.env.unwrapped

    def reset(self, seed: int) -> Any:
        self.env.reset(seed=seed)
        agent = self.env.agent_selection
        return {agent: self.env.observe(agent)}

    def can_step(self) -> bool:
        return bool(self.env.agents)

    def _ended(self) -> bool:
        agent = self.env.agent_selection
        return self.env.terminations[agent] or self.env.truncations[agent]

    def applies(self, kind: str) -> bool:
        if kind in ("extra",):
            return False  # one action per turn: nothing to add
        return self._ended() == (kind == "departed") or kind in ("nan", "wrong_type")

    def step(self, kind: str, value: float) -> Any:
        self.expect = self.env.agent_selection
        if kind == "departed":
            self.env.step(None)
        elif kind == "missing":
            self.env.step(None)  # a live agent's turn without an action
        elif self._ended():
            self.env.step(_action(kind, value))  # anything but None is refused
        else:
            self.env.step(_action("valid" if kind == "valid" else kind, value))
        agent = self.env.agent_selection
        return {agent: self.env.observe(agent)} if self.env.agents else {}


class GymFace(Face):
    name = "gymnasium"

    def make(self) -> Any:
        self.done = True
        return UAVCoopCentralEnv(render_mode="rgb_array", **ENV)

    @property
    def raw(self) -> Any:
        return self.env.parallel

    def reset(self, seed: int) -> Any:
        obs, _ = self.env.reset(seed=seed)
        self.done = False
        return obs

    def can_step(self) -> bool:
        return not self.done

    def applies(self, kind: str) -> bool:
        raw = self.env.parallel
        if kind == "departed":
            return len(raw.agents) < len(raw.possible_agents)
        return kind not in ("missing", "extra")  # one vector: only its shape can be wrong

    def step(self, kind: str, value: float) -> Any:
        n = len(self.env.agents)
        a = np.tile(_action("valid", value), n)
        slot = int(abs(value) * 97) % n
        self.expect = f"agent {self.env.agents[slot]}" if kind == "nan" else "action"
        if kind == "clipped":
            a[2 * slot: 2 * slot + 2] = _action("clipped", value)
        elif kind == "departed":
            gone = [i for i, ag in enumerate(self.env.agents) if ag not in self.raw.agents]
            a[2 * gone[0]: 2 * gone[0] + 2] = [value * 7, -9.0]  # ignored
        elif kind == "nan":
            a = a.astype(np.float64)
            a[2 * slot] = np.nan
        elif kind == "wrong_shape":
            a = np.zeros(2 * n + 1)
        elif kind == "wrong_type":
            a = ["x"] * (2 * n)
        obs, reward, terminated, truncated, _ = self.env.step(a)
        self.done = terminated or truncated
        return obs, reward

    def check_observation(self, out: Any) -> None:
        obs = out[0] if isinstance(out, tuple) else out
        assert self.env.observation_space.contains(obs)


class VecFace(Face):
    name = "vecenv"

    def make(self) -> Any:
        return CoopVecEnv(n_teams=2, seed=0, plan_pool=0, **ENV)

    @property
    def raw(self) -> Any:
        return self.env

    def reset(self, seed: int) -> Any:
        self.env.seed(seed)
        return self.env.reset()

    def can_step(self) -> bool:
        return getattr(self, "_started", False)

    def applies(self, kind: str) -> bool:
        return kind not in ("missing", "extra", "departed")

    def step(self, kind: str, value: float) -> Any:
        env = self.env
        a = np.tile(_action("valid", value), (env.num_envs, 1))
        row = int(abs(value) * 97) % env.num_envs
        self.expect = f"sub-env {row}" if kind == "nan" else "actions"
        if kind == "clipped":
            a[row] = _action("clipped", value)
        elif kind == "nan":
            a = a.astype(np.float64)
            a[row, 1] = np.inf
        elif kind == "wrong_shape":
            a = np.zeros((env.num_envs + 1, 2))
        elif kind == "wrong_type":
            a = np.full((env.num_envs, 2), "a")
        obs, rewards, _, _ = env.step(a)
        return obs, rewards

    def check_observation(self, out: Any) -> None:
        obs = out[0] if isinstance(out, tuple) else out
        assert obs.dtype == np.float32 and obs.shape == (self.env.num_envs,
                                                         *self.env.observation_space.shape)
        assert all(self.env.observation_space.contains(o) for o in obs)

    def render(self) -> Any:
        return None  # the VecEnv does not render (refused at construction)


FACES = {f.name: f for f in (ParallelFace, AECFace, GymFace, VecFace)}


def apply(face: Face, op: tuple) -> str:
    """Run one call on ``face``; returns its transcript entry (what a replay must reproduce).

    Checks the invariants of the module docstring for this call."""
    what = op[0]
    if what == "reset":
        obs = face.reset(op[1])
        if isinstance(face, VecFace):
            face._started = True
        face.check_observation(obs)
        return f"reset {_digest(*_flat(obs))}"
    if what == "step":
        kind, value = op[1], op[2]
        before = face.snapshot()
        try:
            out = face.step(kind, value)
        except (ValueError, TypeError) as exc:
            assert kind not in ACCEPTED, f"{face.name}: {kind} refused: {exc}"
            message = str(exc)
            assert face.expect in message, f"{face.name}: {message!r} names no {face.expect!r}"
            assert face.snapshot() == before, f"{face.name}: a refused {kind} changed the env"
            return f"refused {type(exc).__name__} {message}"
        assert kind in ACCEPTED, f"{face.name}: a {kind} action was accepted"
        face.check_observation(out)
        return f"step {_digest(*_flat(out))}"
    if what == "render":
        frame = face.render()
        assert frame is None or (frame.ndim == 3 and frame.shape[2] == 3)
        return f"render {None if frame is None else frame.shape}"
    if what == "state":
        s = face.state()
        return f"state {None if s is None else _digest(s)}"
    if what == "pickle":
        face.env = pickle.loads(pickle.dumps(face.env))
        return "pickle"
    if what == "close":
        face.env.close()
        return "close"
    raise AssertionError(op)


def _flat(out: Any) -> list[Any]:
    parts = out if isinstance(out, tuple) else (out,)
    return [p if isinstance(p, dict) else np.asarray(p, dtype=np.float64) for p in parts]


class FaceMachine(RuleBasedStateMachine):
    face_class: type[Face] = ParallelFace

    def __init__(self) -> None:
        super().__init__()
        self.face = self.face_class()
        self.ops: list[tuple] = []
        self.transcript: list[str] = []

    def _do(self, op: tuple) -> None:
        self.ops.append(op)
        self.transcript.append(apply(self.face, op))

    @initialize(seed=st.integers(0, 2**31 - 1))
    def first_reset(self, seed: int) -> None:
        self._do(("reset", seed))

    @rule(seed=st.integers(0, 50))
    def reset(self, seed: int) -> None:
        self._do(("reset", seed))

    @precondition(lambda self: self.face.can_step())
    @rule(kind=st.sampled_from(KINDS), value=st.floats(-1, 1, allow_nan=False))
    def step(self, kind: str, value: float) -> None:
        if self.face.applies(kind):
            self._do(("step", kind, value))

    @precondition(lambda self: self.face.can_step())
    @rule(value=st.floats(-1, 1, allow_nan=False), n=st.integers(1, 15))
    def fly(self, value: float, n: int) -> None:
        """Several valid steps, so that agents arrive, collide, depart and episodes end."""
        for _ in range(n):
            if not self.face.can_step():
                break
            self._do(("step", "valid" if self.face.applies("valid") else "departed", value))

    @rule()
    def render(self) -> None:
        self._do(("render",))

    @rule()
    def state(self) -> None:
        self._do(("state",))

    @rule()
    def pickle_round_trip(self) -> None:
        self._do(("pickle",))

    @rule()
    def close(self) -> None:
        self._do(("close",))

    def teardown(self) -> None:
        # The same calls on a fresh environment give the same results.
        fresh = self.face_class()
        assert [apply(fresh, op) for op in self.ops] == self.transcript


#: Runs per face; ``UAV_COOP_FUZZ_EXAMPLES=500 python -m pytest tests/test_fuzz_api.py`` for
#: a longer hunt.
SETTINGS = settings(max_examples=int(os.environ.get("UAV_COOP_FUZZ_EXAMPLES", "12")),
                    stateful_step_count=20, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


# One machine and one unittest case per face: TestParallelFace, TestAECFace, TestGymFace,
# TestVecFace.
for _face in FACES.values():
    _machine = type(f"{_face.__name__}Machine", (FaceMachine,), {"face_class": _face})
    _machine.TestCase.settings = SETTINGS
    globals()[f"Test{_face.__name__}"] = _machine.TestCase


def fixed_sequence_transcript(face_name: str, seed: int) -> list[str]:
    """A fixed pseudo-random call sequence (numpy, ``seed``) on a fresh face: its transcript."""
    rng = np.random.default_rng(seed)
    face = FACES[face_name]()
    out = [apply(face, ("reset", int(rng.integers(1000))))]
    for _ in range(60):
        r = rng.random()
        if r < 0.75 and face.can_step():
            kind = str(rng.choice(KINDS))
            if face.applies(kind):
                out.append(apply(face, ("step", kind, float(rng.uniform(-1, 1)))))
        elif r < 0.85:
            out.append(apply(face, ("pickle",)))
        elif r < 0.9:
            out.append(apply(face, ("state",)))
        else:
            out.append(apply(face, ("reset", int(rng.integers(1000)))))
    return out


@pytest.mark.parametrize("face", sorted(FACES))
def test_the_same_calls_give_the_same_results_in_a_fresh_process(face):
    here = fixed_sequence_transcript(face, 3)
    assert any(t.startswith("refused") for t in here) and any(t.startswith("step")
                                                              for t in here)
    code = textwrap.dedent(f"""
        import json
        from tests.test_fuzz_api import fixed_sequence_transcript
        print(json.dumps(fixed_sequence_transcript({face!r}, 3)))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=300, env={"PYTHONHASHSEED": "77", **os.environ})
    assert out.returncode == 0, out.stderr
    assert __import__("json").loads(out.stdout.strip().splitlines()[-1]) == here
