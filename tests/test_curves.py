"""Curve primitives: lengths against closed forms, sampling by arc length."""

import math

import numpy as np
import pytest

from kirigami_cli.errors import InputError
from kirigami_cli.geometry.curves import (
    Arc,
    CubicBezier,
    Curve,
    Line,
    Polyline,
    chain,
    polyline_length,
)


def _spacing(points):
    return np.hypot(*np.diff(points, axis=0).T)


def test_line_and_arc_lengths_are_exact():
    assert Line((0, 0), (3, 4)).length == 5.0
    arc = Arc((1.0, 2.0), 3.0, 0.0, math.pi / 2)
    assert arc.length == pytest.approx(1.5 * math.pi, rel=1e-15)
    np.testing.assert_allclose(arc.start, [4.0, 2.0], atol=1e-15)
    np.testing.assert_allclose(arc.end, [1.0, 5.0], atol=1e-15)


def test_clockwise_arc_runs_from_start_to_end_angle():
    arc = Arc((0.0, 0.0), 2.0, math.pi, 0.0)
    mid = arc.at_arclength(np.array([arc.length / 2]))[0]
    # clockwise from 180 deg to 0 deg passes over the top (90 deg)
    np.testing.assert_allclose(mid, [0.0, 2.0], atol=1e-14)


def test_arc_samples_lie_on_the_circle_equally_spaced():
    curve = Curve((Arc((0.0, 0.0), 5.0, 0.2, 2.9),))
    pts = curve.sample(201)
    np.testing.assert_allclose(np.hypot(*pts.T), 5.0, rtol=1e-14)
    d = _spacing(pts)
    np.testing.assert_allclose(d, d.mean(), rtol=1e-6)


def test_bezier_length_against_numerical_integration():
    """Reference: adaptive quadrature of |B'(u)| (scipy.integrate.quad)."""
    from scipy.integrate import quad

    p = np.array([(0, 0), (1, 3), (4, -1), (5, 2)], float)
    bez = CubicBezier(*map(tuple, p))

    def speed(u):
        d = 3 * (1 - u) ** 2 * (p[1] - p[0]) + 6 * (1 - u) * u * (p[2] - p[1])
        d = d + 3 * u**2 * (p[3] - p[2])
        return math.hypot(*d)

    ref, _ = quad(speed, 0, 1, epsabs=1e-13)
    assert bez.length == pytest.approx(ref, rel=1e-6)
    pts = Curve((bez,)).sample(400)
    np.testing.assert_allclose(pts[0], p[0])
    np.testing.assert_allclose(pts[-1], p[3])
    d = _spacing(pts)
    np.testing.assert_allclose(d, d.mean(), rtol=1e-3)


def test_chain_keeps_corners_and_total_length():
    segs = [
        Line((0, 0), (10, 0)),
        Arc((10, 5), 5, -math.pi / 2, math.pi / 2),
        Line((10, 10), (0, 10)),
    ]
    curve = chain(segs, "boundary")
    assert curve.length == pytest.approx(20 + 5 * math.pi)
    pts = curve.sample(50)
    # every joint is a sample, so the polyline never cuts a corner
    for joint in ([10, 0], [10, 10]):
        assert np.min(np.hypot(*(pts - joint).T)) < 1e-12
    assert polyline_length(pts) == pytest.approx(curve.length, rel=2e-3)


def test_chain_refuses_gaps_and_degenerate_segments():
    with pytest.raises(InputError, match=r"boundary.segments\[1\]: starts 1 mm away"):
        chain([Line((0, 0), (1, 0)), Line((2, 0), (3, 0))], "boundary")
    with pytest.raises(InputError, match=r"backbone.segments\[0\]: segment has zero length"):
        chain([Line((1, 1), (1, 1))], "backbone")


def test_polyline_interpolates_by_arclength():
    poly = Polyline(np.array([(0, 0), (3, 0), (3, 4)], float))
    assert poly.length == 7.0
    np.testing.assert_allclose(poly.at_arclength(np.array([5.0]))[0], [3.0, 2.0])
