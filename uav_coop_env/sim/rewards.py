"""Reward terms (pure functions of the step's quantities); weights in ``RewardWeights``.

Per agent and step, with w the weights:

    r = w_progress   * clip(ds / |dp|, -1, 1)                 along-path progress per metre
                                                              flown, up to the path's end
      - w_cross      * |cross-track| / 1000 m
      - w_timing     * min(|ETA - team mean ETA| / 10 s, 3)       ETA from ground speed
      - w_smooth     * |n_cmd(k) - n_cmd(k-1)|                command smoothness (Table 3)
      - w_separation * max(0, 1 - d_nearest / d_safety)       intrusion into 500 m (Table 2)
    at arrival:
      + w_bonus - w_spread * min(|t_arrival - T_team| / 5 s, 2)
                - w_heading * min(heading error / 5 deg, 2)
    at a collision: - w_collision
    at a miss: - w_miss, once: when the UAV first gets more than the capture radius past the
      end of its path without having arrived, or at truncation if that never happened

The arrival penalties saturate at twice the mission tolerances so that with the default
weights the worst arrival (10 - 10 - 10 = -10) still beats a miss (-20): uncapped, a late or
crooked arrival cost more than flying past the slot, and a learner found that out.

Why these shapes: the alternatives we tried were exploited by PPO (residual mode).
- Progress paid per step of progress (ds / (V0 dt)) front-loads a fixed total: a discounted
  learner flew the whole team at 1.2 V0 (no timing penalty when all hurry) and missed the
  final arcs, which need n > 1 at that speed. Per metre flown it pays the same rate at any
  speed, so there is no reason to hurry.
- But a step of flight then earns about +1, and lingering before the slot earns too. With
  the default bonus (10, below w_progress / (1 - gamma) = 100 at gamma = 0.99) long PPO runs
  drift toward avoiding the slot after several million steps; larger bonuses (30, 150) and
  potential-based alternatives learned slower or not at all here. ``uav-coop train`` ships
  the best held-out checkpoint for that reason.

T_team is the team's mean expected arrival (arrival times of those who arrived, ETAs of the
others). Each term is returned separately so the infos show them (``reward_<term>``).

The environments compute the terms inside the step's compiled bookkeeping
(``_bookkeeping_kernel.reward_terms``); ``reward_terms`` here is the same formula in numpy,
the reference the tests hold the kernel to.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.sim.config import RewardWeights

TERMS = ("progress", "cross_track", "timing", "smoothness", "separation", "arrival",
         "arrival_spread", "heading_error", "collision", "miss")


def reward_terms(w: RewardWeights, *, progress_m, flown_m, cross_track_m, timing_s,
                 overload_change, nearest_m, safety_m, arrived, arrival_offset_s,
                 heading_error_deg, collided, missed) -> dict[str, NDArray[np.float64]]:
    """Every term, each ``(B, N)`` (zero where it does not apply)."""
    zero = np.zeros_like(progress_m)
    return {
        "progress": w.progress * (progress_m / np.maximum(flown_m, 1e-6)).clip(-1.0, 1.0),
        "cross_track": -w.cross_track * np.abs(cross_track_m) / 1000.0,
        "timing": -w.timing * np.minimum(np.abs(timing_s) / 10.0, 3.0),
        "smoothness": -w.smoothness * np.abs(overload_change),
        "separation": -w.separation * (1.0 - nearest_m / safety_m).clip(0.0, 1.0),
        "arrival": np.where(arrived, w.arrival_bonus, zero),
        "arrival_spread": np.where(
            arrived, -w.arrival_spread * np.minimum(np.abs(arrival_offset_s) / 5.0, 2.0), zero),
        "heading_error": np.where(
            arrived, -w.heading_error * np.minimum(heading_error_deg / 5.0, 2.0), zero),
        "collision": np.where(collided, -w.collision, zero),
        "miss": np.where(missed, -w.miss, zero),
    }
