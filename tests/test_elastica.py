"""Tests of the closed-form elastica against independent references.

Covers :mod:`kirigami_cli.mechanics.elastica` (shape and inverses), its kernels in
:mod:`kirigami_cli.mechanics.elliptic`, :mod:`kirigami_cli.mechanics.ribbon_energy`
and :mod:`kirigami_cli.mechanics.geodesic_fit`.

The closed form is never checked against itself. The references are:

* **ODE** — the elastica integrated numerically from the apex with
  ``scipy.integrate.solve_ivp`` (DOP853, rtol = atol = 1e-13); see
  :func:`_integrate_elastica` for the derivation of the equations.
* **AGM** — ``K``, ``E`` and the shortening ``1 - rho`` from the
  arithmetic-geometric mean (Gauss), implemented in this file with a
  recurrence that has no cancellation; it shares no code with scipy's
  ``ellipk``/``ellipe`` (cephes polynomials) or ``elliprd`` (Carlson).
* **Series** — the Maclaurin series of ``1 - rho`` in ``m`` with exact
  rational coefficients (``fractions.Fraction``).
* **quad** — ``scipy.integrate.quad`` of an integrand.
* **finite differences** of the function under test (for ``P = -dU/dc``).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import integrate, optimize, special

from kirigami_cli.errors import KirigamiError
from kirigami_cli.mechanics import elastica as el
from kirigami_cli.mechanics import elliptic, geodesic_fit, ribbon_energy

EPS = float(np.finfo(float).eps)
M_TOUCH = el.M_ENDS_TOUCH


# --------------------------------------------------------------------------
# independent references
# --------------------------------------------------------------------------


def _agm(m):
    """``K``, ``E`` and ``1 - rho = 2 (K - E) / K`` by the arithmetic-geometric mean.

    With ``a0 = 1``, ``b0 = sqrt(1 - m)``, ``c0 = sqrt(m)``:
    ``K = pi / (2 a_inf)`` and ``(K - E) / K = sum_n 2**(n-1) c_n**2`` (Abramowitz &
    Stegun 17.6). ``c_{n+1} = c_n**2 / (4 a_{n+1})`` avoids forming ``a_n - b_n``,
    and every term of the sum is positive, so ``1 - rho = sum_n 2**n c_n**2``
    keeps full relative precision down to ``m -> 0``.
    """
    m = np.asarray(m, dtype=float)
    a = np.ones_like(m)
    b = np.sqrt(1.0 - m)
    c2 = m.copy()
    delta = m.copy()
    weight = 1.0
    for _ in range(12):
        a, b = 0.5 * (a + b), np.sqrt(a * b)
        c2 = c2 * c2 / (16.0 * a * a)
        weight *= 2.0
        delta = delta + weight * c2
    K = np.pi / (2.0 * a)
    return K, K * (1.0 - 0.5 * delta), delta


def _shortening_series_coefficients(n_terms: int) -> list[Fraction]:
    """Exact coefficients ``a_n`` of ``1 - rho = sum a_n m**n``.

    ``K = (pi/2) sum k_n m^n`` with ``k_n = (binom(2n, n) / 4**n)**2`` and
    ``E = (pi/2) sum k_n m^n / (1 - 2n)``, so
    ``K - E = (pi/2) sum k_n 2n/(2n - 1) m^n``; the ratio ``2 (K - E) / K`` is
    expanded by series division in rationals.
    """
    kn = [Fraction(math.comb(2 * n, n), 4**n) ** 2 for n in range(n_terms)]
    num = [2 * kn[n] * Fraction(2 * n, 2 * n - 1) for n in range(n_terms)]
    out: list[Fraction] = []
    for n in range(n_terms):
        out.append(num[n] - sum(kn[j] * out[n - j] for j in range(1, n + 1)))
    return out


def _series(coeffs: list[Fraction], m: np.ndarray) -> np.ndarray:
    acc = np.zeros_like(m)
    for a in reversed(coeffs):
        acc = acc * m + float(a)
    return acc


def _integrate_elastica(m: float, s: np.ndarray, length: float = 1.0):
    """The elastica integrated from the apex: reference for shape, curvature, energy.

    Equilibrium of an inextensible rod under end load P (moment balance,
    ``M = B theta'``, lever arm of P is the deflection): ``B theta'' + P sin theta = 0``,
    i.e. ``theta'' = -lambda**2 sin theta`` with ``lambda**2 = P / B``. Its first
    integral ``theta'**2 = 4 lambda**2 (sin**2(alpha_e/2) - sin**2(theta/2))`` gives
    the apex curvature ``theta'(0) = 2 k lambda`` with ``k = sin(alpha_e/2)``; the
    quarter period ``K(m)/lambda = l/2`` fixes ``lambda = 2K/l``. So start at the apex
    with ``theta = 0``, ``theta' = 4 k K / l``, integrate ``y' = cos theta``,
    ``z' = -sin theta`` (theta is measured clockwise, so the rod bends down from the
    apex, as the closed form does) and ``(U/m)' = theta'**2 / (2 m)`` with ``B = 1``
    (divided by m so that the state is O(1) and atol does not limit it).
    Only K(m) enters (through lambda and theta'(0); K itself is checked against the
    AGM); nothing of the closed-form shape, chord, apex, end angle or energy is used,
    and the pinned end condition ``theta'(l/2) = 0`` is an output, checked separately.
    """
    K = special.ellipk(m)
    lam = 2.0 * K / length
    k = math.sqrt(m)

    def rhs(_t, x):
        th, dth = x[0], x[1]
        return [dth, -lam * lam * math.sin(th), math.cos(th), -math.sin(th), 0.5 * dth * dth / m]

    sol = integrate.solve_ivp(
        rhs,
        (0.0, float(s[-1])),
        [0.0, 4.0 * k * K / length, 0.0, 0.0, 0.0],
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
        t_eval=s,
    )
    assert sol.success
    return sol.y


ODE_M = np.concatenate([[1e-12, 1e-10], np.logspace(-8, np.log10(0.82), 24), [0.826]])
ODE_POINTS = 4001  # per m on [0, l/2]; mirrored to [-l/2, 0] too: 2 x 27 x 4001 points


@pytest.fixture(scope="module")
def ode_runs():
    s = np.linspace(0.0, 0.5, ODE_POINTS)
    return s, [(float(m), _integrate_elastica(float(m), s)) for m in ODE_M]


# --------------------------------------------------------------------------
# shape against the ODE
# --------------------------------------------------------------------------


def test_shape_matches_ode(ode_runs):
    """Reference: ODE. y(s), z(s) on 2 x 27 x 4001 points, m from 1e-12 to 0.826.

    Measured: max |error| / l ~ 1e-13 (the ODE's own tolerance); required < 1e-12.
    The negative half is compared through the symmetry of the ODE solution
    (y odd, z even in s), which the closed form must reproduce on its own.
    """
    s, runs = ode_runs
    worst = 0.0
    for m, (_, _, y_ode, z_ode, _) in runs:
        h = el.apex_height(m, 1.0)
        y, z = el.shape(m, 1.0, s)
        yn, zn = el.shape(m, 1.0, -s)
        err = max(
            np.max(np.abs(y - y_ode)),
            np.max(np.abs(z - (h + z_ode))),
            np.max(np.abs(yn + y_ode)),
            np.max(np.abs(zn - (h + z_ode))),
        )
        worst = max(worst, err)
        assert err < 1e-12, (m, err)
    assert worst < 1e-12


def test_chord_apex_end_angle_and_pin_match_ode(ode_runs):
    """Reference: ODE end point. c/l = 2 y(l/2), h = -z(l/2), alpha_e = theta(l/2),
    and the moment-free pin theta'(l/2) = 0 (which checks lambda = 2K/l and
    kappa_max = 4kK/l together)."""
    _, runs = ode_runs
    for m, (th, dth, y_ode, z_ode, _) in runs:
        assert abs(el.chord_ratio(m) - 2.0 * y_ode[-1]) < 1e-12
        assert abs(el.apex_height(m, 1.0) + z_ode[-1]) < 1e-12
        assert abs(el.end_angle(m) - th[-1]) < 1e-12
        assert abs(dth[-1]) < 1e-11 * max(1.0, dth[0])


def test_curvature_matches_ode(ode_runs):
    """Reference: ODE theta'(s). Required |kappa - theta'| * l < 1e-11 (measured 1.3e-12,
    i.e. 2e-13 of kappa_max * l ~ 8: the ODE's own tolerance)."""
    s, runs = ode_runs
    for m, (_, dth, _, _, _) in runs:
        kap = el.curvature(m, 1.0, s)
        assert np.max(np.abs(kap - dth)) < 1e-11, m
        assert np.max(np.abs(el.curvature(m, 1.0, -s) - dth)) < 1e-11
        assert el.curvature(m, 1.0, 0.0) == pytest.approx(el.max_curvature(m, 1.0), rel=1e-15)


def test_energy_matches_ode(ode_runs):
    """Reference: ODE quadrature of (B/2) theta'^2 along the rod (B = 1, l = 1)."""
    _, runs = ode_runs
    for m, (_, _, _, _, u_half_over_m) in runs:
        u_ode = 2.0 * m * u_half_over_m[-1]
        assert ribbon_energy.energy(m, 1.0, 1.0) == pytest.approx(u_ode, rel=1e-12), m


def test_shape_scales_with_length():
    """Reference: similarity. A ribbon of length l is the unit ribbon scaled by l."""
    t = np.linspace(-0.5, 0.5, 101)
    for m in (1e-6, 0.3, 0.8):
        y1, z1 = el.shape(m, 1.0, t)
        y, z = el.shape(m, 37.5, 37.5 * t)
        np.testing.assert_allclose(y, 37.5 * y1, rtol=0, atol=1e-13 * 37.5)
        np.testing.assert_allclose(z, 37.5 * z1, rtol=0, atol=1e-13 * 37.5)
        assert el.curvature(m, 37.5, 0.0) == pytest.approx(el.curvature(m, 1.0, 0.0) / 37.5)


def test_shape_end_values_and_broadcasting():
    """Reference: the definitions y(±l/2) = ±c/2, z(±l/2) = 0, z(0) = h."""
    m = np.array([[1e-8], [0.3], [0.82]])
    ell = np.array([5.0, 40.0])
    y, z = el.shape(m, ell, ell / 2)
    assert y.shape == z.shape == (3, 2)
    np.testing.assert_allclose(y, el.chord_ratio(m) * ell / 2, rtol=0, atol=4 * EPS * 40.0)
    assert np.all(z == 0.0)
    y0, z0 = el.shape(m, ell, 0.0)
    assert np.all(y0 == 0.0)
    np.testing.assert_allclose(z0, el.apex_height(m, ell), rtol=1e-15)
    yn, _ = el.shape(m, ell, -ell / 2)
    np.testing.assert_array_equal(yn, -y)


def test_y_avoids_ellipeinc_defect():
    """Reference: quad of s - y(s) = 2 m int_0^s sn^2(lambda x) dx (ellipj's sn only).

    scipy's ellipeinc is wrong by up to ~0.2 at isolated amplitudes that ellipj
    returns for simple fractions of K (scipy issue #19498): m = 0.01 and
    u = 5K/8 is one. Both of the module's formulations (theta series in
    ``shape``; ellipj + R_D in the fit) must be right there, the shortening
    s - y to 1e-13 relative, and must agree with ellipeinc(am(u)) wherever
    ellipeinc is sound (random amplitudes).
    """
    m, ell = 0.01, 1.0
    lam = el.wavenumber(m, ell)
    for frac in (5 / 8, 11 / 16, 1 / 2, 7 / 16):
        s = frac * ell / 2
        sn2, _ = integrate.quad(lambda x: special.ellipj(lam * x, m)[0] ** 2, 0.0, s, epsabs=1e-17)
        assert s - el.shape(m, ell, s)[0] == pytest.approx(2 * m * sn2, rel=1e-13)
        y_ellipj = elliptic.ellipj_y_cn(np.float64(m), np.array(2 * s / ell))[0] * ell / 2
        assert s - y_ellipj == pytest.approx(2 * m * sn2, rel=1e-13)
    rng = np.random.default_rng(7)
    mm = rng.uniform(0.0, 0.82, 2000)
    s = rng.uniform(-0.5, 0.5, 2000)
    u = 2.0 * special.ellipk(mm) * s
    ph = special.ellipj(u, mm)[3]
    y_einc = special.ellipeinc(ph, mm) / special.ellipk(mm) - s
    good = np.abs(special.ellipkinc(ph, mm) - u) < 1e-12  # ellipeinc's sound points
    assert good.mean() > 0.99
    np.testing.assert_allclose(el.shape(mm, 1.0, s)[0][good], y_einc[good], rtol=0, atol=2e-15)


def test_theta_series_agree_with_ellipj():
    """Reference: the ellipj + R_D formulation (scipy's AGM-based ellipj, Carlson's
    R_D) against the theta-series one used by ``shape``, on 100 m x 2001 t over
    [0, 0.99]: two independent evaluations of the same closed form (measured
    max difference ~5e-15 of l/2, largest near m = 0.99)."""
    m = np.concatenate([[0.0, 1e-300, 1e-12], np.linspace(1e-6, 0.99, 97)])[:, None]
    t = np.linspace(-1.0, 1.0, 2001)
    y_theta, cn_theta = elliptic.y_cn(m, t)
    y_ellipj, cn_ellipj = elliptic.ellipj_y_cn(m, t)
    assert np.max(np.abs(y_theta - y_ellipj)) < 1e-14
    assert np.max(np.abs(cn_theta - cn_ellipj)) < 1e-14
    assert np.all(cn_theta >= 0.0) and np.all(cn_theta[:, [0, -1]] == 0.0)


def test_shape_beyond_ends_touch_matches_ode():
    """Reference: ODE. Past M_ENDS_TOUCH (ends crossed) on both sides of the switch
    from theta series to ellipj at m = 0.99; mixed arrays use one formulation."""
    s = np.linspace(0.0, 0.5, 801)
    for m in (0.9, 0.98, 0.995, 0.9999):
        _, dth, y_ode, z_ode, _ = _integrate_elastica(m, s)
        y, z = el.shape(m, 1.0, s)
        h = el.apex_height(m, 1.0)
        assert np.max(np.abs(y - y_ode)) < 1e-11, m
        assert np.max(np.abs(z - (h + z_ode))) < 1e-11, m
        assert np.max(np.abs(el.curvature(m, 1.0, s) - dth)) < 1e-10, m
    mixed = np.array([1e-4, 0.5, 0.995])[:, None]
    y, z = el.shape(mixed, 1.0, s)
    for i, m in enumerate(mixed[:, 0]):
        yi, zi = el.shape(m, 1.0, s)
        np.testing.assert_allclose(y[i], yi, rtol=0, atol=1e-14)
        np.testing.assert_allclose(z[i], zi, rtol=0, atol=1e-14)


# --------------------------------------------------------------------------
# special functions, shortening, the ends-touching constant
# --------------------------------------------------------------------------


def test_chord_ratio_and_shortening_vs_agm():
    """Reference: AGM. Relative error of 1 - rho below 8 ulp for m in [1e-300, 0.999]."""
    m = np.concatenate([np.logspace(-300, -1, 3000), np.linspace(0.1, 0.999, 3000)])
    K, E, delta_ref = _agm(m)
    np.testing.assert_allclose(special.ellipk(m), K, rtol=4 * EPS)
    np.testing.assert_allclose(special.ellipe(m), E, rtol=4 * EPS)
    np.testing.assert_allclose(el.shortening(m), delta_ref, rtol=8 * EPS, atol=0)
    np.testing.assert_allclose(el.chord_ratio(m), 1.0 - delta_ref, rtol=0, atol=4 * EPS)


def test_shortening_series():
    """Reference: exact rational series 1 - rho = m + m^2/8 + m^3/16 + 41 m^4/1024 + ...

    (The note's ``m/2 + m^2/16`` is half the true series: at m = 0.3248,
    1 - rho = 0.3407 ~ m + m^2/8.) Agreement to 1e-15 relative for m <= 0.05.
    """
    coeffs = _shortening_series_coefficients(40)
    assert coeffs[:5] == [0, 1, Fraction(1, 8), Fraction(1, 16), Fraction(41, 1024)]
    assert all(a > 0 for a in coeffs[1:])  # Horner below is then free of cancellation
    m = np.concatenate([np.logspace(-300, -2, 2000), np.linspace(0.01, 0.05, 500)])
    np.testing.assert_allclose(el.shortening(m), _series(coeffs, m), rtol=1e-15, atol=0)


def test_m_ends_touch():
    """Reference: AGM root by brentq, the literal 0.826114766 (docs/mapping.md)
    and a sign change of chord_ratio across it."""
    assert abs(M_TOUCH - 0.826114766) <= 5e-10
    agm_root = optimize.brentq(lambda x: 1.0 - _agm(x)[2], 0.8, 0.85, xtol=1e-16, rtol=4 * EPS)
    assert abs(M_TOUCH - agm_root) <= 4 * EPS
    assert abs(el.chord_ratio(M_TOUCH)) <= 2 * EPS
    assert el.chord_ratio(M_TOUCH - 8 * EPS) > 0.0 > el.chord_ratio(M_TOUCH + 8 * EPS)
    assert el.m_from_chord_ratio(5e-324) == pytest.approx(M_TOUCH, rel=2 * EPS)


# --------------------------------------------------------------------------
# inverse solves
# --------------------------------------------------------------------------

M_TOP = M_TOUCH * (1 - 1e-14)  # rho ~ 4e-14: as close to touching as keeps rho > 0
DENSE_M = np.concatenate(
    [np.logspace(-8, np.log10(M_TOP), 50_000)[:-1], np.linspace(1e-8, M_TOP, 50_001)]
)


def test_round_trip_shortening_dense():
    """Reference: the forward function. m -> 1 - rho -> m over 1e5 values in [1e-8, M].

    1 - rho has relative condition ~1 in m, so the round trip must be exact to a
    few ulp relative at both ends (measured: <= 4 ulp).
    """
    m2 = el.m_from_shortening(el.shortening(DENSE_M))
    rel = np.abs(m2 - DENSE_M) / DENSE_M
    assert rel.max() <= 8 * EPS


def test_round_trip_chord_ratio_dense():
    """Reference: the forward function and AGM. m -> rho -> m over 1e5 values.

    rho = 1 - m + ... is rounded to an absolute ulp, which is all the information
    rho carries about m: so the round trip is exact to a few *absolute* ulp
    (i.e. relative near machine precision for m -> M, and ~eps/m as m -> 0, as
    for any inverse). The inverse itself is accurate to a few ulp *relative*: for
    rho near 1, the AGM shortening at the returned m equals 1 - rho (exact in
    floating point) to 8 ulp relative.
    """
    rho = el.chord_ratio(DENSE_M)
    m2 = el.m_from_chord_ratio(rho)
    assert np.max(np.abs(m2 - DENSE_M)) <= 4 * EPS
    big = DENSE_M > 0.05
    assert np.max(np.abs(m2 - DENSE_M)[big] / DENSE_M[big]) <= 16 * EPS
    rho_near_1 = 1.0 - np.logspace(-16, np.log10(0.5), 20_000)
    m3 = el.m_from_chord_ratio(rho_near_1)
    np.testing.assert_allclose(_agm(m3)[2], 1.0 - rho_near_1, rtol=8 * EPS, atol=0)


def test_m_from_shortening_tiny():
    """Reference: AGM and series. delta from 1e-16 (and 1e-300) up to just below 1."""
    delta = np.concatenate([[1e-300, 1e-200], np.logspace(-16, -1e-12, 20_000)])
    m = el.m_from_shortening(delta)
    np.testing.assert_allclose(_agm(m)[2], delta, rtol=8 * EPS, atol=0)
    # inverse of the series above: m = d - d^2/8 - d^3/32 + O(d^4)
    d = delta[delta < 1e-5]
    np.testing.assert_allclose(m[delta < 1e-5], d * (1 - d / 8 - d * d / 32), rtol=1e-15)
    assert el.m_from_shortening(0.0) == 0.0
    assert el.m_from_chord_ratio(1.0) == 0.0


def test_round_trip_apex_to_chord_dense():
    """Reference: the forward function. m -> h/c -> m over 1e5 values.

    h/c ~ 2k/pi at small m and ~1/(M - m) near M; both ends are well conditioned
    in relative terms for m (measured: <= 5 ulp relative).
    """
    m = DENSE_M[DENSE_M < M_TOUCH * (1 - 1e-12)]
    m2 = el.m_from_apex_to_chord(el.apex_to_chord(m))
    assert np.max(np.abs(m2 - m) / m) <= 16 * EPS


def test_semicircle_like_ratio():
    """Reference: docs/mapping.md (h/c = 1/2 needs m ~= 0.3248, rho ~= 0.6593)
    and the AGM ratio k / (2E - K) at the returned m."""
    m = el.m_from_apex_to_chord(0.5)
    assert m == pytest.approx(0.3248, abs=1e-4)
    assert el.chord_ratio(m) == pytest.approx(0.6593, abs=1e-4)
    K, E, _ = _agm(np.array(m))
    assert math.sqrt(m) / (2 * E - K) == pytest.approx(0.5, rel=8 * EPS)


def test_inverses_are_vectorised():
    """Reference: elementwise scalar calls. Shapes are preserved."""
    rho = np.linspace(0.01, 1.0, 12).reshape(3, 4)
    m = el.m_from_chord_ratio(rho)
    assert m.shape == (3, 4)
    assert np.all(m.ravel() == np.array([el.m_from_chord_ratio(r) for r in rho.ravel()]))
    assert isinstance(el.m_from_chord_ratio(0.5), np.floating)
    assert el.m_from_apex_to_chord(np.full((2, 2), 0.5)).shape == (2, 2)


@pytest.mark.parametrize(
    ("func", "args"),
    [
        (el.m_from_chord_ratio, (0.0,)),
        (el.m_from_chord_ratio, (-0.1,)),
        (el.m_from_chord_ratio, (1.0 + 1e-15,)),
        (el.m_from_chord_ratio, (np.array([0.5, np.nan]),)),
        (el.m_from_chord_ratio, (np.inf,)),
        (el.m_from_chord_ratio, ("half",)),
        (el.m_from_shortening, (-1e-300,)),
        (el.m_from_shortening, (1.0,)),
        (el.m_from_shortening, (np.nan,)),
        (el.m_from_apex_to_chord, (0.0,)),
        (el.m_from_apex_to_chord, (-0.5,)),
        (el.m_from_apex_to_chord, (np.inf,)),
        (el.m_from_apex_to_chord, (np.nan,)),
        (el.apex_to_chord, (M_TOUCH,)),
        (el.chord_ratio, (-1e-3,)),
        (el.chord_ratio, (1.0,)),
        (el.shortening, (np.nan,)),
        (el.end_angle, (1.5,)),
        (el.shape, (0.3, 10.0, 5.1)),
        (el.shape, (0.3, -10.0, 0.0)),
        (el.shape, (np.nan, 10.0, 0.0)),
        (el.curvature, (0.3, 10.0, [0.0, np.nan])),
        (el.wavenumber, (0.3, 0.0)),
        (ribbon_energy.energy, (0.3, 10.0, -1.0)),
        (ribbon_energy.end_load, (0.3, np.inf, 1.0)),
        (ribbon_energy.energy_from_chord, (0.0, 10.0, 1.0)),
        (ribbon_energy.energy_from_chord, (-1.0, 10.0, 1.0)),
        (ribbon_energy.energy_from_chord, (5.0, 10.0, np.nan)),
        (ribbon_energy.bending_stiffness, (3500.0, 0.5, 0.127, 1.5)),
        (ribbon_energy.bending_stiffness, (3500.0, 0.38, 0.0, 1.5)),
        (el.peak_bending_strain, (0.3, 10.0, -0.1)),
    ],
)
def test_bad_arguments_raise_value_error(func, args):
    """Reference: the documented argument ranges. A violation is the caller's bug, not
    the user's mistake: a plain ValueError (TypeError for a non-number), never a
    KirigamiError that the CLI would print as a one-line input problem."""
    with pytest.raises((ValueError, TypeError)) as info:
        func(*args)
    assert not isinstance(info.value, KirigamiError)


# --------------------------------------------------------------------------
# mechanics
# --------------------------------------------------------------------------


@pytest.mark.parametrize("m", [1e-6, 0.05, 0.3248, 0.6, 0.82])
def test_energy_vs_quad(m):
    """Reference: quad of (B/2) kappa(s)^2 over [-l/2, l/2] (kappa checked vs ODE)."""
    ell, b = 23.0, 1.7
    ref, _ = integrate.quad(
        lambda s: 0.5 * b * el.curvature(m, ell, s) ** 2,
        -ell / 2,
        ell / 2,
        epsabs=0.0,
        epsrel=2e-14,
        limit=200,
    )
    assert ribbon_energy.energy(m, ell, b) == pytest.approx(ref, rel=1e-13)


def test_end_load_is_minus_energy_slope():
    """Reference: central finite differences of U(c) from energy_from_chord.

    P = -dU/dc is the virtual-work statement of equilibrium; the FD step
    h = 1e-5 l has truncation ~1e-10 relative.
    """
    ell, b = 30.0, 2.5
    chord = ell * np.array([0.02, 0.1, 0.4, 0.6593, 0.9, 0.99, 0.9999])
    h = 1e-5 * ell
    up = ribbon_energy.energy_from_chord(chord + h, ell, b)[0]
    dn = ribbon_energy.energy_from_chord(chord - h, ell, b)[0]
    fd = (up - dn) / (2 * h)
    u, du = ribbon_energy.energy_from_chord(chord, ell, b)
    np.testing.assert_allclose(du, fd, rtol=1e-7)
    m = el.m_from_chord_ratio(chord / ell)
    np.testing.assert_allclose(du, -ribbon_energy.end_load(m, ell, b), rtol=1e-15)
    np.testing.assert_allclose(u, ribbon_energy.energy(m, ell, b), rtol=1e-14)


def test_euler_load_limit():
    """Reference: Euler's buckling load pi^2 B / l^2 and K's series
    K^2 = (pi^2/4)(1 + m/2 + 11 m^2/32 + ...)."""
    ell, b = 12.0, 0.8
    p_euler = np.pi**2 * b / ell**2
    assert ribbon_energy.end_load(0.0, ell, b) == pytest.approx(p_euler, rel=2 * EPS)
    for m in (1e-12, 1e-8, 1e-5):
        assert ribbon_energy.end_load(m, ell, b) / p_euler == pytest.approx(
            1 + m / 2 + 11 * m * m / 32, rel=2e-15
        )
    # just buckled: U ~ P_euler * (l - c) and dU/dc -> -P_euler
    u, du = ribbon_energy.energy_from_chord(ell * (1 - 1e-9), ell, b)
    assert u == pytest.approx(p_euler * ell * 1e-9, rel=1e-8)
    assert du == pytest.approx(-p_euler, rel=1e-8)


def test_energy_from_chord_unbuckled_and_vectorised():
    """Reference: the definition (taut ribbon has no energy) and elementwise calls."""
    ell = np.array([10.0, 10.0, 10.0, 20.0])
    chord = np.array([10.0, 12.0, 5.0, 19.0])
    u, du = ribbon_energy.energy_from_chord(chord, ell, 1.5)
    assert u.shape == du.shape == (4,)
    assert u[0] == u[1] == du[0] == du[1] == 0.0
    for i in (2, 3):
        m = el.m_from_chord_ratio(chord[i] / ell[i])
        assert u[i] == pytest.approx(ribbon_energy.energy(m, ell[i], 1.5), rel=1e-14)
        assert du[i] == pytest.approx(-ribbon_energy.end_load(m, ell[i], 1.5), rel=1e-15)
    u0, du0 = ribbon_energy.energy_from_chord(10.0, 10.0, 1.5)
    assert u0 == 0.0 and du0 == 0.0
    assert ribbon_energy.energy_from_chord(np.ones((2, 3)), 2.0, 1.0)[0].shape == (2, 3)


def test_bending_stiffness_and_strain():
    """Reference: hand arithmetic for the paper's PET ribbon and kappa_max = 4kK/l."""
    b = ribbon_energy.bending_stiffness(3500.0, 0.38, 0.127, 1.5)
    assert b == pytest.approx(3500.0 * 0.127**3 * 1.5 / (12 * (1 - 0.38**2)), rel=1e-15)
    m, ell, t = 0.3, 20.0, 0.127
    kmax = 4 * math.sqrt(m) * special.ellipk(m) / ell
    assert el.max_curvature(m, ell) == pytest.approx(kmax, rel=1e-15)
    assert el.peak_bending_strain(m, ell, t) == pytest.approx(t * kmax / 2, rel=1e-15)
    assert el.wavenumber(m, ell) == pytest.approx(2 * special.ellipk(m) / ell, rel=1e-15)
    assert el.end_angle(0.5) == pytest.approx(np.pi / 2, rel=1e-15)


# --------------------------------------------------------------------------
# fitting
# --------------------------------------------------------------------------


def _sample(m, ell, yc, n, rng):
    """Exact closed-form points at random arc lengths (apex not sampled), ends included."""
    s = np.sort(np.concatenate([[-ell / 2, ell / 2], rng.uniform(-ell / 2, ell / 2, n - 2)]))
    y, z = el.shape(m, ell, s)
    return np.column_stack([y + yc, z])


@pytest.mark.parametrize("m", [1e-4, 1e-3, 0.05, 0.3248, 0.5, 0.7, 0.8])
def test_fit_recovers_exact_elastica(m):
    """Reference: the generating parameters. m and chord to 1e-8 relative (measured
    ~1e-14); the start from the data's h/c is off because the apex is not sampled."""
    rng = np.random.default_rng(int(m * 1e6))
    ell, yc = 40.0, 3.7
    fit = geodesic_fit.fit_geodesic(_sample(m, ell, yc, 120, rng))
    chord = el.chord_ratio(m) * ell
    assert fit.m == pytest.approx(m, rel=1e-8)
    assert fit.chord == pytest.approx(chord, rel=1e-8)
    assert fit.length == pytest.approx(ell, rel=1e-8)
    assert fit.centre_y == pytest.approx(yc, abs=1e-8 * ell)
    assert fit.apex_height == pytest.approx(el.apex_height(m, ell), rel=1e-8)
    assert fit.apex_to_chord == pytest.approx(el.apex_to_chord(m), rel=1e-8)
    assert fit.residual_max < 1e-10 * ell
    assert fit.n_points == 120


def test_fit_is_translation_invariant_and_order_free():
    """Reference: the unshifted fit. Shifting Y shifts only centre_y; reversing
    the point order changes nothing."""
    rng = np.random.default_rng(3)
    pts = _sample(0.6, 25.0, 0.0, 80, rng)
    a = geodesic_fit.fit_geodesic(pts)
    b = geodesic_fit.fit_geodesic(pts + [123.4, 0.0])
    c = geodesic_fit.fit_geodesic(pts[::-1])
    for f in (b, c):
        assert f.m == pytest.approx(a.m, rel=1e-10)
        assert f.chord == pytest.approx(a.chord, rel=1e-10)
    assert b.centre_y == pytest.approx(a.centre_y + 123.4, abs=1e-9)


def test_fit_semicircle():
    """Reference: geometry. A semicircle (h/c = 1/2) is not an elastica: its ends are
    vertical, an elastica's at h/c ~ 1/2 are at ~70 deg. The fit must leave a residual
    that is clearly nonzero yet small (measured rms ~2.3 % of R), with h/c near 1/2."""
    radius = 10.0
    th = np.linspace(0.0, np.pi, 201)
    fit = geodesic_fit.fit_geodesic(np.column_stack([radius * np.cos(th), radius * np.sin(th)]))
    assert 1e-3 * radius < fit.residual_rms < 0.05 * radius
    assert fit.residual_max < 0.1 * radius
    assert fit.residual_max >= fit.residual_rms
    assert fit.apex_to_chord == pytest.approx(0.5, abs=0.05)
    assert abs(fit.centre_y) < 1e-9
    assert 0.25 < fit.m < 0.4


def test_fit_noisy_elastica():
    """Reference: the generating parameters, with noise 1e-3 l: the residual
    matches the noise level and m is recovered to ~1 %."""
    rng = np.random.default_rng(11)
    ell = 30.0
    pts = _sample(0.4, ell, -2.0, 400, rng)
    pts += rng.normal(scale=1e-3 * ell, size=pts.shape)
    fit = geodesic_fit.fit_geodesic(pts)
    assert fit.m == pytest.approx(0.4, rel=0.01)
    assert fit.residual_rms == pytest.approx(1e-3 * ell, rel=0.2)


@pytest.mark.parametrize(
    "points",
    [
        np.zeros((4, 2)) + [[0, 0], [1, 1], [2, 1], [3, 0]],
        np.ones((10, 3)),
        np.ones(10),
        np.array([[0, 0], [1, 1], [2, np.nan], [3, 1], [4, 0]]),
        np.array([[0, 0], [1, 0], [2, 0], [3, 0], [4, 0]]),
        np.array([[0, 0], [1, -1], [2, -2], [3, -1], [4, 0]]),
        np.array([[0, 0], [1, 1], [2, 2], [1, 1], [0, 0]]),
        [["a", "b"]] * 6,
    ],
)
def test_fit_bad_input(points):
    """Reference: the documented input contract (n >= 5, shape (n, 2), finite,
    distinct ends, something above the sheet plane). The target reader refuses a bad
    geodesic before the fit sees it, so here a violation is a caller's bug."""
    with pytest.raises((ValueError, TypeError)) as info:
        geodesic_fit.fit_geodesic(points)
    assert not isinstance(info.value, KirigamiError)


# --------------------------------------------------------------------------
# properties
# --------------------------------------------------------------------------

_m_valid = st.floats(0.0, M_TOUCH, allow_nan=False)


@settings(max_examples=60, deadline=None)
@given(m1=_m_valid, m2=_m_valid)
def test_chord_ratio_strictly_decreasing(m1, m2):
    """Property: |d rho / dm| >= 1 on [0, M], so m gaps above 1e-13 must show."""
    assume(abs(m1 - m2) > 1e-13)
    lo, hi = sorted((m1, m2))
    assert el.chord_ratio(lo) > el.chord_ratio(hi)


@settings(max_examples=80, deadline=None)
@given(rho=st.floats(0.0, 1.0, exclude_min=True, allow_nan=False))
def test_m_from_chord_ratio_inverse(rho):
    """Property: the returned m lies in [0, M] and reproduces rho to 4 ulp (absolute)."""
    m = el.m_from_chord_ratio(rho)
    assert 0.0 <= m <= M_TOUCH
    assert abs(el.chord_ratio(m) - rho) <= 4 * EPS


@settings(max_examples=80, deadline=None)
@given(
    m=st.floats(0.0, 0.9999, allow_nan=False),
    ell=st.floats(1e-3, 1e4, allow_nan=False),
    frac=st.floats(-0.5, 0.5, allow_nan=False),
)
def test_no_nan_for_valid_input(m, ell, frac):
    """Property: every function returns finite numbers on its whole valid domain."""
    s = frac * ell
    y, z = el.shape(m, ell, s)
    values = [
        y,
        z,
        el.curvature(m, ell, s),
        el.chord_ratio(m),
        el.shortening(m),
        el.end_angle(m),
        el.wavenumber(m, ell),
        el.apex_height(m, ell),
        el.max_curvature(m, ell),
        ribbon_energy.energy(m, ell, 1.0),
        ribbon_energy.end_load(m, ell, 1.0),
    ]
    assert all(np.isfinite(v) for v in values)
    assert z >= 0.0 and values[2] >= 0.0
    if m < M_TOUCH:
        q = el.apex_to_chord(m)
        assert np.isfinite(q) and q >= 0.0
        if q > 0.0:
            m2 = el.m_from_apex_to_chord(q)
            assert np.isfinite(m2) and abs(m2 - m) <= 1e-12


@settings(max_examples=60, deadline=None)
@given(
    chord=st.floats(1e-6, 2.0, allow_nan=False),
    q=st.floats(1e-12, 1e12, allow_nan=False),
    delta=st.floats(0.0, 1.0, exclude_max=True, allow_nan=False),
)
def test_no_nan_in_inverses_and_chord_energy(chord, q, delta):
    """Property: inverses and energy_from_chord stay finite and in range."""
    u, du = ribbon_energy.energy_from_chord(chord, 1.0, 1.0)
    assert np.isfinite(u) and np.isfinite(du) and u >= 0.0 and du <= 0.0
    m = el.m_from_apex_to_chord(q)
    assert np.isfinite(m) and 0.0 <= m <= M_TOUCH
    md = el.m_from_shortening(delta)
    assert np.isfinite(md) and 0.0 <= md <= M_TOUCH
