"""The one error hierarchy of kirigami_cli.

Every error a user can cause derives from :class:`KirigamiError`. The CLI catches
exactly this base class, prints ``str(error)`` as one line and exits with
``error.exit_code``; anything else is a bug and is allowed to show a traceback.

The numerics (``geometry``, ``mechanics``) check their arguments too, but a
violation there is a bug of the caller, not the user's mistake: it raises plain
``ValueError`` or ``TypeError``. User input is validated where it enters (the
readers in ``io`` and the command line) and refused there with an
:class:`InputError`.

Exit codes
----------
2  InputError        the input is malformed or out of range (fix the file / option)
3  DesignError       the input is valid but no working design exists for it
   ConvergenceError  a solver did not converge (retried where a retry can help)
   MethodRefused     an inverse method cannot handle the target (``auto`` moves on)
4  OutputError       the output could not be written (permissions, disk)
"""

from __future__ import annotations


class KirigamiError(Exception):
    """Base class of all user-facing errors.

    Parameters
    ----------
    message : str
        One line saying what is wrong.
    field : str, optional
        Dotted path of the offending input field (``"sheet.thickness"``,
        ``"backbone.segments[1].radius"``); prefixed to the message.
    """

    exit_code = 1

    def __init__(self, message: str, field: str | None = None):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


class InputError(KirigamiError):
    """The input (target file, DXF, command-line option) is malformed or out of range."""

    exit_code = 2


class DesignError(KirigamiError):
    """The input is valid but cannot be turned into a working design."""

    exit_code = 3


class ConvergenceError(DesignError):
    """A solver stopped without converging (the energy model's equilibrium, a fit).

    The only failure the retry paths catch: the forward model's continuation
    retries a failed strain step in smaller sub-steps, the ``optimize`` method
    scores an unsolvable trial as a poor one, ``auto`` moves on to the next
    method. When no retry recovers it, the user sees it as a :class:`DesignError`
    (exit code 3, one line).
    """


class MethodRefused(DesignError):
    """An inverse method cannot handle this target (its mapping does not exist for it).

    ``--method auto`` records the reason and moves on to the next method; asked
    for directly, the method's refusal is a :class:`DesignError` like any other.
    """


class OutputError(KirigamiError):
    """An output file could not be written."""

    exit_code = 4
