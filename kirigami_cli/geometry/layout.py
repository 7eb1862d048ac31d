"""Neutral cut layout: what the laser cuts, independent of any file format.

A :class:`CutLayout` is a list of laser *operations* (one DXF layer, one SVG
group, one colour each) holding polylines in precursor coordinates (mm), plus
annotation labels that are not cut. The DXF, SVG and PNG writers in
:mod:`kirigami_cli.io.export` only translate a layout into their format.

Conventions
-----------
* Operations are in cutting order: ``CUT_INNER`` (slits) first, then
  ``GRIP_HOLES`` (pin holes of the grip tabs, if requested), ``REFERENCE``
  (scale-check square, if requested), ``CUT_OUTER`` (the sheet outline) last,
  so the sheet is still held by the surrounding stock while its inner cuts are
  made. Labels belong to the separate, never-cut ``NOTES`` layer.
* Colours are pure RGB and the matching AutoCAD colour index: CUT_INNER blue
  (ACI 5), GRIP_HOLES magenta (ACI 6), CUT_OUTER red (ACI 1), REFERENCE green
  (ACI 3), NOTES black/white (ACI 7).
* Coordinates are rounded to :data:`~kirigami_cli.tolerances.OUTPUT_DECIMALS`
  decimals (and ``-0.0`` is written as ``0.0``) so the same design always gives
  byte-identical files. Consecutive points that coincide after rounding are
  merged, so no zero-length segment is emitted.
* Closed paths are counter-clockwise, do not repeat their first point, and start
  at their lexicographically smallest vertex (smallest x, ties broken by smallest
  y). Centre-line slits run from ``y_start`` to ``y_end`` (upwards), in slit
  index order (increasing x).
* Kerf compensation (``kerf > 0``) moves every cut line by ``kerf / 2`` towards
  the waste side, so the part that remains after the beam has removed its kerf
  has the designed size: the outline and the reference square grow by
  ``kerf / 2``, slot outlines and grip holes shrink by ``kerf / 2``. A centre-line slit
  (``slit_style="line"``) is a single pass whose kerf *is* the cut width, so it
  cannot be compensated: with line slits, kerf applies to the outline and the
  reference square only.
* Grip tabs (``grip_tabs``) are rectangles merged into the outline at its two
  X-extremes (the *tab roots*), centred on ``y = 0``; the outline stays one
  closed path. The required strain ``eps_re`` still refers to the distance
  between the tab roots, the X-extremes of the designed outline: the tabs are
  solid and do not stretch, so a grip on a tab moves its root by the same amount.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import shapely
from shapely.geometry import Polygon

from kirigami_cli.defaults import GRIP_HOLE_DIAMETER, GRIP_TAB_WIDTH, KERF, SLIT_STYLE, SLIT_STYLES
from kirigami_cli.errors import DesignError, InputError
from kirigami_cli.tolerances import KERF_MITRE_LIMIT, OUTPUT_DECIMALS
from kirigami_cli.validation import check_choice, check_integer, check_number

#: Operation / layer names.
CUT_INNER = "CUT_INNER"
CUT_OUTER = "CUT_OUTER"
GRIP_HOLES = "GRIP_HOLES"
REFERENCE = "REFERENCE"
NOTES = "NOTES"

#: (rgb, aci) of each layer.
CUT_INNER_COLOR = ((0, 0, 255), 5)
CUT_OUTER_COLOR = ((255, 0, 0), 1)
GRIP_HOLES_COLOR = ((255, 0, 255), 6)
REFERENCE_COLOR = ((0, 255, 0), 3)
NOTES_COLOR = ((0, 0, 0), 7)

#: Gap between the sheet's bounding box and the reference square below it (mm).
REFERENCE_GAP = 5.0

#: Height of the reference-square label (mm) and its distance to the square (mm).
LABEL_HEIGHT = 2.5
LABEL_GAP = 2.0

#: Label box estimate: advance width per character and descender depth, in
#: units of the text height (a monospace font has a 0.6 em advance width).
LABEL_CHAR_WIDTH = 0.6
LABEL_DESCENT = 0.3


@dataclass(frozen=True)
class GripTabs:
    """Solid tabs at the two stretch ends, for clamping or pinning the sheet.

    Attributes
    ----------
    length : float
        How far each tab reaches beyond its root, the outline's X-extreme (mm).
    width : float
        Tab width along Y, centred on ``y = 0`` (mm).
    hole_diameter : float
        Diameter of the round pin hole centred in the free part of each tab,
        ``length / 2`` beyond the root (mm); 0 for no hole.
    """

    length: float
    width: float = GRIP_TAB_WIDTH
    hole_diameter: float = GRIP_HOLE_DIAMETER

    def __post_init__(self) -> None:
        length = check_number(self.length, "grip_tabs.length")
        width = check_number(self.width, "grip_tabs.width")
        hole = check_number(self.hole_diameter, "grip_tabs.hole_diameter", positive=False, lo=0.0)
        if hole >= min(length, width):
            raise InputError(
                f"a {hole:g} mm hole does not fit a {length:g} x {width:g} mm tab (length x width)",
                field="grip_tabs.hole_diameter",
            )
        object.__setattr__(self, "length", length)
        object.__setattr__(self, "width", width)
        object.__setattr__(self, "hole_diameter", hole)


def _round(points: np.ndarray) -> np.ndarray:
    """Round to OUTPUT_DECIMALS and turn -0.0 into 0.0."""
    return np.round(points, OUTPUT_DECIMALS) + 0.0


def _dedupe(points: np.ndarray, closed: bool) -> np.ndarray:
    """Drop consecutive duplicate points (and, if closed, a repeated first point)."""
    if len(points) == 0:
        return points
    keep = np.ones(len(points), dtype=bool)
    keep[1:] = np.any(points[1:] != points[:-1], axis=1)
    points = points[keep]
    if closed and len(points) > 1 and np.array_equal(points[0], points[-1]):
        points = points[:-1]
    return points


def _signed_area(points: np.ndarray) -> float:
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def normalize_ring(points: np.ndarray) -> np.ndarray:
    """Canonical form of a closed ring: rounded, no duplicates, CCW, lexicographic-min start.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        Ring vertices in mm; a repeated closing point is allowed.

    Returns
    -------
    ndarray, shape (m, 2)
    """
    pts = _dedupe(_round(np.asarray(points, dtype=float)), closed=True)
    if len(pts) >= 3 and _signed_area(pts) < 0.0:
        pts = pts[::-1]
    if len(pts):
        start = int(np.lexsort((pts[:, 1], pts[:, 0]))[0])
        pts = np.roll(pts, -start, axis=0)
    return np.ascontiguousarray(pts)


@dataclass(frozen=True, eq=False)
class CutPath:
    """One polyline the laser follows.

    Attributes
    ----------
    points : ndarray, shape (n, 2)
        Vertices in mm (read-only). A closed path does not repeat its first point.
    closed : bool
        Whether the last vertex connects back to the first.
    """

    points: np.ndarray = field(repr=False)
    closed: bool

    def __post_init__(self) -> None:
        pts = np.array(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"CutPath points must have shape (n, 2), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("CutPath points must be finite")
        need = 3 if self.closed else 2
        if len(pts) < need:
            kind = "closed" if self.closed else "open"
            raise ValueError(f"a {kind} CutPath needs at least {need} points, got {len(pts)}")
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "closed", bool(self.closed))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CutPath):
            return NotImplemented
        return self.closed == other.closed and np.array_equal(self.points, other.points)

    __hash__ = None  # type: ignore[assignment]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the vertices (mm)."""
        lo = self.points.min(axis=0)
        hi = self.points.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @property
    def length(self) -> float:
        """Length the laser travels along this path (mm)."""
        pts = np.vstack([self.points, self.points[:1]]) if self.closed else self.points
        return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


@dataclass(frozen=True)
class Operation:
    """One laser operation: one DXF layer / SVG group with one colour.

    Attributes
    ----------
    name : str
        Layer / group name (``CUT_INNER``, ``CUT_OUTER``, ``REFERENCE``).
    rgb : tuple of int
        Pure RGB colour (0-255 each).
    aci : int
        AutoCAD colour index of the same colour.
    paths : tuple of CutPath
        Paths in cutting order.
    """

    name: str
    rgb: tuple[int, int, int]
    aci: int
    paths: tuple[CutPath, ...]


@dataclass(frozen=True)
class Label:
    """Annotation text on the NOTES layer; never cut.

    Attributes
    ----------
    text : str
        The text.
    position : tuple of float
        (x, y) of the left end of the text baseline (mm).
    height : float
        Text height (mm): DXF TEXT height, SVG font-size.
    """

    text: str
    position: tuple[float, float]
    height: float

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """Estimated (x_min, y_min, x_max, y_max) of the rendered text (mm).

        Uses a monospace advance width of ``LABEL_CHAR_WIDTH * height`` per character
        and a descender of ``LABEL_DESCENT * height``; real fonts differ slightly.
        """
        x, y = self.position
        width = LABEL_CHAR_WIDTH * self.height * len(self.text)
        return x, y - LABEL_DESCENT * self.height, x + width, y + self.height


@dataclass(frozen=True)
class CutLayout:
    """A complete laser job.

    Attributes
    ----------
    operations : tuple of Operation
        In cutting order: inner cuts first, outline last.
    labels : tuple of Label
        Text for the NOTES layer.
    """

    operations: tuple[Operation, ...]
    labels: tuple[Label, ...] = ()

    @property
    def paths(self) -> tuple[CutPath, ...]:
        """All paths of all operations, in cutting order."""
        return tuple(p for op in self.operations for p in op.paths)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) over all cut paths (mm); labels are excluded.

        This is the extent of what the laser cuts (and what ``ezdxf.bbox`` reports
        for the DXF without its TEXT entities). Use :attr:`extent` to include labels.
        """
        paths = self.paths
        if not paths:
            raise ValueError("the layout has no paths")
        b = np.array([p.bounds for p in paths])
        lo, hi = b[:, :2].min(axis=0), b[:, 2:].max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """:attr:`bounds` enlarged by the estimated boxes of all labels (mm)."""
        x0, y0, x1, y1 = self.bounds
        for label in self.labels:
            lx0, ly0, lx1, ly1 = label.bounds
            x0, y0, x1, y1 = min(x0, lx0), min(y0, ly0), max(x1, lx1), max(y1, ly1)
        return x0, y0, x1, y1

    def translated(self, dx: float, dy: float) -> CutLayout:
        """The same job moved by ``(dx, dy)`` (mm)."""
        shift = np.array([dx, dy])
        ops = tuple(
            replace(op, paths=tuple(replace(p, points=_round(p.points + shift)) for p in op.paths))
            for op in self.operations
        )
        labels = tuple(
            replace(lb, position=tuple(_round(np.add(lb.position, shift)))) for lb in self.labels
        )
        return CutLayout(ops, labels)

    def on_page(self, margin: float) -> tuple[CutLayout, tuple[float, float]]:
        """The job moved into the positive quadrant, its :attr:`extent` starting at
        ``(margin, margin)``, as laser software expects; and the move ``(dx, dy)``
        (mm): a point ``(x, y)`` of the sheet is at ``(x + dx, y + dy)`` on the page."""
        x0, y0, _, _ = self.extent
        dx, dy = round(margin - x0, OUTPUT_DECIMALS), round(margin - y0, OUTPUT_DECIMALS)
        return self.translated(dx, dy), (dx, dy)

    def operation(self, name: str) -> Operation:
        """The operation called ``name``; KeyError if there is none."""
        for op in self.operations:
            if op.name == name:
                return op
        raise KeyError(name)


def _slot_ring(x: float, y0: float, y1: float, r: float, rounded: bool, n_arc: int) -> np.ndarray:
    """Closed slot of half-width r around the segment (x, y0)-(x, y1); spans y0..y1 exactly.

    Rounded ends are ``n_arc`` chords (``n_arc`` even, so the tip is a vertex).
    """
    if not rounded:
        return np.array([[x - r, y0], [x + r, y0], [x + r, y1], [x - r, y1]])
    t = np.linspace(math.pi, 2.0 * math.pi, n_arc + 1)
    bottom = np.column_stack([x + r * np.cos(t), (y0 + r) + r * np.sin(t)])
    t = np.linspace(0.0, math.pi, n_arc + 1)
    top = np.column_stack([x + r * np.cos(t), (y1 - r) + r * np.sin(t)])
    return np.vstack([bottom, top])


def _offset_ring(ring: np.ndarray, distance: float, what: str) -> np.ndarray:
    """Mitre-joined offset of a closed ring (positive: outward)."""
    grown = Polygon(ring).buffer(distance, join_style="mitre", mitre_limit=KERF_MITRE_LIMIT)
    if grown.is_empty or grown.geom_type != "Polygon":
        raise DesignError(f"the kerf offset splits or removes the {what}; use a smaller kerf")
    if len(grown.interiors):
        raise DesignError(
            f"the kerf offset closes a gap in the {what}; use a smaller kerf or a wider gap"
        )
    return np.asarray(grown.exterior.coords)


def _closed_path(ring: np.ndarray, what: str) -> CutPath:
    """A closed CutPath of ``ring`` in canonical form, refused if rounding collapses it."""
    pts = normalize_ring(ring)
    if len(pts) < 3 or _signed_area(pts) <= 0.0:
        resolution = 10.0**-OUTPUT_DECIMALS
        raise DesignError(
            f"{what} collapses at the output resolution of {resolution:g} mm (too small to cut)"
        )
    return CutPath(pts, closed=True)


def _tab_depth(polygon: Polygon, x_root: float, side: int, width: float) -> float:
    """How far (mm) a tab of ``width`` must reach into the sheet to merge cleanly.

    The smallest depth, on a grid of 1/2000 of the sheet's length, at which the
    outline holds the tab's whole inner edge, plus one grid step so that edge
    lies strictly inside the sheet (a tab that only touched the outline would
    make it pinch at a point).
    """
    x0, _, x1, _ = polygon.bounds
    step = (x1 - x0) / 2000.0
    depths = np.arange(0.0, x1 - x0, step)
    xs = x_root - side * depths
    h = 0.5 * width
    edges = shapely.linestrings(
        np.stack(
            [
                np.column_stack([xs, np.full_like(xs, -h)]),
                np.column_stack([xs, np.full_like(xs, h)]),
            ],
            axis=1,
        )
    )
    shapely.prepare(polygon)
    inside = np.flatnonzero(shapely.contains(polygon, edges))
    if inside.size == 0:
        raise DesignError(
            f"a grip tab {width:g} mm wide does not fit: the sheet is nowhere {width:g} mm "
            "wide around y = 0; use a narrower tab (--grip-tab-width)"
        )
    return float(depths[inside[0]] + step)


def _merge_grip_tabs(outline: np.ndarray, tabs: GripTabs) -> tuple[np.ndarray, list]:
    """The outline with a tab at each X-extreme, and the two pin-hole centres (mm)."""
    polygon = Polygon(outline)
    x0, _, x1, _ = polygon.bounds
    h = 0.5 * tabs.width
    pieces = [polygon]
    centres = []
    for x_root, side in ((x0, -1), (x1, 1)):
        depth = _tab_depth(polygon, x_root, side, tabs.width)
        a, b = sorted((x_root - side * depth, x_root + side * tabs.length))
        pieces.append(Polygon([(a, -h), (b, -h), (b, h), (a, h)]))
        centres.append((x_root + side * 0.5 * tabs.length, 0.0))
    merged = shapely.union_all(pieces)
    if merged.geom_type != "Polygon" or len(merged.interiors):
        raise DesignError("the grip tabs do not merge into one outline; use narrower tabs")
    return np.asarray(merged.exterior.coords)[:-1], centres


def _hole_ring(centre: tuple[float, float], diameter: float, kerf: float, n: int) -> np.ndarray:
    """Closed polygon around a round hole, kerf-compensated.

    The polygon circumscribes the circle (its flats are ``diameter / 2`` from the
    centre, less ``kerf / 2``), so a pin of the nominal diameter fits the hole.
    """
    r = 0.5 * (diameter - kerf) / math.cos(math.pi / n)
    t = (np.arange(n) + 0.5) * (2.0 * math.pi / n)
    return np.column_stack([centre[0] + r * np.cos(t), centre[1] + r * np.sin(t)])


def layout_from_precursor(
    precursor,
    *,
    slit_style: str = SLIT_STYLE,
    rounded_ends: bool = False,
    arc_segments: int = 16,
    reference_square: float | None = None,
    kerf: float = KERF,
    grip_tabs: GripTabs | None = None,
) -> CutLayout:
    """Turn a precursor into a laser cut layout.

    Parameters
    ----------
    precursor : kirigami_cli.geometry.precursor.Precursor
        Outline (CCW, mm) and slits.
    slit_style : {"line", "slot"}
        ``"line"``: each slit is a 2-point open path on its centre line (the beam's
        kerf forms the cut). ``"slot"``: each slit is a closed contour of width
        ``precursor.cut_width`` spanning ``y_start..y_end`` (its length is unchanged).
    rounded_ends : bool
        Slots only: semicircular ends of radius ``cut_width / 2`` (the paper notes
        that curved cut ends reduce stress concentration at slit tips); square ends
        otherwise.
    arc_segments : int
        Chords per half circle of a rounded end (so ``arc_segments + 1`` points per
        half circle, both ends included). Must be even (>= 2) so that the tip of each
        end is a vertex and the slot spans exactly ``y_start..y_end``.
    reference_square : float, optional
        Side (mm) of a scale-check square placed 5 mm below the sheet's bounding box,
        left-aligned with it, on its own ``REFERENCE`` operation, with a label stating
        its size. Laser software often loses DXF/SVG units; cutting and measuring the
        square confirms the 1:1 scale. It is kerf-compensated like the outline, so the
        cut square measures ``reference_square``.
    kerf : float
        Beam kerf (mm, >= 0). 0 leaves compensation to the laser software. See the
        module docstring for what is compensated.
    grip_tabs : GripTabs, optional
        Merge a solid tab into the outline at each X-extreme and cut a pin hole
        in each (own ``GRIP_HOLES`` operation, cut before the outline; the hole
        polygon has ``2 * arc_segments`` sides). Where the outline tapers to a
        point, the tab reaches into the sheet until the outline is as wide as
        the tab, adding material beside the tapering edges.

    Returns
    -------
    CutLayout

    Raises
    ------
    InputError
        On an invalid option.
    DesignError
        If kerf compensation would destroy a contour, or the grip tabs do not fit.
    """
    check_choice(slit_style, "slit_style", SLIT_STYLES)
    if rounded_ends and slit_style != "slot":
        raise InputError("rounded ends need slit_style='slot'", field="rounded_ends")
    arc_segments = check_integer(arc_segments, "arc_segments", lo=2, even=True)
    kerf = check_number(kerf, "kerf", positive=False, lo=0.0)
    side = None
    if reference_square is not None:
        side = check_number(reference_square, "reference_square")

    cut_width = float(precursor.cut_width)
    r = 0.5 * cut_width
    inner_paths = []
    for slit in precursor.slits:
        x, y0, y1 = float(slit.x), float(slit.y_start), float(slit.y_end)
        if slit_style == "line":
            pts = _dedupe(_round(np.array([[x, y0], [x, y1]])), closed=False)
            if len(pts) < 2:
                raise DesignError(f"slit {slit.index} has zero length")
            inner_paths.append(CutPath(pts, closed=False))
            continue
        if rounded_ends and y1 - y0 < cut_width:
            raise DesignError(
                f"slit {slit.index} ({y1 - y0:.4g} mm) is shorter than the cut width "
                f"({cut_width:g} mm) and cannot have rounded ends"
            )
        if kerf >= cut_width or kerf >= y1 - y0:
            raise InputError(
                f"kerf ({kerf:g} mm) must be smaller than the slot width ({cut_width:g} mm) "
                f"and length for kerf-compensated slots",
                field="kerf",
            )
        ring = _slot_ring(x, y0, y1, r, rounded_ends, int(arc_segments))
        if kerf > 0.0:
            ring = _offset_ring(ring, -0.5 * kerf, f"slot of slit {slit.index}")
        inner_paths.append(_closed_path(ring, f"the slot of slit {slit.index}"))

    outline = np.asarray(precursor.outline, dtype=float)
    hole_paths = []
    if grip_tabs is not None:
        if not isinstance(grip_tabs, GripTabs):
            raise InputError(f"must be a GripTabs, got {grip_tabs!r}", field="grip_tabs")
        outline, centres = _merge_grip_tabs(outline, grip_tabs)
        if grip_tabs.hole_diameter > 0.0:
            if kerf >= grip_tabs.hole_diameter:
                raise InputError(
                    f"kerf ({kerf:g} mm) must be smaller than the grip hole "
                    f"({grip_tabs.hole_diameter:g} mm)",
                    field="kerf",
                )
            for centre in centres:
                ring = _hole_ring(centre, grip_tabs.hole_diameter, kerf, 2 * int(arc_segments))
                hole_paths.append(_closed_path(ring, "a grip hole"))
    if kerf > 0.0:
        outline = _offset_ring(outline, 0.5 * kerf, "outline")
    outline_path = _closed_path(outline, "the outline")

    operations = [Operation(CUT_INNER, *CUT_INNER_COLOR, tuple(inner_paths))]
    if hole_paths:
        operations.append(Operation(GRIP_HOLES, *GRIP_HOLES_COLOR, tuple(hole_paths)))
    labels: list[Label] = []
    if side is not None:
        x0, y0, _, _ = outline_path.bounds
        s = side + kerf  # kerf/2 outward on every side
        top = y0 - REFERENCE_GAP
        square = np.array([[x0, top - s], [x0 + s, top - s], [x0 + s, top], [x0, top]])
        operations.append(
            Operation(REFERENCE, *REFERENCE_COLOR, (_closed_path(square, "the reference square"),))
        )
        height = LABEL_HEIGHT
        pos = _round(np.array([x0 + s + LABEL_GAP, top - 0.5 * (s + height)]))
        labels.append(Label(f"{side:.3f} mm square", (float(pos[0]), float(pos[1])), height))
    operations.append(Operation(CUT_OUTER, *CUT_OUTER_COLOR, (outline_path,)))
    return CutLayout(tuple(operations), tuple(labels))
