"""Draw why Dubins-CPSO misses 1.5 deg on random trial 37 (6-DOF): the final arc asks for
more than n_max. Run: python docs/make_cpso_failure.py (writes docs/cpso_trial37.png)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.evaluate import run_episode
from uav_coop_env.metrics import terminal_heading_errors_deg
from uav_coop_env.plotting import pyplot, save_figure


def main(trial: int = 37) -> None:
    row, env = run_episode("dubins-cpso", "random", "six_dof", trial)
    traj, plan = env.unwrapped.trajectory, env.unwrapped.plan
    err = terminal_heading_errors_deg(traj)
    i = int(np.nanargmax(err))
    end = int(np.argmax(~traj.active[:, i])) if (~traj.active[:, i]).any() else len(traj.active)
    start = max(end - 80, 0)  # the last 40 s
    path = plan.uavs[i].path
    s = np.linspace(max(path.length - 5000.0, 0.0), path.length, 300)
    x, z, _, kappa = path.sample(s)
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    ax.plot(x / 1e3, z / 1e3, "k--", lw=1, label="reference (last 5 km)")
    track = traj.positions_m[start:end + 1, i]
    ax.plot(track[:, 0] / 1e3, track[:, 1] / 1e3, "C0", lw=1.5, label="flown (last 40 s)")
    ax.plot(*traj.slots[i, :2] / 1e3, "r*", ms=12, label="slot")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("z (km)")
    ax.legend(fontsize=8)
    ax.set_title(f"trial {trial}, UAV {i + 1}: heading error {err[i]:.2f} deg at arrival")
    t = traj.time_s[start:end]
    bx.step(t, traj.commands[start:end, i, 0], where="post", label="commanded n")
    v = traj.speeds_mps[start:end, i]
    need = v * v * np.abs(kappa.max()) / 9.80665  # n a 1 km arc needs at the flown speed
    bx.plot(t, need, "C3--", label="n the final arc needs (V² κ / g)")
    bx.axhline(1.0, color="k", lw=0.8, ls=":", label="n_max")
    bx.set_xlabel("time (s)")
    bx.set_ylabel("overload")
    bx.legend(fontsize=8)
    bx.set_title("the last 40 s: the command sits at n_max on the final arc")
    save_figure(fig, Path(__file__).with_name(f"cpso_trial{trial}.png"))
    print(row)


if __name__ == "__main__":
    main()
