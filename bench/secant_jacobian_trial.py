"""A trial not kept: optimize's search with a secant (Broyden) Jacobian.

Run:  .venv/bin/python bench/secant_jacobian_trial.py      (about 4 minutes)
      [--refresh K] [--misfit F] [--target STEM --samples N --width MM]

optimize's least squares take their Jacobian by forward differences at every
point the trust region accepts: ``nodes + 1`` energy-model solves each, most of
the search's solves. Broyden's rank-one update would instead correct the last
Jacobian with the step just taken and the residual's change over it (both known
already), so the differences are paid once per search. This script runs the
speed-accuracy chart's optimize designs (five targets, three curve resolutions,
two ribbon widths; no polish) as shipped and with that update put in through
``scipy.optimize.least_squares``'s ``jac`` argument, and prints, for each, the
surface distance (measured as the chart measures it: the energy model at 128
boundary segments per half) and the energy-model solves optimize reports.
The package itself is not changed.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from speed_accuracy import LEVELS, REFERENCE_SAMPLES, RIBBON_WIDTHS, TARGETS, _target  # noqa: E402


class Secant:
    """``jac`` by differences at the first point asked, then Broyden's update;
    by differences again at every ``refresh``-th point (0: never), and wherever
    the last Jacobian mispredicted the step's change of the residual by more
    than ``misfit`` of it."""

    def __init__(self, fun, differences, refresh: int = 0, misfit: float = np.inf):
        self.fun, self.differences, self.last = fun, differences, None
        self.refresh, self.misfit, self.calls = refresh, misfit, 0

    def __call__(self, q):
        q = np.array(q, dtype=float)
        r = np.asarray(self.fun(q), dtype=float)  # cached by the search: no solve
        again = self.refresh and self.calls % self.refresh == 0
        self.calls += 1
        if self.last is None or again:
            jac = np.array(self.differences(q), dtype=float)
        else:
            q0, r0, jac0 = self.last
            step, change = q - q0, r - r0
            wrong = change - jac0 @ step
            length = float(step @ step)
            if length == 0.0:
                jac = jac0
            elif np.linalg.norm(wrong) > self.misfit * np.linalg.norm(change):
                jac = np.array(self.differences(q), dtype=float)
            else:
                jac = jac0 + np.outer(wrong, step) / length
        self.last = (q, r, jac)
        return jac.copy()


def _design(target, boundary_samples: int, secant: bool, refresh: int = 0, misfit=np.inf):
    import scipy.optimize

    from kirigami_cli.design.pipeline import Options, make_design, verify_design
    from kirigami_cli.errors import DesignError

    real = scipy.optimize.least_squares

    def with_secant(fun, x0, jac=None, **kw):
        return real(fun, x0, jac=Secant(fun, jac, refresh, misfit), **kw)

    if secant:
        scipy.optimize.least_squares = with_secant
    try:
        design = make_design(
            target, Options(method="optimize", verify=False, boundary_samples=boundary_samples)
        )
    except DesignError as exc:
        return f"refused: {exc}", None
    finally:
        scipy.optimize.least_squares = real
    solves = next(
        int(m.group(1))
        for note in design.report["notes"]
        if (m := re.search(r"(\d+) energy-model solves", note))
    )
    return verify_design(design, boundary_samples=REFERENCE_SAMPLES).error.score, solves


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--refresh", type=int, default=0, help="differences every K-th point")
    parser.add_argument("--misfit", type=float, default=np.inf, help="differences on a misfit")
    parser.add_argument("--target", help="this target only (a file stem: dome)")
    parser.add_argument("--samples", type=int, help="this curve sampling only (101, 401, 1601)")
    parser.add_argument("--width", type=float, help="this ribbon width only (mm)")
    args = parser.parse_args()
    print(
        "| target | curve samples | ribbon width (mm) | surface distance (%): "
        "differences -> secant | solves: differences -> secant |"
    )
    print("|---|---|---|---|---|")
    worse = better = 0
    for path in TARGETS:
        for _label, samples, bsamples in LEVELS:
            for width in RIBBON_WIDTHS:
                if (
                    (args.target and path.stem != args.target)
                    or (args.samples and samples != args.samples)
                    or (args.width and width != args.width)
                ):
                    continue
                target = _target(path, samples, width)
                (e0, n0), (e1, n1) = (
                    _design(target, bsamples, s, args.refresh, args.misfit) for s in (False, True)
                )
                if isinstance(e0, float) and isinstance(e1, float):
                    worse += e1 > e0 + 5e-4
                    better += e1 < e0 - 5e-4
                    cell = f"{e0:.3f} -> {e1:.3f}"
                else:
                    cell = f"{e0} -> {e1}"
                print(f"| {path.stem} | {samples} | {width:g} | {cell} | {n0} -> {n1} |")
    print(f"\nsecant worse in {worse} designs, better in {better} (by more than 0.0005 %)")


if __name__ == "__main__":
    main()
