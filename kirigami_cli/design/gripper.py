"""The gripper family: two elliptical end units bridged by a biconcave unit.

After the paper's gripper (Hong et al. 2022, Figs. 6-7): two units stacked along
Y on either side of a bridge, the sheet stretched along X by the bridge's
straight end edges. The end units' domes fold towards each other as the bridge
bends, and how far they close is set by the end units' boundary curvature.

The paper does not say how it normalises that curvature, nor the shape of its
units between "straight" and "circle"; this module fixes both:

* each end unit is an ellipse of semi-axes ``a = width / 2`` along the stretch and
  ``b = k_bo * a`` across it, so its boundary curvature at the far tip is
  ``kappa_tip = b / a**2`` and the normalised boundary curvature
  ``k_bo = kappa_tip * a`` is ``b / a``: 1 is the circle (the paper's Fig. 6
  gripper, and its critical, just-closing ``k_bo``), below 1 flatter units, above
  1 units longer across the stretch;
* the bridge is the strip ``|x| <= a`` between the units' centres minus the
  units inset by the boundary width (semi-axes ``a - w``, ``b - w``), so that it
  overlaps each unit by about one band: exactly at the ellipses' vertices and the
  circle, within a few per cent of ``w`` elsewhere for the ``k_bo`` allowed here.

:func:`gripper_units` gives the units as the precursor format's segments (four
cubic Beziers a quarter-ellipse, within 4e-6 of ``a`` of the true ellipse), ready
to be written as a ``[precursor]`` file; :func:`far_tips` and
:func:`closing_angle` measure a predicted sheet.

Units: mm, degrees.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kirigami_cli.errors import InputError
from kirigami_cli.tolerances import OUTPUT_DECIMALS
from kirigami_cli.validation import check_number

__all__ = [
    "K_BO_RANGE",
    "GripperSpec",
    "closing_angle",
    "far_tips",
    "gripper_spec",
    "gripper_units",
]

#: Normalised boundary curvatures offered: below 0.2 an end unit is a sliver a
#: few ribbons long; above 3 it is more than three times as long across the
#: stretch as along it, far beyond the paper's 0-2.
K_BO_RANGE = (0.2, 3.0)

#: Each cubic Bezier of an ellipse spans this much of its parameter (degrees): at
#: 45 the radial error is 4e-6 of the semi-axis and the curvature's 0.1 %
#: (quarters would be 3e-4 and 2 % at the tip of a k_bo = 0.5 unit).
_PIECE_DEG = 45.0


@dataclass(frozen=True)
class GripperSpec:
    """One gripper of the family.

    Attributes
    ----------
    k_bo : float
        Normalised boundary curvature of the end units, ``kappa_tip * width / 2``.
    width : float
        Length of the sheet along the stretch (mm): the end units' extent in X and
        the bridge's straight end edges, which are gripped.
    gap : float
        Distance between the two end units' nearest points (mm).
    boundary_width : float
        Width of the boundary band (mm); the bridge overlaps each unit by it.
    """

    k_bo: float
    width: float
    gap: float
    boundary_width: float

    @property
    def semi_axes(self) -> tuple[float, float]:
        """The end units' semi-axes (mm): along the stretch (X) and across it (Y)."""
        a = 0.5 * self.width
        return a, self.k_bo * a

    @property
    def centre_offset(self) -> float:
        """Y of the upper unit's centre (mm); the lower one's is its negative."""
        return self.semi_axes[1] + 0.5 * self.gap


def gripper_spec(k_bo, width, gap, boundary_width, ribbon_width) -> GripperSpec:
    """Validate a gripper's parameters (user input) into a :class:`GripperSpec`.

    ``ribbon_width`` (mm) is checked against the units: every end unit must be at
    least four ribbon pitches long across the stretch inside its band.

    Raises
    ------
    InputError
        Naming the parameter (``k_bo``, ``width``, ``gap``, ``boundary_width``).
    """
    k_bo = check_number(k_bo, "k_bo", lo=K_BO_RANGE[0], hi=K_BO_RANGE[1])
    width = check_number(width, "width", lo=5.0, hi=500.0)
    band = check_number(boundary_width, "boundary_width", hi=0.1 * width)
    gap = check_number(gap, "gap", lo=2.0 * band, hi=width)
    ribbon_width = check_number(ribbon_width, "ribbon_width")
    spec = GripperSpec(k_bo, width, gap, band)
    a, b = spec.semi_axes
    if b - band < 2.0 * ribbon_width:
        raise InputError(
            f"an end unit {2 * b:.3g} mm across the stretch leaves too little inside its "
            f"{band:g} mm band for {ribbon_width:g} mm ribbons: raise k_bo or the width",
            field="k_bo",
        )
    if a < 4.0 * ribbon_width:
        raise InputError(
            f"a gripper {width:g} mm wide holds fewer than 8 ribbons of {ribbon_width:g} mm",
            field="width",
        )
    return spec


def _piece(centre, a, b, start_deg: float) -> dict:
    """Cubic Bezier of the ellipse from parameter ``start_deg`` counter-clockwise over
    :data:`_PIECE_DEG` degrees: the affine image of the standard circle-arc Bezier
    (handles ``4/3 tan(span/4)`` of the radius), so the same error as the circle's."""
    t0 = math.radians(start_deg)
    t1 = t0 + math.radians(_PIECE_DEG)
    k = 4.0 / 3.0 * math.tan(math.radians(_PIECE_DEG) / 4.0)
    cx, cy = centre

    def point(t):
        return np.array([cx + a * math.cos(t), cy + b * math.sin(t)])

    def handle(t):  # the ellipse's tangent d/dt, scaled to the handle
        return np.array([-a * math.sin(t), b * math.cos(t)]) * k

    p0, p3 = point(t0), point(t1)
    return {"type": "bezier", "points": _rounded([p0, p0 + handle(t0), p3 - handle(t1), p3])}


def _pieces(centre, a, b, start_deg: float, span_deg: float) -> list[dict]:
    count = round(span_deg / _PIECE_DEG)
    return [_piece(centre, a, b, start_deg + i * _PIECE_DEG) for i in range(count)]


def _rounded(points) -> list[list[float]]:
    """Points as the file's coordinates: rounded as every output's are (byte-stable)."""
    return (np.round(np.asarray(points, dtype=float), OUTPUT_DECIMALS) + 0.0).tolist()


def _line(start, end) -> dict:
    first, last = _rounded([start, end])
    return {"type": "line", "start": first, "end": last}


def gripper_units(spec: GripperSpec) -> list[list[dict]]:
    """The three units' outlines, bottom to top, as ``[precursor]`` segments.

    Returns
    -------
    list of list of dict
        Lower end unit, bridge, upper end unit: each a closed chain of ``line`` and
        ``bezier`` segments (the precursor format's keys) in sheet coordinates,
        the bridge centred on the origin; arranged ``"drawn"``.
    """
    a, b = spec.semi_axes
    c = spec.centre_offset
    w = spec.boundary_width
    ends = []
    for cy in (-c, c):
        ends.append(_pieces((0.0, cy), a, b, 0.0, 360.0))
    ai, bi = a - w, b - w
    bridge = [
        _line((-a, -c), (-a, c)),
        _line((-a, c), (-ai, c)),
        # the upper unit's inset, its lower half, left to right
        *_pieces((0.0, c), ai, bi, 180.0, 180.0),
        _line((ai, c), (a, c)),
        _line((a, c), (a, -c)),
        _line((a, -c), (ai, -c)),
        # the lower unit's inset, its upper half, right to left
        *_pieces((0.0, -c), ai, bi, 0.0, 180.0),
        _line((-ai, -c), (-a, -c)),
    ]
    return [ends[0], bridge, ends[1]]


def far_tips(outline: np.ndarray, outline_rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where the end units' far tips went: the deformed boundary points that were the
    flat sheet's points of largest and smallest Y (which start on the Y axis).

    Parameters
    ----------
    outline : ndarray, shape (n, 3)
        The deformed boundary (mm), grip axis along X through the origin, as the
        3D model returns it.
    outline_rest : ndarray, shape (n, 2) or (n, 3)
        The same points in the flat sheet.

    Returns
    -------
    (ndarray, ndarray), each shape (3,)
        The upper and the lower tip (mm).
    """
    bent = np.asarray(outline, dtype=float)
    rest = np.asarray(outline_rest, dtype=float)
    if bent.ndim != 2 or bent.shape[1] != 3 or rest.shape[0] != bent.shape[0]:
        raise ValueError(
            f"outline must be (n, 3) and outline_rest (n, 2 or 3), not "
            f"{bent.shape} and {rest.shape}"
        )
    return bent[int(np.argmax(rest[:, 1]))], bent[int(np.argmin(rest[:, 1]))]


def closing_angle(upper_tip: np.ndarray, lower_tip: np.ndarray) -> float:
    """How far a gripper has closed (degrees): 0 flat, 180 when its tips meet.

    180 minus the angle, about the grip axis (X), between the two tips' (y, z),
    measured on the side the tips fold to (below the grip plane if their mean
    height is negative): tips folded past each other give more than 180.

    Parameters
    ----------
    upper_tip, lower_tip : ndarray, shape (3,)
        The tips (mm), from :func:`far_tips`.
    """
    up = np.asarray(upper_tip, dtype=float)[1:]
    low = np.asarray(lower_tip, dtype=float)[1:]
    side = -1.0 if up[1] + low[1] < 0.0 else 1.0
    # each tip's angle about X from its flat place (+Y, -Y) towards that side
    rise_up = math.atan2(side * up[1], up[0])
    rise_low = math.atan2(side * low[1], -low[0])
    return math.degrees(rise_up + rise_low)
