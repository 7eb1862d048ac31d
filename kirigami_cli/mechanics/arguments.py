"""Argument checks of the mechanics.

The closed-form ribbon functions (:mod:`~kirigami_cli.mechanics.elastica`,
:mod:`~kirigami_cli.mechanics.ribbon_energy`) take numpy arrays and broadcast
their arguments: :func:`real`, :func:`check_m` and :func:`positive` turn one
argument into a float array (a numpy float for a Python scalar) and refuse what
is outside its documented range. The forward model
(:mod:`~kirigami_cli.mechanics.forward`) takes scalars and names:
:func:`check_choice`, :func:`check_positive_number`, :func:`check_poisson`,
:func:`check_count` and :func:`check_strain` check those.

A violation is a bug of the caller, not a mistake of the user: user input is
validated where it enters (the readers in ``kirigami_cli.io`` and the command
line), so the checks here raise plain ``ValueError`` (``TypeError`` for something
that is not a number), never a :class:`kirigami_cli.errors.KirigamiError`, and
the CLI shows a traceback to report.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

#: What the checks return: a float array, or a numpy float for a scalar argument.
Real = np.ndarray | np.float64


def real(x: Any, name: str) -> Real:
    """``x`` as a float array (a numpy float for a Python scalar).

    Raises
    ------
    TypeError
        If ``x`` is not a number or an array of numbers.
    ValueError
        If any element is NaN or infinite.
    """
    if isinstance(x, float | int):
        # scalars are the common case in loops; numpy's checks cost microseconds
        if not math.isfinite(x):
            raise ValueError(f"{name} must be finite (got NaN or infinity)")
        return np.float64(x)
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real number or an array of real numbers") from exc
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite (got NaN or infinity)")
    return a


def first_bad(a: Real, bad: Any) -> float:
    """The first element of ``a`` (broadcast to ``bad``) where ``bad`` is True."""
    return float(np.broadcast_to(a, bad.shape)[bad].flat[0])


def check_m(m: Any) -> Real:
    """The elliptic parameter, ``0 <= m < 1`` (``ValueError`` otherwise)."""
    a = real(m, "m")
    if a.ndim == 0 and 0.0 <= a < 1.0:
        return a
    bad = (a < 0.0) | (a >= 1.0)
    if np.any(bad):
        raise ValueError(
            f"elliptic parameter m must satisfy 0 <= m < 1 (got {first_bad(a, bad)!r})"
        )
    return a


def positive(x: Any, name: str) -> Real:
    """A positive argument, e.g. a length in mm (``ValueError`` if ``<= 0``)."""
    a = real(x, name)
    if a.ndim == 0 and a > 0.0:
        return a
    bad = a <= 0.0
    if np.any(bad):
        raise ValueError(f"{name} must be positive (got {first_bad(a, bad)!r})")
    return a


def as_output(a: Any) -> Any:
    """0-d arrays become numpy floats; anything else is returned unchanged."""
    a = np.asarray(a)
    return a[()] if a.ndim == 0 else a


# --------------------------------------------------------------------------
# scalar arguments of the forward model
# --------------------------------------------------------------------------


def _is_real(value: Any) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def check_choice(value: Any, choices: tuple[str, ...], what: str) -> None:
    """``value`` is one of ``choices`` (``ValueError`` naming them otherwise)."""
    if value not in choices:
        raise ValueError(f"unknown {what} {value!r}; use {' or '.join(map(repr, choices))}")


def check_positive_number(value: Any, name: str) -> None:
    """``value`` is a finite real number > 0 (not a bool)."""
    if not (_is_real(value) and math.isfinite(value) and value > 0.0):
        raise ValueError(f"{name} must be a positive number (got {value!r})")


def check_poisson(value: Any) -> None:
    """Poisson's ratio ``nu`` satisfies ``-1 < nu < 0.5``."""
    if not (_is_real(value) and -1.0 < value < 0.5):
        raise ValueError(f"poisson must satisfy -1 < nu < 0.5 (got {value!r})")


def check_count(value: Any, lo: int, hi: int, name: str) -> None:
    """``value`` is an integer (not a bool) in ``lo..hi``."""
    if not (
        isinstance(value, numbers.Integral)
        and not isinstance(value, bool)
        and lo <= int(value) <= hi
    ):
        raise ValueError(f"{name} must be an integer in {lo}..{hi} (got {value!r})")


def check_strain(strain: Any) -> float:
    """``strain`` as a float, finite and >= 0.

    Raises
    ------
    TypeError
        If it is not a number.
    ValueError
        If it is negative, NaN or infinite.
    """
    try:
        value = float(strain)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"strain must be a number (got {strain!r})") from exc
    if not (math.isfinite(value) and value >= 0.0):
        raise ValueError(f"strain must be finite and >= 0 (got {strain!r})")
    return value
