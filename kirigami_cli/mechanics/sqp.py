"""A small SQP solver for smooth problems with few constraints and exact gradients.

Minimises ``f(x)`` subject to ``c_eq(x) = 0`` and ``c_in(x) >= 0``, the problem the
energy model solves at every strain (:mod:`kirigami_cli.mechanics.equilibrium`).
It is the method of scipy's SLSQP (Kraft 1988) in a few lines of numpy: a
damped-BFGS Hessian of the Lagrangian starting from the identity, a quadratic
subproblem per iteration, and a backtracking search on the L1 merit function.
Two things differ: the subproblem is solved by an active-set loop on the KKT
equations (the energy model has a handful of equalities and at most a few active
inequalities, so a dense solve of size ``n + active`` is the cheap way), and a
second-order correction keeps full steps near the solution (the grip closure is
a curved constraint). It exists because ``import scipy.optimize`` takes longer
than a verified design's whole solve; :mod:`~kirigami_cli.mechanics.equilibrium`
falls back on SLSQP where this solver stops without convergence.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["SqpResult", "minimize"]

#: Inequalities this far below zero (in the linearised subproblem) are violated.
_FEASIBILITY_TOL = 1e-12

#: Armijo constant and the step's shrink factor of the merit line search.
_ARMIJO = 1e-4
_SHRINK = 0.5
_MIN_STEP = 1e-10

#: A solve that stalls (f no longer falls at its rounding level) has converged if
#: its Lagrangian's gradient is within this factor of ``gtol``.
_LOOSE = 10.0


@dataclass(frozen=True)
class SqpResult:
    """The outcome of :func:`minimize`.

    Attributes
    ----------
    x : ndarray, shape (n,)
        The last iterate.
    success : bool
        Whether the KKT conditions hold to the tolerances.
    iterations : int
    message : str
        Why the solver stopped.
    """

    x: np.ndarray
    success: bool
    iterations: int
    message: str


def minimize(
    fun: Callable[[np.ndarray], tuple[float, np.ndarray]],
    x0: np.ndarray,
    eq: Callable[[np.ndarray], np.ndarray],
    eq_jac: Callable[[np.ndarray], np.ndarray],
    ineq: Callable[[np.ndarray], np.ndarray],
    ineq_jac: Callable[[np.ndarray], np.ndarray],
    *,
    ftol: float = 1e-11,
    gtol: float = 1e-8,
    ctol: float = 1e-10,
    maxiter: int = 200,
) -> SqpResult:
    """Minimise ``fun`` subject to ``eq(x) = 0`` and ``ineq(x) >= 0``.

    Parameters
    ----------
    fun : callable
        ``x -> (f, grad f)``, a float and an (n,) array.
    x0 : ndarray, shape (n,)
        Start.
    eq, eq_jac : callable
        Equality residuals (m_e,) and their Jacobian (m_e, n).
    ineq, ineq_jac : callable
        Inequality values (m_i,), kept >= 0, and their Jacobian (m_i, n).
    ftol : float
        Also converged when ``f`` changes by less than this between iterations
        (relative to max(1, |f|)), the constraints are met and the gradient of the
        Lagrangian is within 10 ``gtol``: rounding can stop it short of ``gtol``.
    gtol : float
        Converged when the gradient of the Lagrangian (infinity norm, relative to
        max(1, |grad f|)) is below this and the constraints are met.
    ctol : float
        Largest constraint violation at convergence.
    maxiter : int

    Returns
    -------
    SqpResult
    """
    x = np.array(x0, dtype=float)
    n = x.size
    hess = np.eye(n)
    f, g = fun(x)
    ce, ae = eq(x), eq_jac(x)
    ci, ai = ineq(x), ineq_jac(x)
    active = np.flatnonzero(ci <= _FEASIBILITY_TOL)
    penalty = 0.0
    f_old = np.inf
    for it in range(1, maxiter + 1):
        step, lam_e, lam_i, active = _subproblem(hess, g, ce, ae, ci, ai, active)
        lagrangian_grad = g - ae.T @ lam_e - ai.T @ lam_i
        violation = _violation(ce, ci)
        scale = max(1.0, float(np.max(np.abs(g), initial=0.0)))
        grad_norm = float(np.max(np.abs(lagrangian_grad), initial=0.0))
        feasible = violation <= ctol
        # stalled: f no longer falls (SLSQP's test), with the gradient near zero
        stalled = abs(f_old - f) <= ftol * max(1.0, abs(f)) and grad_norm <= _LOOSE * gtol * scale
        if feasible and (grad_norm <= gtol * scale or stalled):
            return SqpResult(x, True, it, "converged")
        lam_max = max(np.max(np.abs(lam_e), initial=0.0), np.max(np.abs(lam_i), initial=0.0))
        penalty = max(1.5 * lam_max, 0.5 * (penalty + lam_max), 1e-8)
        merit = f + penalty * violation
        slope = float(g @ step) - penalty * violation
        accepted = None
        alpha = 1.0
        while alpha >= _MIN_STEP:
            trial = x + alpha * step
            if alpha == 1.0:
                trial = _with_correction(trial, eq, eq_jac, ineq, ineq_jac, active)
            f_t, g_t = fun(trial)
            ce_t, ci_t = eq(trial), ineq(trial)
            merit_t = f_t + penalty * _violation(ce_t, ci_t)
            if np.isfinite(merit_t) and merit_t <= merit + _ARMIJO * alpha * min(slope, 0.0):
                accepted = (trial, f_t, g_t, ce_t, ci_t)
                break
            alpha *= _SHRINK
        if accepted is None:
            # no decrease at the rounding level of the merit: a stationary point if
            # the KKT residuals are small, otherwise a failure
            ok = feasible and grad_norm <= _LOOSE * gtol * scale
            message = "converged (no further decrease)" if ok else "line search failed"
            return SqpResult(x, ok, it, message)
        x_new, f_new, g_new, ce, ci = accepted
        ae, ai = eq_jac(x_new), ineq_jac(x_new)
        s = x_new - x
        y = (g_new - ae.T @ lam_e - ai.T @ lam_i) - lagrangian_grad
        hess = _damped_bfgs(hess, s, y)
        f_old = f
        x, f, g = x_new, f_new, g_new
    return SqpResult(x, False, maxiter, "iteration limit reached")


def _violation(ce: np.ndarray, ci: np.ndarray) -> float:
    """L1 norm of the constraint violation."""
    return float(np.sum(np.abs(ce)) + np.sum(np.maximum(-ci, 0.0)))


def _subproblem(hess, g, ce, ae, ci, ai, active):
    """Step of ``min g d + d H d / 2`` s.t. ``ae d + ce = 0``, ``ai d + ci >= 0``.

    An active-set loop on the KKT equations, started from the last iteration's
    active inequalities: drop the most negative multiplier, add the most violated
    inequality, until neither is left (or the loop would cycle). Where as many
    constraints are held as there are unknowns, the violated one comes in for
    one of them instead.

    Returns
    -------
    step : ndarray, shape (n,)
    lam_e, lam_i : ndarray
        Multipliers of the equalities (m_e,) and of all inequalities (m_i,), zero
        where inactive.
    active : ndarray of int
        The inequalities held at equality.
    """
    n, m_i = g.size, ci.size
    work = list(active)
    seen = set()
    lam_i = np.zeros(m_i)
    for _ in range(2 * m_i + 2):
        rows = np.vstack([ae, ai[work]]) if work else ae
        rhs = np.concatenate([ce, ci[work]])
        step, lam = _kkt(hess, g, rows, rhs, n)
        lam_e, lam_w = lam[: ce.size], lam[ce.size :]
        key = tuple(sorted(work))
        if key in seen:
            break
        seen.add(key)
        if lam_w.size and np.min(lam_w) < 0.0:
            work.pop(int(np.argmin(lam_w)))
            continue
        slack = ci + ai @ step
        slack[work] = np.inf
        if m_i and np.min(slack) < -_FEASIBILITY_TOL:
            violated = int(np.argmin(slack))
            if ce.size + len(work) >= n:
                # as many constraints held as unknowns: the violated one can only
                # come in for one of them (a vertex), the swap that solves it
                swapped = _swap_in(hess, g, ce, ae, ci, ai, work, violated)
                if swapped is not None:
                    work = swapped
                    continue
            work.append(violated)
            continue
        break
    if ce.size + len(work) > n:
        # more constraints held than unknowns: the loop has no KKT point to offer;
        # where the working sets are few (small problems only), try them all
        found = _every_working_set(hess, g, ce, ae, ci, ai)
        if found is not None:
            return found
    lam_i[work] = lam_w
    return step, lam_e, lam_i, np.array(sorted(work), dtype=int)


#: Most working sets :func:`_every_working_set` tries.
_MAX_WORKING_SETS = 256


def _every_working_set(hess, g, ce, ae, ci, ai):
    """The subproblem's KKT point by trying every working set of at most
    ``n - m_e`` inequalities, fewest first, or None (none found, or too many sets)."""
    from itertools import combinations
    from math import comb

    n, m_i = g.size, ci.size
    sizes = range(0, max(0, n - ce.size) + 1)
    if sum(comb(m_i, k) for k in sizes) > _MAX_WORKING_SETS:
        return None
    for k in sizes:
        for work in combinations(range(m_i), k):
            found = _kkt_point(hess, g, ce, ae, ci, ai, list(work))
            if found is not None:
                step, lam = found
                lam_i = np.zeros(m_i)
                lam_i[list(work)] = lam[ce.size :]
                return step, lam[: ce.size], lam_i, np.array(work, dtype=int)
    return None


def _swap_in(hess, g, ce, ae, ci, ai, work, violated):
    """A working set with ``violated`` in place of one of ``work`` whose step
    is the subproblem's KKT point (:func:`_kkt_point`), or None."""
    for out in work:
        trial = [w for w in work if w != out] + [violated]
        if _kkt_point(hess, g, ce, ae, ci, ai, trial) is not None:
            return trial
    return None


def _kkt_point(hess, g, ce, ae, ci, ai, work):
    """``(step, lam)`` of the equality-constrained step holding the inequalities
    ``work``, if it meets the other linearised inequalities and its multipliers
    of ``work`` are >= 0 (the subproblem's KKT point); else None."""
    rows = np.vstack([ae, ai[work]]) if work else ae
    step, lam = _kkt(hess, g, rows, np.concatenate([ce, ci[work]]), g.size)
    slack = ci + ai @ step
    slack[work] = np.inf
    held = lam[ce.size :]
    if (held.size and np.min(held) < 0.0) or (slack.size and np.min(slack) < -_FEASIBILITY_TOL):
        return None
    return step, lam


def _kkt(hess, g, rows, rhs, n):
    """Solve ``[H -A^T; A 0] [d; lam] = [-g; -c]`` (least squares if singular)."""
    m = rows.shape[0]
    kkt = np.zeros((n + m, n + m))
    kkt[:n, :n] = hess
    kkt[:n, n:] = -rows.T
    kkt[n:, :n] = rows
    b = np.concatenate([-g, -rhs])
    try:
        sol = np.linalg.solve(kkt, b)
    except np.linalg.LinAlgError:
        sol = np.linalg.lstsq(kkt, b, rcond=None)[0]
    return sol[:n], sol[n:]


def _with_correction(trial, eq, eq_jac, ineq, ineq_jac, active):
    """The full step plus a second-order correction: the minimum-norm move back
    onto the linearised constraints held (equalities, active inequalities)."""
    ce = eq(trial)
    rows, res = eq_jac(trial), ce
    if active.size:
        rows = np.vstack([rows, ineq_jac(trial)[active]])
        res = np.concatenate([ce, ineq(trial)[active]])
    if res.size == 0 or not np.all(np.isfinite(res)):
        return trial
    return trial - np.linalg.lstsq(rows, res, rcond=None)[0]


def _damped_bfgs(hess, s, y):
    """Powell's damped BFGS update: keeps the Hessian positive definite."""
    hs = hess @ s
    shs = float(s @ hs)
    if shs <= 1e-300:
        return hess
    sy = float(s @ y)
    if sy < 0.2 * shs:
        theta = 0.8 * shs / (shs - sy)
        y = theta * y + (1.0 - theta) * hs
        sy = float(s @ y)
    return hess + np.outer(y, y) / sy - np.outer(hs, hs) / shs
