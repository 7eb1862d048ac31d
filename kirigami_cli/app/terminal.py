"""The command's dealings with its terminal: signals that end it cleanly, and
progress lines on stderr.

No click here: the CLI (:mod:`kirigami_cli.cli`) installs the handlers around a
command and shows progress while one runs.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from contextlib import contextmanager
from typing import Any

from kirigami_cli import progress
from kirigami_cli.io.inputs import printable

__all__ = ["Terminated", "handle_termination", "progress_lines", "restore_handlers"]


class Terminated(BaseException):
    """Raised by the SIGTERM/SIGHUP handler, so cleanup runs as for Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame):
    raise Terminated(signum)


def handle_termination() -> dict:
    """Turn SIGTERM and SIGHUP into :class:`Terminated` (unless they are ignored, as
    under nohup), so an output set being written is finished or rolled back.

    Returns the previous handlers, for :func:`restore_handlers`.
    """
    previous: dict[int, Any] = {}
    if threading.current_thread() is not threading.main_thread():
        return previous  # only the main thread may set handlers
    for name in ("SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is not None and signal.getsignal(signum) == signal.SIG_DFL:
            previous[signum] = signal.signal(signum, _raise_terminated)
    return previous


def restore_handlers(previous: dict) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, handler)


@contextmanager
def progress_lines(quiet: bool, stream=None, clock=time.monotonic):
    """While the block runs, show the work's progress lines on stderr, each over
    the last, at most five a second; only on a terminal and never with -q (a log
    or a pipe gets none), and the line is wiped before anything else is printed."""
    stream = sys.stderr if stream is None else stream
    if quiet or not stream.isatty():
        yield
        return
    last = [-math.inf]
    shown = [False]

    def show(line: str) -> None:
        now = clock()
        if now - last[0] >= 0.2:
            last[0] = now
            stream.write(f"\r\x1b[K{printable(line)[:120]}")
            stream.flush()
            shown[0] = True

    try:
        with progress.listening(show):
            yield
    finally:
        if shown[0]:
            stream.write("\r\x1b[K")
            stream.flush()
