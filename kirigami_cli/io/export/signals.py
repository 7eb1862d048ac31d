"""Hold SIGINT, SIGTERM and SIGHUP while a set of output files is written.

Blocking the signals with ``pthread_sigmask`` is not enough in Python: a
signal that arrived just before the block has already tripped the interpreter,
which then raises ``KeyboardInterrupt`` at some later bytecode, inside the code
that was meant to be protected. So :class:`SignalGuard` replaces the handlers
for its duration by one that only records the signal. The writer asks
:meth:`SignalGuard.interrupted` where stopping is safe (between temporary
files); on leaving, the original handlers are restored and the first recorded
signal is delivered to its original handler (``KeyboardInterrupt`` for SIGINT,
the CLI's ``Terminated`` for SIGTERM/SIGHUP, or the default action: the process
ends).
"""

from __future__ import annotations

import os
import signal
import threading
from types import FrameType, TracebackType
from typing import Any

#: Signals a guard records instead of acting on.
GUARDED = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


class Interrupted(BaseException):
    """Raised inside a guard where a recorded signal makes the writer stop early."""


class SignalGuard:
    """Context manager that defers the guarded signals until it is left.

    Outside the main thread (where Python runs no signal handlers) it does nothing.
    """

    def __init__(self) -> None:
        self.pending: list[int] = []
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> SignalGuard:
        if threading.current_thread() is threading.main_thread():
            for signum in GUARDED:
                current = signal.getsignal(signum)
                if current in (signal.SIG_IGN, None):
                    continue  # ignored (nohup) or not set from Python: leave it
                self._previous[signum] = signal.signal(signum, self._record)
        return self

    def _record(self, signum: int, frame: FrameType | None) -> None:
        self.pending.append(signum)

    def interrupted(self) -> None:
        """Raise :class:`Interrupted` if a guarded signal has arrived."""
        if self.pending:
            raise Interrupted(self.pending[0])

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> bool:
        previous, self._previous = self._previous, {}
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if self.pending:
            signum = self.pending[0]
            handler = previous.get(signum, signal.SIG_DFL)
            if callable(handler):
                handler(signum, None)  # raises KeyboardInterrupt / Terminated
            elif handler == signal.SIG_DFL:
                os.kill(os.getpid(), signum)  # the default action: end the process
        # an Interrupted that the signal's own handler did not replace is swallowed
        return isinstance(error, Interrupted)
