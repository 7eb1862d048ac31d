"""Fit the closed-form elastica to a sampled ribbon cross-section (a geodesic).

A target may give its ribbons' cross-section as a curve instead of an
apex-to-chord ratio; :func:`fit_geodesic` finds the elastica
(:mod:`kirigami_cli.mechanics.elastica`) nearest to it in the least-squares
sense of orthogonal distances, and says how far the points are from it.

Units: mm. Points are ``(Y, Z)``: ``Y`` along the ribbon's chord, ``Z`` out of
the sheet plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import special

from kirigami_cli.errors import ConvergenceError
from kirigami_cli.mechanics import elastica, elliptic

__all__ = ["GeodesicFit", "fit_geodesic"]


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
    yg, zg, _, _, _ = elliptic.unit_shape(m, tg)
    yg = yc + half * yg
    zg = half * zg
    t = np.empty(py.shape)
    for i in range(0, py.size, _FIT_CHUNK):
        sl = slice(i, i + _FIT_CHUNK)
        d2 = (py[sl, None] - yg) ** 2 + (pz[sl, None] - zg) ** 2
        t[sl] = tg[np.argmin(d2, axis=1)]
    for _ in range(40):
        y, z, ty, tz, kap = elliptic.unit_shape(m, t)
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
    y, z, ty, tz, _ = elliptic.unit_shape(m, t)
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
    TypeError
        If ``points`` is not an array of numbers.
    ValueError
        If ``points`` is not an (n, 2) array of finite numbers with ``n >= 5``,
        its end points coincide, or no point lies above the sheet plane (the
        target reader refuses such a geodesic before it gets here).
    ConvergenceError
        If the least-squares search ends on no valid elastica.
    """
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError("geodesic points must be an (n, 2) array of numbers (Y, Z)") from exc
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"geodesic points must have shape (n, 2), got {pts.shape}")
    n = pts.shape[0]
    if n < 5:
        raise ValueError(f"need at least 5 points to fit a geodesic, got {n}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("geodesic points must be finite (got NaN or infinity)")
    py = np.ascontiguousarray(pts[:, 0])
    pz = np.ascontiguousarray(pts[:, 1])
    c0 = float(np.hypot(py[-1] - py[0], pz[-1] - pz[0]))
    h0 = float(np.max(pz) - 0.5 * (pz[0] + pz[-1]))
    size = float(np.max(np.hypot(py - py[0], pz - pz[0])))
    if c0 <= 1e-9 * size or size == 0.0:
        raise ValueError("the end points of the geodesic coincide: cannot tell its chord")
    if h0 <= 1e-12 * c0:
        raise ValueError("no geodesic point lies above the sheet plane z = 0: nothing buckled")

    k_hi = float(np.sqrt(elastica.M_ENDS_TOUCH))
    m0 = float(elastica.m_from_apex_to_chord(h0 / c0))
    k0 = float(np.clip(np.sqrt(m0), 1e-6, k_hi * (1.0 - 1e-6)))
    l0 = c0 / float(1.0 - elliptic.delta(k0 * k0))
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
        y, z, _, _, _ = elliptic.unit_shape(k * k, t)
        hk = 1e-6 * max(k, 1e-3)
        yp, zp, _, _, _ = elliptic.unit_shape((k + hk) ** 2, t)
        ym, zm, _, _, _ = elliptic.unit_shape((k - hk) ** 2, t)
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
        raise ConvergenceError("the geodesic points cannot be fitted by an elastica")
    m = k * k
    t, dy, dz, ny, nz = _foot_points(k, ell, yc, py, pz)
    dist = np.hypot(dy, dz)
    chord = max(ell * float(1.0 - elliptic.delta(m)), 0.0)  # rounding at the k bound (ends touch)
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
