"""Stacked layers (a ``[[layer]]`` file, the paper's flower): design and predict.

Each layer is a flat sheet of its own, cut from its own laser file, stretched to
its own strain and set there, then stacked on one axis through the layers' left
grips, each turned by its ``turn``. :func:`design_stack` lays every layer out (and
all of them side by side on one sheet, for one laser job); :func:`predict_stack`
predicts every layer at its strain and places the predictions in the stack.
Both return runs that render their files as strings/bytes only.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from kirigami_cli.app.design_run import DesignOptions, DesignRun, cut_files, lay_out_design
from kirigami_cli.defaults import (
    KNOWN_ERROR,
    SVG_MARGIN,
)
from kirigami_cli.design.flat_sheet import make_precursor_design
from kirigami_cli.design.report import grip_distance
from kirigami_cli.design.target import StackSpec
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.layout import CutLayout, Label, Operation
from kirigami_cli.geometry.stacking import placed

if TYPE_CHECKING:
    from kirigami_cli.app.predict_run import PredictionRun

__all__ = ["StackPrediction", "StackRun", "design_stack", "predict_stack"]

#: Space between neighbouring layers on the sheet that holds them all (mm).
NEST_GAP = 5.0
#: Height of the layer names on that sheet (mm).
LABEL_HEIGHT = 2.5


def _layer_warnings(runs) -> tuple[str, ...]:
    """Every layer's warnings, each line naming its layer."""
    return tuple(f"layer {k + 1}: {w}" for k, run in enumerate(runs) for w in run.warnings)


def _set_note(material: str) -> str:
    if material == "PET":
        # the paper's thermal treatment (Methods): 120 C for 120 min, held stretched
        return "held stretched at 120 C for 120 min and cooled (PET keeps the shape)"
    return f"set stretched ({material}: the sheet goes flat again when let go unless set)"


def _stacking(spec: StackSpec, precursors) -> list[str]:
    """The assembly, step by step, as the report and the summary give it, from each
    layer's laid-out sheet (``precursors``, bottom first)."""
    lines = []
    for k, (layer, precursor) in enumerate(zip(spec.layers, precursors, strict=True)):
        flat, stretched = grip_distance(precursor, layer.strain)
        lines.append(
            f"layer {k + 1} ({layer.precursor.name}): stretch grip to grip {flat:.2f} -> "
            f"{stretched:.2f} mm (strain {layer.strain:g}), turn {layer.turn:g} deg"
        )
    return lines


@dataclass(frozen=True)
class StackRun:
    """Every layer of a stack laid out, and all of them on one sheet.

    Attributes
    ----------
    spec : StackSpec
    layers : tuple of DesignRun
        One per layer, bottom first; each writes NAME-layerK.* files.
    sheet : CutLayout
        All layers side by side, each named, in the positive quadrant (mm).
    options : DesignOptions
    """

    spec: StackSpec
    layers: tuple[DesignRun, ...]
    sheet: CutLayout = field(repr=False)
    options: DesignOptions = field(repr=False, default_factory=DesignOptions)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def warnings(self) -> tuple[str, ...]:
        return _layer_warnings(self.layers)

    def report(self) -> dict[str, Any]:
        sheet = self.spec.sheet
        return {
            "name": self.name,
            "description": self.spec.description,
            "kind": "stack",
            "material": sheet.material.name,
            "thickness_mm": sheet.thickness,
            "layers": [
                {
                    "layer": k + 1,
                    "name": run.name,
                    "strain": layer.strain,
                    "turn_deg": layer.turn,
                    "level_mm": k * sheet.thickness,
                    "grip_distance_mm": list(grip_distance(run.design.precursor, layer.strain)),
                    "slits": len(run.design.precursor.slits),
                    "ribbons": len(run.design.precursor.ribbons),
                    "sheet_mm": list(run.design.precursor.size),
                }
                for k, (run, layer) in enumerate(zip(self.layers, self.spec.layers, strict=True))
            ],
            "stacking": _stacking(self.spec, [r.design.precursor for r in self.layers])
            + [
                f"set each layer so: {_set_note(sheet.material.name)}",
                "stack them bottom (layer 1) to top on one axis through their left grips "
                "(the middle of the left end), each turned counter-clockwise seen from "
                "above by its turn, and join them at the axis",
            ],
            "warnings": list(self.warnings),
        }

    def files(self, directory: Path, formats) -> dict[Path, str | bytes]:
        """Each layer's NAME-layerK.* (as :meth:`DesignRun.files`), the sheet of all
        layers NAME.{dxf,svg,png}, then the report NAME.json listing them all."""
        from kirigami_cli.io.export import report_listing

        chosen = tuple(dict.fromkeys(formats))
        out: dict[Path, str | bytes] = {}
        for run in self.layers:
            out |= run.files(directory, chosen)
        out |= cut_files(
            self.sheet,
            directory / self.name,
            chosen,
            stroke_width=self.options.stroke_width,
            title=f"{self.name}: {len(self.layers)} layers",
        )
        if "json" in chosen:
            out[directory / f"{self.name}.json"] = report_listing(self.report(), out)
        return out

    def summary(self) -> str:
        lines = [f"{self.name}: {len(self.layers)} layers, each cut, stretched and set on its own"]
        precursors = [r.design.precursor for r in self.layers]
        lines += [f"  {line}" for line in _stacking(self.spec, precursors)]
        lines.append(
            "  then stacked bottom to top on one axis through their left grips "
            "(see the report's stacking); kirigami predict shows the stack"
        )
        return "\n".join(lines)


def design_stack(spec: StackSpec, options: DesignOptions | None = None) -> StackRun:
    """Lay every layer out for the laser, and all of them on one sheet.

    Raises
    ------
    DesignError
        If a layer's layout would not cut out one sound sheet.
    """
    opts = options or DesignOptions()
    runs = tuple(lay_out_design(_layer_design(spec, k), opts) for k in range(len(spec.layers)))
    # one operation per kind across the layers (one DXF layer each): every inner cut
    # of every part before any outline, the order a laser job wants
    operations: dict[str, Operation] = {}
    labels: list[Label] = []
    x = 0.0
    for k, run in enumerate(runs):
        x0, y0, x1, _ = run.layout.extent
        moved = run.layout.translated(x - x0, 0.0)
        for op in moved.operations:
            known = operations.get(op.name)
            operations[op.name] = (
                op if known is None else replace(known, paths=known.paths + op.paths)
            )
        labels += [
            *moved.labels,
            Label(f"layer {k + 1}", (x, y0 - 1.5 * LABEL_HEIGHT), LABEL_HEIGHT),
        ]
        x += (x1 - x0) + NEST_GAP
    sheet, _ = CutLayout(tuple(operations.values()), tuple(labels)).on_page(SVG_MARGIN)
    return StackRun(spec, runs, sheet, opts)


def _layer_design(spec: StackSpec, k: int):
    """Layer ``k`` laid out, its report saying the strain it is set at and its place in
    the stack (so ``kirigami predict NAME-layerK.json`` predicts it there)."""
    layer = spec.layers[k]
    design = make_precursor_design(layer.precursor)
    report = dict(
        design.report,
        set_strain=layer.strain,
        stack={"name": spec.name, "layer": k + 1, "of": len(spec.layers), "turn_deg": layer.turn},
    )
    return replace(design, report=report)


@dataclass(frozen=True)
class StackPrediction:
    """Every layer predicted at its strain, placed in the stack.

    Attributes
    ----------
    spec : StackSpec
    layers : tuple of PredictionRun
        One per layer, bottom first.
    meshes : tuple of (ndarray (n, 3), ndarray (m, 3))
        Each layer's predicted surface in the stack's frame (mm).
    """

    spec: StackSpec
    layers: tuple[PredictionRun, ...]
    meshes: tuple[tuple[np.ndarray, np.ndarray], ...] = field(repr=False)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def warnings(self) -> tuple[str, ...]:
        return _layer_warnings(self.layers)

    def _rows(self) -> list[dict[str, Any]]:
        rows = []
        for k, (run, layer) in enumerate(zip(self.layers, self.spec.layers, strict=True)):
            row = run.table()[-1]
            verts = self.meshes[k][0]
            rows.append(
                {
                    "layer": k + 1,
                    "model": run.model,
                    "strain": layer.strain,
                    "turn_deg": layer.turn,
                    "gaussian_curvature_per_mm2": row["gaussian_curvature_per_mm2"],
                    "curvature_sign": row["curvature_sign"],
                    "max_apex_height_mm": row["max_apex_height_mm"],
                    "reach_mm": float(np.hypot(verts[:, 0], verts[:, 1]).max()),
                    "top_mm": float(verts[:, 2].max()),
                }
            )
        return rows

    def report(self) -> dict[str, Any]:
        model = self.layers[0].model
        return {
            "name": self.name,
            "kind": "stack",
            "model": model,
            "model_known_error_pct": KNOWN_ERROR[model],
            "layers": self._rows(),
            "stacking": _stacking(self.spec, [r.source.precursor for r in self.layers]),
            "warnings": list(self.warnings),
        }

    def files(self, directory: Path, formats: tuple[str, ...]) -> dict[Path, str | bytes]:
        """Each layer's NAME-layerK-* (as :meth:`PredictionRun.files`), the stack's
        mesh NAME-pred.{ply,obj,stl} and picture NAME-pred.png, then NAME-pred.json."""
        from kirigami_cli.io.export import report_listing
        from kirigami_cli.io.export.mesh import mesh_texts
        from kirigami_cli.io.export.prediction import stack_png

        out: dict[Path, str | bytes] = {}
        for run in self.layers:
            out |= run.files(directory, formats)
        verts = np.vstack([v for v, _ in self.meshes])
        offsets = np.cumsum([0] + [len(v) for v, _ in self.meshes[:-1]])
        faces = np.vstack([f + o for (_, f), o in zip(self.meshes, offsets, strict=True)])
        texts = mesh_texts(f"{self.name}-pred", verts, faces, formats)
        out |= {directory / name: text for name, text in texts.items()}
        if "png" in formats:
            model = self.layers[0].model
            out[directory / f"{self.name}-pred.png"] = stack_png(
                list(self.meshes),
                labels=[
                    f"layer {k + 1}: strain {layer.strain:g}, turn {layer.turn:g} deg"
                    for k, layer in enumerate(self.spec.layers)
                ],
                title=f"{self.name}: {len(self.layers)} layers stacked, {model} model",
            )
        if "json" in formats:
            out[directory / f"{self.name}-pred.json"] = report_listing(self.report(), out)
        return out

    def summary(self) -> str:
        model = self.layers[0].model
        kinds = {1: "dome", 0: "cylinder", -1: "saddle"}
        lines = [
            f"{self.name}: {len(self.layers)} layers stacked ({model} model, known error "
            f"{KNOWN_ERROR[model]:g} % of length)"
        ]
        for row in self._rows():
            lines.append(
                f"  layer {row['layer']}: strain {row['strain']:g}, turn {row['turn_deg']:g} deg: "
                f"K = {row['gaussian_curvature_per_mm2']:+.3e} 1/mm^2 "
                f"({kinds[row['curvature_sign']]}), apex {row['max_apex_height_mm']:.2f} mm, "
                f"reaches {row['reach_mm']:.2f} mm from the axis"
            )
        return "\n".join(lines)


def predict_stack(
    spec: StackSpec, strains: list[float] | None = None, *, buckling: bool = False, **options
) -> StackPrediction:
    """Predict every layer at its own strain and place it in the stack; ``options``
    as :func:`~kirigami_cli.app.predict_run.predict_source`'s (model, boundary
    samples, the 3D model's refinement and grip, tolerance).

    Raises
    ------
    InputError
        If ``strains`` is given (each layer carries its own, ``layer[k].strain``), or
        the buckling sequence is asked for (that is one sheet's).
    DesignError
        If the model cannot reach a layer's strain.
    """
    if strains is not None:
        raise InputError(
            "a stack's layers carry their own strains (layer[k].strain in its file): leave it out",
            field="strain",
        )
    if buckling:
        raise InputError(
            "the buckling sequence is one sheet's: predict a layer's report (NAME-layerK.json "
            "from kirigami design) for it",
            field="buckling",
        )
    # the prediction's imports only where a stack is predicted, not laid out
    from kirigami_cli.app.predict_run import predict_source
    from kirigami_cli.app.sources import Source

    sheet = spec.sheet
    runs, meshes = [], []
    # layers cut, set and stretched alike are predicted once (a flower's petals)
    done: dict[tuple, PredictionRun] = {}
    for k, layer in enumerate(spec.layers):
        flat = make_precursor_design(layer.precursor)
        key = (flat.precursor.outline.tobytes(), flat.ribbon_pop, layer.strain)
        if key not in done:
            src = Source(
                layer.precursor.name,
                flat.precursor,
                sheet.material,
                sheet.thickness,
                design_strain=layer.strain,
                pop=flat.ribbon_pop,
            )
            done[key] = predict_source(src, [layer.strain], **options)
        run = replace(done[key], source=replace(done[key].source, name=layer.precursor.name))
        runs.append(run)
        meshes.append(_placed_mesh(run, layer, k * sheet.thickness))
    return StackPrediction(spec, tuple(runs), tuple(meshes))


def _placed_mesh(run: PredictionRun, layer, level: float):
    """The layer's predicted surface (vertices, triangles) in the stack's frame."""
    verts, faces = run.last.surface_mesh()
    # the left grip, the middle of the left end, goes onto the stack's axis
    anchor = (float(verts[:, 0].min()), 0.0)
    return placed(verts, anchor=anchor, turn=layer.turn, level=level), faces
