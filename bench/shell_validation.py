"""The Fig. 1 sheets in every model, beside an external engine: one table per sheet.

For the circle at 0.30, the square at 0.65 and the biconcave sheet at 1.47 it
tabulates, for the kinematic and energy (planar) models and the 3D model (this
project's), and for PyElastica's rod network where its results are there
(``make validate-engine`` writes them to out/validation/engine_fig1.json):

- apex height above the grip plane of the central ribbon and of the ribbons
  next to the grips (mean of both ends),
- the tilt of the ribbons next to the grips (degrees from the sheet plane; the
  left one; 90 = upright),
- the outline's half-width, the boundary's largest distance from the grip plane,
- K R^2 at the centre, the peak strain in the ribbons and in the band,
- the grip force (planar models: dE/d(displacement) by central differences),
- the wall time of one prediction.

Usage::

    python bench/shell_validation.py [--refinement 2] [--grip jaw] [--engine PATH.json] OUT

writes OUT.md (the tables) and OUT.json.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from kirigami_cli.errors import DesignError
from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor, predict
from kirigami_cli.mechanics.shell import ShellModel, shell_prediction

SHEETS = {"circle": 0.30, "square": 0.65, "biconcave": 1.47}
ROWS = (
    ("apex_z_centre_mm", "apex z, central ribbon (mm)", "{:.2f}"),
    ("apex_z_outer_mm", "apex z, ribbons next to the grips (mm)", "{:.2f}"),
    ("tilt_outer_deg", "tilt, ribbon next to the left grip (deg)", "{:.0f}"),
    ("half_width_mm", "outline half-width (mm)", "{:.2f}"),
    ("lift_abs_mm", "boundary lift, largest |z| (mm)", "{:.2f}"),
    ("k_r2", "K R^2 at the centre", "{:+.2f}"),
    ("peak_ribbons", "peak strain, ribbons (%)", "{:.2f}"),
    ("peak_band", "peak strain, band (%)", "{:.2f}"),
    ("grip_force_n", "grip force (N)", "{:.3g}"),
    ("seconds", "time of one prediction (s)", "{:.3g}"),
)


def planar(kind: str, strain: float, model: str) -> dict:
    p = basic_precursor(kind)
    start = time.perf_counter()
    pred = predict(p, strain, model=model, **PAPER_SHEET)
    seconds = time.perf_counter() - start
    span = float(np.ptp(p.outline[:, 0]))
    d = 0.005
    lo, hi = (predict(p, strain + s, model=model, **PAPER_SHEET) for s in (-d, d))
    z = pred.front_profile()[:, 1]
    centre = int(np.argmin(np.abs(pred.ribbon_x - np.mean(pred.boundary[:, 0]))))
    return {
        "apex_z_centre_mm": float(z[centre]),
        "apex_z_outer_mm": float(0.5 * (z[0] + z[-1])),
        "tilt_outer_deg": float(np.degrees(pred.tilt[0])),
        "half_width_mm": float(np.max(pred.outer_outline()[:, 1])),
        "lift_abs_mm": 0.0,
        "k_r2": pred.gaussian_curvature * (0.5 * span) ** 2,
        "peak_ribbons": 100 * pred.peak_bending_strain,
        "peak_band": math.nan,
        "grip_force_n": (hi.energy - lo.energy) / (2 * d * span),
        "seconds": seconds,
    }


def shell(kind: str, strain: float, refinement: int, grip: str) -> dict:
    start = time.perf_counter()
    model = ShellModel(basic_precursor(kind), refinement=refinement, grip=grip, **PAPER_SHEET)
    pred = shell_prediction(model, model.solve(strain))
    seconds = time.perf_counter() - start
    z = pred.apex[:, 2]
    centre = int(np.argmin(np.abs(pred.ribbon_x_rest - model.x_centre)))
    return {
        "apex_z_centre_mm": float(z[centre]),
        "apex_z_outer_mm": float(0.5 * (z[0] + z[-1])),
        "tilt_outer_deg": float(np.degrees(pred.tilt[0])),
        "half_width_mm": float(np.max(pred.outline[:, 1])),
        "lift_abs_mm": max(abs(pred.lift_min), abs(pred.lift_max)),
        "k_r2": pred.gaussian_curvature * (0.5 * model.x_span) ** 2,
        "peak_ribbons": 100 * pred.peak_ribbons.value,
        "peak_band": 100 * pred.peak_band.value,
        "grip_force_n": pred.grip_force,
        "seconds": seconds,
    }


def engine_rows(path: Path | None) -> dict:
    """The external engine's numbers by sheet (its summary CSV beside ``path``),
    mapped onto the table's keys. Its band peaks are over the whole band, grips
    included, as bench/engine_pyelastica.py reports them."""
    if path is None:
        return {}
    summary = path.with_name(path.stem + "_summary.csv")
    if not summary.exists():
        return {}
    out = {}
    with open(summary, newline="") as fh:
        for row in csv.DictReader(fh):
            num = {k: _number(v) for k, v in row.items()}
            out[row["kind"]] = {
                "apex_z_centre_mm": num["apex_z_central"],
                "apex_z_outer_mm": 0.5 * (num["apex_z_left_end"] + num["apex_z_right_end"]),
                "tilt_outer_deg": num["tilt_left_end"],
                "half_width_mm": num["half_width"],
                "lift_abs_mm": num["band_max_lift"],
                "k_r2": num["K"] * (0.5 * num.get("x_span", 30.0)) ** 2
                if math.isfinite(num.get("x_span", 30.0))
                else num["K"] * 225.0,
                "peak_ribbons": 100 * num["bending_strain_ribbon_max"],
                "peak_band": 100
                * max(num["band_bending_strain_out"], num["band_bending_strain_in"]),
                "grip_force_n": num["grip_force_x"],
                "seconds": num["wall_time_s"],
            }
    return out


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return math.nan


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="output path without extension")
    ap.add_argument("--refinement", type=int, default=2)
    ap.add_argument("--grip", default="jaw", help="the 3D model's grip (the engine's: jaw)")
    ap.add_argument("--engine", type=Path, default=Path("out/validation/engine_fig1.json"))
    ap.add_argument("--sheets", default=",".join(SHEETS))
    args = ap.parse_args(argv)
    engine = engine_rows(args.engine)
    results: dict = {}
    lines = []
    for kind in args.sheets.split(","):
        strain = SHEETS[kind]
        cols = {
            "kinematic": planar(kind, strain, "kinematic"),
            "energy": planar(kind, strain, "energy"),
        }
        name = f"3D (refinement {args.refinement}, {args.grip} grip)"
        try:
            cols[name] = shell(kind, strain, args.refinement, args.grip)
        except DesignError as exc:
            # a sheet the model cannot follow to its strain is a result, not a crash
            print(f"{kind}: the 3D model failed: {exc}")
            cols[name] = {key: math.nan for key, _, _ in ROWS}
        if kind in engine:
            cols["PyElastica rods"] = engine[kind]
        results[kind] = cols
        lines += [f"\n**{kind}, eps = {strain}**\n", "| | " + " | ".join(cols) + " |"]
        lines.append("|---" * (len(cols) + 1) + "|")
        for key, label, fmt in ROWS:
            cells = ["-" if not np.isfinite(c[key]) else fmt.format(c[key]) for c in cols.values()]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        print("\n".join(lines[-(len(ROWS) + 3) :]))
        sys.stdout.flush()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".md").write_text("\n".join(lines) + "\n")
    args.out.with_suffix(".json").write_text(json.dumps(results, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
