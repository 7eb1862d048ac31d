"""Mechanics of the boundary ribbon: its discretisation, the kinematic (affine) map
and the energy-based equilibrium of the stretched sheet.

The boundary ribbon is modelled by its centre line (the outline inset by
``w_b / 2``), split into an *upper* and a *lower* half, each running from the
left end of the sheet to the right end. At a pointed end both halves start at
the grip point, and so they do at a straight *end edge* (an outline edge
perpendicular to X at an X-extreme, see :func:`end_edges`), gripped at its
midpoint, unless end edges are modelled as ribbons: then the halves start at
the edge's two corners, and the edge itself is an extra discrete ribbon between
them. A half is a chain of ``N`` inextensible straight segments; its unknowns
are the segments' tangent angles ``theta_j``, so every segment keeps its length
exactly. Each
discrete ribbon's end is joined rigidly to the segment nearest to it: the
joint's offset from the segment's start is fixed in the segment's frame.

Units: mm, N, N*mm (energies), radians. Shapes are given as ``(N,)`` for
per-segment arrays and ``(n,)`` for per-ribbon arrays (``n`` ribbons, end-edge
ribbons included).
See ``docs/forward-model.md`` for the derivation.
"""

from __future__ import annotations

import contextlib
import ctypes
import sys
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize
from shapely.geometry import Point
from shapely.geometry.polygon import orient

from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.mechanics import elastica

#: Points closer than this fraction of the sheet's X-span to the X-extreme count as
#: part of a grip (a straight end edge is gripped at its midpoint).
_GRIP_REL_TOL = 1e-7

#: An end edge may lean from the Y direction by this slope (dx/dy) and still count
#: as perpendicular to X: hand-drawn or rotated DXF outlines carry such noise
#: (0.02 mm over a 20 mm edge), while a round end within it would need a radius
#: of curvature above ``w_b / (2 * slope)`` along the whole edge, i.e. be flat.
END_EDGE_SLOPE = 1e-3

#: A straight end edge becomes an end-edge ribbon only if it is longer than this
#: many boundary widths (outer outline, corner to corner): shorter, it is mostly
#: the boundary ribbon's own corners and stays part of the in-plane boundary.
END_EDGE_MIN_WIDTHS = 2.0

#: A precursor is treated as mirror-symmetric about its grip axis if its boundary
#: and its ribbon ends match their mirror images to this fraction of the X-span.
_SYMMETRY_REL_TOL = 1e-7

#: Ribbons may not shorten their chord below this fraction of their length: the
#: ends would touch (the model has no self-contact).
_MIN_CHORD_RATIO = 1e-3

#: A ribbon counts as buckled iff its chord is shorter than its length by more
#: than this relative amount (below it the elastica is flat to ~1e-4 of l in
#: apex height, and the solver's constraint tolerance is ~1e-12).
BUCKLED_RTOL = 1e-8

#: SLSQP settings. The objective is scaled to O(1-10); its rounding noise is
#: ~1e-14, so a tighter ftol than 1e-11 makes SLSQP wander at the noise level.
_SLSQP_FTOL = 1e-11
_SLSQP_MAXITER = 200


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


@dataclass(frozen=True)
class Configuration:
    """A deformed state of the boundary and the ribbon ends.

    Attributes
    ----------
    upper, lower : ndarray, shape (N + 1, 2)
        Deformed vertices of the two halves (mm).
    top, bottom : ndarray, shape (n, 2)
        Deformed ribbon ends (mm).
    top_tangent, bottom_tangent : ndarray, shape (n, 2)
        Unit tangent (left-to-right) of the boundary segment at each ribbon end.
    energy_boundary : float
        In-plane bending energy of the boundary ribbon (N*mm).
    theta : ndarray, shape (2N,)
        Segment angles of the upper then the lower half (rad).
    state : ndarray
        The solver state to continue from: ``theta``, followed by the left
        end-edge ribbon's chord (mm) when the left end is an end edge.
    scale : float or None
        Y-scale ``s`` of the kinematic map (None for the energy model).
    """

    upper: np.ndarray
    lower: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    top_tangent: np.ndarray
    bottom_tangent: np.ndarray
    energy_boundary: float
    theta: np.ndarray
    state: np.ndarray
    scale: float | None


# --------------------------------------------------------------------------
# BLAS threads
# --------------------------------------------------------------------------

_OPENBLAS_SETTERS = (
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),
    ("openblas_set_num_threads", "openblas_get_num_threads"),
)


def _openblas_libraries() -> list:
    """(set, get) thread-count functions of every OpenBLAS loaded in this process."""
    if not sys.platform.startswith("linux"):
        return []
    try:
        with open("/proc/self/maps", encoding="utf-8") as fh:
            paths = sorted({ln.split()[-1] for ln in fh if "openblas" in ln.lower() and "/" in ln})
    except OSError:
        return []
    found = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _OPENBLAS_SETTERS:
            if hasattr(lib, set_name) and hasattr(lib, get_name):
                found.append((getattr(lib, set_name), getattr(lib, get_name)))
                break
    return found


@contextlib.contextmanager
def single_threaded_blas():
    """Run the block with one BLAS thread, restoring the previous count afterwards.

    The energy model's linear algebra is on ~100x100 matrices, where OpenBLAS's
    thread start-up and spin-waiting cost more than the arithmetic: on a loaded
    2-core machine a sweep ran 10-50x slower threaded. Uses threadpoolctl when it
    is installed, else OpenBLAS's own setter via ctypes (a no-op where neither
    is found).
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        libs = _openblas_libraries()
        before = [get() for _, get in libs]
        for set_threads, _ in libs:
            set_threads(1)
        try:
            yield
        finally:
            for (set_threads, _), n in zip(libs, before, strict=True):
                set_threads(n)
    else:
        with threadpool_limits(limits=1, user_api="blas"):
            yield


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

    after = []
    i = k
    while len(after) < n - 1 and on_line(i, (i + 1) % n):
        i = (i + 1) % n
        after.append(i)
    before = []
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
    (``forward.curved_rectangle_outline`` puts a vertex at the grip), or a chain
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


def _mirror(points: np.ndarray, axis_y: float) -> np.ndarray:
    out = points.copy()
    out[:, 1] = 2.0 * axis_y - out[:, 1]
    return out


def _edge_corners(ring: np.ndarray, side: int, tol: float, w_b: float, x_outer: float):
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
        raise DesignError("the forward model needs at least two ribbons")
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
    ends_top, ends_bottom, s_top, s_bottom, grips = [], [], [], [], []
    for k, side in enumerate((-1, 1)):
        if edges[k]:
            top, bottom = corners[k]
            s_top.append(ring_line.project(Point(top)))
            s_bottom.append(ring_line.project(Point(bottom)))
            grips.append(0.5 * (top + bottom))
        else:
            s = ring_line.project(Point(_grip_point(outline, side, tol)))
            top = bottom = at(np.array([s]))[0]
            s_top.append(s)
            s_bottom.append(s)
            grips.append(top)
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
    grips = np.array(grips)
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
        and np.max(np.abs(_mirror(upper_pts, axis_y) - lower_pts)) <= 1e3 * sym_tol
        and np.max(np.abs(top_ends[:, 1] + bottom_ends[:, 1] - 2.0 * axis_y)) <= sym_tol
    )
    upper = _half(upper_pts)
    if symmetric:
        lower = Half(points=_mirror(upper_pts, axis_y), h=upper.h.copy(), theta0=-upper.theta0)
        bottom_ends = _mirror(top_ends, axis_y)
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


# --------------------------------------------------------------------------
# geometry of a deformed half
# --------------------------------------------------------------------------


def _chain(start: np.ndarray, h: np.ndarray, theta: np.ndarray) -> np.ndarray:
    steps = h[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])
    return start + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])


def _joint_positions(points: np.ndarray, theta: np.ndarray, joints: Joints) -> np.ndarray:
    j = joints.segment
    c, s = np.cos(theta[j]), np.sin(theta[j])
    dx, dy = joints.offset[:, 0], joints.offset[:, 1]
    return points[j] + np.column_stack([c * dx - s * dy, s * dx + c * dy])


def _joint_jacobian(h, theta, joints: Joints, before: np.ndarray):
    """d(joint x, y)/d(theta), each of shape (n, N); ``before[i, k] = k < segment_i``."""
    j = joints.segment
    c, s = np.cos(theta), np.sin(theta)
    jx = before * (-h * s)[None, :]
    jy = before * (h * c)[None, :]
    dx, dy = joints.offset[:, 0], joints.offset[:, 1]
    rows = np.arange(j.size)
    jx[rows, j] += -s[j] * dx - c[j] * dy
    jy[rows, j] += c[j] * dx - s[j] * dy
    return jx, jy


def _stiffness_matrix(half: Half) -> np.ndarray:
    """``H`` with ``int (kappa - kappa_0)^2 ds = dtheta^T H dtheta`` (1/mm), shape (N, N).

    Discrete rod: curvature change ``(dtheta_k - dtheta_{k-1}) / l_k`` at interior
    vertices over the dual length ``l_k = (h_{k-1} + h_k) / 2``; at each grip the
    tangent is held (clamp), which adds ``dtheta^2 / (h / 2)`` for the end segment.
    """
    h = half.h
    n = h.size
    inv = 1.0 / np.concatenate([[0.5 * h[0]], 0.5 * (h[:-1] + h[1:]), [0.5 * h[-1]]])
    hmat = np.zeros((n, n))
    idx = np.arange(n)
    hmat[idx, idx] = inv[:-1] + inv[1:]
    hmat[idx[:-1], idx[1:]] = -inv[1:-1]
    hmat[idx[1:], idx[:-1]] = -inv[1:-1]
    return hmat


def bending_energy(half: Half, theta: np.ndarray, stiffness: float) -> float:
    """In-plane bending energy ``(B_b / 2) int (kappa - kappa_0)^2 ds`` of one half (N*mm).

    The same sum as ``dtheta^T H dtheta / 2`` (:func:`_stiffness_matrix`), in O(N).
    """
    d = theta - half.theta0
    h = half.h
    inner = np.sum(np.diff(d) ** 2 / (0.5 * (h[:-1] + h[1:])))
    ends = d[0] ** 2 / (0.5 * h[0]) + d[-1] ** 2 / (0.5 * h[-1])
    return float(0.5 * stiffness * (inner + ends))


def _tangents(theta: np.ndarray, joints: Joints) -> np.ndarray:
    t = theta[joints.segment]
    return np.column_stack([np.cos(t), np.sin(t)])


# --------------------------------------------------------------------------
# kinematic model
# --------------------------------------------------------------------------


def _polyline_length(points: np.ndarray, sx: float, sy: float) -> float:
    d = np.diff(points, axis=0)
    return float(np.hypot(sx * d[:, 0], sy * d[:, 1]).sum())


def kinematic(ref: Reference, strain: float, boundary_stiffness: float) -> Configuration:
    """Affine map ``(x, y) -> (a x, s y)`` about the grip centre.

    ``a`` makes the grip distance ``(1 + eps) X_span``: the grips hold the outline,
    which lies ``w_b / 2`` outside the mapped centre line, so
    ``a = 1 + eps X_span / D_0`` with ``D_0`` the centre line's grip distance
    (``a = 1 + eps`` for ``w_b -> 0``). ``s`` is the root in (0, 1] of "boundary
    length unchanged", the length of the two halves; end edges are not part of
    it (they are ribbons, and their corners, the halves' ends, scale with ``s``
    like every ribbon end). Every ribbon chord, end edges included, becomes
    ``s l``.

    Raises
    ------
    DesignError
        If no ``s`` in (0, 1] preserves the boundary length.
    """
    sx = 1.0 + strain * ref.x_span / _grip_gap(ref)
    pts = (ref.upper.points, ref.lower.points)
    target = sum(_polyline_length(p, 1.0, 1.0) for p in pts)

    def excess(sy: float) -> float:
        return sum(_polyline_length(p, sx, sy) for p in pts) - target

    if excess(0.0) >= 0.0:
        raise DesignError(
            f"strain {strain:g} is beyond what the kinematic model can represent: the "
            "affine map lengthens the boundary ribbon even when it flattens the sheet "
            f"completely (it allows at most {_kinematic_limit(ref):.4g}); use the energy model"
            + reach_hint(ref)
        )
    sy = 1.0 if strain == 0.0 else float(optimize.brentq(excess, 0.0, 1.0, xtol=1e-15))

    def mapped(p: np.ndarray) -> np.ndarray:
        return ref.centre + (p - ref.centre) * np.array([sx, sy])

    upper, lower = mapped(ref.upper.points), mapped(ref.lower.points)
    theta_u = _angles_near(upper, ref.upper.theta0)
    theta_l = _angles_near(lower, ref.lower.theta0)
    energy = bending_energy(ref.upper, theta_u, boundary_stiffness)
    energy += bending_energy(ref.lower, theta_l, boundary_stiffness)
    theta = np.concatenate([theta_u, theta_l])
    return Configuration(
        upper=upper,
        lower=lower,
        top=mapped(ref.top.ends),
        bottom=mapped(ref.bottom.ends),
        top_tangent=_tangents(theta_u, ref.top),
        bottom_tangent=_tangents(theta_l, ref.bottom),
        energy_boundary=energy,
        theta=theta,
        state=_state(ref, theta, upper[0, 1] - lower[0, 1]),
        scale=sy,
    )


def reach_hint(ref: Reference) -> str:
    """Why a sheet with end-edge ribbons may stretch so little (for error messages)."""
    if not any(ref.edges):
        return ""
    return (
        "; its straight end edges are ribbons whose corners the grips hold at their x, so "
        "only the boundary between the corners takes up the stretch (end_edges='boundary' "
        "models them as in-plane boundary gripped at their midpoint instead)"
    )


def _state(ref: Reference, theta: np.ndarray, left_chord: float) -> np.ndarray:
    """Solver state: the angles, then the left end-edge chord if there is one."""
    return np.append(theta, left_chord) if ref.edges[0] else theta.copy()


def _angles_near(points: np.ndarray, theta0: np.ndarray) -> np.ndarray:
    """Segment angles of a polyline, on the same branch as ``theta0``."""
    d = np.diff(points, axis=0)
    raw = np.arctan2(d[:, 1], d[:, 0])
    return theta0 + np.angle(np.exp(1j * (raw - theta0)))


def _grip_gap(ref: Reference) -> float:
    """X-distance between the grip points of the boundary centre line (mm)."""
    return float(ref.grips[1, 0] - ref.grips[0, 0])


def _kinematic_limit(ref: Reference) -> float:
    """Largest strain for which the kinematic map exists: ``a sum |dx| = L``."""
    pts = (ref.upper.points, ref.lower.points)
    total = sum(_polyline_length(p, 1.0, 1.0) for p in pts)
    along = sum(_polyline_length(p, 1.0, 0.0) for p in pts)
    return (total / along - 1.0) * _grip_gap(ref) / ref.x_span


# --------------------------------------------------------------------------
# energy model
# --------------------------------------------------------------------------


class _EnergyProblem:
    """Scaled SLSQP problem for the equilibrium at one strain.

    Variables are whitened angle changes ``z = C^T (theta - theta_0)`` with
    ``C C^T`` the (scaled) boundary stiffness matrix, so the boundary energy is
    exactly ``|z|^2 / 2`` and SLSQP's initial identity Hessian is already the
    dominant part of the true one. When the left end is an end edge, its chord
    is one more variable, ``v = (c_L - l_L) / X_span``: the halves then start at
    its corners ``(x_grip, y_axis +- c_L / 2)`` instead of at a fixed grip point.
    At a right end edge the halves' ends are held in X only, and (without the
    mirror symmetry) symmetric about the grip axis.
    """

    def __init__(self, ref: Reference, boundary_stiffness: float, ribbon_stiffness: np.ndarray):
        self.ref = ref
        self.halves = (ref.upper,) if ref.symmetric else (ref.upper, ref.lower)
        self.n_seg = ref.upper.h.size
        self.scale_len = ref.x_span
        self.scale_energy = boundary_stiffness / ref.x_span
        self.bb = boundary_stiffness
        self.bd = ribbon_stiffness
        self.euler = np.asarray(elastica.end_load(0.0, ref.lengths, ribbon_stiffness))
        chol_t, inv_t = [], []
        # with the mirror symmetry only the upper half is solved for, but the lower
        # half bends by as much: its energy is counted twice
        weight = 2.0 if ref.symmetric else 1.0
        for half in self.halves:
            hmat = _stiffness_matrix(half) * (weight * boundary_stiffness / self.scale_energy)
            chol = linalg.cholesky(hmat, lower=True)
            chol_t.append(chol.T)
            inv_t.append(linalg.solve_triangular(chol, np.eye(half.h.size), lower=True).T)
        self.w = linalg.block_diag(*inv_t)  # theta - theta0 = W z
        self.w_inv = linalg.block_diag(*chol_t)  # z = W^-1 (theta - theta0)
        self.theta0 = np.concatenate([h.theta0 for h in self.halves])
        self.n_z = self.w.shape[0]
        self.free_left = bool(ref.edges[0])
        self.n_var = self.n_z + int(self.free_left)
        seg = np.arange(self.n_seg)
        self.before_top = seg[None, :] < ref.top.segment[:, None]
        self.before_bottom = seg[None, :] < ref.bottom.segment[:, None]
        self._key = None
        self.strain = 0.0

    def set_strain(self, strain: float):
        self.strain = strain
        shift = np.array([0.5 * strain * self.ref.x_span, 0.0])
        self.left = self.ref.grips[0] - shift
        self.right = self.ref.grips[1] + shift
        self._key = None

    def _starts(self, x: np.ndarray):
        """Left ends of the upper and lower half (mm)."""
        if not self.free_left:
            return self.left, self.left
        half_chord = 0.5 * (self.ref.lengths[0] + self.scale_len * x[self.n_z])
        return self.left + [0.0, half_chord], self.left - [0.0, half_chord]

    # -- geometry and its derivatives, cached per x --------------------------

    def _eval(self, x: np.ndarray):
        key = x.tobytes()
        if key == self._key:
            return self._cache
        ref, n = self.ref, self.n_seg
        theta = self.theta0 + self.w @ x[: self.n_z]
        start_u, start_l = self._starts(x)
        th_u = theta[:n]
        pts_u = _chain(start_u, ref.upper.h, th_u)
        top = _joint_positions(pts_u, th_u, ref.top)
        jx_t, jy_t = _joint_jacobian(ref.upper.h, th_u, ref.top, self.before_top)
        if ref.symmetric:
            axis = ref.centre[1]
            chord = 2.0 * (top[:, 1] - axis)
            dchord = 2.0 * jy_t
            # a change of the left chord moves every upper joint by half of it in Y
            dchord_v = np.full(chord.size, self.scale_len)
        else:
            th_l = theta[n:]
            pts_l = _chain(start_l, ref.lower.h, th_l)
            bottom = _joint_positions(pts_l, th_l, ref.bottom)
            jx_b, jy_b = _joint_jacobian(ref.lower.h, th_l, ref.bottom, self.before_bottom)
            vec = top - bottom
            chord = np.hypot(vec[:, 0], vec[:, 1])
            u = vec / np.maximum(chord, 1e-300)[:, None]
            dchord = np.hstack(
                [
                    u[:, :1] * jx_t + u[:, 1:] * jy_t,
                    -(u[:, :1] * jx_b + u[:, 1:] * jy_b),
                ]
            )
            dchord_v = u[:, 1] * self.scale_len
        ends = [(pts_u[-1], ref.upper.h, th_u, 0.5)]
        if not ref.symmetric:
            ends.append((pts_l[-1], ref.lower.h, th_l, -0.5))
        self._cache = (theta, chord, dchord, dchord_v, ends)
        self._key = key
        return self._cache

    def _full_jacobian(self, d_theta: np.ndarray, d_v: np.ndarray) -> np.ndarray:
        """Jacobian in the solver variables from one in the angles (and ``v``)."""
        jac = d_theta @ self.w
        if self.free_left:
            jac = np.hstack([jac, d_v[:, None]])
        return jac

    def ribbon_energy(self, chord: np.ndarray):
        """Energy and dU/dc of each ribbon, continued linearly past ``c = l``.

        For ``c >= l`` the inextensible ribbon is straight; the constraint ``c <= l``
        keeps the solution there, and continuing ``U`` with the Euler-load slope
        (instead of 0) keeps the objective C^1 for SLSQP's trial steps.
        """
        ell = self.ref.lengths
        c = np.maximum(chord, _MIN_CHORD_RATIO * ell)
        buckled = c < ell
        u = -self.euler * (c - ell)
        du = -self.euler.copy()
        if np.any(buckled):
            ub, dub = elastica.energy_from_chord(c[buckled], ell[buckled], self.bd[buckled])
            u[buckled] = ub
            du[buckled] = dub
        return u, du

    # -- SLSQP callbacks ----------------------------------------------------

    def fun(self, x):
        _, chord, dchord, dchord_v, _ = self._eval(x)
        z = x[: self.n_z]
        u, du = self.ribbon_energy(chord)
        f = 0.5 * z @ z + u.sum() / self.scale_energy
        g = z + self.w.T @ (dchord.T @ du) / self.scale_energy
        if self.free_left:
            g = np.append(g, dchord_v @ du / self.scale_energy)
        return f, g

    def _end_rows(self, x, jacobian: bool):
        """Closure residuals (mm) and, if asked, their angle and ``v`` derivatives.

        A pointed right end is held at the grip point (x and y); an end edge's
        corners only at the grip's x, plus (two halves solved) their symmetry
        about the grip axis.
        """
        _, _, _, _, ends = self._eval(x)
        n, n_theta = self.n_seg, self.w.shape[0]
        free_right = self.ref.edges[1]
        res, d_theta, d_v = [], [], []
        for k, (p, h, th, dy_dv) in enumerate(ends):
            res.append(p[0] - self.right[0])
            if not free_right:
                res.append(p[1] - self.right[1])
            elif k == 1:
                res.append(ends[0][0][1] + p[1] - 2.0 * self.right[1])
            if not jacobian:
                continue
            jx = np.zeros(n_theta)
            jy = np.zeros(n_theta)
            jx[k * n : (k + 1) * n] = -h * np.sin(th)
            jy[k * n : (k + 1) * n] = h * np.cos(th)
            d_theta.append(jx)
            d_v.append(0.0)
            if not free_right:
                d_theta.append(jy)
                d_v.append(dy_dv * self.scale_len)
            elif k == 0:
                jy_upper = jy
            else:
                d_theta.append(jy_upper + jy)
                d_v.append(0.0)
        return np.array(res), np.array(d_theta), np.array(d_v)

    def eq(self, x):
        return self._end_rows(x, False)[0] / self.scale_len

    def eq_jac(self, x):
        _, d_theta, d_v = self._end_rows(x, True)
        return self._full_jacobian(d_theta, d_v) / self.scale_len

    def ineq(self, x):
        _, chord, _, _, _ = self._eval(x)
        ell = self.ref.lengths
        return np.concatenate([ell - chord, chord - _MIN_CHORD_RATIO * ell]) / self.scale_len

    def ineq_jac(self, x):
        _, _, dchord, dchord_v, _ = self._eval(x)
        jac = self._full_jacobian(dchord, dchord_v) / self.scale_len
        return np.vstack([-jac, jac])

    # -- solve ----------------------------------------------------------------

    def x_of(self, state: np.ndarray) -> np.ndarray:
        """Solver variables of a :attr:`Configuration.state`."""
        z = self.w_inv @ (state[: self.n_z] - self.theta0)
        if self.free_left:
            z = np.append(z, (state[-1] - self.ref.lengths[0]) / self.scale_len)
        return z

    def solve(self, x0: np.ndarray) -> np.ndarray:
        res = optimize.minimize(
            self.fun,
            x0,
            jac=True,
            method="SLSQP",
            constraints=[
                {"type": "eq", "fun": self.eq, "jac": self.eq_jac},
                {"type": "ineq", "fun": self.ineq, "jac": self.ineq_jac},
            ],
            options={"ftol": _SLSQP_FTOL, "maxiter": _SLSQP_MAXITER},
        )
        x = self._polish(res.x)
        violation = max(np.max(np.abs(self.eq(x))), -min(0.0, np.min(self.ineq(x))))
        if not res.success and not (res.status == 8 or violation < 1e-9):
            raise DesignError(
                f"the energy model found no equilibrium at strain {self.strain:g} "
                f"({res.message}); the strain may exceed what the sheet can reach "
                f"(its boundary is straight at about {self.ref.max_strain():.4g})"
            )
        if violation > 1e-7:
            raise DesignError(
                f"the energy model cannot meet the grip distance at strain {self.strain:g}: "
                f"the boundary ribbon is pulled straight at about {self.ref.max_strain():.4g}"
            )
        _, chord, _, _, _ = self._eval(x)
        if np.any(chord <= _MIN_CHORD_RATIO * self.ref.lengths * (1.0 + 1e-6)):
            raise DesignError(
                f"at strain {self.strain:g} the ends of a ribbon touch (self-contact), which "
                "the forward model does not cover"
            )
        return x

    def _polish(self, x: np.ndarray) -> np.ndarray:
        """Gauss-Newton projection onto the equality and active chord constraints.

        SLSQP meets constraints to its tolerance; two or three minimum-norm
        corrections bring the grip distance and the taut ribbons' ``c = l`` to
        rounding level without moving the energy measurably.
        """
        for _ in range(4):
            _, chord, _, _, _ = self._eval(x)
            active = chord >= self.ref.lengths * (1.0 - 1e-9)
            r = np.concatenate([self.eq(x), -self.ineq(x)[: chord.size][active]])
            if np.max(np.abs(r)) < 1e-15:
                break
            jac = np.vstack([self.eq_jac(x), -self.ineq_jac(x)[: chord.size][active]])
            x = x - np.linalg.lstsq(jac, r, rcond=None)[0]
        return x

    def configuration(self, x: np.ndarray) -> Configuration:
        ref, n = self.ref, self.n_seg
        theta, _, _, _, _ = self._eval(x)
        start_u, start_l = self._starts(x)
        th_u = theta[:n]
        upper = _chain(start_u, ref.upper.h, th_u)
        if ref.symmetric:
            # the mirror y -> 2 a - y maps the angle theta to -theta
            th_l = -th_u
            lower = _mirror(upper, ref.centre[1])
        else:
            th_l = theta[n:]
            lower = _chain(start_l, ref.lower.h, th_l)
        top = _joint_positions(upper, th_u, ref.top)
        bottom = _joint_positions(lower, th_l, ref.bottom)
        energy = bending_energy(ref.upper, th_u, self.bb) + bending_energy(ref.lower, th_l, self.bb)
        theta_all = np.concatenate([th_u, th_l])
        return Configuration(
            upper=upper,
            lower=lower,
            top=top,
            bottom=bottom,
            top_tangent=_tangents(th_u, ref.top),
            bottom_tangent=_tangents(th_l, ref.bottom),
            energy_boundary=energy,
            theta=theta_all,
            state=_state(ref, theta_all, upper[0, 1] - lower[0, 1]),
            scale=None,
        )


class EnergySolver:
    """Energy-based equilibria of one precursor, reused along a strain path.

    Parameters
    ----------
    ref : Reference
    boundary_stiffness : float
        In-plane bending stiffness of the boundary ribbon ``B_b = E t w_b^3 / 12``
        (N*mm^2).
    ribbon_stiffness : ndarray, shape (n,)
        Out-of-plane bending stiffness of each ribbon, end edges included (N*mm^2).
    """

    def __init__(self, ref: Reference, boundary_stiffness: float, ribbon_stiffness: np.ndarray):
        with single_threaded_blas():
            self.problem = _EnergyProblem(ref, boundary_stiffness, ribbon_stiffness)

    def solve(self, strain: float, state_start: np.ndarray | None) -> Configuration:
        """Equilibrium at ``strain``, started from ``state_start`` (or flat).

        Parameters
        ----------
        strain : float
            Applied strain (>= 0).
        state_start : ndarray, optional
            ``Configuration.state`` of a nearby equilibrium.

        Raises
        ------
        DesignError
            If no equilibrium is found (strain beyond reach, ribbon ends touching).
        """
        p = self.problem
        if strain > p.ref.max_strain() * (1.0 - 1e-6):
            raise DesignError(
                f"strain {strain:g} exceeds what the inextensible boundary ribbon allows: "
                f"it is pulled straight at {p.ref.max_strain():.4g}" + reach_hint(p.ref)
            )
        p.set_strain(strain)
        with single_threaded_blas():
            x0 = np.zeros(p.n_var) if state_start is None else p.x_of(state_start)
            return p.configuration(p.solve(x0))
