"""How far the bundled gripper closes: its closing angle against strain, 3D model.

Run:  .venv/bin/python bench/gripper_closing.py [--grip jaw|point] [--strains 0.1,0.2,0.3]
          [--band MM] [--centres MM] [--ribbon-width MM]

Without the last three the sheet is designs/gripper.toml; with them, the same
geometry (circles of radius 15 mm centred +-CENTRES from the middle, default
19, the bridge between them overlapping each by the band, default 1 mm;
ribbons 1.5 mm wide) with those values changed, written to a temporary file.

The closing angle is kirigami_cli.design.gripper.closing_angle: 180 degrees
minus the angle, about the grip axis (X), between the two circles' far tips (the
flat sheet's points of largest and smallest Y): 0 for the flat sheet, 180 when
the tips meet. `kirigami gripper K_BO --strain ...` reports the same for the
family of elliptical grippers; bench/gripper_rule.py charts it against k_bo.
Each strain continues from the previous one (one sweep). Prints a Markdown
table; about half a minute a strain.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def variant(band: float, centres: float, ribbon_width: float, radius: float = 15.0) -> str:
    """The bundled gripper's file with another band, circle spacing or ribbon width."""
    inner = radius - band
    arc = (
        '{{ type = "arc", center = [0.0, {y}], radius = {r}, start_angle = {a}, end_angle = {b} }}'
    )
    line = '{{ type = "line", start = [{x0}, {y0}], end = [{x1}, {y1}] }}'
    c, r = centres, radius
    bridge = [
        line.format(x0=-r, y0=-c, x1=-r, y1=c),
        line.format(x0=-r, y0=c, x1=-inner, y1=c),
        arc.format(y=c, r=inner, a=180.0, b=360.0),
        line.format(x0=inner, y0=c, x1=r, y1=c),
        line.format(x0=r, y0=c, x1=r, y1=-c),
        line.format(x0=r, y0=-c, x1=inner, y1=-c),
        arc.format(y=-c, r=inner, a=0.0, b=180.0),
        line.format(x0=-inner, y0=-c, x1=-r, y1=-c),
    ]
    circle = [arc.format(y=y, r=r, a=0.0, b=360.0) for y in (-c, c)]
    return (
        'name = "gripper"\nunits = "mm"\n[precursor]\narrange = "drawn"\nunits = [\n'
        f'  {{ segments = [{circle[0]}], pop = "up" }},\n'
        f'  {{ segments = [{", ".join(bridge)}], pop = "up" }},\n'
        f'  {{ segments = [{circle[1]}], pop = "up" }},\n]\n'
        '[sheet]\nmaterial = "PET"\nthickness = 0.127\n'
        f"ribbon_width = {ribbon_width}\ncut_width = 0.2\nboundary_width = {band}\n"
        "min_slit_length = 1.5\n"
    )


def main() -> None:
    from kirigami_cli.app.predict_run import run_prediction
    from kirigami_cli.design.gripper import closing_angle, far_tips

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grip", default="jaw", choices=("jaw", "point"))
    parser.add_argument("--strains", default="0.1,0.2,0.3")
    parser.add_argument("--band", type=float, default=None)
    parser.add_argument("--centres", type=float, default=None)
    parser.add_argument("--ribbon-width", type=float, default=None)
    args = parser.parse_args()
    strains = [float(s) for s in args.strains.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        path = ROOT / "designs" / "gripper.toml"
        if (args.band, args.centres, args.ribbon_width) != (None, None, None):
            path = Path(tmp) / "gripper.toml"
            path.write_text(
                variant(args.band or 1.0, args.centres or 19.0, args.ribbon_width or 1.5)
            )
        run = run_prediction(path, strains, model="shell", grip=args.grip)
    grips = f"{args.grip} grips"
    print(f"| strain | closing angle ({grips}) | far tips' z (mm) | band peak | grip force |")
    print("|---|---|---|---|---|")
    for p in run.predictions:
        upper, lower = far_tips(p.outline, p.outline_rest)
        print(
            f"| {p.strain:.2f} | {closing_angle(upper, lower):.1f} deg "
            f"| {upper[2]:.2f}, {lower[2]:.2f} "
            f"| {100 * p.peak_band.value:.1f} % | {p.grip_force:.1f} N |"
        )


if __name__ == "__main__":
    main()
