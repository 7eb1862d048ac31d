"""What the 3D model reports: shape, profiles, strain field, lift, tilts, grip force.

A :class:`ShellPrediction` offers the same views as the planar models'
:class:`kirigami_cli.mechanics.forward.Prediction` (front, top and side profiles,
a surface mesh, ribbon curves, K at the centre, the peak strain), measured on the
solved sheet instead of assumed, plus what only a model of the whole sheet can
give: the strain field on both surfaces with its peaks in the ribbons and in the
boundary band, the boundary's out-of-plane lift, each ribbon's tilt, and the
grip force.

Units: mm, N, N*mm, radians (degrees where a name says so).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from kirigami_cli.mechanics import elastica, surface
from kirigami_cli.mechanics.shell.model import ShellModel, ShellState
from kirigami_cli.tolerances import BUCKLED_RTOL, PEAK_TIE_RTOL

__all__ = ["GRIP_ZONE", "TIP_ZONE", "PeakStrain", "ShellPrediction", "shell_prediction"]

#: The grip zone: within this many boundary widths of a held vertex. Its strain is
#: the idealised jaw's (a rigid edge), reported apart from the sheet's.
GRIP_ZONE = 3.0

#: The slit-tip zones: within this many boundary widths of a slit's end. A slit
#: is a crack to a plate model, and the strain at its tip is singular: reported
#: apart, as mesh-dependent (a laser-cut slit's rounded end caps it).
TIP_ZONE = 1.0


@dataclass(frozen=True)
class PeakStrain:
    """The largest principal strain (membrane plus bending) in one part of the sheet.

    Attributes
    ----------
    value : float
        Largest absolute principal strain over both surfaces (dimensionless).
    x, y : float or None
        Where, in precursor coordinates (mm): the triangle's centroid (None where
        the region is empty).
    surface : str or None
        ``"top"`` (+z side of the flat sheet) or ``"bottom"``.
    membrane, bending : float
        The same triangle's largest absolute principal membrane strain and its
        bending strain ``t |kappa|_max / 2``.
    """

    value: float
    x: float | None
    y: float | None
    surface: str | None
    membrane: float
    bending: float

    def as_dict(self) -> dict:
        return {
            "strain": self.value,
            "x_mm": self.x,
            "y_mm": self.y,
            "surface": self.surface,
            "membrane_strain": self.membrane,
            "bending_strain": self.bending,
        }


@dataclass(frozen=True, eq=False)
class ShellPrediction:
    """The solved 3D sheet at one strain.

    Per-ribbon arrays have shape ``(r,)`` (or ``(r, 2)``/``(r, 3)``), ribbons by
    increasing X. See :func:`shell_prediction` for how each is measured.
    """

    strain: float
    model: str
    positions: np.ndarray = field(repr=False)
    triangles: np.ndarray = field(repr=False)
    ribbon_of: np.ndarray = field(repr=False)
    centre_lines: tuple[np.ndarray, ...] = field(repr=False)
    outline: np.ndarray = field(repr=False)
    outline_rest: np.ndarray = field(repr=False)
    ribbon_x_rest: np.ndarray = field(repr=False)
    ribbon_x: np.ndarray = field(repr=False)
    apex: np.ndarray = field(repr=False)
    apex_height: np.ndarray = field(repr=False)
    chord: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    m: np.ndarray = field(repr=False)
    tilt: np.ndarray = field(repr=False)
    buckled: np.ndarray = field(repr=False)
    ribbon_peak_bending: np.ndarray = field(repr=False)
    gaussian_curvature: float
    curvature_sign: int
    peak_ribbons: PeakStrain
    peak_band: PeakStrain
    peak_caps: PeakStrain
    peak_grip: PeakStrain
    peak_tips: PeakStrain
    lift_min: float
    lift_max: float
    lift_min_at: tuple[float, float]
    lift_max_at: tuple[float, float]
    grip_force: float
    energy_membrane: float
    energy_bending: float
    boundary_width: float
    refinement: int
    grip: str
    grip_size: float
    vertices: int
    newton_iterations: int
    #: Of a sheet whose mesh is mirror-symmetric about the X axis: the largest
    #: distance of a vertex from the mirror image of its own mirror vertex (mm),
    #: 0 for a state as symmetric as its sheet, and that vertex's flat (X, Y); None
    #: for a sheet without that symmetry.
    sway: float | None = None
    sway_at: tuple[float, float] | None = None
    #: Of a sheet of stacked units: K at each unit's centre (1/mm^2), its sign as
    #: ``curvature_sign``'s, and the unit whose K is the sheet's
    #: ``gaussian_curvature`` (the one nearest the centre).
    unit_curvature: tuple[float, ...] = ()
    unit_curvature_sign: tuple[int, ...] = ()
    centre_unit: int = -1

    # -- the planar Prediction's views ------------------------------------------

    @property
    def energy(self) -> float:
        """Total elastic energy (N*mm)."""
        return self.energy_membrane + self.energy_bending

    @property
    def peak_bending_strain(self) -> float:
        """Peak principal strain in the ribbons and the boundary band, away from the
        grips and the slit tips (membrane plus bending): what the material check
        uses. The caps, the grip zone and the tips are reported apart: their peaks
        depend on the grip and the mesh (docs/shell-model.md)."""
        return max(self.peak_ribbons.value, self.peak_band.value)

    @property
    def boundary(self) -> np.ndarray:
        """Deformed outer outline in the X-Y plane, shape (k, 2) (mm)."""
        return self.outline[:, :2].copy()

    @property
    def tilt_fallback(self) -> np.ndarray:
        """No tilt formula to fall back from: every tilt is measured."""
        return np.zeros(self.tilt.size, dtype=bool)

    def outer_outline(self) -> np.ndarray:
        """Outer edge of the sheet seen from above, shape (k, 2) (mm)."""
        return self.boundary

    def top_profile(self) -> np.ndarray:
        """Deformed outer outline in the X-Y plane, shape (k, 2), closed, not repeated."""
        return self.boundary

    def front_profile(self) -> np.ndarray:
        """Backbone in the X-Z plane: the ribbons' apexes, shape (r, 2) (mm)."""
        return self.apex[:, [0, 2]].copy()

    def ribbon_curves(self, samples: int = 33) -> np.ndarray:
        """Ribbon centre lines resampled uniformly in arc length, (r, samples, 3)."""
        out = np.empty((len(self.centre_lines), samples, 3))
        for k, line in enumerate(self.centre_lines):
            p = self.positions[line]
            s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
            t = np.linspace(0.0, s[-1], samples)
            out[k] = np.column_stack([np.interp(t, s, p[:, i]) for i in range(3)])
        return out

    def surface_mesh(
        self, samples: int = 33, include_boundary: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """The solved sheet as a triangle mesh: ``(vertices (v, 3), faces (f, 3))``.

        ``samples`` is ignored (the mesh is the model's own); without
        ``include_boundary`` only the ribbons' triangles are kept.
        """
        del samples
        faces = self.triangles if include_boundary else self.triangles[self.ribbon_of >= 0]
        used = np.unique(faces)
        index = np.full(self.positions.shape[0], -1)
        index[used] = np.arange(used.size)
        return self.positions[used].copy(), index[faces]

    def ribbon_mesh(self, samples: int = 33) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ribbons' triangles: ``(vertices (v, 3), faces (f, 3), ribbon of each
        face (f,))`` (mm), for the contact check (``samples`` is ignored)."""
        del samples
        mine = self.ribbon_of >= 0
        return self.positions, self.triangles[mine], self.ribbon_of[mine]

    def side_profile(self, samples: int = 101) -> np.ndarray:
        """The longest ribbon's (nearest the centre) centre line on the Y-Z plane."""
        centre = 0.5 * (self.outline_rest[:, 0].min() + self.outline_rest[:, 0].max())
        longest = self.length >= self.length.max() * (1.0 - 1e-9)
        i = int(np.argmin(np.where(longest, np.abs(self.ribbon_x_rest - centre), np.inf)))
        return self.ribbon_curves(samples)[i][:, [1, 2]]

    # -- the 3D model's own ---------------------------------------------------

    def ribbon_table(self) -> list[dict]:
        """One row per ribbon: where it is, its apex, height, tilt, strain."""
        return [
            {
                "x_mm": float(self.ribbon_x_rest[k]),
                "apex_x_mm": float(self.apex[k, 0]),
                "apex_z_mm": float(self.apex[k, 2]),
                "apex_height_mm": float(self.apex_height[k]),
                "chord_ratio": float(self.chord[k] / self.length[k]),
                "tilt_deg": float(np.degrees(self.tilt[k])),
                "peak_bending_strain": float(self.ribbon_peak_bending[k]),
            }
            for k in range(self.apex.shape[0])
        ]

    def report(self) -> dict:
        """The 3D model's measurements as plain data."""
        return {
            "mesh": {
                "refinement": self.refinement,
                "vertices": self.vertices,
                "triangles": int(self.triangles.shape[0]),
            },
            "grip": {"condition": self.grip, "size_mm": self.grip_size},
            "grip_force_n": self.grip_force,
            "peak_strain": {
                "ribbons": self.peak_ribbons.as_dict(),
                "boundary_band": self.peak_band.as_dict(),
                "caps": self.peak_caps.as_dict(),
                "grip_zone": self.peak_grip.as_dict(),
                "slit_tips": self.peak_tips.as_dict(),
            },
            "boundary_lift_mm": {
                "min": self.lift_min,
                "max": self.lift_max,
                "min_at_mm": list(self.lift_min_at),
                "max_at_mm": list(self.lift_max_at),
            },
            "ribbons": self.ribbon_table(),
            "energy_nmm": {"membrane": self.energy_membrane, "bending": self.energy_bending},
            "newton_iterations": self.newton_iterations,
            "sway_mm": self.sway,
            "sway_at_mm": None if self.sway_at is None else list(self.sway_at),
        } | (
            {
                "unit_curvature_per_mm2": [
                    None if not np.isfinite(k) else float(k) for k in self.unit_curvature
                ],
                "centre_unit": self.centre_unit,
            }
            if self.unit_curvature
            else {}
        )


def _unit_curvatures(precursor, apex, deflection, kappa) -> tuple[tuple[float, ...], int]:
    """K (1/mm^2) at the X-middle of each stacked unit, from its own ribbons (NaN for
    a unit of fewer than three), and the unit of the ribbon nearest the sheet's
    centre."""
    ribbons = precursor.ribbons
    units = np.array([r.unit for r in ribbons])
    ribbon_x = np.array([r.x for r in ribbons])
    out = []
    for k, outline in enumerate(precursor.stacked_units):
        mine = units == k
        if np.count_nonzero(mine) < 3:
            out.append(float("nan"))
            continue
        middle = 0.5 * float(outline[:, 0].min() + outline[:, 0].max())
        out.append(
            surface.centre_gaussian_curvature(
                ribbon_x[mine], apex[mine], deflection[mine], kappa[mine], middle
            )
            + 0.0
        )
    x0, y0, x1, y1 = precursor.bounds
    mids = np.array([(r.x, 0.5 * (r.y_start + r.y_end)) for r in ribbons])
    nearest = int(np.argmin(np.hypot(mids[:, 0] - 0.5 * (x0 + x1), mids[:, 1] - 0.5 * (y0 + y1))))
    return tuple(out), int(units[nearest])


def _peak(strain_top, strain_bottom, membrane, bending, centroid, mask) -> PeakStrain:
    """Largest absolute principal strain over the triangles in ``mask``."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:  # no such region (a clamp that holds the whole cap, say)
        return PeakStrain(0.0, None, None, None, 0.0, 0.0)
    top = np.max(np.abs(np.linalg.eigvalsh(strain_top[idx])), axis=1)
    bottom = np.max(np.abs(np.linalg.eigvalsh(strain_bottom[idx])), axis=1)
    both = np.maximum(top, bottom)
    tied = np.flatnonzero(both >= np.max(both) * (1.0 - PEAK_TIE_RTOL))
    k = int(tied[np.lexsort((centroid[idx[tied], 1], centroid[idx[tied], 0]))[0]])
    i = idx[k]
    return PeakStrain(
        value=float(both[k]),
        x=float(centroid[i, 0]),
        y=float(centroid[i, 1]),
        surface="top" if top[k] >= bottom[k] else "bottom",
        membrane=float(np.max(np.abs(np.linalg.eigvalsh(membrane[i])))),
        bending=float(bending[i]),
    )


def _distance(points: np.ndarray, to: np.ndarray) -> np.ndarray:
    """Distance (mm) from each of ``points`` (n, 2) to the nearest of ``to`` (k, 2)."""
    return np.min(np.hypot(*(points[:, None, :] - to[None, :, :]).transpose(2, 0, 1)), axis=1)


def _apex_curvature(p: np.ndarray, i: int) -> float:
    """Curvature (1/mm) of the circle through a centre line's apex and its neighbours
    two vertices away (one if the line is short)."""
    step = 2 if 2 <= i <= p.shape[0] - 3 else 1
    if not 1 <= i <= p.shape[0] - 2:
        return 0.0
    a, b, c = p[i - step], p[i], p[i + step]
    ab, bc, ca = np.linalg.norm(b - a), np.linalg.norm(c - b), np.linalg.norm(a - c)
    area2 = np.linalg.norm(np.cross(b - a, c - a))
    return float(2.0 * area2 / (ab * bc * ca))


def shell_prediction(model: ShellModel, state: ShellState) -> ShellPrediction:
    """Measure a solved state of ``model``.

    Per ribbon, on its centre line (a line of mesh vertices from the bottom
    attachment to the top one): the chord between its ends; the apex, the vertex
    farthest from the chord; the apex height, that distance; the tilt, the angle
    of the apex's offset from the chord, measured from the sheet plane's in-plane
    normal of the chord (``pi/2`` = standing upright, as the planar models'
    ``alpha1``); ``m`` from the chord ratio as for an elastica; buckled where the
    chord is shorter than the rest length. K at the centre as in the planar models
    (ribbon curvature at the apex times the backbone's normal curvature).
    """
    e = model.energy
    mesh = model.mesh
    x = e.positions(state.u)
    rest = mesh.vertices
    n_r = len(mesh.centre_lines)
    apex = np.empty((n_r, 3))
    deflection = np.empty((n_r, 3))
    height, chord, length = np.empty(n_r), np.empty(n_r), np.empty(n_r)
    tilt, kappa = np.empty(n_r), np.empty(n_r)
    mid_x = np.empty(n_r)
    for k, line in enumerate(mesh.centre_lines):
        p = x[line]
        a, b = p[0], p[-1]
        c = (b - a) / np.linalg.norm(b - a)
        off = p - a
        off -= np.outer(off @ c, c)
        dist = np.linalg.norm(off, axis=1)
        i = int(np.argmax(dist))
        apex[k] = p[i]
        height[k] = dist[i]
        chord[k] = np.linalg.norm(b - a)
        length[k] = float(np.sum(np.linalg.norm(np.diff(rest[line], axis=0), axis=1)))
        deflection[k] = off[i] / dist[i] if dist[i] > 0 else np.array([0.0, 0.0, 1.0])
        normal = np.array([c[1], -c[0], 0.0])
        normal /= max(np.linalg.norm(normal), 1e-300)
        tilt[k] = math.atan2(off[i, 2], off[i] @ normal) if dist[i] > 0 else 0.5 * math.pi
        kappa[k] = _apex_curvature(p, i)
        mid_x[k] = 0.5 * (a[0] + b[0])
    buckled = chord < length * (1.0 - BUCKLED_RTOL)
    m = np.zeros(n_r)
    if np.any(buckled):
        ratio = np.clip(chord[buckled] / length[buckled], 1e-6, 1.0 - 1e-15)
        m[buckled] = elastica.m_from_chord_ratio(ratio)
    x_centre = model.x_centre
    unit_k: tuple[float, ...] = ()
    centre_unit = -1
    if model.precursor.stacked:
        # one unit's ribbons at a time: stacked units' ribbons share X
        unit_k, centre_unit = _unit_curvatures(model.precursor, apex, deflection, kappa)
        gauss = unit_k[centre_unit]
    else:
        gauss = (
            surface.centre_gaussian_curvature(mesh.ribbon_x, apex, deflection, kappa, x_centre)
            + 0.0
        )
    sign = surface.curvature_sign(gauss, model.x_span)
    unit_sign = tuple(surface.curvature_sign(k, model.x_span) for k in unit_k)

    membrane = e.membrane_strain(state.u)
    curv = e.curvature(state.u)
    half_t = 0.5 * model.thickness
    strain_top = membrane + half_t * curv
    strain_bottom = membrane - half_t * curv
    bending = half_t * np.max(np.abs(np.linalg.eigvalsh(curv)), axis=1)
    centroid = rest[mesh.triangles].mean(axis=1)
    in_ribbon = mesh.ribbon_of >= 0
    # a rigid jaw's edge is a stress singularity of the model, not of the sheet, and
    # its field dies out within a few band widths of the jaw's edge (Saint-Venant):
    # the grip zone, within GRIP_ZONE band widths of a held vertex, is reported apart
    held = rest[np.concatenate([model.left, model.right])]
    at_grip = _distance(centroid, held) <= GRIP_ZONE * model.precursor.boundary_width
    # a slit's end is a crack tip: the strain there grows without bound as the mesh
    # is refined (as h^-1/2, measured), so the peaks away from the tips are reported
    # apart from the tips' own
    ends = np.array([(s.x, y) for s in model.precursor.slits for y in (s.y_start, s.y_end)])
    at_tip = (_distance(centroid, ends) <= TIP_ZONE * model.precursor.boundary_width) & ~at_grip
    away = ~at_grip & ~at_tip
    slits = model.precursor.slits
    half_cut = 0.5 * model.precursor.cut_width
    in_cap = (centroid[:, 0] < slits[0].x - half_cut) | (centroid[:, 0] > slits[-1].x + half_cut)
    band = ~in_ribbon & ~in_cap

    def peak(mask):
        return _peak(strain_top, strain_bottom, membrane, bending, centroid, mask)

    peak_r, peak_b = peak(in_ribbon & away), peak(band & away)
    peak_c, peak_g, peak_t = peak(in_cap & away), peak(at_grip), peak(at_tip)
    rib_peak = np.zeros(n_r)
    np.maximum.at(rib_peak, mesh.ribbon_of[in_ribbon], bending[in_ribbon])

    sway, sway_at = _sway(x, mesh.mirror, rest)
    loop = mesh.outer_loop
    z = x[loop, 2]
    lo, hi = int(np.argmin(z)), int(np.argmax(z))
    e_m, e_b = e.energy(state.u)
    return ShellPrediction(
        strain=float(state.strain),
        model="shell",
        positions=x.copy(),
        triangles=mesh.triangles,
        ribbon_of=mesh.ribbon_of,
        centre_lines=mesh.centre_lines,
        outline=x[loop].copy(),
        outline_rest=rest[loop].copy(),
        ribbon_x_rest=mesh.ribbon_x,
        ribbon_x=mid_x,
        apex=apex,
        apex_height=height,
        chord=chord,
        length=length,
        m=m,
        tilt=tilt,
        buckled=buckled,
        ribbon_peak_bending=rib_peak,
        gaussian_curvature=float(gauss),
        curvature_sign=sign,
        peak_ribbons=peak_r,
        peak_band=peak_b,
        peak_caps=peak_c,
        peak_grip=peak_g,
        peak_tips=peak_t,
        lift_min=float(z[lo]),
        lift_max=float(z[hi]),
        lift_min_at=(float(rest[loop[lo], 0]), float(rest[loop[lo], 1])),
        lift_max_at=(float(rest[loop[hi], 0]), float(rest[loop[hi], 1])),
        grip_force=float(state.grip_force),
        energy_membrane=e_m,
        energy_bending=e_b,
        boundary_width=model.precursor.boundary_width,
        refinement=model.refinement,
        grip=model.grip,
        grip_size=model.grip_size,
        vertices=int(rest.shape[0]),
        newton_iterations=int(sum(s.iterations for s in model.states)),
        unit_curvature=unit_k,
        unit_curvature_sign=unit_sign,
        centre_unit=centre_unit,
        sway=sway,
        sway_at=sway_at,
    )


def mirror_image(x: np.ndarray, mirror: np.ndarray) -> np.ndarray:
    """The state ``x`` (n, 3) mirrored across the XZ plane, vertex by vertex
    (``mirror``: each vertex's mirror vertex, :attr:`SheetMesh.mirror`)."""
    return x[mirror] * np.array([1.0, -1.0, 1.0])


def _sway(x: np.ndarray, mirror: np.ndarray | None, rest: np.ndarray):
    """How far the state ``x`` (n, 3) is from its own mirror image across the XZ
    plane (mm), and where (flat X, Y); ``(None, None)`` without a ``mirror`` map.
    Ties go to the lowest vertex index (the mesh's order is deterministic)."""
    if mirror is None:
        return None, None
    gap = np.linalg.norm(x - mirror_image(x, mirror), axis=1)
    i = int(np.argmax(gap))
    return float(gap[i]), (float(rest[i, 0]), float(rest[i, 1]))
