"""The swarm planners' decision in one compiled call (``baselines.swarm._decision_kernel``) against
the same decision assembled from its parts in numpy; the team cost of any number of
particles against each particle's own; the re-planner's compiled step counter against its
numpy formula."""

from __future__ import annotations

import math

import numpy as np
import pytest

from baselines.replan import _count_limited_steps
from baselines.swarm._decision_kernel import solve_team_exact, solve_team_fast
from baselines.swarm._fast_team_kernel import optimise_team_fast
from baselines.swarm._team_kernel import CPSO, PSO, TeamProblem, optimise_team, swarm_bounds
from baselines.swarm.optimizer import SwarmConfig
from tests.swarm_oracle import numpy_team_cost, random_team_problem
from uav_coop_env.common.limits import TRIM_OVERLOAD

_SPEED_GAIN = 0.15


def _decision_from_parts(kernel, stream, last, window, offset, has_offset, speed_cap, args,
                         mode, swarm):
    """What ``_SwarmPolicy._solve`` did before the compiled call: the box, the warm start,
    the optimiser, the command and the airspeed, each a numpy step."""
    q = TeamProblem(*args)
    n = q.speed.size
    around = np.full(n, TRIM_OVERLOAD) if last.size == 0 else np.ascontiguousarray(last[:n])
    low, high = swarm_bounds(q.speed, around, window, offset, speed_cap, q.n_max, q.v_min,
                             1.5, q.dt)
    seeds = np.zeros((0, 2 * n))
    if last.size:
        seeds = last.copy()[None]
        if has_offset:
            seeds[0, :n] -= offset
    budget = (40, 5, swarm.as_array(), seeds, mode, q)
    if kernel == "fast":
        best, _ = optimise_team_fast(stream, low, high, *budget)
    else:
        best, _ = optimise_team(stream, low, high, *budget)
    command = best.copy()
    if has_offset:
        command[:n] += offset
    return command, q.speed + command[n:] / _SPEED_GAIN


@pytest.mark.parametrize("kernel", ["fast", "exact"])
@pytest.mark.parametrize("mode", [CPSO, PSO])
@pytest.mark.parametrize(("first", "has_offset", "capped"),
                         [(True, False, False), (False, False, False), (False, True, True)])
def test_compiled_decision_equals_its_parts(kernel, mode, first, has_offset, capped):
    rng = np.random.default_rng(7 + mode)
    _, args = random_team_problem(rng, 1.0)
    n = args[0].shape[0]
    last = np.zeros(0) if first else np.r_[rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)]
    offset = rng.uniform(-0.2, 0.2, n) if has_offset else np.zeros(n)
    speed_cap = np.full(n, 100.0) if capped else np.full(n, 120.0)
    window = math.nan if mode == PSO else 0.4
    swarm = SwarmConfig()
    for seed in (0, 1):
        streams = ((12345 + seed, 12345 + seed) if kernel == "fast"
                   else (np.random.default_rng(seed), np.random.default_rng(seed)))
        solve = solve_team_fast if kernel == "fast" else solve_team_exact
        command, speed = solve(streams[0], last, window, offset, has_offset, speed_cap, 1.5,
                               _SPEED_GAIN, 40, 5, swarm.as_array(), mode, *args)
        want_command, want_speed = _decision_from_parts(
            kernel, streams[1], last, window, offset, has_offset, speed_cap, args, mode, swarm)
        np.testing.assert_array_equal(command, want_command)
        np.testing.assert_array_equal(speed, want_speed)
        if kernel == "exact":  # both drew the same numbers from their Generators
            assert streams[0].random() == streams[1].random()


@pytest.mark.parametrize("mode", [CPSO, PSO])
@pytest.mark.parametrize("n_max", [1.0, 30.0])  # 30: the exact rotation for large turns
def test_cost_of_any_particle_count_is_each_particles_own(mode, n_max):
    """The cost pads the particles to whole vectors: every particle's cost, among 1 to 103
    others, is the one it has evaluated in a block of 8 (no padding), to the bit."""
    from baselines.swarm._team_kernel import team_cost_of_columns

    rng = np.random.default_rng(3)
    x, args = random_team_problem(rng, n_max, particles=104)
    q = TeamProblem(*args)
    xt = np.ascontiguousarray(x.T)
    for fast in (False, True):
        alone = np.concatenate([team_cost_of_columns(np.ascontiguousarray(xt[:, k:k + 8]),
                                                     mode, q, fast) for k in range(0, 104, 8)])
        for count in (1, 3, 8, 13, 100, 103):
            got = team_cost_of_columns(np.ascontiguousarray(xt[:, :count]), mode, q, fast)
            assert got.shape == (count,)
            np.testing.assert_array_equal(got, alone[:count])


def test_limited_step_counter_matches_its_numpy_formula():
    rng = np.random.default_rng(11)
    steps = np.zeros(6, dtype=np.int64)
    want = steps.copy()
    for _ in range(300):
        flying = rng.random(6) < 0.8
        commanded = rng.uniform(-2, 2, 6)
        executed = commanded * rng.choice([1.0, 0.95, 0.5], 6)
        executed[rng.random(6) < 0.05] = np.nan
        due = _count_limited_steps(steps, flying, executed, commanded, 0.02, 3)
        limited = flying & (np.abs(executed) < np.abs(commanded) - 0.02)
        want = np.where(limited, want + 1, 0)
        np.testing.assert_array_equal(steps, want)
        assert due == bool((want >= 3).any())


@pytest.mark.parametrize("mode", [CPSO, PSO])
def test_pairs_skipped_as_far_apart_are_those_no_particle_brings_near(mode):
    """Two UAVs flying head-on at full speed close by 1,200 m over the horizon; the cost
    skips a pair only when it is farther apart than every particle can close, so across the
    distances where the separation penalty starts (1,700 m: 500 m left) the cost is the
    numpy oracle's, which computes every pair."""
    from baselines.swarm._team_kernel import team_cost

    rng = np.random.default_rng(4)
    x, args = random_team_problem(rng, 1.0, particles=48)
    x[:, 2:4] = 0.0  # the two that meet fly straight (the rest of the decision random)
    x[:, 6:8] = 1.5  # and speed up
    fields = list(args)
    fields[1] = np.full(4, 120.0)  # at v_max already
    fields[2] = np.zeros(2)
    fields[11] = np.array([True, True, True, True])
    fields[13], fields[14] = 500.0, 50.0
    for distance in (1650.0, 1690.0, 1699.0, 1701.0, 1710.0, 1760.0):
        pose = np.array([[-9000.0, 0.0, 0.0], [9000.0, 0.0, 0.0],
                         [0.0, 0.0, 0.0], [distance, 0.0, math.pi]])
        fields[0] = pose
        got = team_cost(np.ascontiguousarray(x), mode, TeamProblem(*fields))
        want = numpy_team_cost(x, mode, *fields)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
        if distance < 1700.0:  # the penalty is there, so the pair was not skipped
            unpenalised = fields.copy()
            unpenalised[15] = 0.0  # separation_weight
            assert (got > team_cost(np.ascontiguousarray(x), mode,
                                    TeamProblem(*unpenalised))).all()
