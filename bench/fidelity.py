"""The fidelity ladder: time against error of kinematic, energy and 3D models.

For each sheet, every model predicts it at its strain; the error of each is
measured against the 3D model at the reference refinement (its finest setting
here) as the largest difference of the ribbons' apex heights above the grip
plane (the front profile, the backbone every design is judged by) and of the
outline's half-width, both in % of the sheet's grip-to-grip length. Time is the
wall time of one prediction from flat; for the planar models, whose milliseconds
are the scale of a first call's one-off costs (the sheet's ribbons, laid once and
cached), the median of :data:`PLANAR_REPEATS` after one untimed call. The chart
puts time against error on log axes; the table (CSV) is where ``--model auto``'s
known errors (``KNOWN_ERROR`` in kirigami_cli/defaults.py) are read off.

Usage::

    python bench/fidelity.py [--reference 2] [--sheets circle,square,...] OUT

writes OUT.csv and OUT.png. Sheets: the Fig. 1 circle/square/biconcave (at 0.30,
0.65, 1.47) and the bundled designs droplet/vase (at their eps_re).
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from kirigami_cli.app.sources import load_source
from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor, predict
from kirigami_cli.mechanics.shell import ShellModel, shell_prediction

ROOT = Path(__file__).resolve().parent.parent
FIG1 = {"circle": 0.30, "square": 0.65, "biconcave": 1.47}

#: Timed predictions of a planar model (after one untimed), of which the median.
PLANAR_REPEATS = 5


def sheet(name: str):
    """(precursor, strain, material keywords) of a named sheet."""
    if name in FIG1:
        return basic_precursor(name), FIG1[name], dict(PAPER_SHEET)
    src = load_source(ROOT / "designs" / f"{name}.toml")
    mat = {
        "youngs_modulus": src.material.youngs_modulus,
        "poisson": src.material.poisson,
        "thickness": src.thickness,
    }
    return src.precursor, float(src.design_strain), mat


def run(precursor, strain, material, model: str, refinement: int = 1):
    """(front profile (r, 2), outline half-width, seconds) of one prediction."""
    if model == "shell":
        start = time.perf_counter()
        m = ShellModel(precursor, refinement=refinement, **material)
        pred = shell_prediction(m, m.solve(strain))
        seconds = time.perf_counter() - start
        half = float(np.max(pred.outline[:, 1]) - np.min(pred.outline[:, 1])) / 2
    else:
        pred = predict(precursor, strain, model=model, **material)
        times = []
        for _ in range(PLANAR_REPEATS):
            start = time.perf_counter()
            predict(precursor, strain, model=model, **material)
            times.append(time.perf_counter() - start)
        seconds = statistics.median(times)
        outline = pred.outer_outline()
        half = float(np.ptp(outline[:, 1])) / 2
    front = pred.front_profile()
    front[:, 0] -= 0.5 * (front[0, 0] + front[-1, 0])
    return front, half, seconds


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="output path without extension")
    ap.add_argument("--reference", type=int, default=2)
    ap.add_argument("--sheets", default="circle,square,biconcave,droplet,vase")
    ap.add_argument("--chart-only", action="store_true", help="redraw OUT.png from OUT.csv")
    args = ap.parse_args(argv)
    if args.chart_only:
        with open(args.out.with_suffix(".csv"), newline="") as fh:
            rows = [
                {k: (v if k in ("sheet", "model") else float(v)) for k, v in r.items()}
                for r in csv.DictReader(fh)
            ]
        chart(rows, args.out.with_suffix(".png"), args.reference)
        return 0
    rows = []
    for name in args.sheets.split(","):
        precursor, strain, material = sheet(name)
        length = float(np.ptp(precursor.outline[:, 0]))
        ref_front, ref_half, ref_time = run(precursor, strain, material, "shell", args.reference)
        candidates = [("kinematic", 1), ("energy", 1)]
        candidates += [("shell", r) for r in range(1, args.reference)]
        for model, refinement in candidates:
            front, half, seconds = run(precursor, strain, material, model, refinement)
            if front.shape != ref_front.shape:
                # the planar models add no end-edge ribbons here; compare by x
                z = np.interp(ref_front[:, 0], front[:, 0], front[:, 1])
            else:
                z = front[:, 1]
            label = model if model != "shell" else f"3D r={refinement}"
            rows.append(
                {
                    "sheet": name,
                    "strain": strain,
                    "model": label,
                    "seconds": seconds,
                    "apex_error_pct": 100 * float(np.max(np.abs(z - ref_front[:, 1]))) / length,
                    "half_width_error_pct": 100 * abs(half - ref_half) / length,
                }
            )
            print(rows[-1])
            sys.stdout.flush()
        rows.append(
            {
                "sheet": name,
                "strain": strain,
                "model": f"3D r={args.reference} (reference)",
                "seconds": ref_time,
                "apex_error_pct": 0.0,
                "half_width_error_pct": 0.0,
            }
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    with open(args.out.with_suffix(".csv"), "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        for r in rows:
            writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    chart(rows, args.out.with_suffix(".png"), args.reference)
    return 0


def chart(rows, path: Path, reference: int) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter, LogLocator

    fig, ax = plt.subplots(figsize=(7, 4.5))
    markers = {"kinematic": "s", "energy": "o"}
    sheets = list(dict.fromkeys(r["sheet"] for r in rows))
    colours = dict(zip(sheets, plt.rcParams["axes.prop_cycle"].by_key()["color"], strict=False))
    for r in rows:
        if r["apex_error_pct"] <= 0:
            continue
        marker = markers.get(r["model"], "^")
        ax.scatter(r["seconds"], r["apex_error_pct"], marker=marker, color=colours[r["sheet"]])
        ax.annotate(f"{r['sheet']}: {r['model']}", (r["seconds"], r["apex_error_pct"]), fontsize=7)
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    # times span six decades (one label each), errors two (1-2-5 labels)
    for axis, subs in ((ax.xaxis, (1.0,)), (ax.yaxis, (1.0, 2.0, 5.0))):
        axis.set_major_locator(LogLocator(subs=subs))
        axis.set_major_formatter(plain)
        axis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
    ax.set_xlabel("time of one prediction from flat (s)")
    ax.set_ylabel("largest apex-height error (% of length)")
    ax.set_title(
        f"Fidelity ladder: error against the 3D model at refinement {reference}\n"
        "squares kinematic, circles energy (planar), triangles 3D coarser",
        fontsize=9,
    )
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=120, metadata={"Software": None})
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
