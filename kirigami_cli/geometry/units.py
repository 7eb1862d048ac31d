"""Multi-unit sheets: units side by side along X, or stacked along Y.

Side by side (:func:`lay_out_units`), each unit's slits are laid in its own
outline by the single-sheet rules
(:func:`~kirigami_cli.geometry.precursor.build_precursor`); the sheet is the
units' union, whose neighbouring units share one boundary band. The material
between the last slit of one unit and the first of the next is a ribbon of the
sheet too (a wide one: the joint), attached to the band like the others.

Stacked (:func:`lay_out_stack`), the units share one slit grid along X (one
pitch, so the slits of units above one another line up) and each keeps the
grid's slits that cross its own inner region: every unit has its own slit
family and its own band, and a shared band where two units meet.
Coordinates in mm, X the stretch axis.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Polygon
from shapely.ops import unary_union

from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.outline import ccw_ring
from kirigami_cli.geometry.precursor import (
    Precursor,
    Slit,
    build_precursor,
    inner_region,
    slit_grid,
    vertical_spans,
)

__all__ = ["UnitLayout", "joined_outline", "lay_out_stack", "lay_out_units"]


def joined_outline(outlines: list[np.ndarray]) -> np.ndarray | None:
    """The counter-clockwise outline (first point not repeated) of the union of
    ``outlines`` (each (n, 2), mm), or None if they do not join into one piece."""
    union = unary_union([Polygon(o).buffer(0) for o in outlines])
    if union.geom_type != "Polygon" or len(union.interiors) > 0:
        return None
    # (the union repeats a vertex where two units' outlines meet: ccw_ring drops it)
    return ccw_ring(union)


@dataclass(frozen=True)
class UnitLayout:
    """A multi-unit sheet laid out.

    Attributes
    ----------
    precursor : Precursor
        The whole sheet: the union outline and every unit's slits.
    unit_of_ribbon : ndarray of int, shape (r,)
        The unit each ribbon of ``precursor.ribbons`` belongs to; -1 for a joint
        (the ribbon between two units).
    """

    precursor: Precursor
    unit_of_ribbon: np.ndarray = field(repr=False)

    def ribbon_pop(self, unit_pop: list[int] | tuple[int, ...]) -> np.ndarray:
        """Per ribbon, the side of its unit (+1 up, -1 down, 0 left to the
        mechanics); 0 at the joints, which the neighbours' pops carry along."""
        sides = np.asarray(unit_pop, dtype=np.int64)
        return np.where(self.unit_of_ribbon >= 0, sides[self.unit_of_ribbon], 0)


def lay_out_units(
    outline: np.ndarray,
    unit_outlines: list[np.ndarray],
    *,
    ribbon_width: float,
    cut_width: float,
    boundary_width: float,
    min_slit_length: float | None = None,
) -> UnitLayout:
    """Lay each unit's slits in its own outline and join them into one sheet.

    Parameters
    ----------
    outline : ndarray, shape (n, 2)
        The sheet's outline (the units' union, :func:`joined_outline`), mm.
    unit_outlines : list of ndarray, shape (k, 2)
        Each unit's outline in sheet coordinates, left to right, mm.
    ribbon_width, cut_width, boundary_width, min_slit_length : float
        As for :func:`~kirigami_cli.geometry.precursor.build_precursor`.

    Raises
    ------
    DesignError
        If a unit has no room for two slits.
    """
    xs: list[float] = []
    unit_of_slit: list[int] = []
    for k, unit in enumerate(unit_outlines):
        laid = build_precursor(
            unit,
            ribbon_width=ribbon_width,
            cut_width=cut_width,
            boundary_width=boundary_width,
            min_slit_length=min_slit_length,
        )
        xs.extend(s.x for s in laid.slits)
        unit_of_slit.extend([k] * len(laid.slits))
    order = np.argsort(xs, kind="stable")
    slit_x = np.asarray(xs)[order]
    slit_unit = np.asarray(unit_of_slit)[order]
    sheet = build_precursor(
        outline,
        ribbon_width=ribbon_width,
        cut_width=cut_width,
        boundary_width=boundary_width,
        slit_x=slit_x,
    )
    if len(sheet.slits) != slit_x.size:
        raise ValueError("a unit's slit does not cross the joined sheet's inner region")
    by_x = {round(float(x), 9): int(u) for x, u in zip(slit_x, slit_unit, strict=True)}
    units = []
    slits = sheet.slits
    for ribbon in sheet.ribbons:
        left = max(s.x for s in slits if s.x < ribbon.x)
        right = min(s.x for s in slits if s.x > ribbon.x)
        a, b = by_x[round(left, 9)], by_x[round(right, 9)]
        units.append(a if a == b else -1)
    return UnitLayout(sheet, np.asarray(units, dtype=np.int64))


def lay_out_stack(
    outline: np.ndarray,
    unit_outlines: list[np.ndarray],
    *,
    ribbon_width: float,
    cut_width: float,
    boundary_width: float,
    min_slit_length: float | None = None,
) -> UnitLayout:
    """Lay one slit grid across units stacked along Y (or placed as drawn), each
    keeping the grid's slits inside its own inner region.

    Arguments as for :func:`lay_out_units` (the units in any order); the result's
    precursor has ``stacked_units``, and ribbons numbered unit by unit.

    Raises
    ------
    DesignError
        If a unit has no room for two slits.
    """
    if min_slit_length is None:
        min_slit_length = ribbon_width
    # one grid across the whole sheet, centred as a single sheet's; each unit keeps
    # the slits that leave a ribbon width inside its own band at either end
    xs = slit_grid(inner_region(Polygon(outline), boundary_width), ribbon_width, cut_width)
    margin = ribbon_width + 0.5 * cut_width - 1e-9
    cuts: list[tuple[float, float, float, int]] = []
    for k, unit in enumerate(unit_outlines):
        inner = inner_region(Polygon(unit), boundary_width)
        lo, _, hi, _ = inner.bounds
        own = 0
        mine = xs[(xs >= lo + margin) & (xs <= hi - margin)]
        for x, span in zip(mine, vertical_spans(inner, mine), strict=True):
            if span is not None and span[1] - span[0] >= min_slit_length:
                cuts.append((float(x), span[0], span[1], k))
                own += 1
        if own < 2:
            raise DesignError(
                f"unit {k + 1} of the stack has room for {own} slit(s) on the sheet's grid, "
                "fewer than two; make it wider or the ribbons narrower"
            )
    cuts.sort(key=lambda c: (c[0], c[1]))
    for (x, _, top, k), (x2, bottom, _, k2) in zip(cuts[:-1], cuts[1:], strict=True):
        if abs(x2 - x) < 1e-9 and bottom < top + 0.5 * boundary_width:
            # units overlapping by far more than a band (the arcs of a curved seam are
            # sampled: a gap a hair under one band is as designed)
            raise DesignError(
                f"units {min(k, k2) + 1} and {max(k, k2) + 1} of the stack overlap by more "
                f"than the boundary width ({boundary_width:g} mm): at x = {x:.4g} mm their "
                "slits come closer than half a band; overlap neighbouring units by the "
                "boundary width only"
            )
    slits = tuple(Slit(i, x, a, b, k) for i, (x, a, b, k) in enumerate(cuts))
    sheet = Precursor(
        outline=ccw_ring(Polygon(outline)),
        slits=slits,
        ribbon_width=ribbon_width,
        cut_width=cut_width,
        boundary_width=boundary_width,
        stacked_units=tuple(ccw_ring(Polygon(u)) for u in unit_outlines),
    )
    units = np.array([r.unit for r in sheet.ribbons], dtype=np.int64)
    return UnitLayout(sheet, units)
