"""The README's method comparison: eps_re, shape error and time per method and target.

Run:  .venv/bin/python bench/methods_table.py [TARGET.toml ...]   (default: the targets in designs/)

Prints a Markdown table. Shape error: the energy-model prediction of the design's
own precursor at its own eps_re against the target: the surface distance (the
headline, % of length) and its parts, the backbone, outline and cross-section
deviations (mm). Time: in-process design time of the method, verification
included, median of 3 runs, and as a ratio to the affine method's in the same run.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.design.target import PrecursorSpec
from kirigami_cli.errors import DesignError
from kirigami_cli.io.documents import load_document

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    paths = [Path(p) for p in sys.argv[1:]] or sorted((ROOT / "designs").glob("*.toml"))
    print(
        "| target | method | eps_re | surface (mm, % of length) | backbone / outline / "
        "cross-sections (mm) | time (s) | time / affine |"
    )
    print("|---|---|---|---|---|---|---|")
    for path in paths:
        target = load_document(path)
        if isinstance(target, PrecursorSpec):
            continue  # a sheet laid out as it is (the wave): no inverse method to compare
        base = None
        for method in ("affine", "local", "optimize"):
            times = []
            try:
                for _ in range(3):
                    t0 = time.perf_counter()
                    d = make_design(target, Options(method=method))
                    times.append(time.perf_counter() - t0)
            except DesignError as exc:
                print(f"| {path.stem} | {method} | refused: {str(exc)[:70]}... | | | | |")
                continue
            t = statistics.median(times)
            base = base or t
            e = d.verification.error
            print(
                f"| {path.stem} | {method} | {d.mapping.eps_re:.4f} | {e.surface_max:.2f} "
                f"({e.score:.2f} %) | {e.backbone_max:.2f} / {e.boundary_max:.2f} / "
                f"{e.cross_section_max:.2f} | {t:.3f} | {t / base:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
