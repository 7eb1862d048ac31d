"""The 3D model against PyElastica, a small case of ``make validate`` kept in the
default suite: the Fig. 1 circle at eps = 0.30, held by jaws as in the engine.

The engine's answer is data (tests/data/pyelastica_circle.json, written by
bench/engine_fixture.py from ``make validate-engine``), so the test needs no
engine. The bounds are the agreement the README states, with a margin: the
two 3D models, built on different assumptions (plate triangles against rods
joined at points), agree on the shape where the planar model misses it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor, predict
from kirigami_cli.mechanics.shell import ShellModel, shell_prediction

ENGINE = json.loads((Path(__file__).parent / "data" / "pyelastica_circle.json").read_text())


@pytest.fixture(scope="module")
def circle():
    precursor = basic_precursor(ENGINE["kind"])
    model = ShellModel(precursor, refinement=1, grip="jaw", **PAPER_SHEET)
    shell = shell_prediction(model, model.solve(ENGINE["strain"]))
    planar = predict(precursor, ENGINE["strain"], **PAPER_SHEET)
    return model, shell, planar


def test_the_same_ribbons_are_compared(circle):
    model, shell, _ = circle
    assert shell.ribbon_x_rest == pytest.approx(ENGINE["ribbon_x_flat_mm"], abs=1e-3)


def test_apex_heights_agree_with_the_engine_better_than_the_planar_model(circle):
    _, shell, planar = circle
    engine_z = np.array(ENGINE["apex_z_mm"])
    shell_error = np.max(np.abs(shell.apex[:, 2] - engine_z))
    planar_error = np.max(np.abs(planar.front_profile()[:, 1] - engine_z))
    assert shell_error < 1.2  # mm; measured 0.97, at the ribbon next to the left grip
    assert shell_error < 0.8 * planar_error  # planar: 1.57 mm


def test_tilts_agree_with_the_engine_where_the_planar_formula_does_not(circle):
    _, shell, planar = circle
    engine_tilt = np.array(ENGINE["tilt_deg"])
    shell_error = np.max(np.abs(np.degrees(shell.tilt) - engine_tilt))
    planar_error = np.max(np.abs(np.degrees(planar.tilt) - engine_tilt))
    assert shell_error < 12.0  # degrees; measured 10 at the outer ribbons
    assert planar_error > 2.5 * shell_error  # the planar tilt formula: 34 degrees off


def test_outline_band_and_curvature_agree_with_the_engine(circle):
    model, shell, _ = circle
    assert np.max(shell.outline[:, 1]) == pytest.approx(ENGINE["half_width_mm"], rel=0.2)
    lift = max(abs(shell.lift_min), abs(shell.lift_max))
    assert lift == pytest.approx(ENGINE["band_max_lift_mm"], abs=0.3)
    assert shell.gaussian_curvature == pytest.approx(ENGINE["gaussian_curvature_per_mm2"], rel=0.15)
