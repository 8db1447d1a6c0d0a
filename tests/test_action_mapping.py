"""The action mapping the environment card publishes, with its numbers written out:
absolute n_z = a0 n_max, V = V0 (1 + 0.2 a1); residual n_z = n_nom + s0 a0 n_max,
V = V_nom + s1 a1 (0.2 V0); both clipped to |n_z| <= n_max and 0.8 V0 <= V <= 1.2 V0
(Table 2: n_max = 1, V0 = 100 m/s). And its inverse, which the scripted policies act by."""

from __future__ import annotations

import numpy as np

from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.sim.actions import absolute_actions_for_commands, commands_from_actions

LIMITS = VehicleLimits()  # n_max 1, V0 100 m/s, speed 80-120 m/s


def test_absolute_actions_map_to_overload_and_speed():
    actions = np.array([[0.0, 0.0], [1.0, 1.0], [-1.0, -1.0], [0.5, 0.5], [-0.25, -0.5]])
    np.testing.assert_allclose(commands_from_actions(actions, LIMITS),
                               [[0.0, 100.0], [1.0, 120.0], [-1.0, 80.0], [0.5, 110.0],
                                [-0.25, 90.0]], rtol=0, atol=1e-12)


def test_residual_actions_add_to_the_nominal_command():
    nominal = np.array([[0.2, 100.0], [0.9, 118.0]])
    actions = np.array([[0.5, 0.5], [1.0, 1.0]])
    got = commands_from_actions(actions, LIMITS, nominal, residual_scale=(0.5, 0.5))
    # 0.2 + 0.5 x 0.5 x 1, 100 + 0.5 x 0.5 x 20; then 0.9 + 0.5 and 118 + 10, clipped.
    np.testing.assert_allclose(got, [[0.45, 105.0], [1.0, 120.0]], rtol=0, atol=1e-12)
    # At the default scale one unit spans the whole half-range.
    np.testing.assert_allclose(commands_from_actions(np.array([[1.0, -0.5]]), LIMITS,
                                                     np.array([[-0.5, 100.0]])),
                               [[0.5, 90.0]], rtol=0, atol=1e-12)


def test_the_inverse_gives_the_actions_of_a_command():
    got = absolute_actions_for_commands(np.array([0.5, -1.0, 2.0]),
                                        np.array([110.0, 80.0, 130.0]), LIMITS)
    # 0.5 / 1 and (110 - 100) / 20; -1 and -1; beyond the limits clipped to 1.
    np.testing.assert_allclose(got, [[0.5, 0.5], [-1.0, -1.0], [1.0, 1.0]], rtol=0, atol=1e-7)
    assert got.dtype == np.float32
    back = commands_from_actions(got[:2].astype(np.float64), LIMITS)
    np.testing.assert_allclose(back, [[0.5, 110.0], [-1.0, 80.0]], rtol=0, atol=1e-5)


def test_the_mapping_scales_with_the_vehicles_own_limits():
    # A vehicle with n_max 0.8 and V0 80 m/s (speed 64-96 m/s): every factor shows.
    limits = VehicleLimits(max_overload=0.8, nominal_speed_mps=80.0)
    np.testing.assert_allclose(commands_from_actions(np.array([[0.5, 0.5]]), limits),
                               [[0.4, 88.0]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        commands_from_actions(np.array([[0.5, 0.5]]), limits, np.array([[0.1, 80.0]]),
                              residual_scale=(0.5, 0.5)), [[0.3, 84.0]], rtol=0, atol=1e-12)
    np.testing.assert_allclose(absolute_actions_for_commands(
        np.array([0.4]), np.array([88.0]), limits), [[0.5, 0.5]], rtol=0, atol=1e-7)
