"""Where the inverse methods and the numerics fail, and what the user is told (issue 4).

Each case must end in a clear DesignError naming what failed and where, never in
a traceback, a NaN or a file that would not work.
"""

import math
import re
from dataclasses import replace

import numpy as np
import pytest
from conftest import DESIGNS, DOME, bezier_target
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.errors import DesignError, KirigamiError
from kirigami_cli.io.target_file import load_target, parse_target

ARC = '[{ type = "arc", center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, end_angle = 36.86989764584402 }]'
FAST = Options(method="affine", boundary_samples=48)


def test_no_eta_x_for_a_steep_spike(write_target):
    text = DOME.replace(ARC, '[{ type = "polyline", points = [[0, 0], [2, 20], [4, 0]] }]')
    with pytest.raises(DesignError, match=r"^no eta_x exists: the boundary rises 40 mm"):
        make_design(load_target(write_target(text)), FAST)


def test_local_isometry_refused_at_the_round_tip_and_auto_moves_on():
    target = load_target(DESIGNS / "droplet.toml")
    with pytest.raises(DesignError, match=r"local isometry infeasible for x = 7\.9\d*\.\.12 mm"):
        make_design(target, Options(method="local"))
    design = make_design(target, Options(method="auto", tolerance=100.0))
    assert design.mapping.method == "affine"
    assert "auto picked affine" in design.notes[-1]


def test_auto_reports_why_local_was_skipped():
    design = make_design(
        load_target(DESIGNS / "droplet.toml"),
        Options(method="auto", tolerance=5.0, boundary_samples=48),
    )
    tried = {t["method"]: t for t in design.report["methods_tried"]}
    assert "local isometry infeasible" in tried["local"]["refused"]
    # optimize went on from affine and may keep it: auto takes the closer
    scores = {m: t["surface_max_percent"] for m, t in tried.items() if "refused" not in t}
    assert set(scores) == {"affine", "optimize"} and scores["optimize"] <= scores["affine"]
    assert design.verification.error.score == min(scores.values())


def test_ends_touching_limit_is_refused(write_target):
    # h/c = 8: m = 0.7967, chord only 5.0 % of the ribbon length (ends touch at 0.8261)
    text = DOME.replace("apex_to_chord = 0.5", "apex_to_chord = 8.0")
    with pytest.raises(DesignError, match=r"neighbouring ribbons collide"):
        make_design(load_target(write_target(text)), FAST)


def test_nearly_flat_target_needs_too_little_strain(write_target):
    # a disc-shaped outline whose ribbons bulge by 0.3 % of their chord
    text = DOME.replace("[backbone]", "[boundary]").replace(
        "apex_to_chord = 0.5", "apex_to_chord = 0.003"
    )
    with pytest.raises(DesignError, match=r"moves the grips only .* too flat to pop up"):
        make_design(load_target(write_target(text)), FAST)


def test_standing_cone_cross_section_is_not_an_elastica(write_target):
    tent = '[{ type = "polyline", points = [[-10, 0], [0, 10], [10, 0]] }]'
    text = DOME.replace("apex_to_chord = 0.5", f"segments = {tent}")
    with pytest.raises(
        DesignError, match=r"^the geodesic is not an elastica: .* \(\d+\.\d % of its"
    ):
        make_design(load_target(write_target(text)), FAST)


def test_prediction_far_from_target_is_refused_with_its_place_and_cause():
    # the droplet's worst gap is at its round tip, beyond the last ribbon: optimize,
    # which slides the slits, is suggested until it has been tried
    with pytest.raises(DesignError) as refused:
        make_design(load_target(DESIGNS / "droplet.toml"), Options(max_error=1.0))
    message = refused.value.message
    assert re.search(r"misses the target's by up to .* at x = 10\.\d+ mm, z = \d", message)
    assert "beyond the outermost ribbons" in message
    assert message.endswith("(try --method optimize, which slides the slits)")
    with pytest.raises(DesignError) as again:
        make_design(load_target(DESIGNS / "droplet.toml"), Options(max_error=1.0, method="auto"))
    assert "beyond the outermost ribbons" in again.value.message
    assert "--method" not in again.value.message  # auto tried optimize


def test_a_refusal_suggests_optimize_only_where_it_was_not_tried(write_target):
    # a tall narrow spike: the worst gap is among the ribbons
    text = DOME.replace(
        '{ type = "arc", center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, '
        "end_angle = 36.86989764584402 }",
        '{ type = "polyline", points = [[-20, 0], [0, 14], [20, 0]] }',
    )
    target = load_target(write_target(text))
    strict = replace(FAST, max_error=0.5)
    with pytest.raises(DesignError) as affine:
        make_design(target, replace(strict, method="affine"))
    assert "straight ribbons cannot follow" in affine.value.message
    assert affine.value.message.endswith("(try --method optimize)")
    with pytest.raises(DesignError) as optimize:
        make_design(target, replace(strict, method="optimize"))
    assert "--method" not in optimize.value.message


def test_optimize_result_is_on_a_stable_branch():
    """Re-predicting the optimised sheet from a fresh start lands on the same shape:
    the search did not end on a buckled state only its continuation reached."""
    from kirigami_cli.design.pipeline import verify_design

    design = make_design(
        load_target(DESIGNS / "vase.toml"), Options(method="optimize", boundary_samples=48)
    )
    fresh = verify_design(design, boundary_samples=48)
    assert fresh.error.score == pytest.approx(design.verification.error.score, rel=1e-6)
    assert np.array_equal(fresh.prediction.buckled, design.verification.prediction.buckled)


def test_optimize_never_returns_worse_than_its_start():
    target = load_target(DESIGNS / "droplet.toml")
    affine = make_design(target, Options(method="affine", boundary_samples=48))
    opt = make_design(target, Options(method="optimize", boundary_samples=48))
    assert opt.verification.error.score <= affine.verification.error.score


def _finite(obj):
    if isinstance(obj, dict):
        return all(_finite(v) for v in obj.values())
    if isinstance(obj, list | tuple):
        return all(_finite(v) for v in obj)
    if isinstance(obj, float):
        return math.isfinite(obj)
    return True


@settings(
    max_examples=25,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
@given(
    length=st.floats(10.0, 120.0),
    height=st.floats(0.05, 1.2),
    c1=st.floats(0.0, 1.0),
    c2=st.floats(0.0, 1.0),
    q=st.floats(0.02, 2.0),
    width=st.sampled_from([0.75, 1.5, 3.0]),
)
def test_random_targets_verify_or_are_refused_clearly(length, height, c1, c2, q, width):
    """Random Bezier backbones: either a finite, verified design or a one-line refusal."""
    data = bezier_target(length, height, c1, c2, q, width)
    try:
        design = make_design(parse_target(data, base=DESIGNS, default_name="random"), FAST)
    except KirigamiError as exc:
        assert "\n" not in str(exc) and str(exc)
        assert "nan" not in str(exc).lower()
        return
    assert _finite(design.report)
    assert design.verification is not None
    assert design.verification.error.score <= FAST.max_error
    assert 0 < design.mapping.eps_re < 100
