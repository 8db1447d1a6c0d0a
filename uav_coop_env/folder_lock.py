"""One writer per results folder: a second run started on a folder that a live run is
writing refuses, with a message that says so, instead of interleaving rows with it.

The lock is an advisory ``flock`` on ``FOLDER/.lock``: the kernel drops it when its holder
ends, however it ends (a SIGKILLed run leaves no stale lock to clean up; the next run on the
folder simply resumes). Where ``fcntl`` is missing (Windows) runs are not locked.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

LOCK_NAME = ".lock"


class FolderInUseError(RuntimeError):
    """Another live process holds the folder's lock."""


@contextmanager
def exclusive_folder(folder: str | os.PathLike, what: str = "run") -> Iterator[Path]:
    """Hold ``folder``'s lock for the ``with`` block (the folder is created if missing).

    Raises:
        FolderInUseError: another process holds it; the message names the folder.
    """
    path = Path(folder)
    path.mkdir(parents=True, exist_ok=True)
    if fcntl is None:  # pragma: no cover
        yield path
        return
    with open(path / LOCK_NAME, "a+") as handle:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderInUseError(
                f"{path} is in use: another {what} is writing there now (it holds "
                f"{path / LOCK_NAME}); wait for it to finish and run again to resume, or use "
                f"another output folder") from None
        handle.truncate(0)
        handle.write(f"{os.getpid()}\n")  # who holds it, for people; the lock is the flock
        handle.flush()
        yield path
