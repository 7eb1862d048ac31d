"""Stacked layers: io/stack_file.py (the [[layer]] reader), geometry/stacking.py
(placing a layer), app/stack_run.py (design and predict), through the CLI.

The bundled flower is the case throughout: six semicircular petals, two sizes.
"""

import json
import math

import ezdxf
import numpy as np
import pytest
from conftest import DESIGNS

from kirigami_cli.app.stack_run import design_stack, predict_stack
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.stacking import placed
from kirigami_cli.io.documents import load_document
from kirigami_cli.io.stack_file import parse_stack

FLOWER = DESIGNS / "flower.toml"

PETAL = """
name = "pair"
units = "mm"

[[layer]]
strain = 0.25
turn = 90.0
segments = [
  { type = "arc", center = [0.0, 0.0], radius = 10.0, start_angle = -90.0, end_angle = 90.0 },
  { type = "line", start = [0.0, 10.0], end = [0.0, -10.0] },
]

[[layer]]
strain = 0.2
segments = [
  { type = "arc", center = [0.0, 0.0], radius = 12.0, start_angle = -90.0, end_angle = 90.0 },
  { type = "line", start = [0.0, 12.0], end = [0.0, -12.0] },
]

[sheet]
thickness = 0.127
ribbon_width = 1.5
cut_width = 0.2
boundary_width = 0.75
"""


def _doc(text):
    import tomllib

    return tomllib.loads(text)


# ------------------------------------------------------------------- the reader


def test_the_flower_reads_as_six_layers_with_their_strains_and_turns():
    spec = load_document(FLOWER)
    assert spec.name == "flower" and len(spec.layers) == 6
    assert [layer.turn for layer in spec.layers] == [0.0, 120.0, 240.0, 60.0, 180.0, 300.0]
    assert [layer.strain for layer in spec.layers] == [0.25] * 3 + [0.15] * 3
    assert [layer.precursor.name for layer in spec.layers] == [
        f"flower-layer{k}" for k in range(1, 7)
    ]
    # the large petals are 16 mm from straight edge to tip, the small ones 12
    spans = [float(np.ptp(layer.precursor.outline[:, 0])) for layer in spec.layers]
    np.testing.assert_allclose(spans, [16.0] * 3 + [12.0] * 3, atol=1e-3)


def test_a_layer_without_a_turn_is_not_turned(tmp_path):
    spec = parse_stack(_doc(PETAL), base=tmp_path, default_name="x")
    assert [layer.turn for layer in spec.layers] == [90.0, 0.0]


@pytest.mark.parametrize(
    ("edit", "field", "message"),
    [
        (("strain = 0.2\n", ""), "layer[1].strain", "is required but missing"),
        (("strain = 0.2\n", "strain = -0.2\n"), "layer[1].strain", None),
        (("turn = 90.0", "turn = 400.0"), "layer[0].turn", None),
        (("radius = 12.0,", "radius = -12.0,"), "layer[1].segments[0].radius", None),
        (("strain = 0.25\n", "strain = 0.25\nwobble = 1\n"), "layer[0].wobble", "unknown key"),
    ],
)
def test_a_bad_layer_is_refused_naming_its_field_in_the_stack_file(tmp_path, edit, field, message):
    text = PETAL.replace(*edit)
    with pytest.raises(InputError) as refused:
        parse_stack(_doc(text), base=tmp_path, default_name="x")
    assert refused.value.field == field
    if message is not None:
        assert refused.value.message == message


def test_a_file_with_both_one_sheet_and_layers_is_refused(tmp_path):
    text = PETAL + "\n[precursor]\nsegments = []\n"
    with pytest.raises(InputError, match=r"^precursor: a file gives either one sheet"):
        parse_stack(_doc(text), base=tmp_path, default_name="x")


# ------------------------------------------------------------------ placing


def test_placing_turns_about_the_anchor_and_lifts_by_the_level():
    pts = np.array([[5.0, 0.0, 1.0], [7.0, 2.0, 0.0]])
    out = placed(pts, anchor=(5.0, 0.0), turn=90.0, level=0.5)
    np.testing.assert_allclose(out, [[0.0, 0.0, 1.5], [-2.0, 2.0, 0.5]], atol=1e-12)
    # a turn keeps every distance from the axis
    turned = placed(pts, anchor=(0.0, 0.0), turn=37.0, level=0.0)
    np.testing.assert_allclose(
        np.hypot(turned[:, 0], turned[:, 1]), np.hypot(pts[:, 0], pts[:, 1]), rtol=1e-12
    )


# ------------------------------------------------------------------- design


def test_the_flower_writes_a_laser_file_per_layer_and_one_sheet_of_all(tmp_path, cli):
    done = cli("design", FLOWER, "-o", tmp_path, "-q")
    assert done.code == 0, done.stderr
    report = json.loads((tmp_path / "flower.json").read_text())
    assert report["kind"] == "stack" and len(report["layers"]) == 6
    assert len(report["stacking"]) == 8
    assert report["stacking"][0] == (
        "layer 1 (flower-layer1): stretch grip to grip 16.00 -> 20.00 mm (strain 0.25), turn 0 deg"
    )
    assert "120 C for 120 min" in report["stacking"][6]
    assert [layer["level_mm"] for layer in report["layers"]] == pytest.approx(
        [k * 0.127 for k in range(6)]
    )
    # every file the report lists exists, with the checksum it gives
    from kirigami_cli.io.export import checksums

    listed = report["outputs"]
    assert set(listed) == {
        f"flower-layer{k}.{f}" for k in range(1, 7) for f in ("dxf", "svg", "json")
    } | {
        "flower.dxf",
        "flower.svg",
    }
    assert checksums({tmp_path / n: (tmp_path / n).read_bytes() for n in listed}) == listed
    # the sheet of all layers: six outlines and every layer's slits, read back by ezdxf
    msp = ezdxf.readfile(tmp_path / "flower.dxf").modelspace()
    outlines = [e for e in msp if e.dxf.layer == "CUT_OUTER"]
    slits = [e for e in msp if e.dxf.layer == "CUT_INNER"]
    assert len(outlines) == 6
    assert len(slits) == sum(layer["slits"] for layer in report["layers"])
    for k in range(1, 7):
        one = ezdxf.readfile(tmp_path / f"flower-layer{k}.dxf").modelspace()
        inner = [e for e in one if e.dxf.layer == "CUT_INNER"]
        assert len(inner) == report["layers"][k - 1]["slits"]
    # the layers sit side by side on it, none overlapping another
    from ezdxf import bbox

    boxes = sorted((bbox.extents([e]).extmin.x, bbox.extents([e]).extmax.x) for e in outlines)
    assert all(b[0] > a[1] for a, b in zip(boxes, boxes[1:], strict=False))


def test_designing_the_flower_twice_gives_the_same_bytes(tmp_path):
    spec = load_document(FLOWER)
    first = design_stack(spec).files(tmp_path, ("dxf", "svg", "json"))
    second = design_stack(load_document(FLOWER)).files(tmp_path, ("dxf", "svg", "json"))
    assert first == second


def test_dispatch_tells_a_stack_from_a_single_sheet_and_a_knee():
    from kirigami_cli.app.dispatch import _kind

    assert _kind(FLOWER) == "stack"
    assert _kind(DESIGNS / "knee-heater.toml") == "knee"
    assert _kind(DESIGNS / "wave.toml") is None
    assert _kind(DESIGNS / "droplet.toml") is None


# ------------------------------------------------------------------- predict


@pytest.fixture(scope="module")
def predicted():
    """The flower predicted by the energy model (about 4 s)."""
    return predict_stack(load_document(FLOWER), model="energy")


def test_every_petal_pops_into_a_dome_on_its_side_of_the_axis(predicted):
    """The paper's character of a petal: a semicircle stretched from its straight
    edge to its tip is a dome (K > 0) popping up; placed, each lies towards its turn."""
    rows = predicted.report()["layers"]
    assert [r["curvature_sign"] for r in rows] == [1] * 6
    assert all(r["max_apex_height_mm"] > 1.0 for r in rows)
    for (verts, _), layer in zip(predicted.meshes, predicted.spec.layers, strict=True):
        assert float(np.mean(verts[:, 2])) > 0.5  # up
        centre = verts[:, :2].mean(axis=0)
        direction = math.degrees(math.atan2(centre[1], centre[0])) % 360.0
        assert abs((direction - layer.turn + 180.0) % 360.0 - 180.0) < 1.0


def test_the_large_petals_reach_further_and_rise_higher_than_the_small(predicted):
    rows = predicted.report()["layers"]
    large, small = rows[:3], rows[3:]
    assert min(r["reach_mm"] for r in large) > max(r["reach_mm"] for r in small)
    assert min(r["max_apex_height_mm"] for r in large) > max(r["max_apex_height_mm"] for r in small)


def test_petals_cut_and_stretched_alike_are_predicted_alike(predicted):
    runs = predicted.layers
    assert runs[1].last is runs[0].last  # predicted once
    assert [r.source.name for r in runs] == [f"flower-layer{k}" for k in range(1, 7)]
    v0, v1 = predicted.meshes[0][0], predicted.meshes[1][0]
    # the same petal turned by 120 degrees and lifted by one sheet
    np.testing.assert_allclose(v1, placed(v0, anchor=(0.0, 0.0), turn=120.0, level=0.127))


def test_the_3d_model_makes_each_petal_a_dome_popping_up_too(tmp_path):
    """Two petals of the 3D model (about 6 s): domes on the up side, each towards its
    turn, the larger one reaching further."""
    path = tmp_path / "pair.toml"
    path.write_text(PETAL)
    run = predict_stack(load_document(path), model="shell", grip="jaw")
    rows = run.report()["layers"]
    assert [r["curvature_sign"] for r in rows] == [1, 1]
    assert all(r["max_apex_height_mm"] > 1.0 for r in rows)
    assert rows[1]["reach_mm"] > rows[0]["reach_mm"]
    for (verts, _), turn in zip(run.meshes, (90.0, 0.0), strict=True):
        assert float(np.mean(verts[:, 2])) > 0.1  # up (the band stays near the grip plane)
        centre = verts[:, :2].mean(axis=0)
        assert math.degrees(math.atan2(centre[1], centre[0])) == pytest.approx(turn, abs=1.0)


def test_the_stack_prediction_writes_each_layer_and_the_whole(predicted, tmp_path):
    files = predicted.files(tmp_path, ("ply", "png", "json"))
    names = [p.name for p in files]
    assert names[-1] == "flower-pred.json"
    assert {"flower-pred.ply", "flower-pred.png", "flower-layer6-pred.json"} <= set(names)
    ply = files[tmp_path / "flower-pred.ply"]
    vertices = sum(len(v) for v, _ in predicted.meshes)
    assert f"element vertex {vertices}\n" in ply
    report = json.loads(files[tmp_path / "flower-pred.json"])
    assert report["model"] == "energy" and report["model_known_error_pct"] > 0


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ("--strain", "0.2"),
            "kirigami: error: --strain: a stack's layers carry their own strains "
            "(layer[k].strain in its file): leave it out",
        ),
        (
            ("--buckling",),
            "kirigami: error: --buckling: the buckling sequence is one sheet's: predict a "
            "layer's report (NAME-layerK.json from kirigami design) for it",
        ),
    ],
)
def test_predict_refuses_what_a_stack_cannot_take(tmp_path, cli, args, line):
    done = cli("predict", FLOWER, *args, "-o", tmp_path)
    assert done.code == 2
    assert done.error_lines == [line]
    assert list(tmp_path.iterdir()) == []


def test_loading_a_stack_as_one_sheet_is_refused_with_a_clear_line():
    from kirigami_cli.app.sources import load_source

    with pytest.raises(InputError, match=r"^'flower.toml' stacks several sheets \(\[\[layer\]\]\)"):
        load_source(FLOWER)


def test_a_layers_report_gives_predict_its_strain_and_the_stacks_shape(tmp_path, cli, predicted):
    """Read back from its report and cut file, a layer is predicted at the strain it
    is set at, to the shape the stack's prediction gives it."""
    assert cli("design", FLOWER, "-o", tmp_path, "-q").code == 0
    report = json.loads((tmp_path / "flower-layer4.json").read_text())
    assert report["set_strain"] == 0.15
    assert report["stack"] == {"name": "flower", "layer": 4, "of": 6, "turn_deg": 60.0}
    from kirigami_cli.app.predict_run import run_prediction

    run = run_prediction(tmp_path / "flower-layer4.json", None)
    assert run.source.design_strain == 0.15
    assert run.last.gaussian_curvature == pytest.approx(
        predicted.layers[3].last.gaussian_curvature, rel=1e-6
    )
