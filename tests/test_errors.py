"""The error hierarchy: the user's mistakes against our bugs, and what is retried.

* An internal argument violation in the numerics (an elliptic parameter that has
  drifted to ``m >= 1``, an out-of-range keyword of the forward model) is a bug: a
  plain ``ValueError`` that the CLI lets through as a traceback, never a
  :class:`KirigamiError` printed as ``kirigami: error: ...`` with exit code 2.
* Only :class:`ConvergenceError` is retried: by the forward model's continuation
  (sub-steps), by the ``optimize`` search (a failed trial) and by ``--method auto``
  (next method; also :class:`MethodRefused`). Anything else propagates on the
  first failure, which the tests count.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DESIGNS, DOME, sheet_builder

from kirigami_cli.cli import main
from kirigami_cli.design import pipeline
from kirigami_cli.design import refine as refine_module
from kirigami_cli.design import verify as verify_module
from kirigami_cli.design.inverse import affine_mapping
from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.design.refine import refine
from kirigami_cli.design.verify import TargetShape
from kirigami_cli.errors import (
    ConvergenceError,
    DesignError,
    InputError,
    KirigamiError,
    MethodRefused,
)
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics import (
    elastica,
    equilibrium,
    forward,
    geodesic_fit,
    ribbon_energy,
)

CIRCLE_SHEET = DESIGNS / "fig1" / "circle.toml"
FAST = {"boundary_samples": 32, **forward.PAPER_SHEET}


@pytest.fixture(scope="module")
def circle():
    return forward.basic_precursor("circle")


# -- the hierarchy -----------------------------------------------------------------


def test_convergence_and_refusal_are_design_errors_with_exit_code_3():
    for cls in (ConvergenceError, MethodRefused):
        assert issubclass(cls, DesignError) and cls.exit_code == 3
    assert not issubclass(ConvergenceError, MethodRefused)
    assert not issubclass(MethodRefused, ConvergenceError)
    assert str(ConvergenceError("no equilibrium at strain 0.3")) == "no equilibrium at strain 0.3"


# -- internal argument violations are bugs, not input errors ------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: elastica.shape(1.0, 10.0, 0.0), "0 <= m < 1"),
        (lambda: elastica.apex_height(np.array([0.3, 1.2]), 10.0), "0 <= m < 1"),
        (lambda: elastica.chord_ratio(-1e-9), "0 <= m < 1"),
        (lambda: elastica.m_from_chord_ratio(1.5), "chord ratio"),
        (lambda: ribbon_energy.energy(0.999999999, 10.0, -1.0), "B must be positive"),
        (lambda: ribbon_energy.energy_from_chord(5.0, np.nan, 1.0), "length must be finite"),
        (lambda: geodesic_fit.fit_geodesic(np.zeros((3, 2))), "at least 5 points"),
    ],
)
def test_numerics_refuse_bad_arguments_with_value_error(call, message):
    with pytest.raises(ValueError, match=message) as info:
        call()
    assert not isinstance(info.value, KirigamiError)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"poisson": 0.7}, ValueError),
        ({"thickness": -1.0}, ValueError),
        ({"model": "magic"}, ValueError),
        ({"boundary_samples": 2.5}, ValueError),
        ({"strain": "a lot"}, TypeError),
    ],
)
def test_forward_model_keywords_are_checked_as_a_library(circle, kwargs, error):
    args = {"strain": 0.2, "model": "kinematic", **FAST, **kwargs}
    strain = args.pop("strain")
    with pytest.raises(error) as info:
        forward.predict(circle, strain, **args)
    assert not isinstance(info.value, KirigamiError)


def test_an_internal_bug_reaches_the_cli_as_a_traceback(monkeypatch, tmp_path, capsys):
    """A bug in the numerics (here m drifting to 1) is not reported as the user's input
    problem: the ValueError leaves ``main`` (the shell shows its traceback) and no
    ``kirigami: error:`` line is printed."""
    monkeypatch.setattr(
        elastica, "m_from_chord_ratio", lambda rho: np.ones(np.shape(rho)), raising=True
    )
    args = ["predict", str(CIRCLE_SHEET), "--strain", "0.2", "--model", "kinematic"]
    with pytest.raises(ValueError, match="elliptic parameter m must satisfy 0 <= m < 1"):
        main([*args, "-o", str(tmp_path), "-q"])
    assert "kirigami: error:" not in capsys.readouterr().err
    assert not list(tmp_path.iterdir())


def test_the_users_mistake_is_still_one_line_and_exit_code_2(tmp_path, capsys):
    args = ["predict", str(CIRCLE_SHEET), "--strain", "-0.2", "--model", "kinematic"]
    with pytest.raises(SystemExit) as info:
        main([*args, "-o", str(tmp_path), "-q"])
    assert info.value.code == InputError.exit_code
    err = capsys.readouterr().err.splitlines()
    assert err == ["kirigami: error: --strain: must be >= 0, not -0.2"]


# -- user values that the numerics would refuse are refused where they enter --------


def test_a_materials_poisson_ratio_of_one_half_is_refused_by_the_target_reader(write_target):
    text = DOME.replace("[sheet]", "[sheet]\nmaterial = { youngs_modulus = 10, poisson = 0.5 }")
    with pytest.raises(InputError, match=r"^sheet\.material\.poisson: must be < 0\.5, not 0\.5$"):
        load_target(write_target(text))


@pytest.mark.parametrize(
    "points",
    [
        "[[0, 0], [5, 5], [0, 10], [-5, 5], [0, 0]]",  # a loop back to its start
        "[[0, 0], [0, 10]]",  # a vertical half, mirrored onto itself
    ],
)
def test_a_geodesic_whose_ends_coincide_is_refused_by_the_target_reader(write_target, points):
    text = DOME.replace(
        "apex_to_chord = 0.5", f'segments = [{{ type = "polyline", points = {points} }}]'
    )
    with pytest.raises(InputError, match="^the end points of the geodesic coincide"):
        load_target(write_target(text))


@pytest.mark.parametrize(
    ("value", "message"), [("0.7", "must be < 0.5, not 0.7"), ("NaN", "must be finite, not nan")]
)
def test_a_reports_poisson_ratio_is_checked_where_it_is_read(cli, tmp_path, value, message):
    """A design report's material reaches the forward model unchanged: its Poisson's
    ratio is refused as input (exit code 2, one line), not by the numerics."""
    assert cli("design", DESIGNS / "droplet.toml", "-o", tmp_path, "-q").code == 0
    report = tmp_path / "droplet.json"
    text = report.read_text(encoding="utf-8")
    assert '"poisson": 0.38' in text
    report.write_text(text.replace('"poisson": 0.38', f'"poisson": {value}'), encoding="utf-8")
    result = cli("predict", report, "-o", tmp_path / "p", "-q")
    assert result.code == InputError.exit_code
    assert result.error_lines == [f"kirigami: error: droplet.json: sheet.poisson: {message}"]


# -- the forward model's continuation retries convergence failures only -------------


def _flaky_solve(monkeypatch, error: Exception, fail: int = 1) -> list[float]:
    """Make ``EnergySolver.solve`` (one continuation step) raise ``error`` on its first
    ``fail`` calls; returns the list of strains it is called with."""
    strains: list[float] = []
    original = equilibrium.EnergySolver.solve

    def solve(solver, strain, state_start):
        strains.append(strain)
        if len(strains) <= fail:
            raise error
        return original(solver, strain, state_start)

    monkeypatch.setattr(equilibrium.EnergySolver, "solve", solve)
    return strains


def test_a_step_that_does_not_converge_is_retried_in_sub_steps(circle, monkeypatch):
    plain = forward.predict(circle, 0.08, **FAST)
    strains = _flaky_solve(monkeypatch, ConvergenceError("the energy model found no equilibrium"))
    recovered = forward.predict(circle, 0.08, **FAST)
    # the failed step, then four sub-steps up to the same strain
    assert strains == pytest.approx([0.08, 0.02, 0.04, 0.06, 0.08])
    np.testing.assert_allclose(recovered.chord, plain.chord, rtol=1e-6)
    np.testing.assert_array_equal(recovered.buckled, plain.buckled)


@pytest.mark.parametrize(
    "error",
    [
        ValueError("m drifted to 1"),
        DesignError("at strain 0.08 the ends of a ribbon touch (self-contact)"),
    ],
)
def test_other_failures_of_a_step_are_not_retried(circle, monkeypatch, error):
    strains = _flaky_solve(monkeypatch, error)
    with pytest.raises(type(error)) as info:
        forward.predict(circle, 0.08, **FAST)
    assert info.value is error
    assert strains == [0.08]


def test_a_step_that_never_converges_ends_as_one_line_and_exit_code_3(
    monkeypatch, tmp_path, capsys
):
    message = "the energy model found no equilibrium at strain 0.08 (Iteration limit reached)"
    strains = _flaky_solve(monkeypatch, ConvergenceError(message), fail=10**6)
    with pytest.raises(SystemExit) as info:
        main(["predict", str(CIRCLE_SHEET), "--strain", "0.08", "-o", str(tmp_path), "-q"])
    assert info.value.code == DesignError.exit_code
    assert capsys.readouterr().err.splitlines() == [f"kirigami: error: {message}"]
    # the step, its first sub-step, that one's first sub-step: two retries, then final
    assert strains == pytest.approx([0.08, 0.02, 0.005])


# -- the optimize search scores only a non-converged trial as a failed one ----------


@pytest.fixture(scope="module")
def vase_search():
    target = load_target(DESIGNS / "vase.toml")
    mp = affine_mapping(target)
    sheet = target.sheet
    kwargs = {
        "youngs_modulus": sheet.material.youngs_modulus,
        "poisson": sheet.material.poisson,
        "thickness": sheet.thickness,
        "boundary_samples": 32,
    }

    build = sheet_builder(sheet)

    shape = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    return shape, mp, build, kwargs


def _failing_verify(monkeypatch, error, fail_call):
    """Patch refine's ``verify`` to raise ``error`` at call number ``fail_call`` (1-based)."""
    calls = []
    original = refine_module.verify

    def fake(*args, **kwargs):
        calls.append(args[2])
        if len(calls) == fail_call:
            raise error
        return original(*args, **kwargs)

    monkeypatch.setattr(refine_module, "verify", fake)
    return calls


def test_a_trial_that_does_not_converge_is_scored_and_the_search_goes_on(vase_search, monkeypatch):
    shape, mp, build, kwargs = vase_search
    calls = _failing_verify(monkeypatch, ConvergenceError("no equilibrium"), fail_call=2)
    result = refine(shape, mp.outline, mp.eps_re, build, nodes=2, max_evaluations=8, **kwargs)
    assert len(calls) > 2  # the start, the failed trial, and the search after it
    assert np.isfinite(result.verification.error.score)
    assert result.verification.error.score <= result.history[0]


@pytest.mark.parametrize(
    "error", [DesignError("strain 0.3 exceeds what the boundary allows"), ValueError("bug")]
)
def test_any_other_failure_of_a_trial_ends_the_search(vase_search, monkeypatch, error):
    shape, mp, build, kwargs = vase_search
    calls = _failing_verify(monkeypatch, error, fail_call=2)
    with pytest.raises(type(error)) as info:
        refine(shape, mp.outline, mp.eps_re, build, nodes=2, max_evaluations=8, **kwargs)
    assert info.value is error
    assert len(calls) == 2


# -- auto moves on after a refusal or a convergence failure, nothing else ------------


def _failing_method_verify(monkeypatch, error):
    """Make the first verification of a method (affine's) raise ``error``."""
    calls = []
    original = verify_module.verify

    def fake(*args, **kwargs):
        calls.append(kwargs.get("boundary_samples"))
        if len(calls) == 1:
            raise error
        return original(*args, **kwargs)

    monkeypatch.setattr(verify_module, "verify", fake)
    return calls


def test_auto_moves_on_when_a_methods_verification_does_not_converge(monkeypatch):
    target = load_target(DESIGNS / "vase.toml")
    calls = _failing_method_verify(monkeypatch, ConvergenceError("no equilibrium at 0.08"))
    design = make_design(target, Options(method="auto", tolerance=100.0, boundary_samples=32))
    tried = design.report["methods_tried"]
    assert tried[0] == {"method": "affine", "refused": "no equilibrium at 0.08"}
    assert tried[1]["method"] == "local" and design.mapping.method == "local"
    assert len(calls) == 2


@pytest.mark.parametrize(
    "error", [DesignError("the kerf splits the sheet"), ValueError("m drifted to 1")]
)
def test_auto_does_not_swallow_other_failures(monkeypatch, error):
    target = load_target(DESIGNS / "vase.toml")
    calls = _failing_method_verify(monkeypatch, error)
    with pytest.raises(type(error)) as info:
        make_design(target, Options(method="auto", tolerance=100.0, boundary_samples=32))
    assert info.value is error
    assert len(calls) == 1


def test_a_method_that_cannot_handle_the_target_refuses_it():
    """The local isometry does not exist at the droplet's round tip: MethodRefused, a
    DesignError with the method's own message; auto records it and moves on."""
    target = load_target(DESIGNS / "droplet.toml")
    with pytest.raises(MethodRefused, match=r"^local isometry infeasible for x = "):
        make_design(target, Options(method="local"))
    # a tolerance the affine design misses, so that auto goes on to local
    design = make_design(target, Options(method="auto", tolerance=5.0, boundary_samples=32))
    tried = {t["method"]: t for t in design.report["methods_tried"]}
    assert tried["local"]["refused"].startswith("local isometry infeasible")
    assert "surface_max_percent" in tried["affine"] and "surface_max_percent" in tried["optimize"]
    best = min(("affine", "optimize"), key=lambda m: tried[m]["surface_max_percent"])
    assert design.mapping.method == best


def test_a_layout_failure_in_auto_is_not_taken_for_a_refusal(monkeypatch):
    calls = []

    def no_layout(*args, **kwargs):
        calls.append(1)
        raise DesignError("fewer than two slits fit inside the outline")

    monkeypatch.setattr(pipeline, "build_precursor", no_layout)
    with pytest.raises(DesignError, match="^fewer than two slits fit") as info:
        make_design(load_target(DESIGNS / "vase.toml"), Options(method="auto"))
    assert type(info.value) is DesignError
    assert len(calls) == 1
