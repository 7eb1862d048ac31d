"""Triangle mesh of a precursor's material: outline minus the slits' slots.

The mesh is built in vertical columns, which suits a sheet of straight slits
along Y: every slot edge and every ribbon's centre line is a line of vertices,
so each ribbon is resolved across its width by the same number of elements and
its centre line can be read straight off the mesh. Between two neighbouring
lines the material (one interval, or the pieces between the slots of stacked
units) is "zipped" into triangles, each new diagonal the shorter of the two
candidates. Vertices are closer in the boundary band (``band_layers`` across
its width) than along the ribbons. Stacked units share the column lines (their
slits share one grid); a corner of the outline between two lines (where units
of different widths meet) gets a line of its own, and on a vertical edge of the
outline each side of the line is zipped only along the material on that side.

Coordinates are precursor coordinates in mm (X the stretch axis, slits along Y).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree
from shapely.geometry import LineString, Polygon

from kirigami_cli.errors import MethodRefused
from kirigami_cli.geometry.precursor import Precursor, inner_region
from kirigami_cli.tolerances import MIRROR_RTOL

__all__ = ["SheetMesh", "mesh_precursor"]


@dataclass(frozen=True, eq=False)
class SheetMesh:
    """The flat sheet as triangles.

    Attributes
    ----------
    vertices : ndarray, shape (n, 2)
        mm.
    triangles : ndarray of int, shape (f, 3)
        Counter-clockwise vertex indices.
    ribbon_of : ndarray of int, shape (f,)
        Index of the ribbon (``Precursor.ribbons``) a triangle belongs to, -1 for
        the boundary band and the solid caps.
    centre_lines : tuple of ndarray of int
        Per ribbon, the vertices on its centre line from the bottom attachment to
        the top one (both ends where the ribbon meets the band).
    ribbon_x : ndarray, shape (r,)
        Precursor X of each ribbon's centre line (mm).
    """

    vertices: np.ndarray = field(repr=False)
    triangles: np.ndarray = field(repr=False)
    ribbon_of: np.ndarray = field(repr=False)
    centre_lines: tuple[np.ndarray, ...] = field(repr=False)
    ribbon_x: np.ndarray = field(repr=False)

    @property
    def area(self) -> float:
        """Total area of the triangles (mm^2)."""
        v = self.vertices[self.triangles]
        a, b, c = v[:, 0], v[:, 1], v[:, 2]
        cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (
            c[:, 0] - a[:, 0]
        )
        return float(0.5 * cross.sum())

    @cached_property
    def mirror(self) -> np.ndarray | None:
        """Index of each vertex's mirror image across Y = 0, shape (n,), where the
        vertices are mirror-symmetric about the X axis (a sheet symmetric about it:
        both sides' lines are laid out alike); None where they are not.

        The triangles need not be: the zipper's diagonals run one way on both sides
        of the axis, and a column with an odd count of elements along it has one
        element across the axis.
        """
        v = self.vertices
        tol = MIRROR_RTOL * max(float(np.ptp(v[:, 0])), float(np.ptp(v[:, 1])))
        gap, image = cKDTree(v).query(v * np.array([1.0, -1.0]), distance_upper_bound=tol)
        return None if np.any(~np.isfinite(gap)) else image.astype(np.int64)

    @property
    def outer_loop(self) -> np.ndarray:
        """Vertices of the outer outline in counter-clockwise order, shape (k,).

        The free edges form the outline and one loop round each slot; the outline
        is the loop enclosing the largest area.
        """
        t = self.triangles
        edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
        key = np.minimum(edges[:, 0], edges[:, 1]) * len(self.vertices) + np.maximum(
            edges[:, 0], edges[:, 1]
        )
        uniq, count = np.unique(key, return_counts=True)
        free = edges[np.isin(key, uniq[count == 1])]
        after = dict(zip(free[:, 0].tolist(), free[:, 1].tolist(), strict=True))
        best, best_area = None, -np.inf
        seen: set[int] = set()
        for start in sorted(after):
            if start in seen:
                continue
            loop = [start]
            while after[loop[-1]] != start:
                loop.append(after[loop[-1]])
            seen.update(loop)
            p = self.vertices[loop]
            area = 0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1])
            if area > best_area:
                best, best_area = loop, area
        return np.asarray(best, dtype=np.int64)


def _span(poly: Polygon, x: float) -> tuple[float, float] | None:
    """(y_min, y_max) of the line X = x inside ``poly``; None if it misses.

    Raises
    ------
    MethodRefused
        If the line crosses the region in more than one interval.
    """
    y0, y1 = poly.bounds[1] - 1.0, poly.bounds[3] + 1.0
    cut = poly.intersection(LineString([(x, y0), (x, y1)]))
    if cut.is_empty:
        return None
    if cut.geom_type == "Point":
        return float(cut.y), float(cut.y)
    pieces = [g for g in getattr(cut, "geoms", [cut]) if g.geom_type == "LineString"]
    spans = sorted(
        (min(g.coords[0][1], g.coords[-1][1]), max(g.coords[0][1], g.coords[-1][1])) for g in pieces
    )
    merged = [list(spans[0])]
    for a, b in spans[1:]:
        # pieces of an edge that runs along the line itself touch end to end
        if a <= merged[-1][1] + 1e-9:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    if len(merged) != 1:
        raise MethodRefused(
            f"the 3D model meshes sheets that every line X = const crosses once; "
            f"X = {x:.3f} mm crosses this outline {len(merged)} times"
        )
    return float(merged[0][0]), float(merged[0][1])


def _divide(a: float, b: float, step: float) -> np.ndarray:
    """Points from a to b (both included) at most ``step`` apart."""
    n = max(1, math.ceil((b - a) / step - 1e-9))
    return np.linspace(a, b, n + 1)


def _cap_lines(poly: Polygon, a: float, b: float, step: float) -> np.ndarray:
    """Vertex lines across a solid cap from ``a`` to ``b``: at most ``step`` apart in
    X, and halved where the outline is steep (a round end) until its ends move by at
    most ``step`` between lines. Mirror-symmetric sheets get mirror-symmetric lines."""
    xs = list(_divide(a, b, step))
    out = [xs[0]]
    for x in xs[1:]:
        stack = [x]
        while stack:
            nxt = stack[-1]
            lo = _span(poly, out[-1]) or (0.0, 0.0)
            hi = _span(poly, nxt) or (0.0, 0.0)
            jump = max(abs(hi[0] - lo[0]), abs(hi[1] - lo[1]))
            if jump > abs(step) and abs(nxt - out[-1]) > 1e-3 * abs(step):
                stack.append(0.5 * (out[-1] + nxt))
            else:
                out.append(stack.pop())
    return np.asarray(out)


def _line_ys(breaks: list[tuple[float, float, float]], mirrored: bool = False) -> np.ndarray:
    """Vertex Y on one line from pieces ``(y_from, y_to, step)``, in order;
    ``mirrored``: a piece across Y = 0 divided on each side of it (a vertex on the
    axis, the same vertices on both sides)."""
    ys = [np.array([breaks[0][0]])]
    for a, b, step in breaks:
        if mirrored and a < 0.0 < b:
            ys += [_divide(a, 0.0, step)[1:], _divide(0.0, b, step)[1:]]
        elif b > a:
            ys.append(_divide(a, b, step)[1:])
    return np.concatenate(ys)


def _zip(
    left: np.ndarray, right: np.ndarray, pts: np.ndarray, prefer_left: bool, mirrored: bool = False
) -> list[tuple[int, int, int]]:
    """Triangles between two vertex chains (indices, ascending Y) on lines left < right.

    Each step adds the shorter diagonal; a tie goes to the left chain or the right
    one as ``prefer_left`` says (opposite on the two halves of a sheet along X, so
    that a sheet symmetric about the Y axis gets a mesh symmetric about it), and
    with ``mirrored`` the other way below the X axis.
    """
    tris = []
    i = j = 0
    while i < left.size - 1 or j < right.size - 1:
        if i == left.size - 1:
            advance_left = False
        elif j == right.size - 1:
            advance_left = True
        else:
            d_left = np.sum((pts[left[i + 1]] - pts[right[j]]) ** 2)
            d_right = np.sum((pts[right[j + 1]] - pts[left[i]]) ** 2)
            if abs(d_left - d_right) <= 1e-9 * (d_left + d_right):
                # mirrored: the other way below the X axis (the mirror image of a
                # diagonal across Y = 0 is the other diagonal)
                below = mirrored and pts[left[i], 1] + pts[right[j], 1] + pts[left[i + 1], 1] < 0
                advance_left = prefer_left != below
            else:
                advance_left = d_left < d_right
        if advance_left:
            tris.append((left[i], right[j], left[i + 1]))
            i += 1
        else:
            tris.append((left[i], right[j], right[j + 1]))
            j += 1
    return tris


def mesh_precursor(
    precursor: Precursor,
    refinement: int = 1,
    *,
    band_layers: int | None = None,
    mirrored: bool = False,
) -> SheetMesh:
    """Mesh the material of ``precursor``.

    Parameters
    ----------
    precursor : Precursor
    refinement : int
        >= 1. Each ribbon is ``2 * refinement`` elements wide; elements along a
        ribbon are ``ribbon_width / refinement`` long; the boundary band is
        ``2 * refinement`` elements across (``band_layers`` overrides it).
    mirrored : bool
        Lay a sheet symmetric about the X axis out as a mesh symmetric about it
        too, triangles included (a vertex line on the axis, and the zipper's
        diagonals mirrored below it). The default mesh's triangles are not mirror
        images, and that alone can make a symmetric sheet sway to one side in the
        3D model (docs/shell-model.md, "Sway"). The 3D model keeps the default:
        its numbers were measured with it, and on a mirrored mesh its
        continuation must step off exactly symmetric saddles on its own.

    Returns
    -------
    SheetMesh

    Raises
    ------
    MethodRefused
        If a vertical line crosses the outline more than once (re-entrant sheet).
    """
    if not isinstance(refinement, int) or refinement < 1:
        raise ValueError(f"refinement must be an integer >= 1 (got {refinement!r})")
    layers = 2 * refinement if band_layers is None else int(band_layers)
    if layers < 1:
        raise ValueError("band_layers must be >= 1")
    poly = precursor.polygon
    # every unit's inner region: one for a single slit family, one per stacked unit
    regions = [Polygon(u) for u in precursor.stacked_units] or [poly]
    inners = [inner_region(r, precursor.boundary_width) for r in regions]
    w_d, half_cut = precursor.ribbon_width, 0.5 * precursor.cut_width
    across = w_d / (2 * refinement)
    along = w_d / refinement
    band_step = precursor.boundary_width / layers
    x0, _, x1, _ = precursor.bounds
    slits = precursor.slits
    # the slits by grid position (stacked units' slits share X), at their exact X
    at: dict[float, list] = {}
    for s in slits:
        at.setdefault(_key(s.x), []).append(s)
    grid = sorted(group[0].x for group in at.values())

    xs, kinds = _column_lines(poly, grid, half_cut, across, refinement)
    _add_corner_lines(xs, kinds, precursor, grid, across)

    points: list[np.ndarray] = []
    lines: list[np.ndarray] = []
    # per line, the span of material just left and just right of it: they differ
    # on a vertical edge of the outline (a corner line), elsewhere both are the span
    sides: list[tuple[tuple[float, float], tuple[float, float]]] = []
    count = 0
    for x, kind in zip(xs, kinds, strict=True):
        span = _span(poly, x)
        if span is None:  # a rounding hair outside at the extremes
            span = _span(poly, min(max(x, x0 + 1e-9), x1 - 1e-9))
            if span is None:
                raise ValueError(f"line X = {x} misses the outline")
        lo, hi = span
        eps = 1e-7 * (x1 - x0)
        side = tuple(
            _side(_span(poly, x + e) if x0 < x + e < x1 else None, span, band_step)
            for e in (-eps, eps)
        )
        pieces = [(lo, band_step)]  # (y up to which, step), bottom to top
        for ilo, ihi in _material_spans(kind, at, precursor.stacked, inners, x):
            if ihi - ilo > band_step:
                pieces += [(ilo, band_step), (ihi, along)]
        pieces.append((hi, band_step))
        breaks, y = [], lo
        for top, step in pieces[1:]:
            breaks.append((y, top, step))
            y = top
        ys = _line_ys(breaks, mirrored)
        if isinstance(kind, tuple) and kind[2] == "inside":
            # a line inside a slot's width has no material along the slot itself
            for cut in at[kind[1]]:
                ys = ys[(ys <= cut.y_start + 1e-9) | (ys >= cut.y_end - 1e-9)]
        if side != (span, span):  # the ends of a vertical edge are vertices too
            ends = [v for sp in side for v in sp if lo < v < hi]
            ys = np.union1d(ys, [v for v in ends if np.min(np.abs(ys - v)) > 1e-9])
        pts = np.column_stack([np.full(ys.size, x), ys])
        points.append(pts)
        lines.append(np.arange(count, count + ys.size))
        sides.append(side)
        count += ys.size
    verts = np.vstack(points)

    tris: list[tuple[int, int, int]] = []
    for j in range(len(lines) - 1):
        left, right = lines[j], lines[j + 1]
        kl, kr = kinds[j], kinds[j + 1]
        west = xs[j] + xs[j + 1] < x0 + x1
        if (
            isinstance(kl, tuple)
            and isinstance(kr, tuple)
            and kl[1] == kr[1]
            and kl[2] != "right"
            and kr[2] != "left"
        ):
            # across a slot (or the slots of stacked units): the material between them
            left, right = _bordering(left, right, sides[j][1], sides[j + 1][0], verts)
            yl, yr = verts[left, 1], verts[right, 1]
            cuts = sorted(at[kl[1]], key=lambda s: s.y_start)
            bounds = [-np.inf] + [v for s in cuts for v in (s.y_start, s.y_end)] + [np.inf]
            for a, b in zip(bounds[::2], bounds[1::2], strict=True):
                keep_l, keep_r = (yl >= a) & (yl <= b), (yr >= a) & (yr <= b)
                tris += _zip(left[keep_l], right[keep_r], verts, west, mirrored)
        else:
            left, right = _bordering(left, right, sides[j][1], sides[j + 1][0], verts)
            tris += _zip(left, right, verts, west, mirrored)
    tri = np.asarray(tris, dtype=np.int64)
    v = verts[tri]
    cross = (v[:, 1, 0] - v[:, 0, 0]) * (v[:, 2, 1] - v[:, 0, 1]) - (v[:, 1, 1] - v[:, 0, 1]) * (
        v[:, 2, 0] - v[:, 0, 0]
    )
    tri = tri[cross > 1e-12 * along * along]

    # ribbons: the part of each column between two slots bordered by both
    ribbons = precursor.ribbons
    centroid = verts[tri].mean(axis=1)
    ribbon_of = np.full(tri.shape[0], -1, dtype=np.int64)
    centres: list[np.ndarray] = []
    rib_x = []
    by_x = {round(float(x), 9): k for k, x in enumerate(xs)}
    for r in ribbons:
        a, b = _neighbour_slits(slits, r.x, r.unit)
        y_lo, y_hi = max(a.y_start, b.y_start), min(a.y_end, b.y_end)
        inside = (
            (centroid[:, 0] > a.x + half_cut)
            & (centroid[:, 0] < b.x - half_cut)
            & (centroid[:, 1] > y_lo)
            & (centroid[:, 1] < y_hi)
        )
        ribbon_of[inside] = r.index
        line = lines[by_x[round(r.x, 9)]]
        ys = verts[line, 1]
        centres.append(line[(ys >= r.y_start - 1e-9) & (ys <= r.y_end + 1e-9)])
        rib_x.append(r.x)
    return SheetMesh(
        vertices=verts,
        triangles=tri,
        ribbon_of=ribbon_of,
        centre_lines=tuple(centres),
        ribbon_x=np.asarray(rib_x),
    )


def _column_lines(poly, grid, half_cut, across, refinement):
    """X of the vertex lines and their kinds: cap lines, each slot's edges
    (``("slot", key, "left" | "right")``), ``2 refinement - 1`` lines inside each
    ribbon (None). The left cap is laid from its inner edge outwards, so both caps
    are laid out alike."""
    x0, _, x1, _ = poly.bounds
    xs: list[float] = list(_cap_lines(poly, grid[0] - half_cut, x0, -across)[::-1])
    kinds: list[object] = [None] * len(xs)
    kinds[-1] = ("slot", _key(grid[0]), "left")
    for k, g in enumerate(grid):
        xs.append(g + half_cut)
        kinds.append(("slot", _key(g), "right"))
        if k + 1 < len(grid):
            nxt = grid[k + 1] - half_cut
            inner_xs = np.linspace(g + half_cut, nxt, 2 * refinement + 1)[1:-1]
            xs.extend(inner_xs)
            kinds.extend([None] * inner_xs.size)
            xs.append(nxt)
            kinds.append(("slot", _key(grid[k + 1]), "left"))
    tail = _cap_lines(poly, grid[-1] + half_cut, x1, across)[1:]
    xs.extend(tail)
    kinds.extend([None] * tail.size)
    return xs, kinds


def _add_corner_lines(xs, kinds, precursor, grid, across) -> None:
    """A line through every corner of the outline between its extremes, in place:
    between two lines a corner would be cut off by their triangles (a step where
    stacked units of different widths meet). Within a slot's width the line is
    the slot's own (``"inside"``: zipped round the slots like its edges); a cap or
    sub-column line closer than a quarter element (not a ribbon's centre line)
    moves onto the corner instead."""
    x0, _, x1, _ = precursor.bounds
    half_cut = 0.5 * precursor.cut_width
    slots = [(g - half_cut, g + half_cut) for g in grid]  # by grid position
    centre_xs = {_key(r.x) for r in precursor.ribbons}
    for xc in _corner_xs(precursor.outline, x0, x1):
        inside = [g for g, (a, b) in zip(grid, slots, strict=True) if a < xc < b]
        if inside:
            k = int(np.searchsorted(xs, xc))
            xs.insert(k, float(xc))
            kinds.insert(k, ("slot", _key(inside[0]), "inside"))
            continue
        k = int(np.argmin([abs(x - xc) for x in xs]))
        gap = abs(xs[k] - xc)
        if gap <= 1e-9 * (x1 - x0):
            continue  # a line is there already
        if gap < 0.25 * across and kinds[k] is None and _key(xs[k]) not in centre_xs:
            xs[k] = float(xc)
            continue
        k = int(np.searchsorted(xs, xc))
        xs.insert(k, float(xc))
        kinds.insert(k, None)


def _side(got, span, band_step):
    """The span just beside a line: ``got``, where it differs from the line's own by
    a vertical edge of the outline (more than a quarter of a band element), else
    the line's span (a curved outline moves its ends only a hair over that step)."""
    if got is None or max(abs(got[0] - span[0]), abs(got[1] - span[1])) <= 0.25 * band_step:
        return span
    return got


def _bordering(left, right, left_side, right_side, verts):
    """The vertices of two neighbouring lines that border the strip between them:
    those within the left line's right-hand span and the right line's left-hand
    one (all of them, but on a vertical edge of the outline)."""
    tol = 1e-9 * max(1.0, float(np.max(np.abs(verts))))
    yl, yr = verts[left, 1], verts[right, 1]
    keep_l = (yl >= left_side[0] - tol) & (yl <= left_side[1] + tol)
    keep_r = (yr >= right_side[0] - tol) & (yr <= right_side[1] + tol)
    return left[keep_l], right[keep_r]


def _corner_xs(outline: np.ndarray, x0: float, x1: float) -> list[float]:
    """X of the outline's corners (a turn of more than 30 degrees) strictly between
    its extremes, mm."""
    d_in = outline - np.roll(outline, 1, axis=0)
    d_out = np.roll(outline, -1, axis=0) - outline
    cos = np.einsum("ij,ij->i", d_in, d_out) / np.maximum(
        np.linalg.norm(d_in, axis=1) * np.linalg.norm(d_out, axis=1), 1e-300
    )
    tol = 1e-9 * (x1 - x0)
    x = outline[:, 0]
    return sorted(
        {float(v) for v in x[(cos < np.cos(np.radians(30.0))) & (x > x0 + tol) & (x < x1 - tol)]}
    )


def _key(x: float) -> float:
    """A slit X as a dictionary key: stacked units' slits on one grid line agree to
    rounding."""
    return round(float(x), 9)


def _material_spans(kind, at, stacked, inners, x):
    """Y intervals of the line X = x finely divided, bottom to top: on a slot's
    edge line the slots' own spans (each stacked unit's slot, or the inner span of
    a unit without a slot there), elsewhere the units' inner spans."""
    spans = []
    for k, inner in enumerate(inners):
        if isinstance(kind, tuple):
            own = [s for s in at[kind[1]] if not stacked or s.unit == k]
            if own:
                spans += [(s.y_start, s.y_end) for s in own]
                continue
        if inner.bounds[0] < x < inner.bounds[2]:
            got = _span(inner, x)
            if got is not None:
                spans.append(got)
    return sorted(spans)


def _neighbour_slits(slits, x, unit=0):
    """The slits of ``unit`` either side of X = x."""
    own = [s for s in slits if s.unit == unit]
    for a, b in zip(own[:-1], own[1:], strict=True):
        if a.x < x < b.x:
            return a, b
    raise ValueError(f"no slit pair around X = {x}")
