"""Benchmark of the forward model, as ratios against baselines measured in the same run.

Run:  .venv/bin/python bench/bench_forward.py

Prints

1. the closed-form ribbon shape against numerical integration of the elastica
   ODE for the same ribbon at the same accuracy (reusing bench/bench_elastica.py,
   which documents how the accuracy is matched); aim: ratio >= 100;
2. an energy-model strain sweep of a 40-ribbon circular sheet over 10 strains
   (0.03 ... 0.30), absolute (aim: under 1 s) and as ratios against a kinematic
   sweep of the same sheet and against a fixed numpy workload (a 256 x 256
   matrix product repeated 20 times, single-threaded BLAS or not), so the numbers
   travel between machines;
3. what modelling straight end edges as ribbons does (docs/forward-model.md,
   section 1): the bundled vase (affine design) against its target at eps_re in
   both models with ``end_edges="ribbon"`` and ``"boundary"``, and the strain the
   Fig. 1 sheets can reach with end-edge ribbons.

Times are the median of interleaved repeats (shared, noisy machines). Nothing is
asserted about wall-clock time.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_elastica  # noqa: E402

from kirigami_cli.defaults import BOUNDARY_SAMPLES
from kirigami_cli.design.pipeline import make_design  # noqa: E402
from kirigami_cli.design.verify import TargetShape, compare  # noqa: E402
from kirigami_cli.geometry.outline import upper_half  # noqa: E402
from kirigami_cli.geometry.precursor import build_precursor  # noqa: E402
from kirigami_cli.io.target_file import load_target  # noqa: E402
from kirigami_cli.mechanics import boundary, elastica, forward

VASE = Path(__file__).resolve().parent.parent / "designs" / "vase.toml"

STRAINS = np.linspace(0.03, 0.30, 10)
REPEATS = 5
SHEET = {"ribbon_width": 1.5, "cut_width": 0.2, "boundary_width": 0.75}


def forty_ribbon_circle():
    """The smallest circle (0.1 mm steps) with 40 ribbons of the paper's sheet."""
    size = 60.0
    while True:
        pre = build_precursor(forward.basic_outline("circle", size), **SHEET)
        if len(pre.ribbons) >= 40:
            return pre, size
        size += 0.1


def numpy_workload():
    rng = np.random.default_rng(0)
    a = rng.standard_normal((256, 256))
    for _ in range(20):
        a = np.tanh(a @ a.T / 256.0)
    return a


def timed(func) -> float:
    t0 = time.perf_counter()
    func()
    return time.perf_counter() - t0


def main() -> None:
    print("1. ribbon shape: closed form vs ODE integration (bench/bench_elastica.py)")
    ref = bench_elastica.ode(1e-13)
    chosen = next(
        tol
        for tol in bench_elastica.LADDER
        if bench_elastica.deviation(bench_elastica.ode(tol), ref) <= bench_elastica.TARGET
    )
    dev_cf = bench_elastica.deviation(bench_elastica.closed_form(), ref)
    t_cf = bench_elastica.best_time(bench_elastica.closed_form)
    t_ode = bench_elastica.best_time(bench_elastica.ode, chosen)
    print(
        f"   accuracy target {bench_elastica.TARGET:g} * l: closed form {dev_cf:.1e} * l, "
        f"ODE at rtol {chosen:.0e}"
    )
    print(
        f"   one ribbon:  closed form {t_cf * 1e6:8.1f} us   ODE {t_ode * 1e6:8.1f} us"
        f"   ratio {t_ode / t_cf:.0f} x"
    )
    # the forward model's use: all ribbons at once, m from each chord ratio
    rho = np.linspace(0.3, 0.99, 100)
    s = bench_elastica.S[None, :]

    def batch():
        m = elastica.m_from_chord_ratio(rho)
        return elastica.shape(m[:, None], bench_elastica.LENGTH, s)

    t_batch = bench_elastica.best_time(batch)
    print(
        f"   100 ribbons: closed form {t_batch * 1e6:8.1f} us   ODE {100 * t_ode * 1e6:8.1f} us"
        f"   ratio {100 * t_ode / t_batch:.0f} x  (vectorised, as the forward model calls it)"
    )

    pre, size = forty_ribbon_circle()
    print(
        f"2. strain sweep, circle of diameter {size:.1f} mm, {len(pre.ribbons)} ribbons, "
        f"{len(STRAINS)} strains {STRAINS[0]:.2f}..{STRAINS[-1]:.2f}, "
        f"{BOUNDARY_SAMPLES} boundary segments per half"
    )

    def energy():
        return forward.sweep(pre, STRAINS, model="energy", **forward.PAPER_SHEET)

    def kinematic():
        return forward.sweep(pre, STRAINS, model="kinematic", **forward.PAPER_SHEET)

    energy()  # warm up imports and caches
    t_e, t_k, t_w = [], [], []
    for _ in range(REPEATS):
        t_e.append(timed(energy))
        t_k.append(timed(kinematic))
        t_w.append(timed(numpy_workload))
    te, tk, tw = (statistics.median(t) for t in (t_e, t_k, t_w))
    path = energy()
    print(f"   energy sweep     {te * 1e3:8.1f} ms  (aim < 1000 ms)")
    print(f"   kinematic sweep  {tk * 1e3:8.1f} ms  -> energy / kinematic = {te / tk:.1f} x")
    print(f"   numpy workload   {tw * 1e3:8.1f} ms  -> energy / workload  = {te / tw:.2f} x")
    last = path[-1]
    k_norm = last.gaussian_curvature * (0.5 * size) ** 2
    print(
        f"   at strain {last.strain:.2f}: K R^2 = {k_norm:.3f}, "
        f"m = {last.m.min():.3f}..{last.m.max():.3f}, peak bending strain "
        f"{last.peak_bending_strain * 100:.2f} %"
    )
    end_edges()


def end_edges() -> None:
    """Section 3: the vase's verification and the basic sheets' reach, per end-edge model."""
    design = make_design(load_target(VASE))
    mp, sheet = design.mapping, design.target.sheet
    target = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    kwargs = {
        "youngs_modulus": sheet.material.youngs_modulus,
        "poisson": sheet.material.poisson,
        "thickness": sheet.thickness,
    }
    print(f"3. end edges: vase (affine design) at eps_re = {mp.eps_re:.4f}, deviation from target")
    for model in forward.MODELS:
        for mode in forward.END_EDGE_MODES:
            p = forward.predict(design.precursor, mp.eps_re, model=model, end_edges=mode, **kwargs)
            e = compare(target, p).error
            edge = p.end_edge
            ratio = ", ".join(f"{c:.3f}" for c in p.chord[edge] / p.length[edge]) or "-"
            print(
                f"   {model:9s} end_edges={mode:8s}  backbone max {e.backbone_max:5.2f} mm "
                f"({e.score:5.2f} %)  rms {e.backbone_rms:5.2f} mm  boundary max "
                f"{e.boundary_max:5.2f} mm  end-edge chord / length {ratio}"
            )
    for kind in ("square", "biconcave"):
        pre = forward.basic_precursor(kind)
        reach = boundary.reference(pre, BOUNDARY_SAMPLES, True).max_strain()
        old = boundary.reference(pre, BOUNDARY_SAMPLES, False).max_strain()
        print(
            f"   {kind:9s} reachable strain: {reach:.4f} with end-edge ribbons, "
            f"{old:.4f} with end_edges='boundary'"
        )


if __name__ == "__main__":
    main()
