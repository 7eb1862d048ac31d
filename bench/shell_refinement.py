"""Refinement study of the 3D model: does the solution converge as the mesh is refined?

Solves one Fig. 1 sheet at one strain at mesh refinements 1, 2, ... and tabulates
the quantities the model reports: the apex heights (central ribbon, the ribbon
nearest a grip, the highest), the peak strain in the ribbons and in the band, the
boundary's lift, K at the centre and the grip force, with the wall time. From the
last three refinements it estimates the observed order of convergence
``p = log2(|q1 - q2| / |q2 - q3|)`` (element size halves from one refinement to
the next only from 1 to 2; from r to r+1 it shrinks by r/(r+1), and the order is
computed with that ratio) and a Richardson extrapolation of each quantity.

Usage::

    python bench/shell_refinement.py [--kind circle] [--strain 0.3] [--levels 1,2,3] OUT

writes OUT.csv and prints the table.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor
from kirigami_cli.mechanics.shell import ShellModel, ShellState, shell_prediction

#: Where to keep each solution (unknowns as .npy), and whether to measure kept
#: solutions again instead of solving (``--reuse``); set by main.
SAVE: Path | None = None
REUSE = False

QUANTITIES = (
    "apex_z_centre_mm",
    "apex_z_outer_mm",
    "apex_z_max_mm",
    "peak_strain_ribbons",
    "peak_strain_band",
    "peak_strain_caps",
    "peak_strain_tips",
    "lift_min_mm",
    "k_r2",
    "grip_force_n",
)


def measure(kind: str, strain: float, refinement: int) -> dict:
    """Solve one sheet at one refinement; the row of the table."""
    start = time.perf_counter()
    model = ShellModel(basic_precursor(kind), refinement=refinement, **PAPER_SHEET)
    saved = SAVE.with_name(f"{SAVE.name}-{kind}-r{refinement}.npy") if SAVE else None
    if REUSE and saved is not None and saved.exists():
        # a solution kept by an earlier run (its time is in that run's table)
        state = ShellState(strain, np.load(saved), math.nan, 0)
        state = replace(state, grip_force=model.reaction(state.u))
        seconds = math.nan
    else:
        state = model.solve(strain)
        seconds = time.perf_counter() - start
        if saved is not None:
            np.save(saved, state.u)
    pred = shell_prediction(model, state)
    z = pred.apex[:, 2]
    centre = int(np.argmin(np.abs(pred.ribbon_x_rest - model.x_centre)))
    return {
        "refinement": refinement,
        "vertices": pred.vertices,
        "seconds": round(seconds, 2) if math.isfinite(seconds) else None,
        "newton_iterations": pred.newton_iterations,
        "apex_z_centre_mm": float(z[centre]),
        "apex_z_outer_mm": float(0.5 * (z[0] + z[-1])),
        "apex_z_max_mm": float(z.max()),
        "peak_strain_ribbons": pred.peak_ribbons.value,
        "peak_strain_band": pred.peak_band.value,
        "peak_strain_caps": pred.peak_caps.value,
        "peak_strain_tips": pred.peak_tips.value,
        "lift_min_mm": pred.lift_min,
        "k_r2": pred.gaussian_curvature * (0.5 * model.x_span) ** 2,
        "grip_force_n": pred.grip_force,
    }


def observed_order(rows: list[dict], key: str) -> tuple[float, float]:
    """(order p, Richardson estimate) from the last three rows; NaN if not monotone."""
    if len(rows) < 3:
        return math.nan, math.nan
    (a, b, c), (ra, rb, rc) = (
        [r[key] for r in rows[-3:]],
        [r["refinement"] for r in rows[-3:]],
    )
    d1, d2 = b - a, c - b
    if d1 == 0 or d2 == 0 or d1 * d2 < 0:
        return math.nan, math.nan
    # element size h ~ 1 / refinement: solve |d1| / |d2| = (h_a^p - h_b^p) / (h_b^p - h_c^p)
    ha, hb, hc = 1 / ra, 1 / rb, 1 / rc
    target = abs(d1 / d2)
    lo, hi = 0.05, 8.0
    f = lambda p: (ha**p - hb**p) / (hb**p - hc**p) - target  # noqa: E731
    if f(lo) * f(hi) > 0:
        return math.nan, math.nan
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(lo) * f(mid) > 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    # q(h) = q* + C h^p through the last two points
    coef = d2 / (hc**p - hb**p)
    return p, c - coef * hc**p


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="output path without extension")
    ap.add_argument("--kind", default="circle", choices=["circle", "square", "biconcave"])
    ap.add_argument("--strain", type=float, default=0.3)
    ap.add_argument("--levels", default="1,2,3")
    ap.add_argument(
        "--reuse", action="store_true", help="measure the solutions an earlier run kept"
    )
    args = ap.parse_args(argv)
    global SAVE, REUSE
    SAVE, REUSE = args.out, args.reuse
    args.out.parent.mkdir(parents=True, exist_ok=True)
    rows = []
    for level in (int(v) for v in args.levels.split(",")):
        rows.append(measure(args.kind, args.strain, level))
        print({k: (round(v, 4) if isinstance(v, float) else v) for k, v in rows[-1].items()})
        sys.stdout.flush()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    print(f"\n{args.kind} at eps = {args.strain}: observed order and extrapolated value")
    for key in QUANTITIES:
        p, q = observed_order(rows, key)
        print(f"  {key:22s} last {rows[-1][key]:10.4g}   order {p:5.2f}   extrapolated {q:10.4g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
