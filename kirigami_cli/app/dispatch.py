"""Which run a file gets: one sheet (a target, a ``[precursor]`` sheet, a report, a
DXF), stacked layers (a ``[[layer]]`` file) or a sheet on a knee (a ``[precursor]``
file with a ``[knee]`` table); the command line calls these two."""

from __future__ import annotations

from pathlib import Path

from kirigami_cli.app.design_run import DesignOptions, DesignRun, run_design
from kirigami_cli.app.knee_run import KneeRun, predict_knee
from kirigami_cli.app.predict_run import PredictionRun, run_prediction
from kirigami_cli.app.stack_run import (
    StackPrediction,
    StackRun,
    design_stack,
    load_stack,
    predict_stack,
)
from kirigami_cli.defaults import MESH_REFINEMENT
from kirigami_cli.design.target import StackSpec
from kirigami_cli.errors import InputError

__all__ = ["design_file", "predict_file"]


def design_file(
    path: str | Path, options: DesignOptions | None = None, *, sheet_overrides: dict | None = None
) -> DesignRun | StackRun:
    """:func:`~kirigami_cli.app.design_run.run_design`, or for stacked layers
    :func:`~kirigami_cli.app.stack_run.design_stack`."""
    stack = load_stack(path, sheet_overrides)
    if stack is not None:
        return design_stack(stack, options)
    return run_design(path, options, sheet_overrides=sheet_overrides)


def predict_file(path: str | Path, strains, **options) -> PredictionRun | StackPrediction | KneeRun:
    """:func:`~kirigami_cli.app.predict_run.run_prediction` (its keyword arguments);
    for stacked layers :func:`~kirigami_cli.app.stack_run.predict_stack`, for a sheet
    on a knee :func:`~kirigami_cli.app.knee_run.predict_knee` (``material``,
    ``thickness`` and ``sheet_overrides`` replace the file's ``[sheet]`` keys;
    ``dxf_units`` does not apply)."""
    overrides = dict(options.get("sheet_overrides") or {})
    overrides |= {"material": options.get("material"), "thickness": options.get("thickness")}
    doc = _document(path, overrides)
    if not isinstance(doc, StackSpec) and getattr(doc, "knee", None) is None:
        return run_prediction(path, strains, **options)
    if options.get("dxf_units") is not None:
        raise InputError("applies to a DXF, and this is a .toml file", field="units")
    if isinstance(doc, StackSpec):
        for key in ("material", "thickness", "sheet_overrides", "dxf_units"):
            options.pop(key, None)
        return predict_stack(doc, strains, **options)
    return predict_knee(
        doc,
        strains,
        model=options.get("model", "shell"),
        refinement=options.get("refinement", MESH_REFINEMENT),
        buckling=options.get("buckling", False),
    )


def _document(path: str | Path, overrides: dict):
    """The TOML document at ``path`` (None for another kind of file)."""
    path = Path(path)
    if path.suffix.lower() != ".toml":
        return None
    from kirigami_cli.io.documents import load_document

    return load_document(path, overrides)
