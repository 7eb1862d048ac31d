"""Read a parallel-cut kirigami sheet from any DXF into a :class:`Precursor`.

What is read (model space, any layer, block references exploded recursively,
see :mod:`kirigami_cli.io.dxf_entities`):

* the **outline**: the largest closed curve (by area). Closed LWPOLYLINE /
  POLYLINE (bulges become arcs), CIRCLE, ELLIPSE and closed SPLINE count, and so
  do chains of open LINE / ARC / polyline pieces whose ends meet within
  ``JOIN_TOL_DXF`` (many CAD programs export outlines that way);
* **slits**: straight open pieces (LINE, or open polylines whose points are
  collinear) that are not part of a chain, and closed thin slots (rectangles or
  rounded slots inside the outline), replaced by their centre line.

Curves are flattened to within ``FLATTEN_TOL`` mm. Drawing units ($INSUNITS)
other than mm are converted; unitless drawings are taken as mm, and the caller
may give the units instead (``units="mm"``). :func:`read_dxf_sheet` says which
units were read and warns when the sheet's size is implausible in them (ezdxf
stamps new drawings as metres, so a script's 40 mm sheet reads as 40 m). If all
slits are parallel to some direction other than Y, everything is rotated about
the origin so that they run along Y (X stays the stretch axis). Ribbon width and
boundary width are inferred, when not given, from the slit pitch and from the
distance of the slit ends to the outline.

Open pieces are joined through a spatial hash of their end points and the
per-slit checks (containment, parallelism, distances to the outline) are
vectorised shapely / numpy calls, so the time grows about linearly with the
number of slits (``bench/bench_dxf_import.py``).
"""

from __future__ import annotations

import math
from bisect import bisect_left, bisect_right
from dataclasses import dataclass, field

import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from kirigami_cli.errors import InputError
from kirigami_cli.geometry.precursor import Precursor, Slit
from kirigami_cli.io.dxf_entities import (
    UNIT_NAMES,
    DxfUnits,
    Piece,
    ezdxf_messages,
    flatten,
    load_document,
    resolve_units,
)
from kirigami_cli.io.inputs import printable
from kirigami_cli.limits import MAX_COORD, PLAUSIBLE_SIZE
from kirigami_cli.tolerances import FLATTEN_TOL, JOIN_TOL_DXF, PARALLEL_TOL, SLOT_ASPECT

__all__ = [
    "FLATTEN_TOL",
    "JOIN_TOL_DXF",
    "MAX_COORD",
    "PARALLEL_TOL",
    "PLAUSIBLE_SIZE",
    "SLOT_ASPECT",
    "UNIT_NAMES",
    "DxfSheet",
    "DxfUnits",
    "read_dxf_sheet",
    "read_precursor_dxf",
]

# End-point hash cells: a hair wider than JOIN_TOL_DXF, so that two points within
# JOIN_TOL_DXF always lie in the same or in neighbouring cells, rounding included
# (up to MAX_COORD the rounding of x / cell is below 1e-6 of a cell).
_CELL = JOIN_TOL_DXF * (1.0 + 1e-6)


@dataclass(frozen=True)
class DxfSheet:
    """A sheet read from a DXF, with the units it was read in.

    Attributes
    ----------
    precursor : Precursor
    units : DxfUnits
        ``$INSUNITS`` as read, the unit used and its size in mm.
    warnings : tuple of str
        One line each: a size implausible in the units read, an unknown
        ``$INSUNITS``, problems in the file that ezdxf worked around.
    """

    precursor: Precursor = field(repr=False)
    units: DxfUnits
    warnings: tuple[str, ...] = ()


# -- chains -------------------------------------------------------------------------


class _EndIndex:
    """Spatial hash of the end points of open pieces, by index; used pieces are removed."""

    def __init__(self, heads: np.ndarray, tails: np.ndarray):
        self.cells: dict[tuple[int, int], list[int]] = {}
        keys = np.floor(np.stack([heads, tails], axis=1) / _CELL).astype(np.int64).tolist()
        self.keys = []
        for j, ((hx, hy), (tx, ty)) in enumerate(keys):
            mine = {(hx, hy), (tx, ty)}
            for key in mine:
                self.cells.setdefault(key, []).append(j)
            self.keys.append(mine)

    def remove(self, j: int) -> None:
        for key in self.keys[j]:
            bucket = self.cells[key]
            del bucket[bisect_left(bucket, j)]

    def buckets(self, point: tuple[float, float]):
        cx, cy = math.floor(point[0] / _CELL), math.floor(point[1] / _CELL)
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                bucket = self.cells.get((cx + dx, cy + dy))
                if bucket:
                    yield bucket


def _near(a, b) -> bool:
    return math.hypot(a[0] - b[0], a[1] - b[1]) <= JOIN_TOL_DXF


def join_chains(pieces: list[Piece]) -> tuple[list[Piece], list[Piece]]:
    """Join open pieces end to end; return (closed chains, pieces left open and alone).

    Each chain starts at the first unused open piece and grows in passes over the
    others in drawing order, each attaching every piece that meets one of its two
    ends (the chain's end point is kept), until it closes or nothing meets it. The
    spatial hash finds the next piece of a pass among the few whose ends lie in the
    cells around the chain's ends, instead of scanning all pieces.
    """
    open_pieces = [p for p in pieces if not p.closed]
    if not open_pieces:
        return [], []
    heads = np.array([p.points[0] for p in open_pieces])
    tails = np.array([p.points[-1] for p in open_pieces])
    ends = list(zip(map(tuple, heads.tolist()), map(tuple, tails.tolist()), strict=True))
    index = _EndIndex(heads, tails)
    used = [False] * len(open_pieces)
    closed, lone = [], []
    for i, start in enumerate(open_pieces):
        if used[i]:
            continue
        used[i] = True
        index.remove(i)
        chain, front_parts, back_parts = [start], [], []
        front, back = ends[i]
        grown = True
        while grown and not _near(front, back):
            grown, pos = False, -1
            while True:
                j, how = _next_piece(index, ends, front, back, pos)
                if j is None:
                    break
                q = open_pieces[j].points
                if how == 0:
                    back_parts.append(q[1:])
                elif how == 1:
                    back_parts.append(q[::-1][1:])
                elif how == 2:
                    front_parts.append(q[:-1])
                else:
                    front_parts.append(q[::-1][:-1])
                front = tuple(front_parts[-1][0]) if front_parts else ends[i][0]
                back = tuple(back_parts[-1][-1]) if back_parts else ends[i][1]
                used[j] = True
                index.remove(j)
                chain.append(open_pieces[j])
                grown, pos = True, j
        if len(chain) > 1 and _near(front, back):
            pts = np.concatenate([*front_parts[::-1], start.points, *back_parts])
            label = "chain of " + ", ".join(p.label for p in chain[:3])
            label += ", ..." if len(chain) > 3 else ""
            closed.append(Piece(pts[:-1], True, label, tuple(chain)))
        else:
            lone.extend(chain)
    return closed, lone


def _next_piece(index: _EndIndex, ends, front, back, pos: int) -> tuple[int | None, int]:
    """The first unused piece after ``pos`` that meets the chain, and how it attaches.

    How: 0 its head meets the chain's back, 1 its tail the back, 2 its tail the
    front, 3 its head the front (tested in this order, as a scan over all pieces would).
    """
    best, how = None, -1
    for point in (back, front):
        for bucket in index.buckets(point):
            for k in range(bisect_right(bucket, pos), len(bucket)):
                j = bucket[k]
                if best is not None and j >= best:
                    break
                head, tail = ends[j]
                if _near(back, head):
                    best, how = j, 0
                elif _near(back, tail):
                    best, how = j, 1
                elif _near(front, tail):
                    best, how = j, 2
                elif _near(front, head):
                    best, how = j, 3
                else:
                    continue
                break
    return best, how


def _not_a_slot(piece: Piece) -> str:
    """Why a closed piece inside the sheet is not a slit: drawn several times, or any shape."""
    parts = piece.parts
    if len(parts) >= 2:
        first = parts[0].points
        same = all(
            p.points.shape == first.shape
            and (
                np.allclose(p.points, first, rtol=0.0, atol=JOIN_TOL_DXF)
                or np.allclose(p.points[::-1], first, rtol=0.0, atol=JOIN_TOL_DXF)
            )
            for p in parts[1:]
        )
        if same:
            names = ", ".join(p.label for p in parts[:-1]) + f" and {parts[-1].label}"
            times = "twice" if len(parts) == 2 else f"{len(parts)} times"
            return f"{names} are the same line drawn {times}; delete all but one"
    return (
        f"{piece.label} is a closed shape inside the sheet that is not a thin slot; "
        "only straight parallel slits are supported"
    )


def _rings(pieces: list[Piece]) -> np.ndarray:
    """Polygons of pieces of at least three points, as one shapely array."""
    if not pieces:
        return np.empty(0, dtype=object)
    coords = np.concatenate([p.points for p in pieces])
    idx = np.repeat(np.arange(len(pieces)), [len(p.points) for p in pieces])
    return shapely.polygons(shapely.linearrings(coords, indices=idx))


def _slot_centre_lines(pieces: list[Piece]) -> list[np.ndarray | None]:
    """Centre line (2, 2) of each closed thin slot, None for pieces that are not one."""
    out: list[np.ndarray | None] = [None] * len(pieces)
    ok = np.array([k for k, p in enumerate(pieces) if len(p.points) >= 3], dtype=int)
    polys = _rings([pieces[k] for k in ok])
    if not len(polys):
        return out
    area = shapely.area(polys)
    good = shapely.is_valid(polys) & (area > 0.0)
    rects = shapely.minimum_rotated_rectangle(polys[good])
    coords, which = shapely.get_coordinates(rects, return_index=True)
    starts = np.searchsorted(which, np.arange(len(rects)))
    for k, poly_area, first in zip(ok[good], area[good], starts, strict=True):
        rect = coords[first : first + 4]
        e1, e2 = rect[1] - rect[0], rect[2] - rect[1]
        long_edge = e1 if math.hypot(*e1) >= math.hypot(*e2) else e2
        length = math.hypot(*long_edge)
        width = min(math.hypot(*e1), math.hypot(*e2))
        if width <= 0.0 or length < SLOT_ASPECT * width:
            continue
        # rounded ends, as chords of half circles, or pointed ones remove at most
        # w^2 / 2 from the rectangle (a true half circle at each end: 0.21 w^2)
        if poly_area < length * width - 0.5 * width * width - 1e-9:
            continue
        u = long_edge / length
        centre = rect.mean(axis=0)
        half = 0.5 * (length - width)
        out[k] = np.array([centre - half * u, centre + half * u])
    return out


def _is_straight(points: np.ndarray) -> bool:
    d = points[-1] - points[0]
    length = math.hypot(*d)
    if length <= JOIN_TOL_DXF:
        return False
    normal = np.array([-d[1], d[0]]) / length
    return bool(np.max(np.abs((points - points[0]) @ normal)) <= JOIN_TOL_DXF)


def _rotation_to_y(directions: np.ndarray) -> float:
    """Rotation angle (rad, in (-pi/2, pi/2]) that turns ``directions[0]`` onto the Y axis."""
    angle = math.atan2(directions[0, 1], directions[0, 0])
    rot = (math.pi / 2.0 - angle) % math.pi
    if rot > math.pi / 2.0:
        rot -= math.pi
    return rot


def _outline(closed: list[Piece], source: str) -> tuple[int, Polygon]:
    """Index in ``closed`` and polygon of the largest closed piece of positive area."""
    ks = np.array([k for k, p in enumerate(closed) if len(p.points) >= 3], dtype=int)
    areas = shapely.area(_rings([closed[k] for k in ks]))
    if not np.any(areas > 0.0):
        raise InputError(
            f"no closed outline in {source}: the sheet needs a closed polyline, circle or "
            "chain of lines/arcs around the slits"
        )
    key = int(ks[int(np.argmax(areas))])  # the first of equal areas, as max() would
    outline = Polygon(closed[key].points)
    if not outline.is_valid:
        raise InputError(f"the outline ({closed[key].label}) crosses itself")
    return key, outline


def _segments(closed: list[Piece], outline_key: int, lone: list[Piece], outline: Polygon):
    """Slits as end points (n, 2, 2), their labels, and the closed pieces that are
    no slit (``[(piece, why)]``): apart from the sheet (a reference square beside
    it), or a hole in a solid end beyond every slit (a grip tab's pin hole)."""
    others = [p for k, p in enumerate(closed) if k != outline_key]
    apart = [p for p in others if len(p.points) >= 3 and not _rings([p])[0].intersects(outline)]
    slots = [p for p in others if p not in apart]
    segments, labels, holes = [], [], []
    for piece, line in zip(slots, _slot_centre_lines(slots), strict=True):
        if line is None:
            holes.append(piece)
            continue
        segments.append(line)
        labels.append(piece.label)
    if lone:
        ends = np.array([(p.points[0], p.points[-1]) for p in lone])
        d = ends[:, 1] - ends[:, 0]
        straight = np.hypot(d[:, 0], d[:, 1]) > JOIN_TOL_DXF
        for k, p in enumerate(lone):
            if len(p.points) > 2:
                straight[k] = _is_straight(p.points)
        if not np.all(straight):
            p = lone[int(np.argmin(straight))]
            if math.hypot(*(p.points[-1] - p.points[0])) <= JOIN_TOL_DXF and len(p.points) == 2:
                raise InputError(
                    f"{p.label} is a point, not a slit (its ends are within {JOIN_TOL_DXF:g} mm)"
                )
            raise InputError(
                f"{p.label} is an open curve that is not straight; slits must be straight"
            )
        segments.extend(ends)
        labels.extend(p.label for p in lone)
    segs = np.array(segments, dtype=float).reshape(-1, 2, 2)
    skipped = [(p, "lies apart from the sheet") for p in apart]
    for piece in holes:
        # a hole where no slit reaches: in a solid end, where the grips hold (a
        # degenerate piece, such as a line drawn twice, is never one)
        if len(piece.parts) >= 2 or not len(segs) or not _beyond_slits(piece, segs):
            raise InputError(_not_a_slot(piece))
        skipped.append((piece, "is a hole in a solid end, beyond every slit"))
    return segs, labels, skipped


def _beyond_slits(piece: Piece, segs: np.ndarray) -> bool:
    """Whether ``piece`` lies wholly on one side of every slit's end points (along
    both axes of the drawing: the slits' direction is not known yet)."""
    lo, hi = piece.points.min(axis=0), piece.points.max(axis=0)
    ends = segs.reshape(-1, 2)
    first, last = ends.min(axis=0), ends.max(axis=0)
    return bool(np.any((hi < first) | (lo > last)))


def _check_parallel(segs: np.ndarray, labels: list[str]) -> np.ndarray:
    """Unit directions (n, 2) of the slits; all must be parallel to the first."""
    d = segs[:, 1] - segs[:, 0]
    dirs = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    ref = dirs[0]
    cross = np.abs(ref[0] * dirs[:, 1] - ref[1] * dirs[:, 0])
    bad = np.arcsin(np.minimum(cross, 1.0)) > PARALLEL_TOL
    if np.any(bad):
        k = int(np.argmax(bad))
        d = dirs[k]
        angle = math.degrees(math.atan2(d[1], d[0]) - math.atan2(ref[1], ref[0])) % 180.0
        raise InputError(
            f"slits are not parallel: {labels[k]} is at {min(angle, 180.0 - angle):.3g} deg to "
            f"{labels[0]}"
        )
    return dirs


def _check_inside(outline: Polygon, segs: np.ndarray, labels: list[str]) -> None:
    """Every slit inside the outline, farther than JOIN_TOL_DXF from it."""
    lines = shapely.linestrings(segs)
    ring = outline.exterior
    shapely.prepare(outline)
    shapely.prepare(ring)
    bad = ~shapely.contains(outline, lines) | shapely.dwithin(ring, lines, JOIN_TOL_DXF)
    if np.any(bad):
        k = int(np.argmax(bad))
        where = "crosses" if lines[k].intersects(ring) else "lies outside"
        raise InputError(f"slit {labels[k]} {where} the outline")


def _ring_distances(outline_pts: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Distance (mm) from each of ``points`` (n, 2) to the closed polygon ``outline_pts``."""
    ring = np.vstack([outline_pts, outline_pts[:1]])
    edges = shapely.linestrings(np.stack([ring[:-1], ring[1:]], axis=1))
    tree = shapely.STRtree(edges)
    _, dist = tree.query_nearest(shapely.points(points), return_distance=True, all_matches=False)
    return dist


def _warnings(outline_pts: np.ndarray, units: DxfUnits) -> list[str]:
    """Unknown ``$INSUNITS``; a sheet whose size is implausible in the units read."""
    out = []
    override = f"--dxf-units ({', '.join(UNIT_NAMES)})"
    if not units.known and units.given is None:
        code = units.insunits
        what = "is not an integer" if code is None else f"{code} is not a unit code"
        out.append(f"$INSUNITS {what}: the DXF was read in mm; if it is not, give {override}")
    width, height = np.ptp(outline_pts, axis=0)
    lo, hi = PLAUSIBLE_SIZE
    longest = max(width, height)
    if not lo <= longest <= hi:
        what = f"longer than {hi:g}" if longest > hi else f"shorter than {lo:g}"
        text = f"the sheet is {width:.6g} x {height:.6g} mm, {what} mm: read in {units.describe()}"
        if units.name != "mm" and lo <= longest / units.mm_per_unit <= hi:
            text += (
                f"; in mm it would be {width / units.mm_per_unit:.6g} x "
                f"{height / units.mm_per_unit:.6g} mm"
            )
        out.append(f"{text}; give the drawing's units with {override}")
    return out


def read_dxf_sheet(
    text_or_path,
    *,
    ribbon_width: float | None = None,
    cut_width: float = 0.0,
    boundary_width: float | None = None,
    units: str | None = None,
    stacked: bool = False,
) -> DxfSheet:
    """Read a DXF of a sheet with straight parallel slits, with its units and warnings.

    Parameters
    ----------
    text_or_path : str, bytes or os.PathLike
        DXF file contents, or the path of a DXF file.
    ribbon_width : float, optional
        mm; default: the median slit pitch minus ``cut_width``.
    cut_width : float
        Width of the laser cut (mm); slots' own width is not used for it.
    boundary_width : float, optional
        mm; default: the median distance from the slit ends to the outline.
    units : str, optional
        The drawing's length unit (``"mm"``, ``"cm"``, ``"m"``, ``"in"``, ``"ft"``;
        see ``UNIT_NAMES``), replacing the file's ``$INSUNITS``.
    stacked : bool
        Accept several slits on one line, apart along it (units stacked along Y,
        whose outlines the caller knows from the design report); they come sorted
        by X, then Y, each with ``unit`` 0 for the caller to assign.

    Returns
    -------
    DxfSheet
        The precursor (outline counter-clockwise, slits along Y sorted by X, mm),
        the units read and warnings.

    Raises
    ------
    InputError
        Unreadable, empty or truncated file, unknown ``units``, a coordinate not
        finite or beyond ``MAX_COORD``, blocks nested too deep, no closed outline,
        fewer than two slits, slits not parallel (naming the entity), slits
        crossing or outside the outline, two slits on one line (or one drawn
        twice), or widths out of range.
    """
    with ezdxf_messages() as repaired:
        doc, source = load_document(text_or_path)
        dxf_units = resolve_units(doc.header.get("$INSUNITS", None), units)
        pieces = flatten(doc, dxf_units)
    chains, lone = join_chains(pieces)
    closed = [p for p in pieces if p.closed] + chains
    outline_key, outline = _outline(closed, source)
    segs, labels, skipped = _segments(closed, outline_key, lone, outline)
    if len(segs) < 2:
        raise InputError(f"found {len(segs)} slit(s) in {source}; a sheet needs at least two")
    dirs = _check_parallel(segs, labels)
    _check_inside(outline, segs, labels)

    rot = _rotation_to_y(dirs)
    c, s = math.cos(rot), math.sin(rot)
    rmat = np.array([[c, -s], [s, c]])
    outline_pts = np.asarray(orient(outline, 1.0).exterior.coords)[:-1] @ rmat.T
    ends = segs @ rmat.T
    xs = ends[:, :, 0].mean(axis=1)
    scale = max(np.ptp(outline_pts[:, 0]), np.ptp(outline_pts[:, 1]))
    y_lo = np.minimum(ends[:, 0, 1], ends[:, 1, 1])
    # by X, then (stacked units' slits on one line) by Y
    order = np.lexsort((y_lo, np.round(xs, 6))) if stacked else np.argsort(xs, kind="stable")
    y0 = y_lo[order].tolist()
    y1 = np.maximum(ends[:, 0, 1], ends[:, 1, 1])[order].tolist()
    x_sorted = xs[order]
    rows = zip(x_sorted.tolist(), y0, y1, strict=True)
    slits = [Slit(i, x, a, b) for i, (x, a, b) in enumerate(rows)]
    pitches = np.diff(x_sorted)
    same_line = pitches <= 1e-9 * scale
    if stacked:
        apart = np.asarray(y0[1:]) > np.asarray(y1[:-1]) + JOIN_TOL_DXF
        same_line &= ~apart  # one above the other on a line: stacked units
        pitches = pitches[pitches > 1e-9 * scale]
    if np.any(same_line):
        k = int(np.argmax(same_line))
        a, b = order[k], order[k + 1]
        if abs(y0[k] - y0[k + 1]) <= JOIN_TOL_DXF and abs(y1[k] - y1[k + 1]) <= JOIN_TOL_DXF:
            raise InputError(
                f"slits {labels[a]} and {labels[b]} are the same slit drawn twice; delete one"
            )
        raise InputError(
            f"slits {labels[a]} and {labels[b]} lie on one line; a DXF is read with one "
            "slit per line (units stacked along Y cannot be told apart in a drawing: "
            "predict the sheet's .toml file, or its design report, which lists them)"
        )
    if not (math.isfinite(cut_width) and cut_width >= 0.0):
        raise InputError(f"cut_width must be >= 0 (got {cut_width!r})", field="cut_width")
    if ribbon_width is None:
        ribbon_width = float(np.median(pitches)) - cut_width
    if not (math.isfinite(ribbon_width) and ribbon_width > 0.0):
        raise InputError(
            f"ribbon width must be positive (got {ribbon_width:g} mm: the slit pitch is "
            f"{float(np.median(pitches)):g} mm and the cut width {cut_width:g} mm)",
            field="ribbon_width",
        )
    if boundary_width is None:
        tips = np.column_stack([np.repeat(x_sorted, 2), np.column_stack([y0, y1]).ravel()])
        boundary_width = float(np.median(_ring_distances(outline_pts, tips)))
    if not (math.isfinite(boundary_width) and boundary_width > 0.0):
        raise InputError(
            f"boundary width must be positive (got {boundary_width!r})", field="boundary_width"
        )
    precursor = Precursor(
        outline=outline_pts,
        slits=tuple(slits),
        ribbon_width=float(ribbon_width),
        cut_width=float(cut_width),
        boundary_width=float(boundary_width),
    )
    warnings = _warnings(outline_pts, dxf_units)
    warnings += [f"ignored {p.label}: it {why} (no slit)" for p, why in skipped]
    if repaired:
        warnings.append(
            f"ezdxf worked around {len(repaired)} problem(s) in the DXF (first: "
            f"{printable(repaired[0])[:120]})"
        )
    return DxfSheet(precursor, dxf_units, tuple(warnings))


def read_precursor_dxf(
    text_or_path,
    *,
    ribbon_width: float | None = None,
    cut_width: float = 0.0,
    boundary_width: float | None = None,
    stacked: bool = False,
) -> Precursor:
    """:func:`read_dxf_sheet` in the file's own units, returning the precursor only (mm).

    Parameters are those of :func:`read_dxf_sheet`; give ``units`` there.
    """
    return read_dxf_sheet(
        text_or_path,
        ribbon_width=ribbon_width,
        cut_width=cut_width,
        boundary_width=boundary_width,
        stacked=stacked,
    ).precursor
