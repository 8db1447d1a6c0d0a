"""The swarm planners' decision around the optimiser, in one compiled call: the search box
(``_team_kernel.swarm_bounds``), the warm start, the team problem, the optimiser (the exact
kernel, ``_team_kernel.optimise_team``, or the fast one, ``_fast_team_kernel``) and the
commanded decision with the airspeed that gives its speed rate.

``swarm_policies._SwarmPolicy._solve`` calls it; the arithmetic is what that method did with
numpy (so the decisions are the same to the bit), in one call instead of ~15 numpy operations
on a few numbers each, whose per-call overhead was a large share of the decision.

The fast kernel's entry point takes its key, not the Generator: numba is slow to accept a
``numpy.random.Generator`` from Python, so only the exact kernel, which draws from it, gets it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from baselines.swarm._fast_team_kernel import optimise_team_fast
from baselines.swarm._team_kernel import TeamProblem, optimise_team, swarm_bounds
from uav_coop_env.common.limits import TRIM_OVERLOAD


@njit(cache=True, inline="always")
def _search(speed, last, window, offset, has_offset, speed_cap, n_max, v_min, max_rate, dt):
    """``(low, high, seeds)``: the search box (``swarm_bounds``, its overload window around
    the ``(N,)`` first half of the ``(2N,)`` previous decision ``last``, or around trim where
    ``last`` is empty: the episode's first decision) and the warm start (``last`` as the one
    seeded particle, its overloads less the ``(N,)`` feed-forward ``offset`` where
    ``has_offset``; none at the first decision)."""
    n = speed.size
    has_last = last.size > 0
    around = np.full(n, TRIM_OVERLOAD) if not has_last else np.ascontiguousarray(last[:n])
    low, high = swarm_bounds(speed, around, window, offset, speed_cap, n_max, v_min,
                             max_rate, dt)
    seeds = np.zeros((1 if has_last else 0, 2 * n))
    if has_last:
        seeds[0, :] = last
        if has_offset:
            seeds[0, :n] -= offset
    return low, high, seeds


@njit(cache=True, inline="always")
def _command(best, speed, offset, has_offset, speed_gain):
    """``(command (2N,), airspeed command (N,))``: the decision with the feed-forward
    ``offset`` added back to its overloads where ``has_offset``, and the airspeed
    ``V + dV/dt / K_V`` the autothrottle (gain ``speed_gain`` 1/s) turns into that rate."""
    n = speed.size
    command = best.copy()
    if has_offset:
        command[:n] += offset
    return command, speed + command[n:] / speed_gain


#: Where ``_command``'s inputs sit in a decision's arguments (``solve_team_fast``).
_OFFSET, _HAS_OFFSET, _SPEED_GAIN, _SPEED = 2, 3, 6, 12


@njit(cache=True)
def _prepare(last, window, offset, has_offset, speed_cap, max_rate, speed_gain, particles,
             generations, params, mode, pose, speed, wind, dt, horizon, v_min, v_max, n_max,
             target, tangent, heading_weight, flying, feedforward, safety, collision,
             separation_weight, spread_weight, crash_penalty, t_end, slots, centre, terminal):
    """The optimiser's arguments but its stream: ``(low, high, particles, generations,
    params, seeds, mode, problem)`` (``_search``; ``TeamProblem`` of the fields given)."""
    low, high, seeds = _search(speed, last, window, offset, has_offset, speed_cap, n_max,
                               v_min, max_rate, dt)
    q = TeamProblem(pose, speed, wind, dt, horizon, v_min, v_max, n_max, target, tangent,
                    heading_weight, flying, feedforward, safety, collision,
                    separation_weight, spread_weight, crash_penalty, t_end, slots, centre,
                    terminal)
    return low, high, particles, generations, params, seeds, mode, q


@njit(cache=True)
def solve_team_fast(key, *decision):
    """One decision by the fast kernel (``optimise_team_fast`` with ``key``): ``(command
    (2N,), airspeed command (N,))`` (``_command``). ``decision`` is, in order: ``last``,
    ``window`` (NaN: none), ``offset``, ``has_offset``, ``speed_cap`` (as in ``_search``);
    ``max_rate`` (m/s^2), the speed rate's bound; ``speed_gain`` (``_command``);
    ``particles``, ``generations``, ``params`` and ``mode``, the swarm's; then
    ``TeamProblem``'s fields in its order."""
    best, _ = optimise_team_fast(key, *_prepare(*decision))
    return _command(best, decision[_SPEED], decision[_OFFSET], decision[_HAS_OFFSET],
                    decision[_SPEED_GAIN])


@njit(cache=True)
def solve_team_exact(gen, *decision):
    """``solve_team_fast`` by the exact kernel (``optimise_team``, drawing from the
    ``numpy.random.Generator`` ``gen``)."""
    best, _ = optimise_team(gen, *_prepare(*decision))
    return _command(best, decision[_SPEED], decision[_OFFSET], decision[_HAS_OFFSET],
                    decision[_SPEED_GAIN])
