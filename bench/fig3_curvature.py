"""Fig. 3 of Hong et al. (2022) from the energy model: Gaussian curvature at the
centre against boundary curvature and strain.

Run:  .venv/bin/python bench/fig3_curvature.py out/fig3.png out/fig3.csv

Two families of 30 mm wide sheets whose top and bottom edges are circular arcs
of normalised curvature k_bar = k_bo R (R = 15 mm; ribbons 1.5 mm, boundary
0.75 mm, cuts 0.2 mm, PET 127 um):

* convex (Fig. 3a): centre height 30 mm, k_bar from 0.2 to 1 (1 is the circle);
* concave (Fig. 3b): straight ends 45 mm tall, k_bar from -0.2 to -0.95.

Each sheet is swept in strain (continuation) up to 95 % of the strain at which
its boundary would be pulled straight (capped at 0.5 for the convex family and
1.5 for the concave one). The chart shows K R^2 against k_bar and strain (a, b)
and |dK / K_max| against |dk_b / k_bo| (c), with the slope of a least-squares
line through the origin printed (the paper reports about 1, Eq. 7).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.mechanics import boundary, forward

WIDTH = 30.0
R = 0.5 * WIDTH
SHEET = {"ribbon_width": 1.5, "cut_width": 0.2, "boundary_width": 0.75}
CONVEX = [0.2, 0.4, 0.6, 0.8, 1.0]
CONCAVE = [-0.2, -0.4, -0.6, -0.8, -0.95]
STEPS = 14
SAMPLES = 96


def outline(k_bar: float) -> np.ndarray:
    if k_bar > 0.0:
        sag = R * (1.0 - math.sqrt(1.0 - k_bar * k_bar)) / k_bar
        return forward.curved_rectangle_outline(WIDTH, max(2.0 * (R - sag), 0.0), k_bar)
    return forward.curved_rectangle_outline(WIDTH, 1.5 * WIDTH, k_bar)


def family(k_bars, cap):
    rows = []
    for k_bar in k_bars:
        pre = build_precursor(outline(k_bar), **SHEET)
        eps_max = min(cap, 0.95 * boundary.reference(pre, SAMPLES).max_strain())
        strains = np.linspace(eps_max / STEPS, eps_max, STEPS)
        try:
            path = forward.sweep(pre, strains, boundary_samples=SAMPLES, **forward.PAPER_SHEET)
        except DesignError as exc:
            print(f"  k_bar = {k_bar:+.2f}: stopped ({exc})")
            continue
        k_norm = np.array([p.gaussian_curvature * R * R for p in path])
        k_max = np.max(np.abs(k_norm))
        for p, kn in zip(path, k_norm, strict=True):
            dkb = abs(p.boundary_curvature - p.boundary_curvature_flat) / abs(
                p.boundary_curvature_flat
            )
            rows.append(
                (k_bar, p.strain, kn, p.boundary_curvature, p.boundary_curvature_flat, dkb,
                 abs(kn) / k_max if k_max > 0 else 0.0)
            )  # fmt: skip
    return np.array(rows)


def slope_through_origin(x, y) -> float:
    return float(np.sum(x * y) / np.sum(x * x))


def chart(convex, concave, slope, png_path: Path):
    from kirigami_cli.io.export.png import figure_png

    def draw(fig):
        for i, (data, name) in enumerate(((convex, "a  convex"), (concave, "b  concave"))):
            ax = fig.add_subplot(1, 3, i + 1)
            lim = np.abs(data[:, 2]).max()
            sc = ax.scatter(
                data[:, 0], data[:, 1], c=data[:, 2], cmap="coolwarm", s=40, vmin=-lim, vmax=lim
            )
            fig.colorbar(sc, ax=ax, label="K R^2 at the centre")
            ax.set_xlabel("normalised boundary curvature k_bo R")
            ax.set_ylabel("strain")
            ax.set_title(name, fontsize=10)
        ax = fig.add_subplot(1, 3, 3)
        for data, marker in ((convex, "o"), (concave, "s")):
            for k_bar in np.unique(data[:, 0]):
                sel = data[:, 0] == k_bar
                ax.plot(data[sel, 5], data[sel, 6], marker, ms=4, label=f"k_bo R = {k_bar:+.2f}")
        x = np.linspace(0.0, 1.0, 2)
        ax.plot(x, x, "k--", lw=0.8, label="slope 1")
        ax.plot(x, slope * x, "k-", lw=0.8, label=f"fit {slope:.2f}")
        ax.set_xlabel("|dk_b / k_bo|")
        ax.set_ylabel("|dK / K_max|")
        ax.set_title("c", fontsize=10)
        ax.legend(fontsize=6, ncol=2)

    png_path.write_bytes(figure_png(draw, (13.0, 4.2), 110))


def main(argv: list[str]) -> None:
    if len(argv) != 2:
        raise SystemExit("usage: fig3_curvature.py OUT.png OUT.csv")
    png_path, csv_path = Path(argv[0]), Path(argv[1])
    png_path.parent.mkdir(parents=True, exist_ok=True)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    convex = family(CONVEX, 0.5)
    concave = family(CONCAVE, 1.5)
    both = np.vstack([convex, concave])
    slope_convex = slope_through_origin(convex[:, 5], convex[:, 6])
    slope_all = slope_through_origin(both[:, 5], both[:, 6])
    header = "k_bar,strain,K_R2,k_b,k_bo,abs_dkb_over_kbo,abs_dK_over_Kmax"
    csv_path.write_text(
        header + "\n" + "\n".join(",".join(f"{v:.6g}" for v in row) for row in both) + "\n",
        encoding="utf-8",
    )
    chart(convex, concave, slope_convex, png_path)
    for k_bar in CONVEX + CONCAVE:
        sel = both[:, 0] == k_bar
        if np.any(sel):
            last = both[sel][-1]
            print(f"k_bo R = {k_bar:+.2f}: at strain {last[1]:.3f} K R^2 = {last[2]:+.3f}, "
                  f"|dk_b/k_bo| = {last[5]:.3f}")  # fmt: skip
    print(
        "slope of |dK/K_max| against |dk_b/k_bo| (through the origin): "
        f"convex {slope_convex:.3f}, all {slope_all:.3f}  (paper: about 1)"
    )
    print(f"wrote {png_path} and {csv_path} in {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main(sys.argv[1:])
