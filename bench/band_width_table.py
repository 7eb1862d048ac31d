"""The surface distance of affine designs with the boundary band's width overridden.

Run:  .venv/bin/python bench/band_width_table.py [--verify-model shell] TARGET.toml ...

For each target and each band width (``[sheet] boundary_width``, mm): the affine
design's surface distance to the target, % of length, and its outline error, mm,
verified by the energy model or, with ``--verify-model shell``, the 3D model
(about half a minute per design). A Markdown table on stdout; a design that
cannot be made says why in its cell.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from kirigami_cli.app.design_run import DesignOptions
from kirigami_cli.app.dispatch import design_file
from kirigami_cli.errors import KirigamiError

WIDTHS_MM = (0.75, 1.0, 1.5, 2.5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="+", type=Path)
    parser.add_argument("--verify-model", default="energy", choices=("energy", "shell"))
    args = parser.parse_args()
    print("| target | " + " | ".join(f"band {w:g} mm" for w in WIDTHS_MM) + " |")
    print("|---" * (len(WIDTHS_MM) + 1) + "|")
    for path in args.targets:
        cells = []
        for width in WIDTHS_MM:
            try:
                run = design_file(
                    path,
                    DesignOptions(verify_model=args.verify_model),
                    sheet_overrides={"boundary_width": width},
                )
            except KirigamiError as exc:
                cells.append(f"refused: {str(exc)[:60]}")
                continue
            error = run.design.verification.error
            cells.append(f"{error.score:.2f} % (outline {error.boundary_max:.2f} mm)")
        print(f"| {path.stem}, {args.verify_model} model | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
