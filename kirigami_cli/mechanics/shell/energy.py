"""Elastic energy of a discrete shell, with exact first and second derivatives.

The sheet is a flat triangle mesh; every vertex is free in 3D. The energy is

membrane
    St Venant-Kirchhoff, constant strain per triangle, plane stress:
    ``W = t A (mu tr(E^2) + lam/2 tr(E)^2)``, ``E = (F^T F - I) / 2``,
    ``lam = E_y nu / (1 - nu^2)``, ``mu = E_y / (2 (1 + nu))``.
bending
    Kirchhoff plate, ``W = A D/2 ((1 - nu) tr(S^2) + nu tr(S)^2)`` per triangle,
    ``D = E_y t^3 / (12 (1 - nu^2))``, with the triangle's shape operator built
    from the dihedral angles ``theta_i`` at its three edges (Grinspun et al.,
    "Computing discrete shape operators on general meshes", 2006):
    ``S = sum_i theta_i |e_i| / (2 A) t_i t_i^T`` with ``t_i`` the in-plane unit
    normal of edge ``i``. At a free edge the angle is an unknown of its own (the
    edge's normal rotates freely: the natural condition of a free edge), so a
    narrow ribbon can curl anticlastically the way a real one does. The rest
    shape is flat, so ``|e_i|``, ``A`` and ``t_i`` are rest quantities and the
    bending energy is a constant quadratic form in the angle vector.

Derivatives: gradients and Hessians are analytic. The dihedral angles' second
derivatives are the chain rule through the normals (:func:`dihedral_hessian`);
the tests hold them to the complex-step derivative of the analytic gradient
(``Im g(x + i h v) / h``, exact to rounding). Units: mm, MPa, N*mm (energy),
N (force).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

__all__ = ["ShellEnergy", "Topology", "dihedral_angles", "dihedral_hessian", "topology"]


@dataclass(frozen=True, eq=False)
class Topology:
    """Edges, hinges and per-triangle angle indices of a flat triangle mesh.

    Attributes
    ----------
    hinges : ndarray of int, shape (h, 4)
        ``(a, b, c, d)``: interior edge ``a -> b`` as it runs in the triangle
        ``(a, b, c)``; ``d`` is the opposite vertex of the triangle ``(b, a, d)``.
    free_edges : ndarray of int, shape (k, 2)
        Boundary edges.
    angle_of : ndarray of int, shape (f, 3)
        For triangle ``f`` and its edge opposite vertex ``i``, the index of that
        edge's angle: hinges first (``0..h-1``), then free edges (``h..h+k-1``).
    """

    hinges: np.ndarray = field(repr=False)
    free_edges: np.ndarray = field(repr=False)
    angle_of: np.ndarray = field(repr=False)

    @property
    def n_angles(self) -> int:
        return self.hinges.shape[0] + self.free_edges.shape[0]


def topology(triangles: np.ndarray) -> Topology:
    """Hinges and free edges of a consistently oriented triangle mesh."""
    tri = np.asarray(triangles, dtype=np.int64)
    f = tri.shape[0]
    # edge opposite vertex i runs from vertex i+1 to i+2 (counter-clockwise)
    a = np.concatenate([tri[:, 1], tri[:, 2], tri[:, 0]])
    b = np.concatenate([tri[:, 2], tri[:, 0], tri[:, 1]])
    c = np.concatenate([tri[:, 0], tri[:, 1], tri[:, 2]])
    owner = np.concatenate([np.arange(f)] * 3)
    slot = np.repeat(np.arange(3), f)
    key = np.minimum(a, b) * (tri.max() + 1) + np.maximum(a, b)
    order = np.argsort(key, kind="stable")
    uniq, first, counts = np.unique(key[order], return_index=True, return_counts=True)
    if np.any(counts > 2):
        raise ValueError("an edge is shared by more than two triangles")
    angle_of = np.empty((f, 3), dtype=np.int64)
    pair = counts == 2
    i1 = order[first[pair]]
    i2 = order[first[pair] + 1]
    if np.any(a[i1] != b[i2]) or np.any(b[i1] != a[i2]):
        raise ValueError("the triangles are not consistently oriented")
    hinges = np.column_stack([a[i1], b[i1], c[i1], c[i2]])
    n_h = hinges.shape[0]
    angle_of[owner[i1], slot[i1]] = np.arange(n_h)
    angle_of[owner[i2], slot[i2]] = np.arange(n_h)
    ib = order[first[~pair]]
    angle_of[owner[ib], slot[ib]] = n_h + np.arange(ib.size)
    del uniq
    return Topology(hinges=hinges, free_edges=np.column_stack([a[ib], b[ib]]), angle_of=angle_of)


def _dot(u, v):
    return np.sum(u * v, axis=-1)


def _cross(a, b):
    """Cross product over the last axis, broadcasting (faster than np.cross on
    stacks of small arrays)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _dihedral_grad(x: np.ndarray) -> np.ndarray:
    """Gradient of the dihedral angle of hinges, shape (h, 4, 3), from their
    corner positions ``x`` of shape (h, 4, 3) (complex-analytic in ``x``)."""
    x0, x1, x2, x3 = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    e0, e1, e2 = x1 - x0, x2 - x0, x3 - x0
    e3, e4 = x2 - x1, x3 - x1
    n1 = _cross(e0, e1)
    n2 = _cross(e2, e0)
    len_e = np.sqrt(_dot(e0, e0))[:, None]
    u1 = n1 / _dot(n1, n1)[:, None]
    u2 = n2 / _dot(n2, n2)[:, None]
    g = np.empty(x.shape, dtype=x.dtype)
    g[:, 2] = -len_e * u1
    g[:, 3] = -len_e * u2
    g[:, 0] = -(_dot(e0, e3)[:, None] * u1 + _dot(e0, e4)[:, None] * u2) / len_e
    g[:, 1] = (_dot(e0, e1)[:, None] * u1 + _dot(e0, e2)[:, None] * u2) / len_e
    return g


def dihedral_hessian(x: np.ndarray) -> np.ndarray:
    """Second derivatives of the dihedral angle of hinges, shape (h, 12, 12), from
    their corner positions ``x`` of shape (h, 4, 3) (corner-major, then x, y, z).

    The Jacobian of :func:`_dihedral_grad`'s closed form: that gradient is
    ``s u`` sums of scalars ``s`` (edge length, edge dot products) and the scaled
    normals ``u = n / |n|^2``, and ``d u = P d n`` with the symmetric
    ``P = (I - 2 n n^T / |n|^2) / |n|^2``, ``d n`` the cross products of the
    edges' derivatives.
    """
    return np.moveaxis(_dihedral_hessian_last(np.moveaxis(x, 0, -1)), -1, 0)


def _dihedral_hessian_last(x: np.ndarray) -> np.ndarray:
    """:func:`dihedral_hessian` with the hinge axis last: ``x`` of shape (4, 3, h)
    gives (12, 12, h). Every array operation then runs over the long hinge axis,
    not over axes of length 3, which is what makes it fast in numpy."""
    h = x.shape[-1]
    x0, x1, x2, x3 = x[0], x[1], x[2], x[3]
    e0, e1, e2 = x1 - x0, x2 - x0, x3 - x0
    e3, e4 = x2 - x1, x3 - x1
    n1 = _cross0(e0, e1)
    n2 = _cross0(e2, e0)
    q1, q2 = _dot0(n1, n1), _dot0(n2, n2)
    u1, u2 = n1 / q1, n2 / q2
    length = np.sqrt(_dot0(e0, e0))
    eye = np.eye(3)[:, :, None]
    p1 = (eye - 2.0 * u1[:, None] * n1[None]) / q1  # (3, 3, h), symmetric
    p2 = (eye - 2.0 * u2[:, None] * n2[None]) / q2

    def rows_cross(p, e):
        """(i, k, h): component k of row i of ``p`` crossed with ``e``."""
        return np.swapaxes(_cross0(p, e[:, None]), 0, 1)

    p1e0, p1e1 = rows_cross(p1, e0), rows_cross(p1, e1)
    p2e0, p2e2 = rows_cross(p2, e0), rows_cross(p2, e2)
    # d u1 and d u2, (3 components, 4 corners, 3 coordinates, h): d n1 = e0 x d e1
    # - e1 x d e0 and d n2 = e2 x d e0 - e0 x d e2
    zero3 = np.zeros((3, 3, h))
    du1 = np.stack([p1e1 - p1e0, -p1e1, p1e0, zero3], axis=1)
    du2 = np.stack([p2e0 - p2e2, p2e2, zero3, -p2e0], axis=1)
    # derivatives of the scalars by corner, (4, 3, h)
    zero = np.zeros((3, h))
    e_hat = e0 / length
    d_len = np.stack([-e_hat, e_hat, zero, zero])

    def d_dot_e0(b, corners):
        """d(e0 . b) for the edge b = sum_k corners[k] x_k."""
        weights = np.asarray(corners, dtype=float)[:, None, None]
        return np.stack([-b, b, zero, zero]) + weights * e0[None]

    def outer(a, b):
        return a[:, None, None] * b[None]

    s03, s04, s01, s02 = _dot0(e0, e3), _dot0(e0, e4), _dot0(e0, e1), _dot0(e0, e2)
    d03, d04 = d_dot_e0(e3, [0, -1, 1, 0]), d_dot_e0(e4, [0, -1, 0, 1])
    d01, d02 = d_dot_e0(e1, [-1, 0, 1, 0]), d_dot_e0(e2, [-1, 0, 0, 1])
    out = np.empty((4, 3, 4, 3, h))
    out[2] = -(outer(u1, d_len) + length * du1)
    out[3] = -(outer(u2, d_len) + length * du2)
    g0 = s03 * u1 + s04 * u2
    dg0 = outer(u1, d03) + s03 * du1 + outer(u2, d04) + s04 * du2
    out[0] = -(dg0 - outer(g0, d_len) / length) / length
    g1 = s01 * u1 + s02 * u2
    dg1 = outer(u1, d01) + s01 * du1 + outer(u2, d02) + s02 * du2
    out[1] = (dg1 - outer(g1, d_len) / length) / length
    return out.reshape(12, 12, h)


def _dot0(u, v):
    return np.sum(u * v, axis=0)


def _cross0(a, b):
    """Cross product over the first axis, broadcasting."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def dihedral_angles(x: np.ndarray) -> np.ndarray:
    """Signed dihedral angles of hinges from corner positions (h, 4, 3), shape (h,).

    Zero when flat; the sign is the hinge's own (it does not depend on which of
    the two triangles comes first), positive when the two faces fold towards
    their normals' side.
    """
    x0, x1, x2, x3 = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    e0 = x1 - x0
    n1 = _cross(e0, x2 - x0)
    n2 = _cross(x3 - x0, e0)
    n1 = n1 / np.linalg.norm(n1, axis=1)[:, None]
    n2 = n2 / np.linalg.norm(n2, axis=1)[:, None]
    e_hat = e0 / np.linalg.norm(e0, axis=1)[:, None]
    return np.arctan2(_dot(_cross(n1, n2), e_hat), _dot(n1, n2))


class ShellEnergy:
    """Membrane plus bending energy of one flat mesh, one material.

    Unknowns ``u`` (length ``3 n + k``): vertex positions ``x`` flattened
    row-major (x, y, z of vertex 0 first), then the ``k`` free-edge angles.

    Parameters
    ----------
    vertices : ndarray, shape (n, 2)
        Rest (flat) positions, mm.
    triangles : ndarray of int, shape (f, 3)
        Counter-clockwise.
    youngs_modulus : float
        MPa.
    poisson : float
    thickness : float
        mm.
    """

    def __init__(self, vertices, triangles, youngs_modulus, poisson, thickness):
        self.rest = np.asarray(vertices, dtype=float)
        self.tri = np.asarray(triangles, dtype=np.int64)
        self.topo = topology(self.tri)
        self.n = self.rest.shape[0]
        self.size = 3 * self.n + self.topo.free_edges.shape[0]
        e_y, nu, t = float(youngs_modulus), float(poisson), float(thickness)
        self.thickness = t
        self.lam = e_y * nu / (1.0 - nu * nu)
        self.mu = e_y / (2.0 * (1.0 + nu))
        self.bending_stiffness = e_y * t**3 / (12.0 * (1.0 - nu * nu))
        p = self.rest[self.tri]
        dm = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], axis=2)  # (f, 2, 2)
        self.area = 0.5 * np.abs(np.linalg.det(dm))
        if np.any(self.area <= 0):
            raise ValueError("degenerate triangle in the rest mesh")
        self.dm_inv = np.linalg.inv(dm)
        # edge i of a triangle is opposite vertex i; t_i its outward in-plane normal
        edge = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
        length = np.linalg.norm(edge, axis=2)
        normal = np.stack([edge[..., 1], -edge[..., 0]], axis=2) / length[..., None]
        weight = length / (2.0 * self.area[:, None])  # (f, 3)
        cos2 = np.einsum("fik,fjk->fij", normal, normal) ** 2
        q = (
            0.5
            * self.bending_stiffness
            * self.area[:, None, None]
            * weight[:, :, None]
            * weight[:, None, :]
            * ((1.0 - nu) * cos2 + nu)
        )
        self.shape_weight = weight[..., None, None] * np.einsum("fik,fil->fikl", normal, normal)
        ia = self.topo.angle_of
        rows = np.repeat(ia, 3, axis=1).ravel()
        cols = np.tile(ia, (1, 3)).ravel()
        na = self.topo.n_angles
        self.q = sp.csr_matrix((q.ravel(), (rows, cols)), shape=(na, na))
        self._q_tri = q
        h = self.topo.hinges
        self._hinge_dofs = (3 * h[:, :, None] + np.arange(3)).reshape(h.shape[0], 12)
        self._tri_dofs = (3 * self.tri[:, :, None] + np.arange(3)).reshape(self.tri.shape[0], 9)
        self._free_dofs = 3 * self.n + np.arange(self.topo.free_edges.shape[0])
        # gradients of the three hat functions in rest axes, (f, 3, 2)
        g12 = np.swapaxes(self.dm_inv, 1, 2)  # columns: d/dX of vertex 1, 2
        self._shape_grad = np.stack([-(g12[..., 0] + g12[..., 1]), g12[..., 0], g12[..., 1]], 1)
        self._hessian_pattern()

    # -- pieces -------------------------------------------------------------

    def positions(self, u: np.ndarray) -> np.ndarray:
        """Vertex positions (n, 3) from the unknowns."""
        return u[: 3 * self.n].reshape(self.n, 3)

    def flat_state(self) -> np.ndarray:
        """Unknowns of the undeformed sheet."""
        u = np.zeros(self.size)
        u[: 3 * self.n] = np.column_stack([self.rest, np.zeros(self.n)]).ravel()
        return u

    def angles(self, u: np.ndarray) -> np.ndarray:
        """Angle vector: hinge dihedral angles, then free-edge angles (rad)."""
        x = self.positions(u)
        return np.concatenate([dihedral_angles(x[self.topo.hinges]), u[3 * self.n :]])

    def _deformation(self, x):
        """Per triangle: deformation gradient F (f, 3, 2), Green strain E (f, 2, 2),
        its trace (f,) and the second Piola-Kirchhoff stress S (f, 2, 2)."""
        p = x[self.tri]
        ds = np.stack([p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]], axis=2)  # (f, 3, 2)
        f = ds @ self.dm_inv
        strain = 0.5 * (np.swapaxes(f, 1, 2) @ f - np.eye(2))
        tr = strain[:, 0, 0] + strain[:, 1, 1]
        stress = 2.0 * self.mu * strain + (self.lam * tr)[:, None, None] * np.eye(2)
        return f, strain, tr, stress

    def _membrane_grad(self, x):
        """Per-triangle strain and gradient (f, 3 vertices, 3) of the membrane energy."""
        f, strain, tr, stress = self._deformation(x)
        scale = (self.thickness * self.area)[:, None, None]
        # dW/dx_a = t A F S grad(N_a)
        g = scale * np.swapaxes((f @ stress) @ np.swapaxes(self._shape_grad, 1, 2), 1, 2)
        return strain, tr, g

    def membrane_strain(self, u: np.ndarray) -> np.ndarray:
        """Green-Lagrange membrane strain per triangle in rest axes, shape (f, 2, 2)."""
        return self._membrane_grad(self.positions(u))[0]

    def curvature(self, u: np.ndarray) -> np.ndarray:
        """Shape operator per triangle in rest axes, shape (f, 2, 2) (1/mm)."""
        theta = self.angles(u)[self.topo.angle_of]  # (f, 3)
        return np.einsum("fi,fikl->fkl", theta, self.shape_weight)

    # -- energy and derivatives --------------------------------------------

    def energy(self, u: np.ndarray) -> tuple[float, float]:
        """(membrane, bending) energy (N*mm)."""
        x = self.positions(u)
        strain, tr, _ = self._membrane_grad(x)
        w_m = (
            self.thickness
            * self.area
            * (self.mu * np.einsum("fij,fij->f", strain, strain) + 0.5 * self.lam * tr * tr)
        )
        theta = self.angles(u)
        return float(w_m.sum()), float(theta @ (self.q @ theta))

    def gradient(self, u: np.ndarray) -> np.ndarray:
        """dE/du, shape (size,)."""
        x = self.positions(u)
        grad = np.zeros(self.size)
        _, _, g_m = self._membrane_grad(x)
        np.add.at(grad, self._tri_dofs.ravel(), g_m.ravel())
        theta = self.angles(u)
        dw = 2.0 * (self.q @ theta)
        n_h = self.topo.hinges.shape[0]
        g_t = _dihedral_grad(x[self.topo.hinges]).reshape(n_h, 12)
        np.add.at(grad, self._hinge_dofs.ravel(), (dw[:n_h, None] * g_t).ravel())
        grad[self._free_dofs] += dw[n_h:]
        return grad

    def hessian(self, u: np.ndarray) -> sp.csr_matrix:
        """d^2E/du^2, sparse symmetric, shape (size, size), one fixed pattern."""
        x = self.positions(u)
        # every element's entries, in the order _hessian_pattern assembles them:
        # membrane and hinge blocks element axis last, bending stencils element first
        entries = np.empty(self._assemble.shape[1])
        m_end, h_end = self._block_ends
        entries[:m_end] = self._membrane_hessian(x).ravel()
        n_h = self.topo.hinges.shape[0]
        xh = x[self.topo.hinges]
        g_t = _dihedral_grad(xh).reshape(n_h, 12)
        dw = 2.0 * (self.q @ self.angles(u))
        # the angles' own curvature (symmetric to rounding)
        curvature = _dihedral_hessian_last(np.ascontiguousarray(np.transpose(xh, (1, 2, 0))))
        np.multiply(dw[:n_h], curvature, out=entries[m_end:h_end].reshape(curvature.shape))
        # Gauss-Newton part 2 G^T Q G per triangle, G the angles' gradient on its stencil
        f = self.tri.shape[0]
        grad_slots = np.zeros((f, 3, 21))
        g_pad = np.concatenate([g_t, np.zeros((1, 12))])  # row n_h: a free edge, no x
        np.put_along_axis(grad_slots, self._slot_of, g_pad[self._hinge_of], axis=2)
        grad_slots[:, :, 18:] = self._free_slot
        np.matmul(
            np.swapaxes(grad_slots, 1, 2),
            self._q_tri_twice @ grad_slots,
            out=entries[h_end:].reshape(f, 21, 21),
        )
        data = self._assemble @ entries
        return sp.csr_matrix((data, self._indices, self._indptr), shape=(self.size, self.size))

    def _membrane_hessian(self, x: np.ndarray) -> np.ndarray:
        """Per-triangle membrane Hessian (9, 9, f), analytic (St Venant-Kirchhoff),
        triangle axis last."""
        f, _, _, stress = self._deformation(x)
        g = self._shape_grad  # (f, 3, 2): gradient of each vertex's hat function

        def last(m):  # (f, 3, 3) -> (3, 3, f)
            return np.ascontiguousarray(np.transpose(m, (1, 2, 0)))

        fg = last(g @ np.swapaxes(f, 1, 2))  # (vertex a, coordinate i, f)
        gsg = last(g @ stress @ np.swapaxes(g, 1, 2))  # (a, b, f)
        gg = last(g @ np.swapaxes(g, 1, 2))
        ffT = last(f @ np.swapaxes(f, 1, 2))  # (i, j, f)
        # k[a, i, b, j]: row (vertex a, coordinate i), column (vertex b, coordinate j)
        k = self.mu * (gg[:, None, :, None] * ffT[None, :, None, :])
        k += self.lam * (fg[:, :, None, None] * fg[None, None])
        k += self.mu * (fg[:, None, None, :] * np.swapaxes(fg, 0, 1)[None, :, :, None])
        k += gsg[:, None, :, None] * np.eye(3)[None, :, None, :, None]
        k *= self.thickness * self.area
        return k.reshape(9, 9, -1)

    def _hessian_pattern(self) -> None:
        """Precompute where every element entry lands in one CSR pattern.

        A triangle's bending stencil has 21 slots: its own vertices (0-2), the
        vertices across its edges 0-2 (3-5; none across a free edge), 3 coordinates
        each, then its three edge angles where they are free-edge unknowns.
        """
        f = self.tri.shape[0]
        n_h = self.topo.hinges.shape[0]
        none = self.size  # an index past the end: the entry is dropped
        own = self.tri
        opposite = np.full((f, 3), -1, dtype=np.int64)
        slot_of = np.zeros((f, 3, 12), dtype=np.int64)
        for i in range(3):
            ang = self.topo.angle_of[:, i]
            is_hinge = ang < n_h
            hv = self.topo.hinges[np.where(is_hinge, ang, 0)]  # (f, 4)
            opposite[:, i] = np.where(
                is_hinge, np.where(hv[:, 2] == own[:, i], hv[:, 3], hv[:, 2]), -1
            )
            vert_slot = np.full((f, 4), 3 + i, dtype=np.int64)
            for k in range(3):
                vert_slot = np.where(hv == own[:, k : k + 1], k, vert_slot)
            slot_of[:, i] = (3 * vert_slot[:, :, None] + np.arange(3)).reshape(f, 12)
        self._slot_of = slot_of
        self._hinge_of = np.where(self.topo.angle_of < n_h, self.topo.angle_of, n_h)
        self._q_tri_twice = 2.0 * self._q_tri
        self._free_slot = np.zeros((f, 3, 3))
        for i in range(3):
            self._free_slot[:, i, i] = self.topo.angle_of[:, i] >= n_h
        verts = np.concatenate([own, opposite], axis=1)  # (f, 6)
        pos = np.where(verts[:, :, None] >= 0, 3 * verts[:, :, None] + np.arange(3), none)
        ang_dof = np.where(self.topo.angle_of >= n_h, 3 * self.n + self.topo.angle_of - n_h, none)
        bend_dofs = np.concatenate([pos.reshape(f, 18), ang_dof], axis=1)
        rows, cols = [], []
        # membrane and hinge blocks arrive element axis last (9, 9, f) and (12, 12, h)
        # (fast to compute in numpy), the bending stencils element first (f, 21, 21)
        for dofs, size, last in (
            (self._tri_dofs, 9, True),
            (self._hinge_dofs, 12, True),
            (bend_dofs, 21, False),
        ):
            row = np.repeat(dofs, size, axis=1)
            col = np.tile(dofs, (1, size))
            rows.append((row.T if last else row).ravel())
            cols.append((col.T if last else col).ravel())
        row, col = np.concatenate(rows), np.concatenate(cols)
        valid = (row < none) & (col < none)
        uniq, inverse = np.unique(row[valid] * self.size + col[valid], return_inverse=True)
        self._nnz = uniq.size
        # the sum over elements as one sparse matrix (stored entry x element entry):
        # a product with it is faster than np.bincount; absent stencil slots drop out
        self._assemble = sp.csr_matrix(
            (np.ones(inverse.size), (inverse, np.flatnonzero(valid))), shape=(uniq.size, row.size)
        )
        self._block_ends = (rows[0].size, rows[0].size + rows[1].size)
        self._indices = uniq % self.size
        self._indptr = np.concatenate(
            [[0], np.cumsum(np.bincount(uniq // self.size, minlength=self.size))]
        )
