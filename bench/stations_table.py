"""Optimize with more freedom: more half-width stations, and the polish on the surface distance.

Run:  .venv/bin/python bench/stations_table.py [--stations 6,12,24] [--polish 0,16]
          TARGET.toml ...

For each target and each number of stations of the outline's half-width profile
(``Options.stations``; 6 by default; 24 is about one per ribbon on the bundled
and bench sheets, which have 14-31), the energy-model optimize design's surface distance (% of
length), its outline error (mm), the end floor (% of length), the energy-model
solves spent and the in-process time (s). Each search gets the same number of
trust-region iterations, so more stations cost more solves per iteration. With
``--polish``, each count of stations is run with each polish budget (energy-model
solves of a search of the surface distance itself after the least squares,
``kirigami design --polish N``). A Markdown table on stdout.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.errors import DesignError
from kirigami_cli.io.documents import load_document


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="+", type=Path)
    parser.add_argument("--stations", default="6,12,24")
    parser.add_argument("--polish", default="0")
    args = parser.parse_args()
    runs = [(int(n), int(k)) for n in args.stations.split(",") for k in args.polish.split(",")]
    print(
        "| target | ribbons | stations | polish | surface (%) | outline (mm) | end floor (%) | "
        "solves | time (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for path in args.targets:
        target = load_document(path)
        for stations, polish in runs:
            t0 = time.perf_counter()
            try:
                d = make_design(
                    target, Options(method="optimize", stations=stations, polish=polish)
                )
            except DesignError as exc:
                print(
                    f"| {path.stem} | | {stations} | {polish} | refused: {str(exc)[:60]} | | | | |"
                )
                continue
            elapsed = time.perf_counter() - t0
            v = d.verification
            # the count the report's notes give the user
            spent = re.search(r"(\d+) energy-model solves", " ".join(d.notes))
            solves = spent.group(1) if spent else "?"
            print(
                f"| {path.stem} | {len(d.precursor.ribbons)} | {stations} | {polish} | "
                f"{v.error.score:.2f} | "
                f"{v.error.boundary_max:.2f} | {100.0 * v.end_floor / v.target.length:.2f} | "
                f"{solves} | {elapsed:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
