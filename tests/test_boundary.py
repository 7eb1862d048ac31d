"""Unit tests of the boundary ribbon's modules against closed forms and finite differences.

* :mod:`~kirigami_cli.mechanics.boundary`: the reference discretisation (segment
  lengths, grips, mirror symmetry, joints, end edges);
* :mod:`~kirigami_cli.mechanics.boundary_state`: angles to vertices, the stiffness
  matrix against the O(N) bending energy;
* :mod:`~kirigami_cli.mechanics.kinematic`: the affine map on a rhombus, whose
  Y-scale has a closed form;
* :mod:`~kirigami_cli.mechanics.equilibrium`: the SQP problem's gradient and
  constraint Jacobians against central differences, and its solutions against
  the constraints.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from conftest import DESIGNS, count_solves

from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics import (
    boundary,
    boundary_state,
    equilibrium,
    forward,
    kinematic,
    ribbon_energy,
)

SHEET = forward.PAPER_SHEET

#: Half-axes of the rhombus (mm): vertices (+-A, 0), (0, +-B).
A, B = 20.0, 8.0
W_B = 0.75


def rhombus_precursor():
    outline = np.array([[A, 0.0], [0.0, B], [-A, 0.0], [0.0, -B]])
    return build_precursor(outline, ribbon_width=1.5, cut_width=0.2, boundary_width=W_B)


def egg_precursor():
    """A sheet whose lower half is flatter than its upper one: no mirror symmetry."""
    t = np.linspace(0.0, 2.0 * np.pi, 240, endpoint=False)
    y = np.where(np.sin(t) > 0.0, 12.0, 7.0) * np.sin(t)
    return build_precursor(
        np.column_stack([20.0 * np.cos(t), y]), ribbon_width=1.5, cut_width=0.2, boundary_width=W_B
    )


@pytest.fixture(scope="module")
def circle():
    return forward.basic_precursor("circle")


@pytest.fixture(scope="module")
def vase():
    return make_design(load_target(DESIGNS / "vase.toml"), Options(verify=False)).precursor


def _stiffnesses(pre, ref):
    bb = SHEET["youngs_modulus"] * SHEET["thickness"] * pre.boundary_width**3 / 12.0
    bd = ribbon_energy.bending_stiffness(
        SHEET["youngs_modulus"], SHEET["poisson"], SHEET["thickness"], ref.widths
    )
    return bb, np.asarray(bd)


# -- reference geometry -------------------------------------------------------------


@pytest.mark.parametrize("kind", ["circle", "rhombus", "egg"])
def test_halves_are_chains_of_their_segments(circle, kind):
    pre = {"circle": circle, "rhombus": rhombus_precursor(), "egg": egg_precursor()}[kind]
    ref = boundary.reference(pre, 64)
    for half in (ref.upper, ref.lower):
        assert half.points.shape == (65, 2) and half.h.shape == half.theta0.shape == (64,)
        d = np.diff(half.points, axis=0)
        np.testing.assert_allclose(half.h, np.hypot(d[:, 0], d[:, 1]), rtol=1e-14)
        np.testing.assert_allclose(
            d, half.h[:, None] * np.c_[np.cos(half.theta0), np.sin(half.theta0)], atol=1e-12
        )
        # resampled uniformly in arc length: equal segments up to the polygon's corners
        assert np.ptp(half.h) <= 1e-2 * half.h.mean()
        # left to right, from grip to grip
        np.testing.assert_array_equal(half.points[[0, -1]], ref.grips)
        assert np.all(np.abs(np.diff(half.theta0)) < np.pi)  # unwrapped
    # the upper half runs over the top, the lower one under the bottom
    assert ref.upper.points[1:-1, 1].min() > ref.centre[1] > ref.lower.points[1:-1, 1].max()
    np.testing.assert_allclose(ref.centre, ref.grips.mean(axis=0))
    assert boundary.grip_gap(ref) == ref.grips[1, 0] - ref.grips[0, 0]


def test_circle_reference_matches_the_inset_circle(circle):
    """The centre line of a circle of radius R is the circle of radius R - w_b/2."""
    ref = boundary.reference(circle, 128)
    r = 15.0 - 0.5 * circle.boundary_width
    assert ref.x_span == pytest.approx(30.0, rel=1e-12)
    assert boundary.grip_gap(ref) == pytest.approx(2.0 * r, rel=1e-6)
    assert np.hypot(*ref.upper.points.T) == pytest.approx(np.full(129, r), rel=1e-3)
    assert ref.upper.length == pytest.approx(np.pi * r, rel=1e-4)
    # pointed ends: the reach is where a half is pulled straight from grip to grip
    reach = (ref.upper.length - boundary.grip_gap(ref)) / ref.x_span
    assert ref.max_strain() == pytest.approx(reach, rel=1e-12)


def test_rhombus_grips_are_the_inset_tips():
    """A mitre inset by w_b/2 moves a tip of half-angle phi inwards by (w_b/2) / sin(phi)."""
    ref = boundary.reference(rhombus_precursor(), 64)
    phi = np.arctan2(B, A)
    assert ref.x_span == 2.0 * A
    assert boundary.grip_gap(ref) == pytest.approx(2.0 * A - W_B / np.sin(phi), rel=1e-12)
    np.testing.assert_allclose(ref.grips[:, 1], 0.0, atol=1e-12)


@pytest.mark.parametrize("kind", ["circle", "rhombus"])
def test_symmetric_sheets_have_mirror_image_halves(circle, kind):
    pre = circle if kind == "circle" else rhombus_precursor()
    ref = boundary.reference(pre, 64)
    axis = ref.centre[1]
    assert ref.symmetric
    np.testing.assert_array_equal(ref.lower.points, boundary.mirror(ref.upper.points, axis))
    np.testing.assert_array_equal(ref.lower.theta0, -ref.upper.theta0)
    np.testing.assert_array_equal(ref.bottom.ends, boundary.mirror(ref.top.ends, axis))


def test_an_asymmetric_sheet_is_solved_as_two_halves():
    ref = boundary.reference(egg_precursor(), 64)
    assert not ref.symmetric
    assert ref.upper.length > ref.lower.length  # the upper half bulges further
    assert np.max(np.abs(boundary.mirror(ref.upper.points, ref.centre[1]) - ref.lower.points)) > 1.0


def test_mirror_is_an_involution_about_its_axis():
    pts = np.array([[1.0, 2.0], [-3.0, 0.5]])
    out = boundary.mirror(pts, 1.0)
    np.testing.assert_array_equal(out, [[1.0, 0.0], [-3.0, 1.5]])
    np.testing.assert_array_equal(boundary.mirror(out, 1.0), pts)
    assert out is not pts


@pytest.mark.parametrize("kind", ["circle", "egg"])
def test_joints_rebuild_the_ribbon_ends_in_the_flat_sheet(circle, kind):
    pre = circle if kind == "circle" else egg_precursor()
    ref = boundary.reference(pre, 64)
    assert ref.n_ribbons == len(pre.ribbons)
    np.testing.assert_array_equal(ref.lengths, [r.length for r in pre.ribbons])
    assert np.all(np.diff(ref.ribbon_x) > 0.0)
    np.testing.assert_array_equal(ref.top.ends, [[r.x, r.y_end] for r in pre.ribbons])
    if not ref.symmetric:
        np.testing.assert_array_equal(ref.bottom.ends, [[r.x, r.y_start] for r in pre.ribbons])
    for half, joints in ((ref.upper, ref.top), (ref.lower, ref.bottom)):
        rebuilt = boundary_state.joint_positions(half.points, half.theta0, joints)
        np.testing.assert_allclose(rebuilt, joints.ends, atol=1e-12)
        # each end is joined to the segment nearest to it, within half a boundary width
        seg = joints.segment
        assert np.all((seg >= 0) & (seg < half.h.size))
        assert np.all(np.hypot(*joints.offset.T) <= half.h[seg] + pre.boundary_width)


def test_end_edge_ribbons_join_the_halves_corners(vase):
    ref = boundary.reference(vase, 64, end_edge_ribbons=True)
    assert ref.edges == (True, True)
    np.testing.assert_array_equal(ref.end_edge, [True] + [False] * (ref.n_ribbons - 2) + [True])
    for k, i in ((0, 0), (-1, -1)):
        corner_top, corner_bottom = ref.upper.points[k], ref.lower.points[k]
        assert corner_top[0] == corner_bottom[0] == ref.ribbon_x[i]
        assert ref.lengths[i] == pytest.approx(corner_top[1] - corner_bottom[1], rel=1e-12)
        np.testing.assert_allclose(ref.grips[k], 0.5 * (corner_top + corner_bottom))
        assert ref.widths[i] == vase.boundary_width
    np.testing.assert_array_equal(ref.top.ends[[0, -1]], ref.upper.points[[0, -1]])
    plain = boundary.reference(vase, 64)
    assert plain.edges == (False, False) and plain.n_ribbons == ref.n_ribbons - 2
    # an end edge's corners may move towards the grip axis: the reach is an upper bound
    lo, hi = ref.end_y_range(+1, 0)
    assert lo == pytest.approx(ref.grips[0, 1]) and hi == pytest.approx(ref.upper.points[0, 1])


def test_reach_hint_only_speaks_of_end_edges(vase, circle):
    assert boundary.reach_hint(boundary.reference(circle, 32)) == ""
    assert "end_edges='boundary'" in boundary.reach_hint(boundary.reference(vase, 32, True))


def test_a_single_ribbon_is_refused(circle):
    one = dataclasses.replace(circle, slits=circle.slits[:2])
    assert len(one.ribbons) == 1
    with pytest.raises(
        DesignError,
        match=r"^the forward model needs at least two ribbons, and this sheet has 1: make the "
        r"ribbons narrower \(more of them\), or allow shorter slits \(min_slit_length\)$",
    ):
        boundary.reference(one, 32)


# -- the deformed state ---------------------------------------------------------------


def test_chain_of_the_reference_angles_is_the_reference(circle):
    ref = boundary.reference(circle, 64)
    half = ref.upper
    np.testing.assert_allclose(
        boundary_state.chain(half.points[0], half.h, half.theta0), half.points, atol=1e-12
    )
    assert boundary_state.bending_energy(half, half.theta0, 1.0) == 0.0


def test_bending_energy_is_the_stiffness_matrix_quadratic_form(circle):
    ref = boundary.reference(circle, 48)
    half = ref.upper
    hmat = boundary_state.stiffness_matrix(half)
    np.testing.assert_array_equal(hmat, hmat.T)
    assert np.linalg.eigvalsh(hmat).min() > 0.0  # the clamped ends make it definite
    rng = np.random.default_rng(3)
    for _ in range(3):
        d = 0.01 * rng.normal(size=half.h.size)
        energy = boundary_state.bending_energy(half, half.theta0 + d, 2.5)
        assert energy == pytest.approx(0.5 * 2.5 * d @ hmat @ d, rel=1e-12)
    # a rigid rotation bends nothing inside but turns both clamped ends
    c = 0.01
    rigid = boundary_state.bending_energy(half, half.theta0 + c, 1.0)
    assert rigid == pytest.approx(0.5 * c**2 * (2.0 / half.h[0] + 2.0 / half.h[-1]), rel=1e-12)


def test_joint_jacobian_matches_finite_differences(circle):
    ref = boundary.reference(circle, 24)
    half, joints = ref.upper, ref.top
    seg = np.arange(half.h.size)
    before = seg[None, :] < joints.segment[:, None]
    rng = np.random.default_rng(5)
    theta = half.theta0 + 0.05 * rng.normal(size=half.h.size)
    jx, jy = boundary_state.joint_jacobian(half.h, theta, joints, before)

    def ends(th):
        return boundary_state.joint_positions(
            boundary_state.chain(half.points[0], half.h, th), th, joints
        )

    step = 1e-6
    for k in range(half.h.size):
        e = np.zeros(half.h.size)
        e[k] = step
        diff = (ends(theta + e) - ends(theta - e)) / (2.0 * step)
        np.testing.assert_allclose(jx[:, k], diff[:, 0], atol=1e-8)
        np.testing.assert_allclose(jy[:, k], diff[:, 1], atol=1e-8)


def test_closed_ring_closes_end_edges_along_their_chords(vase, circle):
    for pre, edges in ((circle, False), (vase, True)):
        ref = boundary.reference(pre, 32, edges)
        cfg = kinematic.kinematic(ref, 0.0, 1.0)
        ring, chords = boundary_state.closed_ring(cfg, ref)
        n = ref.upper.h.size
        assert len(ring) == 2 * n + (2 if edges else 0)
        assert len(chords) == (2 if edges else 0)
        for i in chords:  # an end edge's chord is vertical, at a grip's x
            a, b = ring[i], ring[(i + 1) % len(ring)]
            assert a[0] == b[0] and abs(a[1] - b[1]) > pre.boundary_width
        # counter-clockwise: positive signed area
        x, y = ring.T
        assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) > 0.0


# -- the kinematic map -------------------------------------------------------------------


@pytest.mark.parametrize("eps", [0.0, 0.02, 0.05, 0.07])
def test_kinematic_map_of_a_rhombus_matches_its_closed_form(eps):
    """Every segment of a rhombus's half has the slope tan(phi): the affine map keeps
    its length iff sx^2 cos^2 phi + sy^2 sin^2 phi = 1, so sy is closed-form."""
    ref = boundary.reference(rhombus_precursor(), 64)
    phi = np.arctan2(B, A)
    gap = boundary.grip_gap(ref)
    sx = 1.0 + eps * ref.x_span / gap
    sy = np.sqrt(1.0 - (sx * np.cos(phi)) ** 2) / np.sin(phi)
    cfg = kinematic.kinematic(ref, eps, 1.0)
    assert cfg.scale == pytest.approx(sy, rel=1e-13, abs=1e-15)
    scale = np.array([sx, sy])
    np.testing.assert_allclose(
        cfg.upper, ref.centre + (ref.upper.points - ref.centre) * scale, atol=1e-12
    )
    np.testing.assert_allclose(
        cfg.top, ref.centre + (ref.top.ends - ref.centre) * scale, atol=1e-12
    )
    # the grips are (1 + eps) X_span apart in outline terms, the boundary keeps its length
    assert cfg.upper[-1, 0] - cfg.upper[0, 0] == pytest.approx(gap + eps * ref.x_span, rel=1e-13)
    for before, after in ((ref.upper.points, cfg.upper), (ref.lower.points, cfg.lower)):
        length = np.hypot(*np.diff(after, axis=0).T).sum()
        assert length == pytest.approx(np.hypot(*np.diff(before, axis=0).T).sum(), rel=1e-13)
    # every ribbon's chord becomes s l
    chords = np.linalg.norm(cfg.top - cfg.bottom, axis=1)
    np.testing.assert_allclose(chords, sy * ref.lengths, rtol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(cfg.top_tangent, axis=1), 1.0, rtol=1e-14)


def test_kinematic_limit_of_a_rhombus_is_where_it_flattens():
    ref = boundary.reference(rhombus_precursor(), 64)
    phi = np.arctan2(B, A)
    limit = (1.0 / np.cos(phi) - 1.0) * boundary.grip_gap(ref) / ref.x_span
    assert kinematic.kinematic_limit(ref) == pytest.approx(limit, rel=1e-12)
    kinematic.kinematic(ref, 0.99 * limit, 1.0)
    with pytest.raises(DesignError, match=r"allows at most 0\.07314"):
        kinematic.kinematic(ref, 1.01 * limit, 1.0)


def test_kinematic_bending_energy_is_the_boundarys(circle):
    ref = boundary.reference(circle, 48)
    cfg = kinematic.kinematic(ref, 0.2, 3.0)
    n = ref.upper.h.size
    expected = boundary_state.bending_energy(ref.upper, cfg.theta[:n], 3.0)
    expected += boundary_state.bending_energy(ref.lower, cfg.theta[n:], 3.0)
    assert cfg.energy_boundary == pytest.approx(expected, rel=1e-14) and expected > 0.0
    # the angles are the mapped segments' own, on the reference's branch
    d = np.diff(cfg.upper, axis=0)
    np.testing.assert_allclose(
        np.exp(1j * cfg.theta[:n]), (d[:, 0] + 1j * d[:, 1]) / np.hypot(*d.T)
    )
    assert np.max(np.abs(cfg.theta[:n] - ref.upper.theta0)) < 0.5


# -- the energy problem and its solver ---------------------------------------------------


def _central_differences(f, x, step=1e-6):
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = step
        cols.append((np.atleast_1d(f(x + e)) - np.atleast_1d(f(x - e))) / (2.0 * step))
    return np.array(cols).T


@pytest.mark.parametrize(
    ("kind", "symmetric", "eps"),
    [("circle", True, 0.2), ("circle", False, 0.2), ("vase", True, 0.05), ("vase", False, 0.05)],
)
def test_energy_gradient_and_constraint_jacobians_match_finite_differences(
    circle, vase, kind, symmetric, eps
):
    pre, edges = (circle, False) if kind == "circle" else (vase, True)
    ref = boundary.reference(pre, 24, edges)
    if not symmetric:
        ref = dataclasses.replace(ref, symmetric=False)
    solver = equilibrium.EnergySolver(ref, *_stiffnesses(pre, ref))
    cfg = solver.follow(eps, None)
    p = solver.problem
    assert p.free_left == edges and p.n_var == (1 if symmetric else 2) * 24 + edges
    # near the equilibrium, where the ribbons are buckled and the energy is curved
    x = p.x_of(cfg.state) + 1e-3 * np.random.default_rng(7).normal(size=p.n_var)
    _, chord, _, _, _ = p._eval(x)
    assert np.all(chord[~ref.end_edge] < ref.lengths[~ref.end_edge])
    f, g = p.fun(x)
    g_fd = _central_differences(lambda y: p.fun(y)[0], x).ravel()
    np.testing.assert_allclose(g, g_fd, atol=1e-7 * np.max(np.abs(g)))
    np.testing.assert_allclose(p.eq_jac(x), _central_differences(p.eq, x), atol=1e-8)
    np.testing.assert_allclose(p.ineq_jac(x), _central_differences(p.ineq, x), atol=1e-8)


def test_energy_of_the_whitened_variables_is_the_boundarys(circle):
    """With x = C^T (theta - theta0) the scaled boundary energy is exactly |x|^2 / 2."""
    ref = boundary.reference(circle, 24)
    bb, bd = _stiffnesses(circle, ref)
    p = equilibrium.EnergySolver(ref, bb, bd).problem
    x = 0.01 * np.random.default_rng(11).normal(size=p.n_var)
    theta = p.theta0 + p.w @ x
    energy = 2.0 * boundary_state.bending_energy(ref.upper, theta, bb)  # both halves
    assert energy / p.scale_energy == pytest.approx(0.5 * x @ x, rel=1e-10)
    np.testing.assert_allclose(p.w @ p.w_inv, np.eye(p.n_z), atol=1e-10)


@pytest.mark.parametrize("kind", ["circle", "egg"])
def test_equilibrium_meets_the_grips_and_the_ribbon_lengths(circle, kind):
    pre = circle if kind == "circle" else egg_precursor()
    ref = boundary.reference(pre, 48)
    solver = equilibrium.EnergySolver(ref, *_stiffnesses(pre, ref))
    eps = 0.1
    cfg = solver.follow(eps, None)
    gap = boundary.grip_gap(ref) + eps * ref.x_span
    for half in (cfg.upper, cfg.lower):
        np.testing.assert_allclose(half[[0, -1], 1], ref.grips[:, 1], atol=1e-9)
        assert half[-1, 0] - half[0, 0] == pytest.approx(gap, rel=1e-12)
    chords = np.linalg.norm(cfg.top - cfg.bottom, axis=1)
    assert np.all(chords <= ref.lengths * (1.0 + 1e-12)) and np.any(chords < 0.99 * ref.lengths)
    # the segments keep their lengths: the rod is inextensible
    np.testing.assert_allclose(np.hypot(*np.diff(cfg.upper, axis=0).T), ref.upper.h, rtol=1e-12)
    # an equilibrium: it does not move when started from itself
    again = solver.solve(eps, cfg.state)
    np.testing.assert_allclose(again.top, cfg.top, atol=1e-6)


def test_continuation_steps_are_at_most_max_strain_step(circle, monkeypatch):
    ref = boundary.reference(circle, 24)
    solver = equilibrium.EnergySolver(ref, *_stiffnesses(circle, ref))
    strains = count_solves(monkeypatch)
    cfg = solver.follow(0.35, None)
    assert strains == pytest.approx([0.0875, 0.175, 0.2625, 0.35])
    assert np.all(np.diff([0.0, *strains]) <= equilibrium.MAX_STRAIN_STEP)
    strains.clear()
    solver.follow(0.4, (0.35, cfg.state))
    assert strains == pytest.approx([0.4])


def test_a_strain_beyond_reach_is_refused_before_solving(circle):
    ref = boundary.reference(circle, 24)
    solver = equilibrium.EnergySolver(ref, *_stiffnesses(circle, ref))
    with pytest.raises(DesignError, match="exceeds what the inextensible boundary ribbon") as info:
        solver.follow(1.01 * ref.max_strain(), None)
    assert type(info.value) is DesignError  # not a convergence failure: no retry helps
