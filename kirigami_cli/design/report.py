"""What a design's JSON report says: the cut sheet, the mapping, the peak bending strain.

Pure numerics: the report is a dict; writing it is :mod:`kirigami_cli.io.export`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kirigami_cli import __version__
from kirigami_cli.design.inverse import Mapping
from kirigami_cli.design.target import Target
from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.mechanics import elastica


@dataclass(frozen=True)
class PeakBending:
    """The largest bending strain of the ribbons at eps_re.

    Attributes
    ----------
    strain : float
        Peak bending strain ``t * kappa_max / 2`` (dimensionless).
    ribbon : int
        Index of the ribbon that carries it; -1 for the boundary band (the 3D
        model's peak can be there).
    x : float
        That ribbon's X (mm).
    source : str
        How it was found: from the verified prediction's own per-ribbon m, or
        estimated with the mapping's shared m.
    """

    strain: float
    ribbon: int
    x: float
    source: str

    @property
    def place(self) -> str:
        """Where, in words: a ribbon, or (``ribbon == -1``) the boundary band."""
        if self.ribbon < 0:
            return f"in the boundary band (x = {self.x:.2f} mm)"
        return f"in ribbon {self.ribbon} (x = {self.x:.2f} mm)"


def grip_distance(precursor: Precursor, eps_re: float) -> tuple[float, float]:
    """Distance between the grips, the outline's X-extremes (mm): flat and at ``eps_re``."""
    x0 = float(precursor.outline[:, 0].min())
    x1 = float(precursor.outline[:, 0].max())
    return x1 - x0, (x1 - x0) * (1 + eps_re)


def layout_report(precursor: Precursor, sheet) -> dict:
    """The part of a report that describes the cut sheet (mm)."""
    ribbons = precursor.ribbons
    width, height = precursor.size
    mat = sheet.material
    return {
        "sheet": {
            "width_mm": width,
            "height_mm": height,
            "bounds_mm": list(precursor.bounds),
            "material": mat.name,
            "youngs_modulus_mpa": mat.youngs_modulus,
            "poisson": mat.poisson,
            "thickness_mm": sheet.thickness,
            "ribbon_width_mm": precursor.ribbon_width,
            "cut_width_mm": precursor.cut_width,
            "boundary_width_mm": precursor.boundary_width,
        },
        "slit_count": len(precursor.slits),
        "ribbon_count": len(ribbons),
        "ribbon_lengths_mm": [r.length for r in ribbons],
        "ribbon_widths_mm": [r.width for r in ribbons],
        "ribbon_x_mm": [r.x for r in ribbons],
        "total_cut_length_mm": precursor.total_cut_length,
    }


def peak_bending(target: Target, mapping: Mapping, precursor: Precursor, check=None):
    """The ribbons' peak bending strain at eps_re (a :class:`PeakBending`).

    From the verified prediction's own per-ribbon m when ``check`` (a
    Verification) is given, else estimated with the mapping's m shared by every
    ribbon (pessimistic: the prediction's short end ribbons buckle less than the
    geodesic).

    Raises
    ------
    DesignError
        If the layout has no ribbons.
    """
    thickness = target.sheet.thickness
    ribbons = precursor.ribbons
    if not ribbons:
        raise DesignError("the layout has no ribbons between its slits")
    lengths = np.array([r.length for r in ribbons])
    # Bending strain scales with 1/length, so short ribbons carry the peak.
    strains = elastica.peak_bending_strain(mapping.m, lengths, thickness)
    source = "estimated with the shared m"
    ribbon_x = np.array([r.x for r in ribbons])
    if check is not None and check.prediction.model == "shell":
        # the 3D model's peak over ribbons and band, away from grips and slit tips
        pred = check.prediction
        worst = int(np.argmax(pred.ribbon_peak_bending))
        where = pred.peak_band if pred.peak_band.value > pred.peak_ribbons.value else None
        source = "from the verified 3D prediction"
        if where is not None and where.x is not None:
            return PeakBending(float(pred.peak_bending_strain), -1, float(where.x), source)
        x = float(check.predicted_apex()[worst, 0])
        return PeakBending(float(pred.peak_bending_strain), worst, x, source)
    if check is not None:
        pred = check.prediction
        strains = elastica.peak_bending_strain(pred.m, pred.length, thickness)
        ribbon_x = check.predicted_apex()[:, 0]
        source = "from the verified prediction"
    worst = int(np.argmax(strains))
    return PeakBending(float(strains[worst]), worst, float(ribbon_x[worst]), source)


def design_report(
    target: Target,
    mapping: Mapping,
    precursor: Precursor,
    check=None,
    *,
    bending: PeakBending | None = None,
) -> tuple[dict, list]:
    """The JSON report of a design, and warnings for the user.

    The peak bending strain (``bending``, default :func:`peak_bending`) is checked
    against the material.

    Lengths in mm, strains dimensionless, angles in degrees where named ``_deg``.

    Raises
    ------
    DesignError
        If the peak bending strain exceeds the material's limit.
    """
    sheet = target.sheet
    if bending is None:
        bending = peak_bending(target, mapping, precursor, check)
    worst, peak = bending.ribbon, bending.strain
    warnings = []
    mat = sheet.material
    level = mat.strain_level(peak)
    if level == "limit":
        raise DesignError(
            f"peak bending strain {100 * peak:.2f} % {bending.place} exceeds the "
            f"{mat.name} limit of {100 * mat.limit_strain:g} %; use a thinner sheet "
            "or a larger min_slit_length"
        )
    if level == "allowable":
        warnings.append(
            f"peak bending strain {100 * peak:.2f} % {bending.place} is above the {mat.name} "
            "allowable "
            f"{100 * mat.allowable_strain:g} %: {mat.overstrain}"
        )
    fit = mapping.geodesic_fit
    flat, stretched = grip_distance(precursor, mapping.eps_re)
    report = {
        "kirigami_cli_version": __version__,
        "name": target.name,
        "method": mapping.method,
        "eps_re": mapping.eps_re,
        "eta_x": mapping.eta_x,
        "eta_y": mapping.eta_y,
        "m": mapping.m,
        "apex_to_chord": mapping.apex_to_chord,
        "chord_ratio": 1.0 / mapping.eta_y,
        "end_angle_deg": float(np.degrees(elastica.end_angle(mapping.m))),
        "geodesic_fit": None
        if fit is None
        else {
            "residual_rms_mm": fit.residual_rms,
            "residual_max_mm": fit.residual_max,
            "chord_mm": fit.chord,
            "n_points": fit.n_points,
        },
        "boundary_source": "derived from backbone and geodesic"
        if mapping.boundary_derived
        else "given",
        "grip_distance_mm": {"flat": flat, "stretched": stretched},
        **layout_report(precursor, sheet),
        "peak_bending_strain": peak,
        "peak_bending_strain_ribbon": worst,
        "peak_bending_strain_source": bending.source,
        "reference": dict(target.reference),
        "warnings": warnings,
    }
    return report, warnings
