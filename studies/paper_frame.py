"""Regenerate docs/paper_frame.png: the paper scenario (Table 2) flown by the residual-mode
follower (zero action) on the 6-DOF plant, rendered 150 s in.

Run: python studies/paper_frame.py
"""

from pathlib import Path

import numpy as np

from baselines.results_io import atomic_write
from uav_coop_env import uav_coop_v0


def main() -> None:
    env = uav_coop_v0.parallel_env(action_mode="residual", render_mode="rgb_array")
    env.reset(seed=0)
    for _ in range(300):
        env.step({a: np.zeros(2, np.float32) for a in env.agents})
    frame = env.render()
    import matplotlib.pyplot as plt

    out = Path(__file__).with_name("paper_frame.png")
    atomic_write(out, lambda f: plt.imsave(f, frame, format="png"))
    env.close()
    print(f"wrote {out} ({frame.shape[1]}x{frame.shape[0]})")


if __name__ == "__main__":
    main()
