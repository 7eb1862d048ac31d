"""Turn any DXF drawing into flat pieces in mm: load, units, blocks, curves.

The first half of reading a sheet (:mod:`kirigami_cli.io.dxf_import` is the second):

* :func:`load_document` reads DXF text, bytes or a file within the size limit;
  a file that is empty, truncated or not a DXF at all is one :class:`InputError`;
* :func:`resolve_units` says what a drawing unit is: ``$INSUNITS`` (0 or
  missing: taken as mm), or the units the caller gives instead;
* :func:`flatten` returns every LINE, LWPOLYLINE, POLYLINE, ARC, CIRCLE,
  ELLIPSE and SPLINE of model space -- block references (INSERT, MINSERT)
  exploded recursively, at most :data:`MAX_BLOCK_DEPTH` deep -- as a
  :class:`Piece`: its points in mm, curves flattened to within
  :data:`FLATTEN_TOL`. A coordinate that is not finite, or farther than
  :data:`MAX_COORD` from the origin, is refused naming the entity. What ezdxf
  logs about damaged files is collected (:func:`ezdxf_messages`), not printed.
"""

from __future__ import annotations

import io
import logging
import math
import os
import struct
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kirigami_cli.errors import InputError
from kirigami_cli.io.inputs import check_regular_file, printable
from kirigami_cli.limits import MAX_BLOCK_DEPTH, MAX_COORD, MAX_DXF_BYTES, MAX_ENTITIES
from kirigami_cli.tolerances import FLATTEN_TOL, JOIN_TOL_DXF

#: ``$INSUNITS`` code: (name, mm per drawing unit).
INSUNITS = {
    1: ("in", 25.4),
    2: ("ft", 304.8),
    3: ("mi", 1_609_344.0),
    4: ("mm", 1.0),
    5: ("cm", 10.0),
    6: ("m", 1000.0),
    7: ("km", 1e6),
    8: ("microinch", 25.4e-6),
    9: ("mil", 25.4e-3),
    10: ("yd", 914.4),
    11: ("angstrom", 1e-7),
    12: ("nm", 1e-6),
    13: ("um", 1e-3),
    14: ("dm", 100.0),
    15: ("dam", 1e4),
    16: ("hm", 1e5),
    17: ("Gm", 1e12),
    18: ("AU", 1.495978707e14),
    19: ("light year", 9.46e18),
    20: ("parsec", 3.09e19),
    21: ("US survey ft", 1200.0 / 3937.0 * 1000.0),
    22: ("US survey in", 100.0 / 3937.0 * 1000.0),
    23: ("US survey yd", 3600.0 / 3937.0 * 1000.0),
    24: ("US survey mi", 6336000.0 / 3937.0 * 1000.0),
}

#: Units a caller may give instead of ``$INSUNITS``: name -> code.
UNIT_NAMES = {"mm": 4, "cm": 5, "dm": 14, "m": 6, "um": 13, "in": 1, "ft": 2, "yd": 10, "mil": 9}


@dataclass(frozen=True)
class DxfUnits:
    """The length unit a DXF was read in.

    Attributes
    ----------
    insunits : int or None
        ``$INSUNITS`` as the file has it (0: unset; None: not an integer).
    name : str
        Unit the coordinates were read in (``"mm"``, ``"m"``, ``"in"``).
    mm_per_unit : float
        mm per drawing unit.
    given : str or None
        The unit name given by the caller in place of ``$INSUNITS``.
    """

    insunits: int | None
    name: str
    mm_per_unit: float
    given: str | None = None

    @property
    def unset(self) -> bool:
        """The file gives no units (``$INSUNITS`` 0 or missing): taken as mm."""
        return self.insunits == 0

    @property
    def known(self) -> bool:
        """``$INSUNITS`` is a unit code (or unset); False for anything else."""
        return self.insunits == 0 or self.insunits in INSUNITS

    def describe(self) -> str:
        """``"mm ($INSUNITS 4)"``: the unit and where it came from."""
        if self.given is not None:
            return f"{self.name} (given instead of the file's {_code_text(self.insunits)})"
        if self.unset:
            return "mm ($INSUNITS 0: no units, taken as mm)"
        if not self.known:
            return f"mm ({_code_text(self.insunits)}: not a unit code, taken as mm)"
        return f"{self.name} ($INSUNITS {self.insunits})"

    def as_dict(self) -> dict:
        """JSON-ready: ``insunits``, ``name``, ``mm_per_unit``, ``unset``, ``given``."""
        return {
            "insunits": self.insunits,
            "name": self.name,
            "mm_per_unit": self.mm_per_unit,
            "unset": self.unset,
            "given": self.given,
        }


def _code_text(code: int | None) -> str:
    if code is None:
        return "$INSUNITS (not an integer)"
    if code == 0:
        return "$INSUNITS 0 (no units)"
    return f"$INSUNITS {code}" + (f" ({INSUNITS[code][0]})" if code in INSUNITS else "")


def resolve_units(header_value, given: str | None = None) -> DxfUnits:
    """The drawing unit from ``$INSUNITS`` (``header_value``), or ``given`` instead.

    Parameters
    ----------
    header_value : object
        ``$INSUNITS`` as read (None when missing).
    given : str, optional
        A name of :data:`UNIT_NAMES` (case-insensitive) that replaces ``$INSUNITS``.

    Raises
    ------
    InputError
        ``given`` is not a known unit name.
    """
    try:
        code = int(header_value) if header_value is not None else 0
    except (TypeError, ValueError, OverflowError):
        code = None
    if given is not None:
        key = str(given).strip().lower().replace("µ", "u")
        if key not in UNIT_NAMES:
            raise InputError(
                f"unknown DXF units '{printable(str(given))}' (known: {', '.join(UNIT_NAMES)})",
                field="units",
            )
        name, scale = INSUNITS[UNIT_NAMES[key]]
        return DxfUnits(code, name, scale, given=key)
    name, scale = (INSUNITS.get(code) if code is not None else None) or ("mm", 1.0)
    return DxfUnits(code, name, scale)


class Piece:
    """One flattened entity or chain: points (mm), whether closed, a label, its parts."""

    __slots__ = ("points", "closed", "label", "parts")

    def __init__(self, points: np.ndarray, closed: bool, label: str, parts: tuple = ()):
        self.points = points
        self.closed = closed
        self.label = label
        self.parts = parts


# -- loading ------------------------------------------------------------------------


class _Collect(logging.Handler):
    def __init__(self):
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.messages.append(" ".join(record.getMessage().split()))
        except Exception:  # a malformed log call must not break reading
            self.messages.append(str(record.msg))


@contextmanager
def ezdxf_messages():
    """Collect what ezdxf logs (WARNING and up) instead of letting it reach stderr.

    ezdxf logs what it repairs in a damaged file; uncaught, Python prints those
    lines on stderr around the one line of a message. Yields the list of messages.
    """
    logger = logging.getLogger("ezdxf")
    handler, propagate = _Collect(), logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield handler.messages
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


def load_document(text_or_path):
    """Parse DXF text, bytes or the file at a path.

    Returns
    -------
    (ezdxf.document.Drawing, str)
        The document and what to call it in messages (the path, or "the DXF text").

    Raises
    ------
    InputError
        Empty, too large, unreadable, not a DXF or cut short.
    """
    import ezdxf

    if isinstance(text_or_path, bytes | bytearray):
        _check_text_size(len(text_or_path))
        text_or_path = bytes(text_or_path).decode("utf-8", errors="replace")
        is_text = True
    elif isinstance(text_or_path, str):
        is_text = "\n" in text_or_path or "SECTION" in text_or_path or not text_or_path.strip()
    elif isinstance(text_or_path, os.PathLike):
        is_text = False
    else:
        raise InputError(
            f"cannot read DXF: expected DXF text or a path, not {type(text_or_path).__name__}"
        )
    if is_text:
        _check_text_size(len(text_or_path))
        if not text_or_path.strip():
            raise InputError("cannot read DXF: the DXF text is empty")
        where = "the DXF text"
    else:
        path = Path(os.fspath(text_or_path))
        where = printable(str(path))
        try:
            check_regular_file(path, what="DXF file", limit=MAX_DXF_BYTES)
        except InputError as exc:
            message = exc.message
            if message.startswith("DXF file not found"):
                message = f"cannot read DXF file {where}: no such file"
            elif not message.startswith("cannot read DXF"):
                message = f"cannot read DXF: {message}"
            raise InputError(message) from None
        try:
            empty = path.stat().st_size == 0
        except OSError:
            empty = False  # ezdxf says what is wrong
        if empty:
            raise InputError(f"cannot read DXF file {where}: the file is empty")
    try:
        if is_text:
            return ezdxf.read(io.StringIO(text_or_path)), where
        return ezdxf.readfile(str(path)), where
    except OSError as exc:
        if exc.errno is not None:  # a real I/O error, not ezdxf's "is not a DXF file"
            reason = " ".join((exc.strerror or type(exc).__name__).split())
            raise InputError(f"cannot read DXF file {where}: {reason}") from None
        raise _not_a_dxf(where, "no DXF sections found") from None
    except (StopIteration, EOFError, IndexError, struct.error):
        raise _not_a_dxf(where, "it ends early") from None
    except OverflowError:
        raise _not_a_dxf(where, "a number out of range") from None
    except UnicodeError:
        raise _not_a_dxf(where, "it has undecodable text") from None
    except (ezdxf.DXFError, KeyError, ValueError, TypeError, AttributeError) as exc:
        # ezdxf raises these from deep inside its parser on damaged files.
        raise _not_a_dxf(where, str(exc) or type(exc).__name__) from None


def _check_text_size(size: int) -> None:
    if size > MAX_DXF_BYTES:
        raise InputError(
            f"cannot read DXF: the DXF text is {size / (1 << 20):.1f} MiB; "
            f"the limit is {MAX_DXF_BYTES / (1 << 20):g} MiB"
        )


def _not_a_dxf(where: str, detail: str) -> InputError:
    detail = printable(" ".join(detail.removeprefix("DXFStructureError: ").split()))
    if len(detail) > 100:
        detail = detail[:97] + "..."
    name = "text" if where == "the DXF text" else f"file {where}"
    return InputError(f"cannot read DXF {name}: not a valid or complete DXF file ({detail})")


# -- entities -----------------------------------------------------------------------

# What ezdxf raises from deep inside on damaged entities and blocks.
_EZDXF_FAILURES = (ArithmeticError, AttributeError, LookupError, TypeError, ValueError)


def _label(entity, block: str | None = None, insert: str | None = None) -> str:
    source = entity
    while getattr(source, "source_of_copy", None) is not None:
        source = source.source_of_copy
    handle = source.dxf.get("handle", None)
    label = f"{entity.dxftype()} #{handle}" if handle else entity.dxftype()
    if block is not None:
        label += f" of block '{printable(block)}'" + (f" (INSERT #{insert})" if insert else "")
    return label


def _entities(layout, units: DxfUnits, counter: list[int], stack=(), top=None):
    """Yield (entity, label) of ``layout`` with block references exploded recursively.

    ``stack`` holds the names of the blocks being exploded, ``top`` the handle of
    the INSERT in model space they come from; ``counter[0]`` counts entities.
    """
    from ezdxf import DXFError

    for e in _pull(layout):
        counter[0] += 1
        if counter[0] > MAX_ENTITIES:
            raise InputError(
                f"the DXF has more than {MAX_ENTITIES:,} entities, counting each copy "
                "a block reference makes"
            )
        if e.dxftype() != "INSERT":
            yield e, _label(e, stack[-1] if stack else None, top)
            continue
        where = _label(e, stack[-1] if stack else None, top)
        inserts, name = _explode_plan(e, where, units, stack)
        handle = e.dxf.get("handle", None) if not stack else top
        try:
            for ins in inserts:
                counter[0] += 1
                children = ins.virtual_entities()
                yield from _entities(children, units, counter, (*stack, name), handle)
        except RecursionError:  # ezdxf recurses itself into sheared nested inserts
            raise InputError(
                f"blocks are nested too deep at {where} (block '{printable(name)}')"
            ) from None
        except (DXFError, *_EZDXF_FAILURES) as exc:
            reason = printable(" ".join(str(exc).split())) or type(exc).__name__
            raise InputError(f"cannot explode {where}: {reason[:100]}") from None


def _pull(layout):
    """Iterate ``layout``; numpy errors while ezdxf makes each entity raise, not warn.

    Exploding a block transforms its entities as they are pulled: an overflow there
    becomes a FloatingPointError (an InputError for the INSERT), not a RuntimeWarning.
    """
    entities = iter(layout)
    while True:
        with np.errstate(over="raise", invalid="raise", divide="raise"):
            e = next(entities, None)
        if e is None:
            return
        yield e


def _explode_plan(e, where: str, units: DxfUnits, stack: tuple[str, ...]):
    """The INSERTs that block reference ``e`` stands for (several for a MINSERT), its block.

    Raises
    ------
    InputError
        No or an undefined block, a block inserting itself, nesting deeper than
        :data:`MAX_BLOCK_DEPTH`, too many copies, a non-finite insert point or scale.
    """
    from ezdxf import DXFError

    name = e.dxf.get("name", None)
    if not isinstance(name, str) or not name:
        raise InputError(f"{where} names no block")
    if name in stack:
        chain = " -> ".join(printable(n) for n in (*stack, name))
        raise InputError(f"block '{printable(name)}' inserts itself ({chain}, at {where})")
    if len(stack) >= MAX_BLOCK_DEPTH:
        raise InputError(
            f"blocks are nested more than {MAX_BLOCK_DEPTH} deep (at {where}, block "
            f"'{printable(name)}'); explode them in the CAD program"
        )
    try:
        block = e.block()
    except (DXFError, TypeError, ValueError):
        block = None
    if block is None:
        raise InputError(
            f"{where} inserts block '{printable(name)}', which the DXF does not define"
        )
    _check_values(e, where, units)
    try:
        rows, cols = int(e.dxf.get("row_count", 1)), int(e.dxf.get("column_count", 1))
        multi = e.mcount > 1
    except (TypeError, ValueError, OverflowError):
        raise InputError(f"{where} has row and column counts that are not numbers") from None
    if not multi:
        return (e,), name
    if rows * cols > MAX_ENTITIES:
        raise InputError(f"{where} makes {rows * cols:,} copies of block '{printable(name)}'")
    return e.multi_insert(), name


def _check_coordinates(
    values: np.ndarray, label: str, units: DxfUnits, what: str = "coordinate"
) -> None:
    """Refuse non-finite coordinates and those beyond :data:`MAX_COORD` (``values`` in units)."""
    if not np.all(np.isfinite(values)):
        bad = float(values[~np.isfinite(values)].flat[0])
        raise InputError(f"{label} has a coordinate that is not a finite number ({bad})")
    limit = MAX_COORD / units.mm_per_unit
    if values.size and np.max(np.abs(values)) > limit:
        worst = float(values.flat[np.argmax(np.abs(values))])
        where = f"{worst:.6g} mm"
        if units.name != "mm":
            where = f"{worst:.6g} {units.name} ({worst * units.mm_per_unit:.6g} mm)"
        hint = ""
        if units.name != "mm":
            hint = f"; if the drawing is not in {units.name}, give its units"
        raise InputError(
            f"{label} has the {what} {where}, beyond the {MAX_COORD:g} mm this reader accepts{hint}"
        )


def _numbers(e):
    """(what, value) of the numbers that define entity ``e``'s geometry."""
    from ezdxf.math import Vec2, Vec3

    for key, value in e.dxf.all_existing_dxf_attribs().items():
        if isinstance(value, Vec3 | Vec2):
            yield from (("coordinate", v) for v in value)
        elif isinstance(value, float):
            yield key, value
    kind = e.dxftype()
    if kind == "LWPOLYLINE":
        for x, y, b in e.get_points("xyb"):
            yield from (("coordinate", x), ("coordinate", y), ("bulge", b))
    elif kind == "POLYLINE":
        for v in e.vertices:
            yield from (("coordinate", c) for c in v.dxf.location)
            yield "bulge", v.dxf.get("bulge", 0.0)
    elif kind == "SPLINE":
        for points in (e.control_points, e.fit_points):
            yield from (("coordinate", float(c)) for c in np.ravel(points))
        yield from (("knot", float(k)) for k in e.knots)
        yield from (("weight", float(w)) for w in e.weights)


def _check_values(e, label: str, units: DxfUnits) -> None:
    """Refuse an entity with an infinite or NaN number, or a coordinate or radius too far."""
    limit = MAX_COORD / units.mm_per_unit
    for what, value in _numbers(e):
        if not math.isfinite(value):
            article = "an" if what[0] in "aeiou" else "a"
            raise InputError(f"{label} has {article} {what} that is not a finite number ({value})")
        if what in ("coordinate", "radius") and abs(value) > limit:
            _check_coordinates(np.array([value]), label, units, what)


def flatten(doc, units: DxfUnits) -> list[Piece]:
    """Every line and curve of model space as a :class:`Piece` in mm.

    Raises
    ------
    InputError
        A coordinate that is not finite or beyond :data:`MAX_COORD`, blocks nested
        deeper than :data:`MAX_BLOCK_DEPTH` or inserting themselves, a reference to
        a missing block, more than :data:`MAX_ENTITIES` entities.
    """
    from ezdxf import path as dxfpath

    scale = units.mm_per_unit
    limit = MAX_COORD / scale
    out = []
    for e, label in _entities(doc.modelspace(), units, [0]):
        kind = e.dxftype()
        if kind == "LINE":
            start, end = e.dxf.start, e.dxf.end
            xy = (start.x, start.y, end.x, end.y)
            if not all(abs(v) <= limit for v in xy):  # also False for NaN
                _check_coordinates(np.array(xy), label, units)
            out.append(Piece(np.array([xy[:2], xy[2:]]) * scale, False, label))
            continue
        elif kind in ("LWPOLYLINE", "POLYLINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE"):
            if kind == "POLYLINE" and (e.is_polygon_mesh or e.is_poly_face_mesh):
                continue
            _check_values(e, label, units)
            try:
                # ezdxf computes with numpy: overflow must not print RuntimeWarnings
                with np.errstate(over="raise", invalid="raise", divide="raise"):
                    p = dxfpath.make_path(e)
                    # control points bound the curve: check them before flattening,
                    # which would make an astronomical number of points for a huge circle
                    control = np.array([(v.x, v.y) for v in p.control_vertices()], dtype=float)
                    _check_coordinates(control.reshape(-1, 2), label, units)
                    flat = p.flattening(FLATTEN_TOL / scale)
                    pts = np.array([(v.x, v.y) for v in flat], dtype=float).reshape(-1, 2)
            except (TypeError, ValueError, ZeroDivisionError):
                continue
            except (FloatingPointError, OverflowError):
                raise InputError(f"{label} has values too large to draw (it overflows)") from None
            except (IndexError, KeyError, AttributeError, ArithmeticError) as exc:
                raise InputError(
                    f"{label} cannot be drawn: its geometry is degenerate ({type(exc).__name__})"
                ) from None
            if pts.shape[0] < 2:
                continue
            closed = kind in ("CIRCLE",) or bool(getattr(e, "closed", False))
            if kind == "POLYLINE":
                closed = e.is_closed
            if kind == "ELLIPSE":
                closed = math.isclose(
                    (e.dxf.end_param - e.dxf.start_param) % (2 * math.pi), 0.0, abs_tol=1e-9
                )
            if kind == "SPLINE":
                closed = bool(e.closed)
        else:
            continue
        pts = pts * scale
        if pts.shape[0] > 2 and np.hypot(*(pts[0] - pts[-1])) <= JOIN_TOL_DXF:
            closed = True
        if closed and np.hypot(*(pts[0] - pts[-1])) <= JOIN_TOL_DXF:
            pts = pts[:-1]
        out.append(Piece(pts, closed, label))
    return out
