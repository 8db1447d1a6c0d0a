"""``EpisodeDisturbances`` against B separate ``DisturbanceModel``s: the same winds, rates
and biases to the bit, whatever the episodes are batched with and whenever they restart."""

from __future__ import annotations

import numpy as np
import pytest

from uav_coop_env.disturbances import DisturbanceConfig, DisturbanceModel, GustConfig
from uav_coop_env.disturbances.batch import EpisodeDisturbances

N = 4


def _model(seed: int, turbulence: str, gust_rate: float) -> DisturbanceModel:
    rng = np.random.default_rng(seed)
    config = DisturbanceConfig(wind_speed_mps=float(rng.uniform(0, 10)),
                               wind_direction_deg=float(rng.uniform(0, 360)),
                               overload_bias_range=(0.0, 0.05), turbulence=turbulence,
                               gusts=GustConfig(rate_per_min=gust_rate))
    return DisturbanceModel(config, 1, N, rng, dt=0.5)


@pytest.mark.parametrize(("turbulence", "gust_rate"),
                         [("moderate", 1.0), ("severe", 0.0), ("none", 6.0), ("light", 30.0)])
def test_batch_equals_separate_models_to_the_bit(turbulence, gust_rate):
    batch_size, steps = 6, 400
    models = [_model(s, turbulence, gust_rate) for s in range(batch_size)]
    batch = EpisodeDisturbances(_model(99, turbulence, gust_rate), batch_size, N)
    for e in range(batch_size):
        batch.install(e, _model(e, turbulence, gust_rate))
    rng = np.random.default_rng(0)
    next_seed = batch_size
    gusts_seen = 0
    for t in range(steps):
        want = [m.step() for m in models]
        if t % 3 == 0:  # a subset alone, the others wait a step
            idx = np.sort(rng.choice(batch_size, 3, replace=False))
            got = batch.step(idx)
            for row, e in enumerate(idx.tolist()):
                np.testing.assert_array_equal(got.wind_mps[row], want[e].wind_mps[0])
                np.testing.assert_array_equal(got.wind_rate_mps2[row], want[e].wind_rate_mps2[0])
            rest = np.setdiff1d(np.arange(batch_size), idx)
            got_rest = batch.step(rest)
            for row, e in enumerate(rest.tolist()):
                np.testing.assert_array_equal(got_rest.wind_mps[row], want[e].wind_mps[0])
        else:
            got = batch.step()
            for e in range(batch_size):
                np.testing.assert_array_equal(got.wind_mps[e], want[e].wind_mps[0])
                np.testing.assert_array_equal(got.wind_rate_mps2[e], want[e].wind_rate_mps2[0])
                np.testing.assert_array_equal(got.overload_bias[e], want[e].overload_bias[0])
        gusts_seen += int(np.any(got.wind_rate_mps2 != 0.0))
        if t % 97 == 50:  # an episode restarts mid-run with a new generator
            e = int(rng.integers(batch_size))
            models[e] = _model(next_seed, turbulence, gust_rate)
            batch.install(e, _model(next_seed, turbulence, gust_rate))
            next_seed += 1
    assert gusts_seen > steps // 4  # the winds moved: the comparison compared something


def test_install_refuses_a_used_model():
    model = _model(0, "moderate", 1.0)
    batch = EpisodeDisturbances(model, 2, N)
    model.step()
    with pytest.raises(ValueError, match="fresh"):
        batch.install(0, model)
