"""The ``kirigami`` command's process: ``kirigami`` and ``python -m kirigami_cli``."""

import gc

from kirigami_cli.cli import main


def run() -> None:
    """Run the command line, then leave the process quickly.

    When the command is done, every object it made is frozen out of the garbage
    collector's reach: the interpreter's collections at exit then have nothing to
    traverse: 100-200 ms less over numpy, scipy and ezdxf's objects
    (``bench/bench_design.py`` times the bare import with and without it).
    Everything else at exit is as before: outputs are closed before the command
    returns, atexit handlers run, stdout and stderr are flushed, and the exit code
    is the command's. Only the process entry does this; in-process callers
    (tests, scripts) call ``main``.
    """
    try:
        main()
    finally:
        gc.freeze()


if __name__ == "__main__":
    run()
