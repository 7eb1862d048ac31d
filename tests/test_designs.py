"""The bundled designs end to end: files read back by other readers agree with the report.

Golden files (tests/golden/*.json) pin the reports of the bundled designs; refresh
them deliberately with ``python tests/test_designs.py --update`` after a change that
is meant to alter the designs.
"""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import ezdxf
import numpy as np
import pytest
from conftest import DESIGNS, run_cli
from ezdxf import bbox
from shapely.geometry import LineString, Polygon

from kirigami_cli.defaults import SVG_MARGIN
from kirigami_cli.io.export import checksums

GOLDEN = Path(__file__).parent / "golden"
NAMES = ["droplet", "vase"]
SVG_NS = "{http://www.w3.org/2000/svg}"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The bundled designs as `kirigami design NAME.toml -q` writes them (in-process)."""
    out = tmp_path_factory.mktemp("designs")
    for name in NAMES:
        done = run_cli("design", DESIGNS / f"{name}.toml", "-o", out, "-q")
        assert done.code == 0, done.stderr
    return out


@pytest.mark.parametrize("name", NAMES)
def test_dxf_reads_back_in_mm_with_a_closed_outline_and_the_reported_slits(built, name):
    report = json.loads((built / f"{name}.json").read_text())
    doc = ezdxf.readfile(built / f"{name}.dxf")
    assert doc.dxfversion == "AC1015"
    assert doc.header["$INSUNITS"] == 4 and doc.header["$MEASUREMENT"] == 1
    msp = doc.modelspace()
    outer = [e for e in msp if e.dxf.layer == "CUT_OUTER"]
    assert len(outer) == 1 and outer[0].dxftype() == "LWPOLYLINE" and outer[0].closed
    slits = [e for e in msp if e.dxf.layer == "CUT_INNER"]
    assert len(slits) == report["slit_count"]
    order = [e.dxf.layer for e in msp if e.dxf.layer in ("CUT_INNER", "CUT_OUTER")]
    assert order.index("CUT_OUTER") == len(order) - 1, "slits must be cut before the outline"
    box = bbox.extents(outer)
    dx, dy = report["cut_files"]["offset_mm"]
    np.testing.assert_allclose(
        [box.extmin.x, box.extmin.y, box.extmax.x, box.extmax.y],
        np.array(report["sheet"]["bounds_mm"]) + [dx, dy, dx, dy],
        atol=1e-5,
    )
    # the drawing starts at the margin in the positive quadrant, as laser software expects
    whole = bbox.extents(msp)
    assert (whole.extmin.x, whole.extmin.y) == pytest.approx((SVG_MARGIN, SVG_MARGIN), abs=1e-6)
    assert doc.header["$EXTMIN"][:2] == pytest.approx((SVG_MARGIN, SVG_MARGIN), abs=1e-6)
    assert report["cut_files"]["grip_axis_mm"]["y"] == dy
    assert box.size.x == pytest.approx(report["sheet"]["width_mm"], abs=1e-5)
    outline = Polygon([(p[0], p[1]) for p in outer[0].get_points("xy")])
    assert outline.is_valid
    width = report["sheet"]["boundary_width_mm"]
    for e in slits:
        line = LineString([(e.dxf.start.x, e.dxf.start.y), (e.dxf.end.x, e.dxf.end.y)])
        assert outline.contains(line)
        assert outline.exterior.distance(line) == pytest.approx(width, abs=5e-3)
    auditor = doc.audit()
    assert not auditor.has_errors and not auditor.has_fixes


@pytest.mark.parametrize("name", NAMES)
def test_svg_reads_back_in_mm_with_matching_viewbox_and_slit_count(built, name):
    report = json.loads((built / f"{name}.json").read_text())
    root = ET.parse(built / f"{name}.svg").getroot()
    w, h = root.get("width"), root.get("height")
    assert w.endswith("mm") and h.endswith("mm")
    vb = [float(v) for v in root.get("viewBox").split()]
    assert vb[2] == pytest.approx(float(w[:-2])) and vb[3] == pytest.approx(float(h[:-2]))
    groups = {g.get("id"): g for g in root.iter(f"{SVG_NS}g")}
    assert list(groups)[:2] == ["CUT_INNER", "CUT_OUTER"]
    inner = list(groups["CUT_INNER"])
    assert len(inner) == report["slit_count"]
    for el in root.iter():
        if el.tag in (f"{SVG_NS}line", f"{SVG_NS}polygon", f"{SVG_NS}polyline"):
            assert el.get("fill") == "none"
    # the sheet plus the 1 mm margin on each side fills the viewBox
    assert vb[2] == pytest.approx(report["sheet"]["width_mm"] + 2.0, abs=1e-5)
    assert vb[3] == pytest.approx(report["sheet"]["height_mm"] + 2.0, abs=1e-5)
    # the outline starts at the margin from the left and top edges, as in the DXF
    (outline,) = list(groups["CUT_OUTER"])
    pts = np.array([p.split(",") for p in outline.get("points").split()], dtype=float)
    assert pts[:, 0].min() == pytest.approx(SVG_MARGIN, abs=1e-6)
    assert pts[:, 1].min() == pytest.approx(SVG_MARGIN, abs=1e-6)
    # and its grip axis is the report's, measured down from the top edge
    axis_y = report["cut_files"]["grip_axis_mm"]["y"]
    assert vb[3] - axis_y == pytest.approx(0.5 * (pts[:, 1].min() + pts[:, 1].max()), abs=1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_report_matches_its_golden_file(built, name):
    report = json.loads((built / f"{name}.json").read_text())
    golden = json.loads((GOLDEN / f"{name}.json").read_text())
    assert report.keys() == golden.keys()
    for key in ("slit_count", "ribbon_count", "method", "name"):
        assert report[key] == golden[key], key
    for key in ("eps_re", "eta_x", "eta_y", "m", "peak_bending_strain", "total_cut_length_mm"):
        assert report[key] == pytest.approx(golden[key], rel=1e-8), key
    np.testing.assert_allclose(report["ribbon_lengths_mm"], golden["ribbon_lengths_mm"], rtol=1e-8)
    # the contact check: the same pairs, the same kind, the same gaps and places
    got, want = report["contacts"], golden["contacts"]
    assert [(c["ribbons"], c["crossing"]) for c in got] == [
        (c["ribbons"], c["crossing"]) for c in want
    ]
    for c, w in zip(got, want, strict=True):
        assert c["gap_mm"] == pytest.approx(w["gap_mm"], abs=1e-9)
        assert c["point_mm"] == pytest.approx(w["point_mm"], abs=1e-6)
    assert report["verification"]["surface_max_mm"] == pytest.approx(
        golden["verification"]["surface_max_mm"], rel=1e-8
    )


def test_bundled_eps_re_are_close_to_the_papers():
    """Paper: 0.14 (droplet) and 0.07 (vase); README explains the differences."""
    eps = {n: json.loads((GOLDEN / f"{n}.json").read_text())["eps_re"] for n in NAMES}
    assert 0.14 <= eps["droplet"] <= 0.16
    assert 0.07 <= eps["vase"] <= 0.10


# --------------------------------------------------------- the library call


def test_design_run_renders_what_the_command_writes(built, tmp_path):
    """run_design + DesignRun.files: the command's bytes, with no file touched."""
    from kirigami_cli.app.design_run import run_design

    run = run_design(DESIGNS / "vase.toml")
    files = run.files(tmp_path / "nowhere", ("svg", "dxf", "json"))
    assert not (tmp_path / "nowhere").exists()
    assert [p.name for p in files] == ["vase.svg", "vase.dxf", "vase.json"]
    for path, content in files.items():
        assert content.encode() == (built / path.name).read_bytes(), path.name
    report = json.loads(files[tmp_path / "nowhere" / "vase.json"])
    assert report["outputs"] == checksums({p: files[p] for p in list(files)[:2]})
    assert report["warnings"] == list(run.warnings) == []
    assert run.name == "vase" and run.grips is None


def test_design_run_summary_is_what_the_command_prints(tmp_path):
    from kirigami_cli.app.design_run import design_options, run_design

    args = ["--grip-tabs", "12", "--bed-size", "60x100", "--no-verify", "--format", "json"]
    done = run_cli("design", DESIGNS / "vase.toml", "-o", tmp_path, *args)
    assert done.code == 0, done.stderr
    opts = design_options(grip_tabs=12.0, bed_size="60x100", verify=False)
    run = run_design(DESIGNS / "vase.toml", opts)
    assert done.stdout == f"{run.summary()}\n  wrote {tmp_path / 'vase.json'}\n"
    assert done.stderr == "".join(f"kirigami: warning: {w}\n" for w in run.warnings)
    assert run.warnings == run.fabrication_warnings and "turned by 90 degrees" in run.warnings[0]
    assert run.summary().splitlines()[-1] == run.grips.summary()
    assert run.report()["grip_tabs"] == run.grips.as_dict()
    assert run.report()["grip_tabs"]["roots_mm"]["flat"] == run.design.grip_distance[0]


def test_design_run_of_a_flat_sheet(tmp_path):
    from kirigami_cli.app.design_run import run_design

    run = run_design(DESIGNS / "fig1" / "circle.toml")
    assert run.design.mapping is None and run.title() == "fig1-circle"
    assert run.summary().splitlines()[1].startswith("  (a [precursor] file: no target")
    files = run.files(tmp_path, ["dxf", "dxf", "json"])
    assert [p.name for p in files] == ["fig1-circle.dxf", "fig1-circle.json"]


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"kerf": -0.1}, r"^kerf: must be >= 0, not -0\.1$"),
        ({"stroke_width": 0.0}, r"^stroke_width: must be > 0, not 0$"),
        ({"reference_square": 501.0}, r"^reference_square: must be <= 500, not 501$"),
        ({"min_ligament": float("nan")}, r"^min_ligament: must be finite, not nan$"),
        ({"tolerance": 0.0}, r"^tolerance: must be > 0, not 0$"),
        ({"max_error": 1e4}, r"^max_error: must be <= 1000, not 10000$"),
        ({"method": "best"}, r"^method: must be one of affine, local, optimize, auto, not 'best'$"),
        ({"boundary_samples": 4}, r"^boundary_samples: must be >= 8, not 4$"),
        ({"slit_style": "dotted"}, r"^slit_style: must be one of line, slot, not 'dotted'$"),
    ],
)
def test_design_options_name_their_parameters(kwargs, message):
    from kirigami_cli.app.design_run import design_options
    from kirigami_cli.errors import InputError

    with pytest.raises(InputError, match=message):
        design_options(**kwargs)


def test_design_run_refuses_an_unknown_format(tmp_path):
    from kirigami_cli.app.design_run import run_design
    from kirigami_cli.errors import InputError

    run = run_design(DESIGNS / "fig1" / "square.toml")
    with pytest.raises(
        InputError, match=r"^formats: must be one of dxf, svg, json, png, not 'pdf'"
    ):
        run.files(tmp_path, ("dxf", "pdf"))


if __name__ == "__main__" and "--update" in sys.argv:
    exe = str(Path(sys.executable).with_name("kirigami"))
    for n in NAMES:
        subprocess.run(
            [exe, "design", DESIGNS / f"{n}.toml", "-o", GOLDEN, "-q", "--format", "json"],
            check=True,
        )
