"""A sheet bonded to a bending knee (a ``[precursor]`` file with a ``[knee]`` table).

:func:`predict_knee` lays the sheet on the straight leg, bonds its four corners
(or its ends' middles) and follows the knee's flexion through the file's angles in the 3D model
(:mod:`kirigami_cli.mechanics.shell.knee`, which states what it assumes about the
knee); the :class:`KneeRun` renders its files as strings/bytes only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kirigami_cli.defaults import MESH_REFINEMENT
from kirigami_cli.design.flat_sheet import make_precursor_design
from kirigami_cli.design.target import PrecursorSpec
from kirigami_cli.errors import InputError
from kirigami_cli.mechanics.shell.knee import Knee, KneeMeasure, KneeModel, measure

__all__ = ["KneeRun", "predict_knee"]


@dataclass(frozen=True)
class KneeRun:
    """The sheet on the knee at each flexion angle of its file.

    Attributes
    ----------
    spec : PrecursorSpec
        The sheet, with its ``knee``.
    measures : tuple of KneeMeasure
        One per angle, in the file's order.
    triangles : ndarray of int, shape (f, 3)
        The mesh's triangles.
    """

    spec: PrecursorSpec
    measures: tuple[KneeMeasure, ...]
    triangles: np.ndarray = field(repr=False)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def warnings(self) -> tuple[str, ...]:
        mat = self.spec.sheet.material
        out = []
        worst = max(self.measures, key=lambda m: m.edge_strain)
        level = mat.strain_level(worst.edge_strain)
        if level is not None:
            limit = mat.limit_strain if level == "limit" else mat.allowable_strain
            what = "limit" if level == "limit" else "allowable"
            out.append(
                f"the outline between the bonds stretches {100 * worst.edge_strain:.3g} % "
                f"at {worst.angle:g} degrees, past the {mat.name} {what} of {100 * limit:g} %: "
                "held where it is bonded, its band cannot straighten out and must stretch"
            )
        for where in ("ribbons", "band"):
            worst = max(self.measures, key=lambda m: getattr(m, f"peak_{where}").value)
            peak = getattr(worst, f"peak_{where}")
            level = mat.strain_level(peak.value)
            if level == "limit":
                out.append(
                    f"peak strain {100 * peak.value:.3g} % in the {where} at {worst.angle:g} "
                    f"degrees is past the {mat.name} limit of {100 * mat.limit_strain:g} %"
                )
            elif level == "allowable":
                out.append(
                    f"peak strain {100 * peak.value:.3g} % in the {where} at {worst.angle:g} "
                    f"degrees is above the {mat.name} allowable {100 * mat.allowable_strain:g} %: "
                    f"{mat.overstrain}"
                )
        return tuple(out)

    def _rows(self) -> list[dict[str, Any]]:
        return [
            {
                "angle_deg": m.angle,
                "skin_strain": m.skin_strain,
                "gap_median_mm": m.gap_median,
                "gap_p95_mm": m.gap_p95,
                "gap_max_mm": m.gap_max,
                "area_on_skin": m.on_skin,
                "peak_strain_ribbons": m.peak_ribbons.value,
                "peak_strain_ribbons_at_mm": [m.peak_ribbons.x, m.peak_ribbons.y],
                "peak_strain_band": m.peak_band.value,
                "peak_strain_band_at_mm": [m.peak_band.x, m.peak_band.y],
                "peak_strain_at_bonds": m.peak_bonds.value,
                "edge_strain": m.edge_strain,
                "energy_nmm": m.energy,
            }
            for m in self.measures
        ]

    def report(self) -> dict[str, Any]:
        knee = self.spec.knee
        assert knee is not None
        return {
            "name": self.name,
            "kind": "knee",
            "model": "shell",
            # the ladder's known error is of sheets between grips; on a knee it is not
            # measured (the contact is a penalty, the knee a model of one)
            "model_known_error_pct": None,
            "material": self.spec.sheet.material.name,
            "thickness_mm": self.spec.sheet.thickness,
            "knee": knee.as_dict(),
            "assumes": (
                "the leg a tube round an axis that bends on an arc through the joint; "
                f"rigid skin; the sheet bonded at its {_WHERE[knee.bonds]}, free elsewhere but "
                "kept out of the leg; no friction, gravity or adhesion between the bonds"
            ),
            "angles": self._rows(),
            "warnings": list(self.warnings),
        }

    def files(self, directory: Path, formats) -> dict[Path, str | bytes]:
        """NAME-knee-<deg>.{ply,obj,stl} per angle, NAME-knee.png, then NAME-knee.json."""
        from kirigami_cli.io.export import report_listing
        from kirigami_cli.io.export.knee import knee_png
        from kirigami_cli.io.export.mesh import mesh_texts

        out: dict[Path, str | bytes] = {}
        for m in self.measures:
            texts = mesh_texts(
                f"{self.name}-knee-{m.angle:g}", m.positions, self.triangles, formats
            )
            out |= {directory / name: text for name, text in texts.items()}
        if "png" in formats:
            knee = self.spec.knee
            assert knee is not None
            out[directory / f"{self.name}-knee.png"] = knee_png(
                [(m.positions, m.gap, m.angle) for m in self.measures],
                self.triangles,
                Knee(knee.radius, knee.bend_radius),
                title=f"{self.name} on a knee bending {self._span()}, 3D model",
            )
        if "json" in formats:
            out[directory / f"{self.name}-knee.json"] = report_listing(self.report(), out)
        return out

    def _span(self) -> str:
        first, last = self.measures[0].angle, self.measures[-1].angle
        return f"{first:g} -> {last:g} degrees"

    def summary(self) -> str:
        knee = self.spec.knee
        assert knee is not None
        lines = [
            f"{self.name}: on a knee (leg radius {knee.radius:g} mm, joint bend radius "
            f"{knee.bend_radius:g} mm) bending {self._span()}, bonded at its {_WHERE[knee.bonds]} "
            "(3D model with the leg as an obstacle; its error on a knee is not measured)"
        ]
        for m in self.measures:
            lines.append(
                f"  {m.angle:g} deg: skin stretched {100 * m.skin_strain:.1f} %; sheet off "
                f"the skin by {_mm(m.gap_median)} mm (median), {_mm(m.gap_p95)} (95 %), "
                f"{_mm(m.gap_max)} (most), {100 * m.on_skin:.0f} % of it on the skin; peak "
                f"strain {100 * m.peak_ribbons.value:.2f} % ribbons, "
                f"{100 * m.peak_band.value:.2f} % band, {100 * m.peak_bonds.value:.2f} % "
                f"beside the bonds; edges stretched {100 * m.edge_strain:.1f} %"
            )
        return "\n".join(lines)


_WHERE = {"corners": "four corners", "ends": "ends' middles"}


def _mm(value: float) -> str:
    """A distance to 0.01 mm, a hair inside the skin (the contact penalty's) shown as 0."""
    return f"{round(value, 2) + 0.0:.2f}"


def predict_knee(
    spec: PrecursorSpec,
    strains: list[float] | None = None,
    *,
    model: str = "shell",
    refinement: int = MESH_REFINEMENT,
    buckling: bool = False,
) -> KneeRun:
    """Follow the sheet on its knee through the ``[knee]`` table's angles.

    Raises
    ------
    InputError
        If a strain, a planar model or the buckling sequence is asked for: the
        knee sets the stretch, and only the 3D model has a knee.
    DesignError
        If the model cannot follow the sheet to an angle.
    """
    knee = spec.knee
    if knee is None:
        raise ValueError("the sheet has no [knee] table")
    if strains is not None:
        raise InputError(
            "the knee stretches this sheet (knee.angles in its file): leave it out",
            field="strain",
        )
    if model not in ("shell", "auto"):
        raise InputError(
            f"only the 3D model has a knee, not the {model} model: use --model shell",
            field="model",
        )
    if buckling:
        raise InputError("the buckling sequence is of a sheet between grips", field="buckling")
    precursor = make_precursor_design(spec).precursor
    mat, t = spec.sheet.material, spec.sheet.thickness
    sim = KneeModel(
        precursor,
        Knee(knee.radius, knee.bend_radius),
        youngs_modulus=mat.youngs_modulus,
        poisson=mat.poisson,
        thickness=t,
        bond_radius=knee.bond_radius,
        bonds=knee.bonds,
        refinement=refinement,
    )
    measures = tuple(measure(sim, sim.solve(math.radians(a))) for a in knee.angles)
    return KneeRun(spec, measures, sim.mesh.triangles)
