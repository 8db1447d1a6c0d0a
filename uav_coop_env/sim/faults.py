"""Mid-flight faults (``EnvConfig.fault``; the ``faults`` tasks).

At most one UAV per episode is struck, at a time drawn uniformly in
``fault_time_range_s``, and stays so to the end of the episode:

- ``"degraded"``: with equal odds, its overload authority drops to ``fault_authority`` x
  n_max (commands beyond it are limited before the plant, as a jammed or damaged surface
  would), or its actuator bias jumps to ``fault_bias`` (the executed overload becomes
  (1 + fault_bias) x the command, against 0-5 % before).
- ``"lost"``: it leaves the episode (terminated, reward 0 from then on). The metrics are
  then defined over the UAVs not lost: the arrival spread and heading error over those,
  "all arrived" meaning all of those arrived (``metrics.py``).

Policies are not told: a degraded UAV shows its fault only in how it flies, and a lost one
by leaving ``env.agents``. The draws come from the episode's own generator, so a seed
replays its fault.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

#: ``EnvConfig.fault`` values.
FAULTS = ("none", "degraded", "lost")
#: What struck a UAV (the per-episode fault code).
NO_FAULT, AUTHORITY_LOSS, BIAS_JUMP, LOST = 0, 1, 2, 3


class FaultDraw(NamedTuple):
    """The fault of one episode."""

    uav: int        #: index of the UAV struck (-1: none)
    time_s: float   #: when (inf: never)
    kind: int       #: ``NO_FAULT``, ``AUTHORITY_LOSS``, ``BIAS_JUMP`` or ``LOST``


def draw_fault(fault: str, time_range_s: tuple[float, float], n_uavs: int,
               rng: np.random.Generator) -> FaultDraw:
    """The fault of a new episode under ``EnvConfig.fault`` = ``fault``.

    Args:
        fault: one of ``FAULTS``.
        time_range_s: (earliest, latest) fault time, s.
        n_uavs: team size (the UAV struck is uniform among them).
        rng: the episode's generator for events.
    """
    if fault == "none":
        return FaultDraw(-1, math.inf, NO_FAULT)
    uav = int(rng.integers(n_uavs))
    time_s = float(rng.uniform(*time_range_s))
    if fault == "lost":
        return FaultDraw(uav, time_s, LOST)
    return FaultDraw(uav, time_s, AUTHORITY_LOSS if rng.random() < 0.5 else BIAS_JUMP)


def struck(uav: NDArray[np.intp], time_s: NDArray[np.float64], now_s: NDArray[np.float64],
           n_uavs: int) -> NDArray[np.bool_]:
    """``(B, N)``: the UAVs under their episode's fault at time ``now_s`` ``(B,)``.

    Args:
        uav: ``(B,)`` UAV struck per episode (-1: none).
        time_s: ``(B,)`` fault times, s.
        now_s: ``(B,)`` the time now, s.
        n_uavs: N.
    """
    on = now_s >= time_s
    return on[:, None] & (np.arange(n_uavs)[None, :] == uav[:, None])


class EpisodeFaults:
    """The faults of B episodes of N UAVs, and what they do to a step.

    Args:
        batch: B.
        n_uavs: N.
        authority: ``fault_authority``, fraction of n_max left after an authority loss.
        bias: ``fault_bias``, the actuator bias after a bias jump.
    """

    def __init__(self, batch: int, n_uavs: int, authority: float, bias: float) -> None:
        self.n, self.authority, self.bias = n_uavs, authority, bias
        self.uav = np.full(batch, -1, dtype=np.intp)
        self.time_s = np.full(batch, math.inf)
        self.kind = np.full(batch, NO_FAULT, dtype=np.intp)
        #: ``(B, N)`` UAVs lost so far.
        self.lost = np.zeros((batch, n_uavs), dtype=bool)

    def install(self, episode: int, draw: FaultDraw) -> None:
        """Set the fault of a new episode."""
        self.uav[episode], self.time_s[episode], self.kind[episode] = draw
        self.lost[episode] = False

    def apply(self, now_s: NDArray[np.float64], flying: NDArray[np.bool_],
              command: NDArray[np.float64], overload_bias: NDArray[np.float64],
              max_overload: float) -> tuple[NDArray[np.bool_], NDArray[np.float64],
                                            NDArray[np.float64], NDArray[np.bool_]]:
        """The faults in effect during the step that starts at ``now_s`` ``(B,)``.

        Args:
            now_s: ``(B,)`` the step's start time, s.
            flying: ``(B, N)`` UAVs flying into the step.
            command: ``(B, N, 2)`` (n_z, V) commands.
            overload_bias: ``(B, N)`` actuator biases of the step.
            max_overload: n_max.

        Returns:
            ``(flying, command, overload_bias, lost_now)``: the UAVs that fly the step (a UAV
            lost now does not), the commands with degraded authority applied, the biases with
            jumps applied (new arrays where changed), and ``(B, N)`` the UAVs lost now.
        """
        hit = struck(self.uav, self.time_s, now_s, self.n)
        if not hit.any():
            return flying, command, overload_bias, np.zeros_like(flying)
        lost_now = flying & hit & (self.kind == LOST)[:, None]
        self.lost |= lost_now
        weak = hit & (self.kind == AUTHORITY_LOSS)[:, None]
        if weak.any():
            limit = self.authority * max_overload
            command = command.copy()
            command[..., 0] = np.where(weak, command[..., 0].clip(-limit, limit),
                                       command[..., 0])
        jumped = hit & (self.kind == BIAS_JUMP)[:, None]
        if jumped.any():
            overload_bias = np.where(jumped, self.bias, overload_bias)
        return flying & ~lost_now, command, overload_bias, lost_now
