"""Reading and validating target files (TOML).

This is the one place where user input enters: everything is checked here, and
the rest of the package can trust a :class:`Target`. The format is documented in
``docs/target-format.md``.
"""

from __future__ import annotations

import csv
import difflib
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from kirigami_cli.design.target import Sheet, Target
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.curves import Arc, CubicBezier, Curve, Line, Polyline, Segment, chain
from kirigami_cli.io.inputs import check_name, read_text
from kirigami_cli.limits import (
    MAX_CSV_BYTES,
    MAX_SAMPLES,
    MAX_SIZE,
    MAX_SLITS,
    MAX_TARGET_BYTES,
    MAX_THICKNESS,
    MIN_THICKNESS,
)
from kirigami_cli.mechanics.materials import PRESETS, Material
from kirigami_cli.tolerances import (
    CURVE_SAMPLES,
    GEODESIC_END_RTOL,
    GRAPH_RTOL,
    JOIN_TOL,
    SPAN_OVERLAP,
)
from kirigami_cli.validation import check_end_ribbon_width, check_number
from kirigami_cli.validation import kind as _kind

# --------------------------------------------------------------------- helpers


class _Table:
    """A TOML table whose keys are checked: every key must be read or is reported unknown."""

    def __init__(self, data: Any, path: str):
        if not isinstance(data, dict):
            raise InputError(f"must be a table, not {_kind(data)}", field=path or None)
        self.data = data
        self.path = path
        self.used: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = ...) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                strays = [str(k) for k in self.data if k not in _KNOWN_KEYS]
                near = difflib.get_close_matches(key, strays, n=1)
                extra = f" (found unknown key '{near[0]}': misspelt?)" if near else ""
                raise InputError(f"is required but missing{extra}", field=self._name(key))
            return default
        return self.data[key]

    def number(
        self, key: str, default: Any = ..., *, positive=True, lo=None, hi=None, integer=False
    ) -> Any:
        if key not in self.data and default is not ...:
            self.used.add(key)
            return default
        value = self.raw(key)
        return check_number(
            value, self._name(key), positive=positive, lo=lo, hi=hi, integer=integer
        )

    def string(self, key: str, default: Any = ...) -> Any:
        if key not in self.data and default is not ...:
            self.used.add(key)
            return default
        value = self.raw(key)
        if not isinstance(value, str):
            raise InputError(f"must be a string, not {_kind(value)}", field=self._name(key))
        return value

    def table(self, key: str) -> _Table:
        return _Table(self.raw(key), self._name(key))

    def optional_table(self, key: str) -> _Table | None:
        if key not in self.data:
            self.used.add(key)
            return None
        return self.table(key)

    def point(self, key: str) -> tuple[float, float]:
        return check_point(self.raw(key), self._name(key))

    def finish(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            key = unknown[0]
            hint = difflib.get_close_matches(key, sorted(self.used), n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise InputError(f"unknown key{extra}", field=self._name(key))


#: Every key any table of the format uses: a missing key is only blamed on a
#: misspelling among the keys that are none of these.
_KNOWN_KEYS = frozenset(
    [
        "units",
        "name",
        "description",
        "sampling",
        "samples",
        "backbone",
        "boundary",
        "geodesic",
        "sheet",
        "segments",
        "apex_to_chord",
        "type",
        "start",
        "end",
        "center",
        "radius",
        "start_angle",
        "end_angle",
        "points",
        "file",
        "material",
        "thickness",
        "ribbon_width",
        "ribbon_count",
        "cut_width",
        "boundary_width",
        "min_slit_length",
        "end_ribbon_width",
        "youngs_modulus",
        "poisson",
        "allowable_strain",
        "limit_strain",
        "precursor",
        "units",
        "pop",
        "reference",
        "eps_re",
        "source",
        "arrange",
        "layer",
        "strain",
        "turn",
        "knee",
        "bend_radius",
        "angles",
        "bond_radius",
        "bonds",
    ]
)


def check_point(value: Any, name: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise InputError("must be a point [a, b] of two numbers", field=name)
    a, b = (
        check_number(v, f"{name}[{i}]", positive=False, lo=-MAX_SIZE, hi=MAX_SIZE)
        for i, v in enumerate(value)
    )
    return (a, b)


def _points(value: Any, name: str, minimum: int) -> np.ndarray:
    if not isinstance(value, list) or len(value) < minimum:
        raise InputError(f"must be an array of at least {minimum} points [a, b]", field=name)
    return np.array([check_point(p, f"{name}[{i}]") for i, p in enumerate(value)], float)


def _read_csv(path: Path, name: str) -> np.ndarray:
    """Two numeric columns; a header line and '#' comments are skipped."""
    text = read_text(path, what="CSV file", limit=MAX_CSV_BYTES, field=name)
    rows: list[tuple[float, float]] = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        if len(row) < 2:
            raise InputError(f"{path.name} line {lineno}: needs two columns", field=name)
        try:
            a, b = float(row[0]), float(row[1])
        except ValueError:
            if not rows:  # a header line
                continue
            raise InputError(f"{path.name} line {lineno}: not a number", field=name) from None
        if not (math.isfinite(a) and math.isfinite(b)):
            raise InputError(f"{path.name} line {lineno}: not a finite number", field=name)
        if abs(a) > MAX_SIZE or abs(b) > MAX_SIZE:
            raise InputError(
                f"{path.name} line {lineno}: coordinate beyond {MAX_SIZE:g} mm", field=name
            )
        rows.append((a, b))
    if len(rows) < 2:
        raise InputError(f"{path.name} has fewer than two points", field=name)
    return np.array(rows, float)


def _segment(data: Any, name: str, base: Path) -> Segment:
    t = _Table(data, name)
    kind = t.string("type")
    if kind == "line":
        seg: Segment = Line(t.point("start"), t.point("end"))
    elif kind == "arc":
        radius = t.number("radius", hi=MAX_SIZE)
        a0 = t.number("start_angle", positive=False, lo=-720, hi=720)
        a1 = t.number("end_angle", positive=False, lo=-720, hi=720)
        if abs(a1 - a0) > 360:
            raise InputError("an arc sweeps at most 360 degrees", field=f"{name}.end_angle")
        seg = Arc(t.point("center"), radius, math.radians(a0), math.radians(a1))
    elif kind == "bezier":
        pts = _points(t.raw("points"), f"{name}.points", 4)
        if len(pts) != 4:
            raise InputError(
                "a cubic Bezier needs exactly 4 control points", field=f"{name}.points"
            )
        seg = CubicBezier(*map(tuple, pts))
    elif kind == "polyline":
        seg = Polyline(_points(t.raw("points"), f"{name}.points", 2))
    elif kind == "csv":
        file_name = t.string("file")
        seg = Polyline(_read_csv(base / file_name, f"{name}.file"))
    else:
        raise InputError(
            f"unknown segment type '{kind}' (use line, arc, bezier, polyline or csv)",
            field=f"{name}.type",
        )
    t.finish()
    if isinstance(seg, Polyline) and np.any(np.hypot(*np.diff(seg.points, axis=0).T) == 0):
        raise InputError("has two equal consecutive points", field=name)
    return seg


def _curve(table: _Table, base: Path) -> Curve:
    segs = table.raw("segments")
    if not isinstance(segs, list) or not segs:
        raise InputError("must be a non-empty array of segments", field=f"{table.path}.segments")
    return chain(
        [_segment(s, f"{table.path}.segments[{i}]", base) for i, s in enumerate(segs)],
        table.path,
    )


def _graph_over_x(points: np.ndarray, name: str, what: str) -> np.ndarray:
    """Orient a sampled curve so x increases; refuse curves that turn back in x."""
    if points[-1, 0] < points[0, 0]:
        points = points[::-1].copy()
    dx = np.diff(points[:, 0])
    # Vertical pieces (dx == 0) are allowed: a round end meets the axis vertically.
    back = np.flatnonzero(dx < -GRAPH_RTOL * max(1.0, np.ptp(points[:, 0])))
    if back.size:
        x = points[back[0], 0]
        raise InputError(
            f"must be a graph over x (straight slits cross each {what} once), but it turns "
            f"back near x = {x:.4g} mm",
            field=name,
        )
    if np.ptp(points[:, 0]) <= 0:
        raise InputError("has no extent along x", field=name)
    return points


def _check_simple(points: np.ndarray, name: str) -> None:
    from shapely.geometry import LineString, Polygon

    geom = Polygon(points) if len(points) > 3 else LineString(points)
    ok = geom.is_valid if isinstance(geom, Polygon) else geom.is_simple
    if not ok:
        raise InputError("curve intersects itself", field=name)


# -------------------------------------------------------------------- sections


def _sheet(t: _Table) -> Sheet:
    mat_value = t.raw("material", "PET")
    if isinstance(mat_value, str):
        key = mat_value.upper()
        if key not in PRESETS:
            raise InputError(
                f"unknown material '{mat_value}' (presets: {', '.join(PRESETS)}; or give a "
                "table with youngs_modulus, poisson)",
                field=f"{t.path}.material",
            )
        material = PRESETS[key]
    else:
        m = _Table(mat_value, f"{t.path}.material")
        name = m.string("name", "custom")
        youngs = m.number("youngs_modulus", hi=1e7)
        poisson = m.number("poisson", positive=False, lo=-0.999, hi=0.5)
        if poisson >= 0.5:  # the ribbons' bending stiffness B ~ 1 / (1 - nu^2) needs nu < 0.5
            raise InputError(f"must be < 0.5, not {poisson:g}", field=f"{t.path}.material.poisson")
        allowable = m.number("allowable_strain", 0.01, hi=1.0)
        limit = m.number("limit_strain", max(0.02, 2 * allowable), hi=10.0)
        m.finish()
        if limit < allowable:
            raise InputError("must be >= allowable_strain", field=f"{t.path}.material.limit_strain")
        material = Material(name, youngs, poisson, allowable, limit, None)
    default_t = material.default_thickness if material.default_thickness else ...
    thickness = t.number("thickness", default_t, lo=MIN_THICKNESS, hi=MAX_THICKNESS)
    has_width, has_count = t.has("ribbon_width"), t.has("ribbon_count")
    if has_width and has_count:
        raise InputError(
            "give either ribbon_width or ribbon_count, not both", field=f"{t.path}.ribbon_count"
        )
    if not (has_width or has_count):
        raise InputError("is required (or give ribbon_count)", field=f"{t.path}.ribbon_width")
    ribbon_width = t.number("ribbon_width", None, hi=MAX_SIZE) if has_width else None
    ribbon_count = t.number("ribbon_count", None, integer=True, hi=MAX_SLITS) if has_count else None
    if not has_width:
        t.used.add("ribbon_width")
    if not has_count:
        t.used.add("ribbon_count")
    cut_width = t.number("cut_width", hi=MAX_SIZE)
    boundary_width = t.number("boundary_width", hi=MAX_SIZE)
    min_slit_length = t.number("min_slit_length", None, hi=MAX_SIZE)
    end_ribbon_width = check_end_ribbon_width(
        t.number("end_ribbon_width", None, hi=MAX_SIZE), ribbon_width, t._name("end_ribbon_width")
    )
    t.finish()
    return Sheet(
        material,
        thickness,
        ribbon_width,
        ribbon_count,
        cut_width,
        boundary_width,
        min_slit_length,
        end_ribbon_width,
    )


def _header(root: _Table, default_name: str) -> tuple[str, str, int]:
    """The top-level keys every file has: units (mm only), name, description, sampling."""
    units = root.string("units")
    if units != "mm":
        raise InputError(f"unsupported unit '{units}': target files are in mm", field="units")
    if root.has("name"):
        name = check_name(root.raw("name"), field="name")
    else:
        try:
            name = check_name(default_name, field="name")
        except InputError as exc:
            raise InputError(
                f'{exc.message} (taken from the file name: set name = "..." in the file)',
                field="name",
            ) from None
    description = root.string("description", "")
    samp = root.optional_table("sampling")
    samples = CURVE_SAMPLES
    if samp is not None:
        samples = samp.number("samples", CURVE_SAMPLES, integer=True, lo=16, hi=MAX_SAMPLES)
        samp.finish()
    return name, description, samples


def parse_target(data: dict, *, base: Path, default_name: str, source: str = "") -> Target:
    """Validate a parsed TOML document and build a :class:`Target`.

    Parameters
    ----------
    data : dict
        Output of ``tomllib.loads``.
    base : Path
        Directory that relative CSV paths are resolved against.
    default_name : str
        Name used when the file gives none (the file stem).

    Raises
    ------
    InputError
        Naming the first offending field.
    """
    root = _Table(data, "")
    name, description, samples = _header(root, default_name)

    backbone = boundary = geodesic = None
    boundary_closed = False
    bb_table = root.optional_table("backbone")
    if bb_table is not None:
        pts = _curve(bb_table, base).sample(samples)
        bb_table.finish()
        pts = _graph_over_x(pts, "backbone", "ribbon apex")
        if pts[:, 1].min() < -JOIN_TOL:
            raise InputError(
                f"z must be >= 0 (the sheet pops up), but reaches {pts[:, 1].min():.4g} mm",
                field="backbone",
            )
        if pts[:, 1].max() <= JOIN_TOL:
            raise InputError("is flat (z = 0 everywhere): nothing to pop up", field="backbone")
        backbone = pts

    bd_table = root.optional_table("boundary")
    if bd_table is not None:
        curve = _curve(bd_table, base)
        pts = curve.sample(samples)
        bd_table.finish()
        if curve.is_closed:
            boundary_closed = True
            pts[-1] = pts[0]
            _check_simple(pts[:-1], "boundary")
        else:
            pts = _graph_over_x(pts, "boundary", "ribbon")
            if pts[:, 1].min() < -JOIN_TOL:
                raise InputError(
                    "an open boundary is the upper half of the outline and needs y >= 0 "
                    f"(it reaches y = {pts[:, 1].min():.4g} mm); give a closed curve instead",
                    field="boundary",
                )
            if pts[:, 1].max() <= JOIN_TOL:
                raise InputError("has no width (y = 0 everywhere)", field="boundary")
            pts[:, 1] = np.maximum(pts[:, 1], 0.0)
        boundary = pts

    if backbone is None and boundary is None:
        raise InputError("a target needs a [backbone] or a [boundary] table", field="backbone")
    if backbone is not None and boundary is not None and not boundary_closed:
        lo = max(backbone[0, 0], boundary[0, 0])
        hi = min(backbone[-1, 0], boundary[-1, 0])
        span = max(np.ptp(backbone[:, 0]), np.ptp(boundary[:, 0]))
        if hi - lo < SPAN_OVERLAP * span:
            raise InputError(
                f"spans x = {boundary[0, 0]:.4g}..{boundary[-1, 0]:.4g} mm but the backbone "
                f"spans {backbone[0, 0]:.4g}..{backbone[-1, 0]:.4g} mm; they must match",
                field="boundary",
            )

    geo = root.table("geodesic")
    apex_to_chord = None
    if geo.has("apex_to_chord") and geo.has("segments"):
        raise InputError("give either apex_to_chord or segments, not both", field="geodesic")
    if geo.has("apex_to_chord"):
        # The elastica reaches h/c up to its ends-touching limit; 1.3 is well beyond it,
        # the precise bound is checked where m is solved.
        # Below 1e-3 the ribbons are flat to within a thousandth of their chord and the
        # derived outline (chord = z / (h/c)) grows without bound.
        apex_to_chord = geo.number("apex_to_chord", lo=1e-3, hi=10.0)
        geo.used.add("segments")
    elif geo.has("segments"):
        geo.used.add("apex_to_chord")
        geodesic = _geodesic_points(_curve(geo, base).sample(samples))
    else:
        raise InputError("needs apex_to_chord or segments", field="geodesic")
    geo.finish()

    sheet = _sheet(root.table("sheet"))
    reference = {}
    ref = root.optional_table("reference")
    if ref is not None:
        if ref.has("eps_re"):
            reference["eps_re"] = ref.number("eps_re", hi=100.0)
        reference["source"] = ref.string("source", "")
        ref.finish()
    root.finish()

    extent = backbone if backbone is not None else boundary
    assert extent is not None  # one of the two is required above
    size = float(np.ptp(extent[:, 0]))
    if size > MAX_SIZE:
        raise InputError(f"target is {size:.4g} mm long, beyond {MAX_SIZE:g} mm", field="backbone")
    for key in ("ribbon_width", "cut_width", "boundary_width", "thickness"):
        value = getattr(sheet, key)
        if value is not None and value >= size:
            raise InputError(
                f"{value:g} mm is not smaller than the target ({size:.4g} mm long)",
                field=f"sheet.{key}",
            )
    return Target(
        name=name,
        description=description,
        backbone=backbone,
        boundary=boundary,
        boundary_closed=boundary_closed,
        apex_to_chord=apex_to_chord,
        geodesic=geodesic,
        sheet=sheet,
        samples=samples,
        source=source,
        reference=reference,
    )


def _geodesic_points(pts: np.ndarray) -> np.ndarray:
    """A full Y-Z cross-section; a half one (apex to an end) is mirrored about the apex."""
    if pts[:, 1].max() <= JOIN_TOL:
        raise InputError("is flat (z = 0 everywhere)", field="geodesic")
    z_tol = GEODESIC_END_RTOL * pts[:, 1].max()
    ends_low = [abs(pts[0, 1]) <= z_tol, abs(pts[-1, 1]) <= z_tol]
    if all(ends_low):
        return _distinct_ends(pts)
    if any(ends_low):
        if not ends_low[0]:
            pts = pts[::-1]
        y_apex = pts[-1, 0]
        mirrored = np.column_stack([2 * y_apex - pts[-2::-1, 0], pts[-2::-1, 1]])
        return _distinct_ends(np.vstack([pts, mirrored]))
    raise InputError(
        "must end on the sheet plane z = 0 at one end (a half cross-section) or both",
        field="geodesic",
    )


def _distinct_ends(pts: np.ndarray) -> np.ndarray:
    """The cross-section, refused if its end points coincide (its chord is undefined)."""
    size = float(np.max(np.hypot(pts[:, 0] - pts[0, 0], pts[:, 1] - pts[0, 1])))
    if float(np.hypot(*(pts[-1] - pts[0]))) <= 1e-9 * size or size == 0.0:
        raise InputError("the end points of the geodesic coincide: cannot tell its chord")
    return pts


def load_target(path: str | Path, overrides: dict | None = None) -> Target:
    """Read, merge command-line ``overrides`` into ``[sheet]``, and validate a target file.

    Parameters
    ----------
    path : str or Path
        The TOML file.
    overrides : dict, optional
        Sheet keys to replace (``{"thickness": 0.2}``); ``None`` values are ignored.
    """
    path = Path(path)
    data = _read_toml(path)
    return _parse_target_data(path, data, overrides)


def _read_toml(path: Path) -> dict:
    """The TOML document at ``path``, read within the size limit."""
    text = read_text(path, what="target file", limit=MAX_TARGET_BYTES)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path.name} is not valid TOML: {exc}") from None
    except RecursionError:
        # tomllib recurses once per nesting level of arrays and inline tables
        raise InputError(f"{path.name} nests arrays or tables too deeply") from None


def _parse_target_data(path: Path, data: dict, overrides: dict | None) -> Target:
    if overrides:
        sheet = data.setdefault("sheet", {})
        if not isinstance(sheet, dict):
            raise InputError("must be a table", field="sheet")
        for key, value in overrides.items():
            if value is None:
                continue
            if key == "ribbon_count":
                sheet.pop("ribbon_width", None)
            if key == "ribbon_width":
                sheet.pop("ribbon_count", None)
            sheet[key] = value
    return parse_target(data, base=path.parent, default_name=path.stem, source=str(path))
