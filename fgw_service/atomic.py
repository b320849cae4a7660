"""Atomic file writes shared by every room that writes results (training, evaluation, sweeps,
figures, the daemon's reports).

A result is written to a temporary file beside its destination and renamed into place, so an
interrupted run leaves either the old file or the new one, never half of one. The temporary file
gets the permissions ``open()`` would have given the destination (0666 less the process's umask):
``tempfile.mkstemp`` alone makes every file 0600, which hides a trained policy from a daemon that
runs as another account.
"""

from __future__ import annotations

import os
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path

__all__ = ["atomic_save", "atomic_write_bytes", "atomic_write_text", "current_umask"]

_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process's file-creation mask (read without changing it where Linux allows)."""
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:  # elsewhere: set and restore, the only portable way to read it
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def atomic_save(save: Callable[[str], object], path: str | Path) -> Path:
    """Call ``save(tmp_path)`` with a temporary path beside ``path``, then rename it onto
    ``path``. ``save`` must write exactly the file it is given (SB3's ``save`` does for names
    ending in ``.zip`` and ``.pkl``). Creates ``path``'s directory when missing."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        save(tmp)
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""

    def write(tmp: str) -> None:
        with open(tmp, "wb") as fh:
            fh.write(data)

    return atomic_save(write, path)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))
