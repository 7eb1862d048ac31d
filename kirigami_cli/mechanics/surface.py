"""The 3D surface of a stretched sheet: ribbon tilt, ribbon placement, the
Gaussian curvature at the centre and a triangle mesh.

Each discrete ribbon is a planar pinned-pinned elastica (closed form, see
:mod:`kirigami_cli.mechanics.elastica`) whose chord joins its two ends on the deformed,
flat boundary (z = 0). Its plane contains the chord and is tilted by ``alpha1``
from the sheet plane about the chord (paper Eqs. 2-4)::

    point(s) = M + y(s) c + z(s) (cos(alpha1) p + sin(alpha1) e_z)

with ``M`` the chord midpoint, ``c`` the unit chord direction (bottom end to top
end, ~ +Y), ``p = (c_y, -c_x, 0)`` the in-plane normal to the chord (~ +X) and
``(y, z)`` the elastica shape. ``alpha1 = 90 deg`` is an upright ribbon.

Units: mm, radians; curvatures 1/mm, Gaussian curvature 1/mm^2.
"""

from __future__ import annotations

import numpy as np

from kirigami_cli.mechanics import elastica
from kirigami_cli.tolerances import K_ZERO_TOL

#: Number of ribbons nearest the centre used for the local fits of the backbone.
_CENTRE_FIT_RIBBONS = 5


def tilt(
    top: np.ndarray,
    bottom: np.ndarray,
    top_tangent: np.ndarray,
    bottom_tangent: np.ndarray,
    m: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Tilt ``alpha1`` of each ribbon's elastica plane from the joint at its ends.

    At each end the boundary ribbon (unit tangent ``t`` in the sheet plane) twists
    about ``t`` by ``psi``; the rigid joint carries the ribbon's end direction,
    taken along the chord, round the cone of axis ``t``. Matching it with the
    elastica's end tangent, which makes the angle ``alpha_e = 2 arcsin sqrt(m)``
    with the chord, gives ``1 - cos psi = (1 - cos alpha_e) / sin^2 a`` (``a``: angle
    between chord and boundary tangent; ``sin a = cos beta`` for a chord along Y)
    and ``tan alpha1 = cot(psi/2) / sin beta``, evaluated here in vector form. The
    two ends' tilts are averaged (they agree for a mirror-symmetric sheet).

    Where the boundary is too steep (``sin^2 a < m``) no twist reaches the
    elastica's end angle: the joint itself must deform. The model then takes the
    limit of the formula, ``psi = pi``, i.e. the ribbon plane laid down to the sheet
    plane on the side the formula was tending to (``alpha1 = 0`` or ``pi``), which
    is continuous with the valid range; such ribbons are flagged.

    Parameters
    ----------
    top, bottom : ndarray, shape (n, 2)
        Ribbon end points (mm).
    top_tangent, bottom_tangent : ndarray, shape (n, 2)
        Unit tangents of the boundary at the ends.
    m : ndarray, shape (n,)
        Elliptic parameter of each ribbon (0 for a straight ribbon).

    Returns
    -------
    alpha1 : ndarray, shape (n,)
        Tilt in (0, pi) (rad); ``pi/2`` for an unbuckled ribbon.
    fallback : ndarray of bool, shape (n,)
        True where the joint model broke down at either end.
    """
    vec = top - bottom
    c = vec / np.linalg.norm(vec, axis=1)[:, None]
    p = np.column_stack([c[:, 1], -c[:, 0]])
    a_top, f_top = _end_tilt(-c, top_tangent, p, m)
    a_bot, f_bot = _end_tilt(c, bottom_tangent, p, m)
    alpha = np.arctan2(np.sin(a_top) + np.sin(a_bot), np.cos(a_top) + np.cos(a_bot))
    flat = m <= 0.0
    alpha = np.where(flat, 0.5 * np.pi, alpha)
    return alpha, (f_top | f_bot) & ~flat


def _end_tilt(c_in: np.ndarray, t: np.ndarray, p: np.ndarray, m: np.ndarray):
    """Tilt implied by one end; ``c_in`` is the chord direction pointing into the ribbon."""
    ct = np.sum(c_in * t, axis=1)
    perp = c_in - ct[:, None] * t
    sin2a = np.sum(perp * perp, axis=1)
    # 1 - cos(alpha_e) = 2 m
    ratio = np.divide(2.0 * m, sin2a, out=np.full_like(m, np.inf), where=sin2a > 0.0)
    fallback = ratio > 2.0
    cos_psi = np.where(fallback, -1.0, 1.0 - ratio)
    sin_psi = np.sqrt(np.maximum(1.0 - cos_psi * cos_psi, 0.0))
    # twisted end direction u = ct t + cos psi perp + sin psi (t x perp); the sign
    # of psi is the one that lifts the ribbon (+z)
    u_inplane = ct[:, None] * t + cos_psi[:, None] * perp
    u_z = sin_psi * np.sqrt(sin2a)
    # remove the chord component: what is left is the deflection direction
    along = np.sum(u_inplane * c_in, axis=1)
    d_inplane = u_inplane - along[:, None] * c_in
    d_p = np.sum(d_inplane * p, axis=1)
    alpha = np.arctan2(u_z, d_p)
    alpha = np.where(fallback & (np.abs(d_p) <= 1e-300), 0.5 * np.pi, alpha)
    return alpha, fallback


def frames(top: np.ndarray, bottom: np.ndarray, alpha1: np.ndarray):
    """Chord midpoint, chord direction and deflection direction of each ribbon.

    Returns
    -------
    mid : ndarray, shape (n, 3)
    chord_dir : ndarray, shape (n, 3)
        Unit, in the sheet plane.
    deflection : ndarray, shape (n, 3)
        Unit ``cos(alpha1) p + sin(alpha1) e_z``: the outward surface normal at
        the ribbon's apex.
    """
    n = top.shape[0]
    vec = top - bottom
    c = vec / np.linalg.norm(vec, axis=1)[:, None]
    mid = np.column_stack([0.5 * (top + bottom), np.zeros(n)])
    chord_dir = np.column_stack([c, np.zeros(n)])
    deflection = np.column_stack(
        [np.cos(alpha1) * c[:, 1], -np.cos(alpha1) * c[:, 0], np.sin(alpha1)]
    )
    return mid, chord_dir, deflection


def ribbon_curves(mid, chord_dir, deflection, m, length, samples: int) -> np.ndarray:
    """Centre lines of the buckled ribbons.

    Parameters
    ----------
    mid, chord_dir, deflection : ndarray, shape (n, 3)
        From :func:`frames`.
    m, length : ndarray, shape (n,)
    samples : int
        Points per ribbon, uniform in arc length from the bottom end to the top end.

    Returns
    -------
    points : ndarray, shape (n, samples, 3)
        mm.
    """
    u = np.linspace(-0.5, 0.5, samples)[None, :]
    s = u * length[:, None]
    y, z = elastica.shape(m[:, None], length[:, None], s)
    return (
        mid[:, None, :]
        + y[..., None] * chord_dir[:, None, :]
        + z[..., None] * deflection[:, None, :]
    )


def apexes(mid, deflection, apex_height) -> np.ndarray:
    """Apex points ``M + h d`` of the ribbons, shape (n, 3) (mm)."""
    return mid + apex_height[:, None] * deflection


def curvature_sign(gaussian_curvature: float, x_span: float) -> int:
    """+1 dome, -1 saddle, 0 cylinder: the sign of K, 0 where the normalised
    ``|K| (X_span / 2)^2`` is below :data:`~kirigami_cli.tolerances.K_ZERO_TOL`.

    ``gaussian_curvature`` in 1/mm^2 (NaN gives 0), ``x_span`` the grip-to-grip
    length in mm.
    """
    normalised = gaussian_curvature * (0.5 * x_span) ** 2
    if not abs(normalised) >= K_ZERO_TOL:
        return 0
    return 1 if normalised > 0 else -1


def centre_gaussian_curvature(
    ribbon_x: np.ndarray,
    apex: np.ndarray,
    deflection: np.ndarray,
    kappa_apex: np.ndarray,
    x_centre: float,
) -> float:
    """Gaussian curvature of the ribbon surface at the centre of the sheet.

    Where the sheet is mirror-symmetric about its grip axis, the curve of apexes
    (the backbone) lies in the symmetry plane, so it is a normal section and the
    ribbon (a geodesic crossing it at its apex) and the backbone are the two
    principal directions there: ``K = kappa_ribbon * kappa_backbone``, both normal
    curvatures with respect to the outward normal ``d`` (the ribbon's deflection
    direction at its apex). Without that symmetry the same product is used as an
    approximation. The backbone's curvature comes from a quadratic least-squares
    fit over the ribbons nearest the centre, in the precursor coordinate ``x``;
    the ribbon curvature is interpolated linearly between the two ribbons either
    side of the centre.

    Parameters
    ----------
    ribbon_x : ndarray, shape (n,)
        Ribbon X in the precursor (mm), the surface parameter across ribbons.
    apex : ndarray, shape (n, 3)
        Deformed apex points (mm).
    deflection : ndarray, shape (n, 3)
        Outward unit normal at each apex.
    kappa_apex : ndarray, shape (n,)
        Elastica curvature at each apex, ``4 k K / l`` (1/mm).
    x_centre : float
        Precursor X of the sheet's centre (mm).

    Returns
    -------
    K : float
        1/mm^2; > 0 dome, < 0 saddle.
    """
    k = min(_CENTRE_FIT_RIBBONS, ribbon_x.size)
    idx = np.sort(np.argsort(np.abs(ribbon_x - x_centre), kind="stable")[:k])
    u = ribbon_x[idx] - x_centre
    deg = min(2, k - 1)
    vander = np.vander(u, deg + 1, increasing=True)
    coef_q = np.linalg.lstsq(vander, apex[idx], rcond=None)[0]
    coef_n = np.linalg.lstsq(vander, deflection[idx], rcond=None)[0]
    normal = coef_n[0] / np.linalg.norm(coef_n[0])
    q1 = coef_q[1]
    q2 = 2.0 * coef_q[2] if deg >= 2 else np.zeros(3)
    kappa_backbone = float(q2 @ normal / (q1 @ q1))
    # the ribbon bends away from its outward normal at the apex; its curvature is
    # interpolated between the two ribbons either side of the centre only, so a
    # still-flat central pair gives exactly K = 0 (a fit would borrow curvature
    # from buckled neighbours)
    order = np.argsort(ribbon_x, kind="stable")
    kappa_ribbon = -float(np.interp(x_centre, ribbon_x[order], kappa_apex[order]))
    return kappa_ribbon * kappa_backbone


def boundary_strip(
    ring: np.ndarray, width: float, skip: tuple[int, ...] = ()
) -> tuple[np.ndarray, np.ndarray]:
    """Flat triangulated strip of the given width about a closed centre line.

    Parameters
    ----------
    ring : ndarray, shape (k, 2)
        Closed polyline, first point not repeated (mm).
    width : float
        Strip width (mm).
    skip : tuple of int
        Segments ``i -> i + 1`` (cyclically) left without faces: the chords of end
        edges, which are ribbons, not flat boundary.

    Returns
    -------
    vertices : ndarray, shape (2k, 3)
    faces : ndarray of int, shape (2 (k - len(skip)), 3)
    """
    nxt = np.roll(ring, -1, axis=0) - ring
    seg_n = np.column_stack([-nxt[:, 1], nxt[:, 0]]) / np.linalg.norm(nxt, axis=1)[:, None]
    vert_n = seg_n + np.roll(seg_n, 1, axis=0)
    vert_n /= np.linalg.norm(vert_n, axis=1)[:, None]
    k = ring.shape[0]
    inner = ring + 0.5 * width * vert_n
    outer = ring - 0.5 * width * vert_n
    vertices = np.zeros((2 * k, 3))
    vertices[0::2, :2] = outer
    vertices[1::2, :2] = inner
    i = np.setdiff1d(np.arange(k), np.asarray(skip, dtype=int))
    j = (i + 1) % k
    faces = np.concatenate(
        [
            np.column_stack([2 * i, 2 * j, 2 * i + 1]),
            np.column_stack([2 * i + 1, 2 * j, 2 * j + 1]),
        ]
    )
    return vertices, faces


def end_caps(
    ring: np.ndarray, width: float, x_from: float, x_to: float
) -> tuple[np.ndarray, np.ndarray]:
    """Flat triangulated solid ends: the sheet inside the boundary strip beyond the
    outermost ribbons, where no slit is cut.

    Parameters
    ----------
    ring : ndarray, shape (k, 2)
        The boundary's closed centre line, first point not repeated (mm).
    width : float
        Boundary strip width (mm); the caps start at its inner edge.
    x_from, x_to : float
        X of the outermost ribbons' outer edges (mm): the caps are the parts at
        ``x < x_from`` and ``x > x_to``.

    Returns
    -------
    vertices : ndarray, shape (v, 3)
        At z = 0 (mm).
    faces : ndarray of int, shape (f, 3)
        Counter-clockwise seen from +Z; empty where the ribbons reach the strip.
    """
    from shapely import Polygon, box, constrained_delaunay_triangles

    inner = Polygon(ring).buffer(-0.5 * width, join_style="mitre", mitre_limit=10.0)
    lo, _, hi, _ = inner.bounds if not inner.is_empty else (0.0, 0.0, 0.0, 0.0)
    pieces = []
    for a, b in ((lo - 1.0, x_from), (x_to, hi + 1.0)):
        if b > a:
            pieces.append(inner.intersection(box(a, -1e9, b, 1e9)))
    tris = []
    for piece in pieces:
        for part in getattr(piece, "geoms", [piece]):
            if part.geom_type != "Polygon" or part.area <= 0.0:
                continue
            for tri in constrained_delaunay_triangles(part).geoms:
                xy = np.asarray(tri.exterior.coords)[:3]
                area2 = (xy[1, 0] - xy[0, 0]) * (xy[2, 1] - xy[0, 1]) - (xy[2, 0] - xy[0, 0]) * (
                    xy[1, 1] - xy[0, 1]
                )
                tris.append(xy if area2 > 0.0 else xy[::-1])
    if not tris:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=int)
    xy = np.concatenate(tris)
    vertices = np.column_stack([xy, np.zeros(len(xy))])
    return vertices, np.arange(len(xy)).reshape(-1, 3)


def solid_ends(
    ring: np.ndarray,
    width: float,
    curves: np.ndarray,
    widths: np.ndarray,
    cap_lengths: tuple[float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`end_caps` of a predicted sheet: the solid ends beyond its outermost
    discrete ribbons (``curves`` (n, k, 3), ``widths`` (n,), end edges left out),
    each as long along X as in the precursor (``cap_lengths``, mm) from its grip,
    since solid sheet is rigid, and never over the outermost ribbon."""
    if curves.shape[0] == 0:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=int)
    x_lo = ring[:, 0].min() - 0.5 * width
    x_hi = ring[:, 0].max() + 0.5 * width
    x_from = min(curves[0, [0, -1], 0].min() - 0.5 * widths[0], x_lo + cap_lengths[0])
    x_to = max(curves[-1, [0, -1], 0].max() + 0.5 * widths[-1], x_hi - cap_lengths[1])
    return end_caps(ring, width, x_from, x_to)


def ribbon_strips(
    curves: np.ndarray, chord_dir, deflection, widths
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulated strips of the ribbons' widths along their centre lines.

    The width direction is the normal of each ribbon's elastica plane,
    ``chord_dir x deflection`` (+X for an upright ribbon along +Y).

    Parameters
    ----------
    curves : ndarray, shape (n, k, 3)
        From :func:`ribbon_curves`.
    chord_dir, deflection : ndarray, shape (n, 3)
    widths : ndarray, shape (n,)

    Returns
    -------
    vertices : ndarray, shape (2 n k, 3)
    faces : ndarray of int, shape (2 n (k - 1), 3)
    """
    n, k, _ = curves.shape
    across = np.cross(chord_dir, deflection) * (0.5 * widths)[:, None]
    verts = np.stack([curves - across[:, None, :], curves + across[:, None, :]], axis=2)
    vertices = verts.reshape(-1, 3)
    base = (np.arange(n)[:, None] * 2 * k + 2 * np.arange(k - 1)[None, :]).ravel()
    faces = np.concatenate(
        [
            np.column_stack([base, base + 1, base + 2]),
            np.column_stack([base + 1, base + 3, base + 2]),
        ]
    )
    return vertices, faces
