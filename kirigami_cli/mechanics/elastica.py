"""Closed-form pinned–pinned Euler elastica of one discrete ribbon.

A discrete ribbon of length ``l`` whose ends are pinned a chord ``c`` apart
(``0 < c <= l``) buckles out of plane into the first mode of the Euler elastica.
Everything about that shape is closed-form in Jacobi elliptic functions; this
module evaluates it, inverts it (``m`` from a chord ratio, a shortening or an
apex-to-chord ratio) and fits it to a measured cross-section.

Conventions
-----------
* Elliptic functions use scipy's **parameter** ``m = k**2`` (``k`` is the
  modulus): ``K(m) = scipy.special.ellipk(m)``, ``E(m) = scipy.special.ellipe(m)``,
  ``sn, cn, dn = scipy.special.ellipj(u, m)``. ``k = sin(alpha_e / 2)`` where
  ``alpha_e`` is the tangent angle at the pinned ends.
* Lengths in mm, angles in radians, bending stiffness ``B`` in N*mm^2, so
  energies are N*mm and end loads N.
* Arc length ``s`` runs over ``[-l/2, l/2]`` and is measured from the apex.
  ``y`` is the coordinate along the chord (``y(±l/2) = ±c/2``), ``z`` the
  out-of-plane deflection (``z(0) = h``, the apex, and ``z(±l/2) = 0``).
* The physically meaningful range is ``0 <= m <= M_ENDS_TOUCH`` (~0.826115),
  where the chord shrinks from ``l`` to 0. The forward formulas are valid for
  ``0 <= m < 1`` (beyond ``M_ENDS_TOUCH`` the ends have crossed, ``c < 0``) and
  accept that range.
* Every function takes numpy arrays and broadcasts its arguments; a scalar in
  gives a numpy float out. Arguments out of range or not finite raise
  :class:`kirigami_cli.errors.InputError`; no function returns NaN.

Formulas (``lambda = 2 K / l``, ``rho = c / l``)::

    rho   = 2 E/K - 1 = 1 - 2 (K - E)/K,   K - E = (m/3) R_D(0, 1 - m, 1)
    y(s)  = (2/lambda) E(am(lambda s)) - s = (l/2) [rho (2s/l) + 2 Z(lambda s) / K]
    z(s)  = (2 k / lambda) cn(lambda s),   h = k l / K,   h/c = k / (2E - K)
    kappa = 2 k lambda cn(lambda s),       U = 8 B K (E - (1 - m) K) / l,
    P     = 4 K^2 B / l^2 = -dU/dc

Numerical notes
---------------
* Differences that vanish as ``m -> 0`` (``K - E``, ``E - (1 - m) K``,
  ``1 - rho``) are written with Carlson's ``R_D`` so that they keep full
  relative precision; nothing is computed as a difference of nearly equal terms.
* ``shape`` and ``curvature`` sum Jacobi theta series in the nome
  ``q = exp(-pi K(1-m)/K(m))`` (``q <= 0.11`` up to ``M_ENDS_TOUCH``, so three or
  four terms give full precision): ``cn = [theta4(0)/theta2(0)] theta2/theta4``
  and ``E(am u) = (E/K) u + Z(u)`` with Jacobi's zeta function
  ``Z = (pi/2K) theta4'/theta4``. This is three (one ribbon) to ten (a batch
  sharing its sample points) times faster than ``ellipj`` + ``elliprd``, as
  the trigonometric work depends on the sample points only.
  Above ``m = 0.99`` (ends crossed; q -> 1) they use ``ellipj`` instead.
* ``scipy.special.ellipeinc`` is **not** used anywhere: at isolated amplitudes,
  which ``ellipj`` produces for simple fractions of ``K`` (``u = 5K/8`` at
  ``m = 0.01``, for example), it returns values off by up to ~0.2 (scipy issue
  #19498, still present in scipy 1.17). Where ``ellipj`` is used (the fit, and
  ``m > 0.99``), ``F(phi) - E(phi) = (m/3) sin^3(phi) R_D(cos^2 phi,
  1 - m sin^2 phi, 1)`` with ``sin(phi) = sn``, ``cos(phi) = cn`` gives
  ``E(am u)`` accurately and without that defect.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special

from kirigami_cli.errors import InputError

__all__ = [
    "M_ENDS_TOUCH",
    "GeodesicFit",
    "apex_height",
    "apex_to_chord",
    "bending_stiffness",
    "chord_ratio",
    "curvature",
    "end_angle",
    "end_load",
    "energy",
    "energy_from_chord",
    "fit_geodesic",
    "m_from_apex_to_chord",
    "m_from_chord_ratio",
    "m_from_shortening",
    "max_curvature",
    "peak_bending_strain",
    "shape",
    "shortening",
    "wavenumber",
]

_EPS = float(np.finfo(float).eps)

#: Newton iterations allowed in the m-solves; from the tabulated start one is
#: needed (two for a few ratios), the rest is headroom.
_MAX_NEWTON = 12

#: A Newton step smaller than this (relative) ends the m-solves. Both solves
#: converge as ``e_next <= C e**2`` with ``C < 4.3`` (measured over the whole
#: range), so the error left after such a step is below ``4.3 * 4e-18``: under
#: one ulp, and no further evaluation is spent confirming it.
_NEWTON_STOP = 2e-9

#: Nodes of the tables that start the Newton solves. Linear interpolation on
#: 8193 nodes leaves a relative error of ~1e-9, so one step usually suffices.
_TAB_NODES = 8193

#: Relative tolerance on ``|s|`` beyond ``l/2`` that is accepted (and clipped) as
#: rounding of the caller's arc-length arithmetic.
_S_SLACK = 1e-9


# --------------------------------------------------------------------------
# argument handling
# --------------------------------------------------------------------------


def _real(x, name: str) -> np.ndarray:
    """``x`` as a float array; refuse non-numbers, NaN and infinity."""
    if isinstance(x, float | int):
        # scalars are the common case in loops; numpy's checks cost microseconds
        if not math.isfinite(x):
            raise InputError(f"{name} must be finite (got NaN or infinity)")
        return np.float64(x)
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be a real number or an array of real numbers") from exc
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite (got NaN or infinity)")
    return a


def _first_bad(a: np.ndarray, bad: np.ndarray) -> float:
    return float(np.broadcast_to(a, bad.shape)[bad].flat[0])


def _check_m(m) -> np.ndarray:
    a = _real(m, "m")
    if a.ndim == 0 and 0.0 <= a < 1.0:
        return a
    bad = (a < 0.0) | (a >= 1.0)
    if np.any(bad):
        raise InputError(
            f"elliptic parameter m must satisfy 0 <= m < 1 (got {_first_bad(a, bad)!r})"
        )
    return a


def _positive(x, name: str) -> np.ndarray:
    a = _real(x, name)
    if a.ndim == 0 and a > 0.0:
        return a
    bad = a <= 0.0
    if np.any(bad):
        raise InputError(f"{name} must be positive (got {_first_bad(a, bad)!r})")
    return a


def _out(a):
    """0-d arrays become numpy scalars; anything else is returned unchanged."""
    a = np.asarray(a)
    return a[()] if a.ndim == 0 else a


# --------------------------------------------------------------------------
# unchecked kernels (internal callers have validated their arguments)
# --------------------------------------------------------------------------


def _rd0(m):
    """``R_D(0, 1 - m, 1)``; ``K - E = (m/3) R_D(0, 1 - m, 1)`` (DLMF 19.25.1)."""
    return special.elliprd(0.0, 1.0 - m, 1.0)


def _delta(m):
    """Shortening ``1 - rho = 2 (K - E) / K`` without cancellation."""
    return (2.0 / 3.0) * m * _rd0(m) / special.ellipk(m)


def _delta_and_slope(m):
    """``1 - rho`` and ``d(1 - rho)/dm``, all terms free of cancellation at small m."""
    K = special.ellipk(m)
    rd = _rd0(m)
    k_minus_e = m * rd / 3.0
    E = K - k_minus_e
    # dK/dm = (E - (1-m)K) / (2m(1-m)) and E - (1-m)K = m (K - R_D/3); dE/dm = -R_D/6
    dK = (K - rd / 3.0) / (2.0 * (1.0 - m))
    dE = -rd / 6.0
    return 2.0 * k_minus_e / K, 2.0 * (E * dK - dE * K) / (K * K)


def _two_e_minus_k_and_slope(m):
    """``w = 2E - K = K rho`` and ``dw/dm``."""
    K = special.ellipk(m)
    rd = _rd0(m)
    w = K - (2.0 / 3.0) * m * rd
    dw = -rd / 3.0 - (K - rd / 3.0) / (2.0 * (1.0 - m))
    return w, dw


def _ends_touch() -> float:
    """The root of ``2E(m) - K(m)``, to the last bit."""
    # 2E - K is smooth and monotone near its root: Newton from 0.826 converges
    # quadratically and lands on the float nearest the root. (No scipy.optimize
    # here: importing it costs ~0.4 s on every run of the command.)
    m = 0.826
    for _ in range(8):
        w, dw = _two_e_minus_k_and_slope(m)
        m = float(m - w / dw)
    return m


#: The parameter m at which ``chord_ratio(m) == 0``: the ribbon's ends touch
#: (``M_ENDS_TOUCH`` = 0.82611476598497; the root of ``2 E(m) = K(m)``).
M_ENDS_TOUCH: float = _ends_touch()

# Starting values for the Newton solves, tabulated once. m / (1 - rho) is smooth
# and ~1 at m = 0, so interpolating it keeps the start's *relative* error small
# down to m -> 0.
_TAB_M = np.linspace(0.0, M_ENDS_TOUCH, _TAB_NODES)
_TAB_DELTA = _delta(_TAB_M)
_TAB_M_OVER_DELTA = np.ones_like(_TAB_M)
_TAB_M_OVER_DELTA[1:] = _TAB_M[1:] / _TAB_DELTA[1:]

# For h/c = q: k against t = q / (1 + q) = k / (k + 2E - K), which runs from 0 to
# 1 over [0, M_ENDS_TOUCH] and is ~2k/pi near 0, so linear interpolation is good.
_TAB_K = np.linspace(0.0, np.sqrt(M_ENDS_TOUCH), _TAB_NODES)
_TAB_T = np.empty_like(_TAB_K)
_TAB_T[0] = 0.0
_w_tab = _two_e_minus_k_and_slope(_TAB_K[1:-1] ** 2)[0]
_TAB_T[1:-1] = _TAB_K[1:-1] / (_TAB_K[1:-1] + _w_tab)
_TAB_T[-1] = 1.0
del _w_tab


def _m_from_delta(d: np.ndarray) -> np.ndarray:
    """Vectorised Newton for ``1 - rho(m) = d``, ``0 <= d < 1`` (validated)."""
    m = d * np.interp(d, _TAB_DELTA, _TAB_M_OVER_DELTA)
    for _ in range(_MAX_NEWTON):
        f, fp = _delta_and_slope(m)
        step = (f - d) / fp
        m = np.clip(m - step, 0.0, M_ENDS_TOUCH)
        # quadratic convergence: after a step this small the error is < 1 ulp
        # (step == 0 where d == 0)
        if np.all(np.abs(step) <= _NEWTON_STOP * m):
            break
    return m


def _y_from_sn_cn(m, K, t, sn, cn):
    """``y / (l/2)`` from ``sn, cn`` at ``u = K t``.

    ``y / (l/2) = (2 E(am u) - u) / K`` with
    ``F(phi) - E(phi) = (m/3) sin^3(phi) R_D(cos^2 phi, 1 - m sin^2 phi, 1)``,
    ``sin phi = sn``, ``cos phi = cn``: keeps ``s - y`` to full relative precision
    and avoids ``ellipeinc``.
    """
    return t - (2.0 / K) * (m / 3.0) * sn**3 * special.elliprd(cn * cn, 1.0 - m * sn * sn, 1.0)


def _ellipj_y_cn(m, t):
    """``y / (l/2)`` and ``cn(K t | m)`` from ``ellipj`` (any ``0 <= m < 1``)."""
    K = special.ellipk(m)
    sn, cn, _, _ = special.ellipj(K * t, m)
    return _y_from_sn_cn(m, K, t, sn, cn), cn


def _unit_shape(m, t):
    """Shape of a ribbon of length 2 at ``t = 2 s / l`` in [-1, 1], plus its frame.

    The ``ellipj`` formulation, used by the fit (which needs the frame);
    ``shape`` and ``curvature`` use ``_theta_kernel``.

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


#: Above this m the nome approaches 1, the theta series need many terms and
#: lose digits to cancellation; ``shape`` and ``curvature`` then use ``ellipj``.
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


def _theta_kernel(m, t):
    """``y / (l/2)`` and ``cn(K t | m)`` from Jacobi theta series (fast path).

    With the nome ``q = exp(-pi K(1-m) / K(m))`` (at most 0.11 for
    ``m <= M_ENDS_TOUCH``) and ``v = pi t / 2``:

    * ``cn(u) = [theta4(0) / theta2(0)] theta2(v) / theta4(v)``,
    * ``E(am u) = (E/K) u + Z(u)``, Jacobi's zeta ``Z(u) = (pi / 2K) theta4'(v) / theta4(v)``,
      so ``y / (l/2) = rho t + (pi / K^2) theta4'(v) / theta4(v)``.

    The Fourier series ``theta4(v) = 1 + 2 sum (-1)^n q^(n^2) cos 2nv`` and its
    kin converge like ``q**(n*n)`` (at most four terms reach 1e-19 up to
    ``M_ENDS_TOUCH``, five up to ``_THETA_M_MAX``). They are summed as polynomials
    in ``X = cos 2v`` (``cos 2nv = T_n(X)``, ``sin 2nv = sin 2v U_(n-1)(X)``,
    ``cos (2n+1)v = cos v V_n(X)``) so that the only trigonometric work is two
    ``sin`` calls on ``t`` alone: a batch of ribbons that share their sample
    points costs little more than one. ``m <= _THETA_M_MAX`` (validated) and
    ``t`` broadcast.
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
    y = (1.0 - _delta(m)) * t + (np.pi / (K * K)) * (dth4 / th4)
    return y, cn


def _y_cn(m, t):
    """``y / (l/2)`` and ``cn(K t | m) >= 0``, ``|t| <= 1``: theta series, or ``ellipj``
    for ``m > _THETA_M_MAX``."""
    if (m <= _THETA_M_MAX) if np.ndim(m) == 0 else np.all(m <= _THETA_M_MAX):
        return _theta_kernel(m, t)
    y, cn = _ellipj_y_cn(m, t)
    # cn(K) comes out ~1e-16, not 0 (and may round below 0 just inside): pin the ends
    return y, np.where(np.abs(t) >= 1.0, 0.0, np.maximum(cn, 0.0))


# --------------------------------------------------------------------------
# chord ratio, shortening and their inverses
# --------------------------------------------------------------------------


def chord_ratio(m):
    """Chord over length of the buckled ribbon, ``rho = c / l = 2 E(m) / K(m) - 1``.

    Parameters
    ----------
    m : array_like
        Elliptic parameter ``m = k**2``, ``0 <= m < 1``.

    Returns
    -------
    rho : ndarray or numpy float
        Dimensionless, same shape as ``m``; 1 at ``m = 0``, 0 at ``M_ENDS_TOUCH``,
        strictly decreasing.
    """
    return _out(1.0 - _delta(_check_m(m)))


def shortening(m):
    """Relative end shortening ``1 - rho = 1 - c / l = 2 (K - E) / K``.

    Computed as ``(4 m / 3) R_D(0, 1 - m, 1) / (2 K)``, so it keeps full relative
    precision as ``m -> 0`` (where ``1 - rho = m + m**2/8 + ...``).

    Parameters
    ----------
    m : array_like
        Elliptic parameter ``m = k**2``, ``0 <= m < 1``.

    Returns
    -------
    delta : ndarray or numpy float
        Dimensionless, same shape as ``m``.
    """
    return _out(_delta(_check_m(m)))


def m_from_shortening(delta):
    """Elliptic parameter of a ribbon shortened by ``delta = 1 - c / l``.

    Vectorised Newton iteration from a tabulated start; accurate to a few ulp
    relative for any ``delta`` from 1e-300 up to just below 1.

    Parameters
    ----------
    delta : array_like
        Relative shortening, ``0 <= delta < 1`` (``delta = 1`` would be ``c = 0``).

    Returns
    -------
    m : ndarray or numpy float
        Same shape as ``delta``, in ``[0, M_ENDS_TOUCH)``.

    Raises
    ------
    InputError
        If ``delta`` is outside ``[0, 1)`` or not finite.
    """
    d = _real(delta, "shortening")
    bad = (d < 0.0) | (d >= 1.0)
    if np.any(bad):
        raise InputError(
            f"shortening 1 - c/l must satisfy 0 <= delta < 1 (got {_first_bad(d, bad)!r})"
        )
    return _out(_m_from_delta(d))


def m_from_chord_ratio(rho):
    """Elliptic parameter of a ribbon whose ends are ``rho * l`` apart.

    The inverse of :func:`chord_ratio`, solved on ``1 - rho`` (exact in floating
    point for ``rho >= 0.5``) so that ``m`` keeps full relative precision as
    ``rho -> 1``.

    Parameters
    ----------
    rho : array_like
        Chord ratio ``c / l``, ``0 < rho <= 1``; ``rho = 1`` gives ``m = 0``
        (unbuckled).

    Returns
    -------
    m : ndarray or numpy float
        Same shape as ``rho``, in ``[0, M_ENDS_TOUCH)``.

    Raises
    ------
    InputError
        If ``rho`` is outside ``(0, 1]`` or not finite.
    """
    r = _real(rho, "chord ratio")
    bad = (r <= 0.0) | (r > 1.0)
    if np.any(bad):
        raise InputError(f"chord ratio c/l must satisfy 0 < c/l <= 1 (got {_first_bad(r, bad)!r})")
    return _out(_m_from_delta(1.0 - r))


# --------------------------------------------------------------------------
# apex-to-chord ratio
# --------------------------------------------------------------------------


def apex_to_chord(m):
    """Apex height over chord, ``h / c = k / (2 E - K)``.

    Increasing in ``m``: ``~2 k / pi`` near 0, 1/2 at ``m ~= 0.3248``, unbounded
    as ``m -> M_ENDS_TOUCH`` (the chord vanishes).

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < M_ENDS_TOUCH``.

    Returns
    -------
    q : ndarray or numpy float
        Dimensionless, same shape as ``m``.
    """
    a = _real(m, "m")
    bad = (a < 0.0) | (a >= M_ENDS_TOUCH)
    if np.any(bad):
        raise InputError(
            f"m must satisfy 0 <= m < M_ENDS_TOUCH = {M_ENDS_TOUCH:.9f} for a finite "
            f"apex-to-chord ratio (got {_first_bad(a, bad)!r})"
        )
    w = _two_e_minus_k_and_slope(a)[0]
    if np.any(w <= 0.0):
        raise InputError("m is so close to M_ENDS_TOUCH that the chord vanishes")
    return _out(np.sqrt(a) / w)


def m_from_apex_to_chord(q):
    """Elliptic parameter of the elastica with apex-to-chord ratio ``q = h / c``.

    Vectorised Newton iteration in ``k`` on ``k / q - (2E - K) = 0`` (a form that
    stays well scaled for ``q -> 0`` and ``q -> inf``) from a tabulated start.

    Parameters
    ----------
    q : array_like
        ``h / c > 0``, finite. Every positive ratio is reachable: ``q -> 0`` is a
        flat ribbon, ``q -> inf`` ends that touch.

    Returns
    -------
    m : ndarray or numpy float
        Same shape as ``q``, in ``[0, M_ENDS_TOUCH]`` (``m ~= (pi q / 2)**2``
        for small ``q`` underflows to 0 below ``q ~ 1e-154``). ``q = 0.5``
        gives ``m ~= 0.3248``.

    Raises
    ------
    InputError
        If ``q <= 0`` or not finite.
    """
    qa = _real(q, "apex-to-chord ratio")
    bad = qa <= 0.0
    if np.any(bad):
        raise InputError(f"apex-to-chord ratio h/c must be positive (got {_first_bad(qa, bad)!r})")
    inv_q = 1.0 / qa
    k = np.interp(qa / (1.0 + qa), _TAB_T, _TAB_K)
    k_max = np.sqrt(M_ENDS_TOUCH)
    for _ in range(_MAX_NEWTON):
        w, dw = _two_e_minus_k_and_slope(k * k)
        # d/dk [k/q - w(k^2)] = 1/q - 2 k w'(m) > 0 since w' < 0: Newton is safe
        step = (k * inv_q - w) / (inv_q - 2.0 * k * dw)
        k = np.clip(k - step, 0.0, k_max)
        if np.all(np.abs(step) <= _NEWTON_STOP * k):
            break
    return _out(k * k)


# --------------------------------------------------------------------------
# geometry
# --------------------------------------------------------------------------


def end_angle(m):
    """Tangent angle at the pinned ends, ``alpha_e = 2 arcsin(sqrt(m))`` (radians).

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.

    Returns
    -------
    alpha_e : ndarray or numpy float
        Radians, same shape as ``m``; ``alpha_e = pi/2`` at ``m = 1/2``.
    """
    return _out(2.0 * np.arcsin(np.sqrt(_check_m(m))))


def wavenumber(m, length):
    """``lambda = 2 K(m) / l = sqrt(P / B)``, in 1/mm.

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive. Broadcast with ``m``.

    Returns
    -------
    lam : ndarray or numpy float
        1/mm, broadcast shape.
    """
    return _out(2.0 * special.ellipk(_check_m(m)) / _positive(length, "length"))


def apex_height(m, length):
    """Apex deflection ``h = z(0) = k l / K(m)`` (mm).

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive. Broadcast with ``m``.

    Returns
    -------
    h : ndarray or numpy float
        mm, broadcast shape.
    """
    a = _check_m(m)
    return _out(np.sqrt(a) * _positive(length, "length") / special.ellipk(a))


def _arc(m, length, s):
    """Validated ``(m, l, t = 2 s / l)`` with ``|t| <= 1`` (not broadcast)."""
    a = _check_m(m)
    ell = _positive(length, "length")
    t = (2.0 * _real(s, "s")) / ell
    t_abs = np.abs(t)
    if np.any(t_abs > 1.0):
        bad = t_abs > 1.0 + _S_SLACK
        if np.any(bad):
            raise InputError(
                "arc length s must lie in [-l/2, l/2] (measured from the apex); "
                f"got s/l = {_first_bad(t, bad) / 2.0!r}"
            )
        t = np.clip(t, -1.0, 1.0)
    return a, ell, t


def shape(m, length, s):
    """Cross-section ``(y(s), z(s))`` of the buckled ribbon (mm).

    ``y(s) = (2/lambda) E(am(lambda s | m) | m) - s`` runs along the chord with
    ``y(±l/2) = ±c/2``; ``z(s) = (2k/lambda) cn(lambda s | m)`` is the
    deflection, ``z(0) = h`` and ``z(±l/2) = 0``.

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive.
    s : array_like
        Arc length from the apex (mm), ``-l/2 <= s <= l/2``. ``m``, ``length``
        and ``s`` broadcast together.

    Returns
    -------
    y, z : ndarray or numpy float
        mm, broadcast shape.
    """
    a, ell, t = _arc(m, length, s)
    y, cn = _y_cn(a, t)
    return _out((0.5 * ell) * y), _out((ell * np.sqrt(a) / special.ellipk(a)) * cn)


def curvature(m, length, s):
    """Bending curvature ``kappa(s) = 2 k lambda cn(lambda s | m)`` (1/mm).

    Positive everywhere on the ribbon (the ribbon bends towards -z away from the
    apex), maximal at the apex, zero at the pinned ends.

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive.
    s : array_like
        Arc length from the apex (mm), ``-l/2 <= s <= l/2``; broadcast.

    Returns
    -------
    kappa : ndarray or numpy float
        1/mm, broadcast shape.
    """
    a, ell, t = _arc(m, length, s)
    cn = _y_cn(a, t)[1]
    return _out((4.0 * np.sqrt(a) * special.ellipk(a) / ell) * cn)


def max_curvature(m, length):
    """Apex curvature ``kappa_max = 4 k K(m) / l`` (1/mm).

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive; broadcast with ``m``.

    Returns
    -------
    kappa_max : ndarray or numpy float
        1/mm, broadcast shape.
    """
    a = _check_m(m)
    return _out(4.0 * np.sqrt(a) * special.ellipk(a) / _positive(length, "length"))


def peak_bending_strain(m, length, thickness):
    """Largest surface strain of the bent ribbon, ``t * kappa_max / 2``.

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive.
    thickness : array_like
        Sheet thickness ``t`` (mm), positive; all three broadcast.

    Returns
    -------
    strain : ndarray or numpy float
        Dimensionless (0.004 is 0.4 %), broadcast shape.
    """
    a = _check_m(m)
    kmax = 4.0 * np.sqrt(a) * special.ellipk(a) / _positive(length, "length")
    return _out(0.5 * _positive(thickness, "thickness") * kmax)


# --------------------------------------------------------------------------
# mechanics
# --------------------------------------------------------------------------


def bending_stiffness(youngs_modulus, poisson, thickness, width):
    """Out-of-plane bending stiffness of a ribbon, ``B = E t^3 w / (12 (1 - nu^2))``.

    Parameters
    ----------
    youngs_modulus : array_like
        Young's modulus ``E`` (MPa = N/mm^2), positive.
    poisson : array_like
        Poisson's ratio ``nu``, ``-1 < nu < 0.5``.
    thickness : array_like
        Sheet thickness ``t`` (mm), positive.
    width : array_like
        Ribbon width ``w`` (mm), positive. All four broadcast.

    Returns
    -------
    B : ndarray or numpy float
        N*mm^2, broadcast shape.
    """
    e = _positive(youngs_modulus, "Young's modulus")
    nu = _real(poisson, "Poisson's ratio")
    bad = (nu <= -1.0) | (nu >= 0.5)
    if np.any(bad):
        raise InputError(
            f"Poisson's ratio must satisfy -1 < nu < 0.5 (got {_first_bad(nu, bad)!r})"
        )
    t = _positive(thickness, "thickness")
    w = _positive(width, "width")
    return _out(e * t**3 * w / (12.0 * (1.0 - nu * nu)))


def _energy(m, ell, b):
    K = special.ellipk(m)
    # E - (1 - m) K = m (K - R_D/3): no cancellation as m -> 0
    return 8.0 * b * K * m * (K - _rd0(m) / 3.0) / ell


def _end_load(m, ell, b):
    K = special.ellipk(m)
    return 4.0 * K * K * b / (ell * ell)


def energy(m, length, B):
    """Bending energy ``U = (B/2) int kappa^2 ds = 8 B K (E - (1 - m) K) / l`` (N*mm).

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive.
    B : array_like
        Bending stiffness (N*mm^2), positive; all three broadcast.

    Returns
    -------
    U : ndarray or numpy float
        N*mm, broadcast shape; ``~ pi^2 B m / l`` as ``m -> 0`` (the Euler load
        times the shortening ``l (1 - rho) ~ l m``).
    """
    return _out(_energy(_check_m(m), _positive(length, "length"), _positive(B, "B")))


def end_load(m, length, B):
    """Compressive end load ``P = B lambda^2 = 4 K^2 B / l^2`` (N).

    Equals ``-dU/dc`` along the elastica family and tends to the Euler load
    ``pi^2 B / l^2`` as ``m -> 0``.

    Parameters
    ----------
    m : array_like
        Elliptic parameter, ``0 <= m < 1``.
    length : array_like
        Ribbon length ``l`` (mm), positive.
    B : array_like
        Bending stiffness (N*mm^2), positive; all three broadcast.

    Returns
    -------
    P : ndarray or numpy float
        N, broadcast shape.
    """
    return _out(_end_load(_check_m(m), _positive(length, "length"), _positive(B, "B")))


def energy_from_chord(chord, length, B):
    """Bending energy and its chord derivative for ribbons with ends ``chord`` apart.

    For ``chord < length`` the ribbon is a buckled elastica with
    ``m = m_from_chord_ratio(chord / length)``, energy :func:`energy` and
    ``dU/dc = -P`` (:func:`end_load`). For ``chord >= length`` the inextensible
    ribbon is straight (taut): ``U = 0`` and ``dU/dc = 0``.

    Parameters
    ----------
    chord : array_like
        End-to-end distance ``c`` (mm), positive.
    length : array_like
        Ribbon length ``l`` (mm), positive.
    B : array_like
        Bending stiffness (N*mm^2), positive. All three broadcast.

    Returns
    -------
    U : ndarray or numpy float
        N*mm, broadcast shape.
    dU_dchord : ndarray or numpy float
        N, broadcast shape; ``<= 0``.
    """
    c = _positive(chord, "chord")
    ell = _positive(length, "length")
    b = _positive(B, "B")
    # taut ribbons (c >= l) get d = 0, hence m = 0, and are zeroed below; this
    # keeps the whole computation elementwise and free of fancy indexing
    d = np.maximum(1.0 - c / ell, 0.0)
    m = _m_from_delta(d)
    K = special.ellipk(m)
    kk_b = K * K * b
    # E - (1 - m) K = K (m - d/2) with d = 1 - rho known exactly: saves an R_D
    u = 8.0 * kk_b * (m - 0.5 * d) / ell
    du = np.where(d > 0.0, -4.0 * kk_b / (ell * ell), 0.0)
    return _out(u), _out(du)


# --------------------------------------------------------------------------
# fitting a measured cross-section
# --------------------------------------------------------------------------


@dataclass(frozen=True)
class GeodesicFit:
    """Best-fit elastica to a sampled ribbon cross-section.

    Attributes
    ----------
    m : float
        Elliptic parameter ``k**2``.
    chord : float
        End-to-end distance ``c`` (mm).
    length : float
        Arc length ``l`` of the fitted ribbon (mm).
    apex_height : float
        ``h`` (mm).
    apex_to_chord : float
        ``h / c``.
    centre_y : float
        y of the chord's midpoint (mm); the fitted curve is
        ``(centre_y + y(s), z(s))``.
    residual_rms, residual_max : float
        RMS and largest orthogonal distance from the points to the fitted curve
        (mm).
    n_points : int
        Number of points fitted.
    """

    m: float
    chord: float
    length: float
    apex_height: float
    apex_to_chord: float
    centre_y: float
    residual_rms: float
    residual_max: float
    n_points: int


#: Samples of the trial curve that start each foot-point search.
_FIT_GRID = 401
#: Rows of the point-to-sample distance matrix formed at once (bounds memory).
_FIT_CHUNK = 4096


def _foot_points(k, ell, yc, py, pz):
    """Nearest point of the ribbon ``(yc + y(s), z(s))``, ``|s| <= l/2``, to each point.

    Returns ``t = 2 s / l`` of the foot points, the offsets
    ``(dy, dz) = point - curve`` and the unit normal ``(ny, nz)`` there.
    """
    m = k * k
    half = 0.5 * ell
    # global start: nearest of a dense sample, so that the other branch of an
    # overhanging curve cannot capture a point
    tg = np.linspace(-1.0, 1.0, _FIT_GRID)
    yg, zg, _, _, _ = _unit_shape(m, tg)
    yg = yc + half * yg
    zg = half * zg
    t = np.empty(py.shape)
    for i in range(0, py.size, _FIT_CHUNK):
        sl = slice(i, i + _FIT_CHUNK)
        d2 = (py[sl, None] - yg) ** 2 + (pz[sl, None] - zg) ** 2
        t[sl] = tg[np.argmin(d2, axis=1)]
    for _ in range(40):
        y, z, ty, tz, kap = _unit_shape(m, t)
        dy = py - (yc + half * y)
        dz = pz - half * z
        along = dy * ty + dz * tz
        normal = -dy * tz + dz * ty
        # Newton on |P - C(s)|^2 / 2, whose second derivative is 1 + kappa (P - C).N;
        # the floor keeps a step downhill if a start lies beyond a centre of curvature
        curv = np.maximum(1.0 + (kap / half) * normal, 0.1)
        t_new = np.clip(t + (along / curv) / half, -1.0, 1.0)
        done = np.max(np.abs(t_new - t)) <= 1e-15
        t = t_new
        if done:
            break
    y, z, ty, tz, _ = _unit_shape(m, t)
    dy = py - (yc + half * y)
    dz = pz - half * z
    return t, dy, dz, -tz, ty


def _signed_distance(t, dy, dz, ny, nz):
    """Signed distance to the ribbon and the unit vector ``e`` with ``r = e.(P - C)``.

    At interior foot points ``P - C`` is normal to the curve and ``e`` is the
    normal; past an end the nearest point is the end itself and ``e`` points at it.
    """
    r_n = dy * ny + dz * nz
    dist = np.hypot(dy, dz)
    sign = np.where(r_n < 0.0, -1.0, 1.0)
    at_end = (np.abs(t) >= 1.0) & (dist > 0.0)
    safe = np.where(dist > 0.0, dist, 1.0)
    ey = np.where(at_end, sign * dy / safe, ny)
    ez = np.where(at_end, sign * dz / safe, nz)
    return np.where(at_end, sign * dist, r_n), ey, ez


def fit_geodesic(points) -> GeodesicFit:
    """Least-squares elastica through a sampled ribbon cross-section.

    Fits the elliptic parameter, the size and the centre offset in y of the
    closed-form curve ``(centre_y + y(s), z(s))`` (ends on ``z = 0``) by
    minimising the sum of squared *orthogonal* distances from the points to the
    curve (``scipy.optimize.least_squares``; foot points are found by a
    vectorised Newton search, so the overhanging shapes of ``m > 0.5`` are
    handled). The start comes from the data's apex-to-chord ratio.

    Parameters
    ----------
    points : array_like, shape (n, 2)
        ``(Y, Z)`` in mm, ordered along the ribbon from one end to the other,
        ``n >= 5``. Both end points lie near ``z = 0`` (the sheet plane) and the
        points in between have ``z >= 0``.

    Returns
    -------
    GeodesicFit
        Fitted parameters (lengths mm) and the RMS / largest orthogonal residual.

    Raises
    ------
    InputError
        If ``points`` is not an (n, 2) array of finite numbers with ``n >= 5``,
        its end points coincide, or no point lies above the sheet plane.
    """
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError("geodesic points must be an (n, 2) array of numbers (Y, Z)") from exc
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"geodesic points must have shape (n, 2), got {pts.shape}")
    n = pts.shape[0]
    if n < 5:
        raise InputError(f"need at least 5 points to fit a geodesic, got {n}")
    if not np.all(np.isfinite(pts)):
        raise InputError("geodesic points must be finite (got NaN or infinity)")
    py = np.ascontiguousarray(pts[:, 0])
    pz = np.ascontiguousarray(pts[:, 1])
    c0 = float(np.hypot(py[-1] - py[0], pz[-1] - pz[0]))
    h0 = float(np.max(pz) - 0.5 * (pz[0] + pz[-1]))
    size = float(np.max(np.hypot(py - py[0], pz - pz[0])))
    if c0 <= 1e-9 * size or size == 0.0:
        raise InputError("the end points of the geodesic coincide: cannot tell its chord")
    if h0 <= 1e-12 * c0:
        raise InputError("no geodesic point lies above the sheet plane z = 0: nothing buckled")

    k_hi = float(np.sqrt(M_ENDS_TOUCH))
    m0 = float(m_from_apex_to_chord(h0 / c0))
    k0 = float(np.clip(np.sqrt(m0), 1e-6, k_hi * (1.0 - 1e-6)))
    l0 = c0 / float(1.0 - _delta(k0 * k0))
    x0 = np.array([k0, l0, 0.5 * (py[0] + py[-1])])
    cache: dict[tuple, tuple] = {}

    def residuals_and_frame(x):
        key = tuple(x)
        if key not in cache:
            cache.clear()
            k, ell, yc = x
            t, dy, dz, ny, nz = _foot_points(k, ell, yc, py, pz)
            r, ey, ez = _signed_distance(t, dy, dz, ny, nz)
            cache[key] = (r, ey, ez, t)
        return cache[key]

    def fun(x):
        return residuals_and_frame(x)[0]

    def jac(x):
        # envelope theorem: at the foot point dr/dp = -e . dC/dp with the curve
        # parameter t held fixed
        k, ell, yc = x
        _, ey, ez, t = residuals_and_frame(x)
        half = 0.5 * ell
        y, z, _, _, _ = _unit_shape(k * k, t)
        hk = 1e-6 * max(k, 1e-3)
        yp, zp, _, _, _ = _unit_shape((k + hk) ** 2, t)
        ym, zm, _, _, _ = _unit_shape((k - hk) ** 2, t)
        dyk = half * (yp - ym) / (2.0 * hk)
        dzk = half * (zp - zm) / (2.0 * hk)
        out = np.empty((t.size, 3))
        out[:, 0] = -(ey * dyk + ez * dzk)
        out[:, 1] = -(ey * 0.5 * y + ez * 0.5 * z)
        out[:, 2] = -ey
        return out

    from scipy import optimize  # lazily: only fits need it

    sol = optimize.least_squares(
        fun,
        x0,
        jac=jac,
        bounds=([0.0, 0.0, -np.inf], [k_hi, np.inf, np.inf]),
        method="trf",
        x_scale=np.array([1.0, l0, l0]),
        ftol=1e-15,
        xtol=1e-15,
        gtol=1e-15,
        max_nfev=200,
    )
    k, ell, yc = (float(v) for v in sol.x)
    if not np.all(np.isfinite(sol.x)) or ell <= 0.0:
        raise InputError("the geodesic points cannot be fitted by an elastica")
    m = k * k
    t, dy, dz, ny, nz = _foot_points(k, ell, yc, py, pz)
    dist = np.hypot(dy, dz)
    chord = max(ell * float(1.0 - _delta(m)), 0.0)  # rounding at the k bound (ends touch)
    h = k * ell / float(special.ellipk(m))
    return GeodesicFit(
        m=m,
        chord=chord,
        length=ell,
        apex_height=h,
        apex_to_chord=h / chord if chord > 0.0 else float("inf"),
        centre_y=yc,
        residual_rms=float(np.sqrt(np.mean(dist * dist))),
        residual_max=float(np.max(dist)),
        n_points=int(n),
    )
