"""A flat sheet given directly (a ``[precursor]`` file) laid out as a design.

No target and no eps_re: the outline, or the units, get their slits by the same
sheet rules as a target's design (:func:`~kirigami_cli.design.pipeline.ribbon_width`,
:func:`~kirigami_cli.design.pipeline.min_slit_length`), and the report describes
the cut sheet, its units and, for a sheet on a knee, its ``[knee]`` table.
"""

from __future__ import annotations

import numpy as np

from kirigami_cli import __version__
from kirigami_cli.design.pipeline import Design, end_ribbon_width, min_slit_length, ribbon_width
from kirigami_cli.design.report import layout_report
from kirigami_cli.design.target import PrecursorSpec
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.geometry.units import lay_out_stack, lay_out_units

__all__ = ["make_precursor_design"]


def make_precursor_design(spec: PrecursorSpec) -> Design:
    """Lay out a flat sheet given directly (a ``[precursor]`` file): no target, no eps_re.

    Parameters
    ----------
    spec : PrecursorSpec
    """
    sheet = spec.sheet
    width = ribbon_width(sheet, spec.outline)
    layout: dict = {
        "ribbon_width": width,
        "cut_width": sheet.cut_width,
        "boundary_width": sheet.boundary_width,
        "min_slit_length": min_slit_length(sheet, width),
    }
    pop = None
    units_report = []
    if spec.units:
        lay_out = lay_out_units if spec.arrange == "row" else lay_out_stack
        laid = lay_out(spec.outline, [u.outline for u in spec.units], **layout)
        precursor = laid.precursor
        pop = tuple(int(p) for p in laid.ribbon_pop([u.pop for u in spec.units]))
        side = {1: "up", -1: "down", 0: "auto"}
        for k, unit in enumerate(spec.units):
            units_report.append(
                {
                    "index": k,
                    "x_range_mm": [
                        float(unit.outline[:, 0].min()),
                        float(unit.outline[:, 0].max()),
                    ],
                    "y_range_mm": [
                        float(unit.outline[:, 1].min()),
                        float(unit.outline[:, 1].max()),
                    ],
                    "pop": side[unit.pop],
                    "ribbons": [int(r) for r in np.flatnonzero(laid.unit_of_ribbon == k)],
                }
            )
            if spec.arrange != "row":
                # what predict needs to tell stacked units' slits apart in the cut file
                units_report[-1]["outline_mm"] = unit.outline.tolist()
    else:
        precursor = build_precursor(
            spec.outline, **layout, end_ribbon_width=end_ribbon_width(sheet, width)
        )
    report = {
        "kirigami_cli_version": __version__,
        "name": spec.name,
        "kind": "precursor",
        **layout_report(precursor, sheet),
        "warnings": [],
    }
    if spec.units:
        report["units"] = units_report
        report["arrange"] = spec.arrange
    if spec.knee is not None:
        report["knee"] = spec.knee.as_dict()
    return Design(spec, None, precursor, report, ribbon_pop=pop)
