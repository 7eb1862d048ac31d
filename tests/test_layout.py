"""Tests of kirigami_cli.geometry.layout: the format-neutral cut layout."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import circle_outline, droplet_outline
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from kirigami_cli.errors import InputError
from kirigami_cli.geometry.layout import (
    CUT_INNER,
    CUT_OUTER,
    REFERENCE,
    REFERENCE_GAP,
    CutLayout,
    CutPath,
    Label,
    Operation,
    layout_from_precursor,
    normalize_ring,
)
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.tolerances import OUTPUT_DECIMALS

ROUND_TOL = 0.6 * 10.0**-OUTPUT_DECIMALS


@pytest.fixture(scope="module")
def circle_precursor():
    return build_precursor(circle_outline(), ribbon_width=2.0, cut_width=0.6, boundary_width=3.0)


@pytest.fixture(scope="module")
def droplet_precursor():
    return build_precursor(droplet_outline(), ribbon_width=1.5, cut_width=0.4, boundary_width=2.5)


def signed_area(points):
    x, y = points[:, 0], points[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def is_cyclic_rotation(a, b, tol):
    """True if ring a equals ring b up to the choice of start vertex."""
    if a.shape != b.shape:
        return False
    d = np.linalg.norm(b - a[0], axis=1)
    for k in np.flatnonzero(d <= tol):
        if np.allclose(np.roll(b, -k, axis=0), a, rtol=0.0, atol=tol):
            return True
    return False


# ---------------------------------------------------------------- line slits


@pytest.mark.parametrize("name", ["circle_precursor", "droplet_precursor"])
def test_line_layout_structure(request, name):
    p = request.getfixturevalue(name)
    layout = layout_from_precursor(p)
    assert [op.name for op in layout.operations] == [CUT_INNER, CUT_OUTER]
    inner, outer = layout.operations
    assert (inner.rgb, inner.aci) == ((0, 0, 255), 5)
    assert (outer.rgb, outer.aci) == ((255, 0, 0), 1)
    assert layout.labels == ()
    assert len(inner.paths) == len(p.slits)
    for path, slit in zip(inner.paths, p.slits, strict=True):
        assert not path.closed
        assert path.points.shape == (2, 2)
        expected = [[slit.x, slit.y_start], [slit.x, slit.y_end]]
        np.testing.assert_allclose(path.points, expected, rtol=0, atol=ROUND_TOL)
        # rounded to OUTPUT_DECIMALS exactly
        np.testing.assert_array_equal(path.points, np.round(path.points, OUTPUT_DECIMALS))
    # slit order: increasing x
    xs = [path.points[0, 0] for path in inner.paths]
    assert xs == sorted(xs)
    (outline,) = outer.paths
    assert outline.closed
    assert is_cyclic_rotation(outline.points, np.round(p.outline, OUTPUT_DECIMALS), 1e-12)
    np.testing.assert_allclose(layout.bounds, p.bounds, rtol=0, atol=ROUND_TOL)


def test_outline_is_ccw_and_starts_at_lexicographic_min(droplet_precursor):
    # Feed a clockwise, rotated copy: the layout must normalise it.
    outline = droplet_precursor.outline[::-1]
    outline = np.roll(outline, 37, axis=0)
    p = build_precursor(outline, 1.5, 0.4, 2.5)
    (path,) = layout_from_precursor(p).operation(CUT_OUTER).paths
    assert signed_area(path.points) > 0
    pts = path.points
    first = pts[0]
    assert first[0] == pts[:, 0].min()
    assert first[1] == pts[pts[:, 0] == first[0], 1].min()
    assert not np.array_equal(pts[0], pts[-1])


def test_normalize_ring_drops_duplicates_and_closing_point():
    ring = np.array([[1, 1], [0, 1], [0, 1], [0, 0], [1, 0], [1, 1]], dtype=float)  # CW + closed
    out = normalize_ring(ring)
    np.testing.assert_array_equal(out, [[0, 0], [1, 0], [1, 1], [0, 1]])
    # -0.0 is written as 0.0
    out = normalize_ring(np.array([[-1e-9, 0.0], [1.0, 0.0], [1.0, 1.0]]))
    assert math.copysign(1.0, out[0, 0]) == 1.0


def test_layout_is_deterministic(droplet_precursor):
    a = layout_from_precursor(droplet_precursor, slit_style="slot", rounded_ends=True, kerf=0.1)
    b = layout_from_precursor(droplet_precursor, slit_style="slot", rounded_ends=True, kerf=0.1)
    assert a.paths == b.paths
    assert a.paths != layout_from_precursor(droplet_precursor, slit_style="slot").paths


def test_cutpath_is_read_only_and_validated():
    path = CutPath(np.array([[0.0, 0.0], [1.0, 0.0]]), closed=False)
    with pytest.raises(ValueError):
        path.points[0, 0] = 5.0
    with pytest.raises(ValueError):
        CutPath(np.array([[0.0, 0.0], [1.0, 0.0]]), closed=True)
    with pytest.raises(ValueError):
        CutPath(np.array([[0.0, np.nan], [1.0, 0.0]]), closed=False)


# ---------------------------------------------------------------- slots


def test_square_slots(circle_precursor):
    p = circle_precursor
    layout = layout_from_precursor(p, slit_style="slot")
    inner = layout.operation(CUT_INNER)
    outline = Polygon(p.outline)
    w = p.cut_width
    assert len(inner.paths) == len(p.slits)
    for path, slit in zip(inner.paths, p.slits, strict=True):
        assert path.closed and len(path.points) == 4
        poly = Polygon(path.points)
        assert poly.is_valid
        assert poly.area == pytest.approx(w * slit.length, rel=1e-6)
        x0, y0, x1, y1 = path.bounds
        assert (x0, x1) == pytest.approx((slit.x - w / 2, slit.x + w / 2), abs=ROUND_TOL)
        assert (y0, y1) == pytest.approx((slit.y_start, slit.y_end), abs=ROUND_TOL)
        assert outline.contains(poly)
        assert signed_area(path.points) > 0


@pytest.mark.parametrize("n_arc", [2, 16, 32])
def test_rounded_slots(droplet_precursor, n_arc):
    p = droplet_precursor
    layout = layout_from_precursor(p, slit_style="slot", rounded_ends=True, arc_segments=n_arc)
    outline = Polygon(p.outline)
    w = p.cut_width
    r = w / 2
    # polygonal half circles: n_arc chords over pi, n_arc + 1 points each
    half_disc = 0.5 * n_arc * r * r * math.sin(math.pi / n_arc)
    for path, slit in zip(layout.operation(CUT_INNER).paths, p.slits, strict=True):
        assert len(path.points) == 2 * (n_arc + 1)
        poly = Polygon(path.points)
        assert poly.is_valid and outline.contains(poly)
        exact = w * (slit.length - 2 * r) + 2 * half_disc
        assert poly.area == pytest.approx(exact, rel=1e-5)
        # and close to the true stadium area w*L - (4 - pi) r^2 for fine arcs
        if n_arc >= 16:
            stadium = w * slit.length - (4 - math.pi) * r * r
            assert poly.area == pytest.approx(stadium, rel=2e-3)
        x0, y0, x1, y1 = path.bounds
        assert (y0, y1) == pytest.approx((slit.y_start, slit.y_end), abs=ROUND_TOL)
        assert (x0, x1) == pytest.approx((slit.x - r, slit.x + r), abs=ROUND_TOL)
        # every arc vertex is r from one of the two end centres
        c0 = np.array([slit.x, slit.y_start + r])
        c1 = np.array([slit.x, slit.y_end - r])
        d = np.minimum(
            np.linalg.norm(path.points - c0, axis=1), np.linalg.norm(path.points - c1, axis=1)
        )
        np.testing.assert_allclose(d, r, atol=2 * ROUND_TOL)


# ---------------------------------------------------------------- kerf


def test_kerf_offsets_outline_outward(circle_precursor):
    p = circle_precursor
    k = 0.2
    plain = layout_from_precursor(p)
    comp = layout_from_precursor(p, kerf=k)
    a = Polygon(plain.operation(CUT_OUTER).paths[0].points)
    b = Polygon(comp.operation(CUT_OUTER).paths[0].points)
    assert b.contains(a)
    # mitre offset of a near-circle: area grows by perimeter * k/2 + ~pi (k/2)^2
    expected = a.length * k / 2 + math.pi * (k / 2) ** 2
    assert b.area - a.area == pytest.approx(expected, rel=1e-3)
    assert b.length - a.length == pytest.approx(2 * math.pi * k / 2, rel=1e-2)
    # every vertex of the compensated outline is k/2 from the designed one
    d = [a.exterior.distance(Point(q)) for q in b.exterior.coords]
    np.testing.assert_allclose(d, k / 2, rtol=1e-3)
    # centre-line slits cannot be compensated: unchanged
    assert comp.operation(CUT_INNER).paths == plain.operation(CUT_INNER).paths


def test_kerf_shrinks_slots(circle_precursor):
    p = circle_precursor
    k = 0.1
    layout = layout_from_precursor(p, slit_style="slot", kerf=k)
    w = p.cut_width
    for path, slit in zip(layout.operation(CUT_INNER).paths, p.slits, strict=True):
        x0, y0, x1, y1 = path.bounds
        assert x1 - x0 == pytest.approx(w - k, abs=2 * ROUND_TOL)
        assert y0 == pytest.approx(slit.y_start + k / 2, abs=ROUND_TOL)
        assert y1 == pytest.approx(slit.y_end - k / 2, abs=ROUND_TOL)
        assert Polygon(path.points).area == pytest.approx((w - k) * (slit.length - k), rel=1e-5)


def test_kerf_rounded_slots_stay_inside_design(droplet_precursor):
    p = droplet_precursor
    k = 0.1
    design = layout_from_precursor(p, slit_style="slot", rounded_ends=True)
    comp = layout_from_precursor(p, slit_style="slot", rounded_ends=True, kerf=k)
    for a, b in zip(
        design.operation(CUT_INNER).paths, comp.operation(CUT_INNER).paths, strict=True
    ):
        pa, pb = Polygon(a.points), Polygon(b.points)
        assert pa.contains(pb)
        # the beam (radius k/2) swept along the compensated path fills the design slot
        swept = pb.buffer(k / 2, quad_segs=32)
        assert swept.symmetric_difference(pa).area < 0.02 * pa.area
        assert len(b.points) == len(a.points)


# ---------------------------------------------------------------- reference square


@pytest.mark.parametrize("kerf", [0.0, 0.15])
def test_reference_square(droplet_precursor, kerf):
    p = droplet_precursor
    layout = layout_from_precursor(p, reference_square=10.0, kerf=kerf)
    assert [op.name for op in layout.operations] == [CUT_INNER, REFERENCE, CUT_OUTER]
    ref = layout.operation(REFERENCE)
    assert (ref.rgb, ref.aci) == ((0, 255, 0), 3)
    (square,) = ref.paths
    assert square.closed and len(square.points) == 4
    ox0, oy0, _, _ = layout.operation(CUT_OUTER).paths[0].bounds
    x0, y0, x1, y1 = square.bounds
    s = 10.0 + kerf  # compensated outward by kerf/2 on each side
    assert (x1 - x0, y1 - y0) == pytest.approx((s, s), abs=ROUND_TOL)
    assert x0 == pytest.approx(ox0, abs=ROUND_TOL)
    assert y1 == pytest.approx(oy0 - REFERENCE_GAP, abs=ROUND_TOL)
    assert Polygon(square.points).area == pytest.approx(s * s, rel=1e-9)
    (label,) = layout.labels
    assert label.text == "10.000 mm square"
    # the label lies beside the square, outside the sheet
    lx0, ly0, lx1, ly1 = label.bounds
    assert lx0 > x1 and ly0 >= y0 - 1e-9 and ly1 <= y1 + 1e-9
    # bounds cover the cut paths only, extent also the label box
    b = np.array([path.bounds for path in layout.paths])
    assert layout.bounds == (b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max())
    assert layout.bounds[1] == y0
    ex0, ey0, ex1, ey1 = layout.extent
    assert ex0 <= lx0 and ey0 <= ly0 and ex1 >= lx1 and ey1 >= ly1


def test_reference_label_formats_side(circle_precursor):
    layout = layout_from_precursor(circle_precursor, reference_square=12.5)
    assert layout.labels[0].text == "12.500 mm square"


# ---------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"slit_style": "dotted"}, "slit_style"),
        ({"rounded_ends": True}, "rounded_ends"),
        ({"slit_style": "slot", "arc_segments": 0}, "arc_segments"),
        ({"slit_style": "slot", "arc_segments": 15}, "arc_segments"),
        ({"slit_style": "slot", "arc_segments": 4.0}, "arc_segments"),
        ({"kerf": -0.1}, "kerf"),
        ({"kerf": float("nan")}, "kerf"),
        ({"kerf": float("inf")}, "kerf"),
        ({"slit_style": "slot", "kerf": 0.6}, "kerf"),
        ({"reference_square": 0.0}, "reference_square"),
        ({"reference_square": float("nan")}, "reference_square"),
        ({"reference_square": "10"}, "reference_square"),
    ],
)
def test_invalid_options(circle_precursor, kwargs, field):
    with pytest.raises(InputError) as info:
        layout_from_precursor(circle_precursor, **kwargs)
    assert info.value.field == field
    assert "\n" not in str(info.value)


def test_layout_bounds_and_lookup():
    sq = CutPath(np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0]]), closed=True)
    layout = CutLayout(
        (Operation(CUT_OUTER, (255, 0, 0), 1, (sq,)),),
        (Label("ab", (3.0, 0.0), 1.0),),
    )
    assert layout.bounds == (0.0, 0.0, 2.0, 1.0)
    x0, y0, x1, y1 = layout.extent
    assert (x0, x1, y1) == (0.0, pytest.approx(3.0 + 2 * 0.6), 1.0)
    assert y0 < 0.0
    with pytest.raises(KeyError):
        layout.operation(REFERENCE)


# ---------------------------------------------------------------- properties


@settings(max_examples=15, deadline=None)
@given(
    a=st.floats(20.0, 60.0),
    b=st.floats(15.0, 40.0),
    style=st.sampled_from(["line", "slot", "rounded"]),
    kerf=st.sampled_from([0.0, 0.05]),
)
def test_cuts_lie_inside_outline(a, b, style, kerf):
    t = np.linspace(0.0, 2.0 * np.pi, 150, endpoint=False)
    p = build_precursor(np.column_stack([a * np.cos(t), b * np.sin(t)]), 2.0, 0.5, 2.0)
    layout = layout_from_precursor(
        p,
        slit_style="line" if style == "line" else "slot",
        rounded_ends=style == "rounded",
        kerf=kerf,
    )
    outline = Polygon(layout.operation(CUT_OUTER).paths[0].points)
    assert outline.is_valid
    assert len(layout.operation(CUT_INNER).paths) == len(p.slits)
    for path in layout.operation(CUT_INNER).paths:
        geom = Polygon(path.points) if path.closed else LineString(path.points)
        assert outline.contains(geom)
        # boundary ribbon is kept (up to the slot's half width at its rounded ends)
        assert outline.exterior.distance(geom) >= p.boundary_width - p.cut_width / 2 - 1e-6
        if path.closed:
            assert signed_area(path.points) > 0
            assert tuple(path.points[0]) == min(map(tuple, path.points))
