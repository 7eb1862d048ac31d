"""The affine mapping against independent references (quadrature, shapely lengths)."""

import math

import numpy as np
import pytest
from conftest import DESIGNS, DOME
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk
from shapely.geometry import LineString, Polygon

from kirigami_cli.design.inverse import affine_mapping
from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.outline import close_upper_half, upper_half
from kirigami_cli.io.target_file import load_target, parse_target
from kirigami_cli.mechanics import elastica


def test_round_cross_section_gives_the_documented_eta_y():
    mp = affine_mapping(load_target(DESIGNS / "droplet.toml"))
    assert mp.m == pytest.approx(0.324762, abs=1e-6)
    assert mp.eta_y == pytest.approx(1 / 0.659329, rel=1e-6)
    assert mp.boundary_derived


def test_droplet_eta_x_matches_quadrature_of_the_exact_curves():
    """Reference: eta_x solved on the analytic line + arc with adaptive quadrature."""
    mp = affine_mapping(load_target(DESIGNS / "droplet.toml"))
    eta_y = mp.eta_y
    R = 12.0
    phi0 = math.pi - math.acos(0.25)
    tx, ty = R * math.cos(phi0), R * math.sin(phi0)

    def mapped_length(eta_x):
        line = math.hypot(eta_x * (tx + 48.0), eta_y * ty)
        arc, _ = quad(
            lambda p: R * math.hypot(eta_x * math.sin(p), eta_y * math.cos(p)),
            0.0,
            phi0,
            epsabs=1e-12,
        )
        return line + arc

    true_length = math.hypot(tx + 48.0, ty) + R * phi0
    eta_x = brentq(lambda e: mapped_length(e) - true_length, 0.1, 1.0, xtol=1e-14)
    assert mp.eta_x == pytest.approx(eta_x, rel=2e-6)
    assert mp.eps_re == pytest.approx(1 / eta_x - 1, rel=2e-5)
    # docs/mapping.md's sanity check: ~0.15 for this droplet
    assert 0.14 < mp.eps_re < 0.16


def test_mapped_boundary_keeps_its_length_and_closes():
    mp = affine_mapping(load_target(DESIGNS / "vase.toml"))
    upper_target = mp.boundary[mp.boundary[:, 1] >= 0]
    upper_mapped = mp.outline[mp.outline[:, 1] >= 0]
    # the grip edges (vertical, on x = const) are not part of the preserved length
    on_curve_t = upper_target[upper_target[:, 1] > 0]
    on_curve_m = upper_mapped[upper_mapped[:, 1] > 0]
    lt = LineString(on_curve_t[np.argsort(on_curve_t[:, 0], kind="stable")]).length
    lm = LineString(on_curve_m[np.argsort(on_curve_m[:, 0], kind="stable")]).length
    assert lm == pytest.approx(lt, rel=1e-9)
    assert Polygon(mp.outline).is_valid
    np.testing.assert_allclose(mp.outline, mp.boundary * [mp.eta_x, mp.eta_y])


def test_close_upper_half_mirrors_and_adds_grip_edges():
    upper = np.array([(0, 2.0), (5, 3.0), (10, 2.0)])
    ring = close_upper_half(upper)
    assert len(ring) == 6
    assert Polygon(ring).area == pytest.approx(2 * 25.0)
    tip = np.array([(0, 0.0), (5, 3.0), (10, 0.0)])
    assert len(close_upper_half(tip)) == 4


def test_steep_boundary_has_no_eta_x(write_target):
    # a spike 4 mm long in x but 20 mm high: widening by eta_y alone exceeds its length
    text = DOME.replace(
        '[{ type = "arc", center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, end_angle = 36.86989764584402 }]',
        '[{ type = "polyline", points = [[0, 0], [2, 20], [4, 0]] }]',
    )
    with pytest.raises(DesignError, match=r"^no eta_x exists: the boundary rises 40 mm"):
        affine_mapping(load_target(write_target(text)))


def test_fitted_geodesic_sets_m(write_target):
    """A geodesic drawn as an exact elastica must give back its m."""
    m_true = 0.2
    s = np.linspace(-5, 5, 41)
    y, z = elastica.shape(m_true, 10.0, s)
    pts = ", ".join(f"[{a:.12f}, {b:.12f}]" for a, b in zip(y, z, strict=True))
    text = DOME.replace(
        "apex_to_chord = 0.5", f'segments = [{{ type = "polyline", points = [{pts}] }}]'
    )
    mp = affine_mapping(load_target(write_target(text)))
    assert mp.m == pytest.approx(m_true, rel=1e-3)
    assert mp.geodesic_fit is not None and mp.geodesic_fit.residual_rms < 1e-2


def test_local_isometry_preserves_every_boundary_piece():
    from kirigami_cli.design.inverse import local_mapping

    mp = local_mapping(load_target(DESIGNS / "vase.toml"))
    upper_t = mp.boundary[mp.boundary[:, 1] > 0]
    upper_p = mp.outline[mp.outline[:, 1] > 0]
    upper_t = upper_t[np.argsort(upper_t[:, 0], kind="stable")]
    upper_p = upper_p[np.argsort(upper_p[:, 0], kind="stable")]
    np.testing.assert_allclose(
        np.hypot(*np.diff(upper_p, axis=0).T), np.hypot(*np.diff(upper_t, axis=0).T), rtol=1e-9
    )
    # every ribbon keeps the round cross-section: Y = y / rho(m)
    np.testing.assert_allclose(upper_p[:, 1], upper_t[:, 1] * mp.eta_y, rtol=1e-12)
    grip_t, grip_p = np.ptp(upper_t[:, 0]), np.ptp(upper_p[:, 0])
    assert mp.eps_re == pytest.approx(grip_t / grip_p - 1, rel=1e-12)


def test_local_isometry_fails_at_the_droplets_round_end_and_says_where():
    from kirigami_cli.design.inverse import local_mapping

    with pytest.raises(DesignError, match=r"^local isometry infeasible for x = 7\.9\d*\.\.12 mm"):
        local_mapping(load_target(DESIGNS / "droplet.toml"))


# ---------------------------------------------------------------------------
# the isometry as a property of random targets
# ---------------------------------------------------------------------------

#: Gauss-Legendre rule on [0, 1]: the lengths of the smooth Bezier curves below to
#: ~1e-15, independent of the 801-point polylines the mapping works on.
_GL_U, _GL_W = np.polynomial.legendre.leggauss(200)
_GL_U, _GL_W = 0.5 * (_GL_U + 1.0), 0.5 * _GL_W


def _bezier_velocity(points) -> np.ndarray:
    """dB/du of a cubic Bezier at the Gauss-Legendre nodes, shape (200, 2)."""
    p = np.asarray(points, float)
    u = _GL_U[:, None]
    return 3.0 * (
        (1 - u) ** 2 * (p[1] - p[0]) + 2 * (1 - u) * u * (p[2] - p[1]) + u**2 * (p[3] - p[2])
    )


def _elastica_m(q: float) -> float:
    """m of the pinned elastica with h/c = q = k / (2E - K), by bracketing."""
    return brentq(
        lambda m: math.sqrt(m) / (2 * ellipe(m) - ellipk(m)) - q, 1e-15, 0.8261, xtol=1e-15
    )


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    kind=st.sampled_from(["backbone", "boundary"]),
    length=st.floats(10.0, 120.0),
    height=st.floats(0.05, 0.6),
    c1=st.floats(0.05, 0.95),
    c2=st.floats(0.05, 0.95),
    ends=st.tuples(
        st.one_of(st.just(0.0), st.floats(0.05, 0.5)), st.one_of(st.just(0.0), st.floats(0.05, 0.5))
    ),
    q=st.floats(0.15, 0.8),
)
def test_affine_map_is_an_isometry_of_the_boundary_for_random_targets(
    kind, length, height, c1, c2, ends, q
):
    """Random positive cubic Bezier backbones (boundary derived) or boundaries (given),
    ends on or off the axis, any h/c: the mapped boundary keeps its length,
    eta_y = 1 / rho(m) and eps_re = 1 / eta_x - 1."""
    h = height * length
    control = [
        [0.0, ends[0] * h],
        [c1 * length / 2, h],
        [length - c2 * length / 2, h],
        [length, ends[1] * h],
    ]
    data = {
        "units": "mm",
        "name": "random",
        kind: {"segments": [{"type": "bezier", "points": control}]},
        "geodesic": {"apex_to_chord": q},
        "sheet": {"ribbon_width": 0.5, "cut_width": 0.1, "boundary_width": 0.5},
    }
    target = parse_target(data, base=DESIGNS, default_name="random")
    try:
        mp = affine_mapping(target)
    except DesignError as exc:
        # too steep for the round-trip widening: the only refusal a smooth target may get
        assert str(exc).startswith("no eta_x exists")
        assume(False)
    # the preserved curve, rebuilt from the target's own samples
    # (a derived boundary has chord 2 y = z / (h/c))
    preserved = target.backbone / [1.0, 2.0 * q] if kind == "backbone" else target.boundary
    mapped = upper_half(mp.outline)
    np.testing.assert_allclose(mapped, preserved * [mp.eta_x, mp.eta_y], rtol=1e-12, atol=1e-12)
    assert LineString(mapped).length == pytest.approx(LineString(preserved).length, rel=1e-9)

    # against the exact curve: eta_y from the closed-form elastica, the mapped length
    # of the analytic Bezier at the design's (eta_x, eta_y) equal to its true length
    m = _elastica_m(q)
    rho = 2.0 * ellipe(m) / ellipk(m) - 1.0
    assert mp.m == pytest.approx(m, rel=1e-9)
    assert mp.eta_y == pytest.approx(1.0 / rho, rel=1e-9)
    vel = _bezier_velocity(control)
    if kind == "backbone":
        vel[:, 1] /= 2.0 * q
    true_length = float(np.sum(_GL_W * np.hypot(vel[:, 0], vel[:, 1])))
    mapped_length = float(np.sum(_GL_W * np.hypot(mp.eta_x * vel[:, 0], mp.eta_y * vel[:, 1])))
    assert mapped_length == pytest.approx(true_length, rel=1e-6)
    eta_x = brentq(
        lambda e: (
            float(np.sum(_GL_W * np.hypot(e * vel[:, 0], mp.eta_y * vel[:, 1]))) - true_length
        ),
        1e-9,
        1.0,
        xtol=1e-15,
    )
    # eta_x is ill-conditioned on steep curves (dL/d eta_x -> 0): a looser check
    assert mp.eta_x == pytest.approx(eta_x, rel=5e-4)

    assert mp.eps_re == pytest.approx(1.0 / mp.eta_x - 1.0, rel=1e-12)
    # stretched by eps_re, the precursor's grips are as far apart as the target is long
    span = np.ptp(mp.outline[:, 0]) * (1.0 + mp.eps_re)
    assert span == pytest.approx(np.ptp(preserved[:, 0]), rel=1e-12)
    assert span == pytest.approx(length, rel=1e-12)
    assert Polygon(mp.outline).is_valid
