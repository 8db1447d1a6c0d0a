"""What one ``CoopCore.step`` produces (``StepResult``) and what its stages hand each other
(``StepWork``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray


class NewEpisode(NamedTuple):
    """What a new episode draws at reset."""

    scenario: Any                  #: ``scenarios.Scenario``
    plan: Any                      #: ``planning.CooperativePlan``
    pool_row: int                  #: its row in the plan pool (-1: planned for it)
    disturbance: Any               #: ``disturbances.DisturbanceModel``
    fault: Any                     #: ``faults.FaultDraw``
    events: np.random.Generator    #: the episode's generator for in-flight events


@dataclass
class StepResult:
    """What one core step produced, all ``(B, N)`` unless noted."""

    observations: NDArray[np.float32]  # (B, N, obs)
    rewards: NDArray[np.float64]
    terms: NDArray[np.float64]     # (len(TERMS), B, N) reward terms, rewards.TERMS order
    terminated: NDArray[np.bool_]  # ended this step by arrival, collision or loss
    truncated: NDArray[np.bool_]   # ended this step by the time limit
    arrived: NDArray[np.bool_]     # arrived this step
    collided: NDArray[np.bool_]    # collided this step
    lost: NDArray[np.bool_]        # lost this step (a "lost" fault, ``faults.py``)


@dataclass
class StepWork:
    """What the stages of one ``CoopCore.step`` hand each other (all ``(B, N)`` unless
    noted; filled in stage order)."""

    actions: NDArray[np.float64]          # (B, N, 2), clipped to [-1, 1]
    cmd: NDArray[np.float64]              # (B, N, 2) executed (n_z, speed) commands
    flying: NDArray[np.bool_]             # flying during this step
    lost: NDArray[np.bool_]               # lost at the start of this step (not flying)
    overload_change: NDArray[np.float64]  # |command change|, 0 where not flying
    psi0: NDArray[np.float64]             # headings before and after the step
    psi1: NDArray[np.float64]
    pos0: NDArray[np.float64]             # (B, N, 2) positions before and after the step
    pos1: NDArray[np.float64]
    t0: NDArray[np.float64]               # (B,) time at the start of the step
    # Set by the bookkeeping (``CoopCore._bookkeep``).
    arrived: NDArray[np.bool_] = field(init=False)
    collided: NDArray[np.bool_] = field(init=False)
    truncated: NDArray[np.bool_] = field(init=False)
    nearest: NDArray[np.float64] = field(init=False)  # closest teammate during the step, m
    s_prev: NDArray[np.float64] = field(init=False)   # along-track position before the step
    missed: NDArray[np.bool_] = field(init=False)
    eta: NDArray[np.float64] = field(init=False)      # expected arrival times after the step
    team: NDArray[np.float64] = field(init=False)     # (B,) their team mean
    n_left: int = field(init=False)   # UAVs that left this step by collision or truncation
