"""The swarm optimiser on problems with known minima."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.swarm.optimizer import SwarmConfig, optimise


def _sphere(center):
    return lambda x: np.sum((x - center) ** 2, axis=1)


def _rastrigin(x):
    return 10 * x.shape[1] + np.sum(x * x - 10 * np.cos(2 * np.pi * x), axis=1)


@pytest.mark.parametrize("chaos", [0.0, 0.05])
def test_finds_the_minimum_of_a_shifted_sphere(chaos):
    center = np.array([0.3, -0.7, 1.2, 0.0, -1.5, 0.8, 0.1, -0.2])
    cfg = SwarmConfig(particles=100, generations=200, chaos_factor=chaos)
    best, cost = optimise(_sphere(center), np.full(8, -2.0), np.full(8, 2.0), cfg,
                          np.random.default_rng(0))
    assert cost < 2e-2 and np.abs(best - center).max() < 0.1


def test_table_2_budget_improves_on_random_search():
    """100 particles x 10 generations (Table 2) beats 1100 uniform samples on Rastrigin-8."""
    cfg = SwarmConfig()
    low, high = np.full(8, -5.12), np.full(8, 5.12)
    swarm = [optimise(_rastrigin, low, high, cfg, np.random.default_rng(s))[1] for s in range(10)]
    rng = np.random.default_rng(99)
    random = [_rastrigin(low + rng.random((1100, 8)) * (high - low)).min() for _ in range(10)]
    assert np.median(swarm) < np.median(random)


def test_bounds_seed_and_determinism():
    low, high = np.array([-1.0, 0.0]), np.array([1.0, 0.5])
    f = _sphere(np.array([5.0, 5.0]))  # minimum outside the box: the corner (1, 0.5)
    a = optimise(f, low, high, SwarmConfig(), np.random.default_rng(3))
    b = optimise(f, low, high, SwarmConfig(), np.random.default_rng(3))
    np.testing.assert_array_equal(a[0], b[0])
    assert np.all(a[0] >= low) and np.all(a[0] <= high)
    np.testing.assert_allclose(a[0], [1.0, 0.5], atol=1e-3)
    # A seeded position that is already optimal is kept.
    c, cost = optimise(f, low, high, SwarmConfig(generations=1), np.random.default_rng(4),
                       seed_positions=np.array([[1.0, 0.5]]))
    assert cost == pytest.approx(f(np.array([[1.0, 0.5]]))[0])


def test_config_validation():
    with pytest.raises(ValueError, match="crossover_probability"):
        SwarmConfig(crossover_probability=1.5)
    with pytest.raises(ValueError, match="particles"):
        SwarmConfig(particles=1)
