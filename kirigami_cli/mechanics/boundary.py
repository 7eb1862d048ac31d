"""The boundary ribbon of a precursor as the forward model sees it: its reference geometry.

The boundary ribbon is modelled by its centre line (the outline inset by
``w_b / 2``), split into an *upper* and a *lower* half, each running from the
left end of the sheet to the right end. At a pointed end both halves start at
the grip point, and so they do at a straight *end edge* (an outline edge
perpendicular to X at an X-extreme, see :func:`end_edges`), gripped at its
midpoint, unless end edges are modelled as ribbons: then the halves start at
the edge's two corners, and the edge itself is an extra discrete ribbon between
them. A half is a chain of ``N`` inextensible straight segments; its unknowns
are the segments' tangent angles ``theta_j``, so every segment keeps its length
exactly. Each discrete ribbon's end is joined rigidly to the segment nearest to
it: the joint's offset from the segment's start is fixed in the segment's frame.

This module builds that discretisation (:func:`reference`); the deformed states
are in :mod:`kirigami_cli.mechanics.boundary_state`, the two ways of finding
them in :mod:`kirigami_cli.mechanics.kinematic` (the affine map) and
:mod:`kirigami_cli.mechanics.equilibrium` (the energy model).

Units: mm. Shapes are given as ``(N,)`` for per-segment arrays and ``(n,)`` for
per-ribbon arrays (``n`` ribbons, end-edge ribbons included).
See ``docs/forward-model.md`` for the derivation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from shapely.geometry import Point
from shapely.geometry.polygon import orient

from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.tolerances import END_EDGE_SLOPE

__all__ = [
    "END_EDGE_MIN_WIDTHS",
    "END_EDGE_SLOPE",
    "Half",
    "Joints",
    "Reference",
    "end_edges",
    "grip_gap",
    "mirror",
    "reach_hint",
    "reference",
]


#: Points closer than this fraction of the sheet's X-span to the X-extreme count as
#: part of a grip (a straight end edge is gripped at its midpoint).
_GRIP_REL_TOL = 1e-7

#: A straight end edge becomes an end-edge ribbon only if it is longer than this
#: many boundary widths (outer outline, corner to corner): shorter, it is mostly
#: the boundary ribbon's own corners and stays part of the in-plane boundary.
END_EDGE_MIN_WIDTHS = 2.0

#: A precursor is treated as mirror-symmetric about its grip axis if its boundary
#: and its ribbon ends match their mirror images to this fraction of the X-span.
_SYMMETRY_REL_TOL = 1e-7


@dataclass(frozen=True)
class Half:
    """One half of the boundary centre line in the flat precursor.

    Attributes
    ----------
    points : ndarray, shape (N + 1, 2)
        Vertices from the left grip to the right grip (mm).
    h : ndarray, shape (N,)
        Segment lengths (mm); preserved exactly by the angle parametrisation.
    theta0 : ndarray, shape (N,)
        Reference tangent angles (rad, unwrapped).
    """

    points: np.ndarray
    h: np.ndarray
    theta0: np.ndarray

    @property
    def length(self) -> float:
        """Arc length of the half (mm)."""
        return float(self.h.sum())


@dataclass(frozen=True)
class Joints:
    """Where the ends of the ribbons join one half.

    Attributes
    ----------
    segment : ndarray of int, shape (n,)
        Index of the segment each ribbon end is joined to.
    offset : ndarray, shape (n, 2)
        Ribbon end minus the segment's start vertex, in the segment's frame
        (along, across) (mm).
    ends : ndarray, shape (n, 2)
        Reference position of the ribbon ends (mm).
    """

    segment: np.ndarray
    offset: np.ndarray
    ends: np.ndarray


@dataclass(frozen=True)
class Reference:
    """The flat precursor as the boundary mechanics sees it.

    Per-ribbon arrays list the ribbons by increasing X: the left end-edge ribbon
    (if the left end is a straight end edge), the discrete ribbons, the right
    end-edge ribbon (if any).

    Attributes
    ----------
    upper, lower : Half
        The two halves of the boundary centre line, left end to right end: from
        the grip point at a pointed end, from the edge's top (upper) or bottom
        (lower) corner at an end edge.
    top, bottom : Joints
        Ribbon ends on the upper half (at ``y_end``) and on the lower half (at
        ``y_start``); an end-edge ribbon's ends are the halves' end vertices.
    lengths : ndarray, shape (n,)
        Ribbon free lengths ``l`` (mm); for an end edge its centre-line length,
        corner to corner.
    widths : ndarray, shape (n,)
        Ribbon widths (mm); ``w_b`` for an end edge.
    ribbon_x : ndarray, shape (n,)
        Ribbon centre-line X in the precursor (mm).
    end_edge : ndarray of bool, shape (n,)
        True for the end-edge ribbons.
    edges : tuple of bool
        Whether the (left, right) end is a straight end edge.
    grips : ndarray, shape (2, 2)
        Left and right grip points on the boundary centre line (mm): the tip of a
        pointed end, the midpoint of an end edge's corners.
    x_span : float
        Grip-to-grip distance of the flat outline, ``X_span`` (mm).
    centre : ndarray, shape (2,)
        Midpoint of the two grips (mm); the deformed sheet is placed so that it
        stays put.
    symmetric : bool
        Whether the precursor is mirror-symmetric about the line through its grips
        (then the lower half is the exact mirror image of the upper one).
    boundary_width : float
        ``w_b`` (mm).
    """

    upper: Half
    lower: Half
    top: Joints
    bottom: Joints
    lengths: np.ndarray
    widths: np.ndarray
    ribbon_x: np.ndarray
    end_edge: np.ndarray
    edges: tuple[bool, bool]
    grips: np.ndarray
    x_span: float
    centre: np.ndarray
    symmetric: bool
    boundary_width: float

    @property
    def n_ribbons(self) -> int:
        """Number of ribbons, end-edge ribbons included."""
        return int(self.lengths.size)

    def end_y_range(self, half: int, side: int) -> tuple[float, float]:
        """Reachable Y of one end of a half (mm).

        ``half`` is +1 (upper) or -1 (lower), ``side`` 0 (left) or 1 (right). A
        pointed end is held at the grip; an end-edge corner lies between the grip
        axis (edge chord 0) and the flat corner (chord = edge length).
        """
        grip_y = float(self.grips[side, 1])
        if not self.edges[side]:
            return grip_y, grip_y
        pts = self.upper.points if half > 0 else self.lower.points
        corner = float(pts[-1, 1] if side else pts[0, 1])
        return min(grip_y, corner), max(grip_y, corner)

    def max_strain(self) -> float:
        """Strain at which the shorter half would be pulled straight, end to end.

        An upper bound: each half is straight along the shortest line its ends
        can reach (end-edge corners may move towards the grip axis).
        """
        gap = float(self.grips[1, 0] - self.grips[0, 0])
        out = np.inf
        for sign, half in ((1, self.upper), (-1, self.lower)):
            lo_l, hi_l = self.end_y_range(sign, 0)
            lo_r, hi_r = self.end_y_range(sign, 1)
            dy = max(lo_l - hi_r, lo_r - hi_l, 0.0)
            reach = np.sqrt(max(half.length**2 - dy**2, 0.0))
            out = min(out, (reach - gap) / self.x_span)
        return float(out)


# --------------------------------------------------------------------------
# reference geometry
# --------------------------------------------------------------------------


def _grip_point(outline: np.ndarray, side: int, tol: float) -> np.ndarray:
    """The point a grip holds: the X-extreme of the outline (``side`` -1 left, +1 right).

    A pointed end is held at its tip; a straight end edge at its midpoint, so the
    two halves of that edge can still rotate about it (a jaw clamping the whole
    edge would forbid any stretch of an inextensible boundary).
    """
    x = outline[:, 0] * side
    near = outline[x >= x.max() - tol]
    return np.array([near[0, 0], 0.5 * (near[:, 1].min() + near[:, 1].max())])


def _extreme_run(ring: np.ndarray, side: int, tol: float) -> np.ndarray:
    """Consecutive vertices of a closed polyline on its X-extreme line.

    Starting from the vertex of extreme X (``side`` -1 left, +1 right), walk both
    ways round the ring while the next vertex stays on a straight line
    perpendicular to X: the step to it leans by at most ``END_EDGE_SLOPE``
    (``|dx| <= tol + END_EDGE_SLOPE |dy|``) and it lies within
    ``tol + END_EDGE_SLOPE |y - y_k|`` of the extreme ``x_k``. A straight edge is
    taken whole (however many vertices it has); a round end yields a run a few
    hundredths of a millimetre long; a curve leaving a corner stops the run at
    the corner.

    Returns
    -------
    ndarray of int
        Vertex indices of the run, in ring order.
    """
    n = ring.shape[0]
    x = ring[:, 0] * side
    y = ring[:, 1]
    k = int(np.argmax(x))

    def on_line(i: int, j: int) -> bool:
        step = abs(x[j] - x[i]) <= tol + END_EDGE_SLOPE * abs(y[j] - y[i])
        return step and x[k] - x[j] <= tol + END_EDGE_SLOPE * abs(y[j] - y[k])

    after: list[int] = []
    i = k
    while len(after) < n - 1 and on_line(i, (i + 1) % n):
        i = (i + 1) % n
        after.append(i)
    before: list[int] = []
    i = k
    while len(before) + len(after) < n - 1 and on_line(i, (i - 1) % n):
        i = (i - 1) % n
        before.append(i)
    return np.array(before[::-1] + [k] + after, dtype=int)


def end_edges(
    outline: np.ndarray, boundary_width: float
) -> tuple[tuple[float, float] | None, tuple[float, float] | None]:
    """The straight end edges of an outline, which the forward model treats as ribbons.

    An end edge is the run of consecutive outline vertices on the X-extreme line
    (:func:`_extreme_run`: each step and the whole run perpendicular to X within
    ``1e-7 X_span`` plus a lean of ``END_EDGE_SLOPE``) whose Y-extent exceeds
    ``END_EDGE_MIN_WIDTHS * boundary_width``. It does not matter how the edge is
    drawn: one segment (``inverse.close_upper_half``), several collinear ones
    (``basic_units.curved_rectangle_outline`` puts a vertex at the grip), or a chain
    of DXF lines.

    Parameters
    ----------
    outline : ndarray, shape (n, 2)
        Closed outline, first point not repeated (mm).
    boundary_width : float
        ``w_b`` (mm).

    Returns
    -------
    left, right : tuple of float or None
        ``(y_min, y_max)`` of each end edge of the outline (mm), or None where
        that end is pointed (or its straight part is too short).
    """
    outline = np.asarray(outline, dtype=float)
    tol = _GRIP_REL_TOL * float(np.ptp(outline[:, 0]))
    out = []
    for side in (-1, 1):
        ys = outline[_extreme_run(outline, side, tol), 1]
        lo, hi = float(ys.min()), float(ys.max())
        out.append((lo, hi) if hi - lo > END_EDGE_MIN_WIDTHS * boundary_width else None)
    return out[0], out[1]


def _ring_sampler(ring: np.ndarray):
    """Arc-length parametrisation of a closed polyline (first point not repeated)."""
    closed = np.vstack([ring, ring[:1]])
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    perimeter = cum[-1]

    def at(s: np.ndarray) -> np.ndarray:
        s = np.mod(s, perimeter)
        return np.column_stack([np.interp(s, cum, closed[:, 0]), np.interp(s, cum, closed[:, 1])])

    return at, perimeter


def _half(points: np.ndarray) -> Half:
    d = np.diff(points, axis=0)
    h = np.hypot(d[:, 0], d[:, 1])
    theta0 = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return Half(points=points, h=h, theta0=theta0)


def _joints(half: Half, ends: np.ndarray) -> Joints:
    """Join each ribbon end rigidly to the nearest segment of ``half``."""
    a = half.points[:-1]
    e = np.diff(half.points, axis=0) / half.h[:, None]
    rel = ends[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("nkd,kd->nk", rel, e), 0.0, half.h[None, :])
    foot = a[None, :, :] + t[..., None] * e[None, :, :]
    dist = np.hypot(*(ends[:, None, :] - foot).transpose(2, 0, 1))
    seg = np.argmin(dist, axis=1)
    r = ends - a[seg]
    es = e[seg]
    offset = np.column_stack([np.sum(r * es, axis=1), es[:, 0] * r[:, 1] - es[:, 1] * r[:, 0]])
    return Joints(segment=seg, offset=offset, ends=ends)


def _with_end_joints(joints: Joints, half: Half, edges: tuple[bool, bool]) -> Joints:
    """Prepend / append the end-edge ribbons' ends: the half's first / last vertex."""
    seg, off, ends = [joints.segment], [joints.offset], [joints.ends]
    last = half.h.size - 1
    if edges[0]:
        seg.insert(0, np.array([0]))
        off.insert(0, np.zeros((1, 2)))
        ends.insert(0, half.points[:1])
    if edges[1]:
        seg.append(np.array([last]))
        off.append(np.array([[half.h[last], 0.0]]))
        ends.append(half.points[-1:])
    return Joints(
        segment=np.concatenate(seg), offset=np.concatenate(off), ends=np.concatenate(ends)
    )


def _edge_corners(
    ring: np.ndarray, side: int, tol: float, w_b: float, x_outer: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """Top and bottom corners of an end edge on the boundary centre line (mm), or None.

    The centre line is the outline inset by ``w_b / 2`` (mitre joins), so the
    inset of the edge is again a straight edge on the centre line's X-extreme;
    its end vertices are the corners, put on one common X (they differ by
    rounding, or by the lean :data:`END_EDGE_SLOPE` allows). Acute corners
    shorten it by ``(w_b / 2) cot(alpha / 2)`` each: if less than ``w_b / 2`` of
    it is left (or the centre line's extreme is not that edge), None, and the end
    stays part of the in-plane boundary.
    """
    run = ring[_extreme_run(ring, side, tol)]
    top = run[np.argmax(run[:, 1])].copy()
    bottom = run[np.argmin(run[:, 1])].copy()
    x = 0.5 * (top[0] + bottom[0])
    if top[1] - bottom[1] <= 0.5 * w_b or abs(x - (x_outer - side * 0.5 * w_b)) > 0.25 * w_b:
        return None
    top[0] = bottom[0] = x
    return top, bottom


def reference(precursor: Precursor, samples: int, end_edge_ribbons: bool = False) -> Reference:
    """Discretise a precursor's boundary ribbon for the forward model.

    Parameters
    ----------
    precursor : Precursor
    samples : int
        Number of segments ``N`` per half of the boundary centre line (>= 8).
    end_edge_ribbons : bool
        Treat the outline's straight end edges (:func:`end_edges`) as ribbons
        between their corners; False (default) keeps them in the in-plane
        boundary, gripped at their midpoint (each half then runs from grip point
        to grip point).

    Returns
    -------
    Reference

    Raises
    ------
    DesignError
        If the precursor has fewer than two ribbons or its boundary cannot be split
        at the grips.
    """
    ribbons = precursor.ribbons
    if len(ribbons) < 2:
        raise DesignError(
            f"the forward model needs at least two ribbons, and this sheet has {len(ribbons)}: "
            "make the ribbons narrower (more of them), or allow shorter slits (min_slit_length)"
        )
    outline = np.asarray(precursor.outline, dtype=float)
    x0, _, x1, _ = precursor.bounds
    x_span = x1 - x0
    tol = _GRIP_REL_TOL * x_span
    w_b = precursor.boundary_width
    spans = end_edges(outline, w_b) if end_edge_ribbons else (None, None)
    centre_poly = precursor.polygon.buffer(-0.5 * w_b, join_style="mitre", mitre_limit=10.0)
    if centre_poly.geom_type == "MultiPolygon":
        centre_poly = max(centre_poly.geoms, key=lambda g: g.area)
    if centre_poly.is_empty:
        raise DesignError("the boundary ribbon is wider than the sheet")
    ring_line = orient(centre_poly, 1.0).exterior
    ring = np.asarray(ring_line.coords)[:-1]
    at, perimeter = _ring_sampler(ring)
    corners = [
        None if spans[k] is None else _edge_corners(ring, side, tol, w_b, (x0, x1)[k])
        for k, side in enumerate((-1, 1))
    ]
    edges = (corners[0] is not None, corners[1] is not None)
    # where each half starts (left) and ends (right) on the centre line: the
    # grip point of a pointed end, the corners of an end edge
    ends_top, ends_bottom, s_top, s_bottom, grip_points = [], [], [], [], []
    for k, side in enumerate((-1, 1)):
        corner = corners[k]
        if corner is not None:  # edges[k]
            top, bottom = corner
            s_top.append(ring_line.project(Point(top)))
            s_bottom.append(ring_line.project(Point(bottom)))
            grip_points.append(0.5 * (top + bottom))
        else:
            s = ring_line.project(Point(_grip_point(outline, side, tol)))
            top = bottom = at(np.array([s]))[0]
            s_top.append(s)
            s_bottom.append(s)
            grip_points.append(top)
        ends_top.append(top)
        ends_bottom.append(bottom)
    # counter-clockwise from the right end runs over the top to the left end
    len_upper = (s_top[0] - s_top[1]) % perimeter
    len_lower = (s_bottom[1] - s_bottom[0]) % perimeter
    if min(len_upper, len_lower) <= 0.0:
        raise DesignError("cannot split the boundary ribbon at the grips")
    u = np.linspace(0.0, 1.0, samples + 1)
    upper_pts = at(s_top[1] + u * len_upper)[::-1]
    lower_pts = at(s_bottom[0] + u * len_lower)
    # make the grip points / corners themselves exactly the end vertices
    upper_pts[0], upper_pts[-1] = ends_top
    lower_pts[0], lower_pts[-1] = ends_bottom
    grips = np.array(grip_points)
    centre = 0.5 * (grips[0] + grips[1])

    top_ends = np.array([[r.x, r.y_end] for r in ribbons])
    bottom_ends = np.array([[r.x, r.y_start] for r in ribbons])
    axis_y = centre[1]
    sym_tol = _SYMMETRY_REL_TOL * x_span
    symmetric = bool(
        abs(grips[0, 1] - grips[1, 1]) <= sym_tol
        and abs(len_upper - len_lower) <= sym_tol
        # the halves are resampled independently from the polygon, so their
        # vertices match only to the polygon's own resolution
        and np.max(np.abs(mirror(upper_pts, axis_y) - lower_pts)) <= 1e3 * sym_tol
        and np.max(np.abs(top_ends[:, 1] + bottom_ends[:, 1] - 2.0 * axis_y)) <= sym_tol
    )
    upper = _half(upper_pts)
    if symmetric:
        lower = Half(points=mirror(upper_pts, axis_y), h=upper.h.copy(), theta0=-upper.theta0)
        bottom_ends = mirror(top_ends, axis_y)
    else:
        lower = _half(lower_pts)
    n_edge = (int(edges[0]), int(edges[1]))

    def with_edges(values: np.ndarray, left, right) -> np.ndarray:
        parts = [[left]] * n_edge[0] + [values] + [[right]] * n_edge[1]
        return np.concatenate(parts)

    edge_len = [float(ends_top[k][1] - ends_bottom[k][1]) for k in (0, 1)]
    return Reference(
        upper=upper,
        lower=lower,
        top=_with_end_joints(_joints(upper, top_ends), upper, edges),
        bottom=_with_end_joints(_joints(lower, bottom_ends), lower, edges),
        lengths=with_edges(np.array([r.length for r in ribbons]), *edge_len),
        widths=with_edges(np.array([r.width for r in ribbons]), w_b, w_b),
        ribbon_x=with_edges(np.array([r.x for r in ribbons]), grips[0, 0], grips[1, 0]),
        end_edge=with_edges(np.zeros(len(ribbons), dtype=bool), True, True),
        edges=edges,
        grips=grips,
        x_span=x_span,
        centre=centre,
        symmetric=symmetric,
        boundary_width=w_b,
    )


def mirror(points: np.ndarray, axis_y: float) -> np.ndarray:
    """Mirror image of points, shape (k, 2), in the line ``y = axis_y`` (mm)."""
    out = points.copy()
    out[:, 1] = 2.0 * axis_y - out[:, 1]
    return out


def grip_gap(ref: Reference) -> float:
    """X-distance between the grip points of the boundary centre line (mm)."""
    return float(ref.grips[1, 0] - ref.grips[0, 0])


def reach_hint(ref: Reference) -> str:
    """Why a sheet with end-edge ribbons may stretch so little (for error messages)."""
    if not any(ref.edges):
        return ""
    return (
        "; its straight end edges are ribbons whose corners the grips hold at their x, so "
        "only the boundary between the corners takes up the stretch (end_edges='boundary' "
        "models them as in-plane boundary gripped at their midpoint instead)"
    )
