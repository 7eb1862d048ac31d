"""The gripper family (design/gripper.py), its [precursor] file (io/precursor_file.py)
and `kirigami gripper` (app/gripper_run.py, cli.py)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
import shapely
from conftest import DESIGNS

from kirigami_cli.design.gripper import (
    closing_angle,
    far_tips,
    gripper_spec,
    gripper_units,
)
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.curves import chain
from kirigami_cli.io.documents import load_document
from kirigami_cli.io.precursor_file import parse_precursor, precursor_document
from kirigami_cli.io.target_file import _segment


def spec(k_bo, width=30.0, gap=8.0, band=1.0, ribbon=1.5):
    return gripper_spec(k_bo, width, gap, band, ribbon)


def sampled(segments, n=4001) -> np.ndarray:
    """A unit's segments through the file reader's own curve code, sampled."""
    curve = chain([_segment(s, f"u[{i}]", Path(".")) for i, s in enumerate(segments)], "u")
    return curve.sample(n)


def document(s) -> str:
    units = [(u, "up") for u in gripper_units(s)]
    sheet = {"material": "PET", "ribbon_width": 1.5, "cut_width": 0.2, "boundary_width": 1.0}
    return precursor_document("g", "test", units, sheet, comments=("a comment",))


# ------------------------------------------------------------------ geometry


@pytest.mark.parametrize("k_bo", [0.5, 1.0, 2.0])
def test_end_units_are_ellipses_of_the_asked_tip_curvature(k_bo):
    """Sampled as the reader samples them, the end units lie on the ellipse
    x^2/a^2 + (y -+ c)^2/b^2 = 1 (to the Beziers' error, 1e-5 of a), and the curvature
    at the far tip, from a circle through three samples 0.3 mm apart, is
    k_bo / a."""
    s = spec(k_bo)
    a, b = s.semi_axes
    c = s.centre_offset
    for segments, cy, tip_y in zip(gripper_units(s)[::2], (-c, c), (-c - b, c + b), strict=True):
        pts = sampled(segments)
        r = np.hypot(pts[:, 0] / a, (pts[:, 1] - cy) / b)
        assert np.max(np.abs(r - 1.0)) < 1e-5
        i = int(np.argmin(np.hypot(pts[:, 0], pts[:, 1] - tip_y)))
        step = int(round(0.3 / np.median(np.hypot(*np.diff(pts, axis=0).T))))
        p, q, w = pts[i - step], pts[i], pts[i + step]
        area2 = abs((q[0] - p[0]) * (w[1] - p[1]) - (q[1] - p[1]) * (w[0] - p[0]))
        curvature = (
            2 * area2 / (np.linalg.norm(q - p) * np.linalg.norm(w - q) * np.linalg.norm(w - p))
        )
        assert curvature == pytest.approx(k_bo / a, rel=0.01)


def test_k_bo_one_is_the_bundled_gripper():
    """k_bo = 1 at the bundled sizes draws designs/gripper.toml's sheet: the same
    three units to 0.01 mm (Beziers against its arcs)."""
    ours = parse_precursor(tomllib.loads(document(spec(1.0))), base=Path("."), default_name="g")
    bundled = load_document(DESIGNS / "gripper.toml")
    assert len(ours.units) == len(bundled.units) == 3
    for u, v in zip(ours.units, bundled.units, strict=True):
        assert (
            shapely.hausdorff_distance(shapely.Polygon(u.outline), shapely.Polygon(v.outline))
            < 0.01
        )


@pytest.mark.parametrize("k_bo", [0.6, 1.0, 2.5])
def test_the_bridge_overlaps_each_end_unit_by_about_the_band(k_bo):
    """The overlap's area over its mid-line's length (its perimeter less the two 1 mm
    ends, halved) is the band width: to 6 %, and exact at the circle."""
    s = spec(k_bo)
    lower, bridge, _ = (shapely.Polygon(sampled(u)) for u in gripper_units(s))
    overlap = lower.intersection(bridge)
    mean_width = overlap.area / (0.5 * (overlap.exterior.length - 2.0))
    assert mean_width == pytest.approx(1.0, rel=0.06 if k_bo != 1.0 else 0.01)


@pytest.mark.parametrize(
    "args, field, message",
    [
        ((0.1,), "k_bo", "must be >= 0.2"),
        ((math.nan,), "k_bo", "finite"),
        ((4.0,), "k_bo", "must be <= 3"),
        ((0.25,), "k_bo", "too little inside its 1 mm band"),
        ((1.0, 10.0), "width", "fewer than 8 ribbons"),
        ((1.0, 30.0, 1.0), "gap", "must be >= 2"),
        ((1.0, 30.0, 8.0, 4.0), "boundary_width", "must be <= 3"),
    ],
)
def test_parameters_out_of_range_are_refused_by_name(args, field, message):
    with pytest.raises(InputError, match=message) as info:
        spec(*args)
    assert info.value.field == field


# ------------------------------------------------------------------ measures


def tips(alpha_up, alpha_low, y=30.0, side=1.0):
    """Tips rotated about X from (0, +-y, 0) by the angles (degrees) towards ``side``."""
    au, al = np.radians(alpha_up), np.radians(alpha_low)
    up = np.array([0.0, y * np.cos(au), side * y * np.sin(au)])
    low = np.array([0.0, -y * np.cos(al), side * y * np.sin(al)])
    return up, low


@pytest.mark.parametrize("side", [1.0, -1.0])
@pytest.mark.parametrize("alpha", [(0, 0), (20, 30), (90, 90), (100, 95)])
def test_closing_angle_adds_the_tips_rotations_on_either_side(alpha, side):
    """Flat 0; each tip's rotation about X adds, on whichever side they fold; tips
    folded past each other (100 + 95) give more than 180."""
    assert closing_angle(*tips(*alpha, side=side)) == pytest.approx(sum(alpha), abs=1e-9)


def test_far_tips_are_found_in_the_flat_sheet():
    """The tips are the flat sheet's extreme-Y points wherever they went: here
    folded so far that other points are higher in Y."""
    rest = np.array([[0.0, 30.0, 0.0], [0.0, 20.0, 0.0], [0.0, -30.0, 0.0], [5.0, 0.0, 0.0]])
    bent = np.array([[0.0, 2.0, 20.0], [0.0, 15.0, 10.0], [0.0, -2.0, 20.0], [5.0, 0.0, 0.0]])
    up, low = far_tips(bent, rest)
    assert np.array_equal(up, bent[0]) and np.array_equal(low, bent[2])
    with pytest.raises(ValueError):
        far_tips(bent[:, :2], rest)


# --------------------------------------------------------------- the file


def test_the_document_reads_back_and_is_byte_stable():
    text = document(spec(0.8))
    assert text == document(spec(0.8)) and text.startswith("# a comment\n")
    data = tomllib.loads(text)
    assert data["precursor"]["arrange"] == "drawn"
    back = parse_precursor(data, base=Path("."), default_name="x")
    assert back.name == "g" and [u.pop for u in back.units] == [1, 1, 1]
    assert back.sheet.ribbon_width == 1.5


@pytest.mark.parametrize("k_bo", [0.7, 1.0, 2.0])
def test_its_sheet_meshes_in_one_piece(k_bo, tmp_path):
    """Read back, no outline has a sliver edge at a Bezier joint (equal pieces put a
    sample a rounding error from each joint, on the slit line x = 0), and the 3D
    mesh is one connected piece, gripped at the middle of each straight end (a
    sliver there had cut the mesh in two along x = 0)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from kirigami_cli.app.sources import load_source
    from kirigami_cli.geometry.sheet_mesh import mesh_precursor

    back = parse_precursor(tomllib.loads(document(spec(k_bo))), base=Path("."), default_name="g")
    for unit in back.units:
        ring = np.vstack([unit.outline, unit.outline[:1]])
        assert np.hypot(*np.diff(ring, axis=0).T).min() > 1e-3
    (tmp_path / "g.toml").write_text(document(spec(k_bo)))
    mesh = mesh_precursor(load_source(tmp_path / "g.toml").precursor, 1)
    tri, n = mesh.triangles, len(mesh.vertices)
    graph = coo_matrix((np.ones(tri.size), (np.repeat(tri[:, 0], 3), tri.ravel())), shape=(n, n))
    assert connected_components(graph, directed=False)[0] == 1
    for x in (-15.0, 15.0):
        ys = mesh.vertices[np.abs(mesh.vertices[:, 0] - x) < 1e-9, 1]
        assert ys.min() == pytest.approx(-spec(k_bo).centre_offset)
        assert ys.max() == pytest.approx(spec(k_bo).centre_offset)


def test_the_document_refuses_what_it_cannot_write():
    with pytest.raises(ValueError, match="pop"):
        precursor_document("g", "", [([], "sideways")], {})
    with pytest.raises(ValueError, match="finite"):
        precursor_document("g", "", [], {"thickness": math.inf})


# ------------------------------------------------------------------ command


def test_gripper_writes_its_file_and_the_cut_files_design_would(cli, tmp_path):
    """NAME.toml, then the same DXF that `kirigami design NAME.toml` writes."""
    out = cli("gripper", "1.2", "-o", tmp_path / "a")
    assert out.code == 0, out.stderr
    assert out.stdout.startswith("gripper k_bo = 1.2: end units ellipses 30 x 36 mm")
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == [f"gripper-k1.2.{ext}" for ext in ("dxf", "json", "svg", "toml")]
    again = cli("design", tmp_path / "a" / "gripper-k1.2.toml", "-o", tmp_path / "b")
    assert again.code == 0, again.stderr
    dxf = "gripper-k1.2.dxf"
    assert (tmp_path / "a" / dxf).read_bytes() == (tmp_path / "b" / dxf).read_bytes()


@pytest.mark.parametrize(
    "args, message",
    [
        (["0.1"], "K_BO: must be >= 0.2, not 0.1"),
        (["1", "--width", "-3"], "--width: must be > 0, not -3"),
        (["1", "--thickness", "0"], "--thickness: must be > 0, not 0"),
        (["1", "--material", "cardboard"], "--material: unknown material 'cardboard'"),
        (["1", "--strain", "0.3,0.1"], "--strain: '0.3,0.1' is neither a strain"),
        (["1", "--strain", "0.3:0.1:3"], "--strain: the strains of a gripper's sweep must"),
    ],
)
def test_bad_input_is_one_line_and_writes_nothing(cli, tmp_path, args, message):
    out = cli("gripper", *args, "-o", tmp_path)
    assert out.code == 2
    assert len(out.error_lines) == 1 and out.error_lines[0].startswith(
        f"kirigami: error: {message}"
    )
    assert out.stderr.strip() == out.error_lines[0]
    assert list(tmp_path.iterdir()) == []


def test_a_small_gripper_closes_in_the_3d_model(cli, tmp_path):
    """A half-size gripper (15 mm, k_bo 1) at eps 0.1 and 0.2: it folds a little
    more at the larger strain, its tips stay apart, and the CSV has both rows."""
    out = cli(
        "gripper", "1", "--width", "15", "--gap", "4", "--strain", "0.1:0.2:2", "-o", tmp_path
    )
    assert out.code == 0, out.stderr
    rows = (tmp_path / "gripper-k1-closing.csv").read_text().splitlines()
    assert rows[0].startswith("strain,closing_angle_deg,tip_gap_mm,tips_touch")
    values = [list(map(float, r.split(","))) for r in rows[1:]]
    assert [v[0] for v in values] == [0.1, 0.2]
    assert 0.0 < values[0][1] < values[1][1] < 180.0
    assert all(v[3] == 0 for v in values) and all(v[2] > 5.0 for v in values)
    assert "the tips do not touch up to eps 0.2" in out.stdout


def test_a_sweep_the_3d_model_cannot_finish_keeps_the_strains_it_reached(monkeypatch):
    """The 3D model gives up past the first strain (a half-size gripper): that
    strain's closing is kept with predict's warnings for it, the reason is a
    warning naming where the closing stops, and a sweep that reaches no strain
    at all is the model's error."""
    from kirigami_cli.app import gripper_run, predict_run
    from kirigami_cli.errors import DesignError

    real = predict_run.shell_sweep

    def gives_up(src, strains, **kwargs):
        if strains[0] > 0.1:
            raise DesignError(f"the 3D model could not follow the sheet past eps = {strains[0]:g}")
        yield from real(src, strains[:1], **kwargs)
        raise DesignError(f"the 3D model could not follow the sheet past eps = {strains[0]:g}")

    monkeypatch.setattr(predict_run, "shell_sweep", gives_up)
    small = {"width": 15.0, "gap": 4.0}
    run = gripper_run.run_gripper(1.0, strains=[0.1, 0.2], **small)
    (closing,) = run.closing
    assert closing.strain == 0.1 and 0.0 < closing.angle < 90.0
    assert run.warnings[-1] == (
        "the 3D model could not follow the sheet past eps = 0.1: closing reported up to eps 0.1"
    )
    assert "the tips do not touch up to eps 0.1" in run.summary()
    with pytest.raises(DesignError, match="past eps = 0.2"):
        gripper_run.run_gripper(1.0, strains=[0.2], **small)


def test_the_3d_models_warnings_are_predicts(cli, tmp_path):
    """The circles at eps 0.3 in the same words as `kirigami predict` of their file:
    bands past PET's limit."""
    out = cli("gripper", "1", "--width", "15", "--gap", "4", "--strain", "0.3", "-o", tmp_path)
    assert out.code == 0, out.stderr
    again = cli(
        "predict",
        tmp_path / "gripper-k1.toml",
        "--strain",
        "0.3",
        "--model",
        "shell",
        "--grip",
        "jaw",
        "-o",
        tmp_path / "p",
    )
    assert again.code == 0, again.stderr
    warned = [line for line in out.stderr.splitlines() if line.startswith("kirigami: warning:")]
    assert warned and warned == [
        line for line in again.stderr.splitlines() if line.startswith("kirigami: warning:")
    ]


@pytest.mark.slow
def test_in_the_3d_model_a_flatter_gripper_closes_further():
    """The model's design rule (docs/gripper-rule.csv, about 25 s): at eps 0.2 the
    k_bo = 0.5 gripper closes to about 64 degrees, the circles (k_bo = 1) to about
    35. The paper's trend is the other way (README, "The gripper's design rule"):
    this pins the model's, so a change to it is seen."""
    from kirigami_cli.app.gripper_run import run_gripper

    flat, circles = (run_gripper(k, strains=[0.1, 0.2]).closing[-1] for k in (0.5, 1.0))
    assert flat.angle == pytest.approx(64.3, abs=2.0)
    assert circles.angle == pytest.approx(34.9, abs=2.0)
    assert flat.tip_gap < circles.tip_gap and not flat.touching(0.127)
