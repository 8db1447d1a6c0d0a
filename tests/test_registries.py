"""One list per kind: a plant, a scenario and a policy registered with one line each reach
every place that chooses them by name (env config, plan pool, harness, CLI)."""

from __future__ import annotations

import numpy as np
import pytest

from baselines.guidance import DubinsPolicy
from baselines.harness.episode import run_episode
from baselines.harness.monte_carlo import EvalConfig
from baselines.registry import POLICIES, register_policy
from uav_coop_cli.main import _build_parser
from uav_coop_env import uav_coop_v0
from uav_coop_env.plants import PLANTS, PointMassConfig, PointMassPlant, register_plant
from uav_coop_env.sim.scenarios import SCENARIOS, Scenario, ScenarioSpec, register_scenario


class LaggyPointMass(PointMassPlant):
    """A dummy plant: the point mass under another name."""

    name = "laggy_point_mass"


class SlowFollower(DubinsPolicy):
    """A dummy policy: the Dubins follower at 0.9 V0."""

    name = "slow-follower"

    def act(self, observations, env):
        n = self.follower.overload(env)
        return {a: env.action_for_command(n, np.full(n.shape, 90.0))[env.agent_index(a)]
                for a in env.agents}


def _two_uavs(config, rng):
    del config, rng
    return Scenario(starts=np.array([[14000.0, 500.0, np.pi], [-14000.0, -500.0, 0.0]]),
                    name="two_uavs")


@pytest.fixture
def registered():
    register_plant("laggy_point_mass", LaggyPointMass, PointMassConfig)
    register_scenario("two_uavs", ScenarioSpec(draw=_two_uavs, fixed=True, n_uavs=2,
                                               description="two UAVs 14 km out, facing in"))
    register_policy("slow-follower", SlowFollower)
    yield
    del PLANTS["laggy_point_mass"], SCENARIOS["two_uavs"], POLICIES["slow-follower"]


def test_a_registered_plant_scenario_and_policy_are_usable_everywhere(registered):
    env = uav_coop_v0.parallel_env(scenario="two_uavs", plant="laggy_point_mass")
    env.reset(seed=0)
    assert env.possible_agents == ["uav_0", "uav_1"]
    assert isinstance(env.unwrapped.core.plant, LaggyPointMass)
    row, env = run_episode("slow-follower", "two_uavs", "laggy_point_mass", 0)
    assert row["all_arrived"] and row["arrival_time_spread_s"] < 1.0
    assert np.all(env.unwrapped.trajectory.commands[..., 1] == 90.0)
    EvalConfig(policies=("slow-follower", "dubins"), scenario="two_uavs", plant="laggy_point_mass")
    parsed = _build_parser().parse_args(["evaluate", "--scenario", "two_uavs",
                                         "--plant", "laggy_point_mass"])
    assert (parsed.scenario, parsed.plant) == ("two_uavs", "laggy_point_mass")
    assert "slow-follower" in _build_parser()._subparsers._group_actions[0].choices[
        "evaluate"].format_help()
    with pytest.raises(ValueError, match="n_uavs must be 2"):
        uav_coop_v0.parallel_env(scenario="two_uavs", n_uavs=4)


def test_registering_twice_or_an_unknown_name_is_refused(registered):
    with pytest.raises(ValueError, match="already registered"):
        register_plant("six_dof", LaggyPointMass, PointMassConfig)
    with pytest.raises(ValueError, match="already registered"):
        register_scenario("paper", SCENARIOS["paper"])
    with pytest.raises(ValueError, match="already registered"):
        register_policy("dubins", SlowFollower)
    with pytest.raises(ValueError, match="plant must be one of .*laggy_point_mass"):
        uav_coop_v0.parallel_env(plant="jet")
    with pytest.raises(ValueError, match="scenario must be one of .*two_uavs"):
        uav_coop_v0.parallel_env(scenario="moon")


def test_one_vehicle_reaches_plant_planner_actions_and_followers():
    """The vehicle limits are defined once (EnvConfig.vehicle) and every part reads them."""
    from uav_coop_env.common.limits import VehicleLimits
    from uav_coop_env.planning import PlannerConfig

    vehicle = VehicleLimits(nominal_speed_mps=80.0, max_overload=0.8, altitude_m=2000.0)
    env = uav_coop_v0.parallel_env(scenario="paper", plant="point_mass", vehicle=vehicle,
                                   max_cycles=4)
    env.reset(seed=0)
    core = env.unwrapped.core
    assert core.plant.limits == vehicle and env.unwrapped.team.limits == vehicle
    assert env.unwrapped.plan.nominal_speed_mps == 80.0
    assert env.unwrapped.config.planner.max_overload == 0.8
    assert np.all(core.state[..., core.plant.layout.ALT] == 2000.0)
    np.testing.assert_allclose(env.unwrapped.team.airspeeds_mps, 80.0)
    policy = DubinsPolicy()
    policy.reset(env, 0)
    obs = None
    while env.agents:
        obs, *_ = env.step(policy.act(obs, env))
    traj = env.unwrapped.trajectory
    assert np.all(traj.commands[..., 1] == 80.0)  # the follower flies the vehicle's V0
    assert np.abs(traj.commands[..., 0]).max() <= 0.8 + 1e-9
    # A planner built for another vehicle is refused, not silently re-targeted.
    with pytest.raises(ValueError, match="planner.vehicle"):
        uav_coop_v0.parallel_env(vehicle=vehicle, planner=PlannerConfig(
            vehicle=VehicleLimits(nominal_speed_mps=90.0)))
    with pytest.raises(ValueError, match="unknown vehicle field"):
        uav_coop_v0.parallel_env(vehicle={"v0": 90.0})
