"""Layers stacked on one axis: where each layer's points go in the assembly.

A layer of a stack (the paper's flower) is stretched and set on its own, then
placed with its left grip on the stack's axis (the Z axis), turned about it and
laid on the layers below. Coordinates in mm, angles in degrees.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["placed"]


def placed(points: np.ndarray, *, anchor: tuple[float, float], turn: float, level: float):
    """The points of one layer in the stack's frame.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        The layer's predicted points in its own frame (mm).
    anchor : (float, float)
        The (x, y) of the layer's own frame that goes onto the stack's axis (mm).
    turn : float
        Counter-clockwise turn about the axis seen from above (degrees).
    level : float
        Height the layer is lifted by: the thickness of the layers below (mm).

    Returns
    -------
    ndarray, shape (n, 3)
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), not {pts.shape}")
    c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
    x, y = pts[:, 0] - anchor[0], pts[:, 1] - anchor[1]
    return np.column_stack([c * x - s * y, s * x + c * y, pts[:, 2] + level])
