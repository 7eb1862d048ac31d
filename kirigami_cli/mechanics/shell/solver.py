"""Static equilibrium of the discrete shell: Newton with an inertia check.

Each step solves ``(H + tau diag|H|) d = -g`` with a sparse LU factorisation in
SuperLU's symmetric mode (diagonal pivots, the same permutation on both sides),
so the signs of the pivots are the signs of the eigenvalues (Sylvester's law of
inertia): the shift ``tau`` grows from 0 until the matrix is positive definite,
and a state is accepted only where the Hessian itself is positive definite, so
the solver ends on a stable equilibrium, never on the flat saddle a buckled
ribbon leaves behind. A backtracking line search on the energy makes every step
a descent step.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from kirigami_cli.errors import ConvergenceError

__all__ = ["FreeBlock", "NewtonResult", "factor", "minimize"]

#: Armijo constant of the line search.
_ARMIJO = 1e-4

#: A reused factorisation (chord step) is kept while each step shrinks the
#: largest gradient entry at least this much.
CHORD_CONTRACTION = 0.25


@dataclass(frozen=True)
class Factor:
    """LU factors of a symmetric matrix and its count of negative eigenvalues.

    ``order`` is the symmetric permutation the factors were computed in (None:
    the matrix's own order).
    """

    lu: object
    negative: int
    order: np.ndarray | None = None

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        if self.order is None:
            return self.lu.solve(rhs)  # type: ignore[attr-defined]
        out = np.empty_like(rhs)
        out[self.order] = self.lu.solve(rhs[self.order])  # type: ignore[attr-defined]
        return out


def _splu(csc: sp.csc_matrix, ordering: str):
    return spla.splu(
        csc, permc_spec=ordering, diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )


def _inertia(lu, order: np.ndarray | None) -> Factor:
    """The factors with their count of negative pivots (-1 where unknown: a zero
    pivot, or row interchanges broke the symmetric elimination)."""
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return Factor(lu, -1, order)
    pivots = lu.U.diagonal()
    if not np.all(np.isfinite(pivots)) or np.any(pivots == 0):
        return Factor(lu, -1, order)
    return Factor(lu, int(np.count_nonzero(pivots < 0)), order)


def factor(matrix: sp.spmatrix) -> Factor:
    """Factor a sparse symmetric matrix and count its negative eigenvalues.

    ``negative`` is -1 where the count is unknown (a zero pivot, or row
    interchanges broke the symmetric elimination).
    """
    try:
        lu = _splu(sp.csc_matrix(matrix), "MMD_AT_PLUS_A")
    except RuntimeError:  # exactly singular
        return Factor(None, -1)
    return _inertia(lu, None)


class FreeBlock:
    """The free-free block of Hessians that share one sparsity pattern.

    Newton factors the same pattern a hundred times, so what depends on the
    pattern alone is done once: where each entry of the block sits in the full
    matrix, the fill-reducing ordering (minimum degree on ``A + A^T``, the one
    :func:`factor` uses) and the block's entries in that order, ready for
    SuperLU to factor without reordering.

    Parameters
    ----------
    pattern : csr_matrix, shape (size, size)
        A matrix with the shared pattern (its values are not used).
    free : ndarray of int
        Indices of the unknowns the block keeps.
    """

    def __init__(self, pattern: sp.csr_matrix, free: np.ndarray):
        self.free = np.asarray(free)
        self._pattern = (pattern.indices, pattern.indptr)
        # each stored entry tagged with its position + 1 (exact in float64)
        tags = sp.csr_matrix(
            (np.arange(1.0, pattern.nnz + 1.0), pattern.indices, pattern.indptr),
            shape=pattern.shape,
        )
        block = tags[self.free][:, self.free].tocsc()
        # the ordering of the block's structure (ones: no cancellation, no zero pivot)
        structure = sp.csc_matrix(
            (np.ones(block.nnz), block.indices, block.indptr), shape=block.shape
        )
        structure = structure + sp.eye(block.shape[0], format="csc") * block.shape[0]
        order = np.argsort(_splu(structure, "MMD_AT_PLUS_A").perm_c)
        ordered = block[order][:, order].tocsc()
        ordered.sort_indices()
        self.order = order
        self._take = ordered.data.astype(np.int64) - 1
        self._indices, self._indptr = ordered.indices, ordered.indptr
        self._shape = ordered.shape
        # the diagonal's place among the ordered entries, and among the block's rows
        diag = tags.diagonal()[self.free].astype(np.int64) - 1
        if np.any(diag < 0):
            raise ValueError("the pattern lacks diagonal entries")
        self._diag_in_full = diag
        where = np.empty(pattern.nnz, dtype=np.int64)
        where[self._take] = np.arange(self._take.size)
        self._diag_slot = where[diag][order]

    def matrix(self, full: sp.csr_matrix) -> sp.csr_matrix:
        """The free-free block of ``full`` (same pattern as at construction)."""
        self._check(full)
        return full[self.free][:, self.free]

    def diagonal(self, full: sp.csr_matrix) -> np.ndarray:
        """The block's diagonal, in the order of ``free``."""
        self._check(full)
        return full.data[self._diag_in_full]

    def factor(self, full: sp.csr_matrix, shift: np.ndarray | None = None) -> Factor:
        """Factor the block of ``full`` plus ``diag(shift)`` (``shift`` in the
        order of ``free``) and count its negative eigenvalues."""
        self._check(full)
        data = full.data[self._take]
        if shift is not None:
            data[self._diag_slot] += shift[self.order]
        csc = sp.csc_matrix((data, self._indices, self._indptr), shape=self._shape)
        try:
            lu = _splu(csc, "NATURAL")
        except RuntimeError:  # exactly singular
            return Factor(None, -1, self.order)
        return _inertia(lu, self.order)

    def _check(self, full: sp.csr_matrix) -> None:
        if full.indices is not self._pattern[0] and not (
            np.array_equal(full.indptr, self._pattern[1])
            and np.array_equal(full.indices, self._pattern[0])
        ):
            raise ValueError("the matrix does not have the block's sparsity pattern")


@dataclass(frozen=True)
class NewtonResult:
    """Where Newton stopped: the unknowns, iterations and the last factorisation."""

    u: np.ndarray
    iterations: int
    factor: Factor
    hessian: sp.csr_matrix


def minimize(
    energy: Callable[[np.ndarray], float],
    gradient: Callable[[np.ndarray], np.ndarray],
    hessian: Callable[[np.ndarray], sp.csr_matrix],
    u: np.ndarray,
    free: np.ndarray,
    *,
    tol: float,
    max_iter: int = 80,
    saddle_tol: float | None = None,
    step_size: float = 0.1,
    block: FreeBlock | None = None,
) -> NewtonResult:
    """Minimise ``energy`` over the unknowns ``u[free]`` (the others stay put).

    Parameters
    ----------
    energy, gradient, hessian : callables of the full unknown vector
    u : ndarray
        Start; not modified.
    free : ndarray of int
        Indices of the unknowns to move.
    tol : float
        Converged when ``max |gradient[free]| <= tol`` at a point whose Hessian
        is positive definite.
    saddle_tol : float, optional
        Where the Hessian is indefinite and ``max |gradient|`` is below this
        (default ``1e3 tol``), the step follows a mode of negative curvature.
    step_size : float
        Largest displacement of such a step (the unknowns' units).
    block : FreeBlock, optional
        The free block of the Hessian's pattern, where the caller keeps one
        (built from the first Hessian otherwise).

    Raises
    ------
    ConvergenceError
        If ``max_iter`` iterations do not converge or the line search stalls.
    """
    u = np.array(u, dtype=float)
    e0 = energy(u)
    tau_last = 0.0
    saddle_tol = 1e3 * tol if saddle_tol is None else saddle_tol
    # a factorisation kept from a full Newton step that converged fast: the next
    # iterations reuse it (chord steps) while it keeps contracting the gradient
    chord: Factor | None = None
    g_last = np.inf
    for it in range(max_iter):
        g = gradient(u)[free]
        g_max = float(np.max(np.abs(g)))
        if chord is not None and g_max > CHORD_CONTRACTION * g_last:
            chord = None
        if chord is not None and g_max > tol:
            step = -chord.solve(g)
            alpha, trial, e1 = _line_search(energy, u, free, step, float(g @ step), e0)
            if alpha == 1.0:
                u, e0, g_last = trial, e1, g_max
                continue
        chord = None
        full = hessian(u)
        if block is None:
            block = FreeBlock(full, free)
        near = g_max <= saddle_tol
        # far from an equilibrium after shifted steps, the unshifted matrix's
        # inertia is not needed: go straight to the shifted one
        fac = block.factor(full) if (near or tau_last <= 1e-9) else Factor(None, -1)
        stable = fac.negative == 0
        if stable and g_max <= tol:
            return NewtonResult(u, it, fac, full)
        if near and fac.negative > 0:
            # at (or near) a saddle, e.g. a symmetric state past a symmetry-breaking
            # bifurcation, Newton's step has no component along the unstable mode:
            # step down a direction of negative curvature instead
            moved = _negative_curvature_step(energy, u, free, block.matrix(full), e0, step_size)
            if moved is not None:
                u, e0 = moved
                tau_last = 0.0
                continue
        diagonal = np.abs(block.diagonal(full))
        scale = np.maximum(diagonal, 1e-12 * diagonal.max())
        # Levenberg-Marquardt-like shift: start from a tenth of the last one, grow it
        # tenfold until the matrix is positive definite
        tau = 0.1 * tau_last if tau_last > 1e-9 else 0.0
        if tau > 0.0:
            fac = block.factor(full, tau * scale)
        while fac.negative != 0:
            tau = 1e-6 if tau == 0.0 else 10.0 * tau
            if tau > 1e8:
                raise ConvergenceError("the 3D model's Newton shift grew without bound")
            fac = block.factor(full, tau * scale)
        step = -fac.solve(g)
        alpha, trial, e1 = _line_search(energy, u, free, step, float(g @ step), e0)
        if alpha == 0.0:
            if stable and g_max <= 1e3 * tol:
                # rounding floor of the energy: as converged as it gets
                return NewtonResult(u, it, fac, full)
            raise ConvergenceError("the 3D model's line search stalled")
        u, e0 = trial, e1
        if alpha == 1.0 and tau == 0.0:
            chord, g_last = fac, g_max
        # a step the line search had to shorten asks for a larger shift next time
        tau_last = tau if alpha == 1.0 else max(10.0 * tau, 1e-6)
    raise ConvergenceError(f"the 3D model did not converge in {max_iter} Newton steps")


def _line_search(energy, u, free, step, slope, e0):
    """``(alpha, u + alpha step, its energy)`` for the largest ``alpha`` in 1, 1/2,
    1/4, ... with Armijo decrease of the energy; ``(0.0, u, e0)`` if none down to
    1e-10."""
    alpha = 1.0
    while alpha >= 1e-10:
        trial = u.copy()
        trial[free] += alpha * step
        e1 = energy(trial)
        if np.isfinite(e1) and e1 <= e0 + _ARMIJO * alpha * slope:
            return alpha, trial, e1
        alpha *= 0.5
    return 0.0, u, e0


def _negative_curvature_step(energy, u, free, h, e0, step_size):
    """Move along an eigenvector of a negative eigenvalue of ``h``
    (:func:`_negative_mode`).

    The vector's own sign (its largest entry positive) is tried first, so the
    result is deterministic, then the other: exactly on a symmetric saddle either
    goes down, but near one and off it the energy's slope along the mode is first
    order where its curvature is second, and one sign climbs at every length
    tried. The length halves from ``step_size`` until the energy falls. Returns
    ``(u, energy)`` or None if no length of either sign lowers it.
    """
    v = _negative_mode(h)
    if v is None:
        return None
    v = v * np.sign(v[np.argmax(np.abs(v))]) / np.max(np.abs(v))
    for direction in (v, -v):
        moved = _descend_along(energy, u, free, direction, e0, step_size)
        if moved is not None:
            return moved
    return None


#: Shifts below zero, in units of the largest of the three eigenvalues nearest
#: zero, about which a negative eigenvalue farther out is looked for.
_NEGATIVE_SHIFTS = (1.0, 10.0, 100.0, 1000.0, 1e4)


def _negative_mode(h) -> np.ndarray | None:
    """An eigenvector of a negative eigenvalue of the symmetric matrix ``h``, or
    None where none is found.

    The lowest of the three eigenvalues nearest zero (shift-invert about 0), if it
    is negative: at a bifurcation, the mode that has just gone soft. Where all
    three are positive while the factorisation counts negative pivots, the
    negative ones lie farther from zero than they (past a ribbon's snap, say),
    and the eigenvalue nearest each shift below zero in :data:`_NEGATIVE_SHIFTS`
    is taken in turn, the first negative one found.
    """
    # a fixed start vector: ARPACK's default is random, and so would be the result
    start = np.linspace(1.0, 2.0, h.shape[0])
    try:
        vals, vecs = spla.eigsh(h, k=3, sigma=0.0, which="LM", v0=start)
    except (RuntimeError, spla.ArpackNoConvergence):
        return None
    k = int(np.argmin(vals))
    if vals[k] < 0:
        return vecs[:, k]
    scale = float(np.max(np.abs(vals)))
    for shift in _NEGATIVE_SHIFTS:
        try:
            val, vec = spla.eigsh(h, k=1, sigma=-shift * scale, which="LM", v0=start)
        except (RuntimeError, spla.ArpackNoConvergence):
            continue
        if val[0] < 0:
            return vec[:, 0]
    return None


def _descend_along(energy, u, free, v, e0, step_size):
    """``u + alpha v`` for the first ``alpha`` halving from ``step_size`` whose energy
    is below ``e0``, then doubled while it keeps falling; None if none is."""
    alpha = step_size
    while alpha > 1e-6 * step_size:
        trial = u.copy()
        trial[free] += alpha * v
        e1 = energy(trial)
        if np.isfinite(e1) and e1 < e0:
            # downhill: go on doubling while the energy keeps falling
            while alpha < 16.0 * step_size:
                longer = u.copy()
                longer[free] += 2.0 * alpha * v
                e2 = energy(longer)
                if not (np.isfinite(e2) and e2 < e1):
                    break
                trial, e1, alpha = longer, e2, 2.0 * alpha
            return trial, e1
        alpha *= 0.5
    return None
