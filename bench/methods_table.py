"""The README's method comparison: eps_re, shape error and time per method and target.

Run:  .venv/bin/python bench/methods_table.py [--verify-model shell [--grip jaw]]
          [--methods affine,optimize] [--repeats N] [--runs K] [--end-ribbon-width W]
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
the same run (where it made one). With ``--runs K`` the whole table is made K
times over, the time being the median of the runs' and the ratio the median of
the runs' ratios, each run's ratio beside it: one run's moves with a shared
machine's load by up to a quarter. ``auto`` tries affine, local and optimize in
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


def _one_run(paths, methods, options, repeats, end_ribbon_width):
    """One pass over the targets: ``{(stem, method): (design or refusal, median s)}``."""
    out: dict[tuple[str, str], tuple[Design | str, float | None]] = {}
    for path in paths:
        target = load_document(path, {"end_ribbon_width": end_ribbon_width})
        if isinstance(target, PrecursorSpec | StackSpec):
            continue  # sheets laid out as they are (the wave, the flower): no inverse method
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
        for method in methods:
            if method in refusals:
                out[(path.stem, method)] = (refusals[method], None)
            else:
                out[(path.stem, method)] = (designs[method], statistics.median(times[method]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="*", type=Path)
    parser.add_argument("--verify-model", default="energy", choices=("energy", "shell"))
    parser.add_argument("--grip", default="point", choices=("point", "jaw", "clamp"))
    parser.add_argument("--methods", default="affine,local,optimize,auto")
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument(
        "--runs", type=int, default=1, help="whole passes over the targets (ratio: their median)"
    )
    parser.add_argument(
        "--end-ribbon-width", type=float, default=None, help="grade the ends ([sheet] key), mm"
    )
    args = parser.parse_args()
    if args.runs < 1:
        parser.error("--runs must be at least 1")
    options = {"verify_model": args.verify_model, "grip": args.grip}
    paths = args.targets or sorted((ROOT / "designs").glob("*.toml"))
    repeats = args.repeats or (3 if args.verify_model == "energy" else 1)
    methods = args.methods.split(",")
    runs = [
        _one_run(paths, methods, options, repeats, args.end_ribbon_width) for _ in range(args.runs)
    ]
    spread = args.runs > 1
    print(
        "| target | method | eps_re | surface (mm, % of length) | backbone / outline / "
        "cross-sections (mm) | end floor (%) | time (s) | time / affine |"
        + (" time / affine, each run |" if spread else "")
    )
    print("|---|---|---|---|---|---|---|---|" + ("---|" if spread else ""))
    for stem, method in runs[0]:
        got, _ = runs[-1][(stem, method)]
        if isinstance(got, str):
            print(
                f"| {stem} | {method} | refused: {got[:70]}... | | | | | |"
                + (" |" if spread else "")
            )
            continue
        t = statistics.median(run[(stem, method)][1] for run in runs)
        ratios = [
            run[(stem, method)][1] / run[(stem, "affine")][1]
            for run in runs
            if (stem, "affine") in run and run[(stem, "affine")][1] is not None
        ]
        e = got.verification.error
        floor = 100.0 * got.verification.end_floor / got.verification.target.length
        label = method if method != "auto" else f"auto ({got.mapping.method})"
        print(
            f"| {stem} | {label} | {got.mapping.eps_re:.4f} | {e.surface_max:.2f} "
            f"({e.score:.2f} %) | {e.backbone_max:.2f} / {e.boundary_max:.2f} / "
            f"{e.cross_section_max:.2f} | {floor:.2f} | {t:.3f} | "
            + (f"{statistics.median(ratios):.1f} |" if ratios else "no affine design |")
            + ((" " + ", ".join(f"{r:.1f}" for r in ratios) + " |") if spread else ""),
            flush=True,
        )


if __name__ == "__main__":
    main()
