"""The bundled Fig. 1 sheets (designs/fig1/*.toml) are the basic precursors the
forward-model tests check, so `kirigami predict` on them reproduces the paper's signs."""

import numpy as np
import pytest
from conftest import DESIGNS
from shapely.geometry import Polygon

from kirigami_cli.design.flat_sheet import make_precursor_design
from kirigami_cli.design.target import PrecursorSpec
from kirigami_cli.io.documents import load_document
from kirigami_cli.mechanics import forward


@pytest.mark.parametrize("kind", ["circle", "square", "biconcave"])
def test_fig1_file_gives_the_tested_basic_precursor(kind):
    spec = load_document(DESIGNS / "fig1" / f"{kind}.toml")
    assert isinstance(spec, PrecursorSpec)
    ours = make_precursor_design(spec).precursor
    ref = forward.basic_precursor(kind)
    # same sheet (outlines agree to the sampling of their arcs) ...
    a, b = Polygon(ours.outline), Polygon(ref.outline)
    assert a.symmetric_difference(b).area < 2e-3 * b.area
    # ... and the same cuts
    assert len(ours.slits) == len(ref.slits)
    np.testing.assert_allclose([s.x for s in ours.slits], [s.x for s in ref.slits], atol=1e-9)
    np.testing.assert_allclose(
        [s.length for s in ours.slits], [s.length for s in ref.slits], rtol=2e-3
    )
    assert (ours.ribbon_width, ours.cut_width, ours.boundary_width) == tuple(
        forward.BASIC_SHEET[kind][k] for k in ("ribbon_width", "cut_width", "boundary_width")
    )


@pytest.mark.parametrize("kind, strain, sign", [("square", 0.65, 0), ("biconcave", 1.47, -1)])
def test_fig1_file_predicts_the_papers_curvature_sign(kind, strain, sign):
    spec = load_document(DESIGNS / "fig1" / f"{kind}.toml")
    pre = make_precursor_design(spec).precursor
    pred = forward.predict(pre, strain, **forward.PAPER_SHEET)
    assert pred.curvature_sign == sign
