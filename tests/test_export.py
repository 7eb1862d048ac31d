"""Tests of kirigami_cli.io.export: DXF, SVG, JSON, PNG writers and atomic file output."""

from __future__ import annotations

import io
import json
import os
import re
import struct
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

import ezdxf
import ezdxf.bbox
import numpy as np
import pytest
from conftest import circle_outline, droplet_outline
from shapely.geometry import LineString, Polygon

from kirigami_cli.errors import InputError, OutputError
from kirigami_cli.geometry.layout import (
    CUT_OUTER,
    CutLayout,
    CutPath,
    Label,
    Operation,
    layout_from_precursor,
)
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.io.export import dxf_string, preview_png, report_json, svg_string, write_outputs
from kirigami_cli.io.export import files as files_module

SVG_NS = "{http://www.w3.org/2000/svg}"
PURE = {"CUT_INNER": "#0000ff", "CUT_OUTER": "#ff0000", "REFERENCE": "#00ff00"}


@pytest.fixture(scope="module", params=["circle", "droplet"])
def precursor(request):
    outline = circle_outline() if request.param == "circle" else droplet_outline()
    return build_precursor(outline, ribbon_width=1.5, cut_width=0.4, boundary_width=2.5)


@pytest.fixture(scope="module")
def droplet_precursor():
    return build_precursor(droplet_outline(), ribbon_width=1.5, cut_width=0.4, boundary_width=2.5)


def is_cyclic_rotation(a, b, tol):
    if a.shape != b.shape:
        return False
    for k in np.flatnonzero(np.linalg.norm(b - a[0], axis=1) <= tol):
        if np.allclose(np.roll(b, -k, axis=0), a, rtol=0.0, atol=tol):
            return True
    return False


# ======================================================================== DXF


def read_dxf(text):
    return ezdxf.read(io.StringIO(text))


def test_dxf_round_trip(precursor):
    p = precursor
    text = dxf_string(layout_from_precursor(p))
    doc = read_dxf(text)
    assert doc.dxfversion == "AC1015"
    assert doc.header["$INSUNITS"] == 4
    assert doc.header["$MEASUREMENT"] == 1
    assert doc.header["$LUNITS"] == 2
    auditor = doc.audit()
    assert not auditor.has_errors and not auditor.has_fixes
    layers = {layer.dxf.name: layer.dxf.color for layer in doc.layers}
    assert layers["CUT_INNER"] == 5 and layers["CUT_OUTER"] == 1
    assert "NOTES" not in layers and "REFERENCE" not in layers

    msp = doc.modelspace()
    entities = list(msp)
    assert {e.dxftype() for e in entities} == {"LINE", "LWPOLYLINE"}
    outer = [e for e in entities if e.dxf.layer == "CUT_OUTER"]
    inner = [e for e in entities if e.dxf.layer == "CUT_INNER"]
    assert len(outer) == 1 and outer[0].dxftype() == "LWPOLYLINE" and outer[0].closed
    assert all(e.dxf.color == 5 for e in inner) and outer[0].dxf.color == 1
    verts = np.array(outer[0].get_points("xy"))
    assert is_cyclic_rotation(verts, p.outline, 1e-6)

    assert len(inner) == len(p.slits)
    assert all(e.dxftype() == "LINE" for e in inner)
    polygon = Polygon(p.outline)
    for e, slit in zip(inner, p.slits, strict=True):
        start, end = e.dxf.start, e.dxf.end
        np.testing.assert_allclose(
            [start.x, start.y, end.x, end.y], [slit.x, slit.y_start, slit.x, slit.y_end], atol=1e-6
        )
        assert polygon.contains(LineString([(start.x, start.y), (end.x, end.y)]))
    # cutting order: every slit before the outline
    layers_in_order = [e.dxf.layer for e in entities]
    assert layers_in_order == ["CUT_INNER"] * len(inner) + ["CUT_OUTER"]

    box = ezdxf.bbox.extents(msp)
    np.testing.assert_allclose(
        [box.extmin.x, box.extmin.y, box.extmax.x, box.extmax.y], p.bounds, atol=1e-6
    )


def test_dxf_slots_reference_and_label(droplet_precursor):
    p = droplet_precursor
    layout = layout_from_precursor(
        p, slit_style="slot", rounded_ends=True, reference_square=10.0, kerf=0.05
    )
    doc = read_dxf(dxf_string(layout))
    assert not doc.audit().has_errors
    layers = {layer.dxf.name: layer.dxf.color for layer in doc.layers}
    assert layers["REFERENCE"] == 3 and layers["NOTES"] == 7
    msp = doc.modelspace()
    order = [e.dxf.layer for e in msp]
    n = len(p.slits)
    assert order == ["CUT_INNER"] * n + ["REFERENCE", "CUT_OUTER", "NOTES"]
    slots = msp.query('LWPOLYLINE[layer=="CUT_INNER"]')
    assert len(slots) == n and all(s.closed for s in slots)
    for s, path in zip(slots, layout.operation("CUT_INNER").paths, strict=True):
        np.testing.assert_allclose(np.array(s.get_points("xy")), path.points, atol=1e-9)
    (square,) = msp.query('LWPOLYLINE[layer=="REFERENCE"]')
    sq = np.array(square.get_points("xy"))
    assert np.ptp(sq, axis=0) == pytest.approx([10.05, 10.05], abs=1e-6)
    (text,) = msp.query("TEXT")
    assert text.dxf.text == "10.000 mm square" and text.dxf.layer == "NOTES"
    assert not msp.query("SPLINE")


def test_dxf_is_byte_identical_and_restores_ezdxf_option(droplet_precursor):
    layout = layout_from_precursor(droplet_precursor, reference_square=10.0)
    before = ezdxf.options.write_fixed_meta_data_for_testing
    a = dxf_string(layout)
    b = dxf_string(layout)
    assert a == b
    assert ezdxf.options.write_fixed_meta_data_for_testing == before
    # constant GUIDs and dates (ezdxf re-randomises constant GUIDs on reading, so
    # inspect the text)
    lines = a.splitlines()
    for var in ("$FINGERPRINTGUID", "$VERSIONGUID"):
        assert lines[lines.index(var) + 2] == "{00000000-0000-0000-0000-000000000000}"
    for var in ("$TDCREATE", "$TDUPDATE"):
        assert float(lines[lines.index(var) + 2]) == pytest.approx(2451544.5)  # 2000-01-01
    # a document written in between must not shift handles or metadata
    ezdxf.new().modelspace().add_line((0, 0), (1, 1))
    assert dxf_string(layout) == a


def test_dxf_non_ascii_label_is_escaped():
    sq = CutPath(np.array([[0.0, 0.0], [5.0, 0.0], [5.0, 5.0], [0.0, 5.0]]), closed=True)
    layout = CutLayout(
        (Operation(CUT_OUTER, (255, 0, 0), 1, (sq,)),), (Label("Ø 5 mm", (6.0, 1.0), 1.0),)
    )
    text = dxf_string(layout)
    assert text.isascii()
    stored = read_dxf(text).modelspace().query("TEXT")[0].dxf.text
    assert stored == "\\U+00D8 5 mm"  # AutoCAD's notation, decoded by CAD programs
    assert ezdxf.decode_dxf_unicode(stored) == "Ø 5 mm"


# ======================================================================== SVG


def parse_svg(text):
    root = ET.fromstring(text)
    return root, [child for child in root if child.tag == f"{SVG_NS}g"]


def svg_to_layout(u, v, layout, margin):
    x0, _, _, y1 = layout.extent
    return u + x0 - margin, (y1 + margin) - v


@pytest.mark.parametrize("stroke_width", [0.01, 0.25])
def test_svg_round_trip(precursor, stroke_width):
    p = precursor
    layout = layout_from_precursor(p)
    root, groups = parse_svg(svg_string(layout, stroke_width=stroke_width))
    width, height = root.get("width"), root.get("height")
    assert width.endswith("mm") and height.endswith("mm")
    vb = [float(v) for v in root.get("viewBox").split()]
    assert vb[:2] == [0.0, 0.0]
    assert vb[2] == float(width[:-2]) and vb[3] == float(height[:-2])
    x0, y0, x1, y1 = layout.extent
    assert vb[2] == pytest.approx(x1 - x0 + 2.0, abs=1e-6)
    assert vb[3] == pytest.approx(y1 - y0 + 2.0, abs=1e-6)

    assert [g.get("id") for g in groups] == ["CUT_INNER", "CUT_OUTER"]
    for g in groups:
        colour = PURE[g.get("id")]
        for el in [g, *g]:
            assert el.get("fill") == "none"
            assert el.get("stroke") == colour
            assert float(el.get("stroke-width")) == stroke_width
    inner, outer = groups
    assert len(inner) == len(p.slits)
    for el, slit in zip(inner, p.slits, strict=True):
        assert el.tag == f"{SVG_NS}line"
        xa, ya = svg_to_layout(float(el.get("x1")), float(el.get("y1")), layout, 1.0)
        xb, yb = svg_to_layout(float(el.get("x2")), float(el.get("y2")), layout, 1.0)
        np.testing.assert_allclose(
            [xa, ya, xb, yb], [slit.x, slit.y_start, slit.x, slit.y_end], atol=1e-6
        )
    (poly,) = outer
    assert poly.tag == f"{SVG_NS}polygon"
    uv = np.array([[float(c) for c in pt.split(",")] for pt in poly.get("points").split()])
    xy = np.column_stack(svg_to_layout(uv[:, 0], uv[:, 1], layout, 1.0))
    assert is_cyclic_rotation(xy, p.outline, 2e-6)
    # not mirrored: the flip keeps the outline counter-clockwise in layout coordinates
    assert Polygon(xy).exterior.is_ccw
    # everything lies inside the viewBox
    assert uv.min() >= 0.0 and uv[:, 0].max() <= vb[2] and uv[:, 1].max() <= vb[3]


def test_svg_slots_reference_and_notes(droplet_precursor):
    layout = layout_from_precursor(
        droplet_precursor, slit_style="slot", rounded_ends=True, reference_square=10.0
    )
    root, groups = parse_svg(svg_string(layout, margin=2.0))
    assert [g.get("id") for g in groups] == ["CUT_INNER", "REFERENCE", "CUT_OUTER", "NOTES"]
    inner = groups[0]
    assert len(inner) == len(droplet_precursor.slits)
    assert all(el.tag == f"{SVG_NS}polygon" for el in inner)
    for el, path in zip(inner, layout.operation("CUT_INNER").paths, strict=True):
        uv = np.array([[float(c) for c in pt.split(",")] for pt in el.get("points").split()])
        xy = np.column_stack(svg_to_layout(uv[:, 0], uv[:, 1], layout, 2.0))
        np.testing.assert_allclose(xy, path.points, atol=2e-6)
    (text,) = groups[3]
    assert text.tag == f"{SVG_NS}text" and text.text == "10.000 mm square"
    assert text.get("fill") == "#000000" and text.get("stroke") == "none"
    x, y = svg_to_layout(float(text.get("x")), float(text.get("y")), layout, 2.0)
    assert (x, y) == pytest.approx(layout.labels[0].position, abs=1e-6)


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan"), float("inf"), "0.01", True])
def test_svg_rejects_bad_stroke_width(droplet_precursor, bad):
    layout = layout_from_precursor(droplet_precursor)
    with pytest.raises(InputError) as info:
        svg_string(layout, stroke_width=bad)
    assert info.value.field == "stroke_width"


def test_svg_is_byte_identical(droplet_precursor):
    layout = layout_from_precursor(droplet_precursor, slit_style="slot", reference_square=5.0)
    a = svg_string(layout)
    assert a == svg_string(layout)
    assert a.endswith("</svg>\n")
    ids = re.findall(r' id="([^"]*)"', a)
    assert ids == ["CUT_INNER", "REFERENCE", "CUT_OUTER", "NOTES"]  # no generated ids


def test_outputs_identical_in_fresh_interpreter(droplet_precursor, tmp_path):
    """Same bytes from a new process: no timestamps, GUIDs or random ids anywhere."""
    script = textwrap.dedent(
        """
        import hashlib, sys
        import numpy as np
        from kirigami_cli.io.export import dxf_string, report_json, svg_string
        from kirigami_cli.geometry.layout import layout_from_precursor
        from kirigami_cli.geometry.precursor import build_precursor
        t = np.linspace(0.0, 2.0 * np.pi, 300, endpoint=False)
        outline = np.column_stack([40.0 * np.cos(t), 25.0 * np.sin(t) * np.sin(t / 2.0)])
        p = build_precursor(outline, ribbon_width=1.5, cut_width=0.4, boundary_width=2.5)
        lay = layout_from_precursor(p, slit_style="slot", reference_square=10.0)
        for s in (dxf_string(lay), svg_string(lay), report_json({"n": len(p.slits), "x": 0.1})):
            print(hashlib.sha256(s.encode()).hexdigest())
        """
    )
    env = dict(os.environ)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    env["PYTHONPATH"] = root + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True
    ).stdout.split()
    import hashlib

    lay = layout_from_precursor(droplet_precursor, slit_style="slot", reference_square=10.0)
    here = [
        hashlib.sha256(s.encode()).hexdigest()
        for s in (
            dxf_string(lay),
            svg_string(lay),
            report_json({"n": len(droplet_precursor.slits), "x": 0.1}),
        )
    ]
    assert out == here


# ======================================================================== JSON


def test_report_json_sorted_and_converted():
    report = {
        "b": {"z": np.float64(0.1) + np.float64(0.2), "a": np.int64(3)},
        "a": [np.array([1.0, 2.5]), (np.bool_(True), None)],
        "c": -0.0,
        "d": np.float32(0.5),
        "e": 1.0 / 3.0,
        "f": "Ω",
    }
    text = report_json(report)
    assert text.endswith("}\n") and not text.endswith("\n\n")
    assert text == report_json(report)
    data = json.loads(text)
    assert data == {
        "a": [[1.0, 2.5], [True, None]],
        "b": {"a": 3, "z": 0.3},
        "c": 0.0,
        "d": 0.5,
        "e": 0.333333333333,
        "f": "Ω",
    }
    assert isinstance(data["b"]["a"], int)
    assert '"c": 0.0' in text and "-0.0" not in text
    # sorted keys at every level, indent 2
    assert text.index('"a"') < text.index('"b"') < text.index('"c"')
    assert '\n  "b": {\n    "a": 3,\n    "z": 0.3\n  }' in text
    assert '"f": "Ω"' in text


@pytest.mark.parametrize(
    "report",
    [
        {"x": float("nan")},
        {"x": {"y": [1.0, float("inf")]}},
        {"x": np.array([1.0, np.nan])},
        {"x": np.float64("-inf")},
    ],
)
def test_report_json_refuses_nan_and_inf(report):
    with pytest.raises(ValueError, match=r"\$\.x"):
        report_json(report)


def test_report_json_refuses_unknown_types():
    with pytest.raises(TypeError):
        report_json({"x": object()})
    with pytest.raises(TypeError):
        report_json({1: 2.0})


# ======================================================================== PNG


def png_size(data):
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_preview_png_deterministic(droplet_precursor):
    layout = layout_from_precursor(
        droplet_precursor, slit_style="slot", rounded_ends=True, reference_square=10.0
    )
    a = preview_png(layout, title="droplet", dpi=40)
    assert a.startswith(b"\x89PNG\r\n\x1a\n")
    assert a == preview_png(layout, title="droplet", dpi=40)
    assert b"Software" not in a and b"matplotlib" not in a
    width, _ = png_size(a)
    assert width == 8 * 40
    assert png_size(preview_png(layout, dpi=20))[0] == 8 * 20
    assert preview_png(layout, title="other", dpi=40) != a


@pytest.mark.parametrize("bad", [0, 5, 100000, 150.0, True])
def test_preview_png_rejects_bad_dpi(droplet_precursor, bad):
    with pytest.raises(InputError) as info:
        preview_png(layout_from_precursor(droplet_precursor), dpi=bad)
    assert info.value.field == "dpi"


# ======================================================================== atomic writes


def listing(directory):
    return sorted(str(p.relative_to(directory)) for p in directory.rglob("*"))


def test_write_outputs_writes_text_and_bytes(tmp_path):
    target = tmp_path / "new" / "sub"
    files = {target / "a.svg": "line 1\nΩ\n", target / "b.png": b"\x89PNG\x00\r\n"}
    write_outputs(files)
    assert (target / "a.svg").read_bytes() == "line 1\nΩ\n".encode()
    assert (target / "b.png").read_bytes() == b"\x89PNG\x00\r\n"
    assert listing(tmp_path) == ["new", "new/sub", "new/sub/a.svg", "new/sub/b.png"]
    umask = os.umask(0o022)
    os.umask(umask)
    assert (target / "a.svg").stat().st_mode & 0o777 == 0o666 & ~umask


def test_write_outputs_replaces_and_keeps_mode(tmp_path):
    path = tmp_path / "a.txt"
    path.write_text("old")
    os.chmod(path, 0o640)
    write_outputs({path: "new"})
    assert path.read_text() == "new"
    assert path.stat().st_mode & 0o777 == 0o640
    assert listing(tmp_path) == ["a.txt"]


def test_write_outputs_failing_replace_rolls_back(tmp_path, monkeypatch):
    first, second, third = tmp_path / "a.dxf", tmp_path / "b.svg", tmp_path / "c.json"
    first.write_bytes(b"old a")
    second.write_bytes(b"old b")
    real_replace = os.replace

    def failing_replace(src, dst):
        if os.fspath(dst) == os.fspath(second):
            raise PermissionError(13, "Permission denied")
        return real_replace(src, dst)

    monkeypatch.setattr(files_module.os, "replace", failing_replace)
    with pytest.raises(OutputError) as info:
        write_outputs({first: "new a", second: "new b", third: "new c"})
    message = str(info.value)
    assert str(second) in message and "Permission denied" in message and "\n" not in message
    assert info.value.exit_code == 4
    assert first.read_bytes() == b"old a"  # already replaced, then restored
    assert second.read_bytes() == b"old b"
    assert not third.exists()
    assert listing(tmp_path) == ["a.dxf", "b.svg"]


def test_write_outputs_unwritable_target_leaves_everything(tmp_path):
    existing = tmp_path / "a.txt"
    existing.write_bytes(b"keep me")
    blocker = tmp_path / "file"
    blocker.write_bytes(b"i am a file")
    bad = blocker / "b.txt"  # parent is a regular file
    with pytest.raises(OutputError) as info:
        write_outputs({existing: "changed", tmp_path / "made" / "c.txt": "x", bad: "y"})
    assert str(bad) in str(info.value)
    assert existing.read_bytes() == b"keep me"
    assert listing(tmp_path) == ["a.txt", "file"]  # no temporaries, created dir removed


def test_write_outputs_failure_while_writing(tmp_path, monkeypatch):
    existing = tmp_path / "a.txt"
    existing.write_bytes(b"keep me")

    def no_space(fd):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files_module.os, "fsync", no_space)
    with pytest.raises(OutputError, match="No space left on device") as info:
        write_outputs({existing: "changed"})
    assert str(existing) in str(info.value)
    assert existing.read_bytes() == b"keep me"
    assert listing(tmp_path) == ["a.txt"]


def test_write_outputs_refuses_directory_target(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputError, match="directory"):
        write_outputs({tmp_path / "d": "x"})


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root ignores permissions")
def test_write_outputs_permission_denied(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        with pytest.raises(OutputError, match="Permission denied") as info:
            write_outputs({tmp_path / "ok.txt": "x", locked / "no.txt": "y"})
        assert str(locked / "no.txt") in str(info.value)
        assert listing(tmp_path) == ["locked"]
    finally:
        os.chmod(locked, 0o700)
