"""Every fault and disturbance option at its extremes keeps both plants finite and inside the
vehicle's envelope (``studies.flight_checks``; the full sweep is ``python -m studies.extremes``),
and options beyond their ends are refused when the environment is built, naming the field."""

from __future__ import annotations

import numpy as np
import pytest

from studies.extremes import draw_options, run_episode
from studies.flight_checks import Envelope, FlightStats
from uav_coop_env import uav_coop_v0
from uav_coop_env.sim.config import EnvConfig


def test_the_envelope_is_the_airframes():
    """The stall speed is the aero model's 1 g stall (about 47 m/s), below the commanded
    range, so the check cannot be the controller's own limit."""
    env = Envelope.of(EnvConfig())
    assert 40 < env.min_airspeed_mps < 0.8 * 100.0 and env.max_airspeed_mps == 150.0


def test_a_reduced_extremes_sweep_stays_finite_and_inside_the_envelope():
    rng = np.random.default_rng(5)
    stats = FlightStats()
    drawn = []
    for k in range(16):
        kw = draw_options(rng, max_cycles=80)
        drawn.append(kw)
        run_episode(kw, 7_000 + k, "bang-bang" if k % 2 else "random", stats)
    assert stats.episodes == 16 and stats.steps > 300
    assert stats.non_finite == 0, stats.problems
    assert stats.outside_envelope == 0, stats.problems
    # The sweep reached the extremes it claims: severe turbulence, 30 m/s, +-50 % bias.
    assert {kw["turbulence"] for kw in drawn} == {"none", "severe"}
    assert {kw["wind_max_mps"] for kw in drawn} == {0.0, 30.0}
    assert {kw["plant"] for kw in drawn} == {"point_mass", "six_dof"}


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"wind_max_mps": 30.5}, "wind_max_mps"),
    ({"bias_range": (0.0, 0.51)}, "bias_range"),
    ({"bias_range": (-0.6, 0.0)}, "bias_range"),
    ({"gust_rate_per_min": 61.0}, "gust_rate_per_min"),
    ({"turbulence": "extreme"}, "turbulence"),
    ({"fault": "fire"}, "fault"),
    ({"fault_authority": 0.04}, "fault_authority"),
    ({"fault_bias": 0.51}, "fault_bias"),
    ({"fault_time_range_s": (10.0, 5.0)}, "fault_time_range_s"),
    ({"comms_delay_steps": 101}, "comms_delay_steps"),
    ({"comms_drop_prob": 1.0}, "comms_drop_prob"),
    ({"dt": 5.5}, "dt"),
    ({"wind_max_mps": float("nan")}, "wind_max_mps"),
    # 30 m/s is allowed, but only with arcs flyable in it: refused here, not at every reset.
    ({"wind_max_mps": 30.0}, "min_turn_radius_m"),
])
def test_options_beyond_their_ends_are_refused_when_built(kwargs, field):
    with pytest.raises(ValueError, match=field):
        uav_coop_v0.parallel_env(scenario="random", **kwargs)


def test_the_strongest_wind_with_the_arcs_it_needs_is_accepted():
    env = uav_coop_v0.parallel_env(scenario="random", wind_max_mps=30.0,
                                   planner={"min_turn_radius_m": 1800.0})
    env.reset(seed=0)  # the plan is flyable: no refusal at reset
