"""app/sources.py: every input `kirigami predict` reads becomes the right Source.

A target file, a [precursor] file, a design report with its DXF (written by
``kirigami design --no-verify``) and a bare DXF; each is checked against what
made it (the affine mapping, the report's own numbers, the presets).
"""

import json
import shutil
import tomllib

import numpy as np
import pytest
from conftest import DESIGNS, DOME, run_cli

from kirigami_cli.app.sources import load_source
from kirigami_cli.design.flat_sheet import make_precursor_design
from kirigami_cli.design.inverse import affine_mapping
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.io.documents import load_document
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics.materials import PRESETS


@pytest.fixture(scope="module")
def designed(tmp_path_factory):
    """vase.json and vase.dxf as `kirigami design --no-verify` writes them."""
    out = tmp_path_factory.mktemp("vase-design")
    done = run_cli(
        "design", DESIGNS / "vase.toml", "-o", out, "--no-verify", "-q", "--format", "dxf,json"
    )
    assert done.code == 0, done.stderr
    assert sorted(p.name for p in out.iterdir()) == ["vase.dxf", "vase.json"]
    return out


@pytest.fixture
def report_copy(designed, tmp_path):
    """A private copy of the report and its DXF: (json path, dxf path, report dict)."""
    for suffix in (".json", ".dxf"):
        shutil.copy(designed / f"vase{suffix}", tmp_path / f"vase{suffix}")
    path = tmp_path / "vase.json"
    return path, tmp_path / "vase.dxf", json.loads(path.read_text())


def test_target_file_is_designed_and_keeps_its_target(write_target):
    path = write_target(DOME, "dome.toml")
    src = load_source(path)
    mp = affine_mapping(load_target(path))
    assert src.name == "dome"
    assert src.material == PRESETS["PET"] and src.thickness == 0.127
    assert src.design_strain == mp.eps_re
    np.testing.assert_array_equal(src.target.backbone, mp.backbone)
    np.testing.assert_array_equal(src.target.upper, upper_half(mp.boundary))
    assert src.target.m == mp.m
    # the precursor is the mapped outline (reoriented counter-clockwise), slit
    assert {tuple(p) for p in src.precursor.outline} == {tuple(p) for p in mp.outline}
    assert src.precursor.ribbon_width == 1.5 and len(src.precursor.slits) > 0
    assert src.units is None and src.warnings == ()


def test_target_file_takes_material_thickness_and_sheet_overrides():
    base = load_source(DESIGNS / "vase.toml")
    src = load_source(
        DESIGNS / "vase.toml",
        material="PDMS",
        thickness=0.3,
        sheet_overrides={"ribbon_width": 3.0},
    )
    assert src.material == PRESETS["PDMS"] and src.thickness == 0.3
    assert src.design_strain == base.design_strain  # the mapping does not see the sheet
    pitch = np.diff([s.x for s in src.precursor.slits])
    np.testing.assert_allclose(pitch, 3.2, rtol=1e-9)  # ribbon + 0.2 mm cut


@pytest.mark.parametrize("name", ["circle", "square", "biconcave"])
def test_precursor_file_is_laid_out_as_drawn(name):
    path = DESIGNS / "fig1" / f"{name}.toml"
    data = tomllib.loads(path.read_text())
    src = load_source(path)
    assert src.name == data["name"] == f"fig1-{name}"
    assert src.material == PRESETS[data["sheet"]["material"]]
    assert src.thickness == data["sheet"]["thickness"]
    assert src.design_strain is None and src.target is None
    expected = make_precursor_design(load_document(path)).precursor
    np.testing.assert_array_equal(src.precursor.outline, expected.outline)
    assert src.precursor.slits == expected.slits
    assert src.precursor.size[0] == pytest.approx(30.0, rel=1e-6)  # all 30 mm wide


def test_design_report_gives_material_strain_and_widths_and_its_dxf_the_geometry(report_copy):
    path, _, report = report_copy
    src = load_source(path)
    sheet = report["sheet"]
    assert src.name == report["name"] == "vase"
    assert src.design_strain == report["eps_re"]
    assert src.thickness == sheet["thickness_mm"]
    assert (src.material.name, src.material.youngs_modulus, src.material.poisson) == (
        "PET",
        sheet["youngs_modulus_mpa"],
        sheet["poisson"],
    )
    # a preset named in a report keeps its strain limits (the report gives none)
    assert src.material.allowable_strain == PRESETS["PET"].allowable_strain
    assert src.material.limit_strain == PRESETS["PET"].limit_strain
    assert src.target is None and src.units is None
    pre = src.precursor
    assert len(pre.slits) == report["slit_count"]
    assert (pre.ribbon_width, pre.cut_width, pre.boundary_width) == (
        sheet["ribbon_width_mm"],
        sheet["cut_width_mm"],
        sheet["boundary_width_mm"],
    )
    np.testing.assert_allclose(pre.bounds, sheet["bounds_mm"], atol=1e-5)
    designed = load_source(DESIGNS / "vase.toml").precursor
    np.testing.assert_allclose([s.x for s in pre.slits], [s.x for s in designed.slits], atol=1e-5)
    assert src.design_strain == pytest.approx(load_source(DESIGNS / "vase.toml").design_strain)


def test_report_whose_dxf_was_edited_is_refused(report_copy):
    path, dxf, report = report_copy
    assert report["outputs"]["vase.dxf"].startswith("sha256:")
    dxf.write_text("999\nedited by hand\n" + dxf.read_text())
    with pytest.raises(InputError, match=r"^vase\.dxf is not the cut file vase\.json was written"):
        load_source(path)


def test_report_without_checksums_is_read_with_whatever_dxf_is_beside_it(report_copy):
    """Reports written before checksums were listed have no `outputs`."""
    path, dxf, report = report_copy
    dxf.write_text("999\nedited by hand\n" + dxf.read_text())
    del report["outputs"]
    path.write_text(json.dumps(report))
    assert len(load_source(path).precursor.slits) == report["slit_count"]


def test_report_without_its_dxf_is_refused(report_copy):
    path, dxf, _ = report_copy
    dxf.unlink()
    with pytest.raises(InputError, match=r"cut file vase\.dxf is missing beside it"):
        load_source(path)


@pytest.mark.parametrize(
    "text, message",
    [
        ("[1, 2]", r"not a kirigami design report \(not a JSON object\)"),
        ('{"eps_re": 0.1}', r"not a kirigami design report \(missing 'sheet'\)"),
        ("{", r"^cannot read design report vase\.json"),
    ],
)
def test_not_a_report_is_refused(report_copy, text, message):
    path, _, _ = report_copy
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        load_source(path)


def _on_page(report: dict) -> np.ndarray:
    """The report's sheet bounds where the cut file draws them (mm)."""
    dx, dy = report["cut_files"]["offset_mm"]
    return np.array(report["sheet"]["bounds_mm"]) + [dx, dy, dx, dy]


def test_a_report_with_a_bad_page_offset_is_refused(report_copy):
    path, _, report = report_copy
    report["cut_files"]["offset_mm"] = [1.0]
    path.write_text(json.dumps(report))
    with pytest.raises(InputError, match=r"^vase\.json: cut_files\.offset_mm: must be \[dx, dy\]"):
        load_source(path)


def test_bare_dxf_gets_the_default_material_and_no_strain(report_copy):
    _, dxf, report = report_copy
    bare = dxf.with_name("cut-sheet.dxf")
    dxf.rename(bare)
    src = load_source(bare)
    assert src.name == "cut-sheet"
    assert src.material == PRESETS["PET"] and src.thickness == PRESETS["PET"].default_thickness
    assert src.design_strain is None and src.target is None
    assert src.units.name == "mm" and src.units.mm_per_unit == 1.0 and src.warnings == ()
    assert len(src.precursor.slits) == report["slit_count"]
    # a bare DXF is read where it is drawn: on the page, the report's offset away
    np.testing.assert_allclose(src.precursor.bounds, _on_page(report), atol=1e-5)
    # widths inferred from the drawing; line slits have no width, so the ribbon is the pitch
    assert src.precursor.ribbon_width == pytest.approx(1.7, rel=1e-9)
    assert src.precursor.boundary_width == pytest.approx(1.5, rel=1e-6)

    pdms = load_source(bare, material="PDMS")
    assert pdms.material == PRESETS["PDMS"] and pdms.thickness == PRESETS["PDMS"].default_thickness
    assert load_source(bare, material="pet", thickness=0.2).thickness == 0.2
    with pytest.raises(InputError, match=r"^material: unknown material 'steel'"):
        load_source(bare, material="steel")


def test_bare_dxf_in_other_units_is_scaled(report_copy):
    _, dxf, report = report_copy
    src = load_source(dxf, dxf_units="cm")
    assert src.units.name == "cm" and src.units.given is not None
    np.testing.assert_allclose(src.precursor.bounds, 10.0 * _on_page(report), atol=1e-4)


def test_other_file_types_are_refused(tmp_path):
    path = tmp_path / "shape.stl"
    path.write_text("solid x\nendsolid x\n")
    with pytest.raises(InputError, match=r"^cannot analyse 'shape\.stl': give a target"):
        load_source(path)


# ------------------------------------------- predict reads every file design writes

FABRICATION = {
    "grip tabs": ["--grip-tabs", "15"],
    "reference square": ["--reference-square", "10"],
    "slots": ["--slit-style", "slot"],
    "rounded slots": ["--slit-style", "slot", "--rounded-ends"],
    "kerf": ["--kerf", "0.1"],
}
COMBINATIONS = [
    (),
    *((k,) for k in FABRICATION),
    ("grip tabs", "reference square"),
    ("grip tabs", "rounded slots", "kerf"),
    ("reference square", "slots", "kerf"),
    tuple(k for k in FABRICATION if k != "slots"),
]


@pytest.fixture(scope="module")
def droplet_slits():
    return [s.x for s in load_source(DESIGNS / "droplet.toml").precursor.slits]


@pytest.mark.parametrize("combination", COMBINATIONS, ids=lambda c: "+".join(c) or "plain")
def test_predict_reads_the_cut_file_of_every_fabrication_option(
    tmp_path, combination, droplet_slits
):
    args = [a for k in combination for a in FABRICATION[k]]
    done = run_cli("design", DESIGNS / "droplet.toml", *args, "--no-verify", "-o", tmp_path, "-q")
    assert done.code == 0, done.stderr
    report = json.loads((tmp_path / "droplet.json").read_text())
    # through its report: the designed sheet, in the report's coordinates
    src = load_source(tmp_path / "droplet.json")
    assert len(src.precursor.slits) == report["slit_count"]
    np.testing.assert_allclose([s.x for s in src.precursor.slits], droplet_slits, atol=1e-5)
    x0, _, x1, _ = src.precursor.bounds
    assert (x0, x1) == pytest.approx(
        (report["sheet"]["bounds_mm"][0], report["sheet"]["bounds_mm"][2]), abs=1e-5
    )
    # as a bare DXF: the same slits where the file draws them, what is no slit named
    bare = load_source(tmp_path / "droplet.dxf")
    dx = report["cut_files"]["offset_mm"][0]
    np.testing.assert_allclose(
        [s.x for s in bare.precursor.slits], np.add(droplet_slits, dx), atol=1e-5
    )
    ignored = [w for w in bare.warnings if w.startswith("ignored ")]
    expect = 0
    if "reference square" in combination:
        expect += 1
        assert any(w.endswith("lies apart from the sheet (no slit)") for w in ignored)
    if "grip tabs" in combination:
        expect += 2  # one pin hole per tab
        assert sum(w.endswith("beyond every slit (no slit)") for w in ignored) == 2
    assert len(ignored) == expect


def test_a_hole_among_the_slits_is_still_refused(tmp_path):
    """Only holes beyond every slit are passed over: one among them is a shape the
    models do not know."""
    import ezdxf

    doc = ezdxf.new("R2000")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (40, 0), (40, 20), (0, 20)], close=True)
    for x in (10.0, 12.0, 28.0, 30.0):
        msp.add_line((x, 3), (x, 17))
    msp.add_circle((20, 10), 2.0)
    path = tmp_path / "holed.dxf"
    doc.saveas(path)
    with pytest.raises(InputError, match=r"is a closed shape inside the sheet that is not a thin"):
        load_source(path)
