"""The one list of policies the harness knows by name, and how to build one."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from baselines.guidance import DubinsPolicy, GuidancePolicy
from baselines.learned import SHIPPED_MODELS, LearnedPolicy, is_learned, resolve_model
from baselines.swarm.policies import PURE_PSO, DubinsCPSOPolicy, PSOPolicy, SwarmPlannerConfig

#: The one list of scripted policies: name -> constructor (no arguments). The harness, the
#: CLI help and the docs read it. Learned ones are named by ``learned.SHIPPED_MODELS`` (the
#: models in baselines/models/), "ppo:PATH" / "sac:PATH" (safe files) or "ppo-zip:PATH" /
#: "sac-zip:PATH" (trusted SB3 zips), all resolved by ``baselines.learned``. A new scripted
#: policy is its own module plus one ``register_policy`` line (``CONTRIBUTING.md``).
POLICIES: dict[str, Callable[[], Any]] = {}
#: How learned policies are named (resolved by ``baselines.learned``).
LEARNED_NAMES = (*SHIPPED_MODELS, "ppo:PATH", "sac:PATH", "ppo-zip:PATH", "sac-zip:PATH")


def register_policy(name: str, factory: Callable[[], Any]) -> None:
    """Add a scripted policy: ``factory()`` returns an object with ``name``, ``reset(env,
    seed)`` and ``act(observations, env)`` (``baselines.policy.Policy``)."""
    if not isinstance(name, str) or not name or ":" in name:
        raise ValueError(f"policy name must be a non-empty string without ':'; got {name!r}")
    if name in POLICIES or name in LEARNED_NAMES:
        raise ValueError(f"policy {name!r} is already registered")
    POLICIES[name] = factory


register_policy("dubins", DubinsPolicy)
register_policy("guidance", GuidancePolicy)
register_policy("pso", PSOPolicy)
register_policy("dubins-cpso", DubinsCPSOPolicy)
# The same planners decided by the fast kernel (``SwarmPlannerConfig.kernel``): other draws
# and last bits, so other decisions, and names of their own.
register_policy("pso-fast", lambda: PSOPolicy(SwarmPlannerConfig(swarm=PURE_PSO, kernel="fast")))
register_policy("dubins-cpso-fast", lambda: DubinsCPSOPolicy(SwarmPlannerConfig(kernel="fast")))


def make_policy(name: str, load: bool = True) -> Any:
    """The policy called ``name`` (scripted or learned); ``load=False`` only checks it."""
    if name in POLICIES:
        return POLICIES[name]() if load else None
    if is_learned(name):
        return LearnedPolicy(name) if load else resolve_model(name)
    raise ValueError(f"unknown policy {name!r}; available: {sorted(POLICIES)} and "
                     f"{', '.join(LEARNED_NAMES)} (learned)")
