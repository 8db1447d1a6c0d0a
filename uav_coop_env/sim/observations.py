"""What the core hands each agent: observations built by the compiled kernel, with the
checks that no non-finite value ever reaches a learner as if it were data.

Functions of the core's arrays (``ObservedCore``: the part of ``core.CoopCore`` they read);
the feature table is ``observation_layout.py``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from uav_coop_env.common.limits import VehicleLimits
from uav_coop_env.geometry.reference_table import Projection, ReferenceTable
from uav_coop_env.plants.base import BatchedPlant
from uav_coop_env.sim._bookkeeping_kernel import team_means
from uav_coop_env.sim._step_kernels import observations
from uav_coop_env.sim.comms import TeamComms, received_team_mean
from uav_coop_env.sim.observation_layout import ObservationLayout


class ObservedCore(Protocol):
    """What the observations read of the core (``core.CoopCore`` is one): B episodes of N
    UAVs; positions in m, velocities in m/s, times in s."""

    n: int
    batch: int
    max_cycles: int
    limits: VehicleLimits
    layout: ObservationLayout
    obs_size: int
    obs_bounds: tuple[NDArray[np.float32], NDArray[np.float32]]
    state_columns: tuple[int, int, int, int]
    """The plant state's columns of x, z, heading psi_V and airspeed V."""
    state: NDArray[np.float64]
    proj: Projection
    table: ReferenceTable
    slots: NDArray[np.float64]
    slot_unit: NDArray[np.float64]
    pos: NDArray[np.float64]
    ground_velocity: NDArray[np.float64]
    last_action: NDArray[np.float64]
    steps: NDArray[np.int64]
    active: NDArray[np.bool_]
    comms: TeamComms | None
    obs_clipped: NDArray[np.int32]
    clip_counts: NDArray[np.int64]

#: "No link mask": every teammate is seen (the kernel reads an empty mask so).
_EVERYONE = np.zeros((0, 0, 0), dtype=bool)


def team_mean(eta: NDArray[np.float64], known: NDArray[np.bool_]) -> NDArray[np.float64]:
    """``(B,)`` mean of ``eta`` ``(B, N)`` over the ``known`` agents (all of them where none
    is); ``_bookkeeping_kernel.team_means`` computes it."""
    out = np.empty(eta.shape[0])
    team_means(np.ascontiguousarray(eta, dtype=np.float64),
               np.ascontiguousarray(known, dtype=np.bool_), out)
    return out


def build_observations(core: ObservedCore, sel: slice | NDArray[np.intp], eta: NDArray[np.float64],
                       team: NDArray[np.float64]) -> NDArray[np.float32]:
    """``(rows, N, obs)`` observations of the episodes ``sel`` of ``core``.

    Finite values outside a feature's bound are clipped and counted (``core.clip_counts``,
    ``core.obs_clipped``); a non-finite one raises ``FloatingPointError`` naming the agent,
    the episode, the step and the feature.

    Args:
        core: the simulation core.
        sel: which episodes (a slice or ``(rows,)`` indices).
        eta: ``(rows, N)`` expected arrival times of those episodes, s.
        team: ``(rows,)`` their team mean arrival, s (used without comms; with them each
            agent's mean is over the messages it has, ``comms.py``).
    """
    every = isinstance(sel, slice) and sel == slice(None)
    # The whole batch is passed as it is (the kernel reads any layout): this runs every step,
    # and each copy costs a microsecond at N = 4.
    arrays: tuple[NDArray, ...] = (
        core.state, core.proj.s, core.proj.cross, core.proj.psi, core.table.lengths,
        core.slots, core.slot_unit, core.pos, core.ground_velocity, core.last_action,
        core.steps, core.active)
    if not every:
        arrays = tuple(np.ascontiguousarray(a[sel]) for a in arrays)
    state, s, cross, path_psi, lengths, slots, slot_unit, pos, vel, last_action, steps, \
        active = arrays
    rows, n = eta.shape[0], core.n
    if core.comms is None:  # every teammate as it is now
        nb_pos, nb_vel, nb_active = pos, vel, active
        link, per_agent_team = _EVERYONE, team[:, None]
    else:
        nb_pos, nb_vel, msg_eta, nb_active, msg_known, link = core.comms.received(sel)
        per_agent_team = received_team_mean(eta, msg_eta, msg_known, link)
    out = np.empty((rows, n, core.obs_size), dtype=np.float32)
    clipped = core.obs_clipped if every else np.empty((rows, n), dtype=np.int32)
    low, high = core.obs_bounds
    _, _, psi_col, v_col = core.state_columns
    bad = observations(out, low, high, core.limits.nominal_speed_mps, state, psi_col, v_col,
                       s, cross, path_psi, lengths, slots, slot_unit, pos, vel, eta,
                       per_agent_team, last_action, steps, core.max_cycles,
                       core.layout.n_neighbors, nb_pos, nb_vel, nb_active, link, clipped,
                       core.clip_counts)
    if bad >= 0:
        b, i, feature = bad // (n * core.obs_size), bad // core.obs_size % n, \
            bad % core.obs_size
        episode = int(np.arange(core.batch)[sel][b])
        name = core.layout.component_names[feature]
        raise FloatingPointError(
            f"observation of uav_{i} (episode {episode}, step {int(core.steps[episode])}): "
            f"feature {name!r} is {float(out[b, i, feature])}; the simulation "
            f"state is no longer finite (observations are never clipped from NaN/inf)")
    if not every:
        core.obs_clipped[sel] = clipped
    return out


def check_finite_state(state: NDArray[np.float64], plant: BatchedPlant,
                       steps: NDArray[np.int64]) -> None:
    """Raise ``FloatingPointError``, naming the UAV, the episode and the state variable, if
    the plant ``state`` ``(B, N, S)`` is not finite (``steps``: ``(B,)`` steps taken)."""
    bad = ~np.isfinite(state)
    if bad.any():
        b, i, k = (int(v) for v in np.argwhere(bad)[0])
        raise FloatingPointError(
            f"plant state of uav_{i} (episode {b}, step {int(steps[b])}): "
            f"{plant.state_names[k]!r} is {float(state[b, i, k])}")
