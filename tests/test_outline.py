"""geometry/outline.py: closing an upper half by mirroring, and taking the upper half back.

References are independent of the module: shapely's orientation and area, the
trapezoid rule for the area under the half, and explicit point bookkeeping.
"""

import numpy as np
import pytest
from conftest import circle_outline, droplet_outline
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LinearRing, Polygon

from kirigami_cli.geometry.outline import close_upper_half, upper_half

PROPERTY = settings(max_examples=60, deadline=None, derandomize=True)


def _signed_area(ring: np.ndarray) -> float:
    """Shoelace area: > 0 for a counter-clockwise ring."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _as_set(points: np.ndarray) -> set:
    return {(float(a), float(b)) for a, b in points}


@st.composite
def upper_halves(draw):
    """A random upper half: x strictly increasing, y > 0 inside, each end on or off the axis."""
    n = draw(st.integers(3, 12))
    steps = draw(st.lists(st.floats(0.1, 10.0), min_size=n - 1, max_size=n - 1))
    x = np.concatenate([[draw(st.floats(-50.0, 50.0))], np.zeros(n - 1)])
    x[1:] = x[0] + np.cumsum(steps)
    y = np.array(draw(st.lists(st.floats(0.1, 20.0), min_size=n, max_size=n)))
    if draw(st.booleans()):
        y[0] = 0.0
    if draw(st.booleans()):
        y[-1] = 0.0
    return np.column_stack([x, y])


@PROPERTY
@given(upper=upper_halves())
def test_closing_then_taking_the_upper_half_gives_the_half_back(upper):
    ring = close_upper_half(upper)
    np.testing.assert_array_equal(upper_half(ring), upper)


@PROPERTY
@given(upper=upper_halves())
def test_closed_outline_is_a_valid_mirror_image_with_axis_points_once(upper):
    ring = close_upper_half(upper)
    on_axis = int(np.count_nonzero(upper[[0, -1], 1] == 0.0))
    # every off-axis point gets its mirror image; points on the axis appear once
    assert len(ring) == 2 * len(upper) - on_axis
    assert int(np.count_nonzero(ring[:, 1] == 0.0)) == on_axis
    assert len(_as_set(ring)) == len(ring), "a point appears twice"
    assert not np.allclose(ring[0], ring[-1]), "first point repeated at the end"
    assert _as_set(ring) == _as_set(ring * [1.0, -1.0]), "not mirror-symmetric about y = 0"
    poly = Polygon(ring)
    assert poly.is_valid
    # the area is twice the area under the upper half (trapezoid rule on a polyline is exact)
    under = float(np.sum(0.5 * (upper[1:, 1] + upper[:-1, 1]) * np.diff(upper[:, 0])))
    assert poly.area == pytest.approx(2.0 * under, rel=1e-12)
    # one consistent orientation: |signed area| is the area (no figure-of-eight)
    assert abs(_signed_area(ring)) == pytest.approx(poly.area, rel=1e-12)


@pytest.mark.parametrize(
    "upper",
    [[(0, 2.0), (5, 3.0), (10, 2.0)], [(0, 0.0), (5, 3.0), (10, 0.0)]],
    ids=["grip-edges", "pointed"],
)
def test_closed_outline_is_clockwise_as_documented(upper):
    ring = close_upper_half(np.array(upper))
    assert not LinearRing(ring).is_ccw
    assert _signed_area(ring) < 0.0


@PROPERTY
@given(upper=upper_halves())
def test_ends_off_the_axis_are_joined_by_straight_grip_edges(upper):
    ring = close_upper_half(upper)
    n = len(ring)
    # consecutive (cyclically) ring points that are mirror images of each other: the
    # vertical grip edges across y = 0, exactly one at each end that is off the axis
    grips = [
        (ring[i], ring[(i + 1) % n])
        for i in range(n)
        if ring[i, 0] == ring[(i + 1) % n, 0] and ring[i, 1] == -ring[(i + 1) % n, 1] != 0.0
    ]
    expected = sorted(float(p[0]) for p in upper[[0, -1]] if p[1] > 0.0)
    assert sorted(float(a[0]) for a, _ in grips) == expected
    for a, _ in grips:
        assert abs(a[1]) == upper[upper[:, 0] == a[0], 1][0]


def test_small_cases_by_hand():
    # both ends off the axis: 3 points mirrored, grip edges at x = 0 and x = 10
    ring = close_upper_half(np.array([(0, 2.0), (5, 3.0), (10, 2.0)]))
    np.testing.assert_array_equal(
        ring, [(10, -2.0), (5, -3.0), (0, -2.0), (0, 2.0), (5, 3.0), (10, 2.0)]
    )
    assert Polygon(ring).area == pytest.approx(50.0)
    # both ends on the axis: a rhombus of 4 points
    ring = close_upper_half(np.array([(0, 0.0), (5, 3.0), (10, 0.0)]))
    np.testing.assert_array_equal(ring, [(5, -3.0), (0, 0.0), (5, 3.0), (10, 0.0)])
    # one end on the axis (a droplet's tip), the other off it
    ring = close_upper_half(np.array([(0, 0.0), (5, 3.0), (10, 1.0)]))
    np.testing.assert_array_equal(ring, [(10, -1.0), (5, -3.0), (0, 0.0), (5, 3.0), (10, 1.0)])


@pytest.mark.parametrize(
    "outline", [circle_outline(), droplet_outline()], ids=["circle", "droplet"]
)
def test_upper_half_of_a_closed_outline(outline):
    """The points with y >= 0, those within rounding of the axis on it (y = 0)."""
    half = upper_half(outline)
    keep = outline[outline[:, 1] >= -1e-12].copy()
    keep[np.abs(keep[:, 1]) <= 1e-12, 1] = 0.0
    assert np.count_nonzero(keep[:, 1] == 0.0) >= 1  # the sampled ends are such points
    assert _as_set(half) == _as_set(keep)
    assert len(half) == len(keep)
    assert np.all(np.diff(half[:, 0]) >= 0.0)
    assert np.all(half[:, 1] >= 0.0)
    # whichever point the ring starts at, the half is the same
    np.testing.assert_array_equal(upper_half(np.roll(outline, 37, axis=0)), half)


@pytest.mark.parametrize("noise", [-3e-15, 0.0, 3e-15])
def test_upper_half_is_the_same_whatever_the_sign_of_rounding_on_the_axis(noise):
    """A tip or grip point on the axis, computed as -3e-15 by one BLAS and +3e-15 by
    another, is in the half on both (on a machine where it came out negative it had
    dropped out, and the vase's outline error with it)."""
    ring = np.array([(10, -2.0), (5, -3.0), (0, noise), (5, 3.0), (10, 2.0)])
    np.testing.assert_array_equal(upper_half(ring), [(0, 0.0), (5, 3.0), (10, 2.0)])


def test_upper_half_keeps_ring_order_of_points_with_equal_x():
    # a grip edge at x = 0 carries (0, 0) and (0, 2): their order is the ring's (stable sort)
    ring = np.array([(10, -2.0), (0, -2.0), (0, 0.0), (0, 2.0), (10, 2.0)])
    np.testing.assert_array_equal(upper_half(ring), [(0, 0.0), (0, 2.0), (10, 2.0)])
