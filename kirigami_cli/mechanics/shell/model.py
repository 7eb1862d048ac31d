"""The 3D model: the whole cut sheet as a discrete shell, stretched by its grips.

The precursor's material (outline minus the slits' slots, solid caps included)
is meshed (:mod:`kirigami_cli.geometry.sheet_mesh`) and every vertex is free in
3D (:mod:`~kirigami_cli.mechanics.shell.energy`). The grips hold the material
within ``grip_depth`` of each X-extreme rigidly (position and orientation) and
move apart along X; the strain is followed from 0 by continuation with a tangent
predictor, each step solved by Newton to a stable equilibrium
(:mod:`~kirigami_cli.mechanics.shell.solver`). A small out-of-plane load on each
ribbon (a thousandth of its Euler load) picks the side it pops to: up (+z) by
default, or as set per ribbon. That small push does not hold a ribbon against
neighbours that pop the other way (a unit of a multi-unit sheet set down between
units set up is carried up with them), so with ``press`` the sheet is stretched
with each ribbon pressed to its side by ``PRESS`` of its Euler load, as an
experimenter presses a region by hand, and the press is released at each strain
asked for (in steps, at fixed grips) before the state is reported.

Units: mm, MPa, N, N*mm.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from kirigami_cli import progress
from kirigami_cli.defaults import GRIPS
from kirigami_cli.errors import ConvergenceError, DesignError
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.geometry.sheet_mesh import SheetMesh, mesh_precursor
from kirigami_cli.mechanics.arguments import check_poisson, check_positive_number
from kirigami_cli.mechanics.shell.energy import ShellEnergy
from kirigami_cli.mechanics.shell.solver import FreeBlock, NewtonResult, minimize

__all__ = ["GRIPS", "ShellModel", "ShellState"]

#: Largest strain step of the continuation; a failed step is halved.
MAX_STEP = 0.05

#: First step from the flat sheet.
FIRST_STEP = 0.005

#: Newton iterations of a continuation step, and of a step across a fold.
STEP_ITERATIONS = 40
SNAP_ITERATIONS = 400

#: Smallest step before the continuation gives up.
MIN_STEP = 1e-4

#: Height of the bow each ribbon starts from, as a share of its length.
BUMP = 0.01

#: Imperfection load on a ribbon as a share of its Euler load.
IMPERFECTION = 1e-3

#: Press on a ribbon set to a side, as a share of its Euler load (``press``), and
#: the shares of it the release steps down through to IMPERFECTION.
PRESS = 1.0
RELEASE = (0.3, 0.1, 0.03, 0.01)


@dataclass(frozen=True, eq=False)
class ShellState:
    """One converged equilibrium.

    Attributes
    ----------
    strain : float
    u : ndarray
        Unknowns: positions (n, 3) flattened, then the free-edge angles.
    grip_force : float
        Force the grips pull with along X (N), the reaction at the right grip.
    iterations : int
        Newton iterations of the last step.
    """

    strain: float
    u: np.ndarray = field(repr=False)
    grip_force: float
    iterations: int
    result: NewtonResult | None = field(default=None, repr=False)


def _grip_points(v, x0, x1, tol):
    """Where the grip axis leaves the sheet: the middle of each X-extreme's vertices."""
    out = []
    for x in (x0, x1):
        ys = v[np.abs(v[:, 0] - x) <= tol, 1]
        out.append(np.array([x, 0.5 * (ys.min() + ys.max())]))
    return out


class ShellModel:
    """A precursor meshed for the 3D model, with one material and grip condition.

    Parameters
    ----------
    precursor : Precursor
    youngs_modulus, poisson, thickness : float
        MPa, -, mm.
    refinement : int
        Mesh refinement (:func:`kirigami_cli.geometry.sheet_mesh.mesh_precursor`).
    grip : {"point", "jaw", "clamp"}
    grip_size : float, optional
        Radius of the held patch round each grip point (``point``; default the
        boundary width), depth of the jaws' faces (``jaw``: a held patch of the
        boundary width, and everything within this depth of an end kept in the grip
        plane, free to slide in it; default twice the boundary width) or depth of
        the clamp (``clamp``; default the boundary width), mm.
    pop : ndarray of {+1, -1}, optional
        Side each ribbon pops to (+1 up, +z; -1 down; 0 no preference: the
        neighbours and the mechanics decide); default all up.
    press : bool
        Stretch with the ribbons pressed to their sides (``PRESS`` of their Euler
        load) and release the press at each strain asked for (see above).
    mirrored_mesh : bool
        Mesh a sheet symmetric about the X axis symmetric to the last triangle
        (``mesh_precursor(..., mirrored=True)``; docs/shell-model.md, "Sway").
    """

    def __init__(
        self,
        precursor: Precursor,
        *,
        youngs_modulus: float,
        poisson: float,
        thickness: float,
        refinement: int = 1,
        grip: str = "point",
        grip_size: float | None = None,
        pop: np.ndarray | None = None,
        press: bool = False,
        mirrored_mesh: bool = False,
    ):
        check_positive_number(youngs_modulus, "youngs_modulus")
        check_positive_number(thickness, "thickness")
        check_poisson(poisson)
        if grip not in GRIPS:
            raise ValueError(f"grip must be one of {GRIPS} (got {grip!r})")
        self.precursor = precursor
        self.refinement = refinement
        self.mesh: SheetMesh = mesh_precursor(precursor, refinement, mirrored=mirrored_mesh)
        self.energy = ShellEnergy(
            self.mesh.vertices, self.mesh.triangles, youngs_modulus, poisson, thickness
        )
        self.thickness = float(thickness)
        self.grip = grip
        default_size = (2.0 if grip == "jaw" else 1.0) * precursor.boundary_width
        size = default_size if grip_size is None else float(grip_size)
        check_positive_number(size, "grip_size")
        self.grip_size = size
        v = self.mesh.vertices
        x0, _, x1, _ = precursor.bounds
        self.x_span = x1 - x0
        self.x_centre = 0.5 * (x0 + x1)
        tol = 1e-9 * self.x_span
        if grip == "clamp":
            left = np.flatnonzero(v[:, 0] <= x0 + size + tol)
            right = np.flatnonzero(v[:, 0] >= x1 - size - tol)
        else:
            patch = precursor.boundary_width if grip == "jaw" else size
            left, right = (
                np.flatnonzero(np.hypot(*(v - point).T) <= patch + tol)
                for point in _grip_points(v, x0, x1, tol)
            )
        self.left, self.right = left, right
        fixed = [3 * left[:, None] + np.arange(3), 3 * right[:, None] + np.arange(3)]
        if grip == "jaw":
            # the jaws' faces: everything within the grip size of an end stays in the
            # grip plane (z = 0), free to slide in it
            faces = np.flatnonzero((v[:, 0] <= x0 + size + tol) | (v[:, 0] >= x1 - size - tol))
            fixed.append(3 * faces[:, None] + 2)
        self.fixed = np.unique(np.concatenate([f.ravel() for f in fixed]))
        mask = np.ones(self.energy.size, dtype=bool)
        mask[self.fixed] = False
        self.free = np.flatnonzero(mask)
        self._block: FreeBlock | None = None
        # the grips move X apart; everything else they hold stays at rest
        self._grip_dx = np.zeros(self.energy.size)
        self._grip_dx[3 * left] = -0.5 * self.x_span
        self._grip_dx[3 * right] = 0.5 * self.x_span
        n_r = len(self.mesh.centre_lines)
        sides = np.ones(n_r) if pop is None else np.asarray(pop, dtype=float)
        if sides.shape != (n_r,) or not np.all(np.isin(sides, (-1.0, 0.0, 1.0))):
            raise ValueError(f"pop must hold +1, -1 or 0 for each of the {n_r} ribbons")
        self.pop = sides
        self.press = bool(press)
        self.load = self._imperfection(PRESS if self.press else IMPERFECTION)
        self.force_tol = 1e-9 * youngs_modulus * self.thickness * self.x_span
        self.states: list[ShellState] = [ShellState(0.0, self._bumped(), 0.0, 0)]

    # -- set-up -----------------------------------------------------------------

    def _imperfection(self, share_of_euler: float = IMPERFECTION):
        """Out-of-plane load (N) on each ribbon: ``share_of_euler`` of its Euler load
        (default IMPERFECTION), to its side."""
        load = np.zeros(self.energy.size)
        tri = self.mesh.triangles
        d = self.energy.bending_stiffness
        for r, ribbon in enumerate(self.precursor.ribbons):
            mine = np.flatnonzero(self.mesh.ribbon_of == r)
            if mine.size == 0:
                continue
            euler = np.pi**2 * d * ribbon.width / ribbon.length**2
            area = self.energy.area[mine]
            share = share_of_euler * euler * self.pop[r] * area / area.sum() / 3.0
            np.add.at(load, 3 * tri[mine].ravel() + 2, np.repeat(share, 3))
        return load

    def _bumped(self) -> np.ndarray:
        """The flat sheet with each ribbon bowed by BUMP of its length to its side:
        the start of the continuation, on the chosen side of every bifurcation."""
        u = self.energy.flat_state()
        v = self.mesh.vertices
        tri = self.mesh.triangles
        for r, ribbon in enumerate(self.precursor.ribbons):
            mine = np.unique(tri[self.mesh.ribbon_of == r])
            s = (v[mine, 1] - ribbon.y_start) / ribbon.length
            u[3 * mine + 2] = BUMP * ribbon.length * self.pop[r] * np.sin(np.pi * s) ** 2
        return u

    # -- energy with the load ---------------------------------------------------

    def total_energy(self, u: np.ndarray) -> float:
        e_m, e_b = self.energy.energy(u)
        return e_m + e_b - float(self.load @ u)

    def _gradient(self, u):
        return self.energy.gradient(u) - self.load

    def grip_values(self, strain: float) -> np.ndarray:
        """Unknowns the grips prescribe at ``strain`` (only ``fixed`` entries count)."""
        return self.energy.flat_state() + strain * self._grip_dx

    # -- continuation --------------------------------------------------------------

    def solve(self, strain: float) -> ShellState:
        """Equilibrium at ``strain``, continued from the nearest lower solved strain.

        Raises
        ------
        ConvergenceError
            If the continuation cannot reach the strain even in tiny steps.
        """
        if not np.isfinite(strain) or strain < 0:
            raise ValueError(f"strain must be finite and >= 0 (got {strain!r})")
        below = [s for s in self.states if s.strain <= strain]
        state = max(below, key=lambda s: s.strain)
        # the first steps cross every ribbon's buckling point: start short
        step = MAX_STEP if state.strain > 0 else FIRST_STEP
        failures = 0
        rescued = False
        while state.strain < strain:
            target = min(strain, state.strain + step)
            # twice failed from the same state: a fold (snap-through) lies ahead, and
            # the next equilibrium is far away; give Newton the time to get there,
            # and so on the last try before the step would fall below MIN_STEP, but
            # not on two such tries running (tiny steps could then crawl forever)
            last_try = step < 2.0 * MIN_STEP and not rescued
            snap = failures >= 2 or last_try
            try:
                state = self._step(state, target, SNAP_ITERATIONS if snap else STEP_ITERATIONS)
                progress.report(f"3D model: eps = {state.strain:.4f} of {strain:.4f}")
                # only the newest state keeps its factorisation (for the next predictor)
                self.states = [replace(s, result=None) for s in self.states] + [state]
                # a step that took many iterations was too long for the predictor
                step = min(MAX_STEP, step * (1.5 if state.iterations <= 8 else 0.7))
                rescued = last_try and failures < 2
                failures = 0
            except ConvergenceError:
                step *= 0.5
                failures += 1
                if step < MIN_STEP:
                    raise DesignError(
                        f"the 3D model could not follow the sheet past eps = {state.strain:.4f}"
                    ) from None
        return self._released(state) if self.press else state

    def _released(self, state: ShellState) -> ShellState:
        """``state`` (pressed) with the press lifted step by step to the imperfection
        load, the grips held; the pressed state stays the continuation's."""
        pressed = self.load
        u, iterations = state.u, 0
        try:
            for share in [PRESS * r for r in RELEASE] + [IMPERFECTION]:
                self.load = self._imperfection(share)
                res = self._equilibrium(u, SNAP_ITERATIONS)
                u, iterations = res.u, iterations + res.iterations
            return ShellState(state.strain, u, self.reaction(u), iterations, None)
        except ConvergenceError as exc:
            raise DesignError(
                f"the 3D model could not release the press at eps = {state.strain:.4f}"
            ) from exc
        finally:
            self.load = pressed

    def _step(self, state: ShellState, strain: float, max_iter: int) -> ShellState:
        e = self.energy
        u = state.u.copy()
        du_fixed = (strain - state.strain) * self._grip_dx[self.fixed]
        # tangent predictor: the free unknowns follow the grips to first order
        if state.result is None:
            h = e.hessian(u)
            fac = self._free_block(h).factor(h)
        else:
            h, fac = state.result.hessian, state.result.factor
        if fac.lu is not None and fac.negative == 0:
            u[self.free] -= fac.solve(h[self.free][:, self.fixed] @ du_fixed)
        u[self.fixed] = self.grip_values(strain)[self.fixed]
        res = self._equilibrium(u, max_iter)
        return ShellState(strain, res.u, self.reaction(res.u), res.iterations, res)

    def _equilibrium(self, u: np.ndarray, max_iter: int) -> NewtonResult:
        """Newton from ``u`` to the nearest stable equilibrium under the current load,
        the grips' unknowns held."""
        return minimize(
            self.total_energy,
            self._gradient,
            self.energy.hessian,
            u,
            self.free,
            tol=self.force_tol,
            max_iter=max_iter,
            step_size=0.1 * self.precursor.ribbon_width,
            block=self._block,
        )

    def _free_block(self, hessian) -> FreeBlock:
        # one for the model's lifetime: the Hessian's pattern and the free set are fixed
        if self._block is None:
            self._block = FreeBlock(hessian, self.free)
        return self._block

    def reaction(self, u: np.ndarray) -> float:
        """Force (N) the right grip pulls with along X in the state ``u``."""
        return float(np.sum(self.energy.gradient(u)[3 * self.right]))
