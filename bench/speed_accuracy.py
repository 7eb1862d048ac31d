"""Speed against accuracy of the inverse methods (issue 4): a chart and its table.

Run:  .venv/bin/python bench/speed_accuracy.py [OUT_PREFIX]      (make speed-accuracy)

For the droplet, the vase and the extra targets in bench/targets/, every inverse
method (affine, local, optimize, and optimize with 16 solves of its polish on
the surface distance itself) is run at several resolutions: the target's
arc-length sampling, the ribbon width and, for optimize, the forward model's
boundary resolution. Each design's time is the in-process time of the method
alone (median of repeats for the fast ones); its shape error is measured the same
way for every point, by the energy model at 128 boundary segments per half on the
design's own precursor at its own eps_re: the surface distance between the
predicted sheet and the target surface (both ways), in % of the target's length.

Writes OUT_PREFIX.csv and OUT_PREFIX.png (default out/speed-accuracy; copy them
to docs/ on purpose): one panel per target, time (log axis) against error, the
Pareto front marked.
"""

from __future__ import annotations

import csv
import io
import statistics
import sys
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TARGETS = [ROOT / "designs" / "droplet.toml", ROOT / "designs" / "vase.toml"] + sorted(
    (ROOT / "bench" / "targets").glob("*.toml")
)
#: (label, curve samples, forward boundary segments per half)
LEVELS = [("coarse", 101, 32), ("medium", 401, 64), ("fine", 1601, 128)]
RIBBON_WIDTHS = [3.0, 1.5]
#: method labels; "optimize+polish" is optimize with POLISH solves on the surface
#: distance itself after its least squares (``--polish``)
METHODS = ["affine", "local", "optimize", "optimize+polish"]
POLISH = 16
REFERENCE_SAMPLES = 128


def _target(path: Path, samples: int, ribbon_width: float):
    from kirigami_cli.io.target_file import parse_target

    data = tomllib.loads(path.read_text())
    data["sampling"] = {"samples": samples}
    data["sheet"]["ribbon_width"] = ribbon_width
    return parse_target(data, base=path.parent, default_name=path.stem)


def _measure(target, method: str, boundary_samples: int):
    from kirigami_cli.design.pipeline import Options, make_design, verify_design
    from kirigami_cli.errors import DesignError

    polish = POLISH if method == "optimize+polish" else 0
    method = method.split("+")[0]
    opts = Options(method=method, verify=False, boundary_samples=boundary_samples, polish=polish)
    repeats = 1 if method == "optimize" else 3
    times = []
    try:
        for _ in range(repeats):
            t0 = time.perf_counter()
            design = make_design(target, opts)
            times.append(time.perf_counter() - t0)
    except DesignError as exc:
        return None, str(exc)
    mp = design.mapping
    check = verify_design(design, boundary_samples=REFERENCE_SAMPLES)
    return (statistics.median(times), check.error.score, mp.eps_re, len(design.precursor.slits)), ""


def pareto(points: list[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats in both time and error."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def main() -> None:
    prefix = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "out" / "speed-accuracy"
    rows = []
    for path in TARGETS:
        for label, samples, bsamples in LEVELS:
            for width in RIBBON_WIDTHS:
                target = _target(path, samples, width)
                # affine and local do not use the forward model: their resolutions
                # are the sampling and the ribbon width; optimize also uses bsamples
                for method in METHODS:
                    got, why = _measure(target, method, bsamples)
                    row = {
                        "target": path.stem,
                        "method": method,
                        "level": label,
                        "curve_samples": samples,
                        "boundary_samples": bsamples if "optimize" in method else "",
                        "ribbon_width_mm": width,
                        "time_s": "",
                        "error_percent": "",
                        "eps_re": "",
                        "slits": "",
                        "refused": why,
                    }
                    if got is not None:
                        row.update(
                            time_s=f"{got[0]:.6f}",
                            error_percent=f"{got[1]:.4f}",
                            eps_re=f"{got[2]:.5f}",
                            slits=got[3],
                        )
                    rows.append(row)
                    print(
                        f"{path.stem:8s} {method:8s} {label:6s} w={width:<4g} "
                        + (f"{got[0]:8.3f} s  {got[1]:7.3f} %" if got else f"refused: {why[:60]}"),
                        flush=True,
                    )
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    prefix.parent.mkdir(parents=True, exist_ok=True)
    prefix.with_suffix(".csv").write_text(buf.getvalue())
    _chart(rows, prefix.with_suffix(".png"))
    print(f"wrote {prefix.with_suffix('.csv')} and {prefix.with_suffix('.png')}")


def _chart(rows, path: Path) -> None:
    from matplotlib.lines import Line2D
    from matplotlib.ticker import NullFormatter

    from kirigami_cli.io.export.png import figure_png

    names = list(dict.fromkeys(r["target"] for r in rows))
    cols = 3
    nrows = (len(names) + cols - 1) // cols
    style = {
        "affine": ("o", "tab:blue"),
        "local": ("s", "tab:green"),
        "optimize": ("^", "tab:red"),
        "optimize+polish": ("v", "tab:purple"),
    }

    def draw(fig):
        for k, name in enumerate(names):
            ax = fig.add_subplot(nrows, cols, k + 1)
            done = [r for r in rows if r["target"] == name and r["time_s"]]
            pts = [(float(r["time_s"]), max(float(r["error_percent"]), 1e-3)) for r in done]
            for method, (marker, colour) in style.items():
                sel = [p for p, r in zip(pts, done, strict=True) if r["method"] == method]
                if sel:
                    ax.scatter(
                        *zip(*sel, strict=True), marker=marker, color=colour, label=method, s=28
                    )
            front = [pts[i] for i in pareto(pts)]
            if front:
                ax.step(*zip(*front, strict=True), where="post", color="black", lw=1)
            refused = sorted({r["method"] for r in rows if r["target"] == name and r["refused"]})
            title = name + (f"  (refused: {', '.join(refused)})" if refused else "")
            # time over decades (log), the error over a few % (linear: readable ticks)
            ax.set(xscale="log", title=title, xlabel="design time (s)")
            ax.set_ylabel("surface distance to the target (% of length)")
            ax.grid(True, which="both", alpha=0.3)
            ax.xaxis.set_minor_formatter(NullFormatter())  # "10^-2", not "6x10^-3"
        handles = [
            Line2D([], [], marker=mk, color=c, ls="", label=m) for m, (mk, c) in style.items()
        ] + [Line2D([], [], color="black", lw=1, label="Pareto front")]
        fig.legend(handles=handles, loc="lower right", fontsize=9)

    path.write_bytes(figure_png(draw, (4.2 * cols, 3.6 * nrows), 110))


if __name__ == "__main__":
    main()
