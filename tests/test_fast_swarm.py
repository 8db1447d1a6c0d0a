"""The swarm planners' fast kernel (``baselines.swarm._fast_team_kernel``) against numpy: its draws
against SplitMix64's published outputs, its cost against the team-cost oracle, and the whole
optimiser against a numpy twin that draws the same counters."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.swarm._fast_team_kernel import (
    fast_team_cost,
    optimise_team_fast,
    splitmix64,
    uniform,
)
from baselines.swarm._team_kernel import CPSO, PSO, TeamProblem
from baselines.swarm.optimizer import SwarmConfig
from baselines.swarm.policies import PURE_PSO
from tests.swarm_oracle import numpy_team_cost, random_team_problem

_MASK = (1 << 64) - 1


def _python_splitmix64(key: int, counter: int) -> int:
    """SplitMix64 in Python integers (Steele, Lea & Flood 2014; Vigna's splitmix64.c)."""
    z = (key + counter * 0x9E3779B97F4A7C15) & _MASK
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
    return z ^ (z >> 31)


def test_draws_are_splitmix64():
    # The first outputs of SplitMix64 seeded with 1234567, as its reference code prints them.
    for counter, expected in enumerate(
            (6457827717110365317, 3203168211198807973, 9817491932198370423), start=1):
        assert int(splitmix64(1234567, counter)) == expected
    rng = np.random.default_rng(3)
    for key, counter in zip(rng.integers(0, 2**63 - 1, 200), rng.integers(1, 2**40, 200),
                            strict=True):
        raw = _python_splitmix64(int(key), int(counter))
        assert int(splitmix64(int(key), int(counter))) == raw
        assert uniform(int(key), int(counter)) == (raw >> 11) * 2.0**-53


def test_draws_are_uniform_and_keyed():
    """A chi-square over 20 bins of 20,000 draws (p > 1e-4 for a uniform stream), the
    top of the range reachable but not 1, and two keys giving different streams."""
    draws = np.array([uniform(99, c) for c in range(1, 20_001)])
    assert 0.0 <= draws.min() and draws.max() < 1.0
    counts = np.bincount((draws * 20).astype(int), minlength=20)
    chi2 = ((counts - 1000.0) ** 2 / 1000.0).sum()
    assert chi2 < 50.0  # 19 degrees of freedom: P(chi2 > 50) ~ 1e-4
    other = np.array([uniform(100, c) for c in range(1, 1001)])
    assert np.corrcoef(draws[:1000], other)[0, 1] ** 2 < 0.01


# n_max = 30: turns of up to 2 rad a step, where the series is far off, so the exact
# rotation must be taken for those particles.
@pytest.mark.parametrize("n_max", [1.0, 30.0])
@pytest.mark.parametrize("mode", [CPSO, PSO])
def test_fast_cost_matches_the_oracle(mode, n_max):
    x, args = random_team_problem(np.random.default_rng(10 + mode), n_max)
    np.testing.assert_allclose(
        fast_team_cost(np.ascontiguousarray(x.T), mode, TeamProblem(*args)),
        numpy_team_cost(x, mode, *args), rtol=1e-9, atol=1e-6)


def _numpy_splitmix64(key: int, counters: np.ndarray) -> np.ndarray:
    z = np.uint64(key) + counters.astype(np.uint64) * np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


def _numpy_fast_optimise(key, low, high, particles, generations, params, seeds, mode, args):
    """The fast kernel's optimiser in numpy, the swarm coordinates-first ``(D, P)``: the
    draw of generation g (0: the first swarm), stream s, coordinate j and particle i is
    SplitMix64's output number ((g * 4 + s) * D + j) * P + i + 1. Streams: 0 the velocity's
    two coefficients (generation 0: the first position and chaos state), 1 the crossover's
    and the mutation's coins, 2 a mutation's fresh value, 3 (coordinate 0) whether a
    particle crosses and with whom; a pair is the draw's high and low 32 bits, a single
    value its top 53."""
    d, p = low.size, particles
    w, c1, c2, cross_p, mut_p, xi0, mu = params
    span = (high - low)[:, None]

    def raw(g, stream):  # (D, P)
        j, i = np.arange(d)[:, None], np.arange(p)[None, :]
        return _numpy_splitmix64(key, ((g * 4 + stream) * d + j) * p + i + 1)

    def pair(g, stream):
        z = raw(g, stream)
        return ((z >> np.uint64(32)).astype(float) * 2.0**-32,
                (z & np.uint64(0xFFFFFFFF)).astype(float) * 2.0**-32)

    start, start_chaos = pair(0, 0)
    x, chaos = low[:, None] + start * span, 0.05 + 0.9 * start_chaos
    x[:, :len(seeds)] = np.clip(seeds.T, low[:, None], high[:, None])
    v = np.zeros_like(x)

    def cost(x):
        return numpy_team_cost(np.ascontiguousarray(x.T), mode, *args)

    pbest, pbest_cost = x.copy(), cost(x)
    best = int(np.argmin(pbest_cost))
    for k in range(generations):
        g, xi = k + 1, xi0 * (1.0 - k / generations)
        gbest = pbest[:, best][:, None]
        r1, r2 = pair(g, 0)
        v = w * v + c1 * r1 * (pbest - x) + c2 * r2 * (gbest - x)
        chaos = mu * chaos * (1.0 - chaos)
        y = x + v + xi * (chaos - 0.5) * span
        take, mutate = pair(g, 1)
        if cross_p > 0:
            u_cross, u_partner = (a[0] for a in pair(g, 3))
            crossing, partner = u_cross < cross_p, (u_partner * p).astype(int)
            y = np.where(crossing[None, :] & (take < 0.5), pbest[:, partner], y)
        fresh = (raw(g, 2) >> np.uint64(11)).astype(float) * 2.0**-53
        y = np.where(mutate < mut_p, low[:, None] + fresh * span, y)
        x = np.clip(y, low[:, None], high[:, None])
        c = cost(x)
        better = c < pbest_cost
        pbest[:, better], pbest_cost[better] = x[:, better], c[better]
        best = int(np.argmin(pbest_cost))
    return pbest[:, best], pbest_cost[best]


@pytest.mark.parametrize(("mode", "swarm"), [(CPSO, SwarmConfig()), (PSO, PURE_PSO),
                                             (CPSO, SwarmConfig(chaos_factor=0.5))])
def test_fast_optimiser_matches_its_numpy_twin(mode, swarm):
    _, args = random_team_problem(np.random.default_rng(20 + mode), 1.0)
    n = args[0].shape[0]
    low, high = np.r_[np.full(n, -1.0), np.full(n, -1.5)], np.r_[np.full(n, 1.0), np.full(n, 1.5)]
    seeds = np.r_[np.full(n, 0.3), np.full(n, 2.0)][None]  # the rates clipped to 1.5
    budget = (40, 6, swarm.as_array(), seeds, mode)
    for key in (0, 12345, 2**63 - 2):
        best, cost = optimise_team_fast(key, low, high, *budget, TeamProblem(*args))
        want, want_cost = _numpy_fast_optimise(key, low, high, *budget, args)
        np.testing.assert_allclose(best, want, rtol=1e-9, atol=1e-12)
        assert cost == pytest.approx(want_cost, rel=1e-9)
    again = optimise_team_fast(12345, low, high, *budget, TeamProblem(*args))[0]
    np.testing.assert_array_equal(again, optimise_team_fast(12345, low, high, *budget,
                                                            TeamProblem(*args))[0])
    other = optimise_team_fast(12346, low, high, *budget, TeamProblem(*args))[0]
    assert not np.array_equal(again, other)


def test_unknown_kernel_is_refused():
    from baselines.swarm.policies import SwarmPlannerConfig

    with pytest.raises(ValueError, match="kernel must be one of"):
        SwarmPlannerConfig(kernel="turbo")
