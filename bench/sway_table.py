"""How far the 3D model's sheet sways to one side, held at points and by jaws.

Run:  .venv/bin/python bench/sway_table.py [--method affine] [--end-ribbon-width W]
          TARGET.toml ...

Every bundled and bench target is symmetric about the X axis, and so is its flat
sheet. For each target and each grip (``point``, the default, and ``jaw``) the
design (``--method``, default affine) is verified by the 3D model and the table
gives its sway (the largest distance of a mesh vertex from the mirror image of
its own mirror vertex, mm, and the flat X where it is largest) beside the
surface distance (% of length, and the X where it is largest) and the outline
error (mm). About half a minute per design; a Markdown table on stdout, a
design the 3D model refuses saying why in its row.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from kirigami_cli.app.design_run import DesignOptions
from kirigami_cli.app.dispatch import design_file
from kirigami_cli.errors import KirigamiError

GRIPS = ("point", "jaw")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="+", type=Path)
    parser.add_argument("--method", default="affine")
    parser.add_argument(
        "--end-ribbon-width", type=float, default=None, help="grade the ends ([sheet] key), mm"
    )
    args = parser.parse_args()
    print("| target | grip | sway (mm, at x) | surface (%, at x) | outline (mm) | time (s) |")
    print("|---|---|---|---|---|---|")
    for path in args.targets:
        for grip in GRIPS:
            t0 = time.perf_counter()
            try:
                run = design_file(
                    path,
                    DesignOptions(method=args.method, verify_model="shell", grip=grip),
                    sheet_overrides={"end_ribbon_width": args.end_ribbon_width},
                )
            except KirigamiError as exc:
                print(f"| {path.stem} | {grip} | refused: {str(exc)[:90]} | | | |")
                continue
            check = run.design.verification
            pred, error = check.prediction, check.error
            sway = "no mirror" if pred.sway is None else f"{pred.sway:.2f} ({pred.sway_at[0]:.3g})"
            print(
                f"| {path.stem} | {grip} | {sway} | {error.score:.2f} "
                f"({error.surface_max_at[0]:.3g}) | {error.boundary_max:.2f} | "
                f"{time.perf_counter() - t0:.0f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
