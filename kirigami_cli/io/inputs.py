"""Where user files and names enter: bounded reads of regular files, one rule for names.

Every input file (target TOML, CSV segment, design report, DXF) is read through
:func:`read_bytes` / :func:`read_text`: only regular files are read (a FIFO, a
device such as ``/dev/zero`` or a directory is refused before anything is read,
and opening never blocks), and never more than the size limit of its kind.

Every name that becomes part of an output path (a target's ``name``, a design
report's ``name``, the stem of a DXF) passes :func:`check_name` once, where it
enters; writers then build paths as ``directory / f"{name}{suffix}"`` and never
with :meth:`pathlib.Path.with_suffix`, so a dot in a name is kept (``v1.2`` writes
``v1.2.dxf``).
"""

from __future__ import annotations

import errno
import os
import stat
import unicodedata
from pathlib import Path

from kirigami_cli.errors import InputError
from kirigami_cli.limits import MAX_NAME_BYTES, MAX_NAME_CHARS

# Characters Windows refuses in file names, besides the separators.
_RESERVED = set('<>:"|?*')


def _mib(limit: int) -> str:
    return f"{limit / (1 << 20):g} MiB"


def read_bytes(
    path: str | os.PathLike, *, what: str, limit: int, field: str | None = None
) -> bytes:
    """Read a regular file of at most ``limit`` bytes.

    Parameters
    ----------
    path : str or PathLike
    what : str
        What the file is, for messages (``"target file"``, ``"CSV file"``).
    limit : int
        Largest accepted size in bytes.
    field : str, optional
        Input field the path came from, prefixed to messages.

    Raises
    ------
    InputError
        Not found, not a regular file, larger than ``limit``, or unreadable.
    """
    path = Path(path)
    if "\0" in str(path):
        raise InputError(f"{what} name contains a NUL character", field=field)
    try:
        # O_NONBLOCK: opening a FIFO without a writer must not hang.
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}", field=field) from None
    except OSError as exc:
        reason = "it is a directory" if exc.errno == errno.EISDIR else _reason(exc)
        raise InputError(f"cannot read {what} {path}: {reason}", field=field) from None
    try:
        _check_stat(os.fstat(fd), path, what=what, limit=limit, field=field)
        chunks, total = [], 0
        while True:  # a file that grows while read is still cut at the limit
            chunk = os.read(fd, min(1 << 20, limit + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > limit:
                raise InputError(f"{what} {path} exceeds the limit of {_mib(limit)}", field=field)
        return b"".join(chunks)
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {_reason(exc)}", field=field) from None
    finally:
        os.close(fd)


def read_text(path: str | os.PathLike, *, what: str, limit: int, field: str | None = None) -> str:
    """:func:`read_bytes`, decoded as UTF-8 (a leading byte-order mark is dropped)."""
    data = read_bytes(path, what=what, limit=limit, field=field)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputError(
            f"cannot read {what} {path}: not UTF-8 text (byte {exc.start})", field=field
        ) from None


def check_regular_file(
    path: str | os.PathLike, *, what: str, limit: int, field: str | None = None
) -> Path:
    """Check, without reading it, that ``path`` is a regular file within ``limit`` bytes.

    For readers that must open the file themselves (ezdxf detects a DXF's encoding
    from the file); raises :class:`InputError` like :func:`read_bytes`.
    """
    path = Path(path)
    if "\0" in str(path):
        raise InputError(f"{what} name contains a NUL character", field=field)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise InputError(f"{what} not found: {path}", field=field) from None
    except OSError as exc:
        raise InputError(f"cannot read {what} {path}: {_reason(exc)}", field=field) from None
    _check_stat(info, path, what=what, limit=limit, field=field)
    return path


def _check_stat(
    info: os.stat_result, path: Path, *, what: str, limit: int, field: str | None
) -> None:
    """Refuse anything but a regular file of at most ``limit`` bytes."""
    if stat.S_ISDIR(info.st_mode):
        raise InputError(f"cannot read {what} {path}: it is a directory", field=field)
    if not stat.S_ISREG(info.st_mode):
        raise InputError(
            f"cannot read {what} {path}: not a regular file ({_kind(info.st_mode)})", field=field
        )
    if info.st_size > limit:
        raise InputError(
            f"{what} {path} is {info.st_size / (1 << 20):.1f} MiB; the limit is {_mib(limit)}",
            field=field,
        )


def check_name(name: object, *, field: str = "name", source: str | None = None) -> str:
    """Validate a name that becomes the stem of output files; return it unchanged.

    A name is a non-empty string of at most :data:`MAX_NAME_CHARS` characters
    (:data:`MAX_NAME_BYTES` in UTF-8), not ``.`` or ``..``, not starting with a dot
    (hidden files and this tool's temporaries) or a dash, without path separators,
    characters Windows refuses (``<>:"|?*``), control or format characters
    (NUL, ANSI escapes, bidirectional overrides), and without leading or trailing
    spaces. Dots inside a name are kept as part of it.

    Parameters
    ----------
    name : object
        The value as read (it may not be a string at all).
    field : str
        Field to name in the message.
    source : str, optional
        Where the name came from (a file name), prepended to the field.

    Raises
    ------
    InputError
    """
    where = f"{source}: {field}" if source else field
    if not isinstance(name, str):
        raise InputError(f"must be a string, not {type(name).__name__}", field=where)
    if not name or not name.strip():
        raise InputError("must not be empty", field=where)
    bad = next((c for c in name if _unprintable(c)), None)
    if bad is not None:
        raise InputError(
            f"contains the control or format character U+{ord(bad):04X}; names become file names",
            field=where,
        )
    if name in (".", ".."):
        raise InputError(f"'{name}' is not a file name", field=where)
    if name.startswith((".", "-")):
        raise InputError(f"must not start with '{name[0]}' (it becomes a file name)", field=where)
    if name != name.strip():
        raise InputError("must not start or end with a space", field=where)
    sep = next((c for c in name if c in "/\\" or c in _RESERVED), None)
    if sep is not None:
        raise InputError(f"must not contain '{sep}' (it becomes a file name)", field=where)
    if len(name) > MAX_NAME_CHARS or len(name.encode("utf-8")) > MAX_NAME_BYTES:
        raise InputError(
            f"is {len(name)} characters long; names are at most {MAX_NAME_CHARS} "
            f"({MAX_NAME_BYTES} bytes in UTF-8)",
            field=where,
        )
    return name


def printable(text: str) -> str:
    """``text`` with control and format characters shown as ``\\xhh`` / ``\\uhhhh``.

    For anything echoed to a terminal that came from a file or a path: an ANSI
    escape or a bidirectional override in a file name must not act on the terminal.
    Line feeds are kept (summaries have several lines).
    """
    if not any(_unprintable(c) and c != "\n" for c in text):
        return text
    return "".join(_escape(c) if _unprintable(c) and c != "\n" else c for c in text)


def _escape(c: str) -> str:
    code = ord(c)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def _unprintable(c: str) -> bool:
    # Cc: controls (NUL, ESC, DEL, C1); Cf: format (bidi overrides, zero-width);
    # Zl/Zp: line and paragraph separators; Cs: lone surrogates from undecodable paths.
    return unicodedata.category(c) in ("Cc", "Cf", "Zl", "Zp", "Cs")


def _reason(error: OSError) -> str:
    return " ".join((error.strerror or str(error) or type(error).__name__).split())


def _kind(mode: int) -> str:
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a plain file"
