"""Particle swarm optimisation, with the chaotic perturbation of the paper's CPSO (Sec. 3.2.1).

One generation is a handful of array operations over all particles at once (no Python loop
over particles); the fitness is called once per generation with every particle's position.

Per generation (x: positions, v: velocities, c: chaos states in (0, 1)):

    v <- w v + c1 r1 (pbest - x) + c2 r2 (gbest - x)
    c <- mu c (1 - c)                                  logistic map, mu = 4: fully chaotic
    x <- x + v + xi_k (c - 1/2) (high - low)           x_{k+1} = x_k + v_{k+1} + xi chaos(x_k)
                                                       (xi_k decays linearly to 0)
    crossover (probability 0.8 per particle): uniform mix with a random particle's pbest
    mutation  (probability 0.05 per coordinate): a fresh uniform draw within the bounds

then clip to the bounds, evaluate, update the personal and global bests. Without chaos
(``chaos_factor = 0``) it is a plain PSO with the same genetic operators.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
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


def optimise(fitness: Callable[[NDArray[np.float64]], NDArray[np.float64]],
             low: NDArray[np.float64], high: NDArray[np.float64], config: SwarmConfig,
             rng: np.random.Generator, seed_positions: NDArray[np.float64] | None = None,
             ) -> tuple[NDArray[np.float64], float]:
    """Minimise ``fitness`` over the box ``[low, high]``.

    Args:
        fitness: maps ``(P, D)`` positions to ``(P,)`` costs.
        low, high: ``(D,)`` bounds.
        config: swarm parameters. rng: the only source of randomness.
        seed_positions: ``(S, D)`` positions to include in the first generation (e.g. the
            previous step's answer), clipped to the bounds.

    Returns:
        ``(best position (D,), best cost)``.
    """
    p, d = config.particles, low.size
    span = high - low
    x = low + rng.random((p, d)) * span
    if seed_positions is not None:
        k = min(len(seed_positions), p)
        x[:k] = np.clip(seed_positions[:k], low, high)
    v = np.zeros((p, d))
    chaos = rng.uniform(0.05, 0.95, (p, d))
    cost = fitness(x)
    pbest, pbest_cost = x.copy(), cost.copy()
    g = int(np.argmin(cost))
    gbest, gbest_cost = x[g].copy(), float(cost[g])
    for gen in range(config.generations):
        # The chaotic kick shrinks linearly to zero over the generations (ours: the paper gives
        # no schedule), so the swarm explores early and can settle at the end.
        xi = config.chaos_factor * (1.0 - gen / config.generations)
        r1, r2 = rng.random((p, d)), rng.random((p, d))
        v = (config.inertia * v + config.cognitive * r1 * (pbest - x)
             + config.social * r2 * (gbest - x))
        chaos = config.chaos_mu * chaos * (1.0 - chaos)
        x = x + v + xi * (chaos - 0.5) * span
        cross = rng.random(p) < config.crossover_probability
        partner = pbest[rng.integers(0, p, p)]
        take = cross[:, None] & (rng.random((p, d)) < 0.5)
        x = np.where(take, partner, x)
        mutate = rng.random((p, d)) < config.mutation_probability
        x = np.where(mutate, low + rng.random((p, d)) * span, x)
        x = np.clip(x, low, high)
        cost = fitness(x)
        better = cost < pbest_cost
        pbest[better], pbest_cost[better] = x[better], cost[better]
        g = int(np.argmin(pbest_cost))
        if pbest_cost[g] < gbest_cost:
            gbest, gbest_cost = pbest[g].copy(), float(pbest_cost[g])
    return gbest, gbest_cost
