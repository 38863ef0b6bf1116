"""Atomic output: a file or a results folder appears whole or not at all, and wmm never
replaces or deletes what it did not write.

**Files** (:func:`atomic_write_bytes`, :func:`atomic_write_text`). The content goes
to a temporary file in the destination's folder (the same file system, so that
the rename is atomic), is flushed and synced, and ``os.replace`` moves it over
the destination. A symbolic link is followed (its target is written, the link
stays); a destination that exists and is not a regular file (a device, a FIFO, a
socket, a folder) is refused. If anything fails or the process is interrupted
(``KeyboardInterrupt`` included) before the rename, the temporary file is
removed and the destination is left as it was.

**Results folders** (:func:`atomic_output_dir`). A results folder holds a
manifest, :data:`MANIFEST`, written last, that lists the files wmm wrote there.
Only a folder that is empty, or whose every entry is in its manifest, is
replaced; anything else is refused before any work (:func:`check_output_dir`).
The results are written into a new hidden folder beside ``out`` and renamed
into place when complete (the old folder is renamed away first, then removed).
Where ``out`` cannot be renamed (a mount point, the working directory or a
folder above it) the results are written *in place*: staged in a hidden folder
inside ``out``, then moved file by file, the manifest removed before the first
move and written after the last, so that a reader (``wmm view``) sees either a
complete folder or one without a manifest, which it calls incomplete. Temporary
folders left by a killed run (their names carry its process id) are removed by
the next run into the same place.

Errors: :class:`~wmm.errors.OutputError` for a path that cannot receive the
output (said before any work), :class:`~wmm.errors.WriteError` for a failure
while writing (a full disk, an I/O error), both naming the path.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path

from .errors import OutputError, WriteError
from .interrupt import latch

__all__ = [
    "MANIFEST",
    "add_to_manifest",
    "atomic_output_dir",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_dir",
    "check_output_file",
    "is_incomplete",
    "probe_writable",
    "read_manifest",
]

#: The manifest of a results folder: ``{"written_by": "wmm", "files": [names]}``.
MANIFEST = ".wmm-results.json"
#: Written before an in-place update starts, removed when it ends: what the update owns.
_PENDING = ".wmm-results.pending.json"
_STAGING = ".wmm-staging-"


# --------------------------------------------------------------------- helpers
def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def _pid_of(name: str, prefix: str) -> int | None:
    """The process id in ``<prefix><pid>-<random>``, or None."""
    if not name.startswith(prefix):
        return None
    head = name[len(prefix) :].split("-", 1)[0]
    return int(head) if head.isdigit() else None


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        else:
            path.unlink()


def _describe(mode: int) -> str:
    for test, what in (
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISSOCK, "a socket"),
        (stat.S_ISDIR, "a folder"),
    ):
        if test(mode):
            return what
    return "not a regular file"


def _write_error(what: str, exc: OSError) -> WriteError:
    reason = exc.strerror or str(exc)
    if exc.errno == errno.ENOSPC:
        reason = "no space left on the device"
    elif exc.errno == errno.EROFS:
        reason = "the file system is read-only"
    elif exc.errno in (errno.EACCES, errno.EPERM):
        reason = "permission denied"
    return WriteError(f"{what}: {reason}")


def read_manifest(folder: str | Path) -> list[str] | None:
    """The file names a results folder's manifest lists, or None (no manifest, unreadable,
    or not a manifest of wmm's)."""
    try:
        data = json.loads((Path(folder) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    if not isinstance(data, dict) or data.get("written_by") != "wmm":
        return None
    files = data.get("files")
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return None
    return [f for f in files if f and "/" not in f and f not in (".", "..")]


def add_to_manifest(folder: str | Path, name: str) -> None:
    """Record that wmm wrote ``folder/name`` (``wmm view`` writing view.html into a results
    folder), so that a later run may replace it. A folder without a manifest is left so."""
    folder = Path(folder)
    files = read_manifest(folder)
    if files is not None and name not in files:
        _write_json_atomic(
            folder / MANIFEST, {"written_by": "wmm", "files": sorted([*files, name])}
        )


def is_incomplete(folder: str | Path) -> bool:
    """True when an in-place write of results into ``folder`` was interrupted (module
    docstring): its files may be a mix of two runs."""
    return (Path(folder) / _PENDING).exists()


def _read_pending(folder: Path) -> set[str]:
    try:
        data = json.loads((folder / _PENDING).read_text(encoding="utf-8"))
        return {f for f in data["files"] if isinstance(f, str) and "/" not in f}
    except (OSError, ValueError, KeyError, TypeError, RecursionError):
        return set()


def _write_json_atomic(path: Path, data: dict) -> None:
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def _owned(out: Path) -> tuple[set[str], list[str]]:
    """``(names wmm owns in out, names it does not)``: the manifest's files, those of an
    interrupted in-place update, and staging folders of dead processes."""
    owned = set(read_manifest(out) or ())
    owned |= _read_pending(out)
    owned |= {MANIFEST, _PENDING}
    foreign = []
    for entry in sorted(os.listdir(out)):
        if entry in owned:
            continue
        pid = _pid_of(entry, _STAGING)
        if pid is not None and not _pid_alive(pid):
            owned.add(entry)
            continue
        foreign.append(entry)
    return owned, foreign


def _in_place(out: Path) -> bool:
    """``out`` cannot (or must not) be renamed: a mount point, or the working directory or
    a folder above it (renaming it would pull the folder from under the process)."""
    if os.path.ismount(out):
        return True
    try:
        cwd = Path.cwd().resolve()
    except OSError:
        return False
    return cwd == out or out in cwd.parents


def _clean_litter(parent: Path, name: str) -> None:
    """Remove the temporary folders beside ``parent/name`` that killed runs left."""
    try:
        entries = os.listdir(parent)
    except OSError:
        return
    for kind in ("tmp", "old"):
        prefix = f".{name}.{kind}-"
        for entry in entries:
            pid = _pid_of(entry, prefix)
            if pid is not None and not _pid_alive(pid):
                _remove(parent / entry)


# ---------------------------------------------------------------------- checks
def check_output_dir(out: str | Path) -> Path:
    """Check, before any work, that ``out`` can receive a run's results; return it resolved.

    ``out`` may not exist yet (its nearest existing parent must be a writable
    folder), be empty, or be a results folder whose every entry wmm wrote (its
    manifest lists them). Anything else is refused, so that a run never deletes a
    file it did not write.

    Raises:
        OutputError: naming the folder and the problem.
    """
    out = Path(os.path.realpath(out))
    if out.exists():
        if not out.is_dir():
            raise OutputError(f"the output path {out} exists and is not a folder")
        try:
            _, foreign = _owned(out)
        except OSError as exc:
            raise OutputError(f"cannot read the output folder {out}: {exc.strerror}") from None
        if foreign:
            shown = ", ".join(foreign[:5]) + (" ..." if len(foreign) > 5 else "")
            legacy = (
                " (a results folder of a wmm older than its manifest? remove it first)"
                if {"summary.json", "scenario.json"} <= set(foreign)
                else ""
            )
            raise OutputError(
                f"refusing to write into {out}: it holds files wmm did not write there "
                f"({shown}){legacy}; choose another --out folder"
            )
        target = out
    else:
        target = out.parent
        while not target.exists():
            target = target.parent
        if not target.is_dir():
            raise OutputError(f"cannot write the results into {out}: {target} is not a folder")
    if not os.access(target, os.W_OK | os.X_OK):
        raise OutputError(f"cannot write the results into {out}: {target} is not writable")
    probe_writable(target, f"cannot write the results into {out}")
    return out


def probe_writable(folder: Path, what: str) -> None:
    """Create and remove a file in ``folder``: permissions alone miss read-only and
    virtual file systems (``/proc``). Raises an OutputError starting with ``what``.

    A Ctrl-C waits until the file is gone (``latch.deferred()``): one that landed between
    its creation and its removal left it behind (``save_outcome`` probes the folder again,
    after ``wmm run`` has printed its verdict)."""
    try:
        with latch.deferred():
            fd, name = tempfile.mkstemp(prefix=".wmm-probe-", dir=folder)
            os.close(fd)
            os.unlink(name)
    except OSError as exc:
        raise OutputError(
            f"{what}: {folder} does not take new files ({exc.strerror or exc})"
        ) from None


def check_output_file(path: str | Path, option: str, protect: tuple = ()) -> Path:
    """Check, before any work, that ``path`` can be written as one regular file; return it
    with symbolic links resolved (the file that will be written).

    Args:
        path: the file; option: how the user named it (``"--html"``), for messages.
        protect: files that must not be overwritten (the scenario file: an input).

    Raises:
        OutputError: the path is a folder, a device, a FIFO or a socket, one of
            ``protect``, or its folder does not exist or is not writable.
    """
    given = Path(path)
    real = Path(os.path.realpath(given))
    try:
        st = os.stat(real)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputError(f"{option} {given}: cannot be checked ({exc.strerror})") from None
    if st is not None and not stat.S_ISREG(st.st_mode):
        raise OutputError(f"{option} {given}: is {_describe(st.st_mode)}; give a file name")
    for p in protect:
        if p is not None and Path(os.path.realpath(p)) == real:
            raise OutputError(f"{option} {given}: is an input of this run ({p}); give another file")
    folder = real.parent
    if not folder.is_dir() or not os.access(folder, os.W_OK | os.X_OK):
        raise OutputError(
            f"{option} {given}: the folder {folder} does not exist or is not writable"
        )
    probe_writable(folder, f"{option} {given}")
    return real


# ----------------------------------------------------------------------- files
def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (module docstring); return the path written
    (a symbolic link's target).

    Raises:
        OutputError: the folder does not exist, or the path is not a regular file.
        WriteError: writing failed (a full disk, permission), naming the path.
    """
    given = Path(path)
    path = Path(os.path.realpath(given))
    folder = path.parent
    if not folder.is_dir():
        raise OutputError(f"cannot write {given}: the folder {folder} does not exist")
    try:
        st = os.stat(path)
    except OSError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode):
        if stat.S_ISDIR(st.st_mode):
            raise OutputError(f"cannot write {given}: it is a folder")
        raise OutputError(f"cannot write {given}: it is {_describe(st.st_mode)}, not a file")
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
        raise _write_error(f"cannot write {given}", exc) from exc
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
        return 0o666 & ~_umask()


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


# --------------------------------------------------------------------- folders
@contextlib.contextmanager
def atomic_output_dir(out: str | Path) -> Iterator[Path]:
    """Yield an empty staging folder; when the block ends without an exception its files
    become ``out``'s (module docstring), else they are removed and ``out`` is as it was.

    Raises:
        OutputError: ``out`` cannot receive the results (:func:`check_output_dir`).
        WriteError: writing failed (a full disk, an I/O error); nothing is left half-written.
    """
    out = check_output_dir(out)
    in_place = out.exists() and _in_place(out)
    parent = out if in_place else out.parent
    _clean_litter(out.parent, out.name)
    try:
        parent.mkdir(parents=True, exist_ok=True)
        prefix = f"{_STAGING}{os.getpid()}-" if in_place else f".{out.name}.tmp-{os.getpid()}-"
        tmp = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; results are ordinary files
    except OSError as exc:
        raise _write_error(f"cannot write the results into {out}", exc) from None
    try:
        try:
            yield tmp
            names = sorted(os.listdir(tmp))
            _write_json_atomic(tmp / MANIFEST, {"written_by": "wmm", "files": names})
            if in_place:
                _commit_in_place(tmp, out, names)
            else:
                try:
                    _commit_by_rename(tmp, out)
                except OSError as exc:
                    if exc.errno not in (errno.EBUSY, errno.EXDEV, errno.EPERM, errno.EACCES):
                        raise
                    # The folder cannot be renamed after all (a mount point that ismount
                    # did not see, a container volume): write into it in place.
                    _commit_in_place(tmp, out, names)
        except OSError as exc:
            raise _write_error(f"cannot write the results into {out}", exc) from exc
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def _commit_by_rename(tmp: Path, out: Path) -> None:
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-{os.getpid()}-", dir=out.parent))
        try:
            os.replace(out, old / out.name)
        except OSError:
            shutil.rmtree(old, ignore_errors=True)
            raise
        try:
            os.replace(tmp, out)
        except OSError:
            os.replace(old / out.name, out)  # put the old results back
            shutil.rmtree(old, ignore_errors=True)
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, out)


def _commit_in_place(tmp: Path, out: Path, names: list[str]) -> None:
    """Move the staged files into ``out`` (which stays where it is)."""
    staged = tmp.relative_to(out).as_posix() if tmp.parent == out else None
    owned, _ = _owned(out)
    old = {n for n in owned - {MANIFEST, _PENDING} if (out / n).exists() and n != staged}
    _write_json_atomic(out / _PENDING, {"files": sorted(old | set(names))})
    with contextlib.suppress(FileNotFoundError):
        os.unlink(out / MANIFEST)  # from here until the end, the folder is incomplete
    for n in sorted(old - set(names)):
        _remove(out / n)
    for n in names:
        if n == MANIFEST:
            continue
        dest = out / n
        if dest.is_dir() and not dest.is_symlink():
            shutil.rmtree(dest)
        os.replace(tmp / n, dest)
    os.replace(tmp / MANIFEST, out / MANIFEST)
    with contextlib.suppress(FileNotFoundError):
        os.unlink(out / _PENDING)
