"""Where the harness's trials run: a process pool on this machine (the default) or Ray tasks,
on this machine or on a cluster.

Every trial is a pure function of its task tuple (policy, trial, seed, env keywords): each
backend calls the same ``fn`` on the same tasks, so both give the same rows; only the order in
which they finish differs, and the harness writes each row as it comes (resume and atomic
writing are the harness's, whatever the backend).
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

#: The backends ``uav-coop evaluate --backend`` accepts.
BACKENDS = ("process", "ray")


def run_trials(fn: Callable[[Any], dict], tasks: Sequence[Any], on_row: Callable[[dict], None],
               backend: str = "process", workers: int = 2, address: str | None = None) -> None:
    """Call ``fn(task)`` for every task and hand each result to ``on_row`` as it finishes.

    Args:
        fn: the trial, importable by name (a pool or Ray worker imports it).
        tasks: its arguments, one per trial.
        on_row: called in this process with each result.
        backend: "process" (``workers`` processes; 1: in this process) or "ray".
        workers: processes, or the CPUs of the local Ray instance this starts.
        address: Ray only: a running cluster (``ray.init(address=...)``, e.g. "auto" or
            "host:port"); None starts a local Ray for this run, with ``workers`` CPUs.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}; got {backend!r}")
    if address is not None and backend != "ray":
        raise ValueError("address is for backend='ray' (a Ray cluster)")
    if not tasks:
        return
    if backend == "ray":
        _run_on_ray(fn, tasks, on_row, workers, address)
    elif workers == 1:
        for task in tasks:
            on_row(fn(task))
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=exit_with_parent,
                                 initargs=(os.getpid(),)) as pool:
            for future in as_completed([pool.submit(fn, task) for task in tasks]):
                on_row(future.result())


def exit_with_parent(parent_pid: int) -> None:
    """Pool-worker initializer: the worker ends when the harness process dies, even by
    SIGKILL, so no orphan keeps computing (and holding memory) after a killed run.

    On Linux the kernel sends the worker SIGTERM when its parent dies
    (``prctl(PR_SET_PDEATHSIG)``); elsewhere, and as a second line, a daemon thread checks
    every second that the parent is still the one that started it.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGTERM)  # 1 = PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the prctl took hold
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _run_on_ray(fn: Callable[[Any], dict], tasks: Sequence[Any],
                on_row: Callable[[dict], None], workers: int, address: str | None) -> None:
    try:
        import ray
    except ImportError as exc:
        raise ImportError('backend "ray" needs Ray: pip install -e ".[ray]"') from exc
    started = not ray.is_initialized()
    if started:
        # On a cluster the nodes bring their own CPUs (and need this project installed);
        # locally the run gets ``workers`` of this machine's, like the process pool.
        options: dict[str, Any] = ({"address": address} if address is not None
                                   else {"num_cpus": workers})
        ray.init(include_dashboard=False, log_to_driver=False, **options)
    remote = ray.remote(num_cpus=1)(fn)
    pending = [remote.remote(task) for task in tasks]
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            on_row(ray.get(ready[0]))
    finally:
        for ref in pending:  # interrupted: no orphan tasks keep the cluster busy
            ray.cancel(ref, force=True)
        if started:
            ray.shutdown()
