"""The paper's three basic precursors (Hong et al. 2022, Fig. 1a-c): circle,
square and biconcave outlines, and their slit layouts.

Pure geometry: the outlines of curved rectangles (a rectangle whose top and
bottom edges are circular arcs) and the sheet parameters the paper's samples
used. The forward models, the benchmarks and the tests share these sheets.
"""

from __future__ import annotations

import math

import numpy as np

from kirigami_cli.geometry.precursor import Precursor, build_precursor


def curved_rectangle_outline(
    width: float, edge_height: float, k_bar: float, samples: int = 241
) -> np.ndarray:
    """A rectangle whose top and bottom edges (along X) are circular arcs.

    Parameters
    ----------
    width : float
        X-extent ``2 R`` (mm).
    edge_height : float
        Length of the straight left and right edges (mm), >= 0; 0 with
        ``k_bar = 1`` is a circle.
    k_bar : float
        Normalised curvature ``k_bo R`` of the arcs, in [-1, 1]: > 0 bulges out
        (convex), < 0 bites in (biconcave), 0 is straight.
    samples : int
        Points per arc.

    Returns
    -------
    outline : ndarray, shape (n, 2)
        Counter-clockwise, first point not repeated, centred on the origin (mm).
    """
    if not (width > 0.0 and edge_height >= 0.0 and -1.0 <= k_bar <= 1.0):
        raise ValueError(
            f"curved rectangle needs width > 0, edge_height >= 0 and -1 <= k_bar <= 1 "
            f"(got {width}, {edge_height}, {k_bar})"
        )
    r = 0.5 * width
    b = 0.5 * edge_height
    if k_bar == 0.0:
        x = np.linspace(r, -r, samples)
        y = np.full(samples, b)
    else:
        rho = r / abs(k_bar)
        phi = math.asin(abs(k_bar))
        t = np.linspace(phi, -phi, samples)
        x = rho * np.sin(t)
        y = b + math.copysign(1.0, k_bar) * rho * (np.cos(t) - math.cos(phi))
        x[0], x[-1] = r, -r
    top = np.column_stack([x, y])
    bottom = np.column_stack([-x, -y])
    if b > 0.0:
        # straight end edges carry a vertex at their midpoint, where the grips hold
        return np.vstack([top, [[-r, 0.0]], bottom, [[r, 0.0]]])
    return np.vstack([top[:-1], bottom[:-1]])


#: Sizes of the basic precursors (mm), similar to the paper's Fig. 1 samples
#: (scale bars 10 mm): circle diameter 30; square 30 x 30; biconcave 30 wide and
#: 45 tall at its straight ends, its top and bottom edges arcs of normalised
#: curvature -0.95 (waist 23.3 mm). The paper gives no dimensions; an
#: inextensible boundary gripped at the middle of its ends can only be stretched
#: by 1.47 if each half of it is at least 2.47 times the grip distance, which
#: for arcs of chord 30 mm needs ends this tall (see docs/forward-model.md).
BICONCAVE_ASPECT = 1.5
BICONCAVE_K_BAR = -0.95


def basic_outline(kind: str, size: float = 30.0, samples: int = 241) -> np.ndarray:
    """Outline of one of the paper's three basic precursors (Fig. 1a-c).

    Parameters
    ----------
    kind : {"circle", "square", "biconcave"}
    size : float
        X-extent (mm): the circle's diameter, the square's side, the biconcave
        sheet's width (its straight ends are ``BICONCAVE_ASPECT * size`` tall).
    samples : int
        Points per curved edge.

    Returns
    -------
    outline : ndarray, shape (n, 2)
        Counter-clockwise, centred on the origin (mm).
    """
    if kind == "circle":
        return curved_rectangle_outline(size, 0.0, 1.0, samples)
    if kind == "square":
        return curved_rectangle_outline(size, size, 0.0, 2)
    if kind == "biconcave":
        return curved_rectangle_outline(size, BICONCAVE_ASPECT * size, BICONCAVE_K_BAR, samples)
    raise ValueError(f"unknown basic precursor {kind!r}; use circle, square or biconcave")


#: Sheet parameters of the basic precursors (mm): the paper's ribbon widths
#: (1.5 mm circle and square, 0.75 mm biconcave); the cut width (0.2 mm, a CO2
#: laser's kerf) and the boundary width (0.75 mm for all three) are our choice,
#: the paper does not give them. The square's centre curvature in the energy
#: model changes sign with the boundary width (K R^2 = -0.28 at 0.5 mm, +0.03 at
#: 0.75 mm, +0.20 at 1 mm at strain 0.65): 0.75 mm is near the balance that the
#: paper's cylinder implies (docs/forward-model.md).
BASIC_SHEET = {
    "circle": {"ribbon_width": 1.5, "cut_width": 0.2, "boundary_width": 0.75},
    "square": {"ribbon_width": 1.5, "cut_width": 0.2, "boundary_width": 0.75},
    "biconcave": {"ribbon_width": 0.75, "cut_width": 0.2, "boundary_width": 0.75},
}


def basic_precursor(kind: str, size: float = 30.0) -> Precursor:
    """One of the paper's basic precursors, slit with its Fig. 1 ribbon width."""
    sheet = BASIC_SHEET[kind]
    return build_precursor(
        basic_outline(kind, size),
        ribbon_width=sheet["ribbon_width"],
        cut_width=sheet["cut_width"],
        boundary_width=sheet["boundary_width"],
    )
