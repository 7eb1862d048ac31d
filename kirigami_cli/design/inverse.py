"""Inverse design: map a target's curves to the flat precursor outline (paper Eq. 8).

The affine isometric mapping of Hong et al. is ``x^P = eta_x x``, ``y^P = eta_y y``:

* ribbons are inextensible and all share the representative geodesic's elastica
  shape, so each ribbon's precursor length over its target chord is
  ``eta_y = l / c = 1 / rho(m)``;
* the boundary ribbon is inextensible, so ``eta_x`` solves
  ``length(Gamma^P) = length(Gamma)``;
* stretching the precursor back to the target's grip distance needs
  ``eps_re = 1 / eta_x - 1``.

The derivation is written out in ``docs/mapping.md``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kirigami_cli.design.target import Target
from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.curves import polyline_length
from kirigami_cli.geometry.outline import close_upper_half
from kirigami_cli.mechanics import elastica
from kirigami_cli.mechanics.geodesic_fit import GeodesicFit, fit_geodesic
from kirigami_cli.tolerances import MAX_FIT_RESIDUAL, MIN_CHORD_RATIO, ROOT_RTOL


@dataclass(frozen=True)
class Mapping:
    """Result of mapping a target to its precursor.

    Attributes
    ----------
    method : str
        ``"affine"`` (paper Eq. 8).
    eta_x, eta_y : float
        Scale factors target -> precursor along X and Y.
    eps_re : float
        Strain to apply to the precursor's grip-to-grip distance.
    m : float
        Elastica parameter (k^2) shared by every ribbon.
    apex_to_chord : float
        h/c of the ribbons' cross-section.
    geodesic_fit : GeodesicFit or None
        Fit of the representative geodesic, when it was given as a curve.
    boundary : ndarray, shape (n, 2)
        Target boundary Gamma, closed outline in X-Y, first point not repeated (mm).
    backbone : ndarray, shape (k, 2)
        Target backbone (x, z): as given, or derived from the boundary (mm).
    outline : ndarray, shape (n, 2)
        Precursor outline Gamma^P, the mapped ``boundary`` (mm).
    boundary_derived : bool
        True if Gamma was derived from the backbone and geodesic.
    """

    method: str
    eta_x: float
    eta_y: float
    eps_re: float
    m: float
    apex_to_chord: float
    geodesic_fit: GeodesicFit | None
    boundary: np.ndarray = field(repr=False)
    backbone: np.ndarray = field(repr=False)
    outline: np.ndarray = field(repr=False)
    boundary_derived: bool = False


def geodesic_shape(target: Target) -> tuple[float, float, GeodesicFit | None]:
    """Elastica parameter of the ribbons' cross-section.

    Returns
    -------
    m : float
    apex_to_chord : float
    fit : GeodesicFit or None
        The least-squares fit when the geodesic was given as a curve.
    """
    if target.apex_to_chord is not None:
        m, q, fit = float(elastica.m_from_apex_to_chord(target.apex_to_chord)), None, None
        q = float(target.apex_to_chord)
    else:
        fit = fit_geodesic(target.geodesic)
        m, q = float(fit.m), float(fit.apex_to_chord)
        if fit.residual_max > MAX_FIT_RESIDUAL * fit.chord:
            raise DesignError(
                f"the geodesic is not an elastica: the best fit misses it by up to "
                f"{fit.residual_max:.3g} mm ({100 * fit.residual_max / fit.chord:.1f} % of its "
                f"{fit.chord:.3g} mm chord, limit {100 * MAX_FIT_RESIDUAL:g} %); straight "
                "parallel ribbons can only take elastica cross-sections"
            )
    rho = float(elastica.chord_ratio(m))
    if rho < MIN_CHORD_RATIO:
        raise DesignError(
            f"a cross-section with h/c = {q:.3g} needs each ribbon's ends pulled to "
            f"{100 * rho:.1f} % of its length apart (m = {m:.4f}, the ends touch at "
            f"m = {elastica.M_ENDS_TOUCH:.4f}); below {100 * MIN_CHORD_RATIO:g} % "
            "neighbouring ribbons collide and the shape is not reachable"
        )
    return m, q, fit


def boundary_from_backbone(backbone: np.ndarray, apex_to_chord: float) -> np.ndarray:
    """Upper half of Gamma from the backbone: the ribbon at x has chord 2 y = z_B / (h/c).

    Parameters
    ----------
    backbone : ndarray, shape (n, 2)
        (x, z) in mm.
    apex_to_chord : float

    Returns
    -------
    ndarray, shape (n, 2)
        (x, y) in mm.
    """
    return np.column_stack([backbone[:, 0], backbone[:, 1] / (2.0 * apex_to_chord)])


def affine_eta_x(boundary: np.ndarray, eta_y: float, field_hint: str = "boundary") -> float:
    """Solve ``length(eta_x x, eta_y y) = length(x, y)`` for eta_x in (0, 1].

    Parameters
    ----------
    boundary : ndarray, shape (n, 2)
        The curve whose length is preserved (an open polyline, mm).
    eta_y : float
        >= 1.

    Raises
    ------
    DesignError
        If no eta_x exists: the boundary rises so steeply that scaling it by eta_y
        along Y alone already makes it longer than it was.
    """
    d = np.diff(boundary, axis=0)
    dx2, dy2 = d[:, 0] ** 2, (eta_y * d[:, 1]) ** 2
    target_length = polyline_length(boundary)

    def excess(eta_x: float) -> float:
        return float(np.sqrt(eta_x**2 * dx2 + dy2).sum() - target_length)

    if excess(0.0) >= 0.0:
        rise = float(np.abs(d[:, 1]).sum())
        raise DesignError(
            f"no eta_x exists: the {field_hint} rises {rise:.4g} mm over {target_length:.4g} mm of "
            f"length, and widening it by eta_y = {eta_y:.4g} alone already makes it longer "
            "than the inextensible boundary ribbon; use a flatter cross-section "
            "(smaller apex_to_chord) or a longer, lower shape"
        )
    if excess(1.0) <= 0.0:
        return 1.0
    # L(eta_x) is increasing and convex, so Newton from eta_x = 1 descends onto the
    # root monotonically from above; the bracket guards against round-off.
    lo, eta_x = 0.0, 1.0
    for _ in range(100):
        root = np.sqrt(eta_x**2 * dx2 + dy2)
        f = float(root.sum() - target_length)
        if f <= 0.0:
            lo = eta_x
            break
        slope = float((eta_x * dx2 / np.where(root > 0, root, 1.0)).sum())
        step = f / slope
        eta_x = max(eta_x - step, 0.5 * (lo + eta_x))
        if step <= ROOT_RTOL * eta_x:
            break
    return float(eta_x)


def affine_mapping(target: Target) -> Mapping:
    """The paper's affine isometric mapping (Eq. 8) of a target to its precursor.

    Raises
    ------
    DesignError
        If no eta_x exists or the required strain is not positive.
    """
    m, q, fit = geodesic_shape(target)
    eta_y = 1.0 / float(elastica.chord_ratio(m))
    if target.boundary is not None:
        boundary_derived = False
        if target.boundary_closed:
            ring = target.boundary[:-1]
            preserved = target.boundary
        else:
            ring = close_upper_half(target.boundary)
            preserved = target.boundary
    else:
        assert target.backbone is not None  # a Target has a backbone or a boundary
        boundary_derived = True
        preserved = boundary_from_backbone(target.backbone, q)
        ring = close_upper_half(preserved)
    if target.backbone is not None:
        backbone = target.backbone
    else:
        upper = preserved if not target.boundary_closed else _upper_envelope(ring)
        backbone = np.column_stack([upper[:, 0], 2.0 * q * upper[:, 1]])
    eta_x = affine_eta_x(preserved, eta_y)
    eps_re = 1.0 / eta_x - 1.0
    outline = ring * np.array([eta_x, eta_y])
    return Mapping(
        method="affine",
        eta_x=eta_x,
        eta_y=eta_y,
        eps_re=eps_re,
        m=m,
        apex_to_chord=q,
        geodesic_fit=fit,
        boundary=ring,
        backbone=backbone,
        outline=outline,
        boundary_derived=boundary_derived,
    )


def local_mapping(target: Target) -> Mapping:
    """Per-ribbon isometry: every piece of the boundary keeps its length.

    The ribbon at target station x keeps its own cross-section: with both a
    backbone and a boundary, its apex-to-chord ratio is ``z_B(x) / (2 y(x))``
    (its own m); otherwise all share the geodesic's. Its flat length fixes
    ``Y(x) = y(x) / rho(m(x))``, and the inextensible boundary then fixes X through
    ``dX^2 + dY^2 = dx^2 + dy^2``. That needs ``|dY| <= sqrt(dx^2 + dy^2)``, i.e.
    ``|dy/dx| <= 1 / sqrt(eta_y^2 - 1)`` for a uniform ``eta_y``: it fails where the
    boundary is steep, as at a round end.

    Raises
    ------
    DesignError
        Naming the x range where the isometry does not exist, or if the target's
        boundary is a closed curve (the isometry is built on the upper half).
    """
    m, q, fit = geodesic_shape(target)
    if target.boundary is not None and target.boundary_closed:
        raise DesignError(
            "the local method needs the boundary as an upper half (a graph over x), "
            "not a closed curve; use --method affine"
        )
    if target.boundary is not None:
        upper, derived = target.boundary, False
    else:
        assert target.backbone is not None  # a Target has a backbone or a boundary
        upper, derived = boundary_from_backbone(target.backbone, q), True
    if target.backbone is not None and target.boundary is not None:
        z = np.interp(upper[:, 0], target.backbone[:, 0], target.backbone[:, 1])
        # Near pointed ends the chord vanishes and z / 2y is noise: keep the geodesic's.
        wide = upper[:, 1] > 1e-3 * upper[:, 1].max()
        q_station = np.where(wide, z / (2.0 * np.where(wide, upper[:, 1], 1.0)), q)
        m_station = elastica.m_from_apex_to_chord(np.clip(q_station, 1e-9, None))
        backbone = target.backbone
    else:
        m_station = np.full(len(upper), m)
        backbone = (
            target.backbone
            if target.backbone is not None
            else np.column_stack([upper[:, 0], 2.0 * q * upper[:, 1]])
        )
    eta_station = 1.0 / elastica.chord_ratio(m_station)
    big_y = eta_station * upper[:, 1]
    dx, dy, d_big_y = np.diff(upper[:, 0]), np.diff(upper[:, 1]), np.diff(big_y)
    room = dx**2 + dy**2 - d_big_y**2
    scale = np.maximum(dx**2 + dy**2, 1e-300)
    bad = room < -1e-12 * scale
    if np.any(bad):
        idx = np.flatnonzero(bad)
        # Name each contiguous run of steep pieces (a lens is steep at both ends).
        runs = np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1)
        where = " and ".join(
            f"{upper[r[0], 0]:.4g}..{upper[r[-1] + 1, 0]:.4g}" for r in runs[:4]
        ) + (" and more" if len(runs) > 4 else "")
        eta_mid = float(np.median(eta_station))
        limit = 1.0 / np.sqrt(max(eta_mid**2 - 1.0, 1e-300))
        raise DesignError(
            f"local isometry infeasible for x = {where} mm "
            f"({idx.size} of {dx.size} boundary pieces): there the boundary is steeper "
            f"than |dy/dx| = {limit:.3g}, the most a ribbon widened by eta_y = "
            f"{eta_mid:.4g} allows; use --method affine or optimize"
        )
    d_big_x = np.sqrt(np.maximum(room, 0.0))
    span = float(upper[-1, 0] - upper[0, 0])
    flat_span = float(d_big_x.sum())
    eta_x = flat_span / span
    big_x = eta_x * upper[0, 0] + np.concatenate([[0.0], np.cumsum(d_big_x)])
    outline = close_upper_half(np.column_stack([big_x, big_y]))
    return Mapping(
        method="local",
        eta_x=eta_x,
        eta_y=float(np.median(eta_station)),
        eps_re=span / flat_span - 1.0,
        m=m,
        apex_to_chord=q,
        geodesic_fit=fit,
        boundary=close_upper_half(upper),
        backbone=backbone,
        outline=outline,
        boundary_derived=derived,
    )


def _upper_envelope(ring: np.ndarray, n: int = 401) -> np.ndarray:
    """Half the Y-extent of a closed outline at ``n`` stations along X: (x, half chord)."""
    from shapely.geometry import LineString, Polygon

    poly = Polygon(ring)
    x0, y0, x1, y1 = poly.bounds
    xs = np.linspace(x0, x1, n)
    half = []
    for x in xs:
        cut = poly.intersection(LineString([(x, y0 - 1), (x, y1 + 1)]))
        half.append(0.5 * cut.length)
    return np.column_stack([xs, half])
