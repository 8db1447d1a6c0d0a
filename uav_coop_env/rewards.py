"""Reward terms (pure functions of the step's quantities); weights in ``RewardWeights``.

Per agent and step, with w the weights:

    r = w_progress   * ds / (V0 dt)                          along-path progress, up to
                                                              the path's end
      - w_cross      * |cross-track| / 1000 m
      - w_timing     * (g(now) - g(last step)),  g = min(|ETA - team mean ETA| / 10 s, 3)
                                                              (ETA from ground speed)
      - w_smooth     * max(0, |n_cmd(k) - n_cmd(k-1)| - free)   command smoothness (Table 3)
      - w_separation * max(0, 1 - d_nearest / d_safety)       intrusion into 500 m (Table 2)
    at arrival:
      + w_bonus - w_spread * min(|t_arrival - T_team| / 5 s, 2)
                - w_heading * min(heading error / 5 deg, 2)
    at a collision: - w_collision
    at a miss: - w_miss, once: when the UAV first gets more than the capture radius past the
      end of its path without having arrived, or at truncation if that never happened

The arrival penalties saturate at twice the mission tolerances so that with the default
weights the worst arrival (30 - 10 - 10 = +10) still beats a miss (-20): uncapped, a late or
crooked arrival cost more than flying past the slot, and a learner found that out.

Why these shapes: each alternative we tried was exploited by PPO (residual mode).
- A per-step income teaches a learner that arriving ends it. With progress paid per metre
  flown (about +1 a step at any speed), it lingered and then avoided its slot.
- Per-step penalties it cannot avoid teach it to end the episode sooner. A per-step timing
  penalty on |ETA - team ETA| (ETA noise alone costs 45-90 an episode) made the whole team
  fly at 1.2 V0 and miss the final arcs, which need n > 1 at that speed.
So the progress term is small and sums to w_progress L / (V0 dt) over the path at any speed,
and the timing term is potential-based (Ng, Harada & Russell 1999): it pays for reducing the
timing gap and charges for widening it, and sums to the gap's change over the episode, so
it shapes without rewarding a short or a long episode. The arrival bonus and the terminal
penalties carry the mission.

T_team is the team's mean expected arrival (arrival times of those who arrived, ETAs of the
others). Each term is returned separately so ``infos[agent]["reward_terms"]`` shows them.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.env_config import RewardWeights

TERMS = ("progress", "cross_track", "timing", "smoothness", "separation", "arrival",
         "arrival_spread", "heading_error", "collision", "miss")


def reward_terms(w: RewardWeights, *, progress_m, nominal_step_m, cross_track_m, timing_s,
                 timing_prev_s,
                 overload_change, nearest_m, safety_m, arrived, arrival_offset_s,
                 heading_error_deg, collided, missed) -> dict[str, NDArray[np.float64]]:
    """Every term, each ``(B, N)`` (zero where it does not apply)."""
    zero = np.zeros_like(progress_m)
    return {
        "progress": w.progress * progress_m / nominal_step_m,
        "cross_track": -w.cross_track * np.abs(cross_track_m) / 1000.0,
        "timing": -w.timing * (np.minimum(np.abs(timing_s) / 10.0, 3.0)
                               - np.minimum(np.abs(timing_prev_s) / 10.0, 3.0)),
        "smoothness": -w.smoothness * np.maximum(np.abs(overload_change) - w.smoothness_free,
                                                 0.0),
        "separation": -w.separation * np.clip(1.0 - nearest_m / safety_m, 0.0, 1.0),
        "arrival": np.where(arrived, w.arrival_bonus, zero),
        "arrival_spread": np.where(
            arrived, -w.arrival_spread * np.minimum(np.abs(arrival_offset_s) / 5.0, 2.0), zero),
        "heading_error": np.where(
            arrived, -w.heading_error * np.minimum(heading_error_deg / 5.0, 2.0), zero),
        "collision": np.where(collided, -w.collision, zero),
        "miss": np.where(missed, -w.miss, zero),
    }
