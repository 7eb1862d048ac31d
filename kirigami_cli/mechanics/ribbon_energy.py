"""Bending stiffness, bending energy and end load of a buckled ribbon.

The ribbon is the closed-form elastica of :mod:`kirigami_cli.mechanics.elastica`;
its energy and end load are closed-form too, and :func:`energy_from_chord` gives
both as functions of the chord alone, which is what the energy model of the
stretched sheet (:mod:`kirigami_cli.mechanics.equilibrium`) minimises.

Units: lengths mm, Young's modulus MPa (N/mm^2), bending stiffness ``B`` in
N*mm^2, energies N*mm, end loads N. Arguments are numpy arrays and broadcast; a
scalar in gives a numpy float out. Arguments out of range raise ``ValueError``
(a bug of the caller: user input is validated where it enters).

Formulas (``m`` the elliptic parameter, ``K = K(m)``, ``E = E(m)``)::

    B = E_Y t^3 w / (12 (1 - nu^2))
    U = (B/2) int kappa^2 ds = 8 B K (E - (1 - m) K) / l,   E - (1 - m) K = m (K - R_D/3)
    P = B lambda^2 = 4 K^2 B / l^2 = -dU/dc
"""

from __future__ import annotations

import numpy as np
from scipy import special

from kirigami_cli.mechanics import elastica, elliptic
from kirigami_cli.mechanics.arguments import as_output, check_m, first_bad, positive, real

__all__ = ["bending_stiffness", "end_load", "energy", "energy_from_chord"]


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
    e = positive(youngs_modulus, "Young's modulus")
    nu = real(poisson, "Poisson's ratio")
    bad = (nu <= -1.0) | (nu >= 0.5)
    if np.any(bad):
        raise ValueError(f"Poisson's ratio must satisfy -1 < nu < 0.5 (got {first_bad(nu, bad)!r})")
    t = positive(thickness, "thickness")
    w = positive(width, "width")
    return as_output(e * t**3 * w / (12.0 * (1.0 - nu * nu)))


def _energy(m, ell, b):
    K = special.ellipk(m)
    # E - (1 - m) K = m (K - R_D/3): no cancellation as m -> 0
    return 8.0 * b * K * m * (K - elliptic.rd0(m) / 3.0) / ell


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
    return as_output(_energy(check_m(m), positive(length, "length"), positive(B, "B")))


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
    return as_output(_end_load(check_m(m), positive(length, "length"), positive(B, "B")))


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
    c = positive(chord, "chord")
    ell = positive(length, "length")
    b = positive(B, "B")
    # taut ribbons (c >= l) get d = 0, hence m = 0, and are zeroed below; this
    # keeps the whole computation elementwise and free of fancy indexing
    d = np.maximum(1.0 - c / ell, 0.0)
    m = elastica.m_from_shortening(d)
    K = special.ellipk(m)
    kk_b = K * K * b
    # E - (1 - m) K = K (m - d/2) with d = 1 - rho known exactly: saves an R_D
    u = 8.0 * kk_b * (m - 0.5 * d) / ell
    du = np.where(d > 0.0, -4.0 * kk_b / (ell * ell), 0.0)
    return as_output(u), as_output(du)
