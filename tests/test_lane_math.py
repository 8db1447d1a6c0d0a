"""The vectorizable polynomials of ``plants._lane_math`` against libm (``math``/numpy),
compiled inside loops as the lane kernel uses them, on dense grids and at the edges."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numba import njit

from uav_coop_env.plants._lane_math import (
    EXP_FLOOR,
    LANE_FASTMATH,
    atan_ratio,
    exp_nonpositive,
    sin_cos,
)

EPS = np.finfo(np.float64).eps


@njit(error_model="numpy", fastmath=LANE_FASTMATH)
def _sin_cos_loop(x, cos_out, sin_out):
    for i in range(x.size):
        cos_out[i], sin_out[i] = sin_cos(x[i])


@njit(error_model="numpy", fastmath=LANE_FASTMATH)
def _atan_loop(y, x, out):
    for i in range(x.size):
        out[i] = atan_ratio(y[i], x[i])


@njit(error_model="numpy", fastmath=LANE_FASTMATH)
def _exp_loop(x, out):
    for i in range(x.size):
        out[i] = exp_nonpositive(x[i])


def _sin_cos(x):
    c, s = np.empty_like(x), np.empty_like(x)
    _sin_cos_loop(x, c, s)
    return c, s


@pytest.mark.parametrize("reach", [1.0, 10.0, 1e3, 1e6])
def test_sin_cos_within_an_ulp_of_libm_over_the_reduced_range(reach):
    """Within 1 ulp of 1 (absolute) up to 1e6 rad: the three-part Cody-Waite reduction keeps
    its order (no reassociation), so the error does not grow with |x|."""
    x = np.random.default_rng(0).uniform(-reach, reach, 100_000)
    x = np.concatenate([x, np.arange(-8, 9) * (np.pi / 4), [0.0, -0.0, 1e-300, np.pi / 2]])
    c, s = _sin_cos(x)
    assert np.abs(c - np.cos(x)).max() <= EPS
    assert np.abs(s - np.sin(x)).max() <= EPS


def test_sin_cos_keeps_the_unit_circle_and_the_quadrants():
    x = np.linspace(-20.0, 20.0, 40_001)
    c, s = _sin_cos(x)
    assert np.abs(c * c + s * s - 1.0).max() <= 4 * EPS
    assert (np.sign(c) == np.sign(np.cos(x))).mean() > 0.9999  # only at the exact zeros
    assert (np.sign(s) == np.sign(np.sin(x))).mean() > 0.9999


def test_atan_ratio_equals_atan2_for_positive_x_to_two_ulp():
    rng = np.random.default_rng(1)
    n = 200_000
    y = rng.normal(0.0, 1.0, n) * 10.0 ** rng.uniform(-8, 8, n)
    x = np.abs(rng.normal(0.0, 1.0, n)) * 10.0 ** rng.uniform(-8, 8, n) + 1e-300
    edges_y = np.array([0.0, -0.0, 1.0, -1.0, np.tan(np.pi / 8), 1e-300, 1e300, -1e300])
    edges_x = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1e-300])
    y, x = np.concatenate([y, edges_y]), np.concatenate([x, edges_x])
    out = np.empty_like(x)
    _atan_loop(y, x, out)
    ref = np.arctan2(y, x)
    assert (np.abs(out - ref) <= 2 * EPS * np.abs(ref) + 1e-300).all()


def test_atan_ratio_of_sine_and_cosine_is_asin():
    """How the lane kernel takes alpha and beta: asin(s) = atan(s / sqrt(1 - s^2))."""
    s = np.concatenate([np.linspace(-0.999, 0.999, 50_001), [0.0, 0.5, -0.5]])
    out = np.empty_like(s)
    _atan_loop(s, np.sqrt(1.0 - s * s), out)
    ref = np.arcsin(s)
    assert (np.abs(out - ref) <= 3 * EPS * np.abs(ref)).all()


def test_exp_nonpositive_to_two_ulp_and_its_clamps():
    x = np.concatenate([-np.random.default_rng(2).uniform(0.0, -EXP_FLOOR, 100_000),
                        -0.25 * np.arange(177), [0.0, -0.0]])
    out = np.empty_like(x)
    _exp_loop(x, out)
    assert (np.abs(out - np.exp(x)) <= 2 * EPS * np.exp(x)).all()
    clamped = np.empty(3)
    _exp_loop(np.array([0.5, EXP_FLOOR - 10.0, -np.inf]), clamped)
    assert clamped[0] == 1.0
    assert clamped[1] == clamped[2] == pytest.approx(math.exp(EXP_FLOOR), rel=2 * EPS)
