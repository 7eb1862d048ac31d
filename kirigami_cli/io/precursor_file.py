"""``[precursor]`` files: a flat sheet given directly, one outline or a row of units.

The format is described in docs/target-format.md, section "[precursor]".
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from kirigami_cli.defaults import KNEE_BONDS
from kirigami_cli.design.target import KneeSpec, PrecursorSpec, UnitSpec
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.units import joined_outline
from kirigami_cli.io.target_file import (
    _check_simple,
    _curve,
    _graph_over_x,
    _header,
    _sheet,
    _Table,
)
from kirigami_cli.limits import MAX_SIZE, MAX_UNITS
from kirigami_cli.tolerances import GEOM_TOL, JOIN_TOL
from kirigami_cli.validation import check_number

__all__ = [
    "ARRANGEMENTS",
    "POP_SIDES",
    "is_precursor_file",
    "parse_precursor",
    "precursor_document",
]


def is_precursor_file(data: dict) -> bool:
    """True for a TOML document that gives a flat sheet (``[precursor]``), not a target."""
    return isinstance(data, dict) and "precursor" in data


def parse_precursor(data: dict, *, base: Path, default_name: str) -> PrecursorSpec:
    """Validate a ``[precursor]`` document: its outline as a closed curve or an upper
    half, or ``units``, such outlines side by side along X (``arrange = "row"``,
    the default), stacked along Y (``arrange = "column"``) or placed as drawn
    (``arrange = "drawn"``: each overlapping its neighbours by the band width).

    Raises
    ------
    InputError
        Naming the first offending field.
    """
    root = _Table(data, "")
    name, description, samples = _header(root, default_name)
    table = root.table("precursor")
    sheet = _sheet(root.table("sheet"))
    units: tuple[UnitSpec, ...] = ()
    arrange = table.string("arrange", "row")
    if arrange not in ARRANGEMENTS:
        raise InputError(
            f"must be one of {', '.join(ARRANGEMENTS)}, not '{arrange}'",
            field="precursor.arrange",
        )
    if table.has("units"):
        if sheet.end_ribbon_width is not None:
            raise InputError(
                "graded ends are laid on a single sheet, not on units",
                field="sheet.end_ribbon_width",
            )
        units = _units(table, base, samples, sheet.boundary_width, arrange)
        ring = joined_outline([u.outline for u in units])
        if ring is None:
            raise InputError(
                "neighbouring units must share an edge (each unit overlaps the previous "
                "one by the boundary width): these do not join into one sheet",
                field="precursor.units",
            )
    elif arrange != "row":
        raise InputError(
            "places units, and this sheet has none: give [precursor] units",
            field="precursor.arrange",
        )
    else:
        ring = _outline_ring(table, base, samples)
    table.finish()
    knee_table = root.optional_table("knee")
    knee = None if knee_table is None else _knee(knee_table, ring)
    root.finish()
    if float(np.ptp(ring[:, 0])) > MAX_SIZE:
        raise InputError(f"the sheet is longer than {MAX_SIZE:g} mm", field="precursor")
    return PrecursorSpec(name, description, ring, sheet, units, arrange, knee)


#: Largest flexion a [knee] table may ask for (degrees): a knee bends to about 150.
MAX_KNEE_ANGLE = 150.0


def _knee(table: _Table, ring: np.ndarray) -> KneeSpec:
    """The ``[knee]`` table: the leg's radius and the joint's bend radius (mm), the
    flexion angles (degrees, increasing), the bonded patches' radius (mm) and where
    they are (``bonds``: four corners, the default, or the ends' middles)."""
    radius = table.number("radius", hi=MAX_SIZE)
    bend_radius = table.number("bend_radius", hi=MAX_SIZE)
    raw = table.raw("angles")
    if not isinstance(raw, list) or not raw:
        raise InputError("must be a non-empty array of degrees", field="knee.angles")
    angles = tuple(
        float(check_number(a, f"knee.angles[{k}]", positive=False, lo=0.0, hi=MAX_KNEE_ANGLE))
        for k, a in enumerate(raw)
    )
    if any(b <= a for a, b in zip(angles, angles[1:], strict=False)):
        raise InputError("must increase", field="knee.angles")
    width, height = np.ptp(ring, axis=0)
    bond = table.number("bond_radius", hi=0.25 * float(min(width, height)))
    bonds = table.string("bonds", "corners")
    if bonds not in KNEE_BONDS:
        raise InputError(
            f"must be one of {', '.join(KNEE_BONDS)}, not '{bonds}'", field="knee.bonds"
        )
    table.finish()
    return KneeSpec(float(radius), float(bend_radius), angles, float(bond), bonds)


#: How units are placed: side by side along X (joined by a wide ribbon), stacked
#: along Y, or where they are drawn (each with its own slit family, as stacked).
ARRANGEMENTS = ("row", "column", "drawn")

#: ``pop`` of a unit: the side its ribbons buckle to (0: left to the mechanics).
POP_SIDES = {"up": 1, "down": -1, "auto": 0}


def _units(table: _Table, base: Path, samples: int, boundary_width: float, arrange: str):
    """The units of a multi-unit sheet, each placed so that it overlaps the previous
    unit by one boundary width (the two bands become one): its left end over the
    previous right end (``row``), or its bottom over the previous top, centred on
    the first unit's X (``column``)."""
    raw = table.raw("units")
    if not isinstance(raw, list) or not raw:
        raise InputError("must be a non-empty array of units", field=f"{table.path}.units")
    if len(raw) > MAX_UNITS:
        raise InputError(f"at most {MAX_UNITS} units", field=f"{table.path}.units")
    units = []
    right_end = top = x_mid = None
    for i, item in enumerate(raw):
        unit = _Table(item, f"{table.path}.units[{i}]")
        ring = _outline_ring(unit, base, samples)
        pop = unit.string("pop", "up")
        if pop not in POP_SIDES:
            raise InputError(
                f"must be one of {', '.join(POP_SIDES)}, not '{pop}'", field=unit._name("pop")
            )
        unit.finish()
        if arrange == "drawn":
            pass  # in sheet coordinates as given
        elif arrange == "column":
            if top is not None:
                mid = 0.5 * (ring[:, 0].min() + ring[:, 0].max())
                ring = ring + np.array([x_mid - mid, top - boundary_width - ring[:, 1].min()])
            else:
                x_mid = 0.5 * float(ring[:, 0].min() + ring[:, 0].max())
            top = float(ring[:, 1].max())
        else:
            if right_end is not None:
                ring = ring + np.array([right_end - boundary_width - ring[:, 0].min(), 0.0])
            right_end = float(ring[:, 0].max())
        units.append(UnitSpec(ring, POP_SIDES[pop]))
    return tuple(units)


def _outline_ring(table: _Table, base: Path, samples: int) -> np.ndarray:
    """A table's ``segments`` as a closed ring, first point not repeated: a closed
    curve as it is, an upper half (y >= 0) mirrored about y = 0."""
    from kirigami_cli.geometry.outline import close_upper_half

    curve = _curve(table, base)
    pts = curve.sample(samples)
    # a sample a rounding error from a segment's joint (Beziers of equal length put
    # one on every joint) would leave a sliver edge that the 3D mesher cannot
    # join across: keep the joint alone
    step = np.hypot(*np.diff(pts, axis=0).T)
    pts = pts[np.concatenate([[True], step > GEOM_TOL])]
    if curve.is_closed:
        ring = pts[:-1]
        _check_simple(ring, table.path)
        return ring
    pts = _graph_over_x(pts, table.path, "half of the outline")
    if pts[:, 1].min() < -JOIN_TOL or pts[:, 1].max() <= JOIN_TOL:
        raise InputError(
            "an open outline is the upper half (y >= 0, not all zero); or give a closed one",
            field=table.path,
        )
    pts[:, 1] = np.maximum(pts[:, 1], 0.0)
    return close_upper_half(pts)


def precursor_document(
    name: str,
    description: str,
    units: list[tuple[list[dict], str]],
    sheet: dict[str, float | str],
    *,
    arrange: str = "drawn",
    comments: tuple[str, ...] = (),
) -> str:
    """The text of a ``[precursor]`` file of units, as :func:`parse_precursor` reads it.

    Parameters
    ----------
    name, description : str
        The file's ``name`` and ``description``.
    units : list of (segments, pop)
        Each unit's outline as the format's segment tables (``{"type": "line",
        "start": [x, y], ...}``) and its ``pop`` side.
    sheet : dict
        The ``[sheet]`` table (numbers in mm, the material's name).
    arrange : str
        One of :data:`ARRANGEMENTS`.
    comments : tuple of str
        Lines written at the top as ``#`` comments.

    Returns
    -------
    str
        TOML text; numbers as Python's shortest round-trip repr, so the same
        input gives the same bytes.
    """
    if arrange not in ARRANGEMENTS:
        raise ValueError(f"arrange must be one of {ARRANGEMENTS}, not {arrange!r}")
    lines = [f"# {c}" if c else "#" for c in comments]
    lines += [
        f"name = {_toml(name)}",
        'units = "mm"',
        f"description = {_toml(description)}",
        "",
        "[precursor]",
        f"arrange = {_toml(arrange)}",
        "units = [",
    ]
    for segments, pop in units:
        if pop not in POP_SIDES:
            raise ValueError(f"pop must be one of {tuple(POP_SIDES)}, not {pop!r}")
        lines.append("  { segments = [")
        lines += [f"      {_toml(seg)}," for seg in segments]
        lines.append(f"    ], pop = {_toml(pop)} }},")
    lines += ["]", "", "[sheet]"]
    lines += [f"{key} = {_toml(value)}" for key, value in sheet.items()]
    return "\n".join(lines) + "\n"


def _toml(value) -> str:
    """One TOML value: a string, number, array or inline table."""
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        value = float(value)
        if not np.isfinite(value):
            raise ValueError(f"a TOML number must be finite, not {value}")
        return repr(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} as TOML")
