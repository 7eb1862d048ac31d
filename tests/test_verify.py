"""design/verify.py: a design's own prediction measured against its target.

Known answers: a prediction against a target made of the prediction itself has
no backbone or outline error, wherever that target sits along X; the bundled
designs reproduce the verification numbers of their golden reports.
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from conftest import DESIGNS
from shapely.geometry import LinearRing, Point

from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.design.verify import TargetShape, compare, outer_upper, verify
from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics import forward

GOLDEN = Path(__file__).parent / "golden"
SHEET = {"youngs_modulus": 3500.0, "poisson": 0.38, "thickness": 0.127}  # the designs' PET


@pytest.fixture(scope="module")
def vase():
    """The bundled vase laid out without verification: (design, its TargetShape)."""
    design = make_design(load_target(DESIGNS / "vase.toml"), Options(verify=False))
    mp = design.mapping
    return design, TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)


@pytest.fixture(scope="module", params=["kinematic", "energy"])
def vase_prediction(vase, request):
    design, _ = vase
    return forward.predict(
        design.precursor,
        design.mapping.eps_re,
        model=request.param,
        boundary_samples=32,
        **SHEET,
    )


def _self_target(pred):
    """A TargetShape made of the prediction itself: apex |z| and the outer outline."""
    apex = pred.front_profile()
    backbone = np.column_stack([apex[:, 0], np.abs(apex[:, 1])])
    return TargetShape(backbone, outer_upper(pred), float(np.median(pred.m)))


def test_prediction_against_itself_has_no_backbone_or_outline_error(vase_prediction):
    check = compare(_self_target(vase_prediction), vase_prediction)
    err = check.error
    # grips are aligned at the mid-point of the target's outline and of the boundary
    # centre line; the mitred outline of an energy prediction is a little asymmetric
    upper, x = outer_upper(vase_prediction)[:, 0], vase_prediction.boundary[:, 0]
    offset = 0.5 * (upper[0] + upper[-1]) - 0.5 * (x.min() + x.max())
    assert check.shift_x == pytest.approx(offset, abs=1e-12)
    if vase_prediction.model == "kinematic":  # mirror-symmetric affine image: exact
        assert offset == 0.0
        assert err.backbone_max == pytest.approx(0.0, abs=1e-9)
        assert err.boundary_max == pytest.approx(0.0, abs=1e-9)
    else:
        assert abs(offset) < 1e-3
        assert err.backbone_max < 1e-3 and err.boundary_max < 1e-2
    assert np.isfinite(err.surface_max)
    assert check.strain == vase_prediction.strain and check.model == vase_prediction.model


@pytest.mark.parametrize("dx", [-37.5, 12.25])
def test_grips_are_aligned_so_a_target_moved_along_x_gives_the_same_error(
    vase, vase_prediction, dx
):
    _, target = vase
    moved = TargetShape(target.backbone + [dx, 0.0], target.upper + [dx, 0.0], target.m)
    here, there = compare(target, vase_prediction), compare(moved, vase_prediction)
    assert there.shift_x - here.shift_x == pytest.approx(dx, abs=1e-9)
    assert here.error.score > 1.0  # a real deviation, so its place is well defined
    for key, value in here.error.as_dict().items():
        if key == "surface_max_at_mm":
            value = [value[0] + dx, *value[1:]]
        elif key == "backbone_max_at_x_mm":
            value = value + dx
        assert there.error.as_dict()[key] == pytest.approx(value, abs=1e-9), key
    np.testing.assert_allclose(
        there.predicted_apex(), here.predicted_apex() + [dx, 0.0], rtol=0, atol=1e-9
    )
    np.testing.assert_allclose(
        here.predicted_apex(), vase_prediction.front_profile() + [here.shift_x, 0.0], atol=1e-12
    )


def test_shift_puts_the_prediction_between_the_targets_grips(vase, vase_prediction):
    _, target = vase
    check = compare(target, vase_prediction)
    x = vase_prediction.boundary[:, 0]
    assert check.shift_x == pytest.approx(30.0 - 0.5 * (x.min() + x.max()), abs=1e-12)
    assert target.length == pytest.approx(60.0, rel=1e-12)
    # the vase's verification is far from exact (golden report: ~10 % of the length)
    assert 2.0 < check.error.score < 20.0


@pytest.mark.parametrize("name", ["vase", "droplet"])
def test_verify_reproduces_the_golden_reports_verification(name):
    """`kirigami design` verifies at 128 boundary segments per half (Options' default)."""
    golden = json.loads((GOLDEN / f"{name}.json").read_text())
    design = make_design(load_target(DESIGNS / f"{name}.toml"), Options(verify=False))
    mp = design.mapping
    assert golden["eps_re"] == pytest.approx(mp.eps_re, rel=1e-9)
    check = verify(
        TargetShape(mp.backbone, upper_half(mp.boundary), mp.m),
        design.precursor,
        mp.eps_re,
        boundary_samples=128,
        **SHEET,
    )
    got, want = check.as_dict(), golden["verification"]
    assert got.keys() == want.keys()
    for key, value in want.items():
        if isinstance(value, float | list):
            assert got[key] == pytest.approx(value, rel=1e-8, abs=1e-9), key
        else:
            assert got[key] == value, key
    assert got["buckled_ribbons"] == int(np.count_nonzero(check.prediction.buckled))
    assert got["ribbons"] == golden["ribbon_count"]
    assert golden["peak_bending_strain"] == pytest.approx(got["peak_bending_strain"], rel=1e-8)


def test_the_outline_error_alone_is_the_errors_and_costs_no_surface_distance(vase, vase_prediction):
    """A search tests its outline rule on ``boundary_max`` before it needs the
    surface distance: the same number as the whole comparison's, and reading it
    leaves the comparison (the surface distance) unmeasured."""
    _, shape = vase
    check = compare(shape, vase_prediction)
    outline = check.boundary_max
    assert "error" not in check.__dict__
    assert outline == check.error.boundary_max and outline > 1.0  # the vase's 7 mm


def test_closer_than_is_the_surface_distances_order_and_turns_down_without_measuring(vase):
    """The grid slide's test: exactly ``error.score < other.error.score``; a
    sheet farther at the other's worst place is turned down without its own
    surface distance, and a sheet closer is measured."""
    design, shape = vase
    eps = design.mapping.eps_re
    near = verify(shape, design.precursor, eps, boundary_samples=32, **SHEET)
    far = verify(shape, design.precursor, 0.6 * eps, boundary_samples=32, **SHEET)
    assert far.error.score > near.error.score  # the vase less stretched: farther
    fresh_far = verify(shape, design.precursor, 0.6 * eps, boundary_samples=32, **SHEET)
    assert not fresh_far.closer_than(near)
    assert "error" not in fresh_far.__dict__  # turned down by the bound alone
    fresh_near = verify(shape, design.precursor, eps, boundary_samples=32, **SHEET)
    assert far.closer_than(fresh_near) is False and near.closer_than(far) is True
    assert not fresh_near.closer_than(near)  # equal is not closer
    other = TargetShape(shape.backbone, shape.upper, shape.m)
    with pytest.raises(ValueError, match="same target"):
        compare(other, near.prediction).closer_than(near)


def test_closer_than_also_bounds_at_the_places_it_is_given(vase):
    """Where the other's worst place says nothing (the trial is close there), a
    place from ``places`` where the trial is far turns it down unmeasured;
    without it the trial is measured, and the answer is the same."""
    design, shape = vase
    eps = design.mapping.eps_re

    def check(strain):
        return verify(shape, design.precursor, strain, boundary_samples=32, **SHEET)

    near, far = check(eps), check(0.6 * eps)
    # the other as measured, but its worst place moved to the grip, where every sheet is held
    grip = (float(shape.upper[0, 0]), 0.0, 0.0)
    other = check(eps)
    other.__dict__["error"] = replace(near.error, surface_max_at=grip)
    alone = check(0.6 * eps)
    assert not alone.closer_than(other) and alone.measured
    helped = check(0.6 * eps)
    assert not helped.closer_than(other, [grip, far.error.surface_max_at])
    assert not helped.measured


def test_verify_is_predict_then_compare(vase):
    design, target = vase
    eps = design.mapping.eps_re
    check = verify(target, design.precursor, eps, model="kinematic", boundary_samples=32, **SHEET)
    pred = forward.predict(design.precursor, eps, model="kinematic", boundary_samples=32, **SHEET)
    assert check.as_dict() == compare(target, pred, design.precursor.cap_lengths).as_dict()


def test_an_unreachable_strain_is_a_design_error(vase):
    design, target = vase
    with pytest.raises(DesignError):
        verify(target, design.precursor, 5.0, model="kinematic", boundary_samples=32, **SHEET)


@pytest.mark.parametrize("model", ["kinematic", "energy"])
def test_outer_outline_is_the_boundary_centre_line_widened_by_half_the_boundary_width(model):
    pred = forward.predict(
        forward.basic_precursor("circle"), 0.3, model=model, boundary_samples=32, **SHEET
    )
    half_w = 0.5 * pred.boundary_width
    upper = outer_upper(pred)
    assert np.all(upper[:, 1] >= 0.0) and np.all(np.diff(upper[:, 0]) >= 0.0)
    centre = LinearRing(pred.boundary)
    dist = np.array([centre.distance(Point(*p)) for p in upper])
    # mitre joins sit a little farther out at the vertices of the 32-segment halves
    assert dist.min() == pytest.approx(half_w, rel=1e-3)
    assert dist.max() < 1.02 * half_w
    bx = pred.boundary[:, 0]
    assert upper[0, 0] == pytest.approx(bx.min() - half_w, rel=2e-2)
    assert upper[-1, 0] == pytest.approx(bx.max() + half_w, rel=2e-2)
    assert upper[:, 1].max() == pytest.approx(pred.boundary[:, 1].max() + half_w, rel=1e-3)
