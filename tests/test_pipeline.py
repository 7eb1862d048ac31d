"""design/pipeline.py (make_design): method selection, options, reports, flat precursors.

``auto`` is checked against the methods run one by one on the same target; the
report against the mapping, the layout and the closed-form elastica. The
``optimize`` method runs on a small budget here (tests/test_refine.py checks it).
"""

import math

import numpy as np
import pytest
from conftest import DESIGNS, DOME
from scipy.special import ellipk
from shapely.geometry import Point, Polygon

from kirigami_cli.design import pipeline
from kirigami_cli.design import refine as refine_module
from kirigami_cli.design.flat_sheet import make_precursor_design
from kirigami_cli.design.inverse import affine_mapping
from kirigami_cli.design.pipeline import (
    Options,
    make_design,
    ribbon_width_for_count,
)
from kirigami_cli.errors import DesignError, InputError, MethodRefused
from kirigami_cli.geometry import contact as contact_module
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.io.documents import load_document
from kirigami_cli.io.target_file import load_target

SAMPLES = 32
VASE = DESIGNS / "vase.toml"
DROPLET = DESIGNS / "droplet.toml"

RHOMBUS = """
name = "rhombus"
units = "mm"
[precursor]
segments = [{ type = "polyline", points = [[-20.0, 0.0], [0.0, 5.0], [20.0, 0.0]] }]
[sheet]
thickness = 0.127
ribbon_width = 1.5
cut_width = 0.2
boundary_width = 0.75
"""


@pytest.fixture
def small_optimize(monkeypatch):
    """`optimize` with 2 correction nodes and 8 forward solves (about 0.2 s)."""
    real = refine_module.refine

    def small(*args, **kwargs):
        kwargs.update(nodes=2, max_evaluations=8)
        return real(*args, **kwargs)

    monkeypatch.setattr(refine_module, "refine", small)
    if hasattr(pipeline, "refine"):  # in case the pipeline imports it at module level
        monkeypatch.setattr(pipeline, "refine", small)


def _opts(**kw):
    return Options(boundary_samples=SAMPLES, **kw)


def _score(path, method, **kw):
    return make_design(load_target(path), _opts(method=method, **kw)).verification.error.score


def test_defaults_are_the_verified_affine_map():
    opts = Options()
    assert (opts.method, opts.verify) == ("affine", True)
    target = load_target(VASE)
    design = make_design(target)  # options=None: the defaults
    mp = affine_mapping(target)
    assert design.mapping.method == design.report["method"] == "affine"
    assert (design.mapping.eps_re, design.mapping.eta_x) == (mp.eps_re, mp.eta_x)
    assert design.verification is not None
    assert design.report["verification"] == design.verification.as_dict()
    assert design.verification.strain == mp.eps_re
    assert "methods_tried" not in design.report
    assert design.notes == () and design.report["notes"] == []


def test_report_agrees_with_the_mapping_the_layout_and_the_prediction():
    design = make_design(load_target(VASE), _opts())
    r, mp, pre = design.report, design.mapping, design.precursor
    assert r["eps_re"] == mp.eps_re and r["eta_y"] == mp.eta_y and r["m"] == mp.m
    assert r["chord_ratio"] == pytest.approx(1.0 / mp.eta_y, rel=1e-15)
    # stretched by eps_re the grips are as far apart as the target is long (60 mm)
    assert r["grip_distance_mm"]["flat"] == pytest.approx(np.ptp(pre.outline[:, 0]), rel=1e-15)
    assert r["grip_distance_mm"]["stretched"] == pytest.approx(60.0, rel=1e-12)
    assert r["slit_count"] == len(pre.slits)
    assert r["ribbon_count"] == len(pre.ribbons)
    assert r["ribbon_lengths_mm"] == [rb.length for rb in pre.ribbons]
    assert r["peak_bending_strain_source"] == "from the verified prediction"
    pred = design.verification.prediction
    assert r["peak_bending_strain"] == pytest.approx(pred.peak_bending_strain, rel=1e-12)


def test_unverified_report_estimates_the_peak_strain_with_the_shared_m():
    """Closed form: the pinned elastica's peak curvature is 4 k K(m) / l, at its apex."""
    design = make_design(load_target(VASE), _opts(verify=False))
    assert design.verification is None and design.report["verification"] is None
    r = design.report
    assert r["peak_bending_strain_source"] == "estimated with the shared m"
    m, t = design.mapping.m, 0.127
    lengths = np.array([rb.length for rb in design.precursor.ribbons])
    strain = 0.5 * t * 4.0 * math.sqrt(m) * ellipk(m) / lengths
    assert r["peak_bending_strain"] == pytest.approx(strain.max(), rel=1e-9)
    assert r["peak_bending_strain_ribbon"] == int(np.argmin(lengths))  # the shortest ribbon


def test_unknown_method_is_an_input_error_listing_the_methods():
    with pytest.raises(InputError) as exc:
        make_design(load_target(VASE), Options(method="best"))
    assert exc.value.message == "unknown method 'best' (use affine, local, optimize, auto)"
    assert exc.value.field is not None


def test_auto_stops_at_affine_when_it_is_good_enough():
    design = make_design(load_target(VASE), _opts(method="auto", tolerance=50.0))
    score = design.verification.error.score
    assert design.mapping.method == "affine"
    assert design.report["methods_tried"] == [
        {
            "method": "affine",
            "surface_max_percent": score,
            "backbone_max_percent": design.verification.error.backbone_score,
        }
    ]
    assert design.notes == (
        f"auto picked affine: surface distance {score:.2f} % <= tolerance 50 %",
    )


def test_auto_records_refusals_and_warns_when_no_method_meets_the_tolerance(small_optimize):
    target = load_target(DROPLET)
    # auto verifies every method, whatever Options.verify says
    design = make_design(target, _opts(method="auto", tolerance=0.0, verify=False))
    tried = design.report["methods_tried"]
    assert [t["method"] for t in tried] == ["affine", "local", "optimize"]
    assert tried[1]["refused"].startswith("local isometry infeasible for x = 7.9")
    with pytest.raises(DesignError) as refused:
        make_design(target, _opts(method="local"))
    assert tried[1]["refused"] == str(refused.value)
    scores = {t["method"]: t["surface_max_percent"] for t in tried if "refused" not in t}
    best = min(scores, key=scores.get)
    assert design.mapping.method == best
    assert design.verification.error.score == scores[best]
    assert scores["affine"] == pytest.approx(_score(DROPLET, "affine"), rel=1e-12)
    note = (
        f"auto picked {best}: no method met the tolerance 0 %; "
        f"this one came closest ({scores[best]:.2f} %)"
    )
    assert design.notes[-1] == note
    assert design.warnings[-1] == note and design.report["warnings"][-1] == note


def test_auto_refuses_when_even_the_closest_method_misses_by_more_than_max_error(small_optimize):
    with pytest.raises(
        DesignError, match=r"^the (affine|optimize) design does not make the target"
    ):
        make_design(load_target(DROPLET), _opts(method="auto", tolerance=0.0, max_error=1.0))


def _refuse_contact_for(methods, monkeypatch):
    """Make the contact check refuse the designs of ``methods``, as the 3D model
    does when it finds their ribbons touching."""
    real = pipeline.refuse_contact

    def refuse(check, precursor, thickness, method):
        if method in methods:
            raise MethodRefused(f"the {method} design cannot be made: ribbons 3 and 4 touch")
        return real(check, precursor, thickness, method)

    monkeypatch.setattr(pipeline, "refuse_contact", refuse)


def test_auto_moves_on_when_the_pick_is_refused_for_touching_ribbons(monkeypatch, small_optimize):
    """Affine meets the tolerance, but its ribbons touch: auto records the refusal
    and finishes the next method's design instead of refusing the target."""
    _refuse_contact_for({"affine"}, monkeypatch)
    design = make_design(load_target(VASE), _opts(method="auto", tolerance=50.0))
    tried = design.report["methods_tried"]
    assert tried[0]["method"] == "affine"
    assert tried[0]["refused"] == "the affine design cannot be made: ribbons 3 and 4 touch"
    assert design.mapping.method in {"local", "optimize"}
    assert tried[-1]["method"] == design.mapping.method and "refused" not in tried[-1]


def test_auto_falls_back_to_the_next_closest_when_the_closest_touches(monkeypatch, small_optimize):
    target = load_target(DROPLET)
    closest = make_design(target, _opts(method="auto", tolerance=0.0)).mapping.method
    _refuse_contact_for({closest}, monkeypatch)
    design = make_design(target, _opts(method="auto", tolerance=0.0))
    assert design.mapping.method not in {closest, "local"}  # local is refused: infeasible
    assert design.notes[-1].startswith(
        f"auto picked {design.mapping.method}: no method met the tolerance 0 %"
    )
    entry = [t for t in design.report["methods_tried"] if t["method"] == closest]
    assert entry[0]["refused"].startswith(f"the {closest} design cannot be made")


def test_auto_with_every_design_touching_names_the_last_refusal(monkeypatch, small_optimize):
    _refuse_contact_for({"affine", "optimize"}, monkeypatch)
    with pytest.raises(DesignError) as refused:
        make_design(load_target(DROPLET), _opts(method="auto", tolerance=0.0))
    assert str(refused.value) == (
        "no inverse method works for this target: "
        "the optimize design cannot be made: ribbons 3 and 4 touch"
    )


def test_auto_with_every_method_refused_says_why(write_target):
    spike = DOME.replace(
        '[{ type = "arc", center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, end_angle = 36.86989764584402 }]',
        '[{ type = "polyline", points = [[0, 0], [2, 20], [4, 0]] }]',
    )
    with pytest.raises(
        DesignError, match=r"^no inverse method works for this target: no eta_x exists"
    ):
        make_design(load_target(write_target(spike)), _opts(method="auto"))


CONE_WITH_CAP = """
units = "mm"
[backbone]
segments = [
  { type = "line", start = [-40.0, 0.0], end = [0.0, 15.0] },
  { type = "line", start = [0.0, 15.0], end = [0.0, 0.0] },
]
[geodesic]
apex_to_chord = 0.5
[sheet]
ribbon_width = 1.5
cut_width = 0.2
boundary_width = 1.5
"""


@pytest.mark.parametrize("method", ["affine", "optimize", "auto"])
def test_a_target_closed_by_a_flat_cap_is_refused_as_impossible(write_target, method):
    """A cone closed by a wall across X: no ribbon can make the wall, whichever
    method, and the message says so (not that the slits should slide)."""
    with pytest.raises(DesignError) as refused:
        make_design(load_target(write_target(CONE_WITH_CAP)), _opts(method=method))
    assert refused.value.field == "backbone"
    assert str(refused.value) == (
        "backbone: the target ends in a flat cap at x = 0 mm: the backbone drops 15 mm "
        "(from z = 15 to 0 mm) within 0.4 mm of its end, and a wall across the stretch "
        "axis cannot be made of ribbons, which arch across Y; end the shape round (an "
        "arc) or open (the backbone stopping at its height, a grip edge)"
    )


def test_the_same_cone_left_open_is_not_a_cap(write_target):
    """Without the wall the cone ends open at its height (a grip edge, as the vase's
    mouth): no cap refusal, whatever else the design's check finds."""
    open_cone = CONE_WITH_CAP.replace(
        '  { type = "line", start = [0.0, 15.0], end = [0.0, 0.0] },\n', ""
    )
    assert open_cone != CONE_WITH_CAP
    backbone = load_target(write_target(open_cone)).backbone
    assert _end_drop(backbone, 0.0) < 0.05  # it ends at its full height, not dropping
    assert pipeline.refuse_flat_cap(backbone) is None
    try:
        make_design(load_target(write_target(open_cone)), _opts())
        message = ""
    except DesignError as exc:
        message = str(exc)
    assert "flat cap" not in message


def _end_drop(backbone, end_x):
    """Share of the height the backbone drops within the cap window of ``end_x``."""
    from kirigami_cli.tolerances import CAP_WINDOW

    x, z = backbone[:, 0], backbone[:, 1]
    near = np.abs(x - end_x) <= CAP_WINDOW * np.ptp(x)
    return np.ptp(z[near]) / z.max()


def test_round_and_open_ends_are_not_caps():
    """The droplet's round end drops 31 % of its height within the cap window, the
    vase's open ends 3 %: neither is a cap (the limit is CAP_DROP, 50 %)."""
    from kirigami_cli.tolerances import CAP_DROP

    drops = {}
    for path in (DROPLET, VASE):
        backbone = load_target(path).backbone
        pipeline.refuse_flat_cap(backbone)  # not refused
        drops[path.stem] = [_end_drop(backbone, e) for e in (backbone[0, 0], backbone[-1, 0])]
    assert max(drops["droplet"]) == pytest.approx(0.31, abs=0.01)
    assert max(drops["vase"]) == pytest.approx(0.03, abs=0.01)
    assert max(max(d) for d in drops.values()) < CAP_DROP


@pytest.mark.parametrize("share, refused", [(0.45, False), (0.55, True)])
def test_the_cap_limit_is_half_the_height_within_the_window(share, refused):
    """A ramp 10 mm high over 100 mm that drops ``share`` of its height in its last
    0.5 mm (inside the 1 mm window): refused exactly above CAP_DROP."""
    x = np.concatenate([np.linspace(0.0, 99.5, 200), [100.0]])
    z = np.concatenate([np.linspace(0.0, 10.0, 200), [10.0 * (1.0 - share)]])
    backbone = np.column_stack([x, z])
    if refused:
        with pytest.raises(
            DesignError, match=r"^backbone: the target ends in a flat cap at x = 100"
        ):
            pipeline.refuse_flat_cap(backbone)
    else:
        assert pipeline.refuse_flat_cap(backbone) is None


def test_optimize_always_runs_the_forward_model(small_optimize):
    design = make_design(load_target(DROPLET), _opts(method="optimize", verify=False))
    assert design.verification is not None
    assert design.report["verification"] == design.verification.as_dict()
    assert design.notes[0].startswith(("refined in ", "searched "))
    # it never returns worse than the affine map it starts from
    assert design.verification.error.score <= _score(DROPLET, "affine")


def test_max_error_refuses_a_design_its_own_prediction_misses():
    score = _score(VASE, "affine")
    ok = make_design(load_target(VASE), _opts(max_error=score * 1.001))
    assert ok.verification.error.score == score
    with pytest.raises(DesignError, match=r"^the affine design does not make the target"):
        make_design(load_target(VASE), _opts(max_error=score * 0.999))


def test_precursor_file_is_laid_out_without_a_target(write_target):
    spec = load_document(write_target(RHOMBUS))
    design = make_precursor_design(spec)
    r, pre = design.report, design.precursor
    assert design.mapping is None and design.verification is None
    assert r["kind"] == "precursor" and r["name"] == "rhombus"
    assert "eps_re" not in r and "method" not in r
    assert r["slit_count"] == len(pre.slits) and r["ribbon_count"] == len(pre.ribbons)
    assert r["sheet"]["width_mm"] == pytest.approx(40.0)
    assert r["sheet"]["height_mm"] == pytest.approx(10.0)
    assert r["warnings"] == []
    # the outline is the file's, mirrored: a rhombus of area 40 * 10 / 2
    assert Polygon(pre.outline).area == pytest.approx(200.0)
    # slit ends stop one boundary width inside the outline
    ring = Polygon(pre.outline).exterior
    for s in pre.slits:
        for y in (s.y_start, s.y_end):
            assert ring.distance(Point(s.x, y)) == pytest.approx(0.75, rel=1e-6)
    # without min_slit_length, slits shorter than 4 ribbon widths are not cut, as in a
    # target file (docs/target-format.md); the rhombus's tips have slits of 1.65..5.9 mm
    lengths = np.array([s.length for s in pre.slits])
    assert lengths.min() >= 4 * 1.5
    four_widths = make_precursor_design(
        load_document(write_target(RHOMBUS + "min_slit_length = 6.0\n", "r6.toml"))
    )
    assert four_widths.precursor.slits == pre.slits
    one_width = make_precursor_design(
        load_document(write_target(RHOMBUS + "min_slit_length = 1.5\n", "r1.toml"))
    )
    short = [s.length for s in one_width.precursor.slits]
    assert min(short) >= 1.5 and sum(1 for v in short if v < 6.0) >= 4


def test_graded_ends_reach_the_report_and_the_precursor_files_layout(write_target):
    uniform = make_precursor_design(load_document(write_target(RHOMBUS, "u.toml")))
    graded = make_precursor_design(
        load_document(write_target(RHOMBUS + "end_ribbon_width = 0.6\n", "g.toml"))
    )
    widths = graded.report["ribbon_widths_mm"]
    assert widths == [r.width for r in graded.precursor.ribbons]
    assert min(widths) < 1.5 - 1e-9
    np.testing.assert_allclose(uniform.report["ribbon_widths_mm"], 1.5, rtol=1e-12)
    assert len(graded.precursor.ribbons) > len(uniform.precursor.ribbons)
    assert max(graded.precursor.cap_lengths) < max(uniform.precursor.cap_lengths)


def test_an_end_ribbon_wider_than_the_counted_ribbons_is_refused(write_target):
    text = DESIGNS.joinpath("fig1", "square.toml").read_text()
    text = text.replace("ribbon_width = 1.5", "ribbon_count = 12\nend_ribbon_width = 20")
    with pytest.raises(
        InputError, match=r"^sheet.end_ribbon_width: 20 mm is wider than the ribbons"
    ):
        make_precursor_design(load_document(write_target(text)))


@pytest.mark.parametrize("count", [5, 12])
def test_ribbon_count_lays_exactly_that_many_ribbons(write_target, count):
    text = DESIGNS.joinpath("fig1", "square.toml").read_text()
    text = text.replace("ribbon_width = 1.5", f"ribbon_count = {count}")
    design = make_precursor_design(load_document(write_target(text)))
    assert len(design.precursor.ribbons) == count
    # (count + 2) pitches span the inner region plus one cut: (30 - 2 * 0.75 + 0.2) / (count + 2)
    pitch = (30.0 - 2 * 0.75 + 0.2) / (count + 2)
    assert design.precursor.ribbon_width == pytest.approx(pitch - 0.2, rel=1e-6)


def test_too_many_ribbons_do_not_fit():
    square = np.array([(-15.0, -15.0), (15.0, -15.0), (15.0, 15.0), (-15.0, 15.0)])
    assert ribbon_width_for_count(square, 10, 0.2, 0.75) == pytest.approx(28.7 / 12 - 0.2)
    with pytest.raises(DesignError, match=r"^200 ribbons do not fit: with 0\.2 mm cuts"):
        ribbon_width_for_count(square, 200, 0.2, 0.75)


def test_a_design_far_outside_the_mappings_validity_is_warned(write_target):
    from types import SimpleNamespace

    from kirigami_cli.design.refusals import outside_validity

    sheet = make_design(load_target(DROPLET), _opts())
    assert outside_validity(sheet.mapping, sheet.precursor) == []
    few = build_precursor(
        np.array([[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]]),
        ribbon_width=2.0,
        cut_width=0.2,
        boundary_width=1.0,
    )
    lines = outside_validity(SimpleNamespace(eps_re=3.08), few)
    assert lines[0].startswith("eps_re = 3.08 (308 % stretch) is beyond the 1.5 ")
    assert len(few.ribbons) == 1
    assert lines[1].startswith("only 1 ribbon: too few to approximate")


def test_the_readmes_short_example_designs_cleanly(write_target):
    """The target the README shows "in short" is a sensible one: no warning."""
    import re

    readme = (DESIGNS.parent / "README.md").read_text(encoding="utf-8")
    block = re.search(r"In short[^`]*```toml\n(.*?)```", readme, re.S).group(1)
    design = make_design(load_target(write_target(block)), _opts())
    assert design.warnings == ()
    assert design.mapping.eps_re == pytest.approx(0.268, abs=5e-4)
    assert len(design.precursor.ribbons) == 14


def test_auto_solves_no_sheet_twice_in_the_correcting_model(monkeypatch, small_optimize):
    """Optimize starts from the affine sheet, which auto has already verified with
    the correcting model: that check is reused, so no sheet is solved twice (a
    stand-in, the energy model at 0.9 eps, takes the 3D model's place)."""
    from kirigami_cli.design import verify as verify_module

    real = verify_module.verify
    solves = []

    def stand_in(shape, precursor, eps, model="energy", grip=None, grip_size=None, **kw):
        if model != "shell":
            return real(shape, precursor, eps, model=model, grip=grip, grip_size=grip_size, **kw)
        solves.append(pipeline._sheet_key(precursor, eps))
        return real(shape, precursor, 0.9 * eps, **kw)

    monkeypatch.setattr(verify_module, "verify", stand_in)
    # the stand-in's planar ribbons touch where the 3D model's would not: no refusals
    monkeypatch.setattr(contact_module, "sheet_contacts", lambda *args: [])
    target = load_target(DROPLET)
    design = make_design(target, _opts(method="auto", tolerance=0.01, verify_model="shell"))
    tried = [t["method"] for t in design.report["methods_tried"]]
    assert tried == ["affine", "local", "optimize"]
    mp = affine_mapping(target)
    start = pipeline._builder(target, mp.outline)(mp.outline)
    assert solves.count(pipeline._sheet_key(start, mp.eps_re)) == 1 and len(solves) >= 3
    assert len(set(solves)) == len(solves)


def test_auto_solves_and_measures_the_affine_start_once_in_the_energy_model(
    monkeypatch, small_optimize
):
    """In the energy model optimize's search starts from the very sheet and strain
    that auto's affine check has solved and measured: it takes that check (and the
    target's surface samples) instead of solving and measuring them again, and
    the design is the one optimize makes alone."""
    from kirigami_cli.design import verify as verify_module
    from kirigami_cli.mechanics import forward as forward_module

    real_predict = forward_module.predict
    real_mesh = verify_module.target_surface_mesh
    solves, target_meshes = [], []

    def counted_predict(precursor, strain, **kw):
        solves.append(pipeline._sheet_key(precursor, strain))
        return real_predict(precursor, strain, **kw)

    def counted_mesh(*args, **kw):
        target_meshes.append(1)
        return real_mesh(*args, **kw)

    monkeypatch.setattr(forward_module, "predict", counted_predict)
    monkeypatch.setattr(verify_module, "target_surface_mesh", counted_mesh)
    target = load_target(DROPLET)
    design = make_design(target, _opts(method="auto", tolerance=0.01))
    assert [t["method"] for t in design.report["methods_tried"]] == [
        "affine",
        "local",
        "optimize",
    ]
    mp = affine_mapping(target)
    start = pipeline._builder(target, mp.outline)(mp.outline)
    # the start solved once (by affine's check), the optimizer's trials after it
    assert solves.count(pipeline._sheet_key(start, mp.eps_re)) == 1 and len(solves) > 3
    assert len(target_meshes) == 1
    alone = make_design(target, _opts(method="optimize"))
    assert design.mapping.method == "optimize"
    assert np.array_equal(design.precursor.outline, alone.precursor.outline)
    assert design.mapping.eps_re == alone.mapping.eps_re
    assert design.report["notes"][:-1] == alone.report["notes"]


def test_the_stations_and_polish_options_reach_the_optimizer(monkeypatch):
    seen = {}
    real = refine_module.refine

    def recording(*args, **kwargs):
        seen.update(kwargs)
        return real(*args, **{**kwargs, "max_evaluations": 8})

    monkeypatch.setattr(refine_module, "refine", recording)
    target = load_target(DESIGNS / "droplet.toml")
    make_design(target, _opts(method="optimize", stations=3, polish=2))
    assert (seen["nodes"], seen["polish"]) == (3, 2)
    make_design(target, _opts(method="optimize"))
    assert seen["nodes"] == refine_module.OPTIMIZE_STATIONS == 6
    assert seen["polish"] == 0


def test_the_3d_correction_is_told_which_sheets_the_3d_model_would_refuse(monkeypatch):
    seen = {}

    class Stop(Exception):
        pass

    def recording(*args, **kwargs):
        seen.update(kwargs)
        raise Stop

    monkeypatch.setattr(refine_module, "refine", recording)
    target = load_target(DESIGNS / "droplet.toml")
    with pytest.raises(Stop):
        make_design(target, _opts(method="optimize"))
    assert seen["admissible"] is None and seen["correct_with"] is None
    with pytest.raises(Stop):
        make_design(target, _opts(method="optimize", verify_model="shell"))
    assert callable(seen["admissible"]) and callable(seen["correct_with"])
