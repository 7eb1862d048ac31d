"""Closed-form pinned–pinned Euler elastica of one discrete ribbon: its shape and inverses.

A discrete ribbon of length ``l`` whose ends are pinned a chord ``c`` apart
(``0 < c <= l``) buckles out of plane into the first mode of the Euler elastica.
Everything about that shape is closed-form in Jacobi elliptic functions; this
module evaluates it (chord ratio, apex height, end angle, the cross-section
``(y(s), z(s))``, curvature) and inverts it (``m`` from a chord ratio, a
shortening or an apex-to-chord ratio). The ribbon's bending energy and end load
are in :mod:`kirigami_cli.mechanics.ribbon_energy`, the fit of the elastica to a
measured cross-section in :mod:`kirigami_cli.mechanics.geodesic_fit`, and the
special-function kernels all of them evaluate in
:mod:`kirigami_cli.mechanics.elliptic`.

Conventions
-----------
* Elliptic functions use scipy's **parameter** ``m = k**2`` (``k`` is the
  modulus): ``K(m) = scipy.special.ellipk(m)``, ``E(m) = scipy.special.ellipe(m)``,
  ``sn, cn, dn = scipy.special.ellipj(u, m)``. ``k = sin(alpha_e / 2)`` where
  ``alpha_e`` is the tangent angle at the pinned ends.
* Lengths in mm, angles in radians, curvatures in 1/mm.
* Arc length ``s`` runs over ``[-l/2, l/2]`` and is measured from the apex.
  ``y`` is the coordinate along the chord (``y(±l/2) = ±c/2``), ``z`` the
  out-of-plane deflection (``z(0) = h``, the apex, and ``z(±l/2) = 0``).
* The physically meaningful range is ``0 <= m <= M_ENDS_TOUCH`` (~0.826115),
  where the chord shrinks from ``l`` to 0. The forward formulas are valid for
  ``0 <= m < 1`` (beyond ``M_ENDS_TOUCH`` the ends have crossed, ``c < 0``) and
  accept that range.
* Every function takes numpy arrays and broadcasts its arguments; a scalar in
  gives a numpy float out. Arguments out of range or not finite raise
  ``ValueError`` (:mod:`kirigami_cli.mechanics.arguments`): a bug of the caller,
  since user input is validated where it enters. No function returns NaN.

Formulas (``lambda = 2 K / l``, ``rho = c / l``)::

    rho   = 2 E/K - 1 = 1 - 2 (K - E)/K,   K - E = (m/3) R_D(0, 1 - m, 1)
    y(s)  = (2/lambda) E(am(lambda s)) - s = (l/2) [rho (2s/l) + 2 Z(lambda s) / K]
    z(s)  = (2 k / lambda) cn(lambda s),   h = k l / K,   h/c = k / (2E - K)
    kappa = 2 k lambda cn(lambda s)

See :mod:`kirigami_cli.mechanics.elliptic` for how they are evaluated without
cancellation (Carlson's ``R_D``, Jacobi theta series, no ``ellipeinc``).
"""

from __future__ import annotations

import numpy as np
from scipy import special

from kirigami_cli.mechanics import elliptic
from kirigami_cli.mechanics.arguments import Real, as_output, check_m, first_bad, positive, real

__all__ = [
    "M_ENDS_TOUCH",
    "apex_height",
    "apex_to_chord",
    "chord_ratio",
    "curvature",
    "end_angle",
    "m_from_apex_to_chord",
    "m_from_chord_ratio",
    "m_from_shortening",
    "max_curvature",
    "peak_bending_strain",
    "shape",
    "shortening",
    "wavenumber",
]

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
# the ends-touching limit and the tables that start the Newton solves
# --------------------------------------------------------------------------


def _ends_touch() -> float:
    """The root of ``2E(m) - K(m)``, to the last bit."""
    # 2E - K is smooth and monotone near its root: Newton from 0.826 converges
    # quadratically and lands on the float nearest the root. (No scipy.optimize
    # here: importing it costs ~0.4 s on every run of the command.)
    m = 0.826
    for _ in range(8):
        w, dw = elliptic.two_e_minus_k_and_slope(m)
        m = float(m - w / dw)
    return m


#: The parameter m at which ``chord_ratio(m) == 0``: the ribbon's ends touch
#: (``M_ENDS_TOUCH`` = 0.82611476598497; the root of ``2 E(m) = K(m)``).
M_ENDS_TOUCH: float = _ends_touch()

# Starting values for the Newton solves, tabulated once. m / (1 - rho) is smooth
# and ~1 at m = 0, so interpolating it keeps the start's *relative* error small
# down to m -> 0.
_TAB_M = np.linspace(0.0, M_ENDS_TOUCH, _TAB_NODES)
_TAB_DELTA = elliptic.delta(_TAB_M)
_TAB_M_OVER_DELTA = np.ones_like(_TAB_M)
_TAB_M_OVER_DELTA[1:] = _TAB_M[1:] / _TAB_DELTA[1:]

# For h/c = q: k against t = q / (1 + q) = k / (k + 2E - K), which runs from 0 to
# 1 over [0, M_ENDS_TOUCH] and is ~2k/pi near 0, so linear interpolation is good.
_TAB_K = np.linspace(0.0, np.sqrt(M_ENDS_TOUCH), _TAB_NODES)
_TAB_T = np.empty_like(_TAB_K)
_TAB_T[0] = 0.0
_w_tab = elliptic.two_e_minus_k_and_slope(_TAB_K[1:-1] ** 2)[0]
_TAB_T[1:-1] = _TAB_K[1:-1] / (_TAB_K[1:-1] + _w_tab)
_TAB_T[-1] = 1.0
del _w_tab


def _m_from_delta(d: Real) -> Real:
    """Vectorised Newton for ``1 - rho(m) = d``, ``0 <= d < 1`` (checked by the caller)."""
    m = d * np.interp(d, _TAB_DELTA, _TAB_M_OVER_DELTA)
    for _ in range(_MAX_NEWTON):
        f, fp = elliptic.delta_and_slope(m)
        step = (f - d) / fp
        m = np.clip(m - step, 0.0, M_ENDS_TOUCH)
        # quadratic convergence: after a step this small the error is < 1 ulp
        # (step == 0 where d == 0)
        if np.all(np.abs(step) <= _NEWTON_STOP * m):
            break
    return m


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
    return as_output(1.0 - elliptic.delta(check_m(m)))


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
    return as_output(elliptic.delta(check_m(m)))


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
    ValueError
        If ``delta`` is outside ``[0, 1)`` or not finite.
    """
    d = real(delta, "shortening")
    bad = (d < 0.0) | (d >= 1.0)
    if np.any(bad):
        raise ValueError(
            f"shortening 1 - c/l must satisfy 0 <= delta < 1 (got {first_bad(d, bad)!r})"
        )
    return as_output(_m_from_delta(d))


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
    ValueError
        If ``rho`` is outside ``(0, 1]`` or not finite.
    """
    r = real(rho, "chord ratio")
    bad = (r <= 0.0) | (r > 1.0)
    if np.any(bad):
        raise ValueError(f"chord ratio c/l must satisfy 0 < c/l <= 1 (got {first_bad(r, bad)!r})")
    return as_output(_m_from_delta(1.0 - r))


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
    a = real(m, "m")
    bad = (a < 0.0) | (a >= M_ENDS_TOUCH)
    if np.any(bad):
        raise ValueError(
            f"m must satisfy 0 <= m < M_ENDS_TOUCH = {M_ENDS_TOUCH:.9f} for a finite "
            f"apex-to-chord ratio (got {first_bad(a, bad)!r})"
        )
    w = elliptic.two_e_minus_k_and_slope(a)[0]
    if np.any(w <= 0.0):
        raise ValueError("m is so close to M_ENDS_TOUCH that the chord vanishes")
    return as_output(np.sqrt(a) / w)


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
    ValueError
        If ``q <= 0`` or not finite.
    """
    qa = real(q, "apex-to-chord ratio")
    bad = qa <= 0.0
    if np.any(bad):
        raise ValueError(f"apex-to-chord ratio h/c must be positive (got {first_bad(qa, bad)!r})")
    inv_q = 1.0 / qa
    k = np.interp(qa / (1.0 + qa), _TAB_T, _TAB_K)
    k_max = np.sqrt(M_ENDS_TOUCH)
    for _ in range(_MAX_NEWTON):
        w, dw = elliptic.two_e_minus_k_and_slope(k * k)
        # d/dk [k/q - w(k^2)] = 1/q - 2 k w'(m) > 0 since w' < 0: Newton is safe
        step = (k * inv_q - w) / (inv_q - 2.0 * k * dw)
        k = np.clip(k - step, 0.0, k_max)
        if np.all(np.abs(step) <= _NEWTON_STOP * k):
            break
    return as_output(k * k)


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
    return as_output(2.0 * np.arcsin(np.sqrt(check_m(m))))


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
    return as_output(2.0 * special.ellipk(check_m(m)) / positive(length, "length"))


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
    a = check_m(m)
    return as_output(np.sqrt(a) * positive(length, "length") / special.ellipk(a))


def _arc(m, length, s):
    """Validated ``(m, l, t = 2 s / l)`` with ``|t| <= 1`` (not broadcast)."""
    a = check_m(m)
    ell = positive(length, "length")
    t = (2.0 * real(s, "s")) / ell
    t_abs = np.abs(t)
    if np.any(t_abs > 1.0):
        bad = t_abs > 1.0 + _S_SLACK
        if np.any(bad):
            raise ValueError(
                "arc length s must lie in [-l/2, l/2] (measured from the apex); "
                f"got s/l = {first_bad(t, bad) / 2.0!r}"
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
    y, cn = elliptic.y_cn(a, t)
    return as_output((0.5 * ell) * y), as_output((ell * np.sqrt(a) / special.ellipk(a)) * cn)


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
    cn = elliptic.y_cn(a, t)[1]
    return as_output((4.0 * np.sqrt(a) * special.ellipk(a) / ell) * cn)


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
    a = check_m(m)
    return as_output(4.0 * np.sqrt(a) * special.ellipk(a) / positive(length, "length"))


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
    a = check_m(m)
    kmax = 4.0 * np.sqrt(a) * special.ellipk(a) / positive(length, "length")
    return as_output(0.5 * positive(thickness, "thickness") * kmax)
