"""How far the bundled gripper closes: its closing angle against strain, 3D model.

Run:  .venv/bin/python bench/gripper_closing.py [--grip jaw|point] [--strains 0.1,0.2,0.3]

The closing angle is 180 degrees minus the angle, about the grip axis (X),
between the two circles' far tips (the sheet's points of largest and smallest
Y): 0 for the flat sheet, 180 when the tips meet. Each strain continues from the
previous one (one sweep). Prints a Markdown table; about half a minute a strain.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def closing_angle(positions: np.ndarray) -> float:
    """Degrees: 180 minus the angle between the far tips' (y, z) about the X axis."""
    top = positions[int(np.argmax(positions[:, 1])), 1:]
    bottom = positions[int(np.argmin(positions[:, 1])), 1:]
    cos = float(top @ bottom / (np.linalg.norm(top) * np.linalg.norm(bottom)))
    return 180.0 - float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))


def main() -> None:
    from kirigami_cli.app.predict_run import run_prediction

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grip", default="jaw", choices=("jaw", "point"))
    parser.add_argument("--strains", default="0.1,0.2,0.3")
    args = parser.parse_args()
    strains = [float(s) for s in args.strains.split(",")]
    run = run_prediction(ROOT / "designs" / "gripper.toml", strains, model="shell", grip=args.grip)
    print(f"| strain | closing angle ({args.grip} grips) | far tips' z (mm) |")
    print("|---|---|---|")
    for p in run.predictions:
        pos = p.positions
        z = (pos[int(np.argmax(pos[:, 1])), 2], pos[int(np.argmin(pos[:, 1])), 2])
        print(f"| {p.strain:.2f} | {closing_angle(pos):.1f} deg | {z[0]:.2f}, {z[1]:.2f} |")


if __name__ == "__main__":
    main()
