"""Shape error between a predicted popped-up sheet and its target.

The measures are described in docs/forward-model.md, section 4.

All inputs are point arrays in mm, in the target's frame (X stretch axis, Z up);
no forward-model or file-format types are imported here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from kirigami_cli.mechanics import elastica


@dataclass(frozen=True)
class ShapeError:
    """Deviation of a prediction from its target.

    Attributes
    ----------
    backbone_max, backbone_rms : float
        ``|z_pred - z_target|`` of the ribbon apexes at the predicted ribbon
        stations (mm).
    boundary_max, boundary_rms : float
        ``|y_pred - y_target|`` of the deformed outline's half-width (mm).
    surface_hausdorff : float
        Symmetric Hausdorff distance between the sampled surfaces (mm).
    length : float
        Target length along X (mm), the scale of the percentages.
    backbone_max_x : float
        Target-frame x of the ribbon with the largest backbone deviation (mm).
    """

    backbone_max: float
    backbone_rms: float
    boundary_max: float
    boundary_rms: float
    surface_hausdorff: float
    length: float
    backbone_max_x: float = float("nan")

    @property
    def score(self) -> float:
        """The one number methods are ranked by: max backbone deviation, % of length."""
        return 100.0 * self.backbone_max / self.length

    def as_dict(self) -> dict:
        """JSON-ready: each deviation in mm and in % of the target length."""
        out = {"target_length_mm": self.length, "backbone_max_at_x_mm": self.backbone_max_x}
        for key in (
            "backbone_max",
            "backbone_rms",
            "boundary_max",
            "boundary_rms",
            "surface_hausdorff",
        ):
            value = getattr(self, key)
            out[f"{key}_mm"] = value
            out[f"{key}_percent"] = 100.0 * value / self.length
        return out


def target_surface(
    backbone: np.ndarray, upper: np.ndarray, m: float, stations: int = 60, per_ribbon: int = 41
) -> np.ndarray:
    """Sample the target surface: at each station an elastica across the chord ``2 y(x)``.

    Parameters
    ----------
    backbone : ndarray, shape (n, 2)
        (x, z); only its x-range is used to place stations.
    upper : ndarray, shape (k, 2)
        Upper half of the boundary (x, y), x increasing.
    m : float
        Elastica parameter of the cross-sections.

    Returns
    -------
    ndarray, shape (stations * per_ribbon, 3)
    """
    xs = np.linspace(upper[0, 0], upper[-1, 0], stations + 2)[1:-1]
    half = np.interp(xs, upper[:, 0], upper[:, 1])
    rho = float(elastica.chord_ratio(m))
    s_unit = np.linspace(-0.5, 0.5, per_ribbon)
    pts = []
    for x, h in zip(xs, half, strict=True):
        if h <= 0:
            continue
        length = 2.0 * h / rho
        y, z = elastica.shape(m, length, s_unit * length)
        pts.append(np.column_stack([np.full_like(y, x), y, z]))
    return np.vstack(pts)


def shape_error(
    target_backbone: np.ndarray,
    target_upper: np.ndarray,
    target_points: np.ndarray,
    pred_apex: np.ndarray,
    pred_upper: np.ndarray,
    pred_points: np.ndarray,
) -> ShapeError:
    """Compare a prediction with its target on the same x stations.

    Parameters
    ----------
    target_backbone : ndarray, shape (n, 2)
        Target (x, z) of the ribbon apexes, x increasing.
    target_upper : ndarray, shape (k, 2)
        Target upper half outline (x, y), x increasing.
    target_points : ndarray, shape (p, 3)
        Sampled target surface.
    pred_apex : ndarray, shape (r, 2)
        Predicted (x, z) of each ribbon's apex.
    pred_upper : ndarray, shape (q, 2)
        Predicted upper half of the deformed outline (x, y).
    pred_points : ndarray, shape (s, 3)
        Sampled predicted surface.
    """
    length = float(np.ptp(target_upper[:, 0]))
    z_t = np.interp(pred_apex[:, 0], target_backbone[:, 0], target_backbone[:, 1])
    dz = np.abs(np.abs(pred_apex[:, 1]) - z_t)
    order = np.argsort(pred_upper[:, 0], kind="stable")
    px, py = pred_upper[order, 0], pred_upper[order, 1]
    inside = (target_upper[:, 0] >= px[0]) & (target_upper[:, 0] <= px[-1])
    dy = np.abs(np.interp(target_upper[inside, 0], px, py) - target_upper[inside, 1])
    if dy.size == 0:
        dy = np.array([np.inf])
    p = pred_points * np.array([1.0, 1.0, 1.0])
    p[:, 2] = np.abs(p[:, 2])
    d_pt = cKDTree(target_points).query(p)[0]
    d_tp = cKDTree(p).query(target_points)[0]
    return ShapeError(
        backbone_max=float(dz.max()),
        backbone_rms=float(np.sqrt(np.mean(dz**2))),
        boundary_max=float(dy.max()),
        boundary_rms=float(np.sqrt(np.mean(dy**2))),
        surface_hausdorff=float(max(d_pt.max(), d_tp.max())),
        length=length,
        backbone_max_x=float(pred_apex[int(np.argmax(dz)), 0]),
    )
