"""The discrete shell's energy: derivatives, invariance, and closed forms it must meet."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from kirigami_cli.mechanics import elastica
from kirigami_cli.mechanics.shell.energy import (
    ShellEnergy,
    _dihedral_grad,
    dihedral_angles,
    dihedral_hessian,
    topology,
)
from kirigami_cli.mechanics.shell.solver import factor, minimize

PET = {"youngs_modulus": 3500.0, "poisson": 0.38, "thickness": 0.127}


def grid(nx, ny, length=4.0, width=2.0, alternate=True):
    """A rectangle [0, length] x [0, width] cut into 2 (nx-1)(ny-1) triangles."""
    xs, ys = np.meshgrid(np.linspace(0, length, nx), np.linspace(0, width, ny), indexing="ij")
    verts = np.column_stack([xs.ravel(), ys.ravel()])
    tris = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b, c, d = i * ny + j, (i + 1) * ny + j, (i + 1) * ny + j + 1, i * ny + j + 1
            flip = alternate and (i + j) % 2
            tris += [(a, b, d), (b, c, d)] if flip else [(a, b, c), (a, c, d)]
    return verts, np.array(tris)


@pytest.fixture(scope="module")
def small():
    verts, tris = grid(5, 4)
    shell = ShellEnergy(verts, tris, **PET)
    rng = np.random.default_rng(1)
    u = shell.flat_state()
    u[: 3 * shell.n] += 0.05 * rng.standard_normal(3 * shell.n)
    u[3 * shell.n :] = 0.1 * rng.standard_normal(u.size - 3 * shell.n)
    return shell, u


def test_topology_counts_edges_of_a_grid():
    _, tris = grid(4, 3, alternate=False)
    topo = topology(tris)
    # 3x2 cells: 17 edges inside... V - E + F = 1 for a disc
    n_v, n_f = 12, tris.shape[0]
    n_e = topo.hinges.shape[0] + topo.free_edges.shape[0]
    assert n_v - n_e + n_f == 1
    assert topo.free_edges.shape[0] == 2 * (3 + 2)


def test_topology_refuses_flipped_triangles():
    _, tris = grid(3, 3)
    bad = tris.copy()
    bad[0] = bad[0][::-1]
    with pytest.raises(ValueError, match="consistently oriented"):
        topology(bad)


def test_gradient_matches_central_differences(small):
    shell, u = small
    h = 1e-6
    total = lambda v: sum(shell.energy(v))  # noqa: E731
    fd = np.array([(total(u + h * e) - total(u - h * e)) / (2 * h) for e in np.eye(u.size)])
    grad = shell.gradient(u)
    assert np.max(np.abs(fd - grad)) < 1e-6 * np.max(np.abs(grad))


def test_hessian_matches_differences_of_the_gradient(small):
    shell, u = small
    h = 1e-6
    fd = np.array(
        [(shell.gradient(u + h * e) - shell.gradient(u - h * e)) / (2 * h) for e in np.eye(u.size)]
    )
    hess = shell.hessian(u).toarray()
    assert np.max(np.abs(hess - hess.T)) < 1e-10 * np.max(np.abs(hess))
    assert np.max(np.abs(fd - hess)) < 1e-6 * np.max(np.abs(hess))


def test_dihedral_hessian_is_the_complex_step_derivative_of_the_gradient():
    """Independent of the chain rule: Im g(x + i h e_k) / h is d g / d x_k exactly
    (no subtraction), for hinges in general position, folded or not."""
    rng = np.random.default_rng(7)
    x = rng.normal(size=(50, 4, 3))
    x[:5, :, 2] = 0.0  # flat hinges too: the sheet's start
    step = 1e-30
    columns = []
    for k in range(12):
        xk = x.astype(complex)
        xk.reshape(50, 12)[:, k] += 1j * step
        columns.append(_dihedral_grad(xk).reshape(50, 12).imag / step)
    reference = np.stack(columns, axis=2)
    hess = dihedral_hessian(x)
    assert np.max(np.abs(hess - reference)) < 1e-12 * np.max(np.abs(reference))


def test_rigid_motion_costs_nothing(small):
    shell, _ = small
    u = shell.flat_state()
    x = shell.positions(u)
    angle = 0.7
    rot = np.array(
        [[1, 0, 0], [0, np.cos(angle), -np.sin(angle)], [0, np.sin(angle), np.cos(angle)]]
    )
    moved = x @ rot.T + np.array([3.0, -2.0, 5.0])
    v = np.concatenate([moved.ravel(), np.zeros(u.size - 3 * shell.n)])
    assert sum(shell.energy(v)) < 1e-20
    assert np.max(np.abs(shell.gradient(v))) < 1e-9


def test_dihedral_sign_does_not_depend_on_the_order_of_the_faces():
    x = np.array([[[0, 0, 0], [1, 0, 0], [0.5, 1, 0.3], [0.5, -1, 0.3]]], dtype=float)
    swapped = x[:, [1, 0, 3, 2]]
    assert dihedral_angles(x)[0] == pytest.approx(dihedral_angles(swapped)[0])
    assert abs(dihedral_angles(x)[0]) > 0.1


def test_uniaxial_stretch_has_the_closed_form_membrane_energy():
    """St Venant-Kirchhoff, plane stress, uniaxial stretch with free lateral edges:
    the lateral strain relaxes to make the energy t A E_y e^2 / 2 in Green strain."""
    verts, tris = grid(5, 4)
    shell = ShellEnergy(verts, tris, **PET)
    green = 0.01
    stretch = np.sqrt(1 + 2 * green)
    nu = PET["poisson"]
    lateral = np.sqrt(1 - 2 * nu * green)  # Green strain -nu e across
    x = np.column_stack([verts[:, 0] * stretch, verts[:, 1] * lateral, np.zeros(len(verts))])
    u = np.concatenate([x.ravel(), np.zeros(shell.size - 3 * shell.n)])
    membrane, bending = shell.energy(u)
    expected = 0.5 * PET["youngs_modulus"] * green**2 * PET["thickness"] * 8.0
    assert membrane == pytest.approx(expected, rel=1e-9)
    assert bending == pytest.approx(0.0, abs=1e-20)


@pytest.mark.parametrize("axis", [0, 1])
def test_bending_into_a_cylinder_converges_to_the_plate_energy(axis):
    """Rolled isometrically to radius R, the bending energy tends to D/2 A / R^2, the
    error falling about linearly with the element size (the free-edge layer)."""
    radius = 3.0
    errors = []
    for n in (9, 17, 33):
        verts, tris = grid(2 * n - 1, n)
        shell = ShellEnergy(verts, tris, **PET)
        u = shell.flat_state()
        x = shell.positions(u)
        s = verts[:, axis]
        x[:, axis] = radius * np.sin(s / radius)
        x[:, 2] = radius * (1 - np.cos(s / radius))
        # the free-edge angles take the values that minimise the energy
        n_h = shell.topo.hinges.shape[0]
        q = shell.q.tocsc()
        theta = shell.angles(u)
        u[3 * shell.n :] = spla.spsolve(q[n_h:, n_h:], -(q[n_h:, :n_h] @ theta[:n_h]))
        _, bending = shell.energy(u)
        errors.append(1 - bending / (0.5 * shell.bending_stiffness / radius**2 * 8.0))
    assert all(e > 0 for e in errors)
    assert errors[-1] < 0.04
    # first order: halving the element size about halves the error
    assert 1.6 < errors[0] / errors[1] < 2.4 and 1.6 < errors[1] / errors[2] < 2.4


def test_inertia_counts_negative_eigenvalues():
    import scipy.sparse as sp

    diag = np.array([3.0, -1.0, 2.0, -5.0, 4.0])
    mat = sp.csr_matrix(np.diag(diag) + 0.1 * (np.eye(5, k=1) + np.eye(5, k=-1)))
    assert factor(mat).negative == int(np.sum(np.linalg.eigvalsh(mat.toarray()) < 0))


def test_clamped_strip_buckles_into_the_closed_form_elastica():
    """A strip clamped at both ends and pushed together buckles into the elastica
    whose apex height follows from its chord alone: h = k l / K(m), with
    chord / l = 2 E(m) / K(m) - 1 (clamped and pinned ends share these)."""
    length, width = 20.0, 1.0
    verts, tris = grid(41, 3, length=length, width=width)
    shell = ShellEnergy(verts, tris, **PET)
    end_l = np.flatnonzero(verts[:, 0] <= 0.5 + 1e-9)  # the first two columns: a clamp
    end_r = np.flatnonzero(verts[:, 0] >= length - 0.5 - 1e-9)
    fixed = np.concatenate([3 * end_l[:, None] + np.arange(3), 3 * end_r[:, None] + np.arange(3)])
    fixed = np.sort(fixed.ravel())
    free = np.setdiff1d(np.arange(shell.size), fixed)
    u = shell.flat_state()
    u[3 * np.arange(shell.n) + 2] = 0.05 * np.sin(np.pi * verts[:, 0] / length) ** 2
    free_length = length - 1.0  # between the clamps
    for shortening in np.linspace(0.5, 4.0, 8):
        u[3 * end_r] = verts[end_r, 0] - shortening
        res = minimize(
            lambda v: sum(shell.energy(v)), shell.gradient, shell.hessian, u, free, tol=1e-9
        )
        u = res.u
    rho = (free_length - 4.0) / free_length
    m = elastica.m_from_chord_ratio(rho)
    expected = float(elastica.apex_height(m, free_length))
    # pushed 2.6 % past buckling in its first step, the strip may take either
    # side: which one is rounding's choice, and not what this test is about
    height = np.max(np.abs(shell.positions(u)[:, 2]))
    assert height == pytest.approx(expected, rel=0.02)


def _twist_stiffness(verts, tris, length, width, angle=0.02):
    """GJ (N mm^2) of a strip along X from the energy of twisting one end by ``angle``
    about the strip's axis, the other end held: ``E = GJ angle^2 / (2 length)``."""
    shell = ShellEnergy(verts, tris, **PET)
    u = shell.flat_state()
    ends = np.flatnonzero((verts[:, 0] < 1e-9) | (verts[:, 0] > length - 1e-9))
    turn = np.where(verts[ends, 0] > 0.5 * length, angle, 0.0)
    across = verts[ends, 1] - 0.5 * width
    u[3 * ends + 1] = 0.5 * width + across * np.cos(turn)
    u[3 * ends + 2] = across * np.sin(turn)
    fixed = (3 * ends[:, None] + np.arange(3)).ravel()
    free = np.setdiff1d(np.arange(shell.size), fixed)
    res = minimize(lambda v: sum(shell.energy(v)), shell.gradient, shell.hessian, u, free, tol=1e-8)
    return 2.0 * sum(shell.energy(res.u)) * length / angle**2


def test_a_twisted_strip_has_the_plates_torsional_stiffness():
    """Twisting is bending on the diagonals here: a strip 1.5 mm wide resists twist
    with the Kirchhoff plate's ``G w t^3 / 3`` (the ribbons' tilt depends on it).
    Diagonals all one way meet it; the zig-zag the sheet mesher lays between a
    ribbon's offset vertex lines comes within 12 % above it."""
    from kirigami_cli.geometry.sheet_mesh import _zip

    length, width = 20.0, 1.5
    shear = PET["youngs_modulus"] / (2.0 * (1.0 + PET["poisson"]))
    plate = shear * width * PET["thickness"] ** 3 / 3.0
    verts, tris = grid(21, 3, length=length, width=width, alternate=False)
    assert _twist_stiffness(verts, tris, length, width) == pytest.approx(plate, rel=0.01)
    # as a ribbon is meshed: three lines along it (X across, Y along), the middle
    # one's vertices evenly spaced from a third of a step in from each end
    lines, pts = [], []
    for k, inset in enumerate((0.0, 0.35, 0.0)):
        n = int(np.ceil((length - 2.0 * inset) / 1.5))
        ys = np.unique(np.concatenate([[0.0, length], np.linspace(inset, length - inset, n + 1)]))
        lines.append(np.arange(len(pts), len(pts) + ys.size))
        pts += [(0.5 * width * k, y) for y in ys]
    verts = np.array(pts)
    tris = np.array(_zip(lines[0], lines[1], verts, True) + _zip(lines[1], lines[2], verts, True))
    # turned to run along X (swapping the axes reverses the triangles' orientation)
    verts, tris = verts[:, ::-1].copy(), tris[:, ::-1].copy()
    ratio = _twist_stiffness(verts, tris, length, width) / plate
    assert 1.0 < ratio < 1.12


def _tilted_saddle(slope: float):
    """A saddle in ``x0`` (curvature -1, a double well beyond it) whose gradient
    along that mode is ``slope`` at the origin, stiff in the other unknowns."""
    import scipy.sparse as sp

    stiff = np.arange(2.0, 8.0)

    def energy(u):
        return float(-0.5 * u[0] ** 2 + 0.25 * u[0] ** 4 + slope * u[0] + 0.5 * stiff @ u[1:] ** 2)

    def gradient(u):
        return np.concatenate([[-u[0] + u[0] ** 3 + slope], stiff * u[1:]])

    def hessian(u):
        return sp.csr_matrix(np.diag(np.concatenate([[-1.0 + 3.0 * u[0] ** 2], stiff])))

    return energy, gradient, hessian


@pytest.mark.parametrize("slope", [0.2, -0.2])
def test_a_negative_curvature_step_goes_down_the_slope(slope):
    """Near a saddle but off it, the step along the unstable mode ends up going down
    the slope: where the mode's own sign (largest entry positive) climbs at every
    length tried (a positive slope here), the other sign is taken."""
    from kirigami_cli.mechanics.shell.solver import _negative_curvature_step

    energy, _, hessian = _tilted_saddle(slope)
    u = np.zeros(7)
    free = np.arange(7)
    moved = _negative_curvature_step(energy, u, free, hessian(u), energy(u), step_size=0.1)
    assert moved is not None
    trial, e1 = moved
    assert e1 < energy(u)
    assert np.sign(trial[0]) == -np.sign(slope)


def test_the_unstable_mode_is_found_where_stable_ones_lie_nearer_zero():
    """Past a ribbon's snap the negative eigenvalue can lie farther from zero than
    three positive ones (here -1 beside 0.01, 0.02, 0.03): the step still goes
    down the unstable mode, not None (the three nearest zero alone are all
    positive)."""
    import scipy.sparse as sp

    from kirigami_cli.mechanics.shell.solver import _negative_curvature_step

    stiff = np.array([0.01, 0.02, 0.03, 5.0, 6.0, 7.0])

    def energy(u):
        return float(-0.5 * u[0] ** 2 + 0.25 * u[0] ** 4 + 0.5 * stiff @ u[1:] ** 2)

    h = sp.csr_matrix(np.diag(np.concatenate([[-1.0], stiff])))
    u = np.zeros(7)
    moved = _negative_curvature_step(energy, u, np.arange(7), h, energy(u), step_size=0.1)
    assert moved is not None
    trial, e1 = moved
    assert e1 < energy(u) and abs(trial[0]) > 0.05
    np.testing.assert_allclose(trial[1:], 0.0, atol=1e-8)


def test_newton_leaves_an_exactly_symmetric_saddle_for_a_stable_state():
    """On the saddle itself (no slope, no imperfection) the solver steps off along
    the unstable mode, deterministically, and ends on one of the two wells."""
    energy, gradient, hessian = _tilted_saddle(0.0)
    ends = [
        minimize(energy, gradient, hessian, np.zeros(7), np.arange(7), tol=1e-10).u
        for _ in range(2)
    ]
    assert abs(ends[0][0]) == pytest.approx(1.0, abs=1e-8)
    np.testing.assert_array_equal(ends[0], ends[1])
