"""Benchmark: how long `kirigami design` takes, as ratios against baselines of the same run.

Run:  .venv/bin/python bench/bench_design.py [--repeats N]

Prints
* the wall time of ``kirigami design designs/droplet.toml`` (a fresh process, as a
  user runs it) against a bare ``python -c "import numpy, scipy.special, shapely,
  ezdxf, svgwrite, click"`` -- the floor any tool on this stack pays -- as a ratio
  (aim: at most 1.5); and, stricter, against that bare import frozen at exit
  (``gc.freeze()``, as the ``kirigami`` command does: the part of the gain that
  is the exit's garbage collection, which the plain baseline pays and the tool
  does not, is then left out);
* the in-process time of each bundled design (parse, map, lay out, render DXF/SVG/JSON)
  against the time of that bare import (precursor files such as the wave are
  laid out as they are), so the numbers travel between machines.

Machines here are shared and noisy: each time is the median of interleaved repeats.
The package's modules are byte-compiled first (``compileall``), as a user's are
after their first run or a normal install: with ``PYTHONDONTWRITEBYTECODE`` set
(as on some CI machines) an editable install would otherwise recompile every
module on every start, about 90 ms here.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BARE = "import numpy, scipy.special, shapely, ezdxf, svgwrite, click"
BARE_FROZEN = BARE + "; import gc; gc.freeze()"


def _run(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    exe = str(Path(sys.executable).with_name("kirigami"))
    subprocess.run(
        [sys.executable, "-m", "compileall", "-q", str(ROOT / "kirigami_cli")], check=True
    )
    with tempfile.TemporaryDirectory() as out:
        design_cmd = [exe, "design", str(ROOT / "designs" / "droplet.toml"), "-o", out, "-q"]
        fast_cmd = design_cmd + ["--no-verify"]
        bare_cmd = [sys.executable, "-c", BARE]
        frozen_cmd = [sys.executable, "-c", BARE_FROZEN]
        _run(design_cmd), _run(bare_cmd)  # warm the OS file cache
        bare, frozen, design, fast = [], [], [], []
        for _ in range(args.repeats):  # interleaved, so load changes hit all alike
            bare.append(_run(bare_cmd))
            frozen.append(_run(frozen_cmd))
            design.append(_run(design_cmd))
            fast.append(_run(fast_cmd))
    t_bare, t_design = statistics.median(bare), statistics.median(design)
    t_fast, t_frozen = statistics.median(fast), statistics.median(frozen)
    print(f"bare import        : {1e3 * t_bare:8.1f} ms  ({BARE})")
    print(f"  ... frozen       : {1e3 * t_frozen:8.1f} ms  (the same, gc.freeze() at exit)")
    print(f"kirigami design    : {1e3 * t_design:8.1f} ms  (droplet, fresh process, verified)")
    print(f"  ... --no-verify  : {1e3 * t_fast:8.1f} ms  (no forward model, no k-d tree)")
    print(f"ratio design/bare  : {t_design / t_bare:8.2f}   (aim: <= 1.5)")
    print(f"ratio no-verify    : {t_fast / t_bare:8.2f}")
    print(f"ratio design/frozen: {t_design / t_frozen:8.2f}   (the stricter baseline)")

    from kirigami_cli.app.dispatch import design_file

    formats = ("dxf", "svg", "json")
    with tempfile.TemporaryDirectory() as out:
        for path in sorted((ROOT / "designs").glob("*.toml")):
            times = []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                run = design_file(path)
                run.files(Path(out), formats)
                times.append(time.perf_counter() - t0)
            t = statistics.median(times)
            print(
                f"in-process {path.stem:10s}: {1e3 * t:8.1f} ms  "
                f"= {t / t_bare:5.2f} x bare import  ({_slits(run)} slits)"
            )


def _slits(run) -> int:
    """The slits a run cuts: of its one sheet, or of every layer of a stack."""
    runs = getattr(run, "layers", (run,))
    return sum(len(r.design.precursor.slits) for r in runs)


if __name__ == "__main__":
    main()
