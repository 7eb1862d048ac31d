"""The gripper's design rule: closing angle against k_bo and strain, 3D model.

Run:  .venv/bin/python bench/gripper_rule.py OUT_STEM [--k-bo 0.4,0.5,...] [--strains 0.1,0.2,0.3]
      (make gripper-rule: OUT_STEM = out/gripper-rule; about 45 minutes, most of them
      k_bo = 1.25 and 2 in steps that shrink as the 3D model nears where it stops)
      .venv/bin/python bench/gripper_rule.py OUT_STEM --chart-only  (redraw OUT_STEM.png
      from OUT_STEM.csv)

For each k_bo, the gripper of ``kirigami gripper K_BO`` (width 30 mm, or with
``--semi-axis-across B`` the width 2 B / k_bo that keeps the units B across; gap 8 mm,
the bundled sheet: PET 0.127 mm, 1.5 mm ribbons, 1 mm band) is stretched in jaw
grips through the strains (one sweep, as `kirigami gripper K_BO --strain ...`),
and its closing angle (0 flat, 180 with the far tips together), tip gap, band
strain and grip force are written to OUT_STEM.csv, charted in OUT_STEM.png beside
the paper's values (Hong et al. 2022, Fig. 7a-c: 0, 145 and 195 degrees at k_bo =
0.5, 1 and 2, the tips first touching at k_bo = 1; the paper does not define its
angle or normalisation, see kirigami_cli/design/gripper.py for ours), and printed
as a Markdown table with the first k_bo whose tips touch. A strain the 3D model
cannot follow ends that k_bo's sweep; the strains reached are kept.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

#: Read from the paper's Fig. 7a-c: (k_bo, angle between the tips, degrees).
PAPER = ((0.5, 0.0), (1.0, 145.0), (2.0, 195.0))


def main() -> None:
    from kirigami_cli.app.gripper_run import run_gripper
    from kirigami_cli.errors import DesignError

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_stem", type=Path)
    parser.add_argument("--k-bo", default="0.4,0.5,0.75,1,1.25,1.5,2")
    parser.add_argument("--strains", default="0.1,0.2,0.3")
    parser.add_argument("--chart-only", action="store_true")
    parser.add_argument(
        "--semi-axis-across",
        type=float,
        help="hold the end units' semi-axis across the stretch at this (mm) and let the "
        "width follow (2 x it / k_bo), instead of holding the width at 30 mm",
    )
    args = parser.parse_args()
    if args.chart_only:
        rows = _read(args.out_stem.with_suffix(".csv"))
        _chart(rows, sorted({c.strain for _, c, _, _ in rows}), args.out_stem.with_suffix(".png"))
        return
    k_values = [float(k) for k in args.k_bo.split(",")]
    strains = [float(s) for s in args.strains.split(",")]
    rows, notes = [], {}
    for k in k_values:
        t0 = time.perf_counter()
        try:
            width = 30.0 if args.semi_axis_across is None else 2.0 * args.semi_axis_across / k
            run = run_gripper(k, width=width, strains=strains, grip="jaw")
        except DesignError as exc:
            notes[k] = str(exc)
            continue
        seconds = time.perf_counter() - t0
        if run.stopped:
            notes[k] = run.stopped
        for c in run.closing:
            rows.append((k, c, c.touching(run.thickness), seconds))
        print(f"k_bo {k:g}: {len(run.closing)} strains in {seconds:.0f} s", flush=True)
    args.out_stem.parent.mkdir(parents=True, exist_ok=True)
    lines = ["k_bo,strain,closing_angle_deg,tip_gap_mm,tips_touch,band_strain_pct,grip_force_n"]
    lines += [
        f"{k:g},{c.strain:g},{c.angle:.3f},{c.tip_gap:.4f},{int(t)},"
        f"{100 * c.band_strain:.3f},{c.grip_force:.5g}"
        for k, c, t, _ in rows
    ]
    args.out_stem.with_suffix(".csv").write_text("\n".join(lines) + "\n", encoding="utf-8")
    _chart(rows, strains, args.out_stem.with_suffix(".png"))
    print("\n| k_bo | strain | closing angle | tips apart | band strain | grip force |")
    print("|---|---|---|---|---|---|")
    for k, c, t, _ in rows:
        touch = " (touch)" if t else ""
        print(
            f"| {k:g} | {c.strain:g} | {c.angle:.1f} deg{touch} | {c.tip_gap:.1f} mm "
            f"| {100 * c.band_strain:.1f} % | {c.grip_force:.3g} N |"
        )
    touching = [k for k, _, t, _ in rows if t]
    print(
        f"\nfirst k_bo whose tips touch: {min(touching):g}"
        if touching
        else f"\nthe tips touch at no k_bo up to {max(k_values):g} (eps <= {max(strains):g})"
    )
    for k, why in notes.items():
        print(f"k_bo {k:g}: {why}")


def _read(path: Path) -> list:
    """The rows of a CSV this script wrote, as ``(k_bo, Closing, touching, seconds)``."""
    from kirigami_cli.app.gripper_run import Closing

    rows = []
    for line in path.read_text(encoding="utf-8").splitlines()[1:]:
        k, eps, angle, gap, touch, band, force = (float(v) for v in line.split(","))
        rows.append((k, Closing(eps, angle, gap, band / 100.0, force), bool(touch), 0.0))
    return rows


def _chart(rows, strains, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.5))
    for eps in strains:
        pts = sorted((k, c.angle) for k, c, _, _ in rows if c.strain == eps)
        if pts:
            ax.plot(*zip(*pts, strict=True), "o-", label=f"3D model, eps {eps:g}")
    ax.plot(*zip(*PAPER, strict=True), "ks--", label="paper, Fig. 7a-c (max. strain)")
    ax.axhline(180.0, color="grey", lw=0.8, ls=":")
    ax.text(
        0.01,
        183.0,
        "tips together (our 180)",
        color="grey",
        fontsize=8,
        transform=ax.get_yaxis_transform(),
    )
    ax.set_xlabel("normalised boundary curvature k_bo = kappa_tip * width / 2")
    ax.set_ylabel("closing angle (deg)")
    ax.set_ylim(-5, 215)
    ax.legend(fontsize=8, loc="center right")
    ax.set_title("closing against k_bo")
    for k in sorted({k for k, _, _, _ in rows}):
        pts = [(c.strain, c.angle) for kk, c, _, _ in rows if kk == k]
        bx.plot(*zip(*pts, strict=True), "o-", label=f"k_bo {k:g}")
    bx.set_xlabel("applied strain")
    bx.set_ylabel("closing angle (deg)")
    bx.legend(fontsize=8)
    bx.set_title("closing against strain (3D model, jaw grips)")
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


if __name__ == "__main__":
    main()
