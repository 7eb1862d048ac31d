"""How short a sheet's solid ends would have to be for its end floor to meet an aim.

Run:  .venv/bin/python bench/end_floor_table.py [--aim PERCENT] TARGET.toml ...

For each target: its affine design's solid ends (beyond the outermost slits, at the
low-X and the high-X end), the end floor they give (what the sheet would miss by
were all else on the target), and the end floor for solid ends of trial lengths,
each end alone, so the longest end length that meets the aim can be read off
(``metrics.end_floor``: the target against itself with the end strips laid flat).
Where even a 0.1 mm end misses the aim (a grip edge, flat in the grip plane,
below an arch), no end length does. A Markdown table on stdout.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from kirigami_cli.app.dispatch import design_file
from kirigami_cli.design import metrics

#: Trial lengths of a solid end (mm). Not 0: a grip edge lies flat in the grip
#: plane however short the solid beyond it, and a zero-length strip holds none
#: of the target's points, which would read as no floor at all.
TRIAL_MM = (0.1, 0.2, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("targets", nargs="+", type=Path)
    parser.add_argument("--aim", type=float, default=2.0, help="end floor aim, %% of length")
    args = parser.parse_args()
    print(
        f"| target | solid ends now (mm) | end floor now (%) | longest end for <= {args.aim:g} % "
        "(low X / high X, mm) | end floor at "
        + ", ".join(f"{c:g}" for c in TRIAL_MM)
        + " mm (%, low X / high X) |"
    )
    print("|---|---|---|---|---|")
    for path in args.targets:
        check = design_file(path).design.verification
        target = check.target
        ends = (float(target.upper[0, 0]), float(target.upper[-1, 0]))
        points, length = target.surface_samples, target.length

        def floor(caps, points=points, ends=ends, length=length):
            return 100.0 * metrics.end_floor(points, ends, caps)[0] / length

        per_end, longest = [], []
        for side in (0, 1):
            values = [floor((c, 0.0) if side == 0 else (0.0, c)) for c in TRIAL_MM]
            met = [c for c, v in zip(TRIAL_MM, values, strict=True) if v <= args.aim]
            per_end.append(values)
            longest.append(f"{max(met):g}" if met else "none")
        caps = check.cap_lengths
        trials = ", ".join(f"{a:.2f} / {b:.2f}" for a, b in zip(*per_end, strict=True))
        print(
            f"| {path.stem} | {caps[0]:.2f} / {caps[1]:.2f} | {floor(caps):.2f} | "
            f"{' / '.join(longest)} | {trials} |"
        )


if __name__ == "__main__":
    main()
