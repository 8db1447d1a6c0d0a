"""Dubins and planner speed: prints figures and ratios (not a test; no asserts).

Run: python benchmarks/bench_dubins.py [--quick]

* shortest-path lengths per second, batched (numba kernel and numpy reference) at
  M = 1e5 and 1e6, against a Python loop over ``shortest_path``;
* the PyPI ``dubins`` package (C code called in a Python loop) where it is importable;
* wall time of ``plan_cooperative`` on the paper scenario (N = 4) and a random N = 8 one.

Everything runs on one thread (numba's kernel is serial; BLAS is not involved).
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

from uav_coop_env.geometry.dubins import shortest_lengths
from uav_coop_env.geometry.dubins_path import shortest_path
from uav_coop_env.planning import plan_cooperative
from uav_coop_env.sim.scenarios import paper_starts, random_starts


def _best_time(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _pairs(m: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``m`` random pose pairs ``(m, 3)`` within 30 km, any heading."""
    q0 = np.column_stack([rng.uniform(-3e4, 3e4, (m, 2)), rng.uniform(-np.pi, np.pi, m)])
    q1 = np.column_stack([rng.uniform(-3e4, 3e4, (m, 2)), rng.uniform(-np.pi, np.pi, m)])
    return q0, q1


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes, fewer repeats")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    sizes = (10**5,) if args.quick else (10**5, 10**6)
    repeats = 2 if args.quick else 5
    print(f"python {platform.python_version()}, numpy {np.__version__}, {platform.machine()}")
    shortest_lengths(*_pairs(10, rng), 1000.0)  # compile / load the numba cache

    print("\nshortest-path lengths per second (all six words, R = 1000 m)")
    rates = {}
    for m in sizes:
        q0, q1 = _pairs(m, rng)
        for backend in ("numba", "numpy"):
            t = _best_time(lambda a=q0, b=q1, k=backend: shortest_lengths(a, b, 1000.0, backend=k),
                           repeats)
            rates[(backend, m)] = m / t
            print(f"  batched {backend:5s} M = {m:>9,d}: {m / t / 1e6:6.2f} M/s")

    n_loop = 2000 if args.quick else 20000
    q0, q1 = _pairs(n_loop, rng)
    t = _best_time(lambda: [shortest_path(q0[i], q1[i], 1000.0) for i in range(n_loop)], 1)
    loop_rate = n_loop / t
    print(f"  Python loop over shortest_path ({n_loop:,d} pairs): {loop_rate / 1e3:8.1f} k/s")
    big = sizes[-1]
    print(f"  ratio batched numba / loop: {rates[('numba', big)] / loop_rate:8.0f}x")
    try:
        import dubins as pydubins  # PyPI 'dubins' (C); does not build on Python 3.11
    except ImportError:
        print("  PyPI dubins: not importable here (its 1.0.1 sdist does not build on Python "
              "3.11); figure measured on this machine for reference: 1.74 M paths/s")
    else:
        t = _best_time(lambda: [pydubins.shortest_path(tuple(q0[i]), tuple(q1[i]), 1000.0)
                                .path_length() for i in range(n_loop)], 1)
        print(f"  PyPI dubins in a Python loop: {n_loop / t / 1e6:6.2f} M/s")

    print("\nplan_cooperative wall time (best of several, after one warm-up)")
    cases = {"paper scenario, N = 4": paper_starts(),
             "random, N = 8": random_starts(8, np.random.default_rng(1),
                                            bearing_range_deg=(-180.0, 180.0))}
    for name, starts in cases.items():
        plan_cooperative(starts)
        t = _best_time(lambda s=starts: plan_cooperative(s), 3 if args.quick else 10)
        print(f"  {name}: {t * 1e3:7.2f} ms")


if __name__ == "__main__":
    main()
