"""Per-agent observations: a fixed-size float32 vector with a named layout and finite bounds.

Every feature is scaled to order one and clipped to its declared bounds, so observations are
always inside ``observation_space`` whatever happens (a UAV 50 km off its path included).
Read features by name through ``ObservationLayout`` rather than by raw index.

Features (frames: "own" means rotated into the agent's heading, x forward, y to the left):

| name | size | value | bounds |
|---|---|---|---|
| speed | 1 | V / V0 - 1 | [-0.5, 0.5] |
| heading_to_path | 2 | sin, cos of (psi - path tangent) | [-1, 1] |
| cross_track | 1 | signed cross-track error / 1 km (+ left of path) | [-10, 10] |
| progress | 1 | along-track position / path length | [0, 2] |
| distance_to_go | 1 | (path length - along-track) / 10 km | [-1, 5] |
| timing | 1 | (own ETA - team mean ETA) / 10 s | [-10, 10] |
| slot_bearing | 2 | sin, cos of (bearing to slot - psi) | [-1, 1] |
| slot_range | 1 | distance to slot / 10 km | [0, 10] |
| slot_heading_error | 2 | sin, cos of (slot heading - psi) | [-1, 1] |
| last_action | 2 | previous action | [-1, 1] |
| time | 1 | elapsed / episode time limit | [0, 1] |
| neighbour_k_pos (k < K) | 2 | own-frame relative position / 5 km | [-10, 10] |
| neighbour_k_vel | 2 | own-frame relative ground velocity / 100 m/s | [-5, 5] |
| neighbour_k_present | 1 | 1 if that teammate exists and flies | [0, 1] |

ETA = now + distance to go / ground speed (so a head- or tailwind shows); the timing scale
resolves the mission's 5 s tolerance (0.5) and saturates at 100 s. The team mean covers
flying agents' ETAs and the arrival times of those already arrived. The values are computed by
``_env_kernels.observations``.

Communication: with ``comms_delay_steps`` k > 0 or ``comms_drop_prob`` p > 0, what an agent
sees of its teammates (the neighbour blocks, and their ETAs in its team mean) comes from
their messages, k steps old and each lost with probability p (``comms.py``); a teammate whose
message was lost is not present (block zero), and its ETA is left out of the mean.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

_BASE = (
    ("speed", 1, -0.5, 0.5), ("heading_to_path", 2, -1.0, 1.0), ("cross_track", 1, -10.0, 10.0),
    ("progress", 1, 0.0, 2.0), ("distance_to_go", 1, -1.0, 5.0), ("timing", 1, -10.0, 10.0),
    ("slot_bearing", 2, -1.0, 1.0), ("slot_range", 1, 0.0, 10.0),
    ("slot_heading_error", 2, -1.0, 1.0), ("last_action", 2, -1.0, 1.0), ("time", 1, 0.0, 1.0),
)
_NEIGHBOUR = ((2, -10.0, 10.0), (2, -5.0, 5.0), (1, 0.0, 1.0))
#: Sizes of the fixed part and of each neighbour block (the compiled builder in
#: ``_env_kernels.observations`` writes the features in exactly this order).
BASE_SIZE = sum(f[1] for f in _BASE)
NEIGHBOUR_SIZE = sum(f[0] for f in _NEIGHBOUR)
#: Where each fixed feature starts in the vector (the builder binds them by these names).
BASE_INDEX = {name: sum(f[1] for f in _BASE[:k]) for k, (name, _, _, _) in enumerate(_BASE)}
#: The scales of the table above, named once (the builder divides by them).
CROSS_TRACK_SCALE_M = 1000.0
DISTANCE_SCALE_M = 10000.0
TIMING_SCALE_S = 10.0
NEIGHBOUR_POSITION_SCALE_M = 5000.0
NEIGHBOUR_VELOCITY_SCALE_MPS = 100.0


@dataclass(frozen=True)
class ObservationLayout:
    """Names, slices and bounds of the observation vector for K neighbours."""

    n_neighbors: int

    @property
    def fields(self) -> tuple[tuple[str, int, float, float], ...]:
        """(name, size, low, high) in order; neighbour k contributes ``neighbour_k_pos``,
        ``neighbour_k_vel`` and ``neighbour_k_present``."""
        out = list(_BASE)
        for k in range(self.n_neighbors):
            for suffix, (size, low, high) in zip(("pos", "vel", "present"), _NEIGHBOUR,
                                                 strict=True):
                out.append((f"neighbour_{k}_{suffix}", size, low, high))
        return tuple(out)

    @property
    def size(self) -> int:
        return sum(f[1] for f in self.fields)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f[0] for f in self.fields)

    @property
    def component_names(self) -> tuple[str, ...]:
        """One name per vector component: the feature name, with ``[k]`` for features of
        more than one component (``heading_to_path[0]`` is its sine)."""
        return tuple(name if size == 1 else f"{name}[{k}]"
                     for name, size, _, _ in self.fields for k in range(size))

    def slice(self, name: str) -> slice:
        """Where feature ``name`` sits in the vector."""
        start = 0
        for field_name, size, _, _ in self.fields:
            if field_name == name:
                return slice(start, start + size)
            start += size
        raise KeyError(f"no observation feature {name!r}; features: {self.names}")

    def bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """(low, high) float32 arrays of length ``size``."""
        low = np.concatenate([np.full(size, lo) for _, size, lo, _ in self.fields])
        high = np.concatenate([np.full(size, hi) for _, size, _, hi in self.fields])
        return low.astype(np.float32), high.astype(np.float32)
