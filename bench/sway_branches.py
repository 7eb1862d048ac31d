"""The 3D model's sway: the mesh's part in it, and the symmetric state it leaves.

Run:  .venv/bin/python bench/sway_branches.py TARGET.toml ...

For each target's affine design, held at points (the 3D model's default), at its
eps_re:

* the default mesh (the one the 3D model uses): the sway (mm; the largest
  distance of a vertex from the mirror image of its mirror vertex) and the
  surface distance to the target (% of length);
* a mesh symmetric about the X axis, triangles included (``ShellModel(...,
  mirrored_mesh=True)``): the same, and the first strain of the continuation at which
  the sheet sways by more than 1 micrometre, where on this mesh only an
  instability of the sheet can break its symmetry;
* on that mesh, the symmetric state itself, followed from the last strain at
  which the sheet was symmetric by Newton's method restricted to mirror-symmetric
  positions (each step projected onto them), which also converges to a saddle:
  its energy against the swayed state's, the count of negative eigenvalues of
  the stiffness there (0: stable) and the lowest two, and its surface distance.

A few minutes per target; a Markdown table on stdout.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import scipy.sparse.linalg as spla

from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.design.verify import TargetShape, compare
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics.shell import ShellModel, shell_prediction
from kirigami_cli.mechanics.shell.model import ShellState
from kirigami_cli.mechanics.shell.prediction import _sway, mirror_image

#: Newton iterations per strain step on the symmetric branch, and its step.
SYMMETRIC_ITERATIONS = 80
SYMMETRIC_STEP = 0.01

#: Sway (mm) above which the continuation has left the symmetric state.
BROKEN = 1e-3


def model(precursor, sheet, mirrored: bool) -> ShellModel:
    """The 3D model of ``precursor``, meshed as the 3D model does or mirrored."""
    return ShellModel(
        precursor,
        youngs_modulus=sheet.material.youngs_modulus,
        poisson=sheet.material.poisson,
        thickness=sheet.thickness,
        mirrored_mesh=mirrored,
    )


def symmetrized(sm: ShellModel, u: np.ndarray) -> np.ndarray:
    """``u`` with its positions averaged with their mirror image."""
    n = sm.mesh.vertices.shape[0]
    x = u[: 3 * n].reshape(n, 3)
    out = u.copy()
    out[: 3 * n] = (0.5 * (x + mirror_image(x, sm.mesh.mirror))).ravel()
    return out


def symmetric_branch(sm: ShellModel, start: ShellState, strain: float):
    """Newton on mirror-symmetric positions from ``start`` to ``strain``: the state
    and the largest force left (N)."""
    u = symmetrized(sm, start.u)
    block = sm._free_block(sm.energy.hessian(u))
    steps = np.arange(start.strain + SYMMETRIC_STEP, strain, SYMMETRIC_STEP).tolist()
    worst = 0.0
    for eps in [*steps, strain]:
        u[sm.fixed] = sm.grip_values(eps)[sm.fixed]
        for _ in range(SYMMETRIC_ITERATIONS):
            g = sm._gradient(u)[sm.free]
            if np.max(np.abs(g)) <= sm.force_tol:
                break
            step = -block.factor(sm.energy.hessian(u)).solve(g)
            # no line search (a saddle is not a minimum): cap the step instead
            cap = 0.5 * sm.precursor.ribbon_width / max(float(np.max(np.abs(step))), 1e-300)
            u[sm.free] += min(1.0, cap) * step
            u = symmetrized(sm, u)
        worst = max(worst, float(np.max(np.abs(sm._gradient(u)[sm.free]))))
    return ShellState(strain, u, sm.reaction(u), 0), worst


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="+", type=Path)
    args = parser.parse_args()
    print(
        "| target | eps_re | default mesh: sway (mm), surface (%) | mirrored mesh: sway (mm), "
        "surface (%), sways from eps | symmetric state: surface (%), energy over the swayed "
        "one, negative eigenvalues, lowest two (N/mm) | largest force left (N) | time (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for path in args.targets:
        t0 = time.perf_counter()
        target = load_target(path)
        design = make_design(target, Options(method="affine", verify=False))
        mp, precursor = design.mapping, design.precursor
        shape = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
        cells = []
        for mirrored in (False, True):
            sm = model(precursor, target.sheet, mirrored)
            state = sm.solve(mp.eps_re)
            pred = shell_prediction(sm, state)
            score = compare(shape, pred, precursor.cap_lengths).error.score
            cell = f"{pred.sway:.2f}, {score:.2f}"
            if mirrored:
                sways = [
                    _sway(sm.energy.positions(s.u), sm.mesh.mirror, sm.mesh.vertices)[0]
                    for s in sm.states
                ]
                broken = [s.strain for s, w in zip(sm.states, sways, strict=True) if w > BROKEN]
                cell += f", {broken[0]:.3f}" if broken else ", never"
                last = max(
                    (s for s, w in zip(sm.states, sways, strict=True) if w <= BROKEN),
                    key=lambda s: s.strain,
                )
                swayed_energy = sm.total_energy(state.u)
            cells.append(cell)
        sym, force = symmetric_branch(sm, last, mp.eps_re)
        hessian = sm.energy.hessian(sym.u)
        negative = sm._free_block(hessian).factor(hessian).negative
        free = hessian[sm.free][:, sm.free]
        lowest = np.sort(
            spla.eigsh(free, k=2, sigma=-1e-3, which="LM", v0=np.linspace(1, 2, free.shape[0]))[0]
        )
        sym_score = compare(shape, shell_prediction(sm, sym), precursor.cap_lengths).error.score
        excess = 100.0 * (sm.total_energy(sym.u) / swayed_energy - 1.0)
        print(
            f"| {path.stem} | {mp.eps_re:.4f} | {cells[0]} | {cells[1]} | {sym_score:.2f}, "
            f"{excess:+.1f} %, {negative}, {lowest[0]:.2e} / {lowest[1]:.2e} | {force:.1e} | "
            f"{time.perf_counter() - t0:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
