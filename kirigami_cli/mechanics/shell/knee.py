"""The 3D model of a sheet bonded to a bending knee (the paper's knee heater, Fig. 8).

What the model assumes about the knee: the leg is a tube of radius ``radius``
round an axis that is straight in the thigh and the shin and, through the joint,
bends on an arc of radius ``bend_radius`` by the flexion angle, half on either
side of the knee's centre (the leg's axis turns away from the front, so the
front skin is the outside of the bend). The skin is rigid: a point of it keeps
its place along the axis and round it, so the front skin over the joint is
stretched by ``(bend_radius + radius) / bend_radius`` while the skin of the thigh
and the shin is not. The heater is the cut sheet meshed as for the 3D model
(:mod:`kirigami_cli.mechanics.shell.energy`), its X along the leg (its centre
over the knee's) and Y round it, laid on the skin of the straight leg with no
stretch (a tube is developable); patches at its four corners (or at the middles
of its two ends) are bonded to the skin and follow it; everywhere else the sheet
is free but cannot pass into the leg (a penalty on each vertex's depth below the
skin, the sheet's mid-surface held half its thickness out). No friction, no
gravity, no adhesion between the bonds. The flexion is followed from 0 in
steps, each solved by Newton to a stable equilibrium
(:func:`~kirigami_cli.mechanics.shell.solver.minimize`).

Units: mm, MPa, N, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from kirigami_cli import progress
from kirigami_cli.defaults import KNEE_BONDS as BONDS
from kirigami_cli.errors import ConvergenceError, DesignError
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.geometry.sheet_mesh import mesh_precursor
from kirigami_cli.mechanics.arguments import check_poisson, check_positive_number
from kirigami_cli.mechanics.shell.energy import ShellEnergy
from kirigami_cli.mechanics.shell.prediction import (
    GRIP_ZONE,
    TIP_ZONE,
    PeakStrain,
    _distance,
    _peak,
)
from kirigami_cli.mechanics.shell.solver import FreeBlock, minimize

__all__ = ["BONDS", "Knee", "KneeModel", "KneeState"]

#: Contact stiffness of a vertex, as a multiple of its membrane stiffness
#: ``E t A / w^2`` (A its share of the area, w the ribbon width): stiff enough that
#: the sheet sinks into the leg by about a hundredth of what it is pressed with.
CONTACT_STIFFNESS = 100.0

#: Largest flexion step (radians, 10 degrees); a failed step is halved.
MAX_STEP = math.radians(10.0)
MIN_STEP = math.radians(0.1)
ITERATIONS = 200


@dataclass(frozen=True)
class Knee:
    """A leg bending at the knee.

    Attributes
    ----------
    radius : float
        The leg's radius at the knee (mm): the skin is this far from its axis.
    bend_radius : float
        Radius of the axis's arc through the joint (mm).
    """

    radius: float
    bend_radius: float

    def __post_init__(self):
        check_positive_number(self.radius, "radius")
        check_positive_number(self.bend_radius, "bend_radius")

    def _frame(self, s: np.ndarray, angle: float):
        """Axis point, tangent and front normal at axial arc lengths ``s`` (n,)."""
        r_b = self.bend_radius
        half = 0.5 * angle
        theta = np.clip(s / r_b, -half, half)
        tangent = np.column_stack([np.cos(theta), np.zeros_like(s), -np.sin(theta)])
        front = np.column_stack([np.sin(theta), np.zeros_like(s), np.cos(theta)])
        on_arc = np.column_stack(
            [r_b * np.sin(theta), np.zeros_like(s), -self.radius - r_b * (1.0 - np.cos(theta))]
        )
        beyond = s - r_b * theta  # arc length past the joint's end, along the straight part
        return on_arc + beyond[:, None] * tangent, tangent, front

    def skin(self, s: np.ndarray, psi: np.ndarray, angle: float, lift: float = 0.0):
        """Points of the skin, shape (n, 3): ``s`` along the axis from the knee's
        centre (mm), ``psi`` round it from the front (radians), at flexion ``angle``
        (radians), ``lift`` outside it (mm)."""
        s = np.asarray(s, dtype=float)
        centre, _, front = self._frame(s, angle)
        side = np.array([0.0, 1.0, 0.0])
        r = self.radius + lift
        return centre + r * (np.cos(psi)[:, None] * front + np.sin(psi)[:, None] * side)

    def moved(self, points: np.ndarray, s: np.ndarray, old: float, new: float) -> np.ndarray:
        """Points carried rigidly with the leg's cross-section at ``s`` from flexion
        ``old`` to ``new``: where a shape near the skin goes as the knee bends."""
        c0, t0, f0 = self._frame(s, old)
        c1, t1, f1 = self._frame(s, new)
        rel = points - c0
        along, out = np.sum(rel * t0, axis=1), np.sum(rel * f0, axis=1)
        return c1 + along[:, None] * t1 + out[:, None] * f1 + rel[:, 1:2] * [[0.0, 1.0, 0.0]]

    def gap(self, points: np.ndarray, angle: float) -> tuple[np.ndarray, np.ndarray]:
        """Distance of ``points`` (n, 3) outside the skin (mm; < 0 inside the leg) and
        the outward unit normals (n, 3), at flexion ``angle``."""
        p = np.asarray(points, dtype=float)
        r_b, half = self.bend_radius, 0.5 * angle
        ends = np.array([-r_b * half, r_b * half])
        c_end, t_end, _ = self._frame(ends, angle)
        best = np.full(len(p), np.inf)
        nearest = np.zeros_like(p)
        # the straight parts: rays from the joint's ends, thigh backwards, shin on
        for c, t in ((c_end[0], -t_end[0]), (c_end[1], t_end[1])):
            lam = np.maximum((p - c) @ t, 0.0)
            q = c + lam[:, None] * t
            d = np.linalg.norm(p - q, axis=1)
            closer = d < best
            best[closer], nearest[closer] = d[closer], q[closer]
        if angle > 0.0:
            # the arc through the joint, centred behind the knee
            o = np.array([0.0, 0.0, -self.radius - r_b])
            beta = np.arctan2(p[:, 0] - o[0], p[:, 2] - o[2])
            on = np.abs(beta) <= half
            q = o + r_b * np.column_stack([np.sin(beta), np.zeros(len(p)), np.cos(beta)])
            d = np.linalg.norm(p - q, axis=1)
            closer = on & (d < best)
            best[closer], nearest[closer] = d[closer], q[closer]
        normal = (p - nearest) / np.maximum(best, 1e-12)[:, None]
        return best - self.radius, normal


@dataclass(frozen=True, eq=False)
class KneeState:
    """One converged equilibrium of the heater on the knee.

    Attributes
    ----------
    angle : float
        Flexion (radians).
    u : ndarray
        The shell's unknowns (positions (n, 3) flattened, then free-edge angles).
    iterations : int
        Newton iterations of its step.
    """

    angle: float
    u: np.ndarray = field(repr=False)
    iterations: int


class KneeModel:
    """A precursor meshed for the 3D model, laid on a knee and bonded at its corners.

    Parameters
    ----------
    precursor : Precursor
    knee : Knee
    youngs_modulus, poisson, thickness : float
        MPa, -, mm.
    bond_radius : float
        Radius of each bonded patch (mm).
    bonds : {"corners", "ends"}
        Where the patches are: round the outline's four corners, or round the
        middles of its two ends (where a grip holds a stretched sheet).
    refinement : int
        Mesh refinement (:func:`kirigami_cli.geometry.sheet_mesh.mesh_precursor`).
    """

    def __init__(
        self,
        precursor: Precursor,
        knee: Knee,
        *,
        youngs_modulus: float,
        poisson: float,
        thickness: float,
        bond_radius: float,
        bonds: str = "corners",
        refinement: int = 1,
    ):
        check_positive_number(youngs_modulus, "youngs_modulus")
        check_positive_number(thickness, "thickness")
        check_positive_number(bond_radius, "bond_radius")
        check_poisson(poisson)
        self.precursor, self.knee = precursor, knee
        self.mesh = mesh_precursor(precursor, refinement)
        v = self.mesh.vertices
        self.energy = ShellEnergy(v, self.mesh.triangles, youngs_modulus, poisson, thickness)
        self.thickness = float(thickness)
        x0, _, x1, _ = precursor.bounds
        self.s = v[:, 0] - 0.5 * (x0 + x1)  # along the leg, from the knee's centre
        self.psi = v[:, 1] / knee.radius  # round it, from the front
        if bonds not in BONDS:
            raise ValueError(f"bonds must be one of {BONDS} (got {bonds!r})")
        self.bonds = bonds
        self.anchors = _corners(precursor.outline) if bonds == "corners" else _ends(v)
        bonded = np.unique(
            np.concatenate(
                [np.flatnonzero(np.hypot(*(v - c).T) <= bond_radius) for c in self.anchors]
            )
        )
        if bonded.size < 12:
            raise DesignError(
                f"the bonded patches ({bond_radius:g} mm round each anchor) hold only "
                f"{bonded.size} points of the mesh: make them larger"
            )
        self.bonded = bonded
        self.fixed = (3 * bonded[:, None] + np.arange(3)).ravel()
        mask = np.ones(self.energy.size, dtype=bool)
        mask[self.fixed] = False
        self.free = np.flatnonzero(mask)
        # each vertex's share of the area, for its contact stiffness
        share = np.zeros(len(v))
        np.add.at(share, self.mesh.triangles.ravel(), np.repeat(self.energy.area / 3.0, 3))
        w = precursor.ribbon_width
        self.contact_k = CONTACT_STIFFNESS * youngs_modulus * self.thickness * share / w**2
        self._diag = _diagonal_slots(self.energy.hessian(self.energy.flat_state()), len(v))
        self._block: FreeBlock | None = None
        self.force_tol = 1e-9 * youngs_modulus * self.thickness * float(np.ptp(v[:, 0]))
        self.angle = 0.0
        self.states = [KneeState(0.0, self._laid(0.0), 0)]

    def _laid(self, angle: float) -> np.ndarray:
        """The sheet lying on the skin at ``angle`` (every point at its own place)."""
        u = self.energy.flat_state()
        u[: 3 * self.energy.n] = self.knee.skin(
            self.s, self.psi, angle, 0.5 * self.thickness
        ).ravel()
        return u

    # -- energy with contact -------------------------------------------------------

    def _contact(self, u: np.ndarray):
        x = self.energy.positions(u)
        gap, normal = self.knee.gap(x, self.angle)
        depth = np.minimum(gap - 0.5 * self.thickness, 0.0)
        return depth, normal

    def total_energy(self, u: np.ndarray) -> float:
        e_m, e_b = self.energy.energy(u)
        depth, _ = self._contact(u)
        return e_m + e_b + 0.5 * float(self.contact_k @ depth**2)

    def gradient(self, u: np.ndarray) -> np.ndarray:
        g = self.energy.gradient(u)
        depth, normal = self._contact(u)
        g[: 3 * self.energy.n] += ((self.contact_k * depth)[:, None] * normal).ravel()
        return g

    def hessian(self, u: np.ndarray) -> sp.csr_matrix:
        h = self.energy.hessian(u)
        depth, normal = self._contact(u)
        # Gauss-Newton: k n n^T where the point is inside (the normal's turning is left out)
        k = np.where(depth < 0.0, self.contact_k, 0.0)
        h.data[self._diag] += (k[:, None, None] * normal[:, :, None] * normal[:, None, :]).ravel()
        return h

    # -- continuation --------------------------------------------------------------

    def solve(self, angle: float) -> KneeState:
        """Equilibrium at flexion ``angle`` (radians), continued from the last one below.

        Raises
        ------
        DesignError
            If the continuation cannot reach the angle even in tiny steps.
        """
        if not (np.isfinite(angle) and angle >= 0.0):
            raise ValueError(f"angle must be finite and >= 0 (got {angle!r})")
        state = max((s for s in self.states if s.angle <= angle), key=lambda s: s.angle)
        if state.angle == 0.0 and state.iterations == 0:
            state = self._step(state, 0.0)
            self.states = [state]
        step = MAX_STEP
        while state.angle < angle:
            target = min(angle, state.angle + step)
            try:
                state = self._step(state, target)
                self.states.append(state)
                progress.report(
                    f"3D model on the knee: {math.degrees(state.angle):.1f} of "
                    f"{math.degrees(angle):.1f} degrees"
                )
                step = min(MAX_STEP, 1.5 * step)
            except ConvergenceError:
                step *= 0.5
                if step < MIN_STEP:
                    raise DesignError(
                        "the 3D model could not follow the sheet on the knee past "
                        f"{math.degrees(state.angle):.1f} degrees"
                    ) from None
        return state

    def _step(self, state: KneeState, angle: float) -> KneeState:
        n = self.energy.n
        u = state.u.copy()
        x = self.knee.moved(self.energy.positions(u), self.s, state.angle, angle)
        u[: 3 * n] = x.ravel()
        # the bonded patches sit on the skin where they are bonded
        laid = self._laid(angle)
        u[self.fixed] = laid[self.fixed]
        self.angle = angle
        if self._block is None:
            self._block = FreeBlock(self.hessian(u), self.free)
        res = minimize(
            self.total_energy,
            self.gradient,
            self.hessian,
            u,
            self.free,
            tol=self.force_tol,
            max_iter=ITERATIONS,
            step_size=0.1 * self.precursor.ribbon_width,
            block=self._block,
        )
        return KneeState(angle, res.u, res.iterations)


def _edge_strain(loop: np.ndarray, bonded: np.ndarray, rest: np.ndarray, x: np.ndarray):
    """Largest stretch of the outline's free runs, each from a bonded point to the next."""
    held = np.isin(loop, bonded)
    if not held.any():
        raise ValueError("no bonded point on the outline")
    start = int(np.flatnonzero(held)[0])
    ring = np.roll(loop, -start)
    marks = np.flatnonzero(np.isin(ring, bonded))
    ring = np.append(ring, ring[0])
    worst = 0.0
    for a, b in zip(marks, np.append(marks[1:], len(ring) - 1), strict=True):
        if b - a < 2:
            continue  # two bonded points side by side: no free run between them
        run = ring[a : b + 1]
        flat = np.sum(np.linalg.norm(np.diff(rest[run], axis=0), axis=1))
        now = np.sum(np.linalg.norm(np.diff(x[run], axis=0), axis=1))
        worst = max(worst, float(now / flat - 1.0))
    return worst


def _ends(vertices: np.ndarray) -> np.ndarray:
    """The middles of the sheet's two ends, where the grip axis leaves it (2, 2)."""
    x0, x1 = vertices[:, 0].min(), vertices[:, 0].max()
    out = []
    for x in (x0, x1):
        ys = vertices[np.abs(vertices[:, 0] - x) <= 1e-9 * (x1 - x0), 1]
        out.append([x, 0.5 * (ys.min() + ys.max())])
    return np.array(out)


def _corners(outline: np.ndarray) -> np.ndarray:
    """The outline's four corners: its points furthest towards each diagonal (4, 2)."""
    out = []
    for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
        out.append(outline[int(np.argmax(sx * outline[:, 0] + sy * outline[:, 1]))])
    return np.array(out)


def _diagonal_slots(pattern: sp.csr_matrix, n: int) -> np.ndarray:
    """Where each vertex's 3 x 3 block of positions sits in ``pattern.data``, (9 n,)
    in the order vertex, row, column."""
    base = 3 * np.arange(n)[:, None, None]
    rows, cols = np.broadcast_arrays(base + np.arange(3)[:, None], base + np.arange(3)[None, :])
    rows, cols = rows.ravel(), cols.ravel()
    slots = np.empty(rows.size, dtype=np.int64)
    for k, (r, c) in enumerate(zip(rows, cols, strict=True)):
        start, end = pattern.indptr[r], pattern.indptr[r + 1]
        hit = np.flatnonzero(pattern.indices[start:end] == c)
        if hit.size != 1:
            raise ValueError(f"the Hessian's pattern has no entry ({r}, {c})")
        slots[k] = start + hit[0]
    return slots


#: A point of the sheet within this of the skin (mm) lies on it.
ON_SKIN = 0.5


@dataclass(frozen=True, eq=False)
class KneeMeasure:
    """How a solved state sits on the knee.

    Attributes
    ----------
    angle : float
        Flexion (degrees).
    skin_strain : float
        Strain of the skin along the front line between the bonded corners: how
        far the knee stretches the sheet.
    gap_median, gap_p95, gap_max : float
        Distance of the sheet's mid-surface from the skin, less half its thickness
        (mm): its median, 95th percentile and largest over the mesh's points.
    on_skin : float
        Share of the sheet's area within ``ON_SKIN`` of the skin.
    peak_ribbons, peak_band : PeakStrain
        Largest principal strain (membrane and bending, either face) in the
        ribbons and in the band, away from the slits' tips and the bonds' zones.
    peak_bonds : PeakStrain
        The same within ``GRIP_ZONE`` band widths of a bonded patch, where the rigid
        bond's edge concentrates strain (reported apart, as a grip's zone is).
    edge_strain : float
        The largest stretch of the outline between two bonded patches (its length
        now against flat, less one): how far the band along it must stretch.
        Mesh-independent where the peaks are not (a band no wider than the slits'
        tip zones has no triangle away from them).
    energy : float
        Elastic energy of the sheet, membrane and bending (N mm).
    positions : ndarray, shape (n, 3)
        The mesh's points (mm).
    gap : ndarray, shape (n,)
        Each point's gap (mm).
    """

    angle: float
    skin_strain: float
    gap_median: float
    gap_p95: float
    gap_max: float
    on_skin: float
    peak_ribbons: PeakStrain
    peak_band: PeakStrain
    peak_bonds: PeakStrain
    edge_strain: float
    energy: float
    positions: np.ndarray = field(repr=False)
    gap: np.ndarray = field(repr=False)


def measure(model: KneeModel, state: KneeState) -> KneeMeasure:
    """Measure a solved state of ``model``."""
    e, mesh, knee = model.energy, model.mesh, model.knee
    x = e.positions(state.u)
    gap = knee.gap(x, state.angle)[0] - 0.5 * model.thickness
    s_lo, s_hi = model.s[model.bonded].min(), model.s[model.bonded].max()
    line = np.linspace(s_lo, s_hi, 2001)
    front = knee.skin(line, np.zeros_like(line), state.angle)
    skin_strain = float(np.sum(np.linalg.norm(np.diff(front, axis=0), axis=1)) / (s_hi - s_lo) - 1)
    tri = mesh.triangles
    on = np.all(gap[tri] <= ON_SKIN, axis=1)
    membrane = e.membrane_strain(state.u)
    curv = e.curvature(state.u)
    half_t = 0.5 * model.thickness
    bending = half_t * np.max(np.abs(np.linalg.eigvalsh(curv)), axis=1)
    rest = mesh.vertices
    centroid = rest[tri].mean(axis=1)
    width = model.precursor.boundary_width
    ends = np.array([(s.x, y) for s in model.precursor.slits for y in (s.y_start, s.y_end)])
    # a bonded patch is held rigidly, as a grip's jaw is: its edge is a singularity of
    # the model whose field dies out within a few band widths (the grip zone's rule)
    at_bond = _distance(centroid, rest[model.bonded]) <= GRIP_ZONE * width
    away = (_distance(centroid, ends) > TIP_ZONE * width) & ~at_bond
    in_ribbon = mesh.ribbon_of >= 0
    peaks = [
        _peak(membrane + half_t * curv, membrane - half_t * curv, membrane, bending, centroid, m)
        for m in (in_ribbon & away, ~in_ribbon & away, at_bond)
    ]
    return KneeMeasure(
        angle=math.degrees(state.angle),
        skin_strain=skin_strain,
        gap_median=float(np.median(gap)),
        gap_p95=float(np.percentile(gap, 95)),
        gap_max=float(gap.max()),
        on_skin=float(e.area[on].sum() / e.area.sum()),
        peak_ribbons=peaks[0],
        peak_band=peaks[1],
        peak_bonds=peaks[2],
        edge_strain=_edge_strain(mesh.outer_loop, model.bonded, rest, x),
        energy=float(sum(e.energy(state.u))),
        positions=x.copy(),
        gap=gap,
    )
