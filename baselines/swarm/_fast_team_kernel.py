"""The swarm planners' fast kernel (``SwarmPlannerConfig(kernel="fast")``): the same swarm,
model and cost as ``_team_kernel``, optimised ~1.8x faster, but with other random draws and
round-off, so its decisions differ from the exact kernel's (whose decisions every published
Dubins-CPSO and PSO figure comes from).

What differs from the exact kernel, and why each is faster:

- **Counter-based draws.** Each random number is a hash of its own index, the SplitMix64
  finaliser of ``key + counter * GAMMA`` (Steele, Lea & Flood 2014: the SplitMix64 stream
  is exactly that sequence). ``key`` comes from the policy's ``numpy.random.Generator``, one
  draw per decision, so an episode still replays from its seed. The counter of a draw names
  what it is for (generation, stream, coordinate, particle: ``draw_counter``), so the loops
  draw as they go (no arrays of draws) and skip the draws an operator with probability 0
  would not use (pure PSO: the velocity's alone). One 64-bit draw serves two uniforms of 32
  bits where that resolution is plenty (``uniform_pair``: the velocity update's two
  coefficients, the crossover's and the mutation's coins, whether a particle crosses and
  with whom, a first position and its chaos state); a mutation's fresh value takes 53 bits
  (``uniform``). The exact kernel's ~4,200 draws a generation go through numba's
  ``Generator`` one call at a time (~2.7 ns each); these are ~1,700 hashes (~2 ns each).
- **Multiplications by the series' reciprocal constants** instead of divisions by them in the
  heading's turn (``angles.rotate_unit``'s series), and ``sqrt(dx^2 + dz^2)`` instead of
  ``hypot`` for the distances to the targets: each differs in the last bit. The cost is the
  exact kernel's own loop (``team_cost_of_columns``) with its ``fast`` switch on.
- The swarm is kept coordinates-first, ``(D, P)``, so every loop over particles is innermost
  and vectorises.

Everything else is the exact kernel's: the swarm's move (``swarm`` module docstring, with
the same parameters), the clip to the bounds, the personal and global bests, the seeded
first positions, the prediction model and every term of the cost. ``tests/test_fast_swarm.py``
holds the cost to the numpy oracle of the exact one (to round-off) and the whole optimiser
to a numpy twin that draws the same counters.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from baselines.swarm._team_kernel import team_cost_of_columns

#: SplitMix64's increment (the golden ratio's 64 fractional bits) and finaliser constants.
GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TO_UNIT = 2.0 ** -53
#: A 32-bit half of a draw: its scale into [0, 1) and the low half's mask.
_TO_HALF = 2.0 ** -32
_LOW_HALF = np.uint64(0xFFFFFFFF)

#: Random streams of a generation (``draw_counter``'s ``stream``): per coordinate and
#: particle the velocity update's two coefficients (one draw: ``uniform_pair``), the
#: crossover's coin and the mutation's (one draw), and a mutation's fresh value; per particle
#: (coordinate 0) whether it crosses and with whom (one draw).
VELOCITY, TAKE_MUTATE, FRESH, CROSS_PARTNER = range(4)
#: The first swarm's stream (generation 0): a particle's coordinate and its chaos state
#: (one draw).
START = 0
STREAMS = 4


@njit(cache=True, inline="always")
def draw_counter(generation, stream, coordinate, particle, dims, particles):
    """The index of one draw: generation (0 = the first swarm, k + 1 = the k-th move),
    stream (``VELOCITY`` ... ``CROSS_PARTNER``, or ``START``), coordinate and particle."""
    return ((generation * STREAMS + stream) * dims + coordinate) * particles + particle + 1


@njit(cache=True, inline="always")
def splitmix64(key, counter):
    """The ``counter``-th output (from 1) of the SplitMix64 generator seeded with ``key``: its
    finaliser of ``key + counter * GAMMA`` (uint64 arithmetic, wrapping)."""
    z = np.uint64(key) + np.uint64(counter) * GAMMA
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def uniform(key, counter):
    """The draw ``counter`` of the stream ``key``, uniform in [0, 1): the top 53 bits of
    ``splitmix64``, as numpy turns a 64-bit draw into a double."""
    # Through a signed integer (exact: the 53 bits fit), whose conversion is one instruction
    # where an unsigned 64-bit one is a branch and two.
    return float(np.int64(splitmix64(key, counter) >> np.uint64(11))) * _TO_UNIT


@njit(cache=True, inline="always")
def uniform_pair(key, counter):
    """Two draws uniform in [0, 1) from draw ``counter`` of the stream ``key``: its high and
    its low 32 bits (resolution 2^-32: enough for coefficients and coins)."""
    z = splitmix64(key, counter)
    return (float(np.int64(z >> np.uint64(32))) * _TO_HALF,
            float(np.int64(z & _LOW_HALF)) * _TO_HALF)


@njit(cache=True)
def initial_swarm(key, low, high, particles, seeds):
    """``(x, v, chaos)``, each ``(D, P)``: uniform positions (the first ``len(seeds)``
    particles replaced by the ``(S, D)`` seeds, clipped), zero velocities, chaos states
    uniform in (0.05, 0.95)."""
    d = low.size
    x, chaos = np.empty((d, particles)), np.empty((d, particles))
    for j in range(d):
        span = high[j] - low[j]
        for i in range(particles):
            u_x, u_chaos = uniform_pair(key, draw_counter(0, START, j, i, d, particles))
            x[j, i], chaos[j, i] = low[j] + u_x * span, 0.05 + 0.9 * u_chaos
        for k in range(min(seeds.shape[0], particles)):
            x[j, k] = min(high[j], max(low[j], seeds[k, j]))
    return x, np.zeros((d, particles)), chaos


@njit(cache=True)
def move_swarm(key, generation, x, v, chaos, pbest, gbest, low, high, params, xi):
    """One generation's move (``swarm.move``'s operators and order) of the ``(D, P)`` swarm,
    in place. ``generation`` is 1 for the first move."""
    d, p = x.shape
    w, c1, c2, cross_p, mut_p, mu = params[0], params[1], params[2], params[3], params[4], \
        params[6]
    crossing = np.zeros(p, dtype=np.bool_)
    partner = np.zeros(p, dtype=np.int64)
    if cross_p > 0.0:
        for i in range(p):
            u_cross, u_partner = uniform_pair(key, draw_counter(generation, CROSS_PARTNER, 0, i,
                                                                d, p))
            crossing[i], partner[i] = u_cross < cross_p, int(u_partner * p)
    for j in range(d):
        lo, hi, span, best = low[j], high[j], high[j] - low[j], gbest[j]
        for i in range(p):
            r1, r2 = uniform_pair(key, draw_counter(generation, VELOCITY, j, i, d, p))
            xj = x[j, i]
            vj = w * v[j, i] + c1 * r1 * (pbest[j, i] - xj) + c2 * r2 * (best - xj)
            cj = mu * chaos[j, i] * (1.0 - chaos[j, i])
            v[j, i], chaos[j, i] = vj, cj
            x[j, i] = xj + vj + xi * (cj - 0.5) * span
        if cross_p > 0.0 or mut_p > 0.0:
            for i in range(p):
                u_take, u_mutate = uniform_pair(key, draw_counter(generation, TAKE_MUTATE, j, i,
                                                                  d, p))
                # A select, not a branch: the coins are random, so a branch on them would
                # mispredict often (a mutation is rare enough to branch on).
                mated = pbest[j, partner[i]]
                x[j, i] = mated if crossing[i] & (u_take < 0.5) else x[j, i]
                if u_mutate < mut_p:
                    x[j, i] = lo + uniform(key, draw_counter(generation, FRESH, j, i, d, p)) * span
        for i in range(p):
            x[j, i] = min(hi, max(lo, x[j, i]))


@njit(cache=True)
def keep_best_swarm(x, cost, pbest, pbest_cost, better):
    """Update the ``(D, P)`` personal bests in place; returns the best particle's index (the
    first of equal costs, as ``swarm.keep_best``). ``better`` ``(P,)`` bool is scratch (the
    caller's, one for every generation)."""
    d, p = x.shape
    # Selects, not branches: whether a particle improves is close to a coin flip.
    for i in range(p):
        better[i] = cost[i] < pbest_cost[i]
        pbest_cost[i] = cost[i] if better[i] else pbest_cost[i]
    for j in range(d):
        for i in range(p):
            pbest[j, i] = x[j, i] if better[i] else pbest[j, i]
    best = 0
    for i in range(1, p):
        if pbest_cost[i] < pbest_cost[best]:
            best = i
    return best


@njit(cache=True)
def fast_team_cost(xt, mode, q):
    """``(P,)`` cost of the ``(2N, P)`` particles ``xt`` (overloads, then speed rates) for the
    ``TeamProblem`` ``q``: ``_team_kernel.team_cost``'s model and terms with the fast
    arithmetic (module docstring)."""
    return team_cost_of_columns(xt, mode, q, True)


@njit(cache=True)
def optimise_team_fast(key, low, high, particles, generations, params, seeds, mode, q):
    """``_team_kernel.optimise_team`` with this module's draws and cost (module docstring):
    returns ``(best (D,), its cost)``. ``key`` (an integer in [0, 2^63)) names the
    decision's stream of draws."""
    x, v, chaos = initial_swarm(key, low, high, particles, seeds)
    pbest = x.copy()
    pbest_cost = fast_team_cost(x, mode, q)
    g = np.argmin(pbest_cost)
    gbest = pbest[:, g].copy()
    better = np.empty(x.shape[1], dtype=np.bool_)
    for k in range(generations):
        xi = params[5] * (1.0 - k / generations)
        move_swarm(key, k + 1, x, v, chaos, pbest, gbest, low, high, params, xi)
        g = keep_best_swarm(x, fast_team_cost(x, mode, q), pbest, pbest_cost, better)
        gbest[:] = pbest[:, g]
    return gbest.copy(), pbest_cost[g]
