"""The one list of policies the harness knows by name, and how to build one."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from baselines.guidance import DubinsPolicy, GuidancePolicy
from baselines.swarm_policies import DubinsCPSOPolicy, PSOPolicy

#: Scripted policy name -> constructor. Learned ones are named "ppo", "sac" (the shipped
#: models in training/models/) or "ppo:PATH" / "sac:PATH" (``baselines.learned``).
POLICIES: dict[str, Callable[[], Any]] = {"dubins": DubinsPolicy, "guidance": GuidancePolicy,
                                          "pso": PSOPolicy, "dubins-cpso": DubinsCPSOPolicy}


def make_policy(name: str, load: bool = True) -> Any:
    """The policy called ``name`` (scripted or learned); ``load=False`` only checks it."""
    if name in POLICIES:
        return POLICIES[name]() if load else None
    if name.partition(":")[0] in ("ppo", "sac"):
        from baselines.learned import LearnedPolicy, resolve_model

        return LearnedPolicy(name) if load else resolve_model(name)
    raise ValueError(f"unknown policy {name!r}; available: {sorted(POLICIES)} and "
                     f"ppo, sac, ppo:PATH, sac:PATH (learned)")
