"""design/metrics.py: the shape error of a prediction and the sampled target surface.

Known answers (a shape against itself, a copy shifted by d), brute-force O(n^2)
Hausdorff distances and scipy's directed Hausdorff distance, and the closed-form
Euler elastica (scipy's complete elliptic integrals) for the target surface.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from scipy.spatial.distance import directed_hausdorff
from scipy.special import ellipe, ellipk

from kirigami_cli.design import metrics as metrics_module
from kirigami_cli.design.metrics import (
    ShapeError,
    cross_section_deviation,
    end_floor,
    shape_error,
    surface_distance_bound,
    target_surface,
    target_surface_mesh,
)

M_ROUND = 0.324761659287  # h/c = 1/2 (docs/mapping.md), cf. tests/golden/*.json


def _hausdorff(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric Hausdorff distance by the full O(n m) distance matrix."""
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def _rho(m: float) -> float:
    """Chord over length of the pinned elastica, 2 E/K - 1."""
    return 2.0 * ellipe(m) / ellipk(m) - 1.0


def _apex_to_chord(m: float) -> float:
    """h/c = k / (2 E - K)."""
    return math.sqrt(m) / (2.0 * ellipe(m) - ellipk(m))


@pytest.fixture(scope="module")
def dome():
    """A small target: a parabolic backbone over x in [0, 30], round cross-sections."""
    x = np.linspace(0.0, 30.0, 61)
    half = 8.0 * (1.0 - ((x - 15.0) / 15.0) ** 2)
    upper = np.column_stack([x, half])
    backbone = np.column_stack([x, half])  # h/c = 1/2: apex = chord / 2 = half-width
    points = target_surface(backbone, upper, M_ROUND, stations=12, per_ribbon=9)
    return backbone, upper, points


def _self_prediction(dome):
    backbone, upper, points = dome
    apex = backbone[5:-5:3].copy()  # predicted stations: a subset, in the interior
    return apex, upper.copy(), points.copy()


def test_a_shape_against_itself_has_zero_error(dome):
    backbone, upper, points = dome
    err = shape_error(backbone, upper, points, *_self_prediction(dome))
    assert err.backbone_max == 0.0 and err.backbone_rms == 0.0
    assert err.boundary_max == 0.0 and err.boundary_rms == 0.0
    assert err.surface_max == 0.0
    assert err.score == 0.0
    assert err.length == 30.0


def test_a_prediction_bulging_the_other_way_counts_as_the_same_shape(dome):
    """Only |z| is compared: a sheet popped down is the mirror image of one popped up."""
    backbone, upper, points = dome
    apex, pu, pp = _self_prediction(dome)
    err = shape_error(backbone, upper, points, apex * [1, -1], pu, pp * [1, 1, -1])
    assert err.backbone_max == 0.0 and err.surface_max == 0.0


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    dz=st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=20),
    a=st.floats(1.0, 10.0),
    b=st.floats(-0.2, 0.2),
)
def test_backbone_error_is_the_apex_offset_at_interpolated_stations(dz, a, b):
    """A straight target backbone z = a + b x, so interpolation between its nodes is exact."""
    x_t = np.linspace(0.0, 40.0, 9)
    backbone = np.column_stack([x_t, a + b * x_t])
    upper = np.column_stack([x_t, np.full_like(x_t, 5.0)])
    dz = np.array(dz)
    x_p = np.linspace(1.3, 38.1, dz.size)  # between the target's nodes
    z_p = a + b * x_p + dz
    apex = np.column_stack([x_p, z_p])
    pts = np.zeros((1, 3))
    err = shape_error(backbone, upper, pts, apex, upper, pts)
    # |z_pred| is compared: clip the brute-force deviation the same way
    dev = np.abs(np.abs(z_p) - (a + b * x_p))
    assert err.backbone_max == pytest.approx(dev.max(), abs=1e-12)
    assert err.backbone_rms == pytest.approx(math.sqrt(float(np.mean(dev**2))), abs=1e-12)
    assert err.backbone_max_x == x_p[int(np.argmax(dev))]
    assert err.backbone_score == pytest.approx(100.0 * dev.max() / 40.0, abs=1e-10)


def test_a_backbone_lifted_by_d_misses_by_exactly_d(dome):
    backbone, upper, points = dome
    apex, pu, pp = _self_prediction(dome)
    d = 0.75
    err = shape_error(backbone, upper, points, apex + [0.0, d], pu, pp)
    assert err.backbone_max == pytest.approx(d, rel=1e-12)
    assert err.backbone_rms == pytest.approx(d, rel=1e-12)
    assert err.boundary_max == 0.0 and err.surface_max == 0.0


def test_boundary_error_over_the_overlap_only_and_in_any_point_order(dome):
    backbone, upper, points = dome
    apex = backbone[5:-5:3]
    inside = (upper[:, 0] >= 6.0) & (upper[:, 0] <= 21.0)
    offset = 0.3 + 0.02 * upper[inside, 0]  # a tilted offset: max at the right end
    pred_upper = upper[inside] + np.column_stack([np.zeros(offset.size), offset])
    err = shape_error(backbone, upper, points, apex, pred_upper[::-1], points)
    assert err.boundary_max == pytest.approx(offset.max(), rel=1e-12)
    assert err.boundary_rms == pytest.approx(math.sqrt(float(np.mean(offset**2))), rel=1e-12)
    # no overlap at all: the boundary cannot be compared, the error is infinite
    far = pred_upper + [100.0, 0.0]
    assert shape_error(backbone, upper, points, apex, far, points).boundary_max == math.inf


def test_flat_surface_lifted_by_d_is_exactly_d_away():
    """A grid shifted along its normal: every nearest point is straight above, distance d."""
    gx, gy = np.meshgrid(np.linspace(0, 10, 11), np.linspace(-4, 4, 9))
    grid = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, 2.0)])
    line = np.array([[0.0, 1.0], [10.0, 1.0]])
    err = shape_error(line, line, grid, line, line, grid + [0.0, 0.0, 0.4])
    assert err.surface_max == pytest.approx(0.4, rel=1e-12)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 25), k=st.integers(1, 25))
def test_surface_distance_is_the_symmetric_hausdorff_distance(seed, n, k):
    rng = np.random.default_rng(seed)
    target = rng.uniform(-5.0, 5.0, (n, 3))
    target[:, 2] = np.abs(target[:, 2])
    pred = rng.uniform(-5.0, 5.0, (k, 3))  # z of either sign: compared as |z|
    line = np.array([[-5.0, 1.0], [5.0, 1.0]])
    err = shape_error(line, line, target, line, line, pred)
    folded = pred * [1.0, 1.0, 1.0]
    folded[:, 2] = np.abs(folded[:, 2])
    assert err.surface_max == pytest.approx(_hausdorff(target, folded), rel=1e-12)
    ref = max(directed_hausdorff(target, folded)[0], directed_hausdorff(folded, target)[0])
    assert err.surface_max == pytest.approx(ref, rel=1e-12)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 40),
    k=st.integers(1, 40),
    near=st.tuples(*[st.floats(-6.0, 6.0)] * 3),
)
def test_the_surface_distance_bound_is_never_above_it_and_is_it_at_its_place(seed, n, k, near):
    """The bound a search turns trials down with: below the surface distance
    wherever it is taken, and equal to it (but for its rounding margin) at the
    place the distance names, whichever side's point that is."""
    rng = np.random.default_rng(seed)
    target = rng.uniform(-5.0, 5.0, (n, 3))
    target[:, 2] = np.abs(target[:, 2])
    pred = rng.uniform(-5.0, 5.0, (k, 3))  # z of either sign: folded as the distance folds it
    line = np.array([[-5.0, 1.0], [5.0, 1.0]])
    err = shape_error(line, line, target, line, line, pred)
    assert surface_distance_bound(target, pred, near) <= err.surface_max
    at_its_place = surface_distance_bound(target, pred, err.surface_max_at)
    assert at_its_place <= err.surface_max
    assert at_its_place == pytest.approx(err.surface_max, rel=1e-8)


def test_the_surface_distance_bound_at_a_place_where_the_sheets_are_close_is_low():
    """Taken away from the largest distance, the bound is that place's: a
    flat sheet 0.5 mm above a target with a 3 mm bump has its distance (3 mm)
    at the bump and its bound 0.5 mm far from it."""
    x, y = np.meshgrid(np.linspace(0.0, 10.0, 41), np.linspace(-2.0, 2.0, 17))
    target = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    target[np.argmin(np.hypot(target[:, 0] - 5.0, target[:, 1])), 2] = 3.0
    pred = target * [1.0, 1.0, 0.0] + [0.0, 0.0, 0.5]
    line = np.array([[0.0, 1.0], [10.0, 1.0]])
    err = shape_error(line, line, target, line, line, pred)
    assert err.surface_max == pytest.approx(2.5) and err.surface_max_at == (5.0, 0.0, 3.0)
    assert surface_distance_bound(target, pred, (1.0, 1.0, 0.0)) == pytest.approx(0.5)
    assert surface_distance_bound(target, pred, (5.0, 0.0, 3.0)) == pytest.approx(2.5)


def test_surface_distance_counts_both_directions():
    """An extra point on either side sets the distance: not only prediction -> target."""
    base = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0]])
    stray = np.array([[1.0, 3.0, 1.0]])
    line = np.array([[0.0, 1.0], [2.0, 1.0]])
    with_stray = np.vstack([base, stray])
    a = shape_error(line, line, base, line, line, with_stray).surface_max
    b = shape_error(line, line, with_stray, line, line, base).surface_max
    assert a == b == pytest.approx(3.0)


def test_percentages_are_of_the_targets_length():
    err = ShapeError(
        surface_max=3.0,
        backbone_max=1.5,
        backbone_rms=0.5,
        boundary_max=2.0,
        boundary_rms=1.0,
        length=60.0,
        cross_section_max=1.2,
        backbone_max_x=12.5,
        surface_max_at=(1.0, 2.0, 3.0),
    )
    d = err.as_dict()
    assert d["target_length_mm"] == 60.0 and d["backbone_max_at_x_mm"] == 12.5
    assert d["surface_max_at_mm"] == [1.0, 2.0, 3.0]
    for key in metrics_module._PARTS:
        assert d[f"{key}_mm"] == getattr(err, key)
        assert d[f"{key}_percent"] == pytest.approx(100.0 * getattr(err, key) / 60.0, rel=1e-15)
    assert len(d) == 15
    # the headline is the surface distance, the backbone one of its parts
    assert err.score == d["surface_max_percent"] == pytest.approx(5.0)
    assert err.backbone_score == d["backbone_max_percent"] == pytest.approx(2.5)
    assert "surface 3 mm (5.00 % of length" in err.summary()
    assert "backbone 1.5, outline 2, cross-sections 1.2 mm" in err.summary()


def test_the_place_of_the_surface_distance_is_the_farther_point():
    base = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [2.0, 0.0, 1.0]])
    line = np.array([[0.0, 1.0], [2.0, 1.0]])
    stray = np.vstack([base, [[1.0, 0.0, 4.0]]])
    assert shape_error(line, line, base, line, line, stray).surface_max_at == (1.0, 0.0, 4.0)
    assert shape_error(line, line, stray, line, line, base).surface_max_at == (1.0, 0.0, 4.0)


def test_cross_section_deviation_of_the_target_itself_is_zero_and_of_a_lifted_copy_is_d():
    x = np.linspace(0.0, 30.0, 61)
    upper = np.column_stack([x, 8.0 * (1.0 - ((x - 15.0) / 15.0) ** 2)])
    verts, faces = target_surface_mesh(upper, upper, M_ROUND, stations=12, per_ribbon=201)
    curves = verts.reshape(12, 201, 3)
    assert cross_section_deviation(curves, upper, M_ROUND) < 1e-9
    lifted = curves + [0.0, 0.0, 0.3]
    assert cross_section_deviation(lifted, upper, M_ROUND) == pytest.approx(0.3, rel=1e-3)
    assert faces.shape == (2 * 11 * 200, 3)


def test_length_is_the_targets_grip_to_grip_span_along_x(dome):
    backbone, upper, points = dome
    shifted = upper + [-7.0, 0.0]
    err = shape_error(
        backbone - [7.0, 0.0], shifted, points, backbone[5:-5] - [7.0, 0.0], shifted, points
    )
    assert err.length == pytest.approx(30.0, rel=1e-15)


@pytest.mark.parametrize("q", [0.1, 0.5, 1.2])
def test_target_surface_cross_sections_are_elastica_across_the_chord(q):
    """Each station: ends at +-y(x), apex (h/c) * chord high, arc length chord / rho(m)."""
    m = brentq(lambda mm: _apex_to_chord(mm) - q, 1e-12, 0.8261)
    x = np.linspace(-10.0, 20.0, 31)
    half = 3.0 + 2.0 * np.sin(x / 7.0)
    upper = np.column_stack([x, half])
    stations, per = 7, 801
    pts = target_surface(upper, upper, m, stations=stations, per_ribbon=per)
    assert pts.shape == (stations * per, 3)
    xs = pts[::per, 0]
    # from end to end, evenly spaced along the outline (measured on a fine copy of it)
    assert xs[0] == -10.0 and xs[-1] == 20.0
    fine = np.linspace(-10.0, 20.0, 300_001)
    along = np.concatenate(
        [[0.0], np.cumsum(np.hypot(np.diff(fine), np.diff(np.interp(fine, x, half))))]
    )
    np.testing.assert_allclose(np.diff(np.interp(xs, fine, along)), along[-1] / 6, rtol=1e-6)
    for i, sec in enumerate(pts.reshape(stations, per, 3)):
        h = float(np.interp(xs[i], x, half))
        np.testing.assert_allclose(sec[:, 0], xs[i], rtol=0, atol=1e-12)
        assert sec[0, 1] == pytest.approx(-h, rel=1e-9) and sec[-1, 1] == pytest.approx(h, rel=1e-9)
        assert sec[[0, -1], 2] == pytest.approx([0.0, 0.0], abs=1e-9)
        assert sec[:, 2].max() == pytest.approx(q * 2.0 * h, rel=1e-6)
        arc = float(np.hypot(np.diff(sec[:, 1]), np.diff(sec[:, 2])).sum())
        assert arc == pytest.approx(2.0 * h / _rho(m), rel=1e-5)
        # mirror-symmetric about its apex
        np.testing.assert_allclose(sec[::-1, 1], -sec[:, 1], atol=1e-9)
        np.testing.assert_allclose(sec[::-1, 2], sec[:, 2], atol=1e-9)


def test_target_surface_closes_where_the_width_ends_and_skips_farther_zero_width():
    x = np.array([0.0, 10.0, 20.0, 30.0])
    upper = np.column_stack([x, [0.0, 0.0, 4.0, 0.0]])  # no width over x in [0, 10]
    pts = target_surface(upper, upper, M_ROUND, stations=9, per_ribbon=5)
    xs = np.unique(pts[:, 0])
    half = np.interp(xs, x, upper[:, 1])
    # one closing station of zero width on either side of the part with width
    assert np.sum(half == 0.0) == 2 and xs[-1] == 30.0 and xs[0] < 10.0
    assert half[0] == 0.0 and half[1] > 0.0 and np.all(half[1:-1] > 0.0)
    np.testing.assert_array_equal(pts[pts[:, 0] == xs[0]], np.tile([xs[0], 0.0, 0.0], (5, 1)))
    assert len(pts) == 5 * xs.size


def test_target_surface_reaches_a_round_ends_tip():
    """A half-disc outline (a round end each side): the sampled surface converges to
    the surface of many more stations, tip included (interior stations alone
    left a 1/61 of the length open at each end, the steepest part of the end).
    The two samples lie a fraction of their spacing apart, where an early-break
    Hausdorff search scans nearly every pair (17 s): a k-d tree finds each point's
    nearest in a few steps there."""
    from scipy.spatial import cKDTree

    from kirigami_cli.geometry.sampling import sample_triangles

    r = 12.0
    t = np.linspace(np.pi, 0.0, 2001)
    upper = np.column_stack([r * np.cos(t), r * np.sin(t)])
    upper[[0, -1], 1] = 0.0
    ours = sample_triangles(*target_surface_mesh(upper, upper, M_ROUND), 0.25)
    dense = sample_triangles(*target_surface_mesh(upper, upper, M_ROUND, stations=600), 0.25)
    assert ours[:, 0].min() == -r and ours[:, 0].max() == r
    gap = max(cKDTree(dense).query(ours)[0].max(), cKDTree(ours).query(dense)[0].max())
    assert gap < 0.3


def test_the_end_floor_of_a_cylinder_is_its_flat_ends_distance_to_the_arch():
    from kirigami_cli.geometry.sampling import sample_triangles

    r = 6.0
    upper = np.column_stack([np.linspace(0.0, 40.0, 81), np.full(81, r)])
    verts, faces = target_surface_mesh(upper, upper, M_ROUND, stations=80, per_ribbon=41)
    points = sample_triangles(verts, faces, 0.25)
    floor, at = end_floor(points, (0.0, 40.0), (3.0, 2.0))
    # independently: a flat point (y, 0) beside the cross-section arch, in its plane
    arch = metrics_module._section(0.0, r, M_ROUND, np.linspace(-0.5, 0.5, 4001))[:, 1:]
    ys = np.linspace(-r, r, 2001)
    gap = np.min(np.hypot(ys[:, None] - arch[None, :, 0], arch[None, :, 1]), axis=1)
    assert floor == pytest.approx(gap.max(), abs=0.15)
    assert at[2] == 0.0 and (at[0] < 3.0 or at[0] > 38.0)
    # the target's own points in the strips are nearer the rest than that
    assert floor > 3.0
    assert end_floor(points, (0.0, 40.0), (0.0, 0.0))[0] == 0.0
