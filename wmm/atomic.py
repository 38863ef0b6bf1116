"""Atomic output: a file or a results folder appears whole or not at all, and wmm never
replaces or deletes what it did not write.

**The output rule** (every command that writes: ``wmm run``, ``wmm view``, ``wmm sweep``,
``wmm sweep --report``, ``wmm scenes generate``). A folder is wmm's only when its
manifest says so, or it is empty or new; a folder holding anything else is refused
before any work (:class:`~wmm.errors.OutputError`, exit 2, naming what it holds). No
write follows a symbolic link: a link at a destination, as the output folder itself or
as a folder inside it is refused (a link is never wmm's: wmm writes regular files and
folders only). A file wmm did not write is never replaced. The one exception is a file
the user names explicitly (``--html FILE``): :func:`check_output_file` resolves it and
that file is written.

**Files** (:func:`atomic_write_bytes`, :func:`atomic_write_text`). The content goes
to a temporary file of an unpredictable name in the destination's folder (the same
file system, so that the rename is atomic; created exclusively, never through a link),
is flushed and synced, and ``os.replace`` moves it over the destination: a file that
was there is replaced as a directory entry, its old content (and any other name for
it, a hard link) is never written into. A destination that exists and is not a
regular file (a symbolic link, a device, a FIFO, a socket, a folder) is refused. If
anything fails or the process is interrupted (``KeyboardInterrupt`` included) before
the rename, the temporary file is removed and the destination is left as it was; the
temporary names carry the process id, so that what a killed process left is known and
removed by the next writer into a folder wmm owns.

**Folders written file by file** (:class:`OwnedFolder`: a sweep's, generated scenes').
Their manifest, ``.wmm-<kind>.json``, lists what wmm wrote there (a name is listed
before its file is written: a write cut short leaves a listed name, never an unlisted
file); a declared sub-folder (a sweep's ``runs/``) is wmm's whole, and may hold only the
files its kind writes there. While one process writes, it holds an exclusive lock
(``fcntl.flock``) on ``.wmm-<kind>.lock`` inside the folder: a second writer is refused
at once, naming the first's process id.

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
import fcntl
import json
import os
import re
import secrets
import shutil
import stat
import tempfile
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path

from .errors import OutputError, WriteError
from .interrupt import latch

__all__ = [
    "MANIFEST",
    "OwnedFolder",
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
    return _manifest_files(_read_json_at(None, Path(folder) / MANIFEST))


def _manifest_files(data, kind: str | None = None) -> list[str] | None:
    if not isinstance(data, dict) or data.get("written_by") != "wmm":
        return None
    if kind is not None and data.get("kind") != kind:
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
    data = _read_json_at(None, folder / _PENDING)
    if not isinstance(data, dict):  # missing, unreadable, or not a mapping
        return set()
    try:
        return {f for f in data["files"] if isinstance(f, str) and "/" not in f}
    except (KeyError, TypeError):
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
        if entry in owned and not os.path.islink(out / entry):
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
    manifest lists them; a symbolic link is never wmm's). Anything else is refused, so
    that a run never deletes a file it did not write; so is ``out`` itself being a link.

    Raises:
        OutputError: naming the folder and the problem.
    """
    if os.path.islink(Path(out)):
        raise OutputError(
            f"the output folder {out} is a symbolic link (wmm never writes through a link); "
            "give the folder it points to"
        )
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
#: A temporary file: ``.<name>.wmm-<pid>-<random>.tmp`` (the name cut to fit NAME_MAX).
_TMP = re.compile(r"\..*\.wmm-(\d+)-[0-9a-f]{16}\.tmp\Z", re.DOTALL)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_CLOEXEC = getattr(os, "O_CLOEXEC", 0)


def _lstat_at(dfd: int, name: str) -> os.stat_result | None:
    try:
        return os.stat(name, dir_fd=dfd, follow_symlinks=False)
    except FileNotFoundError:
        return None


def _refuse_kind(st: os.stat_result | None, shown) -> None:
    """Refuse a destination that exists and is not a regular file."""
    if st is None or stat.S_ISREG(st.st_mode):
        return
    if stat.S_ISLNK(st.st_mode):
        raise OutputError(
            f"cannot write {shown}: it is a symbolic link (wmm never writes through a link; "
            "remove it, or name the file it points to)"
        )
    if stat.S_ISDIR(st.st_mode):
        raise OutputError(f"cannot write {shown}: it is a folder")
    raise OutputError(f"cannot write {shown}: it is {_describe(st.st_mode)}, not a file")


def _temp_at(dfd: int, name: str) -> tuple[int, str]:
    """A new file of an unpredictable name in the folder ``dfd``: ``(fd, name)``.

    What ``tempfile.mkstemp`` does (``O_CREAT | O_EXCL | O_NOFOLLOW``, a random name,
    mode 0600), relative to the folder's descriptor: mkstemp takes a path, and a path's
    folder can be a link, or be swapped for one between a check and the create."""
    for _ in range(100):
        tmp = f".{name[:150]}.wmm-{os.getpid()}-{secrets.token_hex(8)}.tmp"
        try:
            flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | _CLOEXEC
            return os.open(tmp, flags, 0o600, dir_fd=dfd), tmp
        except FileExistsError:
            continue
    raise FileExistsError(errno.EEXIST, "no free temporary name", name)


def _write_at(dfd: int, name: str, data: bytes, shown) -> None:
    """Write ``data`` as ``name`` in the folder ``dfd``, atomically (module docstring)."""
    st = _lstat_at(dfd, name)
    _refuse_kind(st, shown)
    mode = st.st_mode & 0o777 if st is not None else 0o666 & ~_umask()
    tmp: str | None = None
    fd = -1
    try:
        with latch.deferred():  # a Ctrl-C lands after ``tmp`` is known: it is removed
            fd, tmp = _temp_at(dfd, name)
        with os.fdopen(fd, "wb") as f:
            fd = -1  # the file object closes it
            os.fchmod(f.fileno(), mode)
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # A link or a folder planted since the check is replaced as an entry (rename does
        # not follow it), never written through; a folder makes the rename fail.
        with latch.deferred():
            os.replace(tmp, name, src_dir_fd=dfd, dst_dir_fd=dfd)
            tmp = None
    except OSError as exc:
        raise _write_error(f"cannot write {shown}", exc) from exc
    finally:
        if fd >= 0:
            os.close(fd)
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp, dir_fd=dfd)


def _open_dir(path, follow: bool = True) -> int:
    flags = os.O_RDONLY | getattr(os, "O_DIRECTORY", 0) | _CLOEXEC
    return os.open(path, flags if follow else flags | _NOFOLLOW)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (module docstring); return the path written.

    The folder is the one the path names (links in it are the caller's); the file itself
    must not be a symbolic link: resolve a file the user named first
    (:func:`check_output_file`).

    Raises:
        OutputError: the folder does not exist, or the path is not a regular file (a
            symbolic link, a folder, a device, ...).
        WriteError: writing failed (a full disk, permission), naming the path.
    """
    given = Path(path)
    folder = given.parent
    try:
        dfd = _open_dir(folder)
    except (FileNotFoundError, NotADirectoryError):
        raise OutputError(f"cannot write {given}: the folder {folder} does not exist") from None
    except OSError as exc:
        raise _write_error(f"cannot write {given}", exc) from exc
    try:
        _write_at(dfd, given.name, data, given)
    finally:
        os.close(dfd)
    return Path(os.path.realpath(folder)) / given.name


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically (:func:`atomic_write_bytes`); return the path."""
    return atomic_write_bytes(path, text.encode(encoding))


def _umask() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return umask


def _read_json_at(dfd: int | None, path) -> object | None:
    """A JSON file's content, not through a link (None: missing, a link, unreadable)."""
    try:
        fd = os.open(path, os.O_RDONLY | _NOFOLLOW | _CLOEXEC, dir_fd=dfd)
    except OSError:
        return None
    try:
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                return None
            return json.loads(f.read(16 << 20).decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return None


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


# ------------------------------------------------------- folders written file by file
class OwnedFolder:
    """A folder wmm writes file by file and owns through its manifest (module docstring):
    a sweep's, generated scenes'.

    ::

        folder = OwnedFolder(out, "scenes", "--out", command="wmm scenes generate")
        folder.check()  # before any work: nothing is written
        with folder.open():  # created if missing, locked, checked again, manifest written
            folder.write("scene_000.yaml", data)

    Args:
        path: the folder as the user named it (links above it are the user's; the folder
            itself must not be one).
        kind: what the folder is (``sweep``, ``scenes``): names its manifest
            ``.wmm-<kind>.json`` and its lock ``.wmm-<kind>.lock``.
        option: how the user named the folder, for messages (``--out``, ``--report``).
        folders: the sub-folders wmm writes, each with the test a file name in it must
            pass (a sweep's ``runs/``: ``<key>.json``).
        command: the command that writes, for the message a second writer gets.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        kind: str,
        option: str,
        folders: Mapping[str, Callable[[str], bool]] | None = None,
        command: str = "wmm",
    ) -> None:
        self.path = Path(path)
        self.kind = kind
        self.option = option
        self.folders = dict(folders or {})
        self.command = command
        self.manifest = f".wmm-{kind}.json"
        self.lock = f".wmm-{kind}.lock"
        self._fd: int | None = None
        self._lock_fd: int | None = None
        self._sub: dict[str, int] = {}
        self._files: set[str] = set()

    # ------------------------------------------------------------------ state
    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close` (the lock is held)."""
        return self._fd is not None

    def _dir(self) -> int:
        """The folder's descriptor (between :meth:`open` and :meth:`close`): a write or a
        check before :meth:`open` would otherwise act on the working directory."""
        if self._fd is None:
            raise RuntimeError(f"OwnedFolder {self.path} used before open()")
        return self._fd

    def exists(self) -> bool:
        """Something is at the folder's path (a folder, a file, a link)."""
        return os.path.lexists(self.path)

    def __enter__(self) -> OwnedFolder:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ----------------------------------------------------------------- checks
    def _where(self) -> str:
        return f"{self.option} {self.path}"

    def check(self) -> None:
        """Refuse, before any work and writing nothing, a folder wmm may not write into: a
        symbolic link, a file, a folder holding what wmm did not write there (named), an
        unwritable place.

        Raises:
            OutputError: naming the folder and the problem.
        """
        try:
            st = os.lstat(self.path)
        except FileNotFoundError:
            st = None
        except OSError as exc:
            raise OutputError(f"{self._where()}: cannot be checked ({exc.strerror})") from None
        if st is None:
            target = self.path.parent
            while not os.path.lexists(target) and target != target.parent:
                target = target.parent
            if not target.is_dir():
                raise OutputError(f"{self._where()}: {target} is not a folder")
        else:
            self._refuse_path(st)
            target = self.path
            fd = self._open_self()
            try:
                self._scan(fd)
            finally:
                os.close(fd)
        if not os.access(target, os.W_OK | os.X_OK):
            raise OutputError(f"{self._where()}: {target} is not writable")
        probe_writable(target, f"cannot write into {self._where()}")

    def _refuse_path(self, st: os.stat_result) -> None:
        if stat.S_ISLNK(st.st_mode):
            raise OutputError(
                f"{self._where()}: is a symbolic link (wmm never writes through a link); "
                "give the folder it points to"
            )
        if not stat.S_ISDIR(st.st_mode):
            raise OutputError(f"{self._where()}: is a file, not a folder")

    def _open_self(self) -> int:
        try:
            return _open_dir(self.path, follow=False)
        except OSError as exc:
            if exc.errno in (errno.ELOOP, errno.ENOTDIR):
                self._refuse_path(os.lstat(self.path))
            raise OutputError(f"{self._where()}: cannot be read ({exc.strerror})") from None

    def _scan(self, fd: int) -> set[str]:
        """The names the manifest lists; raises OutputError naming every entry wmm did not
        write (a link anywhere, an unlisted name, a sub-folder's stranger)."""
        entries = sorted(os.listdir(fd))
        files = _manifest_files(_read_json_at(fd, self.manifest), self.kind)
        owned = set(files or ())
        foreign: list[str] = []

        def stranger(name: str, st: os.stat_result) -> None:
            foreign.append(f"{name} (a symbolic link)" if stat.S_ISLNK(st.st_mode) else name)

        for entry in entries:
            st = _lstat_at(fd, entry)
            if st is None:
                continue
            regular = stat.S_ISREG(st.st_mode)
            if entry == self.manifest:
                if files is None or not regular:
                    stranger(entry, st)  # not a manifest of wmm's
            elif entry == self.lock or _TMP.match(entry):
                if not regular:
                    stranger(entry, st)
            elif entry not in owned:
                stranger(entry, st)
            elif entry in self.folders:
                if not stat.S_ISDIR(st.st_mode):
                    stranger(entry, st)
                    continue
                sub = os.open(entry, os.O_RDONLY | _NOFOLLOW | _CLOEXEC, dir_fd=fd)
                try:
                    for name in sorted(os.listdir(sub)):
                        sst = _lstat_at(sub, name)
                        if sst is None:
                            continue
                        if not stat.S_ISREG(sst.st_mode) or not (
                            self.folders[entry](name) or _TMP.match(name)
                        ):
                            stranger(f"{entry}/{name}", sst)
                finally:
                    os.close(sub)
            elif not regular:
                stranger(entry, st)
        if foreign:
            shown = ", ".join(foreign[:5]) + (
                f" and {len(foreign) - 5} more" if len(foreign) > 5 else ""
            )
            why = "" if files is not None else f" (no {self.manifest} of wmm's says otherwise)"
            raise OutputError(
                f"refusing to write into {self._where()}: it holds what wmm did not write "
                f"there{why}: {shown}; remove them, or choose another folder"
            )
        return owned

    # ---------------------------------------------------------------- writing
    def open(self, new: bool = False) -> OwnedFolder:
        """Create the folder if it is missing (``new``: it must still be missing), lock it,
        check it again under the lock (:meth:`check`), remove what killed writers left,
        write the manifest and create the sub-folders. Returns ``self``.

        Raises:
            OutputError: the folder is refused (:meth:`check`), another process holds its
                lock, or (``new``) it appeared since it was checked.
        """
        if self.is_open:
            return self
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            os.mkdir(self.path)
        except FileExistsError:
            if new:
                raise OutputError(
                    f"{self._where()}: appeared while this {self.command} was starting "
                    "(another wmm writing there?); run the command again"
                ) from None
        except OSError as exc:
            raise _write_error(f"cannot create {self._where()}", exc) from None
        try:
            self._fd = self._open_self()
            self._take_lock()
            self._files = self._scan(self._fd)
            self._clean(self._fd)
            for name in self.folders:
                self._files.add(name)
            self._write_manifest()
            for name in self.folders:
                with contextlib.suppress(FileExistsError):
                    os.mkdir(name, dir_fd=self._fd)
                self._sub[name] = os.open(name, os.O_RDONLY | _NOFOLLOW | _CLOEXEC, dir_fd=self._fd)
                self._clean(self._sub[name])
        except OSError as exc:
            self.close()
            raise _write_error(f"cannot write into {self._where()}", exc) from None
        except BaseException:
            self.close()
            raise
        return self

    def _take_lock(self) -> None:
        try:
            fd = os.open(
                self.lock, os.O_RDWR | os.O_CREAT | _NOFOLLOW | _CLOEXEC, 0o644, dir_fd=self._fd
            )
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise OutputError(
                    f"refusing to write into {self._where()}: {self.lock} is a symbolic link"
                ) from None
            raise
        self._lock_fd = fd
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise OutputError(f"refusing to write into {self._where()}: {self.lock} is not a file")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            head = os.pread(fd, 32, 0).decode("ascii", "replace").split()
            pid = f" (pid {head[0]})" if head and head[0].isdigit() else ""
            raise OutputError(
                f"{self._where()}: another {self.command}{pid} is writing into it; wait until "
                "it ends, or choose another folder"
            ) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)

    def _clean(self, fd: int) -> None:
        """Remove the temporary files of writers that died (regular files only)."""
        for name in os.listdir(fd):
            m = _TMP.match(name)
            if m and not _pid_alive(int(m.group(1))):
                st = _lstat_at(fd, name)
                if st is not None and stat.S_ISREG(st.st_mode):
                    with contextlib.suppress(OSError):
                        os.unlink(name, dir_fd=fd)

    def _write_manifest(self) -> None:
        data = {"written_by": "wmm", "kind": self.kind, "files": sorted(self._files)}
        text = json.dumps(data, indent=2) + "\n"
        _write_at(self._dir(), self.manifest, text.encode(), self.path / self.manifest)

    def owns(self, name: str) -> bool:
        """``name`` (in the folder itself) is listed in the manifest."""
        return name in self._files

    def write(self, name: str, data: bytes | str) -> Path:
        """Write ``name`` (a file of the folder, or ``"SUB/FILE"`` in a declared sub-folder)
        atomically; return its path. A file of that name that wmm did not write is never
        replaced (the name is listed in the manifest before the file is written).

        Raises:
            OutputError: the name is another's file, a link, a folder; WriteError: writing failed.
        """
        if not self.is_open:
            raise RuntimeError("OwnedFolder.write before open()")
        if isinstance(data, str):
            data = data.encode("utf-8")
        sub, _, leaf = name.rpartition("/")
        shown = self.path / name
        if sub:
            if sub not in self._sub or not self.folders[sub](leaf):
                raise ValueError(f"{name!r} is not a file of {sub}/")
            _write_at(self._sub[sub], leaf, data, shown)
            return shown
        self.claim(leaf)
        _write_at(self._dir(), leaf, data, shown)
        return shown

    def claim(self, *names: str) -> None:
        """List ``names`` (files of the folder itself) in the manifest, in one write, before
        they are written (:meth:`write` claims its own; many files: claim them first).

        Raises:
            OutputError: one of them is there and wmm did not write it.
        """
        new = [n for n in dict.fromkeys(names) if n not in self._files]
        if not new:
            return
        for name in new:
            if "/" in name or name in ("", ".", "..") or _lstat_at(self._dir(), name) is not None:
                raise OutputError(
                    f"cannot write {self.path / name}: a file wmm did not write is there; "
                    "remove it, or choose another folder"
                )
        self._files.update(new)
        self._write_manifest()

    def close(self) -> None:
        """Close the folder and release its lock (the lock file stays: it is wmm's)."""
        for fd in (*self._sub.values(), self._fd, self._lock_fd):
            if fd is not None:
                with contextlib.suppress(OSError):
                    os.close(fd)
        self._sub = {}
        self._fd = self._lock_fd = None
