"""The kinematic model of the stretched sheet: an affine map of the flat boundary.

The deformed boundary is the affine image ``(x, y) -> (a x, s y)`` of the flat
one (about the grips' midpoint): ``a`` follows from the grip distance and ``s``
from "the boundary ribbon keeps its length". Closed form and fast, but it cannot
show sequential buckling (every ribbon's chord shrinks by the same factor ``s``);
the energy model (:mod:`kirigami_cli.mechanics.equilibrium`) can.

Units: mm, N*mm (energies), radians.
"""

from __future__ import annotations

import numpy as np

from kirigami_cli.errors import DesignError
from kirigami_cli.mechanics.boundary import Reference, grip_gap, reach_hint
from kirigami_cli.mechanics.boundary_state import (
    Configuration,
    bending_energy,
    solver_state,
    tangents,
)

__all__ = ["kinematic", "kinematic_limit"]


def _polyline_length(points: np.ndarray, sx: float, sy: float) -> float:
    d = np.diff(points, axis=0)
    return float(np.hypot(sx * d[:, 0], sy * d[:, 1]).sum())


def kinematic(ref: Reference, strain: float, boundary_stiffness: float) -> Configuration:
    """Affine map ``(x, y) -> (a x, s y)`` about the grip centre.

    ``a`` makes the grip distance ``(1 + eps) X_span``: the grips hold the outline,
    which lies ``w_b / 2`` outside the mapped centre line, so
    ``a = 1 + eps X_span / D_0`` with ``D_0`` the centre line's grip distance
    (``a = 1 + eps`` for ``w_b -> 0``). ``s`` is the root in (0, 1] of "boundary
    length unchanged", the length of the two halves; end edges are not part of
    it (they are ribbons, and their corners, the halves' ends, scale with ``s``
    like every ribbon end). Every ribbon chord, end edges included, becomes
    ``s l``.

    Raises
    ------
    DesignError
        If no ``s`` in (0, 1] preserves the boundary length.
    """
    sx = 1.0 + strain * ref.x_span / grip_gap(ref)
    pts = (ref.upper.points, ref.lower.points)
    target = sum(_polyline_length(p, 1.0, 1.0) for p in pts)

    def excess(sy: float) -> float:
        return sum(_polyline_length(p, sx, sy) for p in pts) - target

    if excess(0.0) >= 0.0:
        raise DesignError(
            f"strain {strain:g} is beyond what the kinematic model can represent: the "
            "affine map lengthens the boundary ribbon even when it flattens the sheet "
            f"completely (it allows at most {kinematic_limit(ref):.4g}); use the energy model"
            + reach_hint(ref)
        )
    from scipy import optimize  # here: ~0.15 s to import, and only this model needs it

    sy = 1.0 if strain == 0.0 else float(optimize.brentq(excess, 0.0, 1.0, xtol=1e-15))

    def mapped(p: np.ndarray) -> np.ndarray:
        return ref.centre + (p - ref.centre) * np.array([sx, sy])

    upper, lower = mapped(ref.upper.points), mapped(ref.lower.points)
    theta_u = _angles_near(upper, ref.upper.theta0)
    theta_l = _angles_near(lower, ref.lower.theta0)
    energy = bending_energy(ref.upper, theta_u, boundary_stiffness)
    energy += bending_energy(ref.lower, theta_l, boundary_stiffness)
    theta = np.concatenate([theta_u, theta_l])
    return Configuration(
        upper=upper,
        lower=lower,
        top=mapped(ref.top.ends),
        bottom=mapped(ref.bottom.ends),
        top_tangent=tangents(theta_u, ref.top),
        bottom_tangent=tangents(theta_l, ref.bottom),
        energy_boundary=energy,
        theta=theta,
        state=solver_state(ref, theta, upper[0, 1] - lower[0, 1]),
        scale=sy,
    )


def _angles_near(points: np.ndarray, theta0: np.ndarray) -> np.ndarray:
    """Segment angles of a polyline, on the same branch as ``theta0``."""
    d = np.diff(points, axis=0)
    raw = np.arctan2(d[:, 1], d[:, 0])
    return theta0 + np.angle(np.exp(1j * (raw - theta0)))


def kinematic_limit(ref: Reference) -> float:
    """Largest strain for which the kinematic map exists: ``a sum |dx| = L``."""
    pts = (ref.upper.points, ref.lower.points)
    total = sum(_polyline_length(p, 1.0, 1.0) for p in pts)
    along = sum(_polyline_length(p, 1.0, 0.0) for p in pts)
    return (total / along - 1.0) * grip_gap(ref) / ref.x_span
