"""The small SQP solver (kirigami_cli.mechanics.sqp): closed-form optima, scipy's
SLSQP on the same problems, and the energy model's fallback onto SLSQP."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DESIGNS
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy import optimize

from kirigami_cli.defaults import BOUNDARY_SAMPLES
from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics import forward, sqp
from kirigami_cli.mechanics.forward import DEFAULT_END_EDGES

NO_ROWS = (lambda x: np.zeros(0), lambda x: np.zeros((0, x.size)))


def quadratic(centre):
    centre = np.asarray(centre, dtype=float)
    return lambda x: (0.5 * float((x - centre) @ (x - centre)), x - centre)


def test_equality_constrained_quadratic_meets_its_closed_form():
    # min |x - c|^2 / 2 on the plane a.x = b: x = c - a (a.c - b) / |a|^2
    c, a, b = np.array([1.0, -2.0, 3.0]), np.array([1.0, 2.0, 2.0]), 4.0
    res = sqp.minimize(
        quadratic(c), np.zeros(3), lambda x: np.array([a @ x - b]), lambda x: a[None, :], *NO_ROWS
    )
    assert res.success, res.message
    np.testing.assert_allclose(res.x, c - a * (a @ c - b) / (a @ a), atol=1e-10)


def test_active_inequality_is_held_and_an_inactive_one_ignored():
    # min (x-2)^2 + (y-1)^2 / 2 with x + y <= 2 (active: at (1.5, 0.5)) and y >= -5
    res = sqp.minimize(
        quadratic([2.0, 1.0]),
        np.zeros(2),
        *NO_ROWS,
        lambda x: np.array([2.0 - x[0] - x[1], x[1] + 5.0]),
        lambda x: np.array([[-1.0, -1.0], [0.0, 1.0]]),
    )
    assert res.success, res.message
    np.testing.assert_allclose(res.x, [1.5, 0.5], atol=1e-10)


def test_an_active_start_is_released_when_its_multiplier_is_negative():
    # starting on x >= 0, whose optimum (x = 1) lies inside it
    res = sqp.minimize(
        quadratic([1.0]), np.zeros(1), *NO_ROWS, lambda x: x.copy(), lambda x: np.eye(1)
    )
    assert res.success
    np.testing.assert_allclose(res.x, [1.0], atol=1e-10)


def test_curved_equality_constraint():
    # min x + y on the circle x^2 + y^2 = 2: (-1, -1)
    res = sqp.minimize(
        lambda x: (float(x[0] + x[1]), np.ones(2)),
        np.array([1.0, -0.5]),
        lambda x: np.array([x @ x - 2.0]),
        lambda x: 2.0 * x[None, :],
        *NO_ROWS,
    )
    assert res.success, res.message
    np.testing.assert_allclose(res.x, [-1.0, -1.0], atol=1e-8)


def test_iteration_limit_is_reported_as_a_failure():
    rosen = lambda x: (float(optimize.rosen(x)), optimize.rosen_der(x))  # noqa: E731
    res = sqp.minimize(rosen, np.array([-1.2, 1.0]), *NO_ROWS, *NO_ROWS, maxiter=3)
    assert not res.success
    assert res.iterations == 3
    assert "iteration limit" in res.message


@settings(max_examples=30, deadline=None, derandomize=True)
@given(
    st.integers(min_value=0, max_value=2**32 - 1),
    st.integers(min_value=2, max_value=6),
)
# as many constraints held as unknowns, and a third violated: the active-set loop
# cycled (the violated one added, then dropped) until it swapped it in
@example(seed=29480827, n=2)
# more inequalities held than unknowns allow (3 and an equality in 3 unknowns):
# solved by trying every working set
@example(seed=3139, n=3)
def test_random_convex_problems_match_slsqp(seed, n):
    """A random strictly convex quadratic with a linear equality and random linear
    inequalities (feasible at 0): the same optimum as scipy's SLSQP."""
    rng = np.random.default_rng(seed)
    m = rng.standard_normal((n, n))
    hess = m @ m.T + 0.5 * np.eye(n)
    lin = rng.standard_normal(n)
    a_eq = rng.standard_normal((1, n))
    a_in = rng.standard_normal((3, n))
    b_in = rng.uniform(0.1, 1.0, 3)
    fun = lambda x: (0.5 * x @ hess @ x + lin @ x, hess @ x + lin)  # noqa: E731
    eq, eq_jac = lambda x: a_eq @ x, lambda x: a_eq
    ineq, ineq_jac = lambda x: a_in @ x + b_in, lambda x: a_in
    ours = sqp.minimize(fun, np.zeros(n), eq, eq_jac, ineq, ineq_jac)
    theirs = optimize.minimize(
        fun,
        np.zeros(n),
        jac=True,
        method="SLSQP",
        constraints=[
            {"type": "eq", "fun": eq, "jac": eq_jac},
            {"type": "ineq", "fun": ineq, "jac": ineq_jac},
        ],
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert ours.success, ours.message
    assert theirs.success
    np.testing.assert_allclose(ours.x, theirs.x, atol=1e-6)
    assert np.all(ineq(ours.x) >= -1e-10)
    assert abs(eq(ours.x)[0]) < 1e-10


@pytest.fixture(scope="module")
def energy_problem():
    """The droplet's energy problem at half its strain, from the flat sheet (the
    continuation's first step): one ribbon is taut at its equilibrium."""
    design = make_design(load_target(DESIGNS / "droplet.toml"), Options(verify=False))
    model = forward.ForwardModel(
        design.precursor, "energy", 3500.0, 0.38, 0.127, BOUNDARY_SAMPLES, DEFAULT_END_EDGES
    )
    problem = model.solver.problem
    problem.set_strain(0.5 * design.report["eps_re"])
    x0 = np.zeros(problem.n_var)
    _, chord, _, _, _ = problem._eval(problem.solve(x0))
    assert np.sum(chord >= problem.ref.lengths * (1.0 - 1e-9)) == 1  # an active inequality
    return problem, x0


def test_energy_model_equilibrium_matches_slsqp_on_the_droplet(energy_problem):
    problem, x0 = energy_problem
    ours, theirs = problem.minimize(x0), problem.minimize_slsqp(x0)
    assert ours.success and theirs.success
    # the same equilibrium, to the solvers' tolerance, at no higher energy
    np.testing.assert_allclose(ours.x, theirs.x, atol=1e-6)
    assert problem.fun(ours.x)[0] <= problem.fun(theirs.x)[0] + 1e-12


def test_energy_model_falls_back_on_slsqp_where_ours_stops(energy_problem, monkeypatch):
    problem, x0 = energy_problem
    reference = problem.solve(x0)
    failed = sqp.SqpResult(x0, False, 1, "iteration limit reached")
    monkeypatch.setattr(sqp, "minimize", lambda *args, **kwargs: failed)
    np.testing.assert_allclose(problem.solve(x0), reference, atol=1e-6)
