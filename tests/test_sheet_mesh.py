"""The 3D model's mesh covers exactly the sheet's material."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

from kirigami_cli.errors import MethodRefused
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.geometry.sheet_mesh import mesh_precursor
from kirigami_cli.mechanics.forward import basic_precursor


def material(p):
    slots = shapely.union_all(
        [
            shapely.box(s.x - p.cut_width / 2, s.y_start, s.x + p.cut_width / 2, s.y_end)
            for s in p.slits
        ]
    )
    return p.polygon.difference(slots)


@pytest.mark.parametrize("kind", ["circle", "square", "biconcave"])
@pytest.mark.parametrize("refinement", [1, 2])
@pytest.mark.parametrize("mirrored", [False, True])
def test_triangles_tile_the_material(kind, refinement, mirrored):
    p = basic_precursor(kind)
    mesh = mesh_precursor(p, refinement, mirrored=mirrored)
    tris = shapely.polygons(mesh.vertices[mesh.triangles])
    covered = shapely.union_all(tris)
    mat = material(p)
    # what is left over is the polygonal chord of the curved outline between vertex lines
    assert covered.symmetric_difference(mat).area < 2e-3 * mat.area
    # no triangle reaches into a slot or overlaps another
    assert mesh.area == pytest.approx(covered.area, rel=1e-9)
    v = mesh.vertices[mesh.triangles]
    cross = (v[:, 1, 0] - v[:, 0, 0]) * (v[:, 2, 1] - v[:, 0, 1]) - (v[:, 1, 1] - v[:, 0, 1]) * (
        v[:, 2, 0] - v[:, 0, 0]
    )
    assert np.all(cross > 0)


def test_refinement_closes_the_outline_gap():
    p = basic_precursor("circle")
    gaps = [material(p).area - mesh_precursor(p, r).area for r in (1, 2, 3)]
    assert gaps[0] > gaps[1] > gaps[2] > 0


def test_centre_lines_run_along_each_ribbon():
    p = basic_precursor("circle")
    mesh = mesh_precursor(p, 1)
    assert len(mesh.centre_lines) == len(p.ribbons)
    for ribbon, line in zip(p.ribbons, mesh.centre_lines, strict=True):
        pts = mesh.vertices[line]
        assert np.allclose(pts[:, 0], ribbon.x)
        assert pts[0, 1] == pytest.approx(ribbon.y_start)
        assert pts[-1, 1] == pytest.approx(ribbon.y_end)
        assert np.all(np.diff(pts[:, 1]) > 0)
    # every ribbon's triangles lie between its two slots
    centroid = mesh.vertices[mesh.triangles].mean(axis=1)
    for ribbon in p.ribbons:
        mine = centroid[mesh.ribbon_of == ribbon.index]
        assert np.all(np.abs(mine[:, 0] - ribbon.x) < 0.5 * ribbon.width)


def test_outer_loop_is_the_outline():
    p = basic_precursor("square")
    mesh = mesh_precursor(p, 1)
    loop = mesh.vertices[mesh.outer_loop]
    ring = shapely.Polygon(loop)
    assert ring.exterior.is_ccw
    assert ring.area == pytest.approx(p.polygon.area, rel=1e-9)


def test_a_sheet_a_vertical_line_crosses_twice_is_refused():
    # a half annulus opening to -X: a line X = 5 crosses it above and below the hole
    t = np.linspace(0, np.pi, 60)
    outer = np.column_stack([20 * np.sin(t), 20 * np.cos(t)])[::-1]
    inner = np.column_stack([10 * np.sin(t), 10 * np.cos(t)])
    outline = np.vstack([outer, inner])
    p = build_precursor(outline, ribbon_width=1.5, cut_width=0.2, boundary_width=0.75)
    with pytest.raises(MethodRefused, match="crosses this outline 2 times"):
        mesh_precursor(p, 1)


def test_a_sheet_of_stacked_units_is_meshed_round_every_slot():
    from pathlib import Path

    from kirigami_cli.design.flat_sheet import make_precursor_design
    from kirigami_cli.io.documents import load_document

    p = make_precursor_design(
        load_document(Path(__file__).parent.parent / "designs" / "gripper.toml")
    ).precursor
    assert p.stacked and len({round(s.x, 9) for s in p.slits}) < len(p.slits)
    mesh = mesh_precursor(p, 1)
    tris = shapely.polygons(mesh.vertices[mesh.triangles])
    covered = shapely.union_all(tris)
    mat = material(p)
    assert covered.symmetric_difference(mat).area < 2e-3 * mat.area
    assert mesh.area == pytest.approx(covered.area, rel=1e-9)
    # every vertex is used (the 3D model's Hessian needs each on its diagonal)
    assert np.array_equal(np.unique(mesh.triangles), np.arange(len(mesh.vertices)))
    # each ribbon's centre line and triangles lie in its own unit
    centroid = mesh.vertices[mesh.triangles].mean(axis=1)
    for ribbon, line in zip(p.ribbons, mesh.centre_lines, strict=True):
        unit = shapely.Polygon(p.stacked_units[ribbon.unit])
        pts = mesh.vertices[line]
        assert pts[0, 1] == pytest.approx(ribbon.y_start)
        assert pts[-1, 1] == pytest.approx(ribbon.y_end)
        assert all(unit.covers(shapely.Point(q)) for q in pts)
        mine = centroid[mesh.ribbon_of == ribbon.index]
        assert mine.size and np.all(np.abs(mine[:, 0] - ribbon.x) < 0.5 * ribbon.width)
        assert np.all((mine[:, 1] > ribbon.y_start) & (mine[:, 1] < ribbon.y_end))


@pytest.mark.parametrize("kind", ["circle", "square", "biconcave"])
@pytest.mark.parametrize("refinement", [1, 2])
def test_a_sheet_symmetric_about_the_x_axis_has_mirror_image_vertices(kind, refinement):
    mesh = mesh_precursor(basic_precursor(kind), refinement)
    image = mesh.mirror
    assert image is not None
    v = mesh.vertices
    assert np.allclose(v[image], v * [1.0, -1.0], atol=1e-9)
    assert np.array_equal(image[image], np.arange(len(v)))


def test_a_lopsided_sheet_has_no_mirror():
    outline = np.array([[-10.0, -6.0], [10.0, -6.0], [10.0, 9.0], [-10.0, 9.0]])
    p = build_precursor(outline, ribbon_width=1.5, cut_width=0.2, boundary_width=1.0)
    assert mesh_precursor(p, 1).mirror is None


@pytest.mark.parametrize("kind", ["circle", "square", "biconcave"])
@pytest.mark.parametrize("refinement", [1, 2])
def test_a_mirrored_mesh_has_mirror_image_triangles_and_the_default_does_not(kind, refinement):
    p = basic_precursor(kind)
    faces = {}
    for mirrored in (False, True):
        mesh = mesh_precursor(p, refinement, mirrored=mirrored)
        image = mesh.mirror
        assert image is not None
        own = {tuple(sorted(t)) for t in mesh.triangles.tolist()}
        faces[mirrored] = sum(tuple(sorted(t)) not in own for t in image[mesh.triangles].tolist())
        if mirrored:
            # the axis is a line of vertices on every column
            v = mesh.vertices
            xs = np.unique(np.round(v[:, 0], 9))
            assert np.array_equal(np.unique(np.round(v[np.abs(v[:, 1]) < 1e-12, 0], 9)), xs)
    assert faces[True] == 0 and faces[False] > 0


@pytest.mark.parametrize("name", ["face", "gripper", "wave"])
def test_a_mirrored_mesh_of_a_multi_unit_sheet_covers_the_same_material(name):
    """Stacked units, corner lines and a wave's rows: the mirrored layout meshes the
    same material as the default one, every triangle with its mirror image."""
    from conftest import DESIGNS

    from kirigami_cli.app.sources import load_source

    p = load_source(DESIGNS / f"{name}.toml").precursor
    plain, mirrored = mesh_precursor(p, 1), mesh_precursor(p, 1, mirrored=True)
    assert mirrored.area == pytest.approx(plain.area, rel=1e-12)
    own = {tuple(sorted(t)) for t in mirrored.triangles.tolist()}
    assert all(tuple(sorted(t)) in own for t in mirrored.mirror[mirrored.triangles].tolist())
    assert len(mirrored.centre_lines) == len(plain.centre_lines)
