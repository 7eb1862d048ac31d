"""``kirigami gripper``: a gripper of the family, laid out, and how far it closes.

:func:`run_gripper` writes the gripper of :mod:`kirigami_cli.design.gripper` as a
``[precursor]`` file, designs it as ``kirigami design`` does (the same DXF, SVG
and report) and, given strains, predicts it with the 3D model (one sweep) and
measures its closing angle and the gap between its tips at each.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kirigami_cli.app.design_run import DesignRun, run_design
from kirigami_cli.defaults import KNOWN_ERROR
from kirigami_cli.design.gripper import (
    GripperSpec,
    closing_angle,
    far_tips,
    gripper_spec,
    gripper_units,
)
from kirigami_cli.errors import DesignError
from kirigami_cli.io.inputs import check_name
from kirigami_cli.io.precursor_file import precursor_document

__all__ = ["GRIPPER_SHEET", "GripperRun", "run_gripper"]

#: The bundled gripper's sheet (designs/gripper.toml): PET, 1.5 mm ribbons.
GRIPPER_SHEET: dict[str, float | str] = {
    "material": "PET",
    "thickness": 0.127,
    "ribbon_width": 1.5,
    "cut_width": 0.2,
    "boundary_width": 1.0,
    "min_slit_length": 1.5,
}


@dataclass(frozen=True)
class Closing:
    """How far the gripper has closed at one strain (3D model)."""

    strain: float
    #: Degrees: 0 flat, 180 with the tips together (:func:`closing_angle`).
    angle: float
    #: Distance between the two far tips (mm).
    tip_gap: float
    #: Peak strain in the boundary band (fraction) and the grip force (N).
    band_strain: float
    grip_force: float

    def touching(self, thickness: float) -> bool:
        """Whether the tips have met: within a sheet thickness, or folded past each other."""
        return self.tip_gap <= thickness or self.angle >= 180.0


@dataclass(frozen=True)
class GripperRun:
    """A gripper laid out (``design``), its file's text, and its closing (if predicted)."""

    spec: GripperSpec
    name: str
    text: str
    design: DesignRun
    closing: tuple[Closing, ...]
    grip: str
    thickness: float
    #: Why the 3D model stopped before the last strain asked for ("" if it did not).
    stopped: str = ""
    #: What ``predict`` warns of for the strains reached (material, contact, rolling).
    model_warnings: tuple[str, ...] = ()

    def files(self, directory: Path, formats) -> dict[Path, str | bytes]:
        """NAME.toml, the design's files and, after a prediction, NAME-closing.csv."""
        out: dict[Path, str | bytes] = {directory / f"{self.name}.toml": self.text}
        out.update(self.design.files(directory, formats))
        if self.closing:
            out[directory / f"{self.name}-closing.csv"] = self.csv()
        return out

    def csv(self) -> str:
        """The closing against strain: one row a strain."""
        rows = ["strain,closing_angle_deg,tip_gap_mm,tips_touch,band_strain_pct,grip_force_n"]
        for c in self.closing:
            rows.append(
                f"{c.strain:.6g},{c.angle:.3f},{c.tip_gap:.4f},{int(c.touching(self.thickness))},"
                f"{100 * c.band_strain:.3f},{c.grip_force:.5g}"
            )
        return "\n".join(rows) + "\n"

    @property
    def first_touch(self) -> float | None:
        """The first strain of the sweep at which the tips touch, if any."""
        return next((c.strain for c in self.closing if c.touching(self.thickness)), None)

    def summary(self) -> str:
        a, b = self.spec.semi_axes
        lines = [
            f"gripper k_bo = {self.spec.k_bo:g}: end units ellipses {2 * a:g} x {2 * b:g} mm "
            f"(tip curvature {self.spec.k_bo / a:.4g} 1/mm), {self.spec.gap:g} mm apart",
            self.design.summary(),
        ]
        if self.closing:
            lines.append(
                f"  closing (3D model, {self.grip} grips, known error {KNOWN_ERROR['shell']:g} % "
                "of length; 0 flat, 180 tips together):"
            )
            for c in self.closing:
                touch = ", tips touch" if c.touching(self.thickness) else ""
                lines.append(
                    f"    eps {c.strain:.3g}: {c.angle:.1f} deg, tips {c.tip_gap:.1f} mm apart"
                    f"{touch}; band strain {100 * c.band_strain:.1f} %, grip force "
                    f"{c.grip_force:.3g} N"
                )
            if self.first_touch is None:
                lines.append(f"  the tips do not touch up to eps {self.closing[-1].strain:.3g}")
        return "\n".join(lines)

    @property
    def warnings(self) -> tuple[str, ...]:
        out = self.design.warnings + self.model_warnings
        if not self.stopped:
            return out
        last = self.closing[-1].strain
        return (*out, f"{self.stopped}: closing reported up to eps {last:g}")


def run_gripper(
    k_bo: float,
    *,
    width: float = 30.0,
    gap: float = 8.0,
    name: str | None = None,
    sheet: dict | None = None,
    strains: list[float] | None = None,
    grip: str = "jaw",
) -> GripperRun:
    """Make, lay out and (with ``strains``) predict one gripper of the family.

    Parameters
    ----------
    k_bo : float
        Normalised boundary curvature of the end units (:mod:`~kirigami_cli.design.gripper`).
    width, gap : float
        The sheet's length along the stretch and the end units' distance (mm).
    name : str, optional
        File stem; default ``gripper-k<k_bo>``.
    sheet : dict, optional
        ``[sheet]`` keys replacing :data:`GRIPPER_SHEET`'s (None values ignored).
    strains : list of float, optional
        Strains of the 3D prediction's sweep, increasing; none: no prediction.
    grip : str
        The 3D model's grip (``jaw``: the bridge's end edges held straight).

    Raises
    ------
    InputError
        For a parameter out of range (named), as the file readers do.
    DesignError
        If the sheet cannot be laid out or the 3D model finds no equilibrium.
    """
    values = dict(GRIPPER_SHEET)
    if (sheet or {}).get("material") is not None:
        del values["thickness"]  # another material: its preset's thickness
    values.update({k: v for k, v in (sheet or {}).items() if v is not None})
    spec = gripper_spec(k_bo, width, gap, values["boundary_width"], values["ribbon_width"])
    name = check_name(name or f"gripper-k{spec.k_bo:g}", field="name")
    comments = (
        f"A gripper of kirigami's family (kirigami gripper {spec.k_bo:g} --width "
        f"{spec.width:g} --gap {spec.gap:g}): two elliptical end units, semi-axes",
        f"{0.5 * spec.width:g} mm along the stretch (X) and k_bo times that across it,",
        "bridged by a biconcave unit; stretched along X by the bridge's straight end edges.",
        f"Analyse:  kirigami predict {name}.toml --strain 0.3 --model shell --grip jaw -o out",
    )
    units = [(segments, "up") for segments in gripper_units(spec)]
    description = f"gripper of normalised boundary curvature k_bo = {spec.k_bo:g}"
    text = precursor_document(name, description, units, values, comments=comments)
    closing: tuple[Closing, ...] = ()
    stopped = ""
    model_warnings: tuple[str, ...] = ()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{name}.toml"
        path.write_text(text, encoding="utf-8")
        design = run_design(path)
        if strains:
            closing, stopped, model_warnings = _closing(path, strains, grip)
    thickness = design.design.target.sheet.thickness
    return GripperRun(spec, name, text, design, closing, grip, thickness, stopped, model_warnings)


def _closing(path: Path, strains: list[float], grip: str):
    """The closing at each strain the 3D model reaches, why it stopped (or ""), and
    what ``predict`` would warn of for those strains (material, contact, rolling)."""
    from kirigami_cli.app.predict_run import PredictionRun, shell_sweep
    from kirigami_cli.app.sources import load_source
    from kirigami_cli.geometry.contact import sheet_contacts

    src = load_source(path)
    predictions: list = []
    stopped = ""
    try:
        for p in shell_sweep(src, strains, grip=grip):
            predictions.append(p)
    except DesignError as exc:
        if not predictions:
            raise
        stopped = str(exc)
    out = []
    for p in predictions:
        upper, lower = far_tips(p.outline, p.outline_rest)
        gap = float(np.linalg.norm(upper - lower))
        angle = closing_angle(upper, lower)
        out.append(Closing(p.strain, angle, gap, p.peak_band.value, p.grip_force))
    contacts = tuple(sheet_contacts(predictions[-1], src.precursor, src.thickness))
    run = PredictionRun(src, "shell", tuple(predictions), contacts=contacts)
    return tuple(out), stopped, run.warnings
