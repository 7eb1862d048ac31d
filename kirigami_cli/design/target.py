"""What a validated target file says: the shape, the sheet, a flat precursor.

Pure data, built by :mod:`kirigami_cli.io.target_file` where the file enters;
everything downstream trusts it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kirigami_cli.mechanics.materials import Material


@dataclass(frozen=True)
class Sheet:
    """Sheet and cut parameters (mm)."""

    material: Material
    thickness: float
    ribbon_width: float | None
    ribbon_count: int | None
    cut_width: float
    boundary_width: float
    #: Slits shorter than this are not cut (mm); None: 4 ribbon widths, below which
    #: a ribbon is a plate, not a slender elastica.
    min_slit_length: float | None = None
    #: Narrowest ribbon of the graded ends (mm); None: a constant pitch to the ends
    #: (:func:`~kirigami_cli.geometry.precursor.build_precursor`).
    end_ribbon_width: float | None = None


@dataclass(frozen=True)
class Target:
    """A validated target shape.

    Attributes
    ----------
    name : str
    backbone : ndarray, shape (n, 2) or None
        Ribbon apex profile (x, z) in the X-Z plane, x increasing, z >= 0 (mm).
    boundary : ndarray, shape (n, 2) or None
        Deformed outline in the X-Y plane (mm): the upper half (y >= 0, x increasing)
        unless ``boundary_closed``.
    boundary_closed : bool
        True if ``boundary`` is a whole closed outline (last point == first).
    apex_to_chord : float or None
        h/c of the representative geodesic, when given as a number.
    geodesic : ndarray, shape (n, 2) or None
        Sampled representative geodesic (y, z), a full cross-section, when given as a curve.
    sheet : Sheet
    samples : int
        Arc-length samples per curve.
    reference : dict
        Published values to compare with (``[reference]``: ``eps_re``, ``source``),
        printed beside ours; empty if the file gives none.
    """

    name: str
    description: str
    backbone: np.ndarray | None = field(repr=False)
    boundary: np.ndarray | None = field(repr=False)
    boundary_closed: bool
    apex_to_chord: float | None
    geodesic: np.ndarray | None = field(repr=False)
    sheet: Sheet
    samples: int
    source: str = ""
    reference: dict = field(default_factory=dict)


@dataclass(frozen=True)
class UnitSpec:
    """One unit of a multi-unit sheet, in sheet coordinates.

    Attributes
    ----------
    outline : ndarray, shape (n, 2)
        Closed outline, first point not repeated (mm).
    pop : int
        Side its ribbons buckle to: +1 up (+z), -1 down, 0 left to the mechanics.
    """

    outline: np.ndarray = field(repr=False)
    pop: int


@dataclass(frozen=True)
class PrecursorSpec:
    """A flat sheet given directly (the paper's basic precursors, or any outline).

    Attributes
    ----------
    name : str
    outline : ndarray, shape (n, 2)
        Closed outline in the X-Y plane, first point not repeated (mm); of a
        multi-unit sheet, the units' union.
    sheet : Sheet
    units : tuple of UnitSpec
        The units, each with its own slit family; empty for a sheet of one outline.
    arrange : {"row", "column", "drawn"}
        The units side by side along X (``row``), stacked along Y (``column``) or
        where they are drawn (``drawn``); but in a row each unit has its own slit
        family and band (``Precursor.stacked_units``).
    """

    name: str
    description: str
    outline: np.ndarray = field(repr=False)
    sheet: Sheet
    units: tuple[UnitSpec, ...] = ()
    arrange: str = "row"
    knee: KneeSpec | None = None


@dataclass(frozen=True)
class KneeSpec:
    """A knee the sheet is bonded to at its four corners (the paper's knee heater).

    Attributes
    ----------
    radius : float
        The leg's radius at the knee (mm).
    bend_radius : float
        Radius of the leg axis's arc through the bending joint (mm).
    angles : tuple of float
        Flexion angles to show the sheet at, increasing (degrees).
    bond_radius : float
        Radius of each bonded patch (mm).
    bonds : {"corners", "ends"}
        Where the patches are: the outline's four corners, or its ends' middles.
    """

    radius: float
    bend_radius: float
    angles: tuple[float, ...]
    bond_radius: float
    bonds: str = "corners"

    def as_dict(self) -> dict:
        return {
            "radius_mm": self.radius,
            "bend_radius_mm": self.bend_radius,
            "angles_deg": list(self.angles),
            "bond_radius_mm": self.bond_radius,
            "bonds": self.bonds,
        }


@dataclass(frozen=True)
class LayerSpec:
    """One layer of a stack: a flat sheet, the strain it is set at, where it turns.

    Attributes
    ----------
    precursor : PrecursorSpec
        The layer's sheet (its own outline and slits; one laser file).
    strain : float
        Grip-to-grip strain the layer is stretched to and set at before stacking.
    turn : float
        Angle (degrees, counter-clockwise seen from above) the layer is turned by
        about the stack's axis, through its left grip.
    """

    precursor: PrecursorSpec
    strain: float
    turn: float


@dataclass(frozen=True)
class StackSpec:
    """Layers cut separately, each stretched and set, then stacked on one axis (the
    paper's flower): bottom layer first.

    Attributes
    ----------
    name, description : str
    layers : tuple of LayerSpec
    sheet : Sheet
        The sheet every layer is cut from.
    """

    name: str
    description: str
    layers: tuple[LayerSpec, ...]
    sheet: Sheet
