"""`kirigami predict`, in-process: Fig. 1 sheets, reports, DXFs, errors; and once
through the installed command."""

import json
import subprocess

import ezdxf
import pytest
from conftest import DESIGNS

FIG1 = DESIGNS / "fig1"


def test_circle_sheet_pops_into_a_dome(cli, tmp_path):
    out = cli("predict", FIG1 / "circle.toml", "--strain", "0.3", "-o", tmp_path)
    assert out.code == 0, out.stderr
    assert "dome, K > 0" in out.stdout.splitlines()[0]
    report = json.loads((tmp_path / "fig1-circle-pred.json").read_text())
    row = report["strains"][-1]
    assert (
        row["strain"] == 0.3
        and row["curvature_sign"] == 1
        and row["gaussian_curvature_per_mm2"] > 0
    )
    ply = (tmp_path / "fig1-circle-pred.ply").read_text()
    assert ply.startswith("ply\nformat ascii 1.0")
    front = (tmp_path / "fig1-circle-front.csv").read_text().splitlines()
    assert front[0] == "x_mm,z_mm" and len(front) - 1 == row["ribbons"]


def test_sweep_writes_a_table_in_strain_order(cli, tmp_path):
    out = cli(
        "predict", FIG1 / "circle.toml", "--strain", "0:0.3:4", "-o", tmp_path,
        "--format", "csv,json",
    )  # fmt: skip
    assert out.code == 0, out.stderr
    rows = (tmp_path / "fig1-circle-sweep.csv").read_text().splitlines()
    assert rows[0].startswith("strain,") and len(rows) == 5
    strains = [float(r.split(",")[0]) for r in rows[1:]]
    assert strains == pytest.approx([0.0, 0.1, 0.2, 0.3])
    apex = [float(r.split(",")[7]) for r in rows[1:]]
    assert apex == sorted(apex) and apex[0] < 1e-6 < apex[-1]


def test_design_report_is_predicted_at_its_own_eps_re(cli, tmp_path):
    assert cli("design", DESIGNS / "droplet.toml", "-o", tmp_path, "-q").code == 0
    design = json.loads((tmp_path / "droplet.json").read_text())
    out = cli("predict", tmp_path / "droplet.json", "-o", tmp_path, "--format", "json")
    assert out.code == 0, out.stderr
    pred = json.loads((tmp_path / "droplet-pred.json").read_text())
    assert pred["strains"][-1]["strain"] == pytest.approx(design["eps_re"], rel=1e-9)
    assert pred["strains"][-1]["buckled_ribbons"] == pred["strains"][-1]["ribbons"]


def test_hand_drawn_dxf_is_analysed(kirigami_exe, tmp_path):
    """Through the installed command: a DXF read, predicted and written in a fresh process."""
    doc = ezdxf.new("R2000")
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (40, 0), (40, 20), (0, 20)], close=True)
    for k in range(11):
        x = 5 + 3 * k
        msp.add_line((x, 1.5), (x, 18.5))
    doc.saveas(tmp_path / "sheet.dxf")
    out = subprocess.run(
        [kirigami_exe, "predict", tmp_path / "sheet.dxf", "--strain", "0.2", "-o", tmp_path],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert "10/10 ribbons buckled" in out.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["{dxf}"], "--strain: a DXF has no design strain: give one"),
        (["{dxf}", "--strain", "abc"], "--strain: 'abc' is neither a strain"),
        (["{dxf}", "--strain", "-0.1"], "--strain: must be >= 0"),
        (["{dxf}", "--strain", "0:1:0"], "--strain: a sweep has 1 to 1000 strains"),
        (["{dxf}", "--strain", "inf"], "--strain: must be finite, not inf"),
        (["{dxf}", "--strain", "11"], "--strain: must be <= 10, not 11"),
        (
            ["{dxf}", "--strain", "0.1", "--boundary-samples", "4"],
            "--boundary-samples: must be >= 8",
        ),
        (["{dxf}", "--strain", "0.1", "--thickness", "0"], "--thickness: must be > 0, not 0"),
        (["{dxf}", "--strain", "0.1", "--ribbon-width", "2000"], "--ribbon-width: must be <= 1500"),
        (["{dxf}", "--strain", "0.1", "--material", "gold"], "--material: unknown material 'gold'"),
        (["{dxf}", "--strain", "0.1", "--format", "step"], "--format: unknown format 'step'"),
        (["{bad}", "--strain", "0.1"], "no closed outline"),
        (["{txt}", "--strain", "0.1"], "cannot analyse 'notes.txt'"),
    ],
)
def test_predict_errors_are_one_line(cli, tmp_path, args, message):
    doc = ezdxf.new("R2000")
    doc.modelspace().add_lwpolyline([(0, 0), (40, 0), (40, 20), (0, 20)], close=True)
    for k in range(5):
        doc.modelspace().add_line((10 + 4 * k, 2), (10 + 4 * k, 18))
    doc.saveas(tmp_path / "ok.dxf")
    bad = ezdxf.new("R2000")
    bad.modelspace().add_line((0, 0), (1, 1))
    bad.saveas(tmp_path / "bad.dxf")
    (tmp_path / "notes.txt").write_text("hello")
    paths = {
        "{dxf}": tmp_path / "ok.dxf",
        "{bad}": tmp_path / "bad.dxf",
        "{txt}": tmp_path / "notes.txt",
    }
    argv = [str(paths.get(a, a)) for a in args]
    out = cli("predict", *argv, "-o", tmp_path / "out")
    assert out.code == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert not (tmp_path / "out").exists()
