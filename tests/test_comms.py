"""Teammate messages that arrive late and get lost (``comms.py``): the observation shows
teammates as they were k steps ago, masks the ones whose message was lost, and with k = 0,
p = 0 is exactly the observation without comms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env import uav_coop_v0
from uav_coop_env.sim.comms import TeamComms
from uav_coop_env.sim.observation_layout import NEIGHBOUR_POSITION_SCALE_M, TIMING_SCALE_S


def _actions(env, rng):
    return {a: rng.uniform(-1, 1, 2).astype(np.float32) for a in env.agents}


def test_the_comms_path_with_no_delay_and_no_loss_is_the_plain_observation():
    plain = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", max_cycles=80)
    forced = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", max_cycles=80)
    obs_a, _ = plain.reset(seed=5)
    forced.reset(seed=5)
    core = forced.unwrapped.core
    core.comms = TeamComms(1, core.n, 0, 0.0)
    core.comms.start(np.arange(1), core.pos, core.ground_velocity, core.expected_arrival(),
                     core.active, core.active, core._event_rngs)
    obs_b = {a: o for a, o in zip(forced.agents, core.observations()[0], strict=True)}
    rng = np.random.default_rng(0)
    for _ in range(60):
        for a in obs_a:
            np.testing.assert_array_equal(obs_a[a], obs_b[a])
        acts = _actions(plain, rng)
        obs_a, *_ = plain.step(acts)
        obs_b, *_ = forced.step(acts)


def test_teammates_are_seen_as_they_were_k_steps_ago():
    k = 4
    env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass", n_neighbors=3,
                                   comms_delay_steps=k, max_cycles=120)
    obs, _ = env.reset(seed=2)
    core = env.unwrapped.core
    layout = env.unwrapped.observation_layout
    history = [(core.pos[0].copy(), core.expected_arrival()[0].copy())] * (k + 1)
    rng = np.random.default_rng(1)
    for _ in range(60):
        obs, *_ = env.step(_actions(env, rng))
        history.append((core.pos[0].copy(), core.expected_arrival()[0].copy()))
        old_pos, old_eta = history[-1 - k]
        now_eta = core.expected_arrival()[0]
        psi = core.plant.headings(core.state)[0]
        for i, agent in enumerate(env.possible_agents):
            if agent not in obs:
                continue
            o = obs[agent]
            # Nearest teammate by its k-step-old position, seen from where i is now.
            others = sorted((j for j in range(core.n) if j != i),
                            key=lambda j: np.hypot(*(old_pos[j] - core.pos[0, i])))
            r = old_pos[others[0]] - core.pos[0, i]
            c, s = math.cos(psi[i]), math.sin(psi[i])
            expected = np.array([r[0] * c + r[1] * s, -r[0] * s + r[1] * c])
            got = o[layout.slice("neighbour_0_pos")] * NEIGHBOUR_POSITION_SCALE_M
            np.testing.assert_allclose(got, np.clip(expected, -5e4, 5e4), atol=0.5)
            team = (now_eta[i] + sum(old_eta[j] for j in others)) / core.n
            timing = o[layout.slice("timing")][0] * TIMING_SCALE_S
            assert timing == pytest.approx(np.clip(now_eta[i] - team, -100, 100), abs=1e-3)


def test_lost_messages_mask_the_teammate_and_replay_with_the_seed():
    def run(seed):
        env = uav_coop_v0.parallel_env(scenario="random", plant="point_mass",
                                       comms_drop_prob=0.5, max_cycles=100)
        obs, _ = env.reset(seed=seed)
        layout = env.unwrapped.observation_layout
        rng = np.random.default_rng(seed)
        seen, record = [], []
        for _ in range(80):
            obs, *_ = env.step(_actions(env, rng))
            for o in obs.values():
                for k in range(layout.n_neighbors):
                    block = np.concatenate([o[layout.slice(f"neighbour_{k}_{f}")]
                                            for f in ("pos", "vel", "present")])
                    present = block[-1]
                    assert present in (0.0, 1.0)
                    if present == 0.0:
                        assert np.all(block == 0.0)  # masked, never a stale value
                    seen.append(present)
                record.append(o.copy())
        return np.mean(seen), np.array(record)
    share, first = run(3)
    # Every teammate exists and flies here: each is seen with probability 1 - p.
    assert share == pytest.approx(0.5, abs=0.05)
    _, again = run(3)
    np.testing.assert_array_equal(first, again)


def test_comms_options_are_checked():
    with pytest.raises(ValueError, match="comms_drop_prob"):
        uav_coop_v0.parallel_env(comms_drop_prob=1.0)
    with pytest.raises(ValueError, match="comms_delay_steps"):
        uav_coop_v0.parallel_env(comms_delay_steps=-1)
