"""Results files that are never lost: atomic writes, and one writer per results folder.

- ``atomic_write`` / ``atomic_write_text``: each writer puts the data in a temporary file in
  the destination's folder, flushes it to disk, then renames it over the destination
  (``os.replace`` is atomic on POSIX and Windows), so a reader never sees a half-written file.
- ``exclusive_folder``: a second run started on a folder that a live run is writing refuses,
  with a message that says so, instead of interleaving rows with it. The lock is an advisory
  ``flock`` on ``FOLDER/.lock``: the kernel drops it when its holder ends, however it ends (a
  SIGKILLed run leaves no stale lock; the next run on the folder simply resumes). Where
  ``fcntl`` is missing (Windows) runs are not locked.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]


def atomic_write(path: str | os.PathLike, write: Callable[[IO[bytes]], object]) -> Path:
    """Call ``write(file)`` on a temporary binary file, then move it to ``path``.

    Args:
        path: destination; its folder is created if missing.
        write: fills the open binary file.

    Returns:
        The destination path.
    """
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
    try:
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, dest.stat().st_mode & 0o7777 if dest.exists() else 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return dest


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda f: f.write(text.encode("utf-8")))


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
