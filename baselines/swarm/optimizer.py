"""Particle swarm optimisation, with the chaotic perturbation of the paper's CPSO (Sec. 3.2.1).

One generation is a handful of array operations over all particles at once (no Python loop
over particles). Per generation (x: positions, v: velocities, c: chaos states in (0, 1)):

    v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)
    c <- mu c (1 - c)                                  logistic map, mu = 4: fully chaotic
    x <- x + v + xi_k (c - 1/2) (high - low)           x_{k+1} = x_k + v_{k+1} + xi chaos(x_k)
                                                       (xi_k decays linearly to 0)
    crossover (probability 0.8 per particle): uniform mix with a random particle's pbest
    mutation  (probability 0.05 per coordinate): a fresh uniform draw within the bounds

then clip to the bounds, evaluate, update the personal and global bests. Without chaos
(``chaos_factor = 0``) it is a plain PSO with the same genetic operators.

The generation step is compiled (``move``, ``keep_best``) and shared by ``optimise`` (any
numpy fitness) and the compiled team planner of ``_team_kernel``; both draw from the
``numpy.random.Generator`` handed in, in the same order, so they replay each other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray


@dataclass(frozen=True)
class SwarmConfig:
    """Swarm parameters; Table 2 gives particles, generations, crossover and mutation."""

    particles: int = 100
    """Table 2: number of particles in CPSO."""
    generations: int = 10
    """Table 2: number of evolutionary generations."""
    crossover_probability: float = 0.8
    """Table 2: crossover probability."""
    mutation_probability: float = 0.05
    """Table 2: mutation probability."""
    inertia: float = 0.7
    """w (ours: Clerc's constriction-equivalent 0.729, rounded)."""
    cognitive: float = 1.5
    """c1 (ours)."""
    social: float = 1.5
    """c2 (ours)."""
    chaos_factor: float = 0.05
    """xi at the first generation, as a fraction of each coordinate's range (ours; 0 disables
    chaos)."""
    chaos_mu: float = 4.0
    """Sec. 3.2.1: mu = 4, the logistic map's fully chaotic regime."""

    def __post_init__(self) -> None:
        if self.particles < 2 or self.generations < 1:
            raise ValueError("particles must be >= 2 and generations >= 1")
        for name in ("crossover_probability", "mutation_probability"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in [0, 1]; got {getattr(self, name)}")
        if not 0 <= self.chaos_factor <= 1:
            raise ValueError(f"chaos_factor must be in [0, 1]; got {self.chaos_factor}")

    def as_array(self) -> NDArray[np.float64]:
        """(w, c1, c2, crossover, mutation, xi, mu) for the compiled steps."""
        return np.array([self.inertia, self.cognitive, self.social, self.crossover_probability,
                         self.mutation_probability, self.chaos_factor, self.chaos_mu])


@njit(cache=True)
def initial(gen, low, high, particles, seeds):
    """Uniform positions (the first ``len(seeds)`` replaced by the seeds), zero velocities,
    chaos states uniform in (0.05, 0.95)."""
    d = low.size
    x = low + gen.random((particles, d)) * (high - low)
    for k in range(min(seeds.shape[0], particles)):
        for j in range(d):
            x[k, j] = min(high[j], max(low[j], seeds[k, j]))
    return x, np.zeros((particles, d)), gen.uniform(0.05, 0.95, (particles, d))


@njit(cache=True)
def move(gen, x, v, chaos, pbest, gbest, low, high, params, xi):
    """One generation's move of every particle (module docstring); returns the new x and
    updates ``v`` and ``chaos`` in place."""
    p, d = x.shape
    w, c1, c2, cross_p, mut_p, mu = params[0], params[1], params[2], params[3], params[4], \
        params[6]
    span = high - low
    r1 = gen.random((p, d))
    r2 = gen.random((p, d))
    cross = gen.random(p)
    partner = gen.integers(0, p, p)
    take = gen.random((p, d))
    mutate = gen.random((p, d))
    fresh = gen.random((p, d))
    out = np.empty_like(x)
    for i in range(p):
        crossing = cross[i] < cross_p
        mate = pbest[partner[i]]
        for j in range(d):
            v[i, j] = w * v[i, j] + c1 * r1[i, j] * (pbest[i, j] - x[i, j]) + \
                c2 * r2[i, j] * (gbest[j] - x[i, j])
            chaos[i, j] = mu * chaos[i, j] * (1.0 - chaos[i, j])
            y = x[i, j] + v[i, j] + xi * (chaos[i, j] - 0.5) * span[j]
            # Both alternatives computed and selected, not branched on: the coin flips are
            # random, so branches on them mispredict half the time.
            mated, redrawn = mate[j], low[j] + fresh[i, j] * span[j]
            y = mated if crossing & (take[i, j] < 0.5) else y
            y = redrawn if mutate[i, j] < mut_p else y
            out[i, j] = min(high[j], max(low[j], y))
    return out


@njit(cache=True)
def keep_best(x, cost, pbest, pbest_cost):
    """Update the personal bests in place; returns the index of the best one."""
    best = 0
    for i in range(x.shape[0]):
        if cost[i] < pbest_cost[i]:
            pbest_cost[i] = cost[i]
            pbest[i] = x[i]
        if pbest_cost[i] < pbest_cost[best]:
            best = i
    return best


def optimise(fitness: Callable[[NDArray[np.float64]], NDArray[np.float64]],
             low: NDArray[np.float64], high: NDArray[np.float64], config: SwarmConfig,
             rng: np.random.Generator, seed_positions: NDArray[np.float64] | None = None,
             ) -> tuple[NDArray[np.float64], float]:
    """Minimise ``fitness`` over the box ``[low, high]``.

    Args:
        fitness: maps ``(P, D)`` positions to ``(P,)`` costs.
        low: ``(D,)`` lower bounds.
        high: ``(D,)`` upper bounds.
        config: swarm parameters.
        rng: the only source of randomness.
        seed_positions: ``(S, D)`` positions to include in the first generation (e.g. the
            previous step's answer), clipped to the bounds.

    Returns:
        ``(best position (D,), best cost)``.
    """
    low, high = np.asarray(low, float), np.asarray(high, float)
    seeds = np.zeros((0, low.size)) if seed_positions is None else np.asarray(seed_positions,
                                                                            float)
    params = config.as_array()
    x, v, chaos = initial(rng, low, high, config.particles, seeds)
    pbest, pbest_cost = x.copy(), np.asarray(fitness(x), float).copy()
    g = int(np.argmin(pbest_cost))
    for gen in range(config.generations):
        xi = config.chaos_factor * (1.0 - gen / config.generations)
        x = move(rng, x, v, chaos, pbest, pbest[g].copy(), low, high, params, xi)
        g = keep_best(x, np.asarray(fitness(x), float), pbest, pbest_cost)
    return pbest[g].copy(), float(pbest_cost[g])
