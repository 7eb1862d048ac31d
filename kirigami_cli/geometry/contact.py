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

    All pairs are searched at once: candidate pairs of features (an edge and a
    triangle, a corner and a triangle, two edges) of different ribbons whose
    bounding spheres meet come from one k-d tree search each, and are tested
    together.

    Parameters
    ----------
    vertices : ndarray, shape (v, 3)
    faces : ndarray of int, shape (f, 3)
        The ribbons' triangles only; no vertex shared between ribbons.
    owner : ndarray of int, shape (f,)
        The ribbon each triangle belongs to.
    clearance : float
        Mid-surfaces closer than this touch (mm): the sheet's thickness; 0 finds
        crossings only.

    Returns
    -------
    list of Contact
        Ordered by ribbon pair. Where two ribbons cross, the point reported is
        where the first edge of the lower ribbon (then of the upper), in vertex
        order, pierces the first triangle of the other in face order.
    """
    if not clearance >= 0:
        raise ValueError(f"clearance must be >= 0 (got {clearance!r})")
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    owner = np.asarray(owner, dtype=np.int64)
    if len(faces) == 0:
        return []
    mesh = _Mesh(vertices, faces, owner, reach)
    crossings = _crossings(mesh)
    found = {pair: Contact(pair, True, 0.0, _point(at)) for pair, at in crossings.items()}
    if clearance > 0:
        for pair, (gap, at) in _touches(mesh, clearance).items():
            if pair not in found:
                found[pair] = Contact(pair, False, gap, _point(at))
    return [found[pair] for pair in sorted(found)]


class _Mesh:
    """The ribbons' features: triangles, their corners and their edges, each
    with the ribbon it belongs to."""

    def __init__(self, vertices, faces, owner, reach):
        self.vertices, self.owner, self.reach = vertices, owner, reach
        self.tri = vertices[faces]  # (f, 3, 3)
        self.centre = self.tri.mean(axis=1)
        self.radii = np.linalg.norm(self.tri - self.centre[:, None, :], axis=2).max(axis=1)
        self.radius = float(self.radii.max())
        self.vertex_owner = np.full(len(vertices), -1, dtype=np.int64)
        self.vertex_owner[faces.ravel()] = np.repeat(owner, 3)
        self.corners = np.unique(faces)
        self.edges = _edges(faces)
        self.edge_owner = self.vertex_owner[self.edges[:, 0]]
        e0, e1 = vertices[self.edges[:, 0]], vertices[self.edges[:, 1]]
        self.mid = 0.5 * (e0 + e1)
        self.halves = 0.5 * np.linalg.norm(e1 - e0, axis=1)
        self.half_edge = float(self.halves.max())

    def apart(self, owner_a: np.ndarray, owner_b: np.ndarray) -> np.ndarray:
        """Where two features' ribbons differ, by at most ``reach``."""
        gap = np.abs(owner_a - owner_b)
        return (gap > 0) & (gap <= self.reach)

    def meet(self, a, b, i, j, radius_a, radius_b, owner_a, owner_b):
        """Of the candidate pairs (i, j) of features centred at ``a`` and ``b``,
        those of different ribbons (:meth:`apart`) whose bounding spheres, of radii
        ``radius_a`` and ``radius_b``, meet."""
        keep = self.apart(owner_a[i], owner_b[j])
        i, j = i[keep], j[keep]
        gap = np.linalg.norm(a[i] - b[j], axis=1)
        keep = gap <= (radius_a[i] + radius_b[j]) * (1 + 1e-9)
        return i[keep], j[keep]


def _crossings(mesh: _Mesh) -> dict[tuple[int, int], np.ndarray]:
    """The first point where each pair of ribbons crosses: an edge of one pierces
    a triangle of the other (Moller-Trumbore), of edge-triangle pairs whose
    bounding spheres meet."""
    v, edges = mesh.vertices, mesh.edges
    p0, p1 = v[edges[:, 0]], v[edges[:, 1]]
    i, j = _pairs_within(mesh.mid, mesh.centre, (mesh.half_edge + mesh.radius) * (1 + 1e-9))
    i, j = mesh.meet(
        mesh.mid, mesh.centre, i, j, mesh.halves, mesh.radii, mesh.edge_owner, mesh.owner
    )
    tri = mesh.tri[j]
    d, start = p1[i] - p0[i], p0[i]
    t0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    h = np.cross(d, e2)
    det = _dot(e1, h)
    scale = np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1) * np.linalg.norm(d, axis=1)
    ok = np.abs(det) > 1e-12 * scale  # an edge parallel to the triangle does not pierce it
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = start - t0
    u = inv * _dot(s, h)
    q = np.cross(s, e1)
    w = inv * _dot(d, q)
    t = inv * _dot(e2, q)
    # strictly inside both: a shared corner or edge is not a crossing
    eps = 1e-9
    hit = ok & (u > eps) & (w > eps) & (u + w < 1 - eps) & (t > eps) & (t < 1 - eps)
    i, j, at = i[hit], j[hit], (start + t[:, None] * d)[hit]
    ours, theirs = mesh.edge_owner[i], mesh.owner[j]
    low, high = np.minimum(ours, theirs), np.maximum(ours, theirs)
    # edges of the lower ribbon first, each edge in vertex order, then triangles
    order = np.lexsort((j, edges[i, 1], edges[i, 0], ours != low, high, low))
    pairs, first = np.unique(np.column_stack([low, high])[order], axis=0, return_index=True)
    return {(int(a), int(b)): at[order[k]] for (a, b), k in zip(pairs, first, strict=True)}


def _touches(mesh: _Mesh, clearance: float) -> dict[tuple[int, int], tuple[float, np.ndarray]]:
    """(gap, point) of each pair of ribbons that comes closer than ``clearance``.

    Two triangles that do not cross are closest at a corner of one against the
    other's face, or at an edge of one against an edge of the other: both are
    measured exactly, so the gap is exact (not sampled).
    """
    v = mesh.vertices
    # corner against face: every triangle within the clearance of a corner has
    # its centre within the clearance plus its radius
    corners = mesh.corners
    i, j = _pairs_within(v[corners], mesh.centre, (clearance + mesh.radius) * (1 + 1e-9))
    reach = np.full(len(v), clearance)
    i, j = mesh.meet(
        v, mesh.centre, corners[i], j, reach, mesh.radii, mesh.vertex_owner, mesh.owner
    )
    tri = mesh.tri[j]
    corner_at, face_at = v[i], closest_on_triangles(v[i], tri[:, 0], tri[:, 1], tri[:, 2])
    corner_owners = (mesh.vertex_owner[i], mesh.owner[j])
    # edge against edge
    e = mesh.edges
    i, j = _pairs_among(mesh.mid, (2.0 * mesh.half_edge + clearance) * (1 + 1e-9))
    halves = mesh.halves
    i, j = mesh.meet(
        mesh.mid, mesh.mid, i, j, halves + clearance, halves, mesh.edge_owner, mesh.edge_owner
    )
    on_i, on_j = closest_between_segments(v[e[i, 0]], v[e[i, 1]], v[e[j, 0]], v[e[j, 1]])
    a = np.concatenate([corner_owners[0], mesh.edge_owner[i]])
    b = np.concatenate([corner_owners[1], mesh.edge_owner[j]])
    p, q = np.concatenate([corner_at, on_i]), np.concatenate([face_at, on_j])
    d = np.linalg.norm(p - q, axis=1)
    close = d < clearance
    low, high = np.minimum(a, b)[close], np.maximum(a, b)[close]
    d, mid = d[close], 0.5 * (p + q)[close]
    found = {}
    for pair in sorted(set(zip(low.tolist(), high.tolist(), strict=True))):
        mine = np.nonzero((low == pair[0]) & (high == pair[1]))[0]
        k = mine[_first_of_ties(d[mine], mid[mine])]
        found[pair] = (float(d[k]), mid[k])
    return found


def _dot(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (n, 3) arrays."""
    return np.einsum("nk,nk->n", u, w)


def _pairs_within(a: np.ndarray, b: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j) with ``|a_i - b_j| <= radius``, points (n, 3) and (m, 3)."""
    if len(a) == 0 or len(b) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pairs = kd_tree(a).sparse_distance_matrix(kd_tree(b), radius, output_type="ndarray")
    return pairs["i"].astype(np.int64), pairs["j"].astype(np.int64)


def _pairs_among(points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j), i < j, with ``|p_i - p_j| <= radius``, points (n, 3)."""
    pairs = kd_tree(points).query_pairs(radius, output_type="ndarray").astype(np.int64)
    return pairs[:, 0], pairs[:, 1]


def closest_between_segments(p1, q1, p2, q2):
    """Closest points of the segments ``p1 q1`` and ``p2 q2``, all (n, 3), segments
    of non-zero length (Ericson, Real-Time Collision Detection, 5.1.9).

    Returns
    -------
    c1, c2 : ndarray, shape (n, 3)
        The closest point on the first and on the second segment.
    """
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e, f = _dot(d1, d1), _dot(d2, d2), _dot(d2, r)
    c, b = _dot(d1, r), _dot(d1, d2)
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
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = _dot(ab, ap), _dot(ac, ap)
    bp, cp = p - b, p - c
    d3, d4 = _dot(ab, bp), _dot(ac, bp)
    d5, d6 = _dot(ab, cp), _dot(ac, cp)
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


def _edges(faces: np.ndarray) -> np.ndarray:
    """The triangles' edges, each once, as vertex pairs (e, 2), in lexicographic order."""
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1)
    # one integer per pair: a 1-D unique is many times faster than unique(axis=0)
    base = int(e.max()) + 1
    key = np.unique(e[:, 0] * base + e[:, 1])
    return np.column_stack([key // base, key % base])


def _point(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))
