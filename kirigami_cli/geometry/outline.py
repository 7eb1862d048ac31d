"""Halves of outlines symmetric about the X axis (the stretch axis).

Targets, precursors and predictions are mirror-symmetric about y = 0: the
readers and models work on the upper half and close it by mirroring.
"""

from __future__ import annotations

import numpy as np

from kirigami_cli.tolerances import GEOM_TOL


def close_upper_half(upper: np.ndarray) -> np.ndarray:
    """Mirror an upper half outline (y >= 0, x increasing) into a closed outline.

    The ring runs along the lower half from right to left, then along the upper
    half from left to right: clockwise. Consumers that need an orientation
    (:func:`~kirigami_cli.geometry.precursor.build_precursor`, the cut layout)
    orient it themselves.

    End points off the axis are joined by straight grip edges across y = 0.

    Parameters
    ----------
    upper : ndarray, shape (n, 2)

    Returns
    -------
    ndarray, shape (k, 2)
        Closed clockwise outline, first point not repeated.
    """
    lower = upper[::-1] * np.array([1.0, -1.0])
    # Points on the axis appear once; points off it start the straight grip edges.
    if lower[0, 1] == 0.0:
        lower = lower[1:]
    ring = np.vstack([lower, upper])
    if np.allclose(ring[-1], ring[0]):
        ring = ring[:-1]
    # Drop consecutive duplicates (e.g. both halves touching the axis at an end).
    keep = np.concatenate([[True], np.any(np.diff(ring, axis=0) != 0.0, axis=1)])
    return ring[keep]


def upper_half(ring: np.ndarray) -> np.ndarray:
    """The y >= 0 part of a closed outline, x increasing, as (x, y) (mm).

    A point within rounding (``GEOM_TOL`` of the outline's size) of the axis is on
    it, as y = 0: a model's tip or grip point computed as y = -1e-16 with one
    machine's BLAS kernels and +1e-16 with another's is kept on both (such a sign
    had decided whether a prediction's outline error counted its end).
    """
    size = max(1.0, float(np.ptp(ring[:, 0])), float(np.ptp(ring[:, 1])))
    tol = GEOM_TOL * size
    pts = ring[ring[:, 1] >= -tol].copy()
    pts[np.abs(pts[:, 1]) <= tol, 1] = 0.0
    pts = pts[np.argsort(pts[:, 0], kind="stable")]
    keep = np.concatenate([[True], np.any(np.diff(pts, axis=0) != 0.0, axis=1)])
    return pts[keep]


def ccw_ring(polygon) -> np.ndarray:
    """A shapely Polygon's exterior as a counter-clockwise ring, first point not
    repeated and no vertex twice in a row, shape (n, 2) (mm)."""
    coords = np.asarray(polygon.exterior.coords)[:-1]
    if polygon.exterior.is_ccw is False:
        coords = coords[::-1]
    keep = np.any(coords != np.roll(coords, 1, axis=0), axis=1)
    return coords[keep]
