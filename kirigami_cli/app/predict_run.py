"""`kirigami predict` without the command line: load, sweep, and render the results.

Renders strings/bytes only; :func:`kirigami_cli.io.export.write_outputs` writes them.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from kirigami_cli.app.sources import Source, load_source
from kirigami_cli.defaults import (
    BOUNDARY_SAMPLES,
    GRIP,
    KNOWN_ERROR,
    LADDER,
    MESH_REFINEMENT,
    MODEL,
    TOLERANCE,
)
from kirigami_cli.design.verify import Verification, compare
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.contact import Contact, describe_contacts, sheet_contacts
from kirigami_cli.mechanics import forward
from kirigami_cli.mechanics.buckling import BucklingSequence, buckling_sequence

if TYPE_CHECKING:
    from kirigami_cli.mechanics.shell import ShellPrediction

#: A planar model's prediction or the 3D model's: the same views, and more from the 3D.
AnyPrediction = Any


@dataclass(frozen=True)
class PredictionRun:
    """Predictions of one source over one or more strains.

    Attributes
    ----------
    source : Source
    model : str
    predictions : tuple of Prediction
        One per strain, in the order asked.
    buckling : BucklingSequence or None
        Onset strain of every ribbon, when asked for.
    check : Verification or None
        The last prediction against the target, when the source has one.
    contacts : tuple of Contact
        Ribbons of the last prediction that touch or pass through each other.
    """

    source: Source
    model: str
    predictions: tuple[AnyPrediction, ...] = field(repr=False)
    buckling: BucklingSequence | None = field(default=None, repr=False)
    check: Verification | None = field(default=None, repr=False)
    auto: bool = False
    contacts: tuple[Contact, ...] = ()

    @property
    def last(self) -> AnyPrediction:
        return self.predictions[-1]

    @property
    def _peak_name(self) -> str:
        # the 3D model's peak is the whole strain (membrane and bending) of ribbons and band
        return "peak strain" if self.model == "shell" else "peak bending strain"

    @property
    def warnings(self) -> tuple[str, ...]:
        """One line each: about the input (a DXF's size implausible for its units) and
        about the result (a peak bending strain past the material's allowable or limit)."""
        out = list(self.source.warnings)
        if self.model == "shell":
            out += _rolled(self.predictions)
            if note := sway_note(self.last):
                out.append(f"at eps = {self.last.strain:.4g} {note}")
        if self.contacts:
            out.append(
                describe_contacts(
                    list(self.contacts), self.model, self.last.strain, ": check with --model shell"
                )
            )
        mat = self.source.material
        worst = max(self.predictions, key=lambda p: p.peak_bending_strain)
        peak = worst.peak_bending_strain
        where = f"at eps = {worst.strain:.4g} ({mat.name}, {self.source.thickness:g} mm thick)"
        level = mat.strain_level(peak)
        if level == "limit":
            out.append(
                f"{self._peak_name} {100 * peak:.3g} % {where} is past the {mat.name} limit "
                f"of {100 * mat.limit_strain:g} %: ribbons would crease or tear (is the "
                "thickness right?)"
            )
        elif level == "allowable":
            out.append(
                f"{self._peak_name} {100 * peak:.3g} % {where} is above the {mat.name} "
                f"allowable {100 * mat.allowable_strain:g} %: {mat.overstrain}"
            )
        return tuple(out)

    def table(self) -> list[dict]:
        """One row per strain: K, its sign, peak bending strain, buckled ribbons
        (and, from the 3D model, the peaks in ribbons and band, the boundary's
        lowest and highest point and the grip force)."""
        span = float(np.ptp(self.source.precursor.outline[:, 0]))
        rows = []
        for p in self.predictions:
            rows.append(
                {
                    "strain": p.strain,
                    "gaussian_curvature_per_mm2": p.gaussian_curvature,
                    "normalised_curvature": p.gaussian_curvature * (span / 2) ** 2,
                    "curvature_sign": p.curvature_sign,
                    "peak_bending_strain": p.peak_bending_strain,
                    "buckled_ribbons": int(np.count_nonzero(p.buckled)),
                    "ribbons": int(p.buckled.size),
                    "max_apex_height_mm": float(np.max(np.abs(p.front_profile()[:, 1]))),
                    "energy_nmm": p.energy,
                }
            )
            if self.model == "shell":
                p = cast("ShellPrediction", p)
                rows[-1] |= {
                    "peak_strain_ribbons": p.peak_ribbons.value,
                    "peak_strain_band": p.peak_band.value,
                    "boundary_lift_min_mm": p.lift_min,
                    "boundary_lift_max_mm": p.lift_max,
                    "grip_force_n": p.grip_force,
                }
        return rows

    def report(self) -> dict:
        out = {
            "name": self.source.name,
            "model": self.model,
            "model_known_error_pct": KNOWN_ERROR[self.model],
            "material": self.source.material.name,
            "thickness_mm": self.source.thickness,
            "design_strain": self.source.design_strain,
        }
        if self.source.units is not None:
            out["dxf_units"] = self.source.units.as_dict()
        out |= {
            "strains": self.table(),
            "tilt_fallback_ribbons": int(np.count_nonzero(self.last.tilt_fallback)),
        }
        if self.buckling is not None:
            # NaN (never buckles within the range) is written as null
            crit = self.buckling.critical_strain
            out["buckling"] = {
                "critical_strain": float(crit) if np.isfinite(crit) else None,
                "ribbon_x_mm": self.buckling.ribbon_x.tolist(),
                "onset_strain": [float(v) if np.isfinite(v) else None for v in self.buckling.onset],
            }
        if self.check is not None:
            out["shape_error_vs_target"] = self.check.as_dict()
        out["contacts"] = [c.as_dict() for c in self.contacts]
        if self.model == "shell":
            shell = cast("ShellPrediction", self.last).report()
            out["shell"] = shell
            precursor = self.source.precursor
            if precursor.stacked:
                # which unit each ribbon row is, and where along Y: several share an X
                for row, ribbon in zip(shell["ribbons"], precursor.ribbons, strict=True):
                    row["unit"] = ribbon.unit
                    row["y_mm"] = 0.5 * (ribbon.y_start + ribbon.y_end)
        out["warnings"] = list(self.warnings)
        return out

    def files(self, directory: Path, formats: tuple[str, ...]) -> dict[Path, str | bytes]:
        """Rendered outputs by path: NAME-pred.{ply,obj,stl,png,json}, NAME-{front,top,side}.csv."""
        from kirigami_cli.io.export import report_listing
        from kirigami_cli.io.export.mesh import MESH_FORMATS, mesh_texts
        from kirigami_cli.io.export.prediction import prediction_png, profiles_csv

        stem = self.source.name
        out: dict[Path, str | bytes] = {}
        if any(f in formats for f in MESH_FORMATS):
            verts, faces = self.last.surface_mesh()
            texts = mesh_texts(f"{stem}-pred", verts, faces, formats)
            out |= {directory / name: text for name, text in texts.items()}
        if "csv" in formats:
            for name, text in profiles_csv(self.last).items():
                out[directory / f"{stem}-{name}.csv"] = text
            if len(self.predictions) > 1:
                out[directory / f"{stem}-sweep.csv"] = _sweep_csv(self.table())
        if "png" in formats:
            title = f"{stem}: {self.model} model, eps = {self.last.strain:.3f}"
            target = None
            if self.check is not None and self.source.target is not None:
                # the target in the prediction's frame (compare shifts the other way)
                shape, shift = self.source.target, np.array([self.check.shift_x, 0.0])
                target = (shape.backbone - shift, shape.upper - shift)
            units = None
            if self.source.precursor.stacked:
                units = np.array([r.unit for r in self.source.precursor.ribbons])
            out[directory / f"{stem}-pred.png"] = prediction_png(
                self.last,
                title=title,
                sweep=self.predictions[:-1],
                target=target,
                ribbon_units=units,
            )
        if "json" in formats:
            out[directory / f"{stem}-pred.json"] = report_listing(self.report(), out)
        return out

    def summary(self) -> str:
        p = self.last
        picked = (
            f"  --model auto picked {self.model}: known error {KNOWN_ERROR[self.model]:g} % "
            "of length (the cheapest within --tolerance, or the 3D model)"
        )
        sign = {1: "dome, K > 0", 0: "cylinder, K ~ 0", -1: "saddle, K < 0"}[p.curvature_sign]
        rows = self.table()
        lines = [
            f"{self.source.name}: eps = {p.strain:.4f} ({self.model} model): K = "
            f"{p.gaussian_curvature:+.3e} 1/mm^2 "
            f"({sign}, K R^2 = {rows[-1]['normalised_curvature']:+.3f})",
            f"  {self._peak_name} {100 * p.peak_bending_strain:.2f} %, "
            f"{rows[-1]['buckled_ribbons']}/{rows[-1]['ribbons']} ribbons buckled, "
            f"max apex {rows[-1]['max_apex_height_mm']:.2f} mm",
        ]
        if self.auto:
            lines.append(picked)
        if self.model == "shell":
            p = cast("ShellPrediction", p)
            if p.unit_curvature:
                kinds = {1: "dome", 0: "cylinder", -1: "saddle"}
                each = ", ".join(
                    "?" if not np.isfinite(k) else f"{k:+.2e} ({kinds[sign]})"
                    for k, sign in zip(p.unit_curvature, p.unit_curvature_sign, strict=True)
                )
                lines.append(
                    f"  K of each unit: {each}; the centre's is unit {p.centre_unit + 1}'s"
                )
            r, b = p.peak_ribbons, p.peak_band
            lines += [
                f"  peak strain: ribbons {100 * r.value:.2f} %{_at(r)}, "
                f"boundary band {100 * b.value:.2f} %{_at(b)}",
                f"  boundary lift {p.lift_min:+.2f} .. {p.lift_max:+.2f} mm, grip force "
                f"{p.grip_force:.3g} N ({p.grip} grip), mesh of {p.vertices} vertices",
            ]
        if self.source.units is not None:
            lines.append(f"  read the DXF in {self.source.units.describe()}")
        if len(rows) > 1:
            lines.append(f"  swept {len(rows)} strains {rows[0]['strain']:.3g}..{p.strain:.3g}")
        if self.buckling is not None:
            crit = self.buckling.critical_strain
            lines.append(
                "  buckling: all ribbons buckled by eps = "
                + (f"{crit:.4f} (critical strain)" if np.isfinite(crit) else "never in range")
            )
        if self.check is not None:
            e = self.check.error
            lines.append(f"  against the target: {e.summary()}")
        return "\n".join(lines)


#: A band that rises this far on one side of the grip plane and sinks as far on the
#: other has rolled about the grip axis (mm).
ROLL_LIFT = 1.0


def _rolled(predictions) -> list[str]:
    """A warning where the 3D model's sheet rolled about its grip axis: held at two
    points, it can (docs/shell-model.md, grips)."""
    for p in predictions:
        if p.grip == "point" and p.lift_max > ROLL_LIFT and p.lift_min < -ROLL_LIFT:
            return [
                f"at eps = {p.strain:.4g} the sheet rolled about its grip axis (boundary "
                f"from {p.lift_min:+.2f} to {p.lift_max:+.2f} mm): held at two points it "
                "can, and the roll depends on the mesh; --grip jaw keeps the ends flat"
            ]
    return []


#: A 3D state farther than this from its own mirror image, of a mirror-symmetric
#: sheet, has swayed to one side (mm).
SWAY = 1.0


def sway_note(prediction) -> str | None:
    """One clause where the 3D model's sheet, mirror-symmetric flat, swayed to one
    side (docs/shell-model.md, "Sway"); None where it did not, or has no mirror."""
    sway = getattr(prediction, "sway", None)
    if sway is None or sway <= SWAY:
        return None
    x, _ = prediction.sway_at
    held = (
        "held at two points its ends may tilt out of the grip plane; --grip jaw keeps them in it"
        if prediction.grip == "point"
        else f"held by its {prediction.grip} grips"
    )
    return (
        f"the sheet swayed to one side: mirror-symmetric flat, it is up to {sway:.2f} mm "
        f"from its mirror image in 3D (at x = {x:.3g} mm on the flat sheet); {held}"
    )


def _at(peak) -> str:
    return "" if peak.x is None else f" at ({peak.x:.1f}, {peak.y:.1f}) mm"


def _sweep_csv(rows: list[dict]) -> str:
    keys = list(rows[0])
    lines = [",".join(keys)]
    for r in rows:
        lines.append(
            ",".join(f"{r[k]:.9g}" if isinstance(r[k], float) else str(r[k]) for k in keys)
        )
    return "\n".join(lines) + "\n"


def pick_model(tolerance: float) -> str:
    """The cheapest model of the ladder whose known error is within ``tolerance`` (%);
    the 3D model if none is."""
    for name in LADDER:
        if KNOWN_ERROR[name] <= tolerance:
            return name
    return LADDER[-1]


def shell_sweep(
    src: Source, strains, *, refinement: int = MESH_REFINEMENT, grip: str = GRIP, grip_size=None
) -> Iterator:
    """The 3D model's predictions of ``src`` at ``strains`` (increasing), one at a
    time, each continued from the last: a caller that catches the model's
    :class:`~kirigami_cli.errors.DesignError` keeps the strains reached before it."""
    from kirigami_cli.mechanics.shell import ShellModel, shell_prediction

    model = ShellModel(
        src.precursor,
        youngs_modulus=src.material.youngs_modulus,
        poisson=src.material.poisson,
        thickness=src.thickness,
        refinement=refinement,
        grip=grip,
        grip_size=grip_size,
        pop=None if src.pop is None else np.asarray(src.pop),
        # a side set against the neighbours' holds only if pressed there first
        press=not src.all_up,
    )
    for eps in strains:
        yield shell_prediction(model, model.solve(eps))


def run_prediction(
    path,
    strains: list[float] | None,
    *,
    model: str = MODEL,
    material: str | None = None,
    thickness: float | None = None,
    sheet_overrides: dict | None = None,
    boundary_samples: int = BOUNDARY_SAMPLES,
    buckling: bool = False,
    dxf_units: str | None = None,
    refinement: int = MESH_REFINEMENT,
    grip: str | None = None,
    grip_size: float | None = None,
    tolerance: float = TOLERANCE,
) -> PredictionRun:
    """Load ``path`` and predict it at ``strains`` (default: the design's eps_re).

    ``dxf_units`` replaces a DXF's ``$INSUNITS`` (``"mm"``, ``"in"``, ...).
    ``refinement``, ``grip`` and ``grip_size`` set up the 3D model (``model="shell"``;
    a grip given for a planar model is an error, None the default grip).
    ``model="auto"`` takes the cheapest model whose known error (``KNOWN_ERROR``,
    % of length) is within ``tolerance``.

    Raises
    ------
    InputError
        If no strain is given for a source that has no design strain.
    DesignError
        If the model cannot reach a strain.
    """
    src = load_source(
        path,
        sheet_overrides=sheet_overrides,
        material=material,
        thickness=thickness,
        dxf_units=dxf_units,
    )
    if strains is None:
        if src.design_strain is None:
            what = "a DXF" if str(path).lower().endswith(".dxf") else "a [precursor] sheet"
            raise InputError(f"{what} has no design strain: give one", field="strain")
        strains = [src.design_strain]
    return predict_source(
        src,
        strains,
        model=model,
        boundary_samples=boundary_samples,
        buckling=buckling,
        refinement=refinement,
        grip=grip,
        grip_size=grip_size,
        tolerance=tolerance,
    )


def predict_source(
    src: Source,
    strains: list[float],
    *,
    model: str = MODEL,
    boundary_samples: int = BOUNDARY_SAMPLES,
    buckling: bool = False,
    refinement: int = MESH_REFINEMENT,
    grip: str | None = None,
    grip_size: float | None = None,
    tolerance: float = TOLERANCE,
) -> PredictionRun:
    """Predict a loaded source at ``strains``; the arguments as :func:`run_prediction`'s."""
    for name, value in (("grip", grip), ("grip_size", grip_size)):
        if value is not None and model in ("energy", "kinematic"):
            raise InputError(
                f"applies to the 3D model, and the {model} model's grips are fixed: "
                "use --model shell",
                field=name,
            )
    chosen = model
    planar = src.all_up and not src.precursor.stacked
    if model == "auto":
        # the planar models pop every ribbon up between one pair of boundary halves:
        # a sheet that sets sides, or stacks units, needs the 3D one
        chosen = pick_model(tolerance) if planar else "shell"
    if chosen != "shell" and not src.all_up:
        raise InputError(
            f"this sheet sets ribbons to pop down or leaves them to the mechanics, and "
            f"the {chosen} model pops every ribbon up: use --model shell",
            field="model",
        )
    if chosen != "shell" and src.precursor.stacked:
        raise InputError(
            f"this sheet stacks units along Y, each with its own slits and band, and the "
            f"{chosen} model has one boundary round one slit family: use --model shell",
            field="model",
        )
    kwargs: dict[str, Any] = {
        "model": chosen,
        "youngs_modulus": src.material.youngs_modulus,
        "poisson": src.material.poisson,
        "thickness": src.thickness,
        "boundary_samples": boundary_samples,
    }
    order = np.argsort(strains, kind="stable")
    # Continuation runs upward in strain; results are returned in the order asked.
    ascending = [strains[i] for i in order]
    swept: tuple[AnyPrediction, ...]
    if chosen == "shell":
        if buckling:
            raise InputError(
                "the buckling sequence comes from the planar models: use --model energy",
                field="buckling",
            )
        swept = tuple(
            shell_sweep(
                src, ascending, refinement=refinement, grip=grip or GRIP, grip_size=grip_size
            )
        )
    else:
        swept = forward.sweep(src.precursor, ascending, **kwargs)
    asked = {int(i): swept[k] for k, i in enumerate(order)}
    preds = [asked[i] for i in range(len(strains))]
    seq = None
    if buckling:
        seq = buckling_sequence(src.precursor, max(max(strains), 1e-3), **kwargs)
    # A target describes the sheet at its design strain only: compare there.
    at_design = src.design_strain is not None and preds[-1].strain == src.design_strain
    check = (
        compare(src.target, preds[-1], src.precursor.cap_lengths)
        if src.target is not None and at_design
        else None
    )
    contacts = tuple(sheet_contacts(preds[-1], src.precursor, src.thickness))
    return PredictionRun(
        src, chosen, tuple(preds), seq, check, auto=model == "auto", contacts=contacts
    )
