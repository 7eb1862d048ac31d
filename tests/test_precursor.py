"""Precursor layout: slit pitch, slit ends, ribbons, refusal of impossible layouts."""

import numpy as np
import pytest
from conftest import circle_outline, droplet_outline
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from kirigami_cli.errors import DesignError, InputError
from kirigami_cli.geometry.precursor import _vertical_span_exact, build_precursor, vertical_spans


def test_slits_are_parallel_at_constant_pitch_and_end_inside_the_boundary_ribbon():
    pre = build_precursor(
        circle_outline(20.0, 400), ribbon_width=1.5, cut_width=0.2, boundary_width=1.0
    )
    xs = np.array([s.x for s in pre.slits])
    np.testing.assert_allclose(np.diff(xs), 1.7, rtol=1e-12)
    # centred layout on a symmetric outline
    assert xs.mean() == pytest.approx(0.0, abs=1e-9)
    ring = Polygon(pre.outline).exterior
    for s in pre.slits:
        for y in (s.y_start, s.y_end):
            # every slit end sits exactly one boundary width from the outline
            assert ring.distance(Point(s.x, y)) == pytest.approx(1.0, abs=2e-3)
        # and the slit runs the whole chord of the inset circle
        half = np.sqrt(19.0**2 - s.x**2)
        assert s.y_end == pytest.approx(half, abs=5e-3)


def test_ribbons_lie_between_slits_and_have_the_ribbon_width():
    pre = build_precursor(
        circle_outline(20.0, 400), ribbon_width=1.5, cut_width=0.2, boundary_width=1.0
    )
    ribbons = pre.ribbons
    assert len(ribbons) == len(pre.slits) - 1
    for r, a, b in zip(ribbons, pre.slits[:-1], pre.slits[1:], strict=True):
        assert a.x < r.x < b.x
        assert r.width == pytest.approx(1.5)
        assert r.length > min(a.length, b.length) - 1e-9


def test_short_slits_near_the_tips_are_dropped():
    pre = build_precursor(circle_outline(20.0, 400), 1.5, 0.2, 1.0, min_slit_length=20.0)
    assert min(s.length for s in pre.slits) >= 20.0
    full = build_precursor(circle_outline(20.0, 400), 1.5, 0.2, 1.0, min_slit_length=1.5)
    assert len(full.slits) > len(pre.slits)


def test_total_cut_length_is_perimeter_plus_slits():
    pre = build_precursor(circle_outline(20.0, 400), 1.5, 0.2, 1.0)
    perimeter = Polygon(pre.outline).exterior.length
    assert pre.total_cut_length == pytest.approx(perimeter + sum(s.length for s in pre.slits))


def test_clockwise_outline_is_reoriented():
    pre = build_precursor(circle_outline(20.0, 400)[::-1], 1.5, 0.2, 1.0)
    assert Polygon(pre.outline).exterior.is_ccw


def test_impossible_layouts_are_refused():
    with pytest.raises(DesignError, match="not a simple closed curve"):
        build_precursor(np.array([(0, 0), (10, 10), (10, 0), (0, 10)], float), 1, 0.1, 0.5)
    with pytest.raises(DesignError, match="leaves no room"):
        build_precursor(circle_outline(2.0), 0.5, 0.1, 3.0)
    with pytest.raises(DesignError, match="too short along X"):
        build_precursor(circle_outline(2.0), 3.0, 0.1, 0.2)
    with pytest.raises(InputError, match="slits"):
        build_precursor(circle_outline(700.0), 0.05, 0.05, 1.0)


def test_slits_too_short_for_their_ribbons_are_named_as_the_cause():
    """A 40 x 10 mm rectangle with 5 mm ribbons: every slit the pitch lays is 8 mm
    long, under the 20 mm asked for; the message says so, not that the sheet is
    too small."""
    rect = np.array([(0.0, 0.0), (40.0, 0.0), (40.0, 10.0), (0.0, 10.0)])
    with pytest.raises(
        DesignError,
        match=r"^fewer than two slits fit inside the outline: 6 of the 6 the pitch lays "
        r"across it are shorter than the shortest slit allowed \(20 mm\); make the "
        r"ribbons narrower \(more of them\) or the shortest slit shorter \(min_slit_length\)$",
    ):
        build_precursor(rect, 5.0, 0.2, 1.0, min_slit_length=20.0)
    assert len(build_precursor(rect, 5.0, 0.2, 1.0, min_slit_length=8.0).slits) == 6


def _graded(outline, end_width, **kw):
    return build_precursor(
        outline, 1.5, 0.2, 1.0, min_slit_length=6.0, end_ribbon_width=end_width, **kw
    )


@pytest.mark.parametrize("outline", [circle_outline(20.0, 400), droplet_outline()])
def test_graded_ends_add_narrower_ribbons_beyond_the_constant_pitch(outline):
    uniform = _graded(outline, None)
    graded = _graded(outline, 0.6)
    x_u = [s.x for s in uniform.slits]
    x_g = [s.x for s in graded.slits]
    # the constant pitch's slits stay; slits are only added, beyond them
    assert len(x_g) > len(x_u)
    k = x_g.index(x_u[0])
    np.testing.assert_array_equal(x_g[k : k + len(x_u)], x_u)
    widths = np.array([r.width for r in graded.ribbons])
    assert widths.min() >= 0.6 - 1e-9 and widths.max() == pytest.approx(1.5)
    # never wider again towards an end
    middle = int(np.argmax(widths >= 1.5 - 1e-9))
    assert np.all(np.diff(widths[: middle + 1]) >= -1e-9)
    assert np.all(np.diff(widths[middle:]) <= 1e-9)
    # each added slit is min_slit_length scaled to its ribbon's share long
    for slit, width in zip(graded.slits[:k], widths[:k], strict=True):
        assert slit.length >= 6.0 / 1.5 * width - 1e-9
    # the solid ends shorten
    assert max(graded.cap_lengths) < max(uniform.cap_lengths)
    assert sum(graded.cap_lengths) < sum(uniform.cap_lengths) - 1.0


def test_graded_ends_of_a_symmetric_sheet_are_symmetric():
    graded = _graded(circle_outline(20.0, 400), 0.6)
    xs = np.array([s.x for s in graded.slits])
    np.testing.assert_allclose(xs, -xs[::-1], atol=1e-9)
    assert graded.cap_lengths[0] == pytest.approx(graded.cap_lengths[1], abs=1e-9)


def test_an_end_ribbon_as_wide_as_the_others_is_the_constant_pitch():
    for outline in (circle_outline(20.0, 400), droplet_outline()):
        assert _graded(outline, 1.5).slits == _graded(outline, None).slits


def test_graded_ends_keep_given_slits_and_refuse_a_wider_end():
    outline = circle_outline(20.0, 400)
    given_x = np.array([-3.0, 0.0, 3.0])
    assert [s.x for s in _graded(outline, 0.6, slit_x=given_x).slits] == list(given_x)
    with pytest.raises(ValueError, match="end_ribbon_width"):
        _graded(outline, 2.0)


@settings(max_examples=150, deadline=None)
@given(
    radii=st.lists(st.floats(0.3, 1.0), min_size=5, max_size=14),
    holes=st.booleans(),
    xs=st.lists(st.floats(-1.2, 1.2), min_size=1, max_size=12),
)
def test_the_batched_vertical_spans_are_shapelys_line_intersections(radii, holes, xs):
    # star-shaped rings, re-entrant where the radii jump (several pieces per line),
    # with a hole crossed by some lines; and lines through vertices exactly
    angles = np.linspace(0.0, 2.0 * np.pi, len(radii), endpoint=False)
    ring = np.column_stack([np.cos(angles), np.sin(angles)]) * np.array(radii)[:, None] * 10.0
    hole = [circle_outline(1.0, 12)[::-1]] if holes else []
    region = Polygon(ring, hole)
    if not region.is_valid:
        return
    lines = np.concatenate([np.array(xs) * 10.0, ring[:3, 0]])
    got = vertical_spans(region, lines)
    for x, span in zip(lines, got, strict=True):
        want = _vertical_span_exact(region, float(x))
        if want is None:
            assert span is None, x
        else:
            assert span == pytest.approx(want, abs=1e-9), x
