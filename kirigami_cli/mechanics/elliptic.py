"""Special-function kernels of the closed-form elastica (unchecked).

The expressions of :mod:`kirigami_cli.mechanics.elastica` in Jacobi elliptic
functions and Carlson's ``R_D``, evaluated without cancellation, and the Jacobi
theta series that make the ribbon shape fast. Nothing here checks its arguments:
the callers (``elastica``, ``ribbon_energy``, ``geodesic_fit``) have validated
them, and each function states the range it needs.

Conventions (as in :mod:`~kirigami_cli.mechanics.elastica`): scipy's parameter
``m = k**2``; ``t = 2 s / l`` is the arc length from the apex scaled to
``[-1, 1]``; ``y`` and ``z`` are given for a ribbon of length 2 (scale them by
``l / 2``). Arguments are numpy arrays (or floats) and broadcast.

Numerical notes
---------------
* Differences that vanish as ``m -> 0`` (``K - E``, ``E - (1 - m) K``,
  ``1 - rho``) are written with ``R_D`` so that they keep full relative
  precision (``K - E = (m/3) R_D(0, 1 - m, 1)``, DLMF 19.25.1).
* :func:`theta_kernel` sums Jacobi theta series in the nome
  ``q = exp(-pi K(1-m)/K(m))`` (``q <= 0.11`` up to the ends-touching limit, so
  three or four terms give full precision): ``cn = [theta4(0)/theta2(0)]
  theta2/theta4`` and ``E(am u) = (E/K) u + Z(u)`` with Jacobi's zeta function
  ``Z = (pi/2K) theta4'/theta4``. This is three (one ribbon) to ten (a batch
  sharing its sample points) times faster than ``ellipj`` + ``elliprd``, as the
  trigonometric work depends on the sample points only. Above ``m = 0.99``
  (ends crossed; q -> 1) :func:`y_cn` uses ``ellipj`` instead.
* ``scipy.special.ellipeinc`` is **not** used anywhere: at isolated amplitudes,
  which ``ellipj`` produces for simple fractions of ``K`` (``u = 5K/8`` at
  ``m = 0.01``, for example), it returns values off by up to ~0.2 (scipy issue
  #19498, still present in scipy 1.17). Where ``ellipj`` is used,
  ``F(phi) - E(phi) = (m/3) sin^3(phi) R_D(cos^2 phi, 1 - m sin^2 phi, 1)`` with
  ``sin(phi) = sn``, ``cos(phi) = cn`` gives ``E(am u)`` accurately and without
  that defect.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

__all__ = [
    "delta",
    "delta_and_slope",
    "ellipj_y_cn",
    "rd0",
    "theta_kernel",
    "two_e_minus_k_and_slope",
    "unit_shape",
    "y_cn",
]

# --------------------------------------------------------------------------
# K - E, the shortening and 2E - K without cancellation
# --------------------------------------------------------------------------


def rd0(m):
    """``R_D(0, 1 - m, 1)``; ``K - E = (m/3) R_D(0, 1 - m, 1)`` (DLMF 19.25.1), ``m < 1``."""
    return special.elliprd(0.0, 1.0 - m, 1.0)


def delta(m):
    """Shortening ``1 - rho = 2 (K - E) / K`` without cancellation."""
    return (2.0 / 3.0) * m * rd0(m) / special.ellipk(m)


def delta_and_slope(m):
    """``1 - rho`` and ``d(1 - rho)/dm``, all terms free of cancellation at small m."""
    K = special.ellipk(m)
    rd = rd0(m)
    k_minus_e = m * rd / 3.0
    E = K - k_minus_e
    # dK/dm = (E - (1-m)K) / (2m(1-m)) and E - (1-m)K = m (K - R_D/3); dE/dm = -R_D/6
    dK = (K - rd / 3.0) / (2.0 * (1.0 - m))
    dE = -rd / 6.0
    return 2.0 * k_minus_e / K, 2.0 * (E * dK - dE * K) / (K * K)


def two_e_minus_k_and_slope(m):
    """``w = 2E - K = K rho`` and ``dw/dm``."""
    K = special.ellipk(m)
    rd = rd0(m)
    w = K - (2.0 / 3.0) * m * rd
    dw = -rd / 3.0 - (K - rd / 3.0) / (2.0 * (1.0 - m))
    return w, dw


# --------------------------------------------------------------------------
# the shape from Jacobi's sn, cn (ellipj)
# --------------------------------------------------------------------------


def _y_from_sn_cn(m, K, t, sn, cn):
    """``y / (l/2)`` from ``sn, cn`` at ``u = K t``.

    ``y / (l/2) = (2 E(am u) - u) / K`` with
    ``F(phi) - E(phi) = (m/3) sin^3(phi) R_D(cos^2 phi, 1 - m sin^2 phi, 1)``,
    ``sin phi = sn``, ``cos phi = cn``: keeps ``s - y`` to full relative precision
    and avoids ``ellipeinc``.
    """
    return t - (2.0 / K) * (m / 3.0) * sn**3 * special.elliprd(cn * cn, 1.0 - m * sn * sn, 1.0)


def ellipj_y_cn(m, t):
    """``y / (l/2)`` and ``cn(K t | m)`` from ``ellipj`` (any ``0 <= m < 1``)."""
    K = special.ellipk(m)
    sn, cn, _, _ = special.ellipj(K * t, m)
    return _y_from_sn_cn(m, K, t, sn, cn), cn


def unit_shape(m, t):
    """Shape of a ribbon of length 2 at ``t = 2 s / l`` in [-1, 1], plus its frame.

    The ``ellipj`` formulation, used by the geodesic fit (which needs the frame);
    the ribbon shape and curvature use :func:`y_cn`. Any ``0 <= m < 1``.

    Returns ``y, z, Ty, Tz, kappa`` for ``l = 2``; scale lengths by ``l/2`` and
    ``kappa`` by ``2/l``. ``(Ty, Tz)`` is the unit tangent, and the curve turns
    clockwise: ``dT/ds = -kappa N`` with ``N = (-Tz, Ty)``.
    """
    k = np.sqrt(m)
    K = special.ellipk(m)
    sn, cn, dn, _ = special.ellipj(K * t, m)
    # ellipj gives cn(K) = cos(fl(pi/2)) ~ 1e-16, not 0: pin the ends exactly
    cn = np.where(np.abs(t) >= 1.0, 0.0, cn)
    y = _y_from_sn_cn(m, K, t, sn, cn)
    z = (2.0 * k / K) * cn
    ty = 1.0 - 2.0 * m * sn * sn
    tz = -2.0 * k * sn * dn
    kappa = 2.0 * k * K * cn
    return y, z, ty, tz, kappa


# --------------------------------------------------------------------------
# the shape from Jacobi theta series (the fast path)
# --------------------------------------------------------------------------

#: Above this m the nome approaches 1, the theta series need many terms and
#: lose digits to cancellation; :func:`y_cn` then uses ``ellipj``.
_THETA_M_MAX = 0.99

#: ln of the relative size of the first omitted theta-series term.
_THETA_LN_TOL = math.log(1e-19)

#: Most series terms needed for m <= _THETA_M_MAX (q <= 0.26 there needs 5).
_THETA_TERMS_MAX = 8


def _chebyshev_power_tables(n_max: int):
    """Power-basis coefficients (lowest first) of ``T_n``, ``U_n`` and ``V_n = U_n - U_(n-1)``."""
    size = n_max + 2
    t_tab = np.zeros((size, size))
    u_tab = np.zeros((size, size))
    t_tab[0, 0] = u_tab[0, 0] = 1.0
    t_tab[1, 1] = 1.0
    u_tab[1, 1] = 2.0
    for n in range(1, size - 1):
        t_tab[n + 1] = 2.0 * np.roll(t_tab[n], 1) - t_tab[n - 1]
        u_tab[n + 1] = 2.0 * np.roll(u_tab[n], 1) - u_tab[n - 1]
    v_tab = u_tab.copy()
    v_tab[1:] -= u_tab[:-1]
    return t_tab, u_tab, v_tab


_CHEB_T, _CHEB_U, _CHEB_V = _chebyshev_power_tables(_THETA_TERMS_MAX)
_CHEB_T_ROWS, _CHEB_U_ROWS, _CHEB_V_ROWS = (tab.tolist() for tab in (_CHEB_T, _CHEB_U, _CHEB_V))


def _theta_coefficients(q, n_terms):
    """Power-basis coefficients in ``X = cos 2v`` of the three theta sums (arrays of q).

    Returns ``p, r, c`` with shapes ``q.shape + (degree + 1,)``:
    ``theta4(v) = P(X)``, ``theta4'(v) = sin 2v R(X)``,
    ``theta2(v) / (2 q^(1/4)) = cos v C(X)``.
    """
    n = np.arange(1, n_terms + 1)
    sgn = np.where(n % 2 == 0, 1.0, -1.0)
    qe = np.asarray(q)[..., None]
    qn2 = qe ** (n * n)
    deg = n_terms + 1
    p = (2.0 * sgn * qn2) @ _CHEB_T[1:deg, :deg]
    p[..., 0] += 1.0
    r = (-4.0 * n * sgn * qn2) @ _CHEB_U[0:n_terms, :n_terms]
    n0 = np.arange(0, deg)
    c = (qe ** (n0 * (n0 + 1))) @ _CHEB_V[0:deg, :deg]
    return p, r, c


def _theta_coefficients_scalar(q: float, n_terms: int):
    """:func:`_theta_coefficients` for one q, in plain floats (numpy calls cost more here)."""
    p = [1.0] + [0.0] * n_terms
    r = [0.0] * n_terms
    c = [0.0] * (n_terms + 1)
    for n in range(n_terms + 1):
        qc = q ** (n * (n + 1))
        for k in range(n + 1):
            c[k] += qc * _CHEB_V_ROWS[n][k]
        if n == 0:
            continue
        qn2 = (2.0 if n % 2 == 0 else -2.0) * q ** (n * n)
        for k in range(n + 1):
            p[k] += qn2 * _CHEB_T_ROWS[n][k]
        for k in range(n):
            r[k] -= 2.0 * n * qn2 * _CHEB_U_ROWS[n - 1][k]
    return p, r, c


def _horner(coeffs, x):
    """``sum_k coeffs[k] x**k``; ``coeffs`` is a list of floats or an array whose
    last axis runs over k and whose other axes broadcast against ``x``."""
    if isinstance(coeffs, list):
        acc = coeffs[-1]
        for a in reversed(coeffs[:-1]):
            acc = acc * x + a
        return acc
    acc = coeffs[..., -1]
    for k in range(coeffs.shape[-1] - 2, -1, -1):
        acc = acc * x + coeffs[..., k]
    return acc


def _coeff_sum(coeffs):
    return sum(coeffs) if isinstance(coeffs, list) else coeffs.sum(axis=-1)


def theta_kernel(m, t):
    """``y / (l/2)`` and ``cn(K t | m)`` from Jacobi theta series (fast path).

    With the nome ``q = exp(-pi K(1-m) / K(m))`` (at most 0.11 up to the
    ends-touching limit ``elastica.M_ENDS_TOUCH``) and ``v = pi t / 2``:

    * ``cn(u) = [theta4(0) / theta2(0)] theta2(v) / theta4(v)``,
    * ``E(am u) = (E/K) u + Z(u)``, Jacobi's zeta ``Z(u) = (pi / 2K) theta4'(v) / theta4(v)``,
      so ``y / (l/2) = rho t + (pi / K^2) theta4'(v) / theta4(v)``.

    The Fourier series ``theta4(v) = 1 + 2 sum (-1)^n q^(n^2) cos 2nv`` and its
    kin converge like ``q**(n*n)`` (at most four terms reach 1e-19 up to
    ``M_ENDS_TOUCH``, five up to ``_THETA_M_MAX``). They are summed as polynomials
    in ``X = cos 2v`` (``cos 2nv = T_n(X)``, ``sin 2nv = sin 2v U_(n-1)(X)``,
    ``cos (2n+1)v = cos v V_n(X)``) so that the only trigonometric work is two
    ``sin`` calls on ``t`` alone: a batch of ribbons that share their sample
    points costs little more than one. Needs ``0 <= m <= _THETA_M_MAX`` and
    ``|t| <= 1`` (not checked); ``m`` and ``t`` broadcast.
    """
    K = special.ellipk(m)
    q = np.exp(-np.pi * special.ellipkm1(m) / K)
    q_max = float(np.max(q)) if np.ndim(q) else float(q)
    if q_max < 1e-300:
        n_terms = 1
    else:
        n_terms = max(1, math.ceil(math.sqrt(_THETA_LN_TOL / math.log(q_max))) - 1)
    if np.ndim(q) == 0:
        p, r, c = _theta_coefficients_scalar(float(q), n_terms)
    else:
        p, r, c = _theta_coefficients(q, n_terms)
    t = np.asarray(t)
    sin_v = np.sin((0.5 * np.pi) * t)
    # cos v = sin(pi/2 (1 - |t|)): exactly 0 at the ends, full relative precision near them
    cos_v = np.sin((0.5 * np.pi) * (1.0 - np.abs(t)))
    x = 1.0 - 2.0 * sin_v * sin_v  # cos 2v
    th4 = _horner(p, x)
    dth4 = (2.0 * sin_v * cos_v) * _horner(r, x)
    # theta4(0) = P(1) and theta2(0) / (2 q^(1/4)) = C(1): the coefficient sums
    cn = (_coeff_sum(p) / _coeff_sum(c)) * (cos_v * _horner(c, x) / th4)
    y = (1.0 - delta(m)) * t + (np.pi / (K * K)) * (dth4 / th4)
    return y, cn


def y_cn(m, t):
    """``y / (l/2)`` and ``cn(K t | m) >= 0`` for ``0 <= m < 1``, ``|t| <= 1``.

    The theta series (:func:`theta_kernel`), or ``ellipj`` where some
    ``m > _THETA_M_MAX``. Returns two arrays of the broadcast shape of ``m`` and
    ``t``.
    """
    if (m <= _THETA_M_MAX) if np.ndim(m) == 0 else np.all(m <= _THETA_M_MAX):
        return theta_kernel(m, t)
    y, cn = ellipj_y_cn(m, t)
    # cn(K) comes out ~1e-16, not 0 (and may round below 0 just inside): pin the ends
    return y, np.where(np.abs(t) >= 1.0, 0.0, np.maximum(cn, 0.0))
