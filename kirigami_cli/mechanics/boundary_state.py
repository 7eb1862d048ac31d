"""A deformed state of the boundary ribbon: vertices, joints and bending energy.

Both ways of finding the stretched sheet's boundary, the affine map
(:mod:`kirigami_cli.mechanics.kinematic`) and the energy model
(:mod:`kirigami_cli.mechanics.equilibrium`), describe it the same way: each half
of the discretised centre line (:class:`kirigami_cli.mechanics.boundary.Half`)
by its segment angles ``theta``, the ribbon ends by their rigid joints to those
segments, the result as a :class:`Configuration`. This module turns angles into
positions (and their derivatives) and measures the in-plane bending energy.

Units: mm, N*mm (energies), radians. Shapes ``(N,)`` per segment, ``(n,)`` per
ribbon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kirigami_cli.mechanics.boundary import Half, Joints, Reference

__all__ = [
    "Configuration",
    "bending_energy",
    "centre_curvature",
    "chain",
    "closed_ring",
    "joint_jacobian",
    "joint_positions",
    "solver_state",
    "stiffness_matrix",
    "tangents",
]

#: Window (fraction of X_span) about the centre over which the boundary's
#: curvature at the centre is fitted.
_CURVATURE_WINDOW = 0.04


@dataclass(frozen=True)
class Configuration:
    """A deformed state of the boundary and the ribbon ends.

    Attributes
    ----------
    upper, lower : ndarray, shape (N + 1, 2)
        Deformed vertices of the two halves (mm).
    top, bottom : ndarray, shape (n, 2)
        Deformed ribbon ends (mm).
    top_tangent, bottom_tangent : ndarray, shape (n, 2)
        Unit tangent (left-to-right) of the boundary segment at each ribbon end.
    energy_boundary : float
        In-plane bending energy of the boundary ribbon (N*mm).
    theta : ndarray, shape (2N,)
        Segment angles of the upper then the lower half (rad).
    state : ndarray
        The solver state to continue from: ``theta``, followed by the left
        end-edge ribbon's chord (mm) when the left end is an end edge.
    scale : float or None
        Y-scale ``s`` of the kinematic map (None for the energy model).
    """

    upper: np.ndarray
    lower: np.ndarray
    top: np.ndarray
    bottom: np.ndarray
    top_tangent: np.ndarray
    bottom_tangent: np.ndarray
    energy_boundary: float
    theta: np.ndarray
    state: np.ndarray
    scale: float | None


def chain(start: np.ndarray, h: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Vertices, shape (N + 1, 2), of segments of lengths ``h`` and angles ``theta``
    (shape (N,)) laid end to end from ``start`` (mm)."""
    steps = h[:, None] * np.column_stack([np.cos(theta), np.sin(theta)])
    return start + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])


def joint_positions(points: np.ndarray, theta: np.ndarray, joints: Joints) -> np.ndarray:
    """Ribbon ends, shape (n, 2), rigidly joined to a half with vertices ``points`` and
    segment angles ``theta`` (mm): each offset turns with its segment."""
    j = joints.segment
    c, s = np.cos(theta[j]), np.sin(theta[j])
    dx, dy = joints.offset[:, 0], joints.offset[:, 1]
    return points[j] + np.column_stack([c * dx - s * dy, s * dx + c * dy])


def joint_jacobian(
    h: np.ndarray, theta: np.ndarray, joints: Joints, before: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """d(joint x, y)/d(theta) (mm/rad), each of shape (n, N); ``before[i, k] = k < segment_i``."""
    j = joints.segment
    c, s = np.cos(theta), np.sin(theta)
    jx = before * (-h * s)[None, :]
    jy = before * (h * c)[None, :]
    dx, dy = joints.offset[:, 0], joints.offset[:, 1]
    rows = np.arange(j.size)
    jx[rows, j] += -s[j] * dx - c[j] * dy
    jy[rows, j] += c[j] * dx - s[j] * dy
    return jx, jy


def stiffness_matrix(half: Half) -> np.ndarray:
    """``H`` with ``int (kappa - kappa_0)^2 ds = dtheta^T H dtheta`` (1/mm), shape (N, N).

    Discrete rod: curvature change ``(dtheta_k - dtheta_{k-1}) / l_k`` at interior
    vertices over the dual length ``l_k = (h_{k-1} + h_k) / 2``; at each grip the
    tangent is held (clamp), which adds ``dtheta^2 / (h / 2)`` for the end segment.
    """
    h = half.h
    n = h.size
    inv = 1.0 / np.concatenate([[0.5 * h[0]], 0.5 * (h[:-1] + h[1:]), [0.5 * h[-1]]])
    hmat = np.zeros((n, n))
    idx = np.arange(n)
    hmat[idx, idx] = inv[:-1] + inv[1:]
    hmat[idx[:-1], idx[1:]] = -inv[1:-1]
    hmat[idx[1:], idx[:-1]] = -inv[1:-1]
    return hmat


def bending_energy(half: Half, theta: np.ndarray, stiffness: float) -> float:
    """In-plane bending energy ``(B_b / 2) int (kappa - kappa_0)^2 ds`` of one half (N*mm).

    The same sum as ``dtheta^T H dtheta / 2`` (:func:`stiffness_matrix`), in O(N).
    """
    d = theta - half.theta0
    h = half.h
    inner = np.sum(np.diff(d) ** 2 / (0.5 * (h[:-1] + h[1:])))
    ends = d[0] ** 2 / (0.5 * h[0]) + d[-1] ** 2 / (0.5 * h[-1])
    return float(0.5 * stiffness * (inner + ends))


def tangents(theta: np.ndarray, joints: Joints) -> np.ndarray:
    """Unit tangents, shape (n, 2), of the segments the ribbon ends are joined to."""
    t = theta[joints.segment]
    return np.column_stack([np.cos(t), np.sin(t)])


def solver_state(ref: Reference, theta: np.ndarray, left_chord: float) -> np.ndarray:
    """Solver state: the angles, then the left end-edge chord if there is one."""
    return np.append(theta, left_chord) if ref.edges[0] else theta.copy()


def closed_ring(cfg: Configuration, ref: Reference) -> tuple[np.ndarray, tuple[int, ...]]:
    """The deformed centre line as one closed ring, and which of its segments are end edges.

    Returns
    -------
    ring : ndarray, shape (k, 2)
        Counter-clockwise (lower half left to right, upper half back), first point
        not repeated (mm).
    chords : tuple of int
        Indices ``i`` whose segment to ``i + 1`` (cyclically) is an end edge's
        chord rather than boundary ribbon.
    """
    # the halves share their end vertex at a pointed grip; at an end edge they
    # end at its two corners, and the ring closes along the edge's chord
    lower_part = cfg.lower if ref.edges[1] else cfg.lower[:-1]
    upper_part = cfg.upper[::-1] if ref.edges[0] else cfg.upper[::-1][:-1]
    ring = np.vstack([lower_part, upper_part])
    chords = [len(lower_part) - 1] * ref.edges[1] + [len(ring) - 1] * ref.edges[0]
    return ring, tuple(chords)


def centre_curvature(upper: np.ndarray, ref: Reference) -> float:
    """Curvature of the upper boundary half above the sheet's centre (1/mm, > 0 convex).

    Slope of a least-squares line through the segment angles against arc length
    over a window of ``_CURVATURE_WINDOW X_span`` about the centre; the upper half
    runs left to right, so a convex (outward-bulging) boundary turns clockwise.
    """
    d = np.diff(upper, axis=0)
    theta = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    s = np.concatenate([[0.0], np.cumsum(np.hypot(d[:, 0], d[:, 1]))])
    s_mid = 0.5 * (s[:-1] + s[1:])
    x_mid = 0.5 * (upper[:-1, 0] + upper[1:, 0])
    centre_x = 0.5 * (upper[0, 0] + upper[-1, 0])
    near = np.abs(x_mid - centre_x) <= 0.5 * _CURVATURE_WINDOW * ref.x_span
    if np.count_nonzero(near) < 3:
        near = np.argsort(np.abs(x_mid - centre_x))[:3]
    slope = np.polyfit(s_mid[near], theta[near], 1)[0]
    return float(-slope)
