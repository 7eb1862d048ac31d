"""Speed of the 3D model, as ratios against the planar models measured in the same run.

The Fig. 1 circle at eps = 0.30, from flat: the kinematic model, the energy model
and the 3D model at refinements 1 and 2, each timed end to end (set-up, the whole
continuation, the measurements), median of ``--repeat`` runs. Where PyElastica's
environment exists (``make validate-engine`` builds .venv-engine), its rod network
of the same sheet is timed in the same run, as a subprocess, at the element count
given by ``--engine-elements``.

Usage::

    python bench/bench_shell.py [--repeat 1] [--engine-elements 16] [--with-r2]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor, predict
from kirigami_cli.mechanics.shell import ShellModel, shell_prediction

ROOT = Path(__file__).resolve().parent.parent
ENGINE_PYTHON = ROOT / ".venv-engine" / "bin" / "python"


def timed(fn, repeat: int) -> float:
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - start)
    return statistics.median(runs)


def shell(refinement: int) -> None:
    model = ShellModel(basic_precursor("circle"), refinement=refinement, **PAPER_SHEET)
    shell_prediction(model, model.solve(0.3))


def engine(elements: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(
            [
                str(ENGINE_PYTHON),
                str(ROOT / "bench" / "engine_pyelastica.py"),
                "--out",
                tmp,
                "--kinds",
                "circle",
                "--ribbon-elements",
                str(elements),
            ],
            check=True,
            capture_output=True,
        )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--engine-elements", type=int, default=16)
    ap.add_argument("--with-r2", action="store_true", help="also time refinement 2 (minutes)")
    args = ap.parse_args(argv)
    p = basic_precursor("circle")
    times = {
        "kinematic": timed(lambda: predict(p, 0.3, model="kinematic", **PAPER_SHEET), 5),
        "energy": timed(lambda: predict(p, 0.3, **PAPER_SHEET), 5),
        "3D, refinement 1": timed(lambda: shell(1), args.repeat),
    }
    if args.with_r2:
        times["3D, refinement 2"] = timed(lambda: shell(2), 1)
    if ENGINE_PYTHON.exists():
        times[f"PyElastica, {args.engine_elements} elements/ribbon"] = timed(
            lambda: engine(args.engine_elements), 1
        )
    base = times["energy"]
    print("Fig. 1 circle at eps = 0.30, from flat (median wall time; ratio to energy model)")
    for name, seconds in times.items():
        print(f"  {name:38s} {seconds:9.3f} s   {seconds / base:9.1f}x")
    engine_keys = [k for k in times if k.startswith("PyElastica")]
    if engine_keys:
        for k in [k for k in times if k.startswith("3D")]:
            print(f"  {k} is {times[engine_keys[0]] / times[k]:.2f}x faster than {engine_keys[0]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
