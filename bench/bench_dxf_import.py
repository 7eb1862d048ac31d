"""Benchmark: how the DXF import scales with the number of slits, as ratios within one run.

Run:  .venv/bin/python bench/bench_dxf_import.py [--repeats N] [--sizes 1000,5000,20000]

Writes DXFs (as text, in memory) of a rectangular sheet with N LINE slits -- once
with the outline as one closed LWPOLYLINE, once drawn as a chain of 2 N + 2 LINEs
in shuffled order and directions, as CAD programs export outlines -- and times
:func:`kirigami_cli.io.dxf_import.read_precursor_dxf` on each (parsing included).

Prints, for each size, the best of the repeats, the time per slit, the share
of it ezdxf's parsing takes alone, and the ratio to the 1,000-slit time of the
same kind measured in this run (the machine is shared and noisy: ratios travel,
absolute times do not). The import is called near-linear if time(20000) /
time(1000) is below 40 (linear would be 20; before the spatial hash the import
took 4 s for 1,000 slits and 125 s for 5,000).
"""

from __future__ import annotations

import argparse
import io
import random
import time
from itertools import pairwise

import ezdxf

from kirigami_cli.io.dxf_import import read_precursor_dxf

#: Slit pitch and the sheet's height (mm); the sheet grows along X with N.
PITCH, HEIGHT, MARGIN = 2.0, 40.0, 3.0

#: Near-linear: time(largest) / time(smallest) below this multiple of the size
#: ratio (40 for 20,000 against 1,000 slits).
SLACK = 2.0


def sheet_dxf(n: int, *, chained: bool, seed: int = 1) -> str:
    """DXF text of a sheet with ``n`` LINE slits along Y at ``PITCH`` mm.

    The outline is a closed LWPOLYLINE, or (``chained``) 2 n + 2 LINEs, one per
    pitch along the bottom and top edges, shuffled and half of them reversed.
    """
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    width = 2 * MARGIN + (n - 1) * PITCH
    xs = [MARGIN + k * PITCH for k in range(n)]
    for x in xs:
        msp.add_line((x, 2.0), (x, HEIGHT - 2.0))
    if not chained:
        msp.add_lwpolyline([(0, 0), (width, 0), (width, HEIGHT), (0, HEIGHT)], close=True)
    else:
        stops = [0.0, *(x + PITCH / 2 for x in xs[:-1]), width]
        edges = [((a, 0.0), (b, 0.0)) for a, b in pairwise(stops)]
        edges += [((b, HEIGHT), (a, HEIGHT)) for a, b in pairwise(stops)]
        edges += [((width, 0.0), (width, HEIGHT)), ((0.0, HEIGHT), (0.0, 0.0))]
        rng = random.Random(seed)
        rng.shuffle(edges)
        for a, b in edges:
            msp.add_line(*((a, b) if rng.random() < 0.5 else (b, a)))
    buf = io.StringIO()
    doc.write(buf)
    return buf.getvalue()


def best_time(function, text: str, repeats: int) -> float:
    """Fastest of ``repeats`` calls ``function(text)`` (s)."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        function(text)
        times.append(time.perf_counter() - t0)
    return min(times)


def parse(text: str) -> None:
    """What ezdxf alone takes: the floor of any import."""
    ezdxf.read(io.StringIO(text))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sizes", default="1000,5000,20000")
    args = parser.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    read_precursor_dxf(sheet_dxf(50, chained=True))  # warm imports and caches
    for chained in (False, True):
        kind = "outline of 2N+2 LINEs" if chained else "LWPOLYLINE outline"
        print(f"{kind}:")
        base = None
        for n in sizes:
            text = sheet_dxf(n, chained=chained)
            t = best_time(read_precursor_dxf, text, args.repeats)
            t_parse = best_time(parse, text, args.repeats)
            base = base if base is not None else t
            print(
                f"  {n:6d} slits: {t:7.3f} s  {1e6 * t / n:6.1f} us/slit  "
                f"ratio to {sizes[0]}: {t / base:6.2f}  (ezdxf parsing alone "
                f"{100 * t_parse / t:3.0f} %, {len(text) / 1e6:.1f} MB of DXF)"
            )
        ratio = t / base
        linear = sizes[-1] / sizes[0]
        near = ratio < SLACK * linear
        print(
            f"  time({sizes[-1]}) / time({sizes[0]}) = {ratio:.1f} (linear: {linear:g}): "
            + ("near-linear" if near else "NOT near-linear")
        )


if __name__ == "__main__":
    main()
