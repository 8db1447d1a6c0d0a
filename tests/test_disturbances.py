"""Disturbances: Dryden statistics against the spectra's closed forms, gusts, seeding."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uav_coop_env.disturbances import (
    DisturbanceConfig,
    DisturbanceModel,
    GustConfig,
    dryden_parameters,
)
from uav_coop_env.disturbances.dryden import discretise, expm
from uav_coop_env.disturbances.model import gust_draws, next_gusts_into, rows_times

DT = 0.5


def _winds(config, steps, batch=40, n=25, seed=0):
    model = DisturbanceModel(config, batch, n, np.random.default_rng(seed), dt=DT)
    return model, np.array([model.step().wind_mps for _ in range(steps)])


def test_expm_matches_closed_forms():
    np.testing.assert_allclose(expm(np.diag([-1.0, 0.5])), np.diag(np.exp([-1.0, 0.5])))
    rot = expm(np.array([[0.0, -2.0], [2.0, 0.0]]))
    np.testing.assert_allclose(rot, [[math.cos(2), -math.sin(2)], [math.sin(2), math.cos(2)]],
                               atol=1e-12)


@pytest.mark.parametrize(("altitude", "severity", "sigma"), [
    (1000.0, "light", 2.22), (1000.0, "moderate", 3.16), (1000.0, "severe", 6.62),
    (100.0, "light", 0.1 * 15 * 0.514444),  # low altitude: sigma_w = 0.1 W20
])
def test_mil_f_8785c_intensities(altitude, severity, sigma):
    params = dryden_parameters(altitude, severity)
    assert params.sigma_mps[2] == pytest.approx(sigma, rel=0.01)
    if altitude >= 610:
        assert params.scale_m == pytest.approx((533.4,) * 3)
    else:
        assert params.scale_m[2] == pytest.approx(altitude)
        assert params.sigma_mps[0] > params.sigma_mps[2]  # sigma_u/sigma_w > 1 near the ground


@pytest.mark.parametrize("severity", ["light", "moderate", "severe"])
def test_turbulence_intensity_and_correlation(severity):
    model, w = _winds(DisturbanceConfig(turbulence=severity), steps=2000)
    sigma = model.sigma_mps
    np.testing.assert_allclose(w.reshape(-1, 3).std(axis=0), sigma, rtol=0.10)
    # Dryden autocorrelations: u: exp(-t/tau); v, w: exp(-t/tau) (1 - t / (2 tau)).
    tau = dryden_parameters(1000.0, severity).scale_m[0] / 100.0
    for lag in (1, 4, 10):
        t = lag * DT
        for comp, expected in ((0, math.exp(-t / tau)),
                               (2, math.exp(-t / tau) * (1 - t / (2 * tau)))):
            x = w[..., comp].reshape(w.shape[0], -1)
            r = np.mean(x[lag:] * x[:-lag]) / np.mean(x * x)
            assert r == pytest.approx(expected, abs=0.02)


def test_turbulence_and_gusts_are_along_the_mean_wind_and_reproducible():
    cfg = DisturbanceConfig(wind_speed_mps=5.0, wind_direction_deg=90.0, turbulence="light",
                            gusts=GustConfig(rate_per_min=4.0))
    _, a = _winds(cfg, steps=50, batch=2, n=3, seed=11)
    _, b = _winds(cfg, steps=50, batch=2, n=3, seed=11)
    _, c = _winds(cfg, steps=50, batch=2, n=3, seed=12)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert abs(a[..., 1].mean() - 5.0) < 1.5  # mean wind toward +z


def test_wind_rate_integrates_to_the_next_wind():
    model = DisturbanceModel(DisturbanceConfig(turbulence="moderate",
                                               gusts=GustConfig(rate_per_min=6)),
                             2, 2, np.random.default_rng(0))
    first = model.step()
    second = model.step()
    np.testing.assert_allclose(first.wind_mps + DT * first.wind_rate_mps2, second.wind_mps,
                               atol=1e-12)


def test_gusts_have_the_1_cosine_shape_and_rate():
    cfg = DisturbanceConfig(gusts=GustConfig(rate_per_min=3.0, amplitude_mps=(4.0, 4.0),
                                             half_length_m=(100.0, 100.0)))
    model, w = _winds(cfg, steps=2400, batch=10, n=10, seed=3)
    speed = np.hypot(w[..., 0], w[..., 1])
    assert speed.max() <= 4.0 + 1e-9
    # Each gust lasts T = 2 d / V0 = 2 s; arrivals every 20 s + T on average.
    duty = (speed > 0).mean()
    assert duty == pytest.approx(2.0 / (20.0 + 2.0), rel=0.15)
    # Sampled every T/4, the samples inside one bump A/2 (1 - cos(2 pi t/T)) sum to exactly 2A
    # whatever the phase (the four cosines cancel): every run of non-zero samples sums to a
    # multiple of 2A = 8 (two gusts can fall into adjacent samples).
    runs = 0
    for series in speed.reshape(speed.shape[0], -1).T:
        edges = np.flatnonzero(np.diff(np.concatenate(([0], (series > 0).astype(int), [0]))))
        for start, stop in zip(edges[::2], edges[1::2], strict=True):
            if stop < series.size:
                total = series[start:stop].sum()
                assert total / 8.0 == pytest.approx(round(total / 8.0), abs=1e-9)
                runs += 1
    assert runs > 500


def test_bias_is_drawn_in_range_per_uav():
    model = DisturbanceModel(DisturbanceConfig(overload_bias_range=(0.0, 0.05)), 3, 4,
                             np.random.default_rng(0))
    b = model.step().overload_bias
    assert b.shape == (3, 4) and (b >= 0).all() and (b <= 0.05).all() and np.ptp(b) > 0


def test_discretised_filter_is_unit_variance():
    for lateral in (False, True):
        f = discretise(5.3, lateral, 0.5)
        p = f.chol_p @ f.chol_p.T
        assert float(f.c @ p @ f.c) == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"turbulence": "gale"}, "turbulence"), ({"wind_speed_mps": -1.0}, "wind_speed_mps"),
    ({"overload_bias_range": (0.1, 0.0)}, "overload_bias_range"),
])
def test_config_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        DisturbanceConfig(**kwargs)


def test_rng_must_be_a_generator():
    with pytest.raises(TypeError, match="Generator"):
        DisturbanceModel(DisturbanceConfig(), 1, 1, 42)


def test_the_filters_products_are_numpys_stacked_products_to_the_bit():
    # rows_times does each (B, N, n) product as one 2-D one (five times faster): the winds of
    # every result ever run came from numpy's stacked product, so it must give its numbers.
    rng = np.random.default_rng(21)
    for n in (1, 2, 3):
        for batch in (1, 7, 1024):
            a = rng.normal(size=(batch + 2, 4, n))[1:-1]  # a slice, as the batch steps one
            m, v = rng.normal(size=(n, n)), rng.normal(size=n)
            for got, want in ((rows_times(a, m.T), a @ m.T), (rows_times(a, v), a @ v)):
                assert got.shape == want.shape
                np.testing.assert_array_equal(got, want)


def test_the_gusts_draws_are_the_generators_uniform_draws_to_the_bit():
    # A gust's wait, amplitude, length and direction come from exponential(k) and one
    # random(3 k), which must give the numbers that exponential(k) and three calls of
    # uniform(low, high, k) gave (every result with gusts was drawn so).
    gusts = GustConfig(rate_per_min=1.5)
    airspeed = DisturbanceConfig().turbulence_airspeed_mps
    for seed in range(50):
        k = 1 + seed % 5
        old, new = np.random.default_rng(seed), np.random.default_rng(seed)
        last_end = np.random.default_rng(seed + 100).uniform(0.0, 300.0, k)
        want_start = last_end + old.exponential(60.0 / gusts.rate_per_min, k)
        want = (old.uniform(*gusts.amplitude_mps, k),
                2.0 * old.uniform(*gusts.half_length_m, k) / airspeed,
                old.uniform(0.0, 2.0 * np.pi, k))
        start, duration = last_end.copy(), np.zeros(k)
        amplitude, direction = np.zeros(k), np.zeros(k)
        wait, uniforms = gust_draws(new, k, gusts.rate_per_min)
        next_gusts_into(start, duration, amplitude, direction, np.ones(k, dtype=bool), wait,
                        uniforms, gusts, airspeed)
        np.testing.assert_array_equal(start, want_start)
        for got, expected in zip((amplitude, duration, direction), want, strict=True):
            np.testing.assert_array_equal(got, expected)
        assert new.random() == old.random()  # and the generator is left where it was


def _numpy_wind(shape, mean, axes, sigma, outputs, time_s, gusts):
    """The wind written out in numpy, one array operation at a time (the formulas of
    ``_wind_kernel``, as the disturbances computed them before it): the reference its
    compiled pass must equal to the bit."""
    wind = np.zeros(shape + (3,))
    wind[..., :2] = mean[:, None, :]
    cos_a, sin_a = axes[:, 0, None], axes[:, 1, None]
    if outputs:
        u, v, w = (sigma[k] * outputs[k] for k in range(3))
        wind[..., 0] += u * cos_a - v * sin_a
        wind[..., 1] += u * sin_a + v * cos_a
        wind[..., 2] += w
    if gusts:
        start, duration, amplitude, direction = gusts
        local = time_s[:, None] - start
        inside = (local >= 0) & (local <= duration)
        shape = 0.5 * (1.0 - np.cos(2.0 * np.pi * np.clip(local / duration, 0, 1)))
        speed = np.where(inside, amplitude * shape, 0.0)
        wind[..., 0] += speed * np.cos(direction)
        wind[..., 1] += speed * np.sin(direction)
    return wind


@pytest.mark.parametrize("turbulence, gusts", [(True, True), (True, False), (False, True)])
def test_the_compiled_wind_is_the_numpy_formulas_to_the_bit(turbulence, gusts):
    from uav_coop_env.disturbances._wind_kernel import wind_into
    from uav_coop_env.disturbances.model import NO_ROWS

    rng = np.random.default_rng(7)
    b, n = 300, 5
    mean = rng.normal(0.0, 5.0, (b, 2))
    a = rng.uniform(0, 2 * np.pi, b)
    axes = np.stack([np.cos(a), np.sin(a)], axis=1)
    sigma = np.array([1.5, 1.2, 0.8])
    outputs = [rng.normal(size=(b, n)) for _ in range(3)] if turbulence else []
    time_s = rng.uniform(0.0, 300.0, b)
    # Gusts before, inside (its edges included) and after the instant.
    start = time_s[:, None] - rng.uniform(-5.0, 15.0, (b, n))
    duration = rng.uniform(1.0, 10.0, (b, n))
    start[:3, 0] = time_s[:3]                      # at its start
    start[3:6, 1] = time_s[3:6] - duration[3:6, 1]  # at its end
    gust_arrays = [start, duration, rng.uniform(0, 15, (b, n)),
                   rng.uniform(0, 2 * np.pi, (b, n))] if gusts else []
    got = np.empty((b, n, 3))
    wind_into(got, mean, axes, sigma, *(outputs or [NO_ROWS] * 3), time_s,
              *(gust_arrays or [NO_ROWS] * 4))
    want = _numpy_wind((b, n), mean, axes, sigma, outputs, time_s, gust_arrays)
    np.testing.assert_array_equal(got, want)
    if gusts:  # and the gusts are there: some inside, some not
        calm = _numpy_wind((b, n), mean, axes, sigma, outputs, time_s, [])
        inside = np.abs(got[..., :2] - calm[..., :2]).max(axis=-1) > 0
        assert 0.2 < inside.mean() < 0.9
