"""Each reward term against a value worked out by hand from the formula the docs publish
(``uav_coop_env/sim/rewards.py``'s docstring), on the compiled kernel the environments run,
with the default weights written out here: progress 1, cross-track 0.2, timing 0.5,
smoothness 0.5, separation 1, arrival bonus 10, arrival spread 5, heading 5, collision 50,
miss 20."""

from __future__ import annotations

import numpy as np
import pytest

from uav_coop_env.sim._bookkeeping_kernel import reward_terms
from uav_coop_env.sim.config import RewardWeights
from uav_coop_env.sim.rewards import TERMS

#: The weights in the order the kernel reads them, as literals (not read from the code).
WEIGHTS = np.array([1.0, 0.2, 0.5, 0.5, 1.0, 10.0, 5.0, 5.0, 50.0, 20.0])


def test_the_default_weights_are_the_published_ones():
    w = RewardWeights()
    assert (w.progress, w.cross_track, w.timing, w.smoothness, w.separation, w.arrival_bonus,
            w.arrival_spread, w.heading_error, w.collision, w.miss) == tuple(WEIGHTS)


def _terms():
    """Three UAVs of one team (team mean arrival 120 s, safety distance 500 m).

    The UAVs:

    - 0: flying on its path: 50 m of progress over 50 m flown, 250 m off the path, ETA 130 s,
      a command change of 0.2, nearest teammate 400 m;
    - 1: arrives: 10 m of progress to its path's end (10,000 m) over 40 m flown, 100 m off,
      ETA 125 s, arrival at 126 s, nearest 600 m;
    - 2: every term saturated: no progress, ETA 160 s, a change of 1.2, a teammate at 0 m,
      arrival at 140 s, collided and missed.
    """
    flying = np.ones((1, 3), bool)
    s_prev = np.array([[100.0, 9990.0, 500.0]])
    s = np.array([[150.0, 10030.0, 500.0]])
    lengths = np.full((1, 3), 10_000.0)
    pos0 = np.zeros((1, 3, 2))
    pos1 = np.array([[[40.0, 30.0], [0.0, 40.0], [30.0, 40.0]]])
    cross = np.array([[250.0, -100.0, 0.0]])
    eta = np.array([[130.0, 125.0, 160.0]])
    team = np.array([120.0])
    change = np.array([[0.2, 0.0, 1.2]])
    nearest = np.array([[400.0, 600.0, 0.0]])
    arrived = np.array([[False, True, True]])
    collided = np.array([[False, False, True]])
    missed = np.array([[False, False, True]])
    arrival_time = np.array([[np.nan, 126.0, 140.0]])
    terms, rewards = np.empty((10, 1, 3)), np.empty((1, 3))
    reward_terms(flying, s, s_prev, lengths, pos0, pos1, cross, eta, team, change, nearest,
                 arrived, collided, missed, arrival_time, 500.0, WEIGHTS, terms, rewards)
    return dict(zip(TERMS, terms[:, 0], strict=True)), rewards[0]


@pytest.mark.parametrize("term, expected", [
    # 1 x clip(50 / 50); 1 x clip(10 / 40); no progress
    ("progress", [1.0, 0.25, 0.0]),
    # -0.2 x |cross| / 1000 m
    ("cross_track", [-0.05, -0.02, 0.0]),
    # -0.5 x min(|ETA - 120 s| / 10 s, 3): 10 s, 5 s, 40 s (capped at 3)
    ("timing", [-0.5, -0.25, -1.5]),
    # -0.5 x |change|
    ("smoothness", [-0.1, 0.0, -0.6]),
    # -1 x clip(1 - nearest / 500 m, 0, 1)
    ("separation", [-0.2, 0.0, -1.0]),
    ("arrival", [0.0, 10.0, 10.0]),
    # -5 x min(|arrival - 120 s| / 5 s, 2): 6 s, 20 s (capped at 2)
    ("arrival_spread", [0.0, -6.0, -10.0]),
    ("collision", [0.0, 0.0, -50.0]),
    ("miss", [0.0, 0.0, -20.0]),
])
def test_each_term_is_its_published_formula(term, expected):
    terms, _ = _terms()
    np.testing.assert_allclose(terms[term], expected, rtol=0, atol=1e-12)


def test_the_reward_is_the_sum_of_the_terms_by_hand():
    _, rewards = _terms()
    # 1 - 0.05 - 0.5 - 0.1 - 0.2; 0.25 - 0.02 - 0.25 + 10 - 6; -1.5 - 0.6 - 1 + 10 - 10 - 50 - 20
    np.testing.assert_allclose(rewards, [0.15, 3.98, -73.1], rtol=0, atol=1e-12)


def test_the_heading_term_is_minus_5_times_the_error_over_5_deg_capped_at_2():
    """The heading-error term at each arrival of a flown episode, against the heading
    error the same info reports: -5 x min(error / 5 deg, 2)."""
    from uav_coop_env import uav_coop_v0

    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass",
                                   action_mode="residual", info_level="full")
    env.reset(seed=1)
    seen = 0
    while env.agents:
        _, _, _, _, infos = env.step({a: np.zeros(2, np.float32) for a in env.agents})
        for info in infos.values():
            if info["arrived"]:
                error = info["terminal_heading_error_deg"]
                assert error >= 0.0
                assert info["reward_terms"]["heading_error"] == pytest.approx(
                    -5.0 * min(error / 5.0, 2.0), abs=1e-12)
                seen += 1
    assert seen == 4
