"""Unit tests of :mod:`kirigami_cli.mechanics.surface` against closed forms.

* the tilt ``alpha1`` of a ribbon's plane against the paper's joint relations
  ``1 - cos psi = (1 - cos alpha_e) / sin^2 a`` and ``tan alpha1 = cot(psi/2) / sin beta``,
  its mirror symmetry, its fallback and its continuity there;
* the frames, the placed elastica and the meshes against their definitions;
* the Gaussian curvature at the centre on a parabolic backbone, where it is exact.
"""

from __future__ import annotations

import numpy as np
import pytest

from kirigami_cli.mechanics import elastica, surface

CHORD = 10.0


def _ribbon(beta: float, m: float):
    """One ribbon along Y whose boundary rises at angle ``beta`` (left to right) at its
    top end and falls at its bottom end, as on the left half of a dome."""
    top = np.array([[0.0, 0.5 * CHORD]])
    bottom = np.array([[0.0, -0.5 * CHORD]])
    t_top = np.array([[np.cos(beta), np.sin(beta)]])
    t_bottom = np.array([[np.cos(beta), -np.sin(beta)]])
    return surface.tilt(top, bottom, t_top, t_bottom, np.array([m]))


@pytest.mark.parametrize("m", [0.01, 0.1, 0.3, 0.6])
@pytest.mark.parametrize("beta", [0.05, 0.3, 0.6])
def test_tilt_matches_the_joint_relations(beta, m):
    """Chord along Y: the chord-tangent angle a has sin a = cos beta, and the elastica's
    end angle alpha_e = 2 arcsin sqrt(m) has 1 - cos alpha_e = 2 m."""
    assert np.cos(beta) ** 2 > m  # a twist reaches the end angle (else: the fallback)
    psi = np.arccos(1.0 - 2.0 * m / np.cos(beta) ** 2)
    alpha, fallback = _ribbon(beta, m)
    assert not fallback[0]
    # the ribbon leans outwards (to -X) where the boundary rises to the right
    assert alpha[0] == pytest.approx(np.arctan2(1.0 / np.tan(0.5 * psi), -np.sin(beta)), rel=1e-12)
    assert 0.5 * np.pi < alpha[0] < np.pi


@pytest.mark.parametrize("m", [0.05, 0.4])
def test_tilt_is_mirror_symmetric_in_the_boundary_slope(m):
    left, _ = _ribbon(0.4, m)
    right, _ = _ribbon(-0.4, m)
    assert left[0] + right[0] == pytest.approx(np.pi, rel=1e-14)
    level, _ = _ribbon(0.0, m)
    assert level[0] == pytest.approx(0.5 * np.pi, rel=1e-14)


def test_tilt_averages_the_two_ends():
    """With different slopes at the two ends the tilt is the circular mean of the two
    single-end tilts (each the tilt of a mirror-symmetric ribbon with that slope)."""
    m = 0.2
    top, bottom = np.array([[0.0, 5.0]]), np.array([[0.0, -5.0]])
    t_top = np.array([[np.cos(0.2), np.sin(0.2)]])
    t_bottom = np.array([[np.cos(0.5), -np.sin(0.5)]])
    alpha, _ = surface.tilt(top, bottom, t_top, t_bottom, np.array([m]))
    a_top, _ = _ribbon(0.2, m)
    a_bottom, _ = _ribbon(0.5, m)
    mean = np.arctan2(np.sin(a_top) + np.sin(a_bottom), np.cos(a_top) + np.cos(a_bottom))
    assert alpha[0] == pytest.approx(mean[0], rel=1e-12)
    assert a_top[0] < alpha[0] < a_bottom[0]


def test_tilt_falls_back_to_the_sheet_plane_where_the_boundary_is_too_steep():
    m = 0.3
    limit = np.arccos(np.sqrt(m))  # cos^2 beta = m: psi reaches pi
    steep, fallback = _ribbon(limit + 0.1, m)
    assert fallback[0] and steep[0] == pytest.approx(np.pi)
    # continuous with the valid range: approaching the limit the ribbon lies down
    near, near_fallback = _ribbon(limit - 1e-6, m)
    assert not near_fallback[0] and np.pi - near[0] < 1e-2
    mirrored, mirrored_fallback = _ribbon(-(limit + 0.1), m)
    assert mirrored_fallback[0] and mirrored[0] == pytest.approx(0.0, abs=1e-12)


def test_an_unbuckled_ribbon_stands_upright_however_steep_its_boundary():
    alpha, fallback = _ribbon(1.4, 0.0)
    assert alpha[0] == 0.5 * np.pi and not fallback[0]


# -- frames and placed ribbons ------------------------------------------------------------


@pytest.fixture
def three():
    """Three ribbons with chords in different directions and tilts."""
    top = np.array([[0.0, 5.0], [3.0, 4.0], [6.0, 3.5]])
    bottom = np.array([[0.0, -5.0], [3.5, -4.0], [5.0, -2.5]])
    alpha = np.array([0.5 * np.pi, 1.2, 2.5])
    return top, bottom, alpha


def test_frames_are_orthonormal_and_tilted_by_alpha(three):
    top, bottom, alpha = three
    mid, cdir, defl = surface.frames(top, bottom, alpha)
    np.testing.assert_allclose(mid[:, :2], 0.5 * (top + bottom))
    np.testing.assert_array_equal(mid[:, 2], 0.0)
    np.testing.assert_allclose(np.linalg.norm(cdir, axis=1), 1.0, rtol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(defl, axis=1), 1.0, rtol=1e-15)
    np.testing.assert_allclose(np.sum(cdir * defl, axis=1), 0.0, atol=1e-15)
    np.testing.assert_array_equal(cdir[:, 2], 0.0)
    np.testing.assert_allclose(
        cdir[:, :2] * np.linalg.norm(top - bottom, axis=1)[:, None], top - bottom
    )
    # alpha1 is the angle from the in-plane normal p = (c_y, -c_x, 0) towards +Z
    p = np.column_stack([cdir[:, 1], -cdir[:, 0], np.zeros(3)])
    np.testing.assert_allclose(np.arctan2(defl[:, 2], np.sum(defl * p, axis=1)), alpha, rtol=1e-14)
    np.testing.assert_allclose(defl[0], [0.0, 0.0, 1.0], atol=1e-15)


def test_ribbon_curves_are_the_elastica_in_the_tilted_plane(three):
    top, bottom, alpha = three
    mid, cdir, defl = surface.frames(top, bottom, alpha)
    m = np.array([0.0, 0.2, 0.5])
    length = np.linalg.norm(top - bottom, axis=1) / elastica.chord_ratio(m)
    curves = surface.ribbon_curves(mid, cdir, defl, m, length, 101)
    assert curves.shape == (3, 101, 3)
    # pinned at the ends on the flat boundary, bottom end first
    np.testing.assert_allclose(curves[:, 0, :2], bottom, atol=1e-12)
    np.testing.assert_allclose(curves[:, -1, :2], top, atol=1e-12)
    np.testing.assert_allclose(curves[:, [0, -1], 2], 0.0, atol=1e-12)
    # the apex (middle sample) is M + h d
    apex = surface.apexes(mid, defl, np.asarray(elastica.apex_height(m, length)))
    np.testing.assert_allclose(curves[:, 50], apex, atol=1e-12)
    # planar, in the plane of chord and deflection, and inextensible
    normal = np.cross(cdir, defl)
    np.testing.assert_allclose(
        np.einsum("nkd,nd->nk", curves - mid[:, None], normal), 0.0, atol=1e-12
    )
    arc = np.linalg.norm(np.diff(curves, axis=1), axis=2).sum(axis=1)
    np.testing.assert_allclose(arc, length, rtol=1e-3)
    assert np.all(arc <= length * (1.0 + 1e-12))  # chords of the curve


def test_ribbon_strips_have_the_ribbons_widths(three):
    top, bottom, alpha = three
    mid, cdir, defl = surface.frames(top, bottom, alpha)
    m = np.array([0.1, 0.2, 0.3])
    length = np.linalg.norm(top - bottom, axis=1) / elastica.chord_ratio(m)
    curves = surface.ribbon_curves(mid, cdir, defl, m, length, 9)
    widths = np.array([1.0, 1.5, 2.0])
    verts, faces = surface.ribbon_strips(curves, cdir, defl, widths)
    assert verts.shape == (2 * 3 * 9, 3) and faces.shape == (2 * 3 * 8, 3)
    pairs = verts.reshape(3, 9, 2, 3)
    across = pairs[:, :, 1] - pairs[:, :, 0]
    np.testing.assert_allclose(np.linalg.norm(across, axis=2), widths[:, None].repeat(9, 1))
    np.testing.assert_allclose(0.5 * (pairs[:, :, 0] + pairs[:, :, 1]), curves, atol=1e-14)
    np.testing.assert_allclose(np.einsum("nkd,nd->nk", across, cdir), 0.0, atol=1e-14)
    assert faces.min() == 0 and faces.max() == len(verts) - 1
    # every face lies on its own ribbon
    assert np.all(faces // 18 == faces[:, :1] // 18)


def test_boundary_strip_offsets_the_ring_by_half_the_width():
    ring = np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0], [10.0, 6.0], [0.0, 6.0]])
    verts, faces = surface.boundary_strip(ring, 1.0)
    assert verts.shape == (10, 3) and faces.shape == (10, 3)
    outer, inner = verts[0::2, :2], verts[1::2, :2]
    np.testing.assert_array_equal(verts[:, 2], 0.0)
    # the bisector at each vertex: exactly w apart, centred on the ring
    np.testing.assert_allclose(np.linalg.norm(inner - outer, axis=1), 1.0, rtol=1e-14)
    np.testing.assert_allclose(0.5 * (inner + outer), ring, atol=1e-14)
    # on a straight edge the strip's edges are w/2 from the centre line, inside and out
    np.testing.assert_allclose(inner[1], [5.0, 0.5], atol=1e-14)
    np.testing.assert_allclose(outer[1], [5.0, -0.5], atol=1e-14)
    # consistently oriented: all faces wind the same way seen from +Z
    tri = verts[faces][:, :, :2]
    u, v = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    assert np.all(area > 0.0) or np.all(area < 0.0)


def test_boundary_strip_leaves_out_the_skipped_segments():
    ring = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 6.0], [0.0, 6.0]])
    verts, faces = surface.boundary_strip(ring, 1.0, skip=(1, 3))
    assert faces.shape == (4, 3)
    used = {frozenset(f // 2) for f in faces}
    assert used == {frozenset({0, 1}), frozenset({2, 3})}  # segments 0 -> 1 and 2 -> 3


# -- Gaussian curvature at the centre -----------------------------------------------------


@pytest.mark.parametrize("a", [0.01, -0.02])
@pytest.mark.parametrize("centre", [0.0, 0.7])
def test_gaussian_curvature_on_a_parabolic_backbone(a, centre):
    """Apexes on z = z0 - a (x - x_c)^2 with upright normals: the backbone's normal
    curvature is -2a, the ribbons' -kappa (they bend away from the normal), so
    K = 2 a kappa exactly (the fit is quadratic): a dome for a > 0, a saddle for a < 0."""
    x = np.linspace(-10.0, 10.0, 11) + centre
    apex = np.column_stack([x, np.zeros_like(x), 3.0 - a * (x - centre) ** 2])
    normal = np.tile([0.0, 0.0, 1.0], (x.size, 1))
    kappa = np.full(x.size, 0.15)
    k = surface.centre_gaussian_curvature(x, apex, normal, kappa, centre)
    assert k == pytest.approx(2.0 * a * 0.15, rel=1e-9)
    assert np.sign(k) == np.sign(a)


def test_gaussian_curvature_interpolates_the_ribbon_curvature_at_the_centre():
    x = np.array([-3.0, -1.0, 1.0, 3.0, 5.0])
    apex = np.column_stack([x, np.zeros(5), 2.0 - 0.05 * x**2])
    normal = np.tile([0.0, 0.0, 1.0], (5, 1))
    kappa = np.array([0.3, 0.1, 0.2, 0.3, 0.4])
    k = surface.centre_gaussian_curvature(x, apex, normal, kappa, 0.0)
    assert k == pytest.approx(2.0 * 0.05 * 0.15, rel=1e-9)  # kappa(0) = (0.1 + 0.2) / 2
    flat_middle = kappa.copy()
    flat_middle[1:3] = 0.0  # the two ribbons either side of the centre are still flat
    assert surface.centre_gaussian_curvature(x, apex, normal, flat_middle, 0.0) == 0.0


def test_end_caps_fill_the_inside_of_the_strip_beyond_the_ribbons():
    from shapely import Polygon, box

    theta = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
    ring = np.column_stack([20.0 * np.cos(theta), 8.0 * np.sin(theta)])  # an ellipse
    verts, faces = surface.end_caps(ring, 1.5, -15.0, 12.0)
    assert np.all(verts[:, 2] == 0.0)
    tri = verts[faces][:, :, :2]
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    area = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
    assert np.all(area > 0.0)  # counter-clockwise from +Z
    inner = Polygon(ring).buffer(-0.75, join_style="mitre")
    expected = (
        inner.intersection(box(-30, -30, -15.0, 30)).area
        + inner.intersection(box(12.0, -30, 30, 30)).area
    )
    assert area.sum() == pytest.approx(expected, rel=1e-9)
    assert verts[:, 0].max() <= 20.0 - 0.75 + 1e-9
    assert np.all((verts[:, 0] <= -15.0 + 1e-9) | (verts[:, 0] >= 12.0 - 1e-9))


def test_end_caps_are_empty_where_the_ribbons_reach_the_strip():
    theta = np.linspace(0.0, 2.0 * np.pi, 100, endpoint=False)
    ring = np.column_stack([20.0 * np.cos(theta), 8.0 * np.sin(theta)])
    verts, faces = surface.end_caps(ring, 1.5, -25.0, 25.0)
    assert verts.shape == (0, 3) and faces.shape == (0, 3)
