"""The lane kernel (``SixDofConfig(kernel="lanes")``) against the per-body 6-DOF kernel: the
same RK4 flight to round-off, whatever the batch size, mode, autopilot period, wind and
bias; and each body's flight independent of the bodies beside it, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from uav_coop_env.plants import Disturbance, SixDof, SixDofConfig, SixDofPlant


def _flight(plant, n_bodies, seconds, seed):
    """States ``(T, n_bodies, NS)`` of a manoeuvring flight: commands re-drawn every 0.5 s
    over the whole overload and speed range, a gusty wind with rates (turbulence's inertial
    force) and actuator biases."""
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-5e3, 5e3, (n_bodies, 2)),
                             rng.uniform(-np.pi, np.pi, n_bodies)])
    state = plant.initial_state(poses[None], speed_mps=rng.uniform(85.0, 115.0, n_bodies)[None])
    bias = rng.uniform(-0.08, 0.08, (1, n_bodies))
    history = []
    for _ in range(int(round(seconds / 0.5))):
        command = np.stack([rng.uniform(-1.3, 1.3, n_bodies), rng.uniform(70.0, 130.0, n_bodies)],
                           -1)[None]
        disturbance = Disturbance(wind_mps=rng.uniform(-6.0, 6.0, (1, n_bodies, 3)),
                                  wind_rate_mps2=rng.uniform(-1.5, 1.5, (1, n_bodies, 3)),
                                  overload_bias=bias)
        state = plant.step(state, command, disturbance, 0.5)
        history.append(state[0])
    return np.array(history)


@pytest.mark.parametrize("n_bodies", [1, 7, 8, 9, 37])
@pytest.mark.parametrize(("level_flight", "autopilot_substeps"),
                         [(True, 1), (False, 1), (True, 5), (False, 5)])
def test_lanes_fly_the_per_body_rk4_to_round_off(n_bodies, level_flight, autopilot_substeps):
    """Over 60 s of hard manoeuvring (about 6 km), positions agree to 1e-6 m and every state
    to 1e-9 relative; the flights do move and bank (the comparison is not between trims)."""
    configs = {kernel: SixDofConfig(level_flight=level_flight, kernel=kernel,
                                    autopilot_substeps=autopilot_substeps)
               for kernel in ("per_body", "lanes")}
    per_body, lanes = (_flight(SixDofPlant(c), n_bodies, 60.0, seed=n_bodies)
                       for c in configs.values())
    assert np.isfinite(lanes).all()
    legs = np.diff(lanes[..., [SixDof.X, SixDof.Z]], axis=0)
    assert np.hypot(legs[..., 0], legs[..., 1]).sum(axis=0).min() > 5e3  # m flown, each body
    assert np.abs(lanes[..., SixDof.ROLL]).max() > 0.5  # banked hard
    np.testing.assert_allclose(lanes[..., [SixDof.X, SixDof.Z, SixDof.ALT]],
                               per_body[..., [SixDof.X, SixDof.Z, SixDof.ALT]], rtol=0, atol=1e-6)
    np.testing.assert_allclose(lanes, per_body, rtol=1e-9, atol=1e-9)


def test_a_body_flies_the_same_bits_alone_or_in_any_lane():
    """Lanes never mix: body m of a batch of 19 (its block and lane set by m) flies exactly
    as it does alone in lane 0, beside the copies that fill an unused block."""
    plant = SixDofPlant(SixDofConfig(kernel="lanes"))
    batch = _flight(plant, 19, 10.0, seed=5)
    rng = np.random.default_rng(5)  # the same draws as _flight's, body by body
    poses = np.column_stack([rng.uniform(-5e3, 5e3, (19, 2)), rng.uniform(-np.pi, np.pi, 19)])
    speeds = rng.uniform(85.0, 115.0, 19)
    bias = rng.uniform(-0.08, 0.08, (1, 19))
    draws = [(rng.uniform(-1.3, 1.3, 19), rng.uniform(70.0, 130.0, 19),
              rng.uniform(-6.0, 6.0, (1, 19, 3)), rng.uniform(-1.5, 1.5, (1, 19, 3)))
             for _ in range(20)]
    for m in (0, 7, 8, 18):
        state = plant.initial_state(poses[None, m:m + 1], speed_mps=speeds[None, m:m + 1])
        for t, (n_z, speed, wind, rate) in enumerate(draws):
            alone = Disturbance(wind_mps=wind[:, m:m + 1], wind_rate_mps2=rate[:, m:m + 1],
                                overload_bias=bias[:, m:m + 1])
            state = plant.step(state, np.array([[[n_z[m], speed[m]]]]), alone, 0.5)
            assert np.array_equal(state[0, 0], batch[t, m]), (m, t)


def test_lanes_take_rk4_only():
    with pytest.raises(ValueError, match="kernel 'lanes' integrates by 'rk4' only; got "
                                         "integrator 'heun'"):
        SixDofConfig(kernel="lanes", integrator="heun")
    with pytest.raises(ValueError, match=r"kernel must be one of \('per_body', 'lanes'\)"):
        SixDofConfig(kernel="simd")


def test_a_block_with_an_angle_beyond_the_sines_reduction_is_stepped_per_body():
    """A heading of 2e5 rad (beyond ``_sincos_kernel.REDUCTION_LIMIT_RAD``) sends its block
    of 8 to the per-body kernel, whose bits it then gets; the next block stays in lanes."""
    lanes, per_body = (SixDofPlant(SixDofConfig(kernel=kernel)) for kernel in
                       ("lanes", "per_body"))
    rng = np.random.default_rng(9)
    poses = np.column_stack([rng.uniform(-5e3, 5e3, (12, 2)), rng.uniform(-3.0, 3.0, 12)])
    poses[3, 2] += 2e5
    state = lanes.initial_state(poses[None])
    command = np.stack([rng.uniform(-1.0, 1.0, 12), rng.uniform(80.0, 120.0, 12)], -1)[None]
    a, b = lanes.step(state, command), per_body.step(state, command)
    assert np.array_equal(a[0, :8], b[0, :8])
    # The next block's bits are the lanes' own, as when it flies alone (on a machine where
    # both kernels round alike they may equal the per-body kernel's too).
    assert np.array_equal(a[0, 8:], lanes.step(state[:, 8:], command[:, 8:])[0])
    np.testing.assert_allclose(a[0, 8:], b[0, 8:], rtol=1e-10, atol=1e-10)


def test_a_body_gone_non_finite_does_not_reach_the_next_block():
    """The kernel called directly (the plant would refuse such a state): body 2 of the first
    block is NaN; the second block's bodies fly exactly as they do in a batch of their own."""
    from uav_coop_env.plants._six_dof_lanes import step_bodies_lanes

    plant = SixDofPlant(SixDofConfig(kernel="lanes"))
    rng = np.random.default_rng(11)
    poses = np.column_stack([rng.uniform(-5e3, 5e3, (13, 2)), rng.uniform(-3.0, 3.0, 13)])
    state = plant.initial_state(poses[None])[0]
    state[2, SixDof.V] = np.nan
    command = np.stack([rng.uniform(-1.0, 1.0, 13), rng.uniform(80.0, 120.0, 13)], -1)
    wind, bias = np.zeros((13, 3)), np.zeros(13)
    out, alone = np.empty_like(state), np.empty_like(state[8:])
    step_bodies_lanes(state, command, wind, wind, bias, plant._params, 50, 0.01, out)
    step_bodies_lanes(state[8:], command[8:], wind[8:], wind[8:], bias[8:], plant._params, 50,
                      0.01, alone)
    assert np.isnan(out[2]).any() and np.isfinite(out[8:]).all()
    assert np.array_equal(out[8:], alone)
