"""app/predict_run.py: `kirigami predict` without the command line.

The order of results, the table, the report, the summary and the rendered files
are checked against the forward model's own predictions and against checksums
computed here.
"""

import hashlib
import json
import math
import re
from dataclasses import replace

import numpy as np
import pytest
from conftest import DESIGNS

from kirigami_cli.app.predict_run import run_prediction
from kirigami_cli.app.sources import load_source
from kirigami_cli.defaults import KNOWN_ERROR
from kirigami_cli.design.verify import compare
from kirigami_cli.errors import InputError
from kirigami_cli.mechanics import forward
from kirigami_cli.mechanics.buckling import BucklingSequence

CIRCLE = DESIGNS / "fig1" / "circle.toml"  # 30 mm across: R = 15 mm
VASE = DESIGNS / "vase.toml"
FAST = {"boundary_samples": 32}
ASKED = [0.3, 0.1, 0.2]


def _kwargs(src, model):
    return {
        "model": model,
        "youngs_modulus": src.material.youngs_modulus,
        "poisson": src.material.poisson,
        "thickness": src.thickness,
        **FAST,
    }


@pytest.fixture(scope="module")
def sweep_run():
    return run_prediction(CIRCLE, ASKED, model="energy", **FAST)


@pytest.fixture(scope="module")
def circle_dxf(tmp_path_factory):
    """A hand-made DXF (ezdxf, mm): a 30 mm circle with slits at a 1.7 mm pitch."""
    import ezdxf

    doc = ezdxf.new("R2010")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    msp.add_circle((0.0, 0.0), 15.0)
    for x in np.arange(-11.9, 12.0, 1.7):
        half = math.sqrt(15.0**2 - x**2) - 0.75
        msp.add_line((x, -half), (x, half))
    path = tmp_path_factory.mktemp("circle-dxf") / "hand-cut.dxf"
    doc.saveas(path)
    return path


def test_results_come_in_the_order_asked_from_an_upward_sweep(sweep_run):
    assert [p.strain for p in sweep_run.predictions] == ASKED
    assert sweep_run.last.strain == ASKED[-1]
    src = sweep_run.source
    upward = forward.sweep(src.precursor, sorted(ASKED), **_kwargs(src, "energy"))
    by_strain = {p.strain: p for p in upward}
    for p in sweep_run.predictions:
        np.testing.assert_array_equal(p.state, by_strain[p.strain].state)
        # and each is the equilibrium a fresh prediction from flat finds
        fresh = forward.predict(src.precursor, p.strain, **_kwargs(src, "energy"))
        assert p.energy == pytest.approx(fresh.energy, rel=1e-5)
        np.testing.assert_array_equal(p.buckled, fresh.buckled)
    # more stretch stores more energy: the order of energies is the order of strains
    assert np.argsort([p.energy for p in sweep_run.predictions]).tolist() == [1, 2, 0]


def test_kinematic_results_equal_single_predictions():
    run = run_prediction(CIRCLE, ASKED, model="kinematic", **FAST)
    src = run.source
    for p, eps in zip(run.predictions, ASKED, strict=True):
        one = forward.predict(src.precursor, eps, **_kwargs(src, "kinematic"))
        assert p.gaussian_curvature == one.gaussian_curvature
        np.testing.assert_array_equal(p.m, one.m)


def test_table_rows_are_the_predictions(sweep_run):
    rows = sweep_run.table()
    assert len(rows) == len(ASKED)
    span = np.ptp(load_source(CIRCLE).precursor.outline[:, 0])
    assert span == pytest.approx(30.0, rel=1e-9)
    for row, p in zip(rows, sweep_run.predictions, strict=True):
        assert row["strain"] == p.strain
        assert row["gaussian_curvature_per_mm2"] == p.gaussian_curvature
        assert row["normalised_curvature"] == pytest.approx(p.gaussian_curvature * 15.0**2)
        assert row["curvature_sign"] == p.curvature_sign == 1  # a circle pops into a dome
        assert row["peak_bending_strain"] == p.peak_bending_strain
        assert row["buckled_ribbons"] == int(p.buckled.sum())
        assert row["ribbons"] == len(p.buckled)
        assert row["max_apex_height_mm"] == max(abs(z) for _, z in p.front_profile())
        assert row["energy_nmm"] == p.energy_ribbons + p.energy_boundary


def test_report_of_a_precursor_sweep(sweep_run):
    report = sweep_run.report()
    assert list(report) == [
        "name",
        "model",
        "model_known_error_pct",
        "material",
        "thickness_mm",
        "design_strain",
        "strains",
        "tilt_fallback_ribbons",
        "contacts",
        "warnings",
    ]
    assert report["contacts"] == []  # the Fig. 1 circle's ribbons stay apart
    assert report["name"] == "fig1-circle" and report["model"] == "energy"
    assert report["model_known_error_pct"] == KNOWN_ERROR["energy"]
    assert report["material"] == "PET" and report["thickness_mm"] == 0.127
    assert report["design_strain"] is None
    assert report["strains"] == sweep_run.table()
    assert report["tilt_fallback_ribbons"] == int(sweep_run.last.tilt_fallback.sum())
    assert report["warnings"] == []


def test_buckling_is_reported_with_null_for_never():
    run = run_prediction(CIRCLE, [0.05], model="kinematic", buckling=True, **FAST)
    seq = run.buckling
    b = run.report()["buckling"]
    assert b["critical_strain"] == seq.critical_strain
    assert b["ribbon_x_mm"] == seq.ribbon_x.tolist()
    assert b["onset_strain"] == seq.onset.tolist()
    assert len(b["onset_strain"]) == run.table()[0]["ribbons"]
    assert "buckling: all ribbons buckled by eps = " in run.summary()
    never = replace(
        run,
        buckling=BucklingSequence(
            ribbon_x=np.array([1.0, 2.0]),
            onset=np.array([0.01, np.nan]),
            critical_strain=float("nan"),
            strains=np.array([0.05]),
        ),
    )
    assert never.report()["buckling"] == {
        "critical_strain": None,
        "ribbon_x_mm": [1.0, 2.0],
        "onset_strain": [0.01, None],
    }
    assert "buckling: all ribbons buckled by eps = never in range" in never.summary()


def test_summary_states_the_last_prediction(sweep_run):
    lines = sweep_run.summary().splitlines()
    p, row = sweep_run.last, sweep_run.table()[-1]
    assert len(lines) == 3
    head = re.fullmatch(
        r"fig1-circle: eps = 0\.2000 \(energy model\): K = (\S+) 1/mm\^2 "
        r"\(dome, K > 0, K R\^2 = (\S+)\)",
        lines[0],
    )
    assert head, lines[0]
    assert float(head[1]) == pytest.approx(p.gaussian_curvature, rel=1e-3)
    assert float(head[2]) == pytest.approx(row["normalised_curvature"], abs=1e-3)
    body = re.fullmatch(
        r"  peak bending strain (\S+) %, (\d+)/(\d+) ribbons buckled, max apex (\S+) mm", lines[1]
    )
    assert body, lines[1]
    assert float(body[1]) == pytest.approx(100 * p.peak_bending_strain, abs=5e-3)
    assert (int(body[2]), int(body[3])) == (row["buckled_ribbons"], row["ribbons"])
    assert float(body[4]) == pytest.approx(row["max_apex_height_mm"], abs=5e-3)
    assert lines[2].startswith(f"  swept {len(ASKED)} strains ")


def test_a_target_is_compared_at_its_design_strain_only():
    at_design = run_prediction(VASE, None, **FAST)
    src = at_design.source
    assert [p.strain for p in at_design.predictions] == [src.design_strain]
    expected = compare(src.target, at_design.last, src.precursor.cap_lengths).as_dict()
    assert at_design.check.as_dict() == expected
    assert at_design.report()["shape_error_vs_target"] == expected
    assert at_design.report()["design_strain"] == src.design_strain
    last = at_design.summary().splitlines()[-1]
    score = at_design.check.error.score
    assert last.startswith("  against the target: surface ") and f"({score:.2f} %" in last
    # the design strain last in a sweep: compared there; any other last strain: not compared
    swept = run_prediction(VASE, [0.05, src.design_strain], **FAST)
    assert swept.check is not None and swept.check.strain == src.design_strain
    assert swept.check.error.score == pytest.approx(score, rel=1e-6)
    off = run_prediction(VASE, [src.design_strain, 0.05], **FAST)
    assert off.check is None and "shape_error_vs_target" not in off.report()
    assert "against the target" not in off.summary()


def test_files_are_named_for_the_source_and_the_json_lists_its_siblings(sweep_run, tmp_path):
    files = sweep_run.files(tmp_path, ("ply", "obj", "stl", "csv", "json"))
    names = [p.name for p in files]
    assert sorted(names) == sorted(
        [
            "fig1-circle-pred.ply",
            "fig1-circle-pred.obj",
            "fig1-circle-pred.stl",
            "fig1-circle-front.csv",
            "fig1-circle-top.csv",
            "fig1-circle-side.csv",
            "fig1-circle-sweep.csv",
            "fig1-circle-pred.json",
        ]
    )
    assert names[-1] == "fig1-circle-pred.json", "the report must come last"
    assert all(p.parent == tmp_path for p in files)
    *siblings, (_, text) = files.items()
    report = json.loads(text)
    listed = {}
    for path, content in siblings:
        data = content.encode("utf-8") if isinstance(content, str) else bytes(content)
        listed[path.name] = "sha256:" + hashlib.sha256(data).hexdigest()
    assert report.pop("outputs") == listed
    assert report.keys() == sweep_run.report().keys()
    assert [r["strain"] for r in report["strains"]] == ASKED
    # the sweep table: one line per strain, in the order asked, columns of table()
    sweep = files[tmp_path / "fig1-circle-sweep.csv"].splitlines()
    assert sweep[0].split(",") == list(sweep_run.table()[0])
    assert [float(line.split(",")[0]) for line in sweep[1:]] == ASKED


def test_files_follow_the_formats_asked(sweep_run, tmp_path):
    assert [p.name for p in sweep_run.files(tmp_path, ("json",))] == ["fig1-circle-pred.json"]
    single = run_prediction(CIRCLE, [0.1], model="kinematic", **FAST)
    names = {p.name for p in single.files(tmp_path, ("csv",))}
    assert names == {"fig1-circle-front.csv", "fig1-circle-top.csv", "fig1-circle-side.csv"}


@pytest.mark.parametrize(
    "thickness, expected",
    [
        (None, None),
        (0.4, r"is above the PET allowable 3 %: expect some permanent set there"),
        (1.0, r"is past the PET limit of 10 %: ribbons would crease or tear"),
    ],
)
def test_overstrain_is_warned_at_the_worst_strain(thickness, expected):
    # the worst strain is the first asked (0.3), not the last (0.1)
    run = run_prediction(CIRCLE, [0.3, 0.1], model="kinematic", thickness=thickness, **FAST)
    peak = max(p.peak_bending_strain for p in run.predictions)
    assert peak == run.predictions[0].peak_bending_strain
    if expected is None:
        assert run.warnings == () and run.report()["warnings"] == []
        return
    (warning,) = run.warnings
    assert re.search(expected, warning)
    assert warning.startswith(f"peak bending strain {100 * peak:.3g} % at eps = 0.3 (PET, ")
    assert run.report()["warnings"] == [warning]


def test_a_dxf_needs_a_strain_and_reports_its_units(circle_dxf):
    with pytest.raises(InputError, match=r"^strain: a DXF has no design strain: give one"):
        run_prediction(circle_dxf, None, **FAST)
    run = run_prediction(circle_dxf, [0.2], model="kinematic", **FAST)
    assert run.source.name == "hand-cut" and run.source.design_strain is None
    assert len(run.source.precursor.slits) == 15
    report = run.report()
    assert report["dxf_units"] == run.source.units.as_dict()
    assert report["dxf_units"]["name"] == "mm"
    assert list(report).index("dxf_units") < list(report).index("strains")
    assert "  read the DXF in mm ($INSUNITS 4)" in run.summary().splitlines()
    assert run.check is None
    assert math.isfinite(run.last.gaussian_curvature)


# ------------------------------------------------------------ multi-unit sheets

WAVE = DESIGNS / "wave.toml"


def test_a_multi_unit_sheet_carries_each_units_side_to_its_ribbons():
    src = load_source(WAVE)
    assert src.pop is not None and not src.all_up
    assert len(src.pop) == len(src.precursor.ribbons)
    # units up, down, up; the two joints left to the mechanics
    runs = [p for p in src.pop]
    assert runs.count(0) == 2
    first, second = runs.index(0), len(runs) - 1 - runs[::-1].index(0)
    assert set(runs[:first]) == {1} and set(runs[first + 1 : second]) == {-1}
    assert set(runs[second + 1 :]) == {1}


def test_the_3d_model_starts_each_ribbon_bowed_to_its_side():
    from kirigami_cli.mechanics.shell import ShellModel

    src = load_source(WAVE)
    model = ShellModel(
        src.precursor,
        youngs_modulus=src.material.youngs_modulus,
        poisson=src.material.poisson,
        thickness=src.thickness,
        pop=np.asarray(src.pop),
    )
    x = model.energy.positions(model._bumped())
    mid_z = np.array([x[line[line.size // 2], 2] for line in model.mesh.centre_lines])
    np.testing.assert_array_equal(np.sign(mid_z), np.asarray(src.pop))
    # and the imperfection load pushes the same way
    loads = np.array([model.load[3 * line[line.size // 2] + 2] for line in model.mesh.centre_lines])
    np.testing.assert_array_equal(np.sign(loads), np.asarray(src.pop))


@pytest.mark.parametrize("model", ["kinematic", "energy"])
def test_the_planar_models_refuse_a_sheet_that_sets_ribbons_down(model):
    with pytest.raises(InputError) as refused:
        run_prediction(WAVE, [0.1], model=model)
    assert str(refused.value) == (
        "model: this sheet sets ribbons to pop down or leaves them to the mechanics, and "
        f"the {model} model pops every ribbon up: use --model shell"
    )


def test_the_wave_pops_up_down_up_as_its_units_are_set():
    """The bundled wave at eps = 0.2 in the 3D model (about 15 s): every ribbon of
    a unit on its unit's side, so the three units alternate."""
    run = run_prediction(WAVE, [0.2], model="shell")
    pop = np.asarray(run.source.pop)
    apex_z = run.last.apex[:, 2]
    set_side = pop != 0
    np.testing.assert_array_equal(np.sign(apex_z[set_side]), pop[set_side])
    # each unit's apexes are millimetres from the grip plane, not a rounding hair
    assert np.min(np.abs(apex_z[set_side])) > 3.0


def test_a_multi_unit_report_gives_predict_the_units_sides(tmp_path, cli):
    """Designed, then read back from its report and cut file: the same sides."""
    assert cli("design", WAVE, "-o", tmp_path, "-q").code == 0
    from_report = load_source(tmp_path / "wave.json")
    assert from_report.pop == load_source(WAVE).pop
    with pytest.raises(InputError, match=r"^strain: a \[precursor\] sheet has no design strain"):
        run_prediction(tmp_path / "wave.json", None, model="shell")


@pytest.mark.parametrize(
    "units, message",
    [
        ("{}", r"^wave.json: units: must be a list, not dict$"),
        ('[{"pop": "sideways", "ribbons": []}]', r"^wave.json: units\[0\]: must give pop"),
        ('[{"pop": "up", "ribbons": [99]}]', r"^wave.json: units\[0\]: ribbons must be indices"),
        ('[{"pop": "up", "ribbons": [true]}]', r"^wave.json: units\[0\]: ribbons must be indices"),
    ],
)
def test_a_reports_units_are_checked_where_they_enter(tmp_path, cli, units, message):
    assert cli("design", WAVE, "-o", tmp_path, "-q").code == 0
    path = tmp_path / "wave.json"
    report = json.loads(path.read_text())
    report["units"] = json.loads(units)
    path.write_text(json.dumps(report))
    with pytest.raises(InputError, match=message):
        load_source(path)


# ------------------------------------------------------------ units stacked along Y


def _mini_face(tmp_path, pops=("up", "down", "down", "up")):
    """The bundled face at half size (about 20 s in the 3D model): four diamonds."""
    d, dp = 6.0, 6.0 + 0.5 * math.sqrt(2.0)
    units = []
    for (cx, cy), pop in zip([(-d, 0.0), (0.0, -d), (0.0, d), (d, 0.0)], pops, strict=True):
        pts = [[cx - dp, cy], [cx, cy - dp], [cx + dp, cy], [cx, cy + dp], [cx - dp, cy]]
        units.append(
            f'  {{ segments = [{{ type = "polyline", points = {pts} }}], pop = "{pop}" }},'
        )
    path = tmp_path / "mini_face.toml"
    path.write_text(
        'name = "mini_face"\nunits = "mm"\n[precursor]\narrange = "drawn"\nunits = [\n'
        + "\n".join(units)
        + '\n]\n[sheet]\nmaterial = "PET"\nthickness = 0.127\nribbon_width = 1.5\n'
        "cut_width = 0.2\nboundary_width = 1.0\nmin_slit_length = 1.5\n"
    )
    return path


def test_stacked_units_pop_to_their_set_sides_in_the_3d_model(tmp_path):
    """The face's character: the units on the stretch axis up, the two beside it
    down, every ribbon of a unit on its unit's side; flipped, the other way."""
    for pops, axis_side in ((("up", "down", "down", "up"), 1), (("down", "up", "up", "down"), -1)):
        run = run_prediction(_mini_face(tmp_path, pops), [0.15], model="shell")
        ribbons = run.source.precursor.ribbons
        unit = np.array([r.unit for r in ribbons])
        assert set(unit) == {0, 1, 2, 3}
        apex_z = run.last.apex[:, 2]
        on_axis = np.isin(unit, (0, 3))
        assert np.all(np.sign(apex_z[on_axis]) == axis_side)
        assert np.all(np.sign(apex_z[~on_axis]) == -axis_side)
        assert np.min(np.abs(apex_z)) > 0.2  # tenths of a millimetre at least: not a rounding hair
        # each unit a dome to its side, K measured from its own ribbons
        assert len(run.last.unit_curvature) == 4 and min(run.last.unit_curvature) > 0
        assert run.last.curvature_sign == 1
        # the report says which unit each ribbon row is, and where along Y
        rows = run.report()["shell"]["ribbons"]
        assert [row["unit"] for row in rows] == list(unit)
        assert [row["y_mm"] for row in rows] == pytest.approx(
            [0.5 * (r.y_start + r.y_end) for r in ribbons]
        )


@pytest.mark.parametrize("model", ["kinematic", "energy"])
def test_the_planar_models_refuse_a_sheet_of_stacked_units(tmp_path, model):
    path = _mini_face(tmp_path, ("up",) * 4)  # all up: refused for the stacking
    with pytest.raises(InputError) as refused:
        run_prediction(path, [0.1], model=model)
    assert str(refused.value) == (
        "model: this sheet stacks units along Y, each with its own slits and band, and the "
        f"{model} model has one boundary round one slit family: use --model shell"
    )
    assert run_prediction(path, [0.05], model="auto").model == "shell"


def test_a_stacked_sheets_report_reads_its_units_back_from_the_cut_file(tmp_path, cli):
    """Designed, then read back from its report and cut file: the same units, slits,
    ribbons and sides as from the .toml; the bare DXF cannot tell the units apart."""
    path = _mini_face(tmp_path)
    assert cli("design", path, "-o", tmp_path, "-q").code == 0
    want, got = load_source(path), load_source(tmp_path / "mini_face.json")
    assert got.precursor.stacked and len(got.precursor.stacked_units) == 4
    assert [s.unit for s in got.precursor.slits] == [s.unit for s in want.precursor.slits]
    for a, b in zip(got.precursor.slits, want.precursor.slits, strict=True):
        assert (a.x, a.y_start, a.y_end) == pytest.approx((b.x, b.y_start, b.y_end), abs=1e-6)
    assert [r.unit for r in got.precursor.ribbons] == [r.unit for r in want.precursor.ribbons]
    assert got.pop == want.pop
    with pytest.raises(InputError, match=r"lie on one line; a DXF is read with one slit per line"):
        load_source(tmp_path / "mini_face.dxf")


@pytest.mark.slow
def test_the_bundled_face_smiles():
    """designs/face.toml at eps = 0.15 (about 20 s): the units on the axis up, the
    two beside it down, as the paper's smiling face."""
    run = run_prediction(DESIGNS / "face.toml", [0.15], model="shell")
    unit = np.array([r.unit for r in run.source.precursor.ribbons])
    apex_z = run.last.apex[:, 2]
    on_axis = np.isin(unit, (0, 3))
    assert np.all(apex_z[on_axis] > 1.0) and np.all(apex_z[~on_axis] < -1.0)


@pytest.mark.slow
def test_the_bundled_gripper_closes_with_domed_circles():
    """designs/gripper.toml at eps = 0.3 in jaw grips (about 30 s): the circles
    domes, both folded to the same side, their far ends well below the grip plane
    (the paper's closing gripper)."""
    run = run_prediction(DESIGNS / "gripper.toml", [0.3], model="shell", grip="jaw")
    low, bridge, high = run.last.unit_curvature
    assert low > 0 and high > 0  # the circles dome
    assert bridge < 0.1 * min(low, high)  # the bridge does not (the paper's is a saddle)
    unit = np.array([r.unit for r in run.source.precursor.ribbons])
    apex_z = run.last.apex[:, 2]
    assert np.all(apex_z[unit == 1] > -0.5)
    assert np.all(apex_z[unit != 1] < 0.0)
    pos = run.last.positions
    far = [pos[pos[:, 1] > pos[:, 1].max() - 2.0], pos[pos[:, 1] < pos[:, 1].min() + 2.0]]
    assert all(np.mean(end[:, 2]) < -5.0 for end in far)


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda u: u[0].pop("outline_mm"), r"units\[0\].outline_mm: must be a list of at least"),
        (lambda u: u[1].update(outline_mm=[[0, 0], [1, 0]]), r"units\[1\].outline_mm: must be"),
        (lambda u: u.pop(), r"lies in none of the report's units"),
    ],
)
def test_a_stacked_sheets_report_with_bad_units_is_refused(tmp_path, cli, edit, message):
    path = _mini_face(tmp_path)
    assert cli("design", path, "-o", tmp_path, "-q").code == 0
    report_path = tmp_path / "mini_face.json"
    report = json.loads(report_path.read_text())
    edit(report["units"])
    report_path.write_text(json.dumps(report))
    with pytest.raises(InputError, match=message):
        load_source(report_path)
