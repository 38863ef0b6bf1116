"""Atomic file writing: a reader sees the old file or the whole new one, never half.

The content goes to a temporary file in the destination's folder (same file
system, so that the rename is atomic), is flushed and synced to disk, and then
``os.replace`` moves it over the destination. If anything fails or the process
is interrupted (``KeyboardInterrupt`` included) before the rename, the
temporary file is removed and the destination is left as it was.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from ..errors import ViewerError

__all__ = ["atomic_write_bytes", "atomic_write_text"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; return the path.

    Raises:
        ViewerError: the folder does not exist, or cannot be written (naming the path).
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise ViewerError(f"cannot write {path}: the folder {folder} does not exist")
    if path.is_dir():
        raise ViewerError(f"cannot write {path}: it is a folder")
    tmp: str | None = None
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, _mode(path))
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise ViewerError(f"cannot write {path}: {exc.strerror or exc}") from exc
    finally:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return path


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (:func:`atomic_write_bytes`); return the path."""
    return atomic_write_bytes(path, text.encode(encoding))


def _mode(path: Path) -> int:
    """The existing file's permissions, else rw-r--r-- (mkstemp's own are rw-------)."""
    try:
        return path.stat().st_mode & 0o777
    except OSError:
        return 0o644
