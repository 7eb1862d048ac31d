"""Shape error between a predicted popped-up sheet and its target.

The measures are described in docs/forward-model.md, section 4.

All inputs are point arrays in mm, in the target's frame (X stretch axis, Z up);
no forward-model or file-format types are imported here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kirigami_cli.geometry.point_search import directed_hausdorff
from kirigami_cli.mechanics import elastica
from kirigami_cli.tolerances import BOUND_RTOL


@dataclass(frozen=True)
class ShapeError:
    """Deviation of a prediction from its target.

    The headline (:attr:`score`) is the surface distance: the symmetric
    Hausdorff distance between the predicted sheet (ribbons, boundary band and the
    solid ends beyond the outermost slits) and the target surface, the largest gap
    seen from either side. Its parts say
    where it comes from: the front view (backbone), the top view (outline) and
    the cross-sections (each ribbon against the target's section at its x).

    Attributes
    ----------
    surface_max : float
        Symmetric Hausdorff distance between the sampled surfaces (mm).
    backbone_max, backbone_rms : float
        ``|z_pred - z_target|`` of the ribbon apexes at the predicted ribbon
        stations (mm).
    boundary_max, boundary_rms : float
        ``|y_pred - y_target|`` of the deformed outline's half-width (mm).
    cross_section_max : float
        Largest distance, in the Y-Z plane and both ways, between a ribbon's
        curve and the target's cross-section at the ribbon's apex x (mm); NaN
        when no ribbon curves were given.
    length : float
        Target length along X (mm), the scale of the percentages.
    backbone_max_x : float
        Target-frame x of the ribbon with the largest backbone deviation (mm).
    surface_max_at : tuple of float
        Where the surface distance is largest: the farther point of the pair
        (target frame, mm).
    """

    surface_max: float
    backbone_max: float
    backbone_rms: float
    boundary_max: float
    boundary_rms: float
    length: float
    cross_section_max: float = float("nan")
    backbone_max_x: float = float("nan")
    surface_max_at: tuple[float, float, float] = (float("nan"),) * 3

    @property
    def score(self) -> float:
        """The one number designs are ranked by: the surface distance, % of length."""
        return 100.0 * self.surface_max / self.length

    @property
    def backbone_score(self) -> float:
        """Max backbone deviation, % of length (the front view alone)."""
        return 100.0 * self.backbone_max / self.length

    def summary(self) -> str:
        """One line: the headline with its place, then its parts (mm)."""
        x, _, z = self.surface_max_at
        parts = f"backbone {self.backbone_max:.3g}, outline {self.boundary_max:.3g}"
        if np.isfinite(self.cross_section_max):
            parts += f", cross-sections {self.cross_section_max:.3g}"
        return (
            f"surface {self.surface_max:.3g} mm ({self.score:.2f} % of length, worst at "
            f"x = {x:.4g}, z = {z:.3g} mm); parts: {parts} mm"
        )

    def as_dict(self) -> dict:
        """JSON-ready: each deviation in mm and in % of the target length."""
        out = {
            "target_length_mm": self.length,
            "backbone_max_at_x_mm": self.backbone_max_x,
            "surface_max_at_mm": [float(v) for v in self.surface_max_at],
        }
        for key in _PARTS:
            value = getattr(self, key)
            out[f"{key}_mm"] = value
            out[f"{key}_percent"] = 100.0 * value / self.length
        return out


_PARTS = (
    "surface_max",
    "backbone_max",
    "backbone_rms",
    "boundary_max",
    "boundary_rms",
    "cross_section_max",
)


def target_surface_mesh(
    backbone: np.ndarray, upper: np.ndarray, m: float, stations: int = 60, per_ribbon: int = 41
) -> tuple[np.ndarray, np.ndarray]:
    """Triangulate the target surface: at each station an elastica across the chord
    ``2 y(x)``, neighbouring stations joined.

    The stations are spaced evenly along the outline's length, from end to end:
    where the outline turns towards the axis (a round end), they crowd in x and
    follow the surface closing to its tip. A station of zero width next to one
    with width is the point where the surface closes; farther into a stretch of
    zero width, stations are left out.

    Parameters
    ----------
    backbone : ndarray, shape (n, 2)
        (x, z); unused (the surface follows from the outline and ``m``).
    upper : ndarray, shape (k, 2)
        Upper half of the boundary (x, y), x increasing.
    m : float
        Elastica parameter of the cross-sections.
    stations : int
        Stations from end to end (at least 2).

    Returns
    -------
    vertices : ndarray, shape (kept * per_ribbon, 3)
        Station by station.
    faces : ndarray of int, shape (f, 3)
    """
    del backbone
    if stations < 2:
        raise ValueError(f"stations must be >= 2 (got {stations!r})")
    xs = _stations_along(upper, stations)
    half = np.maximum(np.interp(xs, upper[:, 0], upper[:, 1]), 0.0)
    wide = half > 0
    closing = ~wide & (np.r_[wide[1:], False] | np.r_[False, wide[:-1]])
    s_unit = np.linspace(-0.5, 0.5, per_ribbon)
    rows, kept = [], []
    for k, (x, h) in enumerate(zip(xs, half, strict=True)):
        if wide[k]:
            rows.append(_section(x, h, m, s_unit))
        elif closing[k]:
            rows.append(np.tile([x, 0.0, 0.0], (per_ribbon, 1)))
        else:
            continue
        kept.append(k)
    verts = np.vstack(rows)
    faces = []
    q = per_ribbon
    for a in range(len(kept) - 1):
        if kept[a + 1] != kept[a] + 1:
            continue  # a station left out: the surface has a gap there
        i = a * q + np.arange(q - 1)
        j = i + q
        faces.append(np.column_stack([i, i + 1, j + 1]))
        faces.append(np.column_stack([i, j + 1, j]))
    tri = np.vstack(faces) if faces else np.zeros((0, 3), dtype=np.int64)
    return verts, tri


def _stations_along(upper: np.ndarray, count: int) -> np.ndarray:
    """x of ``count`` stations spaced evenly along the half outline ``upper`` (k, 2),
    both ends included, distinct and increasing (mm)."""
    step = np.hypot(np.diff(upper[:, 0]), np.diff(upper[:, 1]))
    along = np.concatenate([[0.0], np.cumsum(step)])
    xs = np.interp(np.linspace(0.0, along[-1], count), along, upper[:, 0])
    # a stretch of the outline across x (a grip edge's side) gives one station
    return np.unique(xs)


def target_surface(
    backbone: np.ndarray, upper: np.ndarray, m: float, stations: int = 60, per_ribbon: int = 41
) -> np.ndarray:
    """The vertices of :func:`target_surface_mesh`, shape (p, 3)."""
    return target_surface_mesh(backbone, upper, m, stations, per_ribbon)[0]


def _section(x: float, half: float, m: float, s_unit: np.ndarray) -> np.ndarray:
    """The target's cross-section at ``x``: an elastica of chord ``2 half``, (n, 3)."""
    length = 2.0 * half / float(elastica.chord_ratio(m))
    y, z = elastica.shape(m, length, s_unit * length)
    return np.column_stack([np.full_like(y, x), y, z])


def cross_section_deviation(curves: np.ndarray, upper: np.ndarray, m: float) -> float:
    """Largest Y-Z distance between each ribbon and the target's section at its apex x.

    Parameters
    ----------
    curves : ndarray, shape (r, s, 3)
        Predicted ribbon centre lines in the target frame (z compared as ``|z|``).
    upper : ndarray, shape (k, 2)
        Target upper half outline (x, y), x increasing.
    m : float
        Elastica parameter of the target's cross-sections.

    Returns
    -------
    float
        mm, both ways (ribbon to section and section to ribbon), dense polylines.
    """
    curves = np.asarray(curves, dtype=float)
    if curves.shape[0] == 0:
        return 0.0
    # an elastica of one m is self-similar: every section is one shape scaled to
    # its chord (half-chord 1 here)
    s_unit = np.linspace(-0.5, 0.5, 201)
    y1, z1 = elastica.shape(m, 1.0, s_unit)
    unit = np.column_stack([y1, z1]) * (2.0 / float(elastica.chord_ratio(m)))
    yz = np.stack([curves[:, :, 1], np.abs(curves[:, :, 2])], axis=-1)  # (r, s, 2)
    apex = np.argmax(yz[:, :, 1], axis=1)
    x = curves[np.arange(curves.shape[0]), apex, 0]
    half = np.maximum(np.interp(x, upper[:, 0], upper[:, 1]), 0.0)
    sections = half[:, None, None] * unit[None]  # (r, 201, 2); a point where half = 0
    return max(_polyline_distance(yz, sections), _polyline_distance(sections, yz))


def _polyline_distance(points: np.ndarray, line: np.ndarray) -> float:
    """Largest distance from ``points`` (r, n, 2) to the polyline ``line`` (r, k, 2)
    of the same index r (zero-length segments allowed)."""
    worst = 0.0
    for p, q in zip(points, line, strict=True):
        # by components: several times faster than einsum and norm on these sizes
        ax, ay = q[:-1, 0], q[:-1, 1]
        bx, by = q[1:, 0] - ax, q[1:, 1] - ay
        px, py = p[:, 0:1] - ax, p[:, 1:2] - ay
        t = np.clip((px * bx + py * by) / np.maximum(bx * bx + by * by, 1e-300), 0.0, 1.0)
        dx, dy = px - t * bx, py - t * by
        worst = max(worst, float(np.max(np.min(dx * dx + dy * dy, axis=1))))
    return float(np.sqrt(worst))


def end_floor(
    target_points: np.ndarray, x_ends: tuple[float, float], cap_lengths: tuple[float, float]
) -> tuple[float, tuple[float, float, float]]:
    """The surface distance a sheet keeps from its solid ends alone.

    Beyond its outermost slits a sheet is solid and, gripped, lies flat in the grip
    plane (as the planar models hold it). Were every other part of the sheet on
    the target, the surface distance would be that between the target and the
    target with its end strips (``cap_lengths`` from each end along X) laid flat
    at z = 0. That is this number: an estimate of what the ends cost, not a
    bound (ribbons leaning over an end strip can come nearer its target points).

    Parameters
    ----------
    target_points : ndarray, shape (p, 3)
        Sampled target surface (mm).
    x_ends : tuple of float
        The target's grip-to-grip x-range (mm).
    cap_lengths : tuple of float
        Length along X of the solid end at the low-X and the high-X end (mm).

    Returns
    -------
    floor : float
        mm (0 where the slits reach the ends).
    at : tuple of float
        Where it is reached (the target point, or the flat end's point), mm.
    """
    t = np.asarray(target_points, dtype=float)
    strip = (t[:, 0] < x_ends[0] + cap_lengths[0]) | (t[:, 0] > x_ends[1] - cap_lengths[1])
    if not np.any(strip):
        return 0.0, (float("nan"),) * 3
    flat = t.copy()
    flat[strip, 2] = 0.0
    # every strip point is |z| from its own flattened copy (and that from it), so
    # its nearest point lies within max |z| of the strip in x: the rest of either
    # set cannot change the result, and is left out (several times faster)
    reach = float(np.max(np.abs(t[strip, 2])))
    lo, hi = x_ends[0] + cap_lengths[0] + reach, x_ends[1] - cap_lengths[1] - reach
    near = (t[:, 0] <= lo) | (t[:, 0] >= hi)
    d_target, i_target = directed_hausdorff(t[strip], flat[near])
    d_flat, i_flat = directed_hausdorff(flat[strip], t[near])
    at = t[strip][i_target] if d_target >= d_flat else flat[strip][i_flat]
    return max(d_target, d_flat), (float(at[0]), float(at[1]), float(at[2]))


def _like_the_targets_ends(pred_upper: np.ndarray, target_upper: np.ndarray) -> np.ndarray:
    """The predicted half outline (x increasing) without its point on the axis at an
    end where the target's half ends off it (a straight grip edge): the outline is
    compared as a graph over x, and a grip edge's foot, a few micrometres from its
    corner in x, would read as a drop of the whole edge's height."""
    keep = np.ones(len(pred_upper), dtype=bool)
    for end in (0, -1):
        if target_upper[end, 1] > 0.0 and pred_upper[end, 1] == 0.0 and len(pred_upper) > 2:
            keep[end] = False
    return pred_upper[keep]


def outline_deviation(target_upper: np.ndarray, pred_upper: np.ndarray) -> np.ndarray:
    """|dy| of the predicted half outline from the target's, at the target's x
    stations inside the prediction's x-range (mm); ``[inf]`` where there are none.

    The outline part of :func:`shape_error`, on its own: it needs no surface
    samples, so a search can test its outline rule before paying for the rest.

    Parameters
    ----------
    target_upper : ndarray, shape (k, 2)
        Target upper half outline (x, y), x increasing.
    pred_upper : ndarray, shape (q, 2)
        Predicted upper half of the deformed outline (x, y).
    """
    order = np.argsort(pred_upper[:, 0], kind="stable")
    px, py = _like_the_targets_ends(pred_upper[order], target_upper).T
    inside = (target_upper[:, 0] >= px[0]) & (target_upper[:, 0] <= px[-1])
    dy = np.abs(np.interp(target_upper[inside, 0], px, py) - target_upper[inside, 1])
    return dy if dy.size else np.array([np.inf])


def surface_distance_bound(
    target_points: np.ndarray, pred_points: np.ndarray, near: tuple[float, float, float]
) -> float:
    """A lower bound on :func:`shape_error`'s surface distance, from two samples.

    The larger of the distances from the predicted sample nearest ``near`` to
    the target's samples and from the target's sample nearest ``near`` to the
    predicted ones: each is one term of the maximum the surface distance takes,
    so it is never above it, and where the distance is largest at ``near`` (the
    place another, similar sheet had its largest) it is that distance. Four
    scans of the samples instead of the two searches: a search turning down a
    trial that is farther there skips the surface distance.

    Parameters
    ----------
    target_points : ndarray, shape (p, 3)
        Sampled target surface (mm).
    pred_points : ndarray, shape (s, 3)
        Sampled predicted surface (mm), folded to z >= 0 here as there.
    near : tuple of float
        A place (x, y, z) in the target frame (mm).

    Returns
    -------
    float
        mm, rounded down by ``BOUND_RTOL`` so that no difference of rounding
        from the search's own arithmetic can put it above the surface distance.
    """
    p = np.array(pred_points, dtype=float)
    p[:, 2] = np.abs(p[:, 2])
    t = np.asarray(target_points, dtype=float)
    at = np.asarray(near, dtype=float)
    from_pred = p[np.argmin(_squared_distances(p, at))]
    from_target = t[np.argmin(_squared_distances(t, at))]
    nearest = max(_squared_distances(t, from_pred).min(), _squared_distances(p, from_target).min())
    return float(np.sqrt(nearest)) * (1.0 - BOUND_RTOL)


def _squared_distances(points: np.ndarray, point: np.ndarray) -> np.ndarray:
    """Squared distances (mm^2) from each of ``points`` (n, 3) to ``point`` (3,)."""
    d = points - point
    return d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]


def shape_error(
    target_backbone: np.ndarray,
    target_upper: np.ndarray,
    target_points: np.ndarray,
    pred_apex: np.ndarray,
    pred_upper: np.ndarray,
    pred_points: np.ndarray,
    cross_section: float = float("nan"),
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
    cross_section : float
        The cross-sections' deviation (:func:`cross_section_deviation`), mm.
    """
    length = float(np.ptp(target_upper[:, 0]))
    z_t = np.interp(pred_apex[:, 0], target_backbone[:, 0], target_backbone[:, 1])
    dz = np.abs(np.abs(pred_apex[:, 1]) - z_t)
    dy = outline_deviation(target_upper, pred_upper)
    p = np.array(pred_points, dtype=float)
    p[:, 2] = np.abs(p[:, 2])
    t = np.asarray(target_points, dtype=float)
    d_pt, i_p = directed_hausdorff(p, t)
    d_tp, i_t = directed_hausdorff(t, p)
    at = p[i_p] if d_pt >= d_tp else t[i_t]
    return ShapeError(
        surface_max=float(max(d_pt, d_tp)),
        backbone_max=float(dz.max()),
        backbone_rms=float(np.sqrt(np.mean(dz**2))),
        boundary_max=float(dy.max()),
        boundary_rms=float(np.sqrt(np.mean(dy**2))),
        cross_section_max=float(cross_section),
        length=length,
        backbone_max_x=float(pred_apex[int(np.argmax(dz)), 0]),
        surface_max_at=(float(at[0]), float(at[1]), float(at[2])),
    )
