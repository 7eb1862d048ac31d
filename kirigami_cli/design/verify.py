"""Check a design by running the forward model on its own precursor.

The check is described in docs/forward-model.md, section 4.

The precursor is stretched to its eps_re by the forward model, and the predicted
backbone, outline and surface are compared with the target's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from kirigami_cli.defaults import BOUNDARY_SAMPLES, GRIP
from kirigami_cli.design.metrics import (
    ShapeError,
    cross_section_deviation,
    end_floor,
    outline_deviation,
    shape_error,
    surface_distance_bound,
    target_surface_mesh,
)
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.geometry.sampling import sample_triangles
from kirigami_cli.mechanics import forward
from kirigami_cli.tolerances import SURFACE_SPACING

if TYPE_CHECKING:
    from kirigami_cli.mechanics.shell import ShellPrediction


@dataclass(frozen=True)
class TargetShape:
    """The target in the form the comparison needs.

    Attributes
    ----------
    backbone : ndarray, shape (n, 2)
        (x, z) of the ribbon apexes, x increasing (mm).
    upper : ndarray, shape (k, 2)
        Upper half of the outline (x, y), x increasing (mm).
    m : float
        Elastica parameter of the cross-sections.
    """

    backbone: np.ndarray = field(repr=False)
    upper: np.ndarray = field(repr=False)
    m: float

    @property
    def length(self) -> float:
        """Grip-to-grip length along X (mm)."""
        return float(np.ptp(self.upper[:, 0]))

    @cached_property
    def surface_samples(self) -> np.ndarray:
        """Points on the target surface, :data:`SURFACE_SPACING` apart, (p, 3) (mm):
        made once, however many predictions are measured against them."""
        verts, faces = target_surface_mesh(self.backbone, self.upper, self.m)
        return sample_triangles(verts, faces, SURFACE_SPACING)


@dataclass(frozen=True)
class Verification:
    """A forward prediction of a design and its deviation from the target.

    The deviation (:attr:`error`) is measured on first use: an optimizer that
    needs only the apexes and the outline of a trial does not pay for the
    surface distance, nor one that needs only the outline error
    (:attr:`boundary_max`) to turn a trial down.
    """

    model: str
    strain: float
    target: TargetShape = field(repr=False)
    prediction: forward.Prediction | ShellPrediction = field(repr=False)
    shift_x: float
    cap_lengths: tuple[float, float] = (0.0, 0.0)

    @cached_property
    def error(self) -> ShapeError:
        """The prediction against the target, grips aligned (:func:`compare`)."""
        curves = self.prediction.ribbon_curves(33) + np.array([self.shift_x, 0.0, 0.0])
        return shape_error(
            self.target.backbone,
            self.target.upper,
            self.target.surface_samples,
            self.predicted_apex(),
            self.predicted_upper(),
            self.surface_samples,
            cross_section=cross_section_deviation(curves, self.target.upper, self.target.m),
        )

    @cached_property
    def surface_samples(self) -> np.ndarray:
        """Points on the whole predicted sheet (ribbons, band and solid ends),
        :data:`SURFACE_SPACING` apart, in the target frame, (s, 3) (mm)."""
        verts, faces = self.prediction.surface_mesh(samples=33, include_boundary=True)
        verts = verts + np.array([self.shift_x, 0.0, 0.0])
        return sample_triangles(verts, faces, SURFACE_SPACING)

    def closer_than(
        self, other: Verification, places: Sequence[tuple[float, float, float]] = ()
    ) -> bool:
        """Whether this prediction's surface distance is below ``other``'s (the
        same target): ``error.score < other.error.score``, exactly, but where a
        lower bound already says no
        (:func:`~kirigami_cli.design.metrics.surface_distance_bound`, a few ms
        each), without measuring this one's surface distance (tens of ms).

        The bound is taken at the place of ``other``'s largest distance, then at
        each of ``places`` (x, y, z in the target frame, mm: where similar sheets
        had theirs), until one says no."""
        if other.target is not self.target:
            raise ValueError("closer_than compares two predictions of the same target")
        limit = other.error.surface_max
        # each place once, other's own first
        for place in dict.fromkeys([other.error.surface_max_at, *places]):
            if (
                surface_distance_bound(self.target.surface_samples, self.surface_samples, place)
                >= limit
            ):
                return False
        return self.error.score < other.error.score

    @property
    def measured(self) -> bool:
        """Whether the surface distance (:attr:`error`) has been measured yet."""
        return "error" in self.__dict__

    @cached_property
    def boundary_max(self) -> float:
        """The outline error alone (mm), ``error.boundary_max`` without the
        surface distance: a search's outline rule tests this first."""
        return float(outline_deviation(self.target.upper, self.predicted_upper()).max())

    @cached_property
    def end_floor(self) -> float:
        """What the sheet's solid ends alone keep it from the target (mm): the
        surface distance were all else on the target (:func:`metrics.end_floor`)."""
        ends = (float(self.target.upper[0, 0]), float(self.target.upper[-1, 0]))
        return end_floor(self.target.surface_samples, ends, self.cap_lengths)[0]

    def end_floor_note(self) -> str:
        """One line: the end floor beside the headline."""
        length = self.target.length
        return (
            f"its solid ends alone (flat beyond the outermost slits, {self.cap_lengths[0]:.3g} "
            f"and {self.cap_lengths[1]:.3g} mm long) keep it {self.end_floor:.3g} mm "
            f"({100.0 * self.end_floor / length:.2f} %) from the target"
        )

    def predicted_apex(self) -> np.ndarray:
        """Predicted (x, z) of each ribbon apex in the target frame, shape (r, 2) (mm)."""
        apex = self.prediction.front_profile().copy()
        apex[:, 0] += self.shift_x
        return apex

    def predicted_upper(self) -> np.ndarray:
        """Upper half of the predicted outer outline in the target frame, (q, 2) (mm)."""
        upper = outer_upper(self.prediction)
        upper[:, 0] += self.shift_x
        return upper

    def as_dict(self) -> dict:
        out = {"model": self.model, "strain": self.strain}
        out.update(self.error.as_dict())
        out["end_floor_mm"] = self.end_floor
        out["end_floor_percent"] = 100.0 * self.end_floor / self.target.length
        out["cap_lengths_mm"] = [float(c) for c in self.cap_lengths]
        # from the predicted per-ribbon m, not the mapping's shared one
        out["peak_bending_strain"] = float(self.prediction.peak_bending_strain)
        out["buckled_ribbons"] = int(np.count_nonzero(self.prediction.buckled))
        out["ribbons"] = int(self.prediction.buckled.size)
        size = getattr(self.prediction, "grip_size", None)  # the 3D model's; planar grips are fixed
        if size is not None:
            out["grip"] = getattr(self.prediction, "grip", None)
            out["grip_size_mm"] = float(size)
            out["sway_mm"] = getattr(self.prediction, "sway", None)
        return out


def outer_upper(prediction: forward.Prediction | ShellPrediction) -> np.ndarray:
    """Upper half of the predicted outer outline (the 3D model's own outline; the
    planar models' boundary centre line offset by w_b / 2)."""
    return upper_half(prediction.outer_outline())


def verify(
    target: TargetShape,
    precursor: Precursor,
    strain: float,
    *,
    youngs_modulus: float,
    poisson: float,
    thickness: float,
    model: str = "energy",
    boundary_samples: int = BOUNDARY_SAMPLES,
    start: forward.Prediction | None = None,
    grip: str = GRIP,
    grip_size: float | None = None,
) -> Verification:
    """Predict ``precursor`` at ``strain`` and measure it against ``target``.

    ``model="shell"`` predicts with the 3D model of the whole sheet (refinement
    1, held by ``grip`` of ``grip_size``, see
    :class:`~kirigami_cli.mechanics.shell.ShellModel`) instead of a planar model,
    whose grips are fixed.

    Raises
    ------
    DesignError
        If the forward model cannot reach the strain.
    """
    if model == "shell":
        from kirigami_cli.mechanics.shell import ShellModel, shell_prediction

        sheet = ShellModel(
            precursor,
            youngs_modulus=youngs_modulus,
            poisson=poisson,
            thickness=thickness,
            grip=grip,
            grip_size=grip_size,
        )
        return compare(target, shell_prediction(sheet, sheet.solve(strain)), precursor.cap_lengths)
    pred = forward.predict(
        precursor,
        strain,
        model=model,
        youngs_modulus=youngs_modulus,
        poisson=poisson,
        thickness=thickness,
        boundary_samples=boundary_samples,
        start=start,
    )
    return compare(target, pred, precursor.cap_lengths)


def compare(
    target: TargetShape,
    pred: forward.Prediction | ShellPrediction,
    cap_lengths: tuple[float, float] = (0.0, 0.0),
) -> Verification:
    """Deviation of a prediction from the target, grips aligned at the same mid-point;
    ``cap_lengths`` are the precursor's solid ends (for the end floor)."""
    x_pred = pred.boundary[:, 0]
    shift = 0.5 * (target.upper[0, 0] + target.upper[-1, 0]) - 0.5 * (x_pred.min() + x_pred.max())
    return Verification(pred.model, float(pred.strain), target, pred, float(shift), cap_lengths)
