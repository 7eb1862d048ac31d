"""Progress of slow work, for whoever is watching: one hook, silent by default.

The numerics call :func:`report` at milestones (a continuation step of the 3D
model, a forward solve of ``optimize``); nothing happens unless a caller has
installed a listener with :func:`listening` (the command line does, on a
terminal). The hook carries text only: no file, no terminal, no click here.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

__all__ = ["listening", "report"]

_listeners: list[Callable[[str], None]] = []


def report(line: str) -> None:
    """Tell the current listener, if any, where the work stands (one short line)."""
    if _listeners:
        _listeners[-1](line)


@contextlib.contextmanager
def listening(listener: Callable[[str], None]) -> Iterator[None]:
    """Send :func:`report` lines to ``listener`` while the block runs."""
    _listeners.append(listener)
    try:
        yield
    finally:
        _listeners.pop()
