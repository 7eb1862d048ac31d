"""Keep a small case of the PyElastica validation for the default test suite.

Reads the engine's results for the Fig. 1 circle at eps = 0.30 (written by
``make validate-engine`` into out/validation/) and writes the numbers the test
compares the 3D model with (tests/test_shell_engine.py): every ribbon's apex
height and tilt, the outline's half-width, the band's lift and K, with the
engine's settings and package versions. The test then needs no engine: the
engine's answer is data.

Usage::

    python bench/engine_fixture.py [--engine out/validation] [--out FILE.json]
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path


def fixture(engine: Path, kind: str = "circle") -> dict:
    """The engine's numbers for one sheet, from its summary and ribbon CSVs."""
    with open(engine / "engine_fig1_summary.csv", newline="") as fh:
        summary = next(r for r in csv.DictReader(fh) if r["kind"] == kind)
    with open(engine / "engine_fig1_ribbons.csv", newline="") as fh:
        ribbons = [r for r in csv.DictReader(fh) if r["kind"] == kind]
    versions = {}
    for line in (engine / "engine_versions.txt").read_text().splitlines():
        name, _, version = line.partition("==")
        if name in ("pyelastica", "numba", "numpy"):
            versions[name] = version
    return {
        "made_by": "make validate-engine, then bench/engine_fixture.py",
        "engine": "PyElastica Cosserat-rod network (bench/engine_pyelastica.py)",
        "versions": versions,
        "kind": kind,
        "strain": float(summary["strain"]),
        "settings": {
            k: summary[k] for k in ("caps", "grip", "jaw", "jaw_depth", "ribbon_elements")
        },
        "ribbon_x_flat_mm": [round(float(r["x_flat"]), 4) for r in ribbons],
        "apex_z_mm": [round(float(r["apex_z"]), 4) for r in ribbons],
        "tilt_deg": [round(float(r["tilt_deg"]), 2) for r in ribbons],
        "half_width_mm": round(float(summary["half_width"]), 4),
        "band_max_lift_mm": round(float(summary["band_max_lift"]), 4),
        "gaussian_curvature_per_mm2": float(summary["K"]),
        "grip_force_n": round(float(summary["grip_force_x"]), 4),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--engine", type=Path, default=Path("out/validation"))
    ap.add_argument("--out", type=Path, default=Path("tests/data/pyelastica_circle.json"))
    args = ap.parse_args(argv)
    data = fixture(args.engine)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
