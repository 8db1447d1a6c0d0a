"""A plain numpy oracle of the swarm planners' team cost, for the compiled kernels' tests."""

from __future__ import annotations

import numpy as np


def numpy_team_cost(x, mode, pose, speed, wind, dt, h, v_min, v_max, n_max, target, tangent,
                    hw, flying, ff, safety, collision, sep_w, spread_w, crash, t_end, slots,
                    centre, terminal):
    """Plain numpy oracle of ``_team_kernel.team_cost`` and ``_fast_team_kernel.fast_team_cost``
    (the same model, written independently): ``(P,)`` costs of the ``(P, 2N)`` particles
    ``x``; the other arguments are ``TeamProblem``'s fields in order."""
    n = pose.shape[0]
    turn_cmd, rate = x[:, :n], x[:, n:]
    psi = np.broadcast_to(pose[:, 2], turn_cmd.shape).copy()
    v = np.broadcast_to(speed, turn_cmd.shape).copy()
    px = np.broadcast_to(pose[:, 0], turn_cmd.shape).copy()
    pz = np.broadcast_to(pose[:, 1], turn_cmd.shape).copy()
    path, headings = [], []
    for k in range(h):
        psi = psi + dt * 9.80665 * np.clip(turn_cmd + ff[k], -n_max, n_max) / v
        px = px + dt * (v * np.cos(psi) + wind[0])
        pz = pz + dt * (v * np.sin(psi) + wind[1])
        v = np.clip(v + dt * rate, v_min, v_max)
        path.append(np.stack([px, pz], -1))
        headings.append(psi)
    path, headings = np.array(path), np.array(headings)  # (H, P, N, 2), (H, P, N)
    end = path[-1]
    f = flying
    if mode == 0:
        miss = np.linalg.norm(end - target, axis=-1)
        err = np.mod(psi - tangent + np.pi, 2 * np.pi) - np.pi  # hw: (N,) weights
        to_slot = np.linalg.norm(path - slots[:, :2], axis=-1)  # (H, P, N)
        k = np.argmin(to_slot, axis=0)
        at = np.take_along_axis(headings, k[None], 0)[0]
        where = np.take_along_axis(path, k[None, ..., None], 0)[0]  # (P, N, 2)
        bearing = np.arctan2(centre[1] - where[..., 1], centre[0] - where[..., 0])
        slot_err = np.mod(at - bearing + np.pi, 2 * np.pi) - np.pi
        miss = np.where(terminal, to_slot.min(axis=0), miss)
        err = np.where(terminal, slot_err, err)
        mean_v = v[:, f].mean(axis=1, keepdims=True)
        cost = (miss + hw * np.abs(err) + np.abs(v - mean_v))[:, f].mean(axis=1)
    else:
        dist = np.linalg.norm(end - target, axis=-1)
        eta = t_end + dist / v
        cost = dist[:, f].mean(axis=1) + spread_w * np.ptp(eta[:, f], axis=1)
    d = np.linalg.norm(path[:, :, :, None] - path[:, :, None, :], axis=-1).min(axis=0)
    pair = f[:, None] & f[None, :] & ~np.eye(n, dtype=bool)
    cost = cost + sep_w * (np.clip(1 - d / safety, 0, None) ** 2 * pair).sum(axis=(1, 2))
    return cost + crash * ((d < collision) & pair).any(axis=(1, 2))


def random_team_problem(rng: np.random.Generator, n_max: float, particles: int = 64):
    """``(x (P, 2N), TeamProblem's fields)`` of a random 4-UAV problem (horizon 10, one UAV
    not flying, two terminal, a feed-forward): overloads drawn beyond ``n_max`` so that the
    limit applies."""
    n, p, h = 4, particles, 10
    pose = np.column_stack([rng.uniform(-800, 800, (n, 2)), rng.uniform(-3, 3, n)])
    speed = rng.uniform(85, 115, n)
    x = np.column_stack([rng.uniform(-1.2 * n_max, 1.2 * n_max, (p, n)),
                         rng.uniform(-1.5, 1.5, (p, n))])
    args = (pose, speed, np.array([3.0, -2.0]), 0.5, h, 80.0, 120.0, n_max,
            rng.uniform(-1000, 1000, (n, 2)), rng.uniform(-3, 3, n), rng.uniform(0, 300, n),
            np.array([True, True, False, True]), rng.uniform(-0.3, 0.3, (h, n)), 500.0, 50.0,
            200.0, 100.0, 1e6, 12.0,
            np.column_stack([rng.uniform(-600, 600, (n, 2)), rng.uniform(-3, 3, n)]),
            np.array([150.0, -90.0]), np.array([True, False, True, False]))
    return x, args
