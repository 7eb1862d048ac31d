"""Contact between ribbons: where two ribbons of a popped-up sheet touch or cross.

No model here has contact forces, so a prediction can put two ribbons through
each other (a waisted outline stretched until its middle ribbons tilt past
their neighbours, or a ribbon snapped sideways). This module finds it after the
fact, on the ribbons' mid-surfaces as triangle meshes: two ribbons are in
contact where their mid-surfaces cross (an edge of one pierces a triangle of
the other) or come closer than a clearance (the sheet's thickness: closer than
that, the material overlaps), the gap measured exactly (corner against face,
edge against edge). Pure geometry: numpy, and scipy's k-d tree through
:mod:`~kirigami_cli.geometry.point_search` (loaded on first use: a design
without a forward check does not load it). Units: mm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kirigami_cli.geometry.point_search import kd_tree

__all__ = [
    "Contact",
    "clearance",
    "closest_on_triangles",
    "describe_contacts",
    "ribbon_contacts",
    "sheet_contacts",
]

#: Ribbons this far apart in index are checked against each other: a ribbon
#: tilted past its neighbour reaches the next one only after crossing it.
REACH = 2


@dataclass(frozen=True)
class Contact:
    """Two ribbons that touch or pass through each other.

    Attributes
    ----------
    ribbons : tuple of int
        Their indices (lower first).
    crossing : bool
        The mid-surfaces cross (the ribbons pass through each other); otherwise
        they only come closer than the clearance.
    gap : float
        Closest distance found between the two mid-surfaces (mm; 0 where they cross).
    point : tuple of float
        Where (mm): the piercing point, or the middle of the closest pair.
    """

    ribbons: tuple[int, int]
    crossing: bool
    gap: float
    point: tuple[float, float, float]

    def describe(self) -> str:
        a, b = self.ribbons
        x, y, z = self.point
        how = "pass through each other" if self.crossing else f"touch (gap {self.gap:.3g} mm)"
        return f"ribbons {a} and {b} {how} at ({x:.4g}, {y:.4g}, {z:.4g}) mm"

    def as_dict(self) -> dict:
        return {
            "ribbons": list(self.ribbons),
            "crossing": self.crossing,
            "gap_mm": self.gap,
            "point_mm": list(self.point),
        }


def clearance(thickness: float, cut_width: float) -> float:
    """How close two ribbons' mid-surfaces may come (mm): the sheet's thickness,
    or half the slit's width where slits are narrower (neighbours start a slit's
    width apart at its ends, and are not in contact there). Slits drawn as lines
    (no width) leave nothing to measure a gap against: 0, crossings only."""
    return min(float(thickness), 0.5 * max(float(cut_width), 0.0))


#: Distances this close (relative) are one tie (:func:`_first_of_ties`).
_TIE_RTOL = 1e-9


def sheet_contacts(prediction, precursor, thickness: float) -> list[Contact]:
    """:func:`ribbon_contacts` of a prediction (anything with ``ribbon_mesh()``)
    of ``precursor``, with the sheet's :func:`clearance`."""
    vertices, faces, owner = prediction.ribbon_mesh()
    return ribbon_contacts(vertices, faces, owner, clearance(thickness, precursor.cut_width))


def describe_contacts(contacts: list[Contact], model: str, strain: float, check: str = "") -> str:
    """One line: how many pairs, the first of them, and what to do (``check``: how
    to check a planar model's finding with the 3D model)."""
    n = len(contacts)
    pairs = "1 pair of ribbons" if n == 1 else f"{n} pairs of ribbons"
    line = (
        f"in the {model} model at eps = {strain:.4g}, {pairs} touch or pass through "
        f"each other ({contacts[0].describe()}{'; ...' if n > 1 else ''}): no model here "
        "has contact, so the sheet cannot take this shape as predicted; fewer, wider "
        "ribbons avoid it"
    )
    if model != "shell":
        line += f" (the planar models lean ribbons further than the 3D model{check})"
    return line


def ribbon_contacts(
    vertices: np.ndarray,
    faces: np.ndarray,
    owner: np.ndarray,
    clearance: float,
    reach: int = REACH,
) -> list[Contact]:
    """Every pair of ribbons (up to ``reach`` apart) whose mid-surfaces meet.

    Parameters
    ----------
    vertices : ndarray, shape (v, 3)
    faces : ndarray of int, shape (f, 3)
        The ribbons' triangles only.
    owner : ndarray of int, shape (f,)
        The ribbon each triangle belongs to.
    clearance : float
        Mid-surfaces closer than this touch (mm): the sheet's thickness; 0 finds
        crossings only.

    Returns
    -------
    list of Contact
        Ordered by ribbon pair.
    """
    if not clearance >= 0:
        raise ValueError(f"clearance must be >= 0 (got {clearance!r})")
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    owner = np.asarray(owner)
    ids = np.unique(owner)
    parts = {int(r): faces[owner == r] for r in ids}
    corners = {r: kd_tree(vertices[np.unique(f)]) for r, f in parts.items()}
    p = vertices[faces]
    # triangles farther apart than this cannot cross or touch
    reach_mm = clearance + float(np.max(np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2)))
    found = []
    for a in parts:
        for b in parts:
            if not 0 < b - a <= reach:
                continue
            near_a = _near(vertices, parts[a], corners[b], reach_mm)
            if near_a.size == 0:
                continue
            near_b = _near(vertices, parts[b], corners[a], reach_mm)
            hit = _crossing(vertices, near_a, near_b)
            if hit is None:
                hit = _crossing(vertices, near_b, near_a)
            if hit is not None:
                found.append(Contact((a, b), True, 0.0, _point(hit)))
                continue
            if clearance == 0:
                continue
            touch = _touch(vertices, near_a, near_b, clearance)
            if touch is not None:
                found.append(Contact((a, b), False, touch[0], _point(touch[1])))
    return found


def _touch(vertices, near_a, near_b, clearance):
    """(gap, point) where two ribbons' nearby triangles come closer than
    ``clearance``, or None.

    Two triangles that do not cross are closest at a corner of one against the
    other's face, or at an edge of one against an edge of the other: both are
    measured exactly, so the gap is exact (not sampled).
    """
    candidates = [
        _corner_to_face(vertices, ours, theirs, clearance)
        for ours, theirs in ((near_a, near_b), (near_b, near_a))
    ]
    candidates.append(_edge_to_edge(vertices, _edges(near_a), _edges(near_b), clearance))
    found = [c for c in candidates if c is not None]
    if not found:
        return None
    d = np.array([c[0] for c in found])
    at = np.array([c[1] for c in found])
    i = _first_of_ties(d, at)
    return float(d[i]), at[i]


def _pairs_within(a: np.ndarray, b: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) with ``|a_i - b_j| <= radius``, points (n, 3) and (m, 3)."""
    pairs = kd_tree(a).sparse_distance_matrix(kd_tree(b), radius, output_type="ndarray")
    return pairs["i"].astype(np.int64), pairs["j"].astype(np.int64)


def _corner_to_face(vertices, ours, theirs, clearance):
    """(distance, midpoint) of the closest corner of ``ours`` to a triangle of
    ``theirs`` within ``clearance``, or None."""
    points = vertices[np.unique(ours)]
    tri = vertices[theirs]  # (f, 3, 3)
    centre = tri.mean(axis=1)
    radius = float(np.max(np.linalg.norm(tri - centre[:, None, :], axis=2)))
    # every triangle within the clearance has its centre within this of the point
    i, j = _pairs_within(points, centre, (clearance + radius) * (1.0 + 1e-9))
    if i.size == 0:
        return None
    p = points[i]
    q = closest_on_triangles(p, tri[j, 0], tri[j, 1], tri[j, 2])
    return _closest_pair(p, q, clearance)


def _edge_to_edge(vertices, edges_a, edges_b, clearance):
    """(distance, midpoint) of the closest pair of edges, one from each set,
    within ``clearance``, or None."""
    a0, a1 = vertices[edges_a[:, 0]], vertices[edges_a[:, 1]]
    b0, b1 = vertices[edges_b[:, 0]], vertices[edges_b[:, 1]]
    half = 0.5 * max(
        float(np.max(np.linalg.norm(a1 - a0, axis=1))),
        float(np.max(np.linalg.norm(b1 - b0, axis=1))),
    )
    i, j = _pairs_within(0.5 * (a0 + a1), 0.5 * (b0 + b1), (2.0 * half + clearance) * (1.0 + 1e-9))
    if i.size == 0:
        return None
    p, q = closest_between_segments(a0[i], a1[i], b0[j], b1[j])
    return _closest_pair(p, q, clearance)


def _closest_pair(p, q, clearance):
    """(distance, midpoint) of the closest of the point pairs ``p``, ``q`` (n, 3)
    if closer than ``clearance``, else None."""
    d = np.linalg.norm(p - q, axis=1)
    mid = 0.5 * (p + q)
    i = _first_of_ties(d, mid)
    if d[i] >= clearance:
        return None
    return float(d[i]), mid[i]


def closest_between_segments(p1, q1, p2, q2):
    """Closest points of the segments ``p1 q1`` and ``p2 q2``, all (n, 3), segments
    of non-zero length (Ericson, Real-Time Collision Detection, 5.1.9).

    Returns
    -------
    c1, c2 : ndarray, shape (n, 3)
        The closest point on the first and on the second segment.
    """
    dot = lambda u, v: np.einsum("nk,nk->n", u, v)  # noqa: E731
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = dot(d1, d1), dot(d2, d2), dot(d2, r)
    c, b = dot(d1, r), dot(d1, d2)
    denom = a * e - b * b
    # parallel segments (denom ~ 0): any s; take s = 0 and clamp t from it
    parallel = denom <= 1e-12 * a * e
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(parallel, 0.0, np.clip((b * f - c * e) / denom, 0.0, 1.0))
    t = (b * s + f) / e
    below, above = t < 0.0, t > 1.0
    s = np.where(below, np.clip(-c / a, 0.0, 1.0), s)
    s = np.where(above, np.clip((b - c) / a, 0.0, 1.0), s)
    t = np.clip(t, 0.0, 1.0)
    return p1 + s[:, None] * d1, p2 + t[:, None] * d2


def _first_of_ties(d: np.ndarray, at: np.ndarray) -> int:
    """Index of the smallest of ``d`` (n,); of values equal to it within rounding,
    the one whose point ``at`` (n, 3) lies highest in y, then lowest in x.

    A symmetric sheet has mirror pairs of closest points: rounding, which differs
    between BLAS kernels, must not choose which of them is reported.
    """
    tied = np.nonzero(d <= d.min() + _TIE_RTOL * max(float(d.min()), 1.0))[0]
    if tied.size == 1:
        return int(tied[0])
    key = np.round(at[tied] / _TIE_RTOL**0.5) * _TIE_RTOL**0.5
    return int(tied[np.lexsort((key[:, 0], -key[:, 1]))[0]])


def closest_on_triangles(p, a, b, c):
    """Closest points on the triangles ``(a, b, c)`` to the points ``p``, all (n, 3).

    Voronoi regions of the corners, edges and face in turn (Ericson, Real-Time
    Collision Detection, 5.1.5).
    """
    dot = lambda u, v: np.einsum("nk,nk->n", u, v)  # noqa: E731
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = dot(ab, ap), dot(ac, ap)
    bp, cp = p - b, p - c
    d3, d4 = dot(ab, bp), dot(ac, bp)
    d5, d6 = dot(ab, cp), dot(ac, cp)
    vc, vb, va = d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4
    out = np.empty_like(p)
    done = np.zeros(len(p), dtype=bool)

    def take(mask, value):
        nonlocal done
        mask = mask & ~done
        out[mask] = value[mask]
        done |= mask

    with np.errstate(divide="ignore", invalid="ignore"):
        take((d1 <= 0) & (d2 <= 0), a)
        take((d3 >= 0) & (d4 <= d3), b)
        take((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + (d1 / (d1 - d3))[:, None] * ab)
        take((d6 >= 0) & (d5 <= d6), c)
        take((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + (d2 / (d2 - d6))[:, None] * ac)
        edge = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        take((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), b + edge[:, None] * (c - b))
        total = va + vb + vc
        face = a + (vb / total)[:, None] * ab + (vc / total)[:, None] * ac
        take(np.ones(len(p), dtype=bool), face)
    return out


def _near(vertices, faces, tree, reach):
    """The triangles with a corner within ``reach`` of the points in ``tree``."""
    d, _ = tree.query(vertices[faces.ravel()], distance_upper_bound=reach)
    return faces[np.isfinite(d).reshape(-1, 3).any(axis=1)]


def _edges(faces: np.ndarray) -> np.ndarray:
    """The triangles' edges, each once, as vertex pairs (e, 2), in lexicographic order."""
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    # one integer per pair: a 1-D unique is many times faster than unique(axis=0)
    base = int(e.max()) + 1
    key = np.unique(e[:, 0] * base + e[:, 1])
    return np.column_stack([key // base, key % base])


def _point(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


def _crossing(vertices, edges_of, triangles):
    """First point where an edge of the mesh ``edges_of`` pierces a triangle of
    ``triangles`` (Moller-Trumbore), or None.

    Only edge-triangle pairs whose bounding spheres meet are tested: the rest
    cannot cross.
    """
    e = _edges(edges_of)
    p0, p1 = vertices[e[:, 0]], vertices[e[:, 1]]
    tri = vertices[triangles]  # (n, 3, 3)
    mid, centre = 0.5 * (p0 + p1), tri.mean(axis=1)
    reach = 0.5 * np.max(np.linalg.norm(p1 - p0, axis=1)) + np.max(
        np.linalg.norm(tri - centre[:, None, :], axis=2)
    )
    i, j = _pairs_within(mid, centre, reach * (1.0 + 1e-9))
    if i.size == 0:
        return None
    order = np.lexsort((j, i))  # the first edge, then triangle
    i, j = i[order], j[order]
    d, start = p1[i] - p0[i], p0[i]
    t0, e1, e2 = tri[j, 0], tri[j, 1] - tri[j, 0], tri[j, 2] - tri[j, 0]
    dot = lambda u, v: np.einsum("nk,nk->n", u, v)  # noqa: E731
    h = np.cross(d, e2)
    det = dot(e1, h)
    scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1) * np.linalg.norm(d, axis=1)
    ok = np.abs(det) > 1e-12 * scale  # an edge parallel to the triangle does not pierce it
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = start - t0
    u = inv * dot(s, h)
    q = np.cross(s, e1)
    v = inv * dot(d, q)
    t = inv * dot(e2, q)
    # strictly inside both: a shared corner or edge is not a crossing
    eps = 1e-9
    hit = ok & (u > eps) & (v > eps) & (u + v < 1 - eps) & (t > eps) & (t < 1 - eps)
    if not np.any(hit):
        return None
    k = int(np.argmax(hit))
    return start[k] + t[k] * d[k]
