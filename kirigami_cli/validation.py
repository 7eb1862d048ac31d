"""The one validator of user input: numbers, integers and choices.

Every value a user gives (a target file's keys, a design report's numbers, a
command-line option, a keyword of the library's entry points) is checked here,
and every refusal reads the same way, ``FIELD: must be > 0, not -1``: an
:class:`~kirigami_cli.errors.InputError` whose field names what was given
(``sheet.thickness``, ``kerf``; the command line renames a library parameter to
its option, ``--kerf``).

The numerics' own sanity checks of their arguments (:mod:`kirigami_cli.mechanics`)
are not user input and raise plain :class:`ValueError`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any

from kirigami_cli.errors import InputError


def kind(value: Any) -> str:
    """How a message names the type of a value given where another was expected."""
    return {dict: "a table", list: "an array", str: "a string", bool: "a boolean"}.get(
        type(value), type(value).__name__
    )


def _is_real(value: Any) -> bool:
    # numbers.Real takes int, float and numpy's scalars; a bool is not a number here
    # (numpy's bool_ is not a numbers.Real at all).
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_number(
    value: Any,
    name: str,
    *,
    positive: bool = True,
    lo: float | None = None,
    hi: float | None = None,
    integer: bool = False,
) -> Any:
    """Validate one number from user input; return it as float (or int).

    Parameters
    ----------
    value
        What was given.
    name : str
        The field the message names (``"sheet.thickness"``, ``"kerf"``).
    positive : bool
        Refuse 0 and below.
    lo, hi : float, optional
        Inclusive bounds.
    integer : bool
        Refuse a fractional value (a whole float such as ``4.0`` is taken) and
        return an int.

    Raises
    ------
    InputError
        Naming ``name``, in the order: not a number, not finite, not whole,
        not > 0, below ``lo``, above ``hi``.
    """
    if not _is_real(value):
        raise InputError(f"must be a number, not {kind(value)}", field=name)
    if not math.isfinite(value):
        raise InputError(f"must be finite, not {value}", field=name)
    if integer and (value != int(value)):
        raise InputError(f"must be a whole number, not {value}", field=name)
    if positive and not value > 0:
        raise InputError(f"must be > 0, not {value:g}", field=name)
    if lo is not None and value < lo:
        raise InputError(f"must be >= {lo:g}, not {value:g}", field=name)
    if hi is not None and value > hi:
        raise InputError(f"must be <= {hi:g}, not {value:g}", field=name)
    return int(value) if integer else float(value)


def check_optional(value: Any, name: str, **bounds: Any) -> Any:
    """:func:`check_number` of a value that may be absent: None passes as None."""
    return None if value is None else check_number(value, name, **bounds)


def check_integer(
    value: Any, name: str, *, lo: int | None = None, hi: int | None = None, even: bool = False
) -> int:
    """Validate a count given by a program (a keyword, not a file): an int, not a float.

    Unlike ``check_number(..., integer=True)``, which takes the ``4.0`` a TOML
    file or a command line may hold, a float is refused here: a caller passing
    one has made a mistake worth hearing about.

    Raises
    ------
    InputError
        Naming ``name``: not an integer, below ``lo``, above ``hi``, or odd
        where ``even``.
    """
    if not isinstance(value, numbers.Integral) or isinstance(value, bool):
        given = repr(value) if _is_real(value) else kind(value)
        raise InputError(f"must be an integer, not {given}", field=name)
    count = int(value)
    if lo is not None and count < lo:
        raise InputError(f"must be >= {lo}, not {count}", field=name)
    if hi is not None and count > hi:
        raise InputError(f"must be <= {hi}, not {count}", field=name)
    if even and count % 2:
        raise InputError(f"must be even, not {count}", field=name)
    return count


def check_choice(value: Any, name: str, choices: Iterable[str]) -> str:
    """Validate a keyword that must be one of ``choices``; return it.

    Raises
    ------
    InputError
        ``NAME: must be one of a, b, not 'c'``.
    """
    allowed = tuple(choices)
    if not isinstance(value, str) or value not in allowed:
        raise InputError(f"must be one of {', '.join(allowed)}, not {value!r}", field=name)
    return value


def check_end_ribbon_width(
    end_width: float | None, ribbon_width: float | None, field: str
) -> float | None:
    """``end_width`` (mm; None: a constant pitch), refused if wider than the
    ``ribbon_width`` (mm; None: not known yet, from a ``ribbon_count``) the ends
    narrow from."""
    if end_width is not None and ribbon_width is not None and end_width > ribbon_width:
        raise InputError(
            f"{end_width:g} mm is wider than the ribbons ({ribbon_width:.4g} mm): the "
            "graded ends narrow towards the ends",
            field=field,
        )
    return end_width
