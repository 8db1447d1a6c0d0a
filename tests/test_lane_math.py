"""The vectorizable polynomials of ``plants._lane_math`` against libm (``math``/numpy),
compiled inside loops as the lane kernel uses them, on dense grids and at the edges (the
sine and cosine it takes are ``_sincos_kernel``'s, held in ``test_sincos_kernel.py``)."""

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
)

EPS = np.finfo(np.float64).eps


@njit(error_model="numpy", fastmath=LANE_FASTMATH)
def _atan_loop(y, x, out):
    for i in range(x.size):
        out[i] = atan_ratio(y[i], x[i])


@njit(error_model="numpy", fastmath=LANE_FASTMATH)
def _exp_loop(x, out):
    for i in range(x.size):
        out[i] = exp_nonpositive(x[i])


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
