"""design/refine.py: the ``optimize`` method's search, on a small budget.

One refinement of the bundled droplet (3 correction nodes, 16 forward solves, 32
boundary segments per half) is run with every ``build`` and ``verify`` call
recorded, so the result can be checked against the calls it was made from and
against fresh predictions.
"""

import numpy as np
import pytest
from conftest import DESIGNS, ROOT, bezier_target, sheet_builder
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kirigami_cli.design import pipeline
from kirigami_cli.design import refine as refine_module
from kirigami_cli.design.inverse import affine_mapping
from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.design.refine import refine
from kirigami_cli.design.refine_notes import refine_notes, search_note
from kirigami_cli.design.refinement import SearchOutcome
from kirigami_cli.design.verify import TargetShape, verify
from kirigami_cli.errors import DesignError, KirigamiError
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.io.target_file import load_target, parse_target

SAMPLES = 32
# the smallest budget that improves the droplet by more than rounding (8.94 ->
# 8.69 % at 32 segments; 2 nodes and 8 solves improve no bundled target)
BUDGET = {"nodes": 3, "max_evaluations": 16}
# enough for the correction's search (outline only) to take a step
CORRECTED_BUDGET = {"nodes": 3, "max_evaluations": 24}


def _sheet_kwargs(sheet) -> dict:
    return {
        "youngs_modulus": sheet.material.youngs_modulus,
        "poisson": sheet.material.poisson,
        "thickness": sheet.thickness,
        "boundary_samples": SAMPLES,
    }


@pytest.fixture(scope="module")
def setup():
    target = load_target(DESIGNS / "droplet.toml")
    mp = affine_mapping(target)
    sheet = target.sheet
    kwargs = _sheet_kwargs(sheet)

    build = sheet_builder(sheet)

    shape = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    return shape, mp, build, kwargs


@pytest.fixture(scope="module")
def run(setup):
    """One recorded refinement: (result, build calls, verify calls)."""
    shape, mp, build, kwargs = setup
    builds, verifies = [], []

    def recording_build(outline, slit_x=None):
        pre = build(outline, slit_x=slit_x)
        builds.append((np.array(outline), None if slit_x is None else np.array(slit_x), pre))
        return pre

    def recording_verify(target, precursor, strain, **kw):
        check = verify(target, precursor, strain, **kw)
        verifies.append((precursor, strain, check))
        return check

    with pytest.MonkeyPatch.context() as mpatch:
        mpatch.setattr(refine_module, "verify", recording_verify)
        result = refine(shape, mp.outline, mp.eps_re, recording_build, **BUDGET, **kwargs)
    return result, builds, verifies


class _Reported:
    """A verification whose surface distance and outline error are scripted; its
    shape (apexes, outline) is the real prediction's."""

    def __init__(self, real, score, outline):
        from types import SimpleNamespace

        self.real = real
        self.model = "stand-in"
        self.error = SimpleNamespace(score=score, boundary_max=outline)
        self.boundary_max = outline

    def __getattr__(self, name):
        return getattr(self.real, name)


def _scripted(shape, kwargs, reports):
    """A correcting stand-in (the energy model at 0.9 eps) that reports the
    ``(surface %, outline mm)`` of ``reports`` call by call; and its calls."""
    calls, scripted = [], iter(reports)

    def stand_in(precursor, eps):
        calls.append(precursor)
        return _Reported(verify(shape, precursor, 0.9 * eps, **kwargs), *next(scripted))

    return stand_in, calls


def _start_score(setup):
    shape, mp, build, kwargs = setup
    return verify(shape, build(mp.outline), mp.eps_re, **kwargs).error.score


def test_result_is_never_worse_than_its_start_and_history_says_so(setup, run):
    result, _, _ = run
    start = _start_score(setup)
    assert result.history[0] == pytest.approx(start, rel=1e-12)
    assert result.verification.error.score <= start
    assert result.history[-1] == pytest.approx(result.verification.error.score, rel=1e-12)
    # this small budget does improve the droplet (8.94 -> 8.69 % at 32 segments)
    assert len(result.history) == 2 and result.history[1] < 0.99 * result.history[0]


def test_evaluations_count_the_start_the_grid_slides_and_the_candidates(run):
    result, builds, verifies = run
    laid = [b for b in builds if b[1] is not None]  # laid at given slit positions
    slides = laid[: refine_module.GRID_OFFSETS - 1]
    candidates = laid[refine_module.GRID_OFFSETS - 1 :]
    assert result.evaluations == 1 + len(laid)
    assert 0 < len(candidates) <= BUDGET["max_evaluations"]
    # forward solves: the start, one per slide and candidate, and at most one
    # re-check of the result with its slits laid afresh
    assert len(builds) - len(laid) in (1, 2)
    assert result.evaluations <= len(verifies) <= result.evaluations + 1
    # no candidate is solved twice
    keys = {(c[0].tobytes(), c[1].tobytes()) for c in candidates}
    assert len(keys) == len(candidates)
    assert len(slides) == refine_module.GRID_OFFSETS - 1


def test_the_search_outcome_counts_its_solves_and_judges_its_result(setup, run):
    shape, mp, build, kwargs = setup
    result, builds, verifies = run
    laid = [b for b in builds if b[1] is not None]
    search = result.search
    # without graded ends every trial after the grid's slide is the search's
    assert search.solves == len(laid) - (refine_module.GRID_OFFSETS - 1)
    start = verify(shape, build(mp.outline), mp.eps_re, **kwargs)
    assert search.start_boundary_max == start.boundary_max
    # the search's result is the last sheet it solved at its final parameters:
    # its scores are those of a verification recorded during the run
    scores = {round(v[2].error.score, 9) for v in verifies if "error" in v[2].__dict__}
    assert round(search.score, 9) in scores
    assert search.verdict in ("kept", "farther", "outline")
    if search.verdict == "kept":
        assert result.history[1] <= search.score + 1e-12
    elif search.verdict == "outline":
        assert search.boundary_max > search.start_boundary_max


class _Judged:
    """A verification stand-in with a surface distance and an outline error."""

    def __init__(self, score, outline):
        from types import SimpleNamespace

        self.error = SimpleNamespace(score=score)
        self.boundary_max = outline


def test_a_search_outcome_names_what_optimize_went_on_from():
    start, slid, searched = _Judged(9.0, 3.0), _Judged(7.3, 3.0), _Judged(6.5, 2.9)
    judge = SearchOutcome.judge
    kept = judge(52, searched, searched, start)
    farther = judge(52, _Judged(10.2, 2.9), slid, start)
    outline = judge(66, _Judged(6.0, 3.5), start, start)
    unsolved = judge(40, None, start, start)
    assert [o.verdict for o in (kept, farther, outline, unsolved)] == [
        "kept",
        "farther",
        "outline",
        "unsolved",
    ]
    assert (farther.rival, farther.rival_score) == ("the slid slit grid", 7.3)
    assert (outline.rival, outline.rival_score) == ("the affine start", 9.0)
    assert search_note(kept) == (
        "its outline search (52 solves) reached 6.50 % of length: went on from that sheet"
    )
    assert search_note(farther) == (
        "its outline search (52 solves) reached 10.20 % of length, no closer: went on "
        "from the slid slit grid (7.30 %)"
    )
    assert search_note(outline) == (
        "its outline search (66 solves) reached 6.00 % of length, but its outline error "
        "3.5 mm is above the start's 3 mm: went on from the affine start (9.00 %)"
    )
    # a hair above the start's: shown with the digits that tell them apart
    hair = judge(66, _Judged(6.0, 3.000012), start, start)
    assert "outline error 3.00001 mm is above the start's 3 mm" in search_note(hair)
    assert search_note(unsolved) == (
        "its outline search (40 solves) ended on a sheet the energy model cannot solve: "
        "went on from the affine start (9.00 %)"
    )


def test_the_grid_slides_whole_then_stays_frozen_relative_to_the_grips(setup, run):
    _, mp, _, _ = setup
    _, builds, _ = run
    start = next(b for b in builds if b[1] is None)[2]
    grid = np.array([s.x for s in start.slits])
    laid = [b for b in builds if b[1] is not None]
    slides = laid[: refine_module.GRID_OFFSETS - 1]
    offsets = [float(np.mean(slit_x - grid)) for _, slit_x, _ in slides]
    for (_, slit_x, _), offset in zip(slides, offsets, strict=True):
        np.testing.assert_allclose(slit_x - grid, offset, rtol=0, atol=1e-12)
    assert max(abs(o) for o in offsets) == pytest.approx(0.5 * start.pitch, rel=1e-12)
    # the outline search keeps one set of positions relative to the grips
    x0, x1 = mp.outline[:, 0].min(), mp.outline[:, 0].max()
    fracs = []
    for outline, slit_x, pre in laid[refine_module.GRID_OFFSETS - 1 :]:
        lo, hi = outline[:, 0].min(), outline[:, 0].max()
        fracs.append((slit_x - lo) / (hi - lo))
        assert len(pre.slits) == len(start.slits)
    for frac in fracs:
        np.testing.assert_allclose(frac, fracs[0], rtol=0, atol=1e-12)
    chosen = fracs[0] * (x1 - x0) + x0 - grid
    assert np.ptp(chosen) < 1e-9 and (
        abs(chosen[0]) < 1e-9 or min(abs(chosen[0] - o) for o in offsets) < 1e-9
    )


def test_every_candidate_keeps_the_targets_grip_to_grip_length(setup, run):
    _, mp, _, _ = setup
    result, _, verifies = run
    stretched = (1.0 + mp.eps_re) * np.ptp(mp.outline[:, 0])
    assert stretched == pytest.approx(60.0, rel=1e-9)  # the droplet is 60 mm long
    for pre, strain, _ in verifies:
        assert (1.0 + strain) * np.ptp(pre.outline[:, 0]) == pytest.approx(stretched, rel=1e-12)
    span = np.ptp(result.precursor.outline[:, 0])
    assert (1.0 + result.strain) * span == pytest.approx(stretched, rel=1e-12)
    assert result.strain != mp.eps_re  # the strain is one of the searched parameters


def test_refined_outline_stays_mirror_symmetric(run):
    result, _, _ = run
    ring = result.precursor.outline
    pts = {(round(float(x), 9), round(float(y), 9)) for x, y in ring}
    assert pts == {(x, -y if y else y) for x, y in pts}


def test_result_re_predicted_from_a_fresh_start_lands_on_the_same_state(setup, run):
    shape, _, _, kwargs = setup
    result, _, _ = run
    fresh = verify(shape, result.precursor, result.strain, **kwargs)
    got, want = fresh.error.as_dict(), result.verification.error.as_dict()
    assert got.pop("surface_max_at_mm") == pytest.approx(want.pop("surface_max_at_mm"), abs=1e-9)
    assert got == pytest.approx(want, rel=1e-9)
    assert np.array_equal(fresh.prediction.buckled, result.verification.prediction.buckled)
    np.testing.assert_allclose(fresh.prediction.state, result.verification.prediction.state)


def test_a_search_whose_every_candidate_fails_returns_the_start(setup):
    shape, mp, build, kwargs = setup
    calls = []

    def failing_build(outline, slit_x=None):
        if slit_x is not None:
            calls.append(slit_x)
            raise DesignError("no layout")
        return build(outline)

    result = refine(shape, mp.outline, mp.eps_re, failing_build, **BUDGET, **kwargs)
    assert result.strain == mp.eps_re
    np.testing.assert_array_equal(result.precursor.outline, build(mp.outline).outline)
    assert result.history == (pytest.approx(_start_score(setup), rel=1e-12),)
    assert result.evaluations == 1 + len(calls) >= 2  # the start, then every failed trial


def test_a_given_start_is_taken_as_it_is_and_the_result_is_the_same(setup, run):
    """The caller's own check of the start (auto's affine design) replaces the
    start's solve: one verification fewer, the same result and the same count."""
    shape, mp, build, kwargs = setup
    result, _, verifies = run
    start = build(mp.outline)
    check = verify(shape, start, mp.eps_re, **kwargs)
    seen = []

    def recording_verify(target, precursor, strain, **kw):
        seen.append(precursor)
        return verify(target, precursor, strain, **kw)

    with pytest.MonkeyPatch.context() as mpatch:
        mpatch.setattr(refine_module, "verify", recording_verify)
        given = refine(
            shape, mp.outline, mp.eps_re, build, given_start=(start, check), **BUDGET, **kwargs
        )
    assert len(seen) == len(verifies) - 1
    assert given.history == result.history and given.evaluations == result.evaluations
    np.testing.assert_array_equal(given.precursor.outline, result.precursor.outline)
    assert given.strain == result.strain


def test_a_given_start_must_be_the_energy_models_check_of_this_target(setup):
    shape, mp, build, kwargs = setup
    start = build(mp.outline)
    other_shape = TargetShape(shape.backbone, shape.upper, shape.m)
    wrong = {
        "another target object": verify(other_shape, start, mp.eps_re, **kwargs),
        "another model": verify(shape, start, mp.eps_re, model="kinematic", **kwargs),
        "another strain": verify(shape, start, 0.9 * mp.eps_re, **kwargs),
    }
    for check in wrong.values():
        with pytest.raises(ValueError, match="given_start must be the energy model's"):
            refine(
                shape, mp.outline, mp.eps_re, build, given_start=(start, check), **BUDGET, **kwargs
            )


def test_an_unpredictable_start_is_a_design_error(setup):
    shape, mp, build, kwargs = setup
    with pytest.raises(DesignError):
        refine(shape, mp.outline, 5.0, build, **BUDGET, **kwargs)


@pytest.fixture(scope="module")
def corrected(setup):
    """The same refinement, corrected against the kinematic model: a different,
    cheap model stands in for the 3D one, which takes minutes."""
    shape, mp, build, kwargs = setup
    calls = []

    def kinematic(precursor, eps):
        calls.append((precursor, eps))
        return verify(shape, precursor, eps, model="kinematic", **kwargs)

    result = refine(
        shape, mp.outline, mp.eps_re, build, **CORRECTED_BUDGET, **kwargs, correct_with=kinematic
    )
    return result, calls


def test_a_correction_checks_the_energy_optimum_and_its_corrected_sheet(setup, corrected):
    shape, mp, build, kwargs = setup
    plain = refine(shape, mp.outline, mp.eps_re, build, **CORRECTED_BUDGET, **kwargs)
    result, calls = corrected
    # two rounds' solves, then the start's (the result is not the start)
    assert result.accurate_evaluations == 2 and len(calls) == 3
    assert calls[2][1] == mp.eps_re and not result.kept_start
    np.testing.assert_array_equal(calls[2][0].outline, build(mp.outline).outline)
    # the correcting model first sees the energy model's optimum
    np.testing.assert_array_equal(calls[0][0].outline, plain.precursor.outline)
    assert calls[0][1] == plain.strain
    assert result.history[:2] == pytest.approx(plain.history, rel=1e-12)
    # what is returned is judged, and reported, by the correcting model
    assert result.verification.model == "kinematic"
    assert result.verification.error.score == min(result.history[2:])


def test_a_correction_is_kept_only_where_the_correcting_model_finds_it_better(setup, corrected):
    shape, _, _, kwargs = setup
    result, calls = corrected
    before = verify(shape, calls[0][0], calls[0][1], model="kinematic", **kwargs).error
    after = result.verification.error
    assert after.score <= before.score and after.boundary_max <= before.boundary_max
    # the defect moved the second search, over the outline only (refine.CORRECT_STRAIN)
    assert not np.array_equal(calls[1][0].outline, calls[0][0].outline)
    assert calls[1][1] == calls[0][1]
    second = verify(shape, calls[1][0], calls[1][1], model="kinematic", **kwargs).error
    assert result.history[3] == pytest.approx(second.score, rel=1e-12)
    kept = second.score < before.score and second.boundary_max <= before.boundary_max
    chosen = calls[1] if kept else calls[0]
    np.testing.assert_array_equal(result.precursor.outline, chosen[0].outline)
    assert result.strain == chosen[1]


def test_a_correction_by_the_search_model_itself_finds_no_defect(setup, run):
    """Correcting the energy model by itself: the defect is zero, so the second
    search starts at its own optimum and cannot beat it."""
    shape, mp, build, kwargs = setup
    plain, _, _ = run

    def energy(precursor, eps):
        return verify(shape, precursor, eps, **kwargs)

    result = refine(shape, mp.outline, mp.eps_re, build, **BUDGET, **kwargs, correct_with=energy)
    assert result.history[2] == pytest.approx(plain.history[-1], rel=1e-12)
    assert result.verification.error.score == pytest.approx(plain.history[-1], rel=1e-12)


def test_pipeline_optimize_reports_the_refinement(monkeypatch):
    """`--method optimize` is refine's result: eta_x follows its strain, notes its history."""
    calls = []

    def small(*args, **kwargs):
        kwargs.update(BUDGET)
        got = refine(*args, **kwargs)
        calls.append(got)
        return got

    monkeypatch.setattr(refine_module, "refine", small)
    if hasattr(pipeline, "refine"):  # in case the pipeline imports it at module level
        monkeypatch.setattr(pipeline, "refine", small)
    design = make_design(
        load_target(DESIGNS / "vase.toml"), Options(method="optimize", boundary_samples=SAMPLES)
    )
    (got,) = calls
    assert design.mapping.method == design.report["method"] == "optimize"
    assert design.mapping.eps_re == got.strain
    assert design.mapping.eta_x == pytest.approx(1.0 / (1.0 + got.strain), rel=1e-15)
    np.testing.assert_array_equal(design.precursor.outline, got.precursor.outline)
    assert design.verification is got.verification
    if len(got.history) > 1:
        assert design.notes[0] == (
            f"refined in {got.evaluations} energy-model solves: surface distance "
            + " -> ".join(f"{h:.2f}" for h in got.history)
            + " % of length"
        )
    else:  # the vase's worst gap is at its mouth, which the outline does not move
        assert design.notes[0] == (
            f"searched {got.evaluations} energy-model solves and found no sheet closer to the "
            f"target than the affine start (surface distance {got.history[0]:.2f} % of "
            "length): kept it"
        )


@settings(
    max_examples=6,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
@given(
    length=st.floats(20.0, 80.0),
    height=st.floats(0.1, 0.8),
    c1=st.floats(0.0, 1.0),
    c2=st.floats(0.0, 1.0),
)
def test_optimize_never_returns_a_sheet_farther_from_the_target_than_its_start(
    length, height, c1, c2
):
    """Random Bezier backbones with round cross-sections: the surface distance of
    the result is never above the affine start's, nor its outline error."""
    data = bezier_target(length, height, c1, c2, 0.5)
    try:
        target = parse_target(data, base=DESIGNS, default_name="random")
        mp = affine_mapping(target)
    except KirigamiError:
        return  # no affine map for this target: nothing to refine from
    kwargs = _sheet_kwargs(target.sheet)
    build = pipeline._builder(target, mp.outline)
    shape = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    try:
        start = verify(shape, build(mp.outline), mp.eps_re, **kwargs).error
    except KirigamiError:
        return  # the start cannot be laid out or predicted: refine refuses it
    result = refine(shape, mp.outline, mp.eps_re, build, **BUDGET, **kwargs)
    assert result.verification.error.score <= start.score
    assert result.verification.error.boundary_max <= start.boundary_max
    assert result.history[0] == pytest.approx(start.score, rel=1e-12)


def test_the_report_notes_say_what_the_search_and_the_correction_did(corrected):
    result, _ = corrected
    notes = refine_notes(result, "kinematic")
    energy, accurate = result.history[:2], result.history[2:]
    assert notes[0].startswith(f"refined in {result.evaluations} energy-model solves: ") or (
        notes[0].startswith(f"searched {result.evaluations} energy-model solves")
    )
    assert f"{energy[0]:.2f}" in notes[0]
    assert notes[1] == search_note(result.search)
    # the kinematic stand-in's first correction is no better: one round
    assert len(accurate) == 2 and result.verification.error.score == accurate[0]
    assert notes[2] == (
        "corrected against the kinematic model (defect correction, 1 round, 2 solves): "
        f"surface distance {accurate[0]:.2f} -> {accurate[1]:.2f} % of length in that "
        "model; none better: kept the uncorrected sheet"
    )


def _corrected_less_stretched(setup):
    """Refined and corrected against a stand-in that predicts the sheet as if
    stretched 10 % less: a smooth defect, which a first round corrects and a second
    does not. Returns the result and the stand-in's (precursor, eps) calls."""
    shape, mp, build, kwargs = setup
    calls = []

    def less_stretched(precursor, eps):
        calls.append((precursor, eps))
        return verify(shape, precursor, 0.9 * eps, **kwargs)

    result = refine(
        shape,
        mp.outline,
        mp.eps_re,
        build,
        **CORRECTED_BUDGET,
        **kwargs,
        correct_with=less_stretched,
    )
    return result, calls


def test_correction_rounds_go_on_from_the_kept_sheet_until_one_does_not_improve(setup):
    assert refine_module.CORRECTION_ROUNDS >= 2
    result, calls = _corrected_less_stretched(setup)
    accurate = result.history[2:]
    assert result.accurate_evaluations == len(accurate) == 3 and len(calls) == 4
    # round 1 improved and was kept; round 2, from it, did not and stopped the loop
    assert accurate[1] < accurate[0] and not accurate[2] < accurate[1]
    assert result.verification.error.score == accurate[1]
    assert result.precursor is calls[1][0]
    outlines = [c[0].outline for c in calls]
    assert not np.array_equal(outlines[2], outlines[1])
    assert not np.array_equal(outlines[1], outlines[0])
    notes = refine_notes(result, "test")
    assert notes[2] == (
        "corrected against the test model (defect correction, 2 rounds, 3 solves): "
        "surface distance " + " -> ".join(f"{h:.2f}" for h in accurate) + " % of length "
        "in that model; kept round 1's sheet"
    )


def test_correction_rounds_stop_at_their_limit(setup, monkeypatch):
    monkeypatch.setattr(refine_module, "CORRECTION_ROUNDS", 1)
    result, calls = _corrected_less_stretched(setup)
    assert result.accurate_evaluations == 2 and len(calls) == 3  # and the start's
    assert result.precursor is calls[1][0]  # the one round improved, and is kept


def test_the_search_reports_the_solves_it_has_spent(setup, run):
    from kirigami_cli import progress

    shape, mp, build, kwargs = setup
    lines: list[str] = []
    with progress.listening(lines.append):
        result = refine(shape, mp.outline, mp.eps_re, build, **BUDGET, **kwargs)
    counts = [int(line.split()[1]) for line in lines]
    assert all(line.startswith("optimize: ") for line in lines)
    assert counts == list(range(2, result.evaluations + 1))


def test_a_round_may_trade_outline_back_up_to_the_uncorrected_optimums(setup):
    """A round is kept when its surface distance falls below the last kept sheet's,
    even if its outline error rises, so long as it stays within the uncorrected
    optimum's: the sheet the user would get without the correction."""
    shape, mp, build, kwargs = setup
    # (surface %, outline mm) the correcting stand-in reports, call by call: the
    # energy optimum, then rounds 1 (better), 2 (closer, outline up but within the
    # optimum's 5 mm: kept), 3 (closer still, outline past 5 mm: not kept), then
    # the start (farther: the refined sheet stays)
    stand_in, calls = _scripted(
        shape, kwargs, [(10.0, 5.0), (9.0, 3.0), (8.0, 4.0), (7.0, 6.0), (20.0, 9.0)]
    )

    result = refine(
        shape, mp.outline, mp.eps_re, build, **CORRECTED_BUDGET, **kwargs, correct_with=stand_in
    )
    assert result.history[2:] == (10.0, 9.0, 8.0, 7.0)
    assert result.verification.error.score == 8.0
    assert result.precursor is calls[2]
    assert result.start_accurate == 20.0 and not result.kept_start


@pytest.mark.parametrize(
    ("at_start", "kept_start"),
    [((12.0, 6.0), False), ((8.5, 3.0), True), ((9.5, 2.0), True), ((9.0, 4.0), True)],
)
def test_the_start_is_kept_where_the_correcting_model_finds_it_better(setup, at_start, kept_start):
    """After the rounds, the start is checked by the correcting model too: the
    refined sheet (9 %, outline 3 mm) is kept only if it is closer than the start
    there, its outline error no higher; a tie goes to the start."""
    shape, mp, build, kwargs = setup
    # the energy optimum, round 1 (kept), round 2 (no closer: stops), the start
    stand_in, calls = _scripted(shape, kwargs, [(10.0, 5.0), (9.0, 3.0), (9.5, 3.0), at_start])

    result = refine(
        shape, mp.outline, mp.eps_re, build, **CORRECTED_BUDGET, **kwargs, correct_with=stand_in
    )
    assert len(calls) == 4 and result.start_accurate == at_start[0]
    assert result.kept_start is kept_start
    chosen = calls[3] if kept_start else calls[1]
    assert result.precursor is chosen
    assert result.verification.error.score == (at_start[0] if kept_start else 9.0)
    if kept_start:
        assert result.strain == mp.eps_re
    notes = refine_notes(result, "stand-in")
    assert notes[2].endswith(
        "the best of them lost to the affine start (below)"
        if kept_start
        else "kept round 1's sheet"
    )
    assert notes[3] == (
        f"the affine start in the stand-in model: {at_start[0]:.2f} % "
        "of length: "
        + (
            "closer than the refined sheet, its outline error lower, or the refined sheet's "
            "ribbons touch in that model: kept the start"
            if kept_start
            else "the refined sheet is closer, its outline error no higher: kept it"
        )
    )


def test_no_second_check_of_the_start_where_the_rounds_began_from_it(setup, monkeypatch):
    """Where the energy search keeps the start, the correcting model's first solve
    is the start's, and a kept round has already beaten it there: no extra solve."""
    shape, mp, build, kwargs = setup
    monkeypatch.setattr(refine_module, "GRID_OFFSETS", 1)  # no slide of the grid
    stand_in, calls = _scripted(shape, kwargs, [(10.0, 5.0), (9.0, 4.0), (9.5, 4.0)])

    budget = {"nodes": 2, "max_evaluations": 8}  # too small to improve on the start
    result = refine(shape, mp.outline, mp.eps_re, build, **budget, **kwargs, correct_with=stand_in)
    assert len(result.history) == 1 + 3  # the start only in the energy model
    np.testing.assert_array_equal(calls[0].outline, build(mp.outline).outline)
    assert len(calls) == 3 and result.precursor is calls[1]
    assert result.start_accurate is None and not result.kept_start


def test_fewer_than_two_stations_is_our_bug_not_the_users(setup):
    shape, mp, build, kwargs = setup
    with pytest.raises(ValueError, match="nodes must be an integer >= 2"):
        refine(shape, mp.outline, mp.eps_re, build, nodes=1, **kwargs)


def test_the_polish_searches_the_surface_distance_and_only_ever_lowers_it(setup, run):
    shape, mp, build, kwargs = setup
    plain, _, _ = run
    polished = refine(shape, mp.outline, mp.eps_re, build, polish=12, **BUDGET, **kwargs)
    before, after, solves = polished.polished
    # it starts where the least squares ended, and spends at most its budget
    assert before == pytest.approx(plain.verification.error.score, rel=1e-12)
    assert 0 < solves <= 12
    assert polished.evaluations == plain.evaluations + solves
    # on the droplet it finds a closer sheet, its outline error no higher than the start's
    assert after < before
    assert polished.verification.error.score == pytest.approx(after, rel=1e-12)
    assert polished.verification.error.boundary_max <= _start_outline(setup)
    assert plain.polished is None
    assert any(
        "searched the surface distance itself" in n for n in refine_notes(polished, "energy")
    )


def _start_outline(setup):
    shape, mp, build, kwargs = setup
    return verify(shape, build(mp.outline), mp.eps_re, **kwargs).error.boundary_max


def test_a_negative_polish_is_our_bug_not_the_users(setup):
    shape, mp, build, kwargs = setup
    with pytest.raises(ValueError, match="polish must be an integer >= 0"):
        refine(shape, mp.outline, mp.eps_re, build, polish=-1, **kwargs)


def test_a_round_whose_search_does_not_move_spends_no_accurate_solve(setup, monkeypatch):
    import scipy.optimize

    shape, mp, build, kwargs = setup

    def standing_still(fun, x0, **_):
        # a search that ends where it starts: every round returns its own start
        return scipy.optimize.OptimizeResult(x=np.asarray(x0, dtype=float))

    monkeypatch.setattr(scipy.optimize, "least_squares", standing_still)
    checked = []

    def accurate(precursor, eps):
        checked.append(precursor)
        return verify(shape, precursor, 0.9 * eps, **kwargs)

    result = refine(shape, mp.outline, mp.eps_re, build, **BUDGET, **kwargs, correct_with=accurate)
    # the energy optimum is checked, and no round follows: its search did not move
    assert len(checked) == 1 and result.accurate_evaluations == 1
    assert result.history[-1] == result.verification.error.score


def _refined_with_touching(setup, reports, touching):
    """A refinement corrected by :func:`_scripted` ``reports``, where the checks
    numbered in ``touching`` (1: the energy optimum's, then the rounds', then the
    start's) find ribbons that touch; and the precursors checked."""
    shape, mp, build, kwargs = setup
    stand_in, calls = _scripted(shape, kwargs, reports)

    def admissible(precursor, check):
        return len(calls) not in touching  # asked right after each check

    result = refine(
        shape,
        mp.outline,
        mp.eps_re,
        build,
        **CORRECTED_BUDGET,
        **kwargs,
        correct_with=stand_in,
        admissible=admissible,
    )
    return result, calls


def test_a_round_whose_ribbons_touch_in_the_correcting_model_is_not_kept(setup):
    # the energy optimum, round 1 (closer, but touching), then the start (farther)
    result, calls = _refined_with_touching(setup, [(10.0, 5.0), (9.0, 3.0), (20.0, 9.0)], {2})
    assert result.history[2:] == (10.0, 9.0)  # the rounds stop at the touching one
    assert result.precursor is calls[0] and result.verification.error.score == 10.0
    assert not result.kept_start


def test_a_sheet_that_would_be_refused_gives_way_to_one_that_would_not(setup):
    # the energy optimum touches; round 1 does not, though farther, and is kept;
    # round 2 is not closer; the start, farther still, does not touch
    reports = [(10.0, 5.0), (11.0, 6.0), (12.0, 6.0), (13.0, 7.0)]
    result, calls = _refined_with_touching(setup, reports, {1})
    assert result.precursor is calls[1] and result.verification.error.score == 11.0
    assert not result.kept_start and result.start_accurate == 13.0


def test_a_refused_result_gives_way_to_a_start_that_would_not_be(setup):
    # every refined sheet touches; the start, farther, does not
    result, calls = _refined_with_touching(setup, [(10.0, 5.0), (9.0, 4.0), (20.0, 9.0)], {1, 2})
    assert result.kept_start and result.verification.error.score == 20.0
    assert result.precursor is calls[2]


@pytest.mark.parametrize(
    ("polished", "said"),
    [
        (
            (7.343, 7.17, 15),
            "of those, 15 searched the surface distance itself (polish): 7.34 -> 7.17",
        ),
        ((7.3427, 7.3412, 3), "(polish): 7.3427 -> 7.3412 % of length"),
        ((7.3427, 7.3427, 3), "(polish): none closer than 7.34 % of length"),
    ],
)
def test_the_polish_note_shows_its_gain_however_small(run, polished, said):
    import dataclasses

    result, _, _ = run
    notes = refine_notes(dataclasses.replace(result, polished=polished), "energy")
    assert any(said in n for n in notes), notes


def _graded_refine(shape, mp, build, correct_with, kwargs, **budget):
    """``refine`` of the affine sheet ``mp`` with graded ends tried, corrected by
    ``correct_with``."""
    return refine(
        shape,
        mp.outline,
        mp.eps_re,
        build,
        try_graded=True,
        correct_with=correct_with,
        **budget,
        **kwargs,
    )


def _penalised_stand_in(shape, kwargs, n_plain, penalty):
    """A stand-in for the 3D model, ``correct_with(precursor, eps)``, and the list of
    its calls' ``(precursor, eps)``: the energy model at 0.9 eps, which with a
    ``penalty`` (% of length) finds every graded sheet (more than ``n_plain``
    slits) far off."""
    calls = []

    def correct_with(precursor, eps):
        calls.append((precursor, eps))
        real = verify(shape, precursor, 0.9 * eps, **kwargs)
        extra = penalty if len(precursor.slits) > n_plain else 0.0
        return _Reported(real, real.error.score + extra, real.error.boundary_max)

    return correct_with, calls


@pytest.fixture(scope="module")
def lemon():
    """The bench's lemon, whose solid ends (5.3 mm) graded ends shorten, laid out
    with ``build(outline, slit_x, graded)`` as the pipeline's builder, refined on
    the default budget (the smaller ones find no outline the graded ends can
    afford) with the energy model at 0.9 eps standing in for the correcting one;
    its calls recorded."""
    target = load_target(ROOT / "bench" / "targets" / "lemon.toml")
    mp = affine_mapping(target)
    sheet = target.sheet

    build = sheet_builder(sheet)

    shape = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    kwargs = _sheet_kwargs(sheet)
    start = build(mp.outline)
    error = verify(shape, start, mp.eps_re, **kwargs).error
    energy_only = refine(shape, mp.outline, mp.eps_re, build, try_graded=True, **kwargs)
    runs = {}
    for penalty in (0.0, 50.0):
        correct_with, seen = _penalised_stand_in(shape, kwargs, len(start.slits), penalty)
        result = _graded_refine(shape, mp, build, correct_with, kwargs)
        runs[penalty] = (result, [precursor for precursor, _ in seen])
    return start, error, build, energy_only, runs


def test_graded_ends_are_tried_only_when_asked(run):
    assert run[0].graded is None


def test_graded_ends_are_kept_only_closer_and_laid_by_the_rules(lemon):
    start, start_error, build, result, _ = lemon
    assert result.graded is not None and result.graded_accurate is None
    # closer than the search's result at a constant pitch, its outline no worse
    # than the start's, and laid by the builder's graded rule on its own outline
    assert result.graded[1] < result.graded[0] - 1.0
    assert result.graded[1] == pytest.approx(result.verification.error.score)
    assert result.verification.error.boundary_max <= start_error.boundary_max
    assert len(result.precursor.slits) > len(start.slits)
    assert result.precursor.slits == build(result.precursor.outline, graded=True).slits
    assert any("graded the ends" in n for n in refine_notes(result, "energy"))


def test_the_correcting_model_checks_both_layouts_and_the_rounds_keep_the_closer(lemon):
    """The graded ends are the energy model's choice: the correcting model checks
    them and the constant pitch, and the rounds go on with the closer one's slits;
    the one other sheet it may see is the affine start (checked last)."""
    start, _, _, energy_only, runs = lemon
    n_graded, n_plain = len(energy_only.precursor.slits), len(start.slits)
    for penalty, kept_slits, word in (
        (0.0, n_graded, "graded ends"),
        (50.0, n_plain, "constant pitch"),
    ):
        result, seen = runs[penalty]
        assert seen[0].slits == energy_only.precursor.slits
        assert len(seen[1].slits) == n_plain
        assert len(seen) >= 3
        assert all(len(p.slits) == kept_slits for p in seen[2:-1])
        with_graded, plain, went_graded = result.graded_accurate
        assert went_graded == (with_graded < plain) == (kept_slits == n_graded)
        assert (result.graded is not None) == (kept_slits == n_graded and not result.kept_start)
        note = [
            n for n in refine_notes(result, "stand-in") if "constant pitch" in n and "went" in n
        ]
        assert len(note) == 1 and note[0].endswith(f"went on with the {word}")


def test_a_graded_layout_a_hair_outside_the_outline_rule_is_polished_until_inside(setup):
    """The droplet at 64 segments: its graded layout is closer, but its outline error
    is a hair (3 um) above the start's; a short polish with the graded slits finds a
    sheet as close whose outline error is not, and that is kept."""
    shape, mp, build, kwargs = setup
    kwargs = {**kwargs, "boundary_samples": 64}
    start = build(mp.outline)
    start_error = verify(shape, start, mp.eps_re, **kwargs).error
    checks = []

    def recording_verify(target, precursor, strain, **kw):
        check = verify(target, precursor, strain, **kw)
        checks.append((precursor, check))
        return check

    with pytest.MonkeyPatch.context() as mpatch:
        mpatch.setattr(refine_module, "verify", recording_verify)
        result = refine(shape, mp.outline, mp.eps_re, build, try_graded=True, **BUDGET, **kwargs)
    graded_checks = [c for p, c in checks if len(p.slits) > len(start.slits)]
    laid = graded_checks[0].error
    assert laid.score < result.graded[0] and laid.boundary_max > start_error.boundary_max
    assert len(graded_checks) > 2  # the graded layout, then the polish's trials
    assert len(graded_checks) <= 2 + refine_module.GRADED_POLISH  # and the re-laid sheet
    got = result.verification.error
    assert len(result.precursor.slits) > len(start.slits)
    assert got.boundary_max <= start_error.boundary_max
    assert got.score == pytest.approx(result.graded[1]) and got.score < result.graded[0] - 0.5


def test_the_constant_pitch_is_checked_and_corrected_at_its_own_strain():
    """The capsule: the polish of its graded layout changes the strain (0.2446 ->
    0.2525). The correcting model checks the sheet at a constant pitch at that
    sheet's own strain, and where it keeps it, the rounds go on from there."""
    target = load_target(ROOT / "bench" / "targets" / "capsule.toml")
    mp = affine_mapping(target)
    build = sheet_builder(target.sheet)
    shape = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    kwargs = _sheet_kwargs(target.sheet)
    n_plain = len(build(mp.outline).slits)
    plain = refine(shape, mp.outline, mp.eps_re, build, **BUDGET, **kwargs)
    graded = refine(shape, mp.outline, mp.eps_re, build, try_graded=True, **BUDGET, **kwargs)
    assert graded.graded is not None and graded.strain != pytest.approx(plain.strain)
    for penalty in (0.0, 50.0):
        correct_with, calls = _penalised_stand_in(shape, kwargs, n_plain, penalty)
        result = _graded_refine(shape, mp, build, correct_with, kwargs, **BUDGET)
        seen = [(len(precursor.slits), eps) for precursor, eps in calls]
        assert seen[0] == (len(graded.precursor.slits), graded.strain)
        assert seen[1] == (n_plain, plain.strain)
        went_graded = result.graded_accurate[2]
        assert went_graded == (penalty == 0.0)
        assert result.strain == (graded.strain if went_graded else plain.strain)


def test_graded_sheets_that_lose_to_the_start_give_way_to_the_constant_pitch(setup):
    """The droplet at 64 segments, where the energy model grades the ends and the
    constant pitch's sheet is not the start. The correcting stand-in puts every
    graded sheet closest (10 %) but with a higher outline error (5 mm) than the
    start (10.5 %, 4 mm), and the constant pitch between them (10.2 %, 4 mm): the
    graded sheets lose to the start, and the constant pitch, checked beside them
    already, beats it and is returned, with no further solve."""
    shape, mp, build, kwargs = setup
    kwargs = {**kwargs, "boundary_samples": 64}
    start = build(mp.outline)
    calls = []

    def stand_in(precursor, eps):
        calls.append(precursor)
        real = verify(shape, precursor, 0.9 * eps, **kwargs)
        if len(precursor.slits) > len(start.slits):
            return _Reported(real, 10.0, 5.0)
        if precursor.slits == start.slits:
            return _Reported(real, 10.5, 4.0)
        return _Reported(real, 10.2, 4.0)

    result = _graded_refine(shape, mp, build, stand_in, kwargs, **BUDGET)
    assert result.graded_accurate[2]  # went on with the graded ends
    assert calls[-1].slits == start.slits  # the start, checked last
    assert result.fell_back and not result.kept_start
    assert result.precursor is calls[1] and result.verification.error.score == 10.2
    assert result.graded is None and result.start_accurate == 10.5
    notes = refine_notes(result, "stand-in")
    assert any(
        n.endswith("the sheet at a constant pitch (10.20 %) beats it: kept that") for n in notes
    )
