"""The README's method comparison: eps_re, shape error and time per method and target.

Run:  .venv/bin/python bench/methods_table.py [--verify-model shell [--grip jaw]]
          [--methods affine,optimize] [--repeats N] [--end-ribbon-width W]
          [TARGET.toml ...]
          (default: every method, the targets in designs/)

Prints a Markdown table. Shape error: the prediction of the design's own
precursor at its own eps_re against the target, by the energy model (default) or
the 3D model (``--verify-model shell``; optimize then also corrects against it):
the surface distance (the headline, % of length) and its parts, the backbone,
outline and cross-section deviations (mm), and the end floor (% of length: the
surface distance the sheet's flat solid ends alone would leave, were all else on
the target; an estimate, not a bound: the 3D model, whose solid ends tilt, can
come in below it). Time: in-process design time of the
method, verification included, median of the repeats (default 3; 1 with the 3D
model; the methods take turns, one design each per round, so that a shared
machine's load falls on them alike), and as a ratio to the affine method's in
the same run (where it made one). ``auto`` tries affine, local and optimize in
turn, stops at the first within the default tolerance (3 % surface distance),
else keeps the closest.
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

from kirigami_cli.design.pipeline import Design, Options, make_design
from kirigami_cli.design.target import PrecursorSpec, StackSpec
from kirigami_cli.errors import DesignError
from kirigami_cli.io.documents import load_document

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="*", type=Path)
    parser.add_argument("--verify-model", default="energy", choices=("energy", "shell"))
    parser.add_argument("--grip", default="point", choices=("point", "jaw", "clamp"))
    parser.add_argument("--methods", default="affine,local,optimize,auto")
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument(
        "--end-ribbon-width", type=float, default=None, help="grade the ends ([sheet] key), mm"
    )
    args = parser.parse_args()
    options = {"verify_model": args.verify_model, "grip": args.grip}
    paths = args.targets or sorted((ROOT / "designs").glob("*.toml"))
    repeats = args.repeats or (3 if args.verify_model == "energy" else 1)
    print(
        "| target | method | eps_re | surface (mm, % of length) | backbone / outline / "
        "cross-sections (mm) | end floor (%) | time (s) | time / affine |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for path in paths:
        target = load_document(path, {"end_ribbon_width": args.end_ribbon_width})
        if isinstance(target, PrecursorSpec | StackSpec):
            continue  # sheets laid out as they are (the wave, the flower): no inverse method
        methods = args.methods.split(",")
        # Round-robin over the methods, one design each per round, so that a
        # shared machine's load falls on every method alike and their ratio holds.
        designs: dict[str, Design] = {}
        refusals: dict[str, str] = {}
        times: dict[str, list[float]] = {method: [] for method in methods}
        for _ in range(repeats):
            for method in methods:
                if method in refusals:
                    continue
                t0 = time.perf_counter()
                try:
                    designs[method] = make_design(target, Options(method=method, **options))
                except DesignError as exc:
                    refusals[method] = str(exc)
                    continue
                times[method].append(time.perf_counter() - t0)
        base = statistics.median(times["affine"]) if times.get("affine") else None
        for method in methods:
            if method in refusals:
                print(f"| {path.stem} | {method} | refused: {refusals[method][:70]}... | | | | | |")
                continue
            d = designs[method]
            t = statistics.median(times[method])
            e = d.verification.error
            floor = 100.0 * d.verification.end_floor / d.verification.target.length
            label = method if method != "auto" else f"auto ({d.mapping.method})"
            print(
                f"| {path.stem} | {label} | {d.mapping.eps_re:.4f} | {e.surface_max:.2f} "
                f"({e.score:.2f} %) | {e.backbone_max:.2f} / {e.boundary_max:.2f} / "
                f"{e.cross_section_max:.2f} | {floor:.2f} | {t:.3f} | "
                + (f"{t / base:.1f} |" if base else "no affine design |"),
                flush=True,
            )


if __name__ == "__main__":
    main()
