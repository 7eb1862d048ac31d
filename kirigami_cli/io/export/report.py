"""Deterministic JSON for design reports.

The same report always gives the same bytes: keys sorted, 2-space indent,
floats rounded to :data:`SIGNIFICANT_DIGITS` significant digits (so that
last-bit noise of a floating-point computation does not change the file),
``-0.0`` written as ``0.0``, UTF-8 text (non-ASCII kept as is) and a trailing
newline. NaN and infinities are refused: a NaN in a report is a bug upstream.
"""

from __future__ import annotations

import hashlib
import json
import math
import pathlib
from collections.abc import Mapping
from typing import Any

import numpy as np

#: Significant digits kept of every float.
SIGNIFICANT_DIGITS = 12


def _float(value: float, where: str, digits: int) -> float:
    if not math.isfinite(value):
        raise ValueError(f"report value at {where} is {value!r}; refusing to write NaN/inf")
    return float(f"{value:.{digits}g}") + 0.0


def _convert(obj: Any, where: str, digits: int) -> Any:
    """Recursively turn ``obj`` into plain JSON types (dict/list/str/int/float/bool/None)."""
    if obj is None or isinstance(obj, str | bool):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return _float(float(obj), where, digits)
    if isinstance(obj, np.str_):
        return str(obj)
    if isinstance(obj, pathlib.PurePath):
        return obj.as_posix()
    if isinstance(obj, np.ndarray):
        return _convert(obj.tolist(), where, digits)
    if isinstance(obj, Mapping):
        out = {}
        for key, value in obj.items():
            if not isinstance(key, str):
                raise TypeError(f"report key {key!r} at {where} is not a string")
            out[str(key)] = _convert(value, f"{where}.{key}", digits)
        return out
    if isinstance(obj, list | tuple):
        return [_convert(v, f"{where}[{i}]", digits) for i, v in enumerate(obj)]
    raise TypeError(f"report value at {where} has unsupported type {type(obj).__name__}")


def report_json(report: Mapping[str, Any], *, significant_digits: int = SIGNIFICANT_DIGITS) -> str:
    """Serialise a report dict as deterministic JSON.

    Parameters
    ----------
    report : Mapping
        String keys; values may be nested mappings, lists, tuples, numpy arrays,
        numpy scalars, Python scalars, paths (written as POSIX strings) or None.
    significant_digits : int
        Significant digits kept of every float (1-17).

    Returns
    -------
    str
        JSON text with sorted keys, indent 2 and a trailing newline.

    Raises
    ------
    ValueError
        If any value is NaN or infinite (the message names where).
    TypeError
        On a non-string key or an unsupported value type.
    """
    if not isinstance(report, Mapping):
        raise TypeError(f"a report must be a mapping, got {type(report).__name__}")
    if isinstance(significant_digits, bool) or not 1 <= int(significant_digits) <= 17:
        raise ValueError(f"significant_digits must be 1..17, got {significant_digits!r}")
    plain = _convert(report, "$", int(significant_digits))
    text = json.dumps(plain, sort_keys=True, indent=2, ensure_ascii=False, allow_nan=False)
    return text + "\n"


def checksums(files: Mapping[pathlib.Path, str | bytes]) -> dict[str, str]:
    """``{file name: "sha256:<hex>"}`` of rendered files, for a report that lists them.

    A report written last with its siblings' checksums tells a complete set of
    outputs from one that an interrupted or concurrent run left mixed.
    """
    out = {}
    for path, content in files.items():
        data = content.encode("utf-8") if isinstance(content, str) else bytes(content)
        out[pathlib.Path(path).name] = "sha256:" + hashlib.sha256(data).hexdigest()
    return out


def report_listing(report: Mapping[str, Any], files: Mapping[pathlib.Path, str | bytes]) -> str:
    """:func:`report_json` of ``report`` with ``outputs``, the :func:`checksums` of
    ``files``: the report rendered last, listing its siblings, so that a mixed set
    of outputs is detectable."""
    return report_json(dict(report, outputs=checksums(files)))
