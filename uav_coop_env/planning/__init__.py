"""Static cooperative planning (paper Sec. 3.1.2): terminal slots, Eq. (3) radii, Eq. (4)
intermediate points. ``plan_cooperative`` is the entry point."""

from uav_coop_env.planning.config import PlannerConfig
from uav_coop_env.planning.plan import plan_cooperative, plan_to_assigned_slots
from uav_coop_env.planning.plan_types import CooperativePlan, UAVPlan

__all__ = ["CooperativePlan", "PlannerConfig", "UAVPlan", "plan_cooperative",
           "plan_to_assigned_slots"]
