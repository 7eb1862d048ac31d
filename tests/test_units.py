"""geometry/units.py: multi-unit sheets laid out side by side along X."""

import numpy as np
import pytest
from shapely.geometry import Polygon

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
