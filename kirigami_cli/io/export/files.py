"""All-or-nothing writing of a set of output files; the only filesystem code in export.

:func:`write_outputs` takes fully rendered contents (render first, then write),
so a rendering error never leaves a half-written set of files behind.

Procedure
---------
1. Missing parent directories are created (``mkdir -p``); those created by this
   call are removed again if the call fails.
2. Every file is written to a temporary file in its target directory (a dot,
   the file name, a dot, eight random characters, ``.tmp``), flushed and
   fsync'ed. Text is encoded as UTF-8 with ``\\n`` line ends, exactly as given
   (no newline translation).
   Before that, each output directory is locked (``flock`` on the directory,
   so two runs writing into it take turns) and temporaries and backups of the
   same names left by a killed earlier run are removed.
3. Existing targets are backed up by a hard link (a copy where the filesystem
   has no hard links) in the same directory, then every temporary is moved into
   place with :func:`os.replace` (atomic per file), in the mapping's order.
   SIGINT, SIGTERM and SIGHUP are held during the whole call
   (:class:`~kirigami_cli.io.export.signals.SignalGuard`): one arriving while
   temporaries are written stops the writing at the next chunk and rolls back;
   one arriving during this step is delivered when the set is complete.
4. If anything fails (or an interrupt arrives while the temporaries are
   written), targets already replaced are restored from their backups, targets
   that did not exist are removed, and all temporaries are deleted, so
   pre-existing files are left byte-identical. The error is raised as
   :class:`~kirigami_cli.errors.OutputError` with a one-line message naming the
   path.

What cannot be promised: a SIGKILL or power loss in the middle of step 3 leaves
some files new and some old (and temporaries, which the next run removes). A
design report lists its siblings' SHA-256 checksums and is moved into place
last, so such a mixed set is detected when the report is read back.

New files get the permissions ``0o666 & ~umask`` (like ``open()``), replaced
files keep their previous mode.
"""

from __future__ import annotations

import contextlib
import errno
import importlib.util
import os
import pathlib
import shutil
import stat
import tempfile
import time
from collections.abc import Iterator, Mapping

from kirigami_cli.errors import OutputError
from kirigami_cli.io.export.signals import SignalGuard


def _reason(error: OSError) -> str:
    text = error.strerror or str(error) or type(error).__name__
    return " ".join(text.split())


def _fail(path: pathlib.Path, error: OSError) -> OutputError:
    return OutputError(f"cannot write {path}: {_reason(error)}")


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _missing_dirs(directory: pathlib.Path) -> list[pathlib.Path]:
    """Ancestors of ``directory`` (itself included) that do not exist, deepest last."""
    missing = []
    d = directory
    while not d.exists() and d != d.parent:
        missing.append(d)
        d = d.parent
    return missing[::-1]


def _fsync_dir(directory: pathlib.Path) -> None:
    """Make the renames durable where the OS supports fsync on directories."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(fd)
    finally:
        os.close(fd)


def _remove(path: pathlib.Path | None) -> None:
    if path is not None:
        with contextlib.suppress(OSError):
            os.unlink(path)


def _temp_in(directory: pathlib.Path, name: str, suffix: str) -> pathlib.Path:
    with tempfile.NamedTemporaryFile(
        mode="wb", dir=directory, prefix=f".{name}.", suffix=suffix, delete=False
    ) as handle:
        return pathlib.Path(handle.name)


def write_outputs(files: Mapping[pathlib.Path, str | bytes]) -> None:
    """Write several files atomically as a set.

    Parameters
    ----------
    files : Mapping of path to str or bytes
        Target path and complete contents; str is written as UTF-8 with the
        line ends it contains. Files are moved into place in the mapping's order,
        so a report listing its siblings' checksums should come last.

    Raises
    ------
    OutputError
        If any file cannot be written (missing permission, target is a directory,
        disk full, name too long, ...); then no target has changed.
    TypeError
        If a content is neither str nor bytes.
    ValueError
        If two keys name the same file.
    """
    items: list[tuple[pathlib.Path, bytes]] = []
    seen: set[str] = set()
    for raw_path, content in files.items():
        path = pathlib.Path(raw_path)
        if isinstance(content, str):
            data = content.encode("utf-8")
        elif isinstance(content, bytes | bytearray | memoryview):
            data = bytes(content)
        else:
            kind = type(content).__name__
            raise TypeError(f"contents for {path} must be str or bytes, not {kind}")
        key = os.path.normcase(os.path.abspath(path))
        if key in seen:
            raise ValueError(f"output path given twice: {path}")
        seen.add(key)
        items.append((path, data))
    if not items:
        return

    with SignalGuard() as guard:
        _write_set(items, guard)


def _write_set(items: list[tuple[pathlib.Path, bytes]], guard: SignalGuard) -> None:
    """Steps 1-4 of the procedure; ``guard`` holds the signals throughout."""
    created_dirs: list[pathlib.Path] = []
    current = items[0][0]
    try:
        for path, _ in items:
            current = path
            if path.is_dir():
                raise OutputError(f"cannot write {path}: it is a directory")
            missing = _missing_dirs(path.parent)
            if missing:
                path.parent.mkdir(parents=True, exist_ok=True)
                created_dirs.extend(missing)
        with _locked(sorted({p.parent for p, _ in items}), guard):
            _write_locked(items, guard)
    except BaseException as error:
        for d in reversed(created_dirs):
            with contextlib.suppress(OSError):
                d.rmdir()
        if isinstance(error, OSError):
            raise _fail(current, error) from error
        raise


#: Temporaries are written in chunks of this many bytes, checking for an
#: interrupt between them, so Ctrl-C stays prompt on large files.
_CHUNK = 1 << 20


def _write_locked(items: list[tuple[pathlib.Path, bytes]], guard: SignalGuard) -> None:
    """Steps 2-4 of the procedure, with the output directories locked."""
    umask = _umask()
    temps: dict[pathlib.Path, pathlib.Path] = {}
    backups: dict[pathlib.Path, pathlib.Path] = {}
    replaced: list[pathlib.Path] = []
    current = items[0][0]
    try:
        for path, _ in items:
            current = path
            _remove_stale(path)
        for path, data in items:
            current = path
            guard.interrupted()
            fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
            temps[path] = tmp = pathlib.Path(name)
            with os.fdopen(fd, "wb") as handle:
                view = memoryview(data)
                for start in range(0, len(view), _CHUNK):
                    handle.write(view[start : start + _CHUNK])
                    guard.interrupted()
                handle.flush()
                os.fsync(handle.fileno())
            # New files get open()'s default permissions, replaced ones keep theirs.
            mode = stat.S_IMODE(path.stat().st_mode) if path.exists() else 0o666 & ~umask
            os.chmod(tmp, mode)
        guard.interrupted()
        # The commit: from here on a signal is delivered only once the whole set
        # is in place (or, on an error, wholly rolled back).
        where = [current]
        try:
            _commit(items, temps, backups, replaced, where)
        finally:
            current = where[0]
    except BaseException as error:
        rollback_error = _rollback(replaced, backups)
        for tmp in temps.values():
            _remove(tmp)
        for backup in backups.values():
            _remove(backup)
        if rollback_error is not None:
            raise OutputError(
                f"cannot write {current}: {_describe(error)}; restoring "
                f"{rollback_error[0]} also failed ({_reason(rollback_error[1])})"
            ) from error
        if isinstance(error, OSError):
            raise _fail(current, error) from error
        raise


def _commit(items, temps, backups, replaced, where: list[pathlib.Path]) -> None:
    """Back up, then replace every target; ``where[0]`` is the path being worked on."""
    for path, _ in items:
        where[0] = path
        if path.exists():
            backup = _temp_in(path.parent, path.name, ".bak")
            backups[path] = backup
            os.unlink(backup)
            try:
                os.link(path, backup)
            except OSError:
                shutil.copy2(path, backup)
    for path, _ in items:
        where[0] = path
        os.replace(temps[path], path)
        replaced.append(path)
        del temps[path]
    # Committed: nothing to roll back if a held signal is delivered on return.
    replaced.clear()
    for backup in backups.values():
        _remove(backup)
    backups.clear()
    for directory in sorted({p.parent for p, _ in items}):
        _fsync_dir(directory)


#: Lock file used only where the output directory cannot be opened for reading.
LOCK_FILE = ".kirigami.lock"


@contextlib.contextmanager
def _locked(directories: list[pathlib.Path], guard: SignalGuard) -> Iterator[None]:
    """Hold an exclusive advisory lock on each directory (in sorted order: no deadlock).

    Two runs writing into one directory take turns, so the last one's set is what
    remains, never a mix. The lock is taken on the directory itself, so no lock
    file is left behind (except in a directory this process may write but not
    read, where :data:`LOCK_FILE` is locked instead); where the platform has no
    ``flock`` the writes proceed unlocked.
    """
    if importlib.util.find_spec("fcntl") is None:  # pragma: no cover - not POSIX
        yield
        return
    fds: list[int] = []
    try:
        for directory in directories:
            try:
                fd = os.open(directory, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
            except PermissionError:
                # a write-only directory (mode 0333) cannot be opened for reading:
                # lock a file in it instead, which then stays there
                fd = os.open(directory / LOCK_FILE, os.O_WRONLY | os.O_CREAT, 0o666)
            fds.append(fd)
            _wait_for_lock(fd, guard)
        yield
    finally:
        for fd in fds:
            os.close(fd)  # closing releases the lock


#: Seconds between attempts to take a lock another run holds.
_LOCK_POLL = 0.02


def _wait_for_lock(fd: int, guard: SignalGuard) -> None:
    """Take an exclusive ``flock`` on ``fd``, polling so an interrupt still ends the wait."""
    import fcntl

    while True:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return
        except BlockingIOError:
            guard.interrupted()
            time.sleep(_LOCK_POLL)
        except OSError as error:
            # filesystems without flock support (some network mounts): go unlocked
            if error.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.EINVAL):
                return
            raise


def _remove_stale(path: pathlib.Path) -> None:
    """Remove temporaries and backups of ``path`` left by a killed earlier run.

    Called with the directory locked, when no other run can own them. They are
    named a dot, the file name, a dot, the eight random characters ``tempfile``
    makes, and ``.tmp`` or ``.bak``.
    """
    prefix = f".{path.name}."
    try:
        names = os.listdir(path.parent)
    except OSError:
        return
    for entry in names:
        if entry.startswith(prefix) and entry.endswith((".tmp", ".bak")):
            middle = entry[len(prefix) : -4]
            if len(middle) == 8 and "." not in middle:
                _remove(path.parent / entry)


def _describe(error: BaseException) -> str:
    return _reason(error) if isinstance(error, OSError) else type(error).__name__


def _rollback(
    replaced: list[pathlib.Path], backups: dict[pathlib.Path, pathlib.Path]
) -> tuple[pathlib.Path, OSError] | None:
    """Undo the replacements; return the first (path, error) that could not be undone."""
    first: tuple[pathlib.Path, OSError] | None = None
    for path in reversed(replaced):
        try:
            if path in backups:
                os.replace(backups.pop(path), path)
            else:
                os.unlink(path)
        except OSError as error:
            if first is None:
                first = (path, error)
    return first
