"""Force against grip displacement of the three Fig. 1 sheets (the paper's Fig. 1g).

The 3D model follows each sheet from flat to past its Fig. 1 strain (circle 0.30,
square 0.65, biconcave 1.47) and reports the grip force at every step; the planar
energy model's force is the derivative of its energy along the same path
(central differences), for comparison. The paper's curves are J-shaped: the
force first rises about linearly (the ribbons bend), then steeply (the boundary
band stretches); the circle is the stiffest and the least stretchable, the
biconcave the most compliant and the most stretchable.

Usage::

    python bench/fig1_forces.py [--refinement 1] OUT

writes OUT.csv (kind, model, strain, displacement_mm, force_n) and OUT.png.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

from kirigami_cli.errors import DesignError
from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor, predict
from kirigami_cli.mechanics.shell import ShellModel

#: Each sheet's Fig. 1 strain, and how far past it the curve goes.
SHEETS = {"circle": 0.30, "square": 0.65, "biconcave": 1.47}
PAST = 1.2


def shell_curve(kind: str, top: float, refinement: int) -> list[tuple[float, float]]:
    """(strain, grip force) at every continuation step of the 3D model."""
    model = ShellModel(basic_precursor(kind), refinement=refinement, **PAPER_SHEET)
    model.solve(top)
    return [(s.strain, s.grip_force) for s in sorted(model.states, key=lambda s: s.strain)]


def energy_curve(kind: str, top: float, count: int = 41) -> list[tuple[float, float]]:
    """(strain, dE/d(displacement)) of the planar energy model, as far as it reaches
    (its inextensible boundary is pulled straight at some strain)."""
    preds = []
    for eps in np.linspace(0.0, top, count):
        try:
            preds.append(predict(basic_precursor(kind), eps, start=preds[-1] if preds else None,
                                 **PAPER_SHEET))  # fmt: skip
        except DesignError:
            break
    strains = np.array([p.strain for p in preds])
    energy = np.array([p.energy for p in preds])
    span = float(np.ptp(basic_precursor(kind).outline[:, 0]))
    force = np.gradient(energy, strains * span)
    return list(zip(strains.tolist(), force.tolist(), strict=True))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="output path without extension")
    ap.add_argument("--refinement", type=int, default=1)
    ap.add_argument("--chart-only", action="store_true", help="redraw OUT.png from OUT.csv")
    args = ap.parse_args(argv)
    if args.chart_only:
        with open(args.out.with_suffix(".csv"), newline="") as fh:
            rows = [(r[0], r[1], *map(float, r[2:])) for r in list(csv.reader(fh))[1:]]
        chart(rows, args.out.with_suffix(".png"), args.refinement)
        return 0
    rows = []
    for kind, strain in SHEETS.items():
        span = float(np.ptp(basic_precursor(kind).outline[:, 0]))
        top = PAST * strain
        start = time.perf_counter()
        for model, curve in (
            ("shell", shell_curve(kind, top, args.refinement)),
            ("energy", energy_curve(kind, top)),
        ):
            rows += [(kind, model, e, e * span, f) for e, f in curve]
        print(f"{kind}: to eps = {top:.3g} in {time.perf_counter() - start:.1f} s")
        sys.stdout.flush()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["kind", "model", "strain", "displacement_mm", "force_n"])
        writer.writerows(rows)
    chart(rows, args.out.with_suffix(".png"), args.refinement)
    return 0


def chart(rows, path: Path, refinement: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    colours = {"circle": "tab:red", "square": "tab:green", "biconcave": "tab:blue"}
    for ax, top in zip(axes, (None, 6.0), strict=True):
        for kind in SHEETS:
            for model, style in (("shell", "-"), ("energy", ":")):
                pts = np.array(
                    [(r[3], r[4]) for r in rows if r[0] == kind and r[1] == model], dtype=float
                )
                label = f"{kind}, {'3D model' if model == 'shell' else 'planar energy model'}"
                ax.plot(pts[:, 0], pts[:, 1], style, color=colours[kind], label=label)
            mark = SHEETS[kind] * float(np.ptp(basic_precursor(kind).outline[:, 0]))
            ax.axvline(mark, color=colours[kind], lw=0.5, alpha=0.5)
        ax.set_xlabel("grip displacement (mm)")
        ax.set_ylabel("grip force (N)")
        if top is not None:
            ax.set_ylim(0.0, top)
            ax.set_title("the same, forces up to 6 N", fontsize=9)
        else:
            ax.set_title(
                f"Fig. 1 sheets (30 mm, PET 0.127 mm), 3D model at refinement {refinement}\n"
                "thin vertical lines: each sheet's Fig. 1 strain",
                fontsize=9,
            )
            ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120, metadata={"Software": None})
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
