"""The energy model of the stretched sheet: equilibria of the boundary and the ribbons.

The boundary ribbon is an inextensible rod with in-plane bending stiffness
``B_b = E t w_b^3 / 12``; the ribbons are elastica whose energy depends on their
chord only (:func:`kirigami_cli.mechanics.ribbon_energy.energy_from_chord`). The
equilibrium at a strain minimises the total energy subject to the grip distance
and ``chord <= length`` (SQP, :mod:`kirigami_cli.mechanics.sqp`, on whitened
segment angles, see :class:`EnergySolver`), and a strain path is followed by continuation
(:meth:`EnergySolver.follow`): every equilibrium starts from the previous one,
and a step that does not converge is retried in sub-steps.

A solve that does not converge raises :class:`kirigami_cli.errors.ConvergenceError`
(the only failure the continuation retries); a strain beyond what the sheet can
reach, and ribbon ends that touch, raise a plain
:class:`kirigami_cli.errors.DesignError`.

Units: mm, N, N*mm (energies), radians. See ``docs/forward-model.md`` for the
derivation.
"""

from __future__ import annotations

import contextlib
import math
import sys

import numpy as np
from threadpoolctl import ThreadpoolController

from kirigami_cli.errors import ConvergenceError, DesignError
from kirigami_cli.mechanics import ribbon_energy, sqp
from kirigami_cli.mechanics.boundary import Reference, mirror, reach_hint
from kirigami_cli.mechanics.boundary_state import (
    Configuration,
    bending_energy,
    chain,
    joint_jacobian,
    joint_positions,
    solver_state,
    stiffness_matrix,
    tangents,
)

__all__ = ["MAX_STRAIN_STEP", "EnergySolver", "single_threaded_blas"]

#: Ribbons may not shorten their chord below this fraction of their length: the
#: ends would touch (the model has no self-contact).
_MIN_CHORD_RATIO = 1e-3

#: Solver settings (:func:`kirigami_cli.mechanics.sqp.minimize`, and SLSQP where
#: it falls back). The objective is scaled to O(1-10); its rounding noise is
#: ~1e-14, so a tighter ftol than 1e-11 makes a solver wander at the noise level.
_SOLVER_FTOL = 1e-11
_SOLVER_MAXITER = 200

#: A strain path is followed in steps no larger than this: each equilibrium
#: starts from the previous one, which keeps the solver on the branch the real sheet
#: follows and makes every solve a few iterations.
MAX_STRAIN_STEP = 0.1

#: A step that does not converge is retried as this many sub-steps, up to
#: _RETRIES times.
_SUBSTEPS = 4
_RETRIES = 2


@contextlib.contextmanager
def single_threaded_blas():
    """Run the block with one BLAS thread, restoring the previous count afterwards.

    The energy model's linear algebra is on ~100x100 matrices, where OpenBLAS's
    thread start-up and spin-waiting cost more than the arithmetic: on a loaded
    2-core machine a sweep ran 10-50x slower threaded.
    """
    with _blas_controller().limit(limits=1, user_api="blas"):
        yield


_controller: tuple[int, ThreadpoolController] | None = None


def _blas_controller() -> ThreadpoolController:
    """The loaded thread pools, found once per set of imported modules.

    Finding them scans every loaded library (~1 ms, which an optimize run paid
    ~600 times); a library comes with an import, so the scan is redone only after
    one (scipy's SLSQP fallback brings its own BLAS).
    """
    global _controller
    if _controller is None or _controller[0] != len(sys.modules):
        _controller = (len(sys.modules), ThreadpoolController())
    return _controller[1]


# --------------------------------------------------------------------------
# energy model
# --------------------------------------------------------------------------


def _block_diagonal(blocks: list[np.ndarray]) -> np.ndarray:
    """The square blocks on the diagonal of one matrix (numpy's, not scipy.linalg's,
    whose import costs ~50 ms)."""
    n = sum(b.shape[0] for b in blocks)
    out = np.zeros((n, n))
    k = 0
    for b in blocks:
        out[k : k + b.shape[0], k : k + b.shape[0]] = b
        k += b.shape[0]
    return out


class _EnergyProblem:
    """Scaled SQP problem for the equilibrium at one strain.

    Variables are whitened angle changes ``z = C^T (theta - theta_0)`` with
    ``C C^T`` the (scaled) boundary stiffness matrix, so the boundary energy is
    exactly ``|z|^2 / 2`` and the solver's initial identity Hessian is already the
    dominant part of the true one. When the left end is an end edge, its chord
    is one more variable, ``v = (c_L - l_L) / X_span``: the halves then start at
    its corners ``(x_grip, y_axis +- c_L / 2)`` instead of at a fixed grip point.
    At a right end edge the halves' ends are held in X only, and (without the
    mirror symmetry) symmetric about the grip axis.
    """

    def __init__(self, ref: Reference, boundary_stiffness: float, ribbon_stiffness: np.ndarray):
        self.ref = ref
        self.halves = (ref.upper,) if ref.symmetric else (ref.upper, ref.lower)
        self.n_seg = ref.upper.h.size
        self.scale_len = ref.x_span
        self.scale_energy = boundary_stiffness / ref.x_span
        self.bb = boundary_stiffness
        self.bd = ribbon_stiffness
        self.euler = np.asarray(ribbon_energy.end_load(0.0, ref.lengths, ribbon_stiffness))
        chol_t, inv_t = [], []
        # with the mirror symmetry only the upper half is solved for, but the lower
        # half bends by as much: its energy is counted twice
        weight = 2.0 if ref.symmetric else 1.0
        for half in self.halves:
            hmat = stiffness_matrix(half) * (weight * boundary_stiffness / self.scale_energy)
            chol = np.linalg.cholesky(hmat)  # lower triangular
            chol_t.append(chol.T)
            inv_t.append(np.linalg.solve(chol, np.eye(half.h.size)).T)
        self.w = _block_diagonal(inv_t)  # theta - theta0 = W z
        self.w_inv = _block_diagonal(chol_t)  # z = W^-1 (theta - theta0)
        self.theta0 = np.concatenate([h.theta0 for h in self.halves])
        self.n_z = self.w.shape[0]
        self.free_left = bool(ref.edges[0])
        self.n_var = self.n_z + int(self.free_left)
        seg = np.arange(self.n_seg)
        self.before_top = seg[None, :] < ref.top.segment[:, None]
        self.before_bottom = seg[None, :] < ref.bottom.segment[:, None]
        self._key: bytes | None = None
        self._cache: tuple = ()
        self.strain = 0.0

    def set_strain(self, strain: float):
        self.strain = strain
        shift = np.array([0.5 * strain * self.ref.x_span, 0.0])
        self.left = self.ref.grips[0] - shift
        self.right = self.ref.grips[1] + shift
        self._key = None

    def _starts(self, x: np.ndarray):
        """Left ends of the upper and lower half (mm)."""
        if not self.free_left:
            return self.left, self.left
        half_chord = 0.5 * (self.ref.lengths[0] + self.scale_len * x[self.n_z])
        return self.left + [0.0, half_chord], self.left - [0.0, half_chord]

    # -- geometry and its derivatives, cached per x --------------------------

    def _eval(self, x: np.ndarray):
        key = x.tobytes()
        if key == self._key:
            return self._cache
        ref, n = self.ref, self.n_seg
        theta = self.theta0 + self.w @ x[: self.n_z]
        start_u, start_l = self._starts(x)
        th_u = theta[:n]
        pts_u = chain(start_u, ref.upper.h, th_u)
        top = joint_positions(pts_u, th_u, ref.top)
        jx_t, jy_t = joint_jacobian(ref.upper.h, th_u, ref.top, self.before_top)
        if ref.symmetric:
            axis = ref.centre[1]
            chord = 2.0 * (top[:, 1] - axis)
            dchord = 2.0 * jy_t
            # a change of the left chord moves every upper joint by half of it in Y
            dchord_v = np.full(chord.size, self.scale_len)
        else:
            th_l = theta[n:]
            pts_l = chain(start_l, ref.lower.h, th_l)
            bottom = joint_positions(pts_l, th_l, ref.bottom)
            jx_b, jy_b = joint_jacobian(ref.lower.h, th_l, ref.bottom, self.before_bottom)
            vec = top - bottom
            chord = np.hypot(vec[:, 0], vec[:, 1])
            u = vec / np.maximum(chord, 1e-300)[:, None]
            dchord = np.hstack(
                [
                    u[:, :1] * jx_t + u[:, 1:] * jy_t,
                    -(u[:, :1] * jx_b + u[:, 1:] * jy_b),
                ]
            )
            dchord_v = u[:, 1] * self.scale_len
        ends = [(pts_u[-1], ref.upper.h, th_u, 0.5)]
        if not ref.symmetric:
            ends.append((pts_l[-1], ref.lower.h, th_l, -0.5))
        self._cache = (theta, chord, dchord, dchord_v, ends)
        self._key = key
        return self._cache

    def _full_jacobian(self, d_theta: np.ndarray, d_v: np.ndarray) -> np.ndarray:
        """Jacobian in the solver variables from one in the angles (and ``v``)."""
        jac = d_theta @ self.w
        if self.free_left:
            jac = np.hstack([jac, d_v[:, None]])
        return jac

    def ribbon_energy(self, chord: np.ndarray):
        """Energy and dU/dc of each ribbon, continued linearly past ``c = l``.

        For ``c >= l`` the inextensible ribbon is straight; the constraint ``c <= l``
        keeps the solution there, and continuing ``U`` with the Euler-load slope
        (instead of 0) keeps the objective C^1 for the solver's trial steps.
        """
        ell = self.ref.lengths
        c = np.maximum(chord, _MIN_CHORD_RATIO * ell)
        buckled = c < ell
        u = -self.euler * (c - ell)
        du = -self.euler.copy()
        if np.any(buckled):
            ub, dub = ribbon_energy.energy_from_chord(c[buckled], ell[buckled], self.bd[buckled])
            u[buckled] = ub
            du[buckled] = dub
        return u, du

    # -- solver callbacks ---------------------------------------------------

    def fun(self, x):
        _, chord, dchord, dchord_v, _ = self._eval(x)
        z = x[: self.n_z]
        u, du = self.ribbon_energy(chord)
        f = 0.5 * z @ z + u.sum() / self.scale_energy
        g = z + self.w.T @ (dchord.T @ du) / self.scale_energy
        if self.free_left:
            g = np.append(g, dchord_v @ du / self.scale_energy)
        return f, g

    def _end_rows(self, x, jacobian: bool):
        """Closure residuals (mm) and, if asked, their angle and ``v`` derivatives.

        A pointed right end is held at the grip point (x and y); an end edge's
        corners only at the grip's x, plus (two halves solved) their symmetry
        about the grip axis.
        """
        _, _, _, _, ends = self._eval(x)
        n, n_theta = self.n_seg, self.w.shape[0]
        free_right = self.ref.edges[1]
        res, d_theta, d_v = [], [], []
        for k, (p, h, th, dy_dv) in enumerate(ends):
            res.append(p[0] - self.right[0])
            if not free_right:
                res.append(p[1] - self.right[1])
            elif k == 1:
                res.append(ends[0][0][1] + p[1] - 2.0 * self.right[1])
            if not jacobian:
                continue
            jx = np.zeros(n_theta)
            jy = np.zeros(n_theta)
            jx[k * n : (k + 1) * n] = -h * np.sin(th)
            jy[k * n : (k + 1) * n] = h * np.cos(th)
            d_theta.append(jx)
            d_v.append(0.0)
            if not free_right:
                d_theta.append(jy)
                d_v.append(dy_dv * self.scale_len)
            elif k == 0:
                jy_upper = jy
            else:
                d_theta.append(jy_upper + jy)
                d_v.append(0.0)
        return np.array(res), np.array(d_theta), np.array(d_v)

    def eq(self, x):
        return self._end_rows(x, False)[0] / self.scale_len

    def eq_jac(self, x):
        _, d_theta, d_v = self._end_rows(x, True)
        return self._full_jacobian(d_theta, d_v) / self.scale_len

    def ineq(self, x):
        _, chord, _, _, _ = self._eval(x)
        ell = self.ref.lengths
        return np.concatenate([ell - chord, chord - _MIN_CHORD_RATIO * ell]) / self.scale_len

    def ineq_jac(self, x):
        _, _, dchord, dchord_v, _ = self._eval(x)
        jac = self._full_jacobian(dchord, dchord_v) / self.scale_len
        return np.vstack([-jac, jac])

    # -- solve ----------------------------------------------------------------

    def x_of(self, state: np.ndarray) -> np.ndarray:
        """Solver variables of a :attr:`Configuration.state`."""
        z = self.w_inv @ (state[: self.n_z] - self.theta0)
        if self.free_left:
            z = np.append(z, (state[-1] - self.ref.lengths[0]) / self.scale_len)
        return z

    def minimize(self, x0: np.ndarray) -> sqp.SqpResult:
        """Our SQP solve from ``x0`` (no checks)."""
        return sqp.minimize(
            self.fun,
            x0,
            self.eq,
            self.eq_jac,
            self.ineq,
            self.ineq_jac,
            ftol=_SOLVER_FTOL,
            maxiter=_SOLVER_MAXITER,
        )

    def minimize_slsqp(self, x0: np.ndarray):
        """scipy's SLSQP solve from ``x0`` (no checks): the fallback where
        :meth:`minimize` stops short, imported only then (~0.15 s)."""
        from scipy import optimize

        return optimize.minimize(
            self.fun,
            x0,
            jac=True,
            method="SLSQP",
            constraints=[
                {"type": "eq", "fun": self.eq, "jac": self.eq_jac},
                {"type": "ineq", "fun": self.ineq, "jac": self.ineq_jac},
            ],
            options={"ftol": _SOLVER_FTOL, "maxiter": _SOLVER_MAXITER},
        )

    def solve(self, x0: np.ndarray) -> np.ndarray:
        """Solver variables of the equilibrium at the strain set, started from ``x0``.

        Raises
        ------
        ConvergenceError
            If the solver (and SLSQP after it) stops without an equilibrium that
            meets the constraints.
        DesignError
            If the equilibrium has a ribbon whose ends touch (self-contact).
        """
        res = self.minimize(x0)
        success, message = res.success, res.message
        if not success:
            res = self.minimize_slsqp(x0)
            # status 8 (no descent direction): accepted if the constraints hold
            success, message = res.success or res.status == 8, res.message
        x = self._polish(res.x)
        violation = max(np.max(np.abs(self.eq(x))), -min(0.0, np.min(self.ineq(x))))
        if not success and not violation < 1e-9:
            raise ConvergenceError(
                f"the energy model found no equilibrium at strain {self.strain:g} "
                f"({message}); the strain may exceed what the sheet can reach "
                f"(its boundary is straight at about {self.ref.max_strain():.4g})"
            )
        if violation > 1e-7:
            raise ConvergenceError(
                f"the energy model cannot meet the grip distance at strain {self.strain:g}: "
                f"the boundary ribbon is pulled straight at about {self.ref.max_strain():.4g}"
            )
        _, chord, _, _, _ = self._eval(x)
        if np.any(chord <= _MIN_CHORD_RATIO * self.ref.lengths * (1.0 + 1e-6)):
            raise DesignError(
                f"at strain {self.strain:g} the ends of a ribbon touch (self-contact), which "
                "the forward model does not cover"
            )
        return x

    def _polish(self, x: np.ndarray) -> np.ndarray:
        """Gauss-Newton projection onto the equality and active chord constraints.

        The solver meets constraints to its tolerance; two or three minimum-norm
        corrections bring the grip distance and the taut ribbons' ``c = l`` to
        rounding level without moving the energy measurably.
        """
        for _ in range(4):
            _, chord, _, _, _ = self._eval(x)
            active = chord >= self.ref.lengths * (1.0 - 1e-9)
            r = np.concatenate([self.eq(x), -self.ineq(x)[: chord.size][active]])
            if np.max(np.abs(r)) < 1e-15:
                break
            jac = np.vstack([self.eq_jac(x), -self.ineq_jac(x)[: chord.size][active]])
            x = x - np.linalg.lstsq(jac, r, rcond=None)[0]
        return x

    def configuration(self, x: np.ndarray) -> Configuration:
        ref, n = self.ref, self.n_seg
        theta, _, _, _, _ = self._eval(x)
        start_u, start_l = self._starts(x)
        th_u = theta[:n]
        upper = chain(start_u, ref.upper.h, th_u)
        if ref.symmetric:
            # the mirror y -> 2 a - y maps the angle theta to -theta
            th_l = -th_u
            lower = mirror(upper, ref.centre[1])
        else:
            th_l = theta[n:]
            lower = chain(start_l, ref.lower.h, th_l)
        top = joint_positions(upper, th_u, ref.top)
        bottom = joint_positions(lower, th_l, ref.bottom)
        energy = bending_energy(ref.upper, th_u, self.bb) + bending_energy(ref.lower, th_l, self.bb)
        theta_all = np.concatenate([th_u, th_l])
        return Configuration(
            upper=upper,
            lower=lower,
            top=top,
            bottom=bottom,
            top_tangent=tangents(th_u, ref.top),
            bottom_tangent=tangents(th_l, ref.bottom),
            energy_boundary=energy,
            theta=theta_all,
            state=solver_state(ref, theta_all, upper[0, 1] - lower[0, 1]),
            scale=None,
        )


class EnergySolver:
    """Energy-based equilibria of one precursor, reused along a strain path.

    Parameters
    ----------
    ref : Reference
    boundary_stiffness : float
        In-plane bending stiffness of the boundary ribbon ``B_b = E t w_b^3 / 12``
        (N*mm^2).
    ribbon_stiffness : ndarray, shape (n,)
        Out-of-plane bending stiffness of each ribbon, end edges included (N*mm^2).
    """

    def __init__(self, ref: Reference, boundary_stiffness: float, ribbon_stiffness: np.ndarray):
        with single_threaded_blas():
            self.problem = _EnergyProblem(ref, boundary_stiffness, ribbon_stiffness)

    def solve(self, strain: float, state_start: np.ndarray | None) -> Configuration:
        """Equilibrium at ``strain``, started from ``state_start`` (or flat).

        Parameters
        ----------
        strain : float
            Applied strain (>= 0).
        state_start : ndarray, optional
            ``Configuration.state`` of a nearby equilibrium.

        Raises
        ------
        ConvergenceError
            If the solver does not converge from ``state_start``.
        DesignError
            If the strain is beyond what the boundary allows, or the ends of a
            ribbon touch.
        """
        p = self.problem
        if strain > p.ref.max_strain() * (1.0 - 1e-6):
            raise DesignError(
                f"strain {strain:g} exceeds what the inextensible boundary ribbon allows: "
                f"it is pulled straight at {p.ref.max_strain():.4g}" + reach_hint(p.ref)
            )
        p.set_strain(strain)
        with single_threaded_blas():
            x0 = np.zeros(p.n_var) if state_start is None else p.x_of(state_start)
            return p.configuration(p.solve(x0))

    def follow(self, strain: float, start: tuple[float, np.ndarray] | None) -> Configuration:
        """Equilibrium at ``strain``, continued from ``start = (eps, state)`` (or flat at 0).

        The path is split into steps of at most :data:`MAX_STRAIN_STEP`, each solve
        started from the previous equilibrium. A step that raises
        :class:`~kirigami_cli.errors.ConvergenceError` is retried as
        ``_SUBSTEPS`` sub-steps, recursively up to ``_RETRIES`` times; any other
        error is final.

        Parameters
        ----------
        strain : float
            Applied strain (>= 0).
        start : (float, ndarray), optional
            Strain and ``Configuration.state`` of an equilibrium on the path.

        Raises
        ------
        ConvergenceError
            If a step still does not converge after the retries.
        DesignError
            If the strain is beyond what the boundary allows, or the ends of a
            ribbon touch.
        """
        ref = self.problem.ref
        reach = ref.max_strain()
        if strain > reach * (1.0 - 1e-6):
            # refuse before continuing, so that the message names the requested strain
            raise DesignError(
                f"strain {strain:g} exceeds what the inextensible boundary ribbon allows: "
                f"it is pulled straight at {reach:.4g}" + reach_hint(ref)
            )
        eps0, state = start if start is not None else (0.0, None)
        n_steps = max(1, math.ceil(abs(strain - eps0) / MAX_STRAIN_STEP - 1e-9))
        for target in np.linspace(eps0, strain, n_steps + 1)[1:]:
            cfg = self._step(eps0, state, float(target))
            eps0, state = float(target), cfg.state
        return cfg

    def _step(self, eps0: float, state: np.ndarray | None, strain: float, depth: int = 0):
        """One continuation step from ``(eps0, state)`` to ``strain``, sub-stepped on failure."""
        try:
            return self.solve(strain, state)
        except ConvergenceError:
            if depth >= _RETRIES or strain >= self.problem.ref.max_strain():
                raise
        for target in np.linspace(eps0, strain, _SUBSTEPS + 1)[1:]:
            cfg = self._step(eps0, state, float(target), depth + 1)
            eps0, state = float(target), cfg.state
        return cfg
