"""Fabrication checks on a cut layout, run before any file is written.

:func:`check_layout` looks at what the laser will actually remove and what
remains, and refuses (:class:`~kirigami_cli.errors.DesignError`, exit code 3) a
layout that would not give one sound sheet; the message names the cut and the
place. Things that do not stop the job are returned as warnings.

The material model
------------------
Every inner cut removes a *hole* from the sheet (mm):

* a centre-line slit (open path) removes a strip ``max(cut_width, kerf)`` wide
  around its path with round ends (the beam's spot): its kerf is the cut width
  the layout was designed with, or the real kerf if that is wider;
* a closed path (slot, grip hole) removes its interior grown by ``kerf / 2``:
  the layout moved the path ``kerf / 2`` inwards, the beam takes it back out;
* the sheet is the outline's interior shrunk by ``kerf / 2``, for the same
  reason the other way round.

With ``kerf = 0`` (compensation left to the laser software) holes and sheet are
the designed geometry. A *ligament* is the material between two holes, or
between a hole and the sheet's edge: the distance between them.

The checks, in the order they are made
--------------------------------------
1. The outline is cut last and is one closed path; no path has a zero-length
   segment or crosses or overlaps itself (this covers a self-intersecting
   outline).
2. Every inner cut lies inside the sheet, with a ligament of at least
   ``min_ligament`` to the edge; every slit's centre line stays at least the
   boundary-ribbon width inside the outline (the slits' designed end
   clearance, kept within :data:`~kirigami_cli.tolerances.FAB_TOL`).
3. No two inner cuts (slits and grip holes, within and across operations) are
   the same path, overlap, or come closer than ``min_ligament``.
4. The sheet minus all holes is one piece.
5. The reference square, a separate piece, keeps ``min_ligament`` clear of the
   sheet.
6. The layout's extent is at most :data:`~kirigami_cli.limits.MAX_SIZE` along
   either axis and, with ``bed_size``, fits the laser bed, turned by 90 degrees
   if need be (which gives a warning, not a refusal).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon, box

from kirigami_cli.defaults import GRIP_HOLE_DIAMETER, GRIP_TAB_WIDTH, MIN_LIGAMENT
from kirigami_cli.errors import DesignError, InputError
from kirigami_cli.geometry.layout import (
    CUT_INNER,
    CUT_OUTER,
    GRIP_HOLES,
    REFERENCE,
    CutLayout,
    CutPath,
    GripTabs,
)
from kirigami_cli.limits import MAX_BED, MAX_LIGAMENT, MAX_SIZE, MAX_TAB
from kirigami_cli.tolerances import ADDED_AREA_TOL, FAB_TOL, KERF_MITRE_LIMIT
from kirigami_cli.validation import check_number

_POINT = re.compile(r"\[\s*([-+0-9.eE]+)[\s,]+([-+0-9.eE]+)")


@dataclass(frozen=True)
class _Cut:
    """One inner cut as material removed from the sheet.

    Attributes
    ----------
    name : str
        How messages name it, with its place (``"slit 12 at x = 3.40 mm"``).
    short : str
        How messages name it as the other party of a pair (``"slit 12"``).
    path : CutPath
        What the laser follows.
    hole : Polygon
        The material removed (mm).
    axis : LineString or None
        A slit's centre line (mm); None for holes that are not slits.
    """

    name: str
    short: str
    path: CutPath
    hole: Polygon
    axis: LineString | None


def _xy(point) -> str:
    return f"({point[0]:.2f}, {point[1]:.2f}) mm"


def parse_bed_size(text: str) -> tuple[float, float]:
    """Read a laser bed size ``"WIDTHxHEIGHT"`` in mm (``"600x400"``).

    Parameters
    ----------
    text : str
        Two positive numbers separated by ``x`` (or ``X``, ``*``, the times sign).

    Returns
    -------
    tuple of float
        (width, height) in mm.

    Raises
    ------
    InputError
        Field ``bed_size``, if the text is not of that form or a side is not
        finite, positive and at most :data:`~kirigami_cli.limits.MAX_BED`.
    """
    parts = re.split(r"\s*[xX*\u00d7]\s*", str(text).strip())
    try:
        if len(parts) != 2:
            raise ValueError
        w, h = (float(p) for p in parts)
    except ValueError:
        raise InputError(
            f"must be WIDTHxHEIGHT in mm, e.g. 600x400, not {text!r}", field="bed_size"
        ) from None
    return check_number(w, "bed_size", hi=MAX_BED), check_number(h, "bed_size", hi=MAX_BED)


def check_bed_size(
    bounds: tuple[float, float, float, float], bed_size: tuple[float, float]
) -> list[str]:
    """Check that a layout of the given extent fits a laser bed.

    Parameters
    ----------
    bounds : tuple of float
        (x_min, y_min, x_max, y_max) of everything cut (mm).
    bed_size : tuple of float
        (width, height) of the bed (mm).

    Returns
    -------
    list of str
        A warning if the layout fits only turned by 90 degrees, else empty.

    Raises
    ------
    DesignError
        If it fits neither way; the message gives the layout's size.
    """
    w, h = bounds[2] - bounds[0], bounds[3] - bounds[1]
    bw, bh = bed_size
    size = f"{w:.2f} x {h:.2f} mm"
    bed = f"{bw:g} x {bh:g} mm"
    if w <= bw + FAB_TOL and h <= bh + FAB_TOL:
        return []
    if h <= bw + FAB_TOL and w <= bh + FAB_TOL:
        return [f"the layout ({size}) fits the {bed} bed only turned by 90 degrees"]
    raise DesignError(
        f"the layout is {size} and does not fit the {bed} laser bed, not even turned by 90 degrees"
    )


@dataclass(frozen=True)
class FabricationOptions:
    """Validated fabrication options of a design (see :func:`fabrication_options`).

    Attributes
    ----------
    min_ligament : float
        mm.
    bed_size : tuple of float or None
        (width, height) of the laser bed in mm.
    grip_tabs : GripTabs or None
    """

    min_ligament: float = MIN_LIGAMENT
    bed_size: tuple[float, float] | None = None
    grip_tabs: GripTabs | None = None


def fabrication_options(
    min_ligament: float | None = MIN_LIGAMENT,
    bed_size: str | None = None,
    grip_tabs: float | None = None,
    grip_tab_width: float | None = None,
    grip_hole: float | None = None,
) -> FabricationOptions:
    """Validate the fabrication options of a design; None means not given.

    Parameters
    ----------
    min_ligament : float, optional
        Narrowest material between two cuts, or a cut and the edge (mm); None:
        :data:`~kirigami_cli.defaults.MIN_LIGAMENT`.
    bed_size : str, optional
        The laser bed, ``"WIDTHxHEIGHT"`` in mm.
    grip_tabs : float, optional
        Tab length beyond each X-extreme (mm); no tabs if None.
    grip_tab_width, grip_hole : float, optional
        Tab width and pin-hole diameter (mm; a 0 hole is none); only with
        ``grip_tabs``. Defaults: those of :class:`~kirigami_cli.geometry.layout.GripTabs`.

    Raises
    ------
    InputError
        Naming the parameter, on the first value out of range (the command line
        names its option).
    """
    if grip_tabs is None:
        for name, value in (("grip_tab_width", grip_tab_width), ("grip_hole", grip_hole)):
            if value is not None:
                raise InputError("only applies with grip_tabs", field=name)
    lig = MIN_LIGAMENT
    if min_ligament is not None:
        lig = check_number(min_ligament, "min_ligament", hi=MAX_LIGAMENT)
    bed = parse_bed_size(bed_size) if bed_size is not None else None
    if grip_tabs is None:
        return FabricationOptions(lig, bed, None)
    length = check_number(grip_tabs, "grip_tabs", hi=MAX_TAB)
    width = GRIP_TAB_WIDTH
    if grip_tab_width is not None:
        width = check_number(grip_tab_width, "grip_tab_width", hi=MAX_TAB)
    hole = GRIP_HOLE_DIAMETER
    if grip_hole is not None:
        hole = check_number(grip_hole, "grip_hole", positive=False, lo=0.0, hi=MAX_TAB)
    if hole >= min(length, width):
        raise InputError(
            f"a {hole:g} mm hole does not fit a {length:g} x {width:g} mm grip tab", "grip_hole"
        )
    return FabricationOptions(lig, bed, GripTabs(length, width, hole))


# ------------------------------------------------------------------- the checks


def _check_path(path: CutPath, name: str) -> None:
    """No zero-length segment; no crossing or overlapping of the path with itself."""
    pts = path.points
    ring = np.vstack([pts, pts[:1]]) if path.closed else pts
    zero = np.flatnonzero(np.all(np.diff(ring, axis=0) == 0.0, axis=1))
    if zero.size:
        raise DesignError(f"{name} has a zero-length segment at {_xy(ring[zero[0]])}")
    if path.closed:
        polygon = Polygon(pts)
        if not polygon.is_valid:
            reason = shapely.is_valid_reason(polygon)
            found = _POINT.search(reason)
            where = f" at {_xy((float(found[1]), float(found[2])))}" if found else ""
            raise DesignError(f"{name} crosses or touches itself{where} ({reason.split('[')[0]})")
        if polygon.area <= 0.0:
            raise DesignError(f"{name} encloses no area")
    elif not LineString(pts).is_simple:
        raise DesignError(f"{name} crosses or runs back over itself")


def _outline_path(layout: CutLayout) -> CutPath:
    names = [op.name for op in layout.operations]
    if CUT_OUTER not in names:
        raise DesignError("the layout has no outline (no CUT_OUTER operation)")
    if names[-1] != CUT_OUTER:
        raise DesignError(
            f"the outline must be cut last, but {names[-1]} follows it: the sheet would "
            "drop out of the stock before its inner cuts are made"
        )
    paths = layout.operation(CUT_OUTER).paths
    if len(paths) != 1:
        raise DesignError(f"the outline must be one closed path, not {len(paths)} paths")
    if not paths[0].closed:
        raise DesignError("the outline must be a closed path, not an open one")
    return paths[0]


def _sheet(outline: CutPath, kerf: float) -> Polygon:
    """The material inside the outline once the beam has taken its kerf (mm)."""
    sheet = Polygon(outline.points)
    if kerf > 0.0:
        sheet = sheet.buffer(-0.5 * kerf, join_style="mitre", mitre_limit=KERF_MITRE_LIMIT)
    if sheet.geom_type != "Polygon" or sheet.is_empty:
        raise DesignError("the kerf splits the sheet at a narrow neck; use a smaller kerf")
    return sheet


def _slit_axis(hole: Polygon) -> LineString:
    """Centre line of a slot: the long mid-line of its smallest enclosing rectangle."""
    corners = np.asarray(shapely.oriented_envelope(hole).exterior.coords)[:4]
    sides = np.roll(corners, -1, axis=0) - corners
    if np.hypot(*sides[0]) < np.hypot(*sides[1]):
        corners = np.roll(corners, -1, axis=0)
    # corners[0] -> corners[1] is now a long side; the mid-line joins the middles
    # of the two short sides.
    a = 0.5 * (corners[0] + corners[3])
    b = 0.5 * (corners[1] + corners[2])
    return LineString([a, b])


def _inner_cuts(layout: CutLayout, cut_width: float, kerf: float) -> list[_Cut]:
    beam = max(cut_width, kerf)
    cuts = []
    for op in layout.operations:
        if op.name in (CUT_OUTER, REFERENCE):
            continue
        for k, path in enumerate(op.paths):
            if op.name == CUT_INNER:
                short = f"slit {k}"
            elif op.name == GRIP_HOLES:
                short = "grip hole"
            else:
                short = f"{op.name} path {k}"
            x = 0.5 * (path.bounds[0] + path.bounds[2])
            name = f"{short} at x = {x:.2f} mm"
            _check_path(path, name)
            if path.closed:
                hole = Polygon(path.points)
                if kerf > 0.0:
                    hole = hole.buffer(0.5 * kerf, join_style="mitre", mitre_limit=KERF_MITRE_LIMIT)
                axis = _slit_axis(hole) if op.name == CUT_INNER else None
            else:
                axis = LineString(path.points)
                hole = axis.buffer(0.5 * beam)
            cuts.append(_Cut(name, short, path, hole, axis))
    return cuts


def _edge_distances(edge, geoms: list) -> np.ndarray:
    """Distance (mm) from each geometry to the ring ``edge``.

    Nearest-segment queries on a tree of the ring's segments: a direct distance
    to a ring of a few thousand vertices costs as much again per geometry.
    """
    pts = np.asarray(edge.coords)
    tree = shapely.STRtree(shapely.linestrings(np.stack([pts[:-1], pts[1:]], axis=1)))
    (which, _), dist = tree.query_nearest(geoms, return_distance=True, all_matches=False)
    out = np.empty(len(geoms))
    out[which] = dist
    return out


def _check_inside(
    cuts: list[_Cut], sheet: Polygon, boundary_width: float, min_ligament: float
) -> None:
    if not cuts:
        return
    holes = [c.hole for c in cuts]
    shapely.prepare(sheet)
    inside = shapely.contains(sheet, np.array(holes, dtype=object))
    edge = sheet.exterior
    gaps = _edge_distances(edge, holes)
    slits = [k for k, c in enumerate(cuts) if c.axis is not None]
    clearances = np.full(len(cuts), np.inf)
    if slits:
        clearances[slits] = _edge_distances(edge, [cuts[k].axis for k in slits])
    for cut, ok, gap, clearance in zip(cuts, inside, gaps, clearances, strict=True):
        if not ok:
            if cut.hole.intersects(edge):
                where = _xy(cut.hole.intersection(edge).centroid.coords[0])
                raise DesignError(f"{cut.name} crosses the outline at {where}")
            raise DesignError(f"{cut.name} lies outside the outline")
        if gap < min_ligament - FAB_TOL:
            near = shapely.shortest_line(cut.hole, edge).coords[1]
            raise DesignError(
                f"{cut.name} comes {gap:.2f} mm from the outline at {_xy(near)} "
                f"(minimum ligament {min_ligament:g} mm)"
            )
        if clearance < boundary_width - FAB_TOL:
            near = shapely.shortest_line(cut.axis, edge).coords[0]
            raise DesignError(
                f"{cut.name} ends {clearance:.2f} mm from the outline at {_xy(near)}, "
                f"inside the {boundary_width:g} mm boundary ribbon"
            )


def _same_path(a: CutPath, b: CutPath) -> bool:
    if a.closed != b.closed or a.points.shape != b.points.shape:
        return False
    if not a.closed:
        return np.array_equal(a.points, b.points) or np.array_equal(a.points, b.points[::-1])
    # Closed rings: equal up to start vertex and direction.
    pa, pb = a.points, b.points
    for ring in (pb, pb[::-1]):
        for k in np.flatnonzero(np.all(ring == pa[0], axis=1)):
            if np.array_equal(np.roll(ring, -k, axis=0), pa):
                return True
    return False


def _check_pairs(cuts: list[_Cut], min_ligament: float) -> None:
    if len(cuts) < 2:
        return
    holes = np.array([c.hole for c in cuts], dtype=object)
    tree = shapely.STRtree(holes)
    pairs = tree.query(holes, predicate="dwithin", distance=min_ligament - FAB_TOL)
    keep = pairs[0] < pairs[1]
    if not np.any(keep):
        return
    # Report the pair with the lowest indices: the first trouble in cutting order.
    first = np.lexsort((pairs[1][keep], pairs[0][keep]))[0]
    a, b = cuts[int(pairs[0][keep][first])], cuts[int(pairs[1][keep][first])]
    if _same_path(a.path, b.path):
        raise DesignError(f"{a.name} is cut twice: {b.short} is the same path")
    if a.hole.intersects(b.hole):
        where = _xy(a.hole.intersection(b.hole).centroid.coords[0])
        raise DesignError(f"{a.name} overlaps {b.short} at {where}")
    gap = a.hole.distance(b.hole)
    raise DesignError(
        f"{a.name} comes {gap:.2f} mm from {b.short} (minimum ligament {min_ligament:g} mm)"
    )


def _check_one_piece(sheet: Polygon, cuts: list[_Cut]) -> None:
    if not cuts:
        return
    remains = sheet.difference(shapely.union_all([c.hole for c in cuts]))
    if remains.geom_type == "Polygon":
        return
    pieces = sorted(getattr(remains, "geoms", []), key=lambda g: g.area)
    if len(pieces) > 1:
        loose = pieces[0]
        raise DesignError(
            f"the cuts split the sheet into {len(pieces)} pieces; one of "
            f"{loose.area:.3g} mm^2 falls out at {_xy(loose.representative_point().coords[0])}"
        )
    raise DesignError("the cuts remove the whole sheet")


def _check_reference(layout: CutLayout, sheet: Polygon, min_ligament: float) -> None:
    if REFERENCE not in [op.name for op in layout.operations]:
        return
    for path in layout.operation(REFERENCE).paths:
        _check_path(path, "the reference square")
        gap = Polygon(path.points).distance(sheet)
        if gap < min_ligament - FAB_TOL:
            raise DesignError(
                f"the reference square comes {gap:.2f} mm from the sheet "
                f"(minimum ligament {min_ligament:g} mm)"
            )


def _tab_warnings(precursor, sheet: Polygon) -> list[str]:
    """Grip tabs that add material beside a pointed end of the designed outline."""
    designed = precursor.polygon
    x0, _, x1, _ = designed.bounds
    if sheet.bounds[0] >= x0 - FAB_TOL and sheet.bounds[2] <= x1 + FAB_TOL:
        return []  # no tabs: they always reach beyond the X-extremes
    strip = box(x0 + FAB_TOL, sheet.bounds[1] - 1.0, x1 - FAB_TOL, sheet.bounds[3] + 1.0)
    added = sheet.difference(designed.buffer(FAB_TOL)).intersection(strip)
    warnings = []
    for part in getattr(added, "geoms", [added]):
        if part.is_empty or part.area <= ADDED_AREA_TOL:
            continue
        px0, _, px1, _ = part.bounds
        left = abs(px0 - x0) < abs(px1 - x1)
        end, depth = (x0, px1 - x0) if left else (x1, x1 - px0)
        # A sliver no deeper than the boundary ribbon is wide (a tab on a round
        # end) only squares the end off; a long wedge beside a pointed end
        # stiffens the boundary ribbon over the first ribbons.
        if depth <= precursor.boundary_width:
            continue
        text = (
            f"the grip tab at the x = {end:.2f} mm end adds material beside the outline for "
            f"{depth:.2f} mm inwards, where the sheet is narrower than the tab: the boundary "
            "ribbon there is stiffer than designed"
        )
        if text not in warnings:
            warnings.append(text)
    return warnings


def check_layout(
    precursor,
    layout: CutLayout,
    *,
    min_ligament: float = MIN_LIGAMENT,
    kerf: float = 0.0,
    bed_size: tuple[float, float] | None = None,
) -> list[str]:
    """Check that a layout cuts out one sound sheet; see the module docstring.

    Parameters
    ----------
    precursor : kirigami_cli.geometry.precursor.Precursor
        The design the layout was made from: its cut and boundary-ribbon widths
        (mm) set the slit holes and end clearances, its outline tells grip tabs
        apart from the designed sheet.
    layout : CutLayout
        What the laser will cut (mm).
    min_ligament : float
        Narrowest material allowed between two cuts, or a cut and the edge (mm).
    kerf : float
        The beam's kerf the layout was compensated for (mm, >= 0).
    bed_size : tuple of float, optional
        (width, height) of the laser bed (mm); see :func:`check_bed_size`.

    Returns
    -------
    list of str
        Warnings: the layout fits the bed only turned by 90 degrees; a grip tab
        adds material beside a tapering end of the outline.

    Raises
    ------
    InputError
        If ``min_ligament`` or ``kerf`` is not a finite length in range.
    DesignError
        On the first failed check; the message names the cut and the place.
    """
    min_ligament = check_number(min_ligament, "min_ligament", hi=MAX_LIGAMENT)
    kerf = check_number(kerf, "kerf", positive=False, lo=0.0)

    outline = _outline_path(layout)
    _check_path(outline, "the outline")
    sheet = _sheet(outline, kerf)
    cuts = _inner_cuts(layout, float(precursor.cut_width), kerf)
    try:
        _check_inside(cuts, sheet, float(precursor.boundary_width), min_ligament)
        _check_pairs(cuts, min_ligament)
    except DesignError as exc:
        if kerf > precursor.cut_width and any(c.axis is not None for c in cuts):
            # the message names a place; the cause is the beam, wider than the design's cuts
            raise DesignError(
                f"{exc.message} (the {kerf:g} mm kerf is wider than the {precursor.cut_width:g} "
                f"mm slits the sheet was designed with: the beam cuts each slit {kerf:g} mm wide)",
                exc.field,
            ) from exc
        raise
    _check_one_piece(sheet, cuts)
    _check_reference(layout, sheet, min_ligament)
    warnings = _tab_warnings(precursor, sheet)
    x0, y0, x1, y1 = layout.bounds
    if max(x1 - x0, y1 - y0) > MAX_SIZE:
        # A valid target can still map to an absurd sheet (a nearly flat
        # cross-section makes the derived outline enormous).
        raise DesignError(
            f"the layout is {x1 - x0:.4g} x {y1 - y0:.4g} mm, beyond the {MAX_SIZE:g} mm "
            "of any laser bed"
        )
    if bed_size is not None:
        warnings += check_bed_size(layout.bounds, bed_size)
    return warnings
