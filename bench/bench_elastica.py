"""Benchmark: closed-form elastica shape vs. numerical integration of the elastica ODE.

Run with ``.venv/bin/python bench/bench_elastica.py``. Prints, from one run, the
time to compute the same ribbon at the same 200 points both ways, at matched
accuracy, and their ratio.

How accuracy is matched: the reference is the ODE integrated with DOP853 at
rtol = atol = 1e-13 (the tightest that DOP853 honours). The accuracy target is a
largest deviation of 1e-10 * l from that reference over the 200 points, in both
y and z. The closed form meets it by a wide margin; the ODE is timed at the
loosest tolerance of a ladder (1e-7 ... 1e-13) that meets it. The ODE is given
lambda = 2K/l and kappa_max = 4kK/l from the closed form and integrates only the
half [0, l/2] (the 200 points are symmetric), both of which favour the ODE.

Timings use time.perf_counter, best of several repeats (best is the least
noisy estimate of the cost). Nothing is asserted about wall-clock time.
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy import integrate, special

from kirigami_cli.mechanics import elastica as el

M = float(el.m_from_apex_to_chord(0.5))  # a semicircle-like ribbon, h/c = 1/2
LENGTH = 40.0  # mm
N_POINTS = 200
TARGET = 1e-10  # largest deviation from the reference, as a fraction of l
LADDER = [1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12, 1e-13]
S = np.linspace(-LENGTH / 2, LENGTH / 2, N_POINTS)
S_HALF = S[N_POINTS // 2 :]  # s >= 0; the other half is its mirror image


def closed_form():
    return el.shape(M, LENGTH, S)


def ode(tol: float):
    """The ribbon from the elastica ODE theta'' = -lambda^2 sin(theta), from the apex."""
    K = special.ellipk(M)
    lam2 = (2.0 * K / LENGTH) ** 2

    def rhs(_s, x):
        th = x[0]
        return [x[1], -lam2 * math.sin(th), math.cos(th), -math.sin(th)]

    kappa0 = 4.0 * math.sqrt(M) * K / LENGTH
    h = math.sqrt(M) * LENGTH / K
    sol = integrate.solve_ivp(
        rhs, (0.0, LENGTH / 2), [0.0, kappa0, 0.0, h], method="DOP853",
        rtol=tol, atol=tol * 1e-2, t_eval=S_HALF,
    )  # fmt: skip
    y_half, z_half = sol.y[2], sol.y[3]
    return np.concatenate([-y_half[::-1], y_half]), np.concatenate([z_half[::-1], z_half])


def deviation(a, b) -> float:
    return max(np.max(np.abs(a[0] - b[0])), np.max(np.abs(a[1] - b[1]))) / LENGTH


def best_time(func, *args, repeats: int = 7, min_time: float = 0.05) -> float:
    """Best per-call time (s) over ``repeats`` batches of at least ``min_time`` each."""
    n = 1
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            func(*args)
        if time.perf_counter() - t0 >= min_time:
            break
        n *= 2
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(n):
            func(*args)
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def main() -> None:
    ref = ode(1e-13)
    cf = closed_form()
    print(
        f"Ribbon: m = {M:.6f} (h/c = 0.5), l = {LENGTH:g} mm, {N_POINTS} points, s in [-l/2, l/2]"
    )
    print("Reference: solve_ivp DOP853, rtol = 1e-13, atol = 1e-15")
    print(f"Accuracy target: max |dy|, |dz| <= {TARGET:g} * l vs the reference at the same points")
    print(f"  closed form            max deviation {deviation(cf, ref):.1e} * l")
    chosen = None
    for tol in LADDER:
        dev = deviation(ode(tol), ref)
        ok = dev <= TARGET
        print(f"  ODE rtol = {tol:.0e}      max deviation {dev:.1e} * l {'ok' if ok else ''}")
        if ok and chosen is None:
            chosen = tol
    if chosen is None:
        raise SystemExit("no ODE tolerance met the target")
    print(f"  -> ODE timed at rtol = {chosen:.0e} (the loosest meeting the target)")

    t_cf = best_time(closed_form)
    t_ode = best_time(ode, chosen)
    print("Timing (time.perf_counter, best of 7 repeats):")
    print(f"  closed form  elastica.shape       {t_cf * 1e6:9.1f} us")
    print(f"  ODE          solve_ivp DOP853     {t_ode * 1e6:9.1f} us")
    print(f"  ratio ODE / closed form           {t_ode / t_cf:9.0f} x")

    # the forward model's use: ~100 ribbons at a time, m from each chord ratio
    rho = np.linspace(0.3, 0.99, 100)

    def closed_form_batch():
        m = el.m_from_chord_ratio(rho)
        return el.shape(m[:, None], LENGTH, S[None, :])

    t_batch = best_time(closed_form_batch)
    print("100 ribbons at once (the forward model's use), m from each chord ratio:")
    print(f"  closed form  m_from_chord_ratio + shape, vectorised {t_batch * 1e6:9.1f} us")
    print(f"  ODE          100 x solve_ivp (estimated from one)    {100 * t_ode * 1e6:9.1f} us")
    print(f"  ratio                                               {100 * t_ode / t_batch:9.0f} x")


if __name__ == "__main__":
    main()
