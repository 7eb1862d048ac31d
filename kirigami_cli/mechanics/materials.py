"""Sheet materials: presets and the checks on bending strain.

Moduli in MPa (N/mm^2); strains dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Linear-elastic sheet material.

    Attributes
    ----------
    name : str
    youngs_modulus : float
        MPa.
    poisson : float
        Poisson's ratio, in (-1, 0.5].
    allowable_strain : float
        Peak bending strain above which the design gets a warning (fatigue, creep).
    limit_strain : float
        Peak bending strain above which the design is refused (yield or fracture).
    default_thickness : float or None
        mm; used when the target gives no thickness.
    overstrain : str
        What to expect where the peak bending strain passes ``allowable_strain``
        (ends the warning).
    """

    name: str
    youngs_modulus: float
    poisson: float
    allowable_strain: float
    limit_strain: float
    default_thickness: float | None = None
    overstrain: str = "expect fatigue or permanent set there"

    def strain_level(self, peak: float) -> str | None:
        """``"limit"`` past ``limit_strain``, ``"allowable"`` past ``allowable_strain``,
        else None: the one place both are compared with a peak bending strain."""
        if peak > self.limit_strain:
            return "limit"
        if peak > self.allowable_strain:
            return "allowable"
        return None


#: Presets. PET: the paper's sheet (DuPont Teijin film, E = 3.5 GPa, nu = 0.38,
#: t = 0.127 mm). Its tensile yield strain is about 3 % (yield stress ~100 MPa), so
#: above 3 % a ribbon takes a permanent set (the paper tolerates moderate plasticity);
#: past 10 % ribbons crease and slit tips tear, and the design is refused.
#:
#: PDMS: the elastomer of the paper's knee heater (Fig. 8), a PDMS kirigami sheet
#: carrying a silver-nanowire (AgNW) heating network; Sylgard 184 at 10:1 has
#: E ~ 1.8 MPa and is nearly incompressible (nu 0.49). The bulk rubber survives
#: far more strain than the heater does: the nanowire network sits at the surface,
#: where the bending strain peaks, and its resistance rises as the strain opens
#: the junctions between wires, which makes the heating uneven. Hence a warning
#: above 10 % (the heater's resistance should stay nearly constant, as the paper's
#: does to ~1 % over a 90 degree knee bend) and a refusal above 50 %, where such
#: networks lose much of their conductance and slit tips in PDMS start to tear
#: (a notch tears far below the bulk's ~100 % elongation at break). Default
#: thickness 0.5 mm: the ribbons must stay several thicknesses wide to buckle out
#: of plane rather than sideways, and bending strain grows with thickness.
#: A bare PDMS sheet (no heater) tolerates more: give a custom material table.
PRESETS: dict[str, Material] = {
    "PET": Material("PET", 3500.0, 0.38, 0.03, 0.10, 0.127, "expect some permanent set there"),
    "PDMS": Material(
        "PDMS",
        1.8,
        0.49,
        0.10,
        0.50,
        0.5,
        "a silver-nanowire heating layer there would lose conductance and heat unevenly",
    ),
}
