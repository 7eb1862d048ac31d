"""geometry/units.py: multi-unit sheets laid out side by side along X."""

import numpy as np
import pytest
from shapely.geometry import LineString, Polygon

from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.geometry.units import joined_outline, lay_out_units

SHEET = {"ribbon_width": 1.5, "cut_width": 0.2, "boundary_width": 0.75, "min_slit_length": 1.5}


def rectangle(x0: float, width: float = 20.0, half_height: float = 12.0) -> np.ndarray:
    return np.array(
        [
            [x0, -half_height],
            [x0 + width, -half_height],
            [x0 + width, half_height],
            [x0, half_height],
        ]
    )


def row(n: int, overlap: float = 0.75) -> list[np.ndarray]:
    return [rectangle(k * (20.0 - overlap)) for k in range(n)]


def test_units_overlapping_by_a_band_join_into_one_outline():
    units = row(3)
    ring = joined_outline(units)
    assert ring is not None
    poly = Polygon(ring)
    assert poly.exterior.is_ccw
    assert poly.area == pytest.approx(3 * 20.0 * 24.0 - 2 * 0.75 * 24.0, rel=1e-12)
    assert poly.bounds == pytest.approx((0.0, -12.0, 58.5, 12.0))


def test_units_that_do_not_touch_do_not_join():
    assert joined_outline([rectangle(0.0), rectangle(21.0)]) is None


def test_every_unit_keeps_its_own_slit_family_and_joints_sit_between():
    units = row(3)
    laid = lay_out_units(joined_outline(units), units, **SHEET)
    alone = [build_precursor(u, **SHEET) for u in units]
    assert [s.x for s in laid.precursor.slits] == pytest.approx(
        [s.x for p in alone for s in p.slits]
    )
    ribbons = laid.precursor.ribbons
    assert laid.unit_of_ribbon.shape == (len(ribbons),)
    for r, unit in zip(ribbons, laid.unit_of_ribbon, strict=True):
        if unit >= 0:
            lo, hi = units[unit][:, 0].min(), units[unit][:, 0].max()
            assert lo < r.x < hi
    # one joint between each pair of neighbours, wider than the ribbons
    joints = [r for r, u in zip(ribbons, laid.unit_of_ribbon, strict=True) if u < 0]
    assert len(joints) == 2
    assert all(j.width > SHEET["ribbon_width"] for j in joints)
    # the units' ribbons come in order along X
    owned = [u for u in laid.unit_of_ribbon if u >= 0]
    assert owned == sorted(owned) and set(owned) == {0, 1, 2}


def test_ribbon_pop_follows_the_units_and_leaves_the_joints_to_the_mechanics():
    units = row(3)
    laid = lay_out_units(joined_outline(units), units, **SHEET)
    pop = laid.ribbon_pop([1, -1, 0])
    expect = np.select([laid.unit_of_ribbon == 0, laid.unit_of_ribbon == 1], [1, -1], default=0)
    np.testing.assert_array_equal(pop, expect)
    assert set(pop[laid.unit_of_ribbon < 0]) == {0}


# -- units stacked along Y -------------------------------------------------------


def gripper_units():
    """The bundled gripper's three units: circles below and above a biconcave bridge."""
    from pathlib import Path

    from kirigami_cli.io.documents import load_document

    spec = load_document(Path(__file__).parent.parent / "designs" / "gripper.toml")
    return spec.outline, [u.outline for u in spec.units], spec


def test_stacked_units_share_one_slit_grid_and_keep_their_own_families():
    from kirigami_cli.geometry.precursor import inner_region
    from kirigami_cli.geometry.units import lay_out_stack

    outline, units, spec = gripper_units()
    assert spec.arrange == "drawn"
    sheet = dict(SHEET, boundary_width=spec.sheet.boundary_width)
    laid = lay_out_stack(outline, units, **sheet)
    p = laid.precursor
    assert p.stacked and len(p.stacked_units) == 3
    pitch = sheet["ribbon_width"] + sheet["cut_width"]
    xs = np.array(sorted({round(s.x, 9) for s in p.slits}))
    # one grid: every slit X is on it, and units above one another share it
    np.testing.assert_allclose(np.diff(xs), pitch, rtol=1e-9)
    by_unit = [{round(s.x, 9) for s in p.slits if s.unit == k} for k in range(3)]
    assert by_unit[0] & by_unit[1] & by_unit[2]
    for k, unit in enumerate(units):
        inner = inner_region(Polygon(unit), sheet["boundary_width"])
        for s in (s for s in p.slits if s.unit == k):
            # inside its own unit's inner region, its ends on that region's edge
            assert inner.buffer(1e-6).contains(LineString([(s.x, s.y_start), (s.x, s.y_end)]))
    # ribbons come unit by unit, each between two of its own unit's slits
    np.testing.assert_array_equal(laid.unit_of_ribbon, [r.unit for r in p.ribbons])
    assert list(laid.unit_of_ribbon) == sorted(laid.unit_of_ribbon)
    for r in p.ribbons:
        own = [s.x for s in p.slits if s.unit == r.unit]
        assert any(a < r.x < b for a, b in zip(own[:-1], own[1:], strict=True))
        assert r.width == pytest.approx(sheet["ribbon_width"])


def test_stacked_units_are_joined_by_one_band_where_they_meet():
    from kirigami_cli.geometry.units import lay_out_stack

    outline, units, spec = gripper_units()
    w_b = spec.sheet.boundary_width
    p = lay_out_stack(outline, units, **dict(SHEET, boundary_width=w_b)).precursor
    # on the middle line the circles' slits and the bridge's stop short of each
    # other by the shared band, 1 mm: no slit runs from one unit into the next
    middle = sorted((s for s in p.slits if abs(s.x - 0.0) < 1e-6), key=lambda s: s.y_start)
    assert [s.unit for s in middle] == [0, 1, 2]
    gaps = [b.y_start - a.y_end for a, b in zip(middle[:-1], middle[1:], strict=True)]
    assert gaps == pytest.approx([w_b, w_b], abs=1e-3)  # the arcs are sampled polylines


def test_a_stacked_unit_without_room_for_two_slits_is_refused():
    from kirigami_cli.errors import DesignError
    from kirigami_cli.geometry.units import lay_out_stack

    low = rectangle(0.0, width=30.0)
    tiny = rectangle(13.0, width=3.0, half_height=4.0) + [0.0, 15.25]
    ring = joined_outline([low, tiny])
    with pytest.raises(DesignError, match="unit 2 of the stack has room for"):
        lay_out_stack(ring, [low, tiny], **SHEET)


# -- stacked units: invariants over random stacks ----------------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _diamond(cx: float, cy: float, half: float) -> np.ndarray:
    return np.array([[cx - half, cy], [cx, cy - half], [cx + half, cy], [cx, cy + half]])


@settings(max_examples=25, deadline=None, derandomize=True, database=None)
@given(
    widths=st.lists(st.floats(8.0, 30.0), min_size=2, max_size=4),
    heights=st.lists(st.floats(6.0, 20.0), min_size=4, max_size=4),
    shift=st.floats(-3.0, 3.0),
    diamonds=st.booleans(),
)
def test_any_joined_stack_is_laid_and_meshed_round_every_slot(widths, heights, shift, diamonds):
    """Random columns of rectangles (or of diamonds) overlapping by the band: every
    slit lies in its own unit's inner region on the one grid, every ribbon between
    two of its unit's slits, and the 3D model's mesh tiles the material."""
    import shapely

    from kirigami_cli.errors import DesignError
    from kirigami_cli.geometry.precursor import inner_region
    from kirigami_cli.geometry.sheet_mesh import mesh_precursor
    from kirigami_cli.geometry.units import lay_out_stack

    w_b = SHEET["boundary_width"]
    units, y = [], 0.0
    for k, width in enumerate(widths):
        h = heights[k]
        if diamonds:
            units.append(_diamond(shift * (k % 2), y + 0.5 * h, 0.5 * width))
            y += 0.5 * h + 0.5 * width - 2 * w_b  # the next one overlaps this one
        else:
            x0 = shift * (k % 2) - 0.5 * width
            units.append(rectangle(x0, width, 0.5 * h) + [0.0, y + 0.5 * h])
            y += h - w_b
    ring = joined_outline(units)
    if ring is None:
        return  # not one sheet: the file reader refuses it (tested above)
    try:
        laid = lay_out_stack(ring, units, **SHEET)
    except DesignError:
        return  # a unit too small for two slits: refused with the reason (tested above)
    p = laid.precursor
    pitch = SHEET["ribbon_width"] + SHEET["cut_width"]
    xs = np.array(sorted({round(s.x, 9) for s in p.slits}))
    steps = np.diff(xs) / pitch
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    for k, unit in enumerate(units):
        inner = inner_region(Polygon(unit), SHEET["boundary_width"]).buffer(1e-6)
        for s in (s for s in p.slits if s.unit == k):
            assert inner.contains(LineString([(s.x, s.y_start), (s.x, s.y_end)]))
    for r in p.ribbons:
        own = [s.x for s in p.slits if s.unit == r.unit]
        assert any(a < r.x < b for a, b in zip(own[:-1], own[1:], strict=True))
    try:
        mesh = mesh_precursor(p, 1)
    except Exception as exc:  # only the documented refusal: a re-entrant outline
        from kirigami_cli.errors import MethodRefused

        assert isinstance(exc, MethodRefused), exc
        return
    slots = shapely.union_all(
        [
            shapely.box(s.x - 0.5 * p.cut_width, s.y_start, s.x + 0.5 * p.cut_width, s.y_end)
            for s in p.slits
        ]
    )
    material = p.polygon.difference(slots)
    covered = shapely.union_all(shapely.polygons(mesh.vertices[mesh.triangles]))
    assert covered.symmetric_difference(material).area < 5e-3 * material.area
    assert mesh.area == pytest.approx(covered.area, rel=1e-9)
    assert np.array_equal(np.unique(mesh.triangles), np.arange(len(mesh.vertices)))


def test_units_overlapping_by_far_more_than_a_band_are_refused():
    from kirigami_cli.errors import DesignError
    from kirigami_cli.geometry.units import lay_out_stack

    low = rectangle(0.0, width=30.0, half_height=10.0)
    high = low + [0.0, 10.0]  # overlapping it by half its height, not by a band
    with pytest.raises(DesignError, match=r"^units 1 and 2 of the stack overlap by more than"):
        lay_out_stack(joined_outline([low, high]), [low, high], **SHEET)
