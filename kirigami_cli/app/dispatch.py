"""Which run a file gets: one sheet (a target, a ``[precursor]`` sheet, a report, a
DXF), stacked layers (a ``[[layer]]`` file) or a sheet on a knee (a ``[precursor]``
file with a ``[knee]`` table); the command line calls these two."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from kirigami_cli.defaults import MESH_REFINEMENT
from kirigami_cli.errors import InputError

if TYPE_CHECKING:
    from kirigami_cli.app.design_run import DesignOptions, DesignRun
    from kirigami_cli.app.knee_run import KneeRun
    from kirigami_cli.app.predict_run import PredictionRun
    from kirigami_cli.app.stack_run import StackPrediction, StackRun

# Each run's modules are imported where it is chosen: a design never pays for the
# prediction's imports (the 3D model's, scipy.sparse's), nor a target for a stack's.

__all__ = ["design_file", "predict_file"]


def design_file(
    path: str | Path, options: DesignOptions | None = None, *, sheet_overrides: dict | None = None
) -> DesignRun | StackRun:
    """:func:`~kirigami_cli.app.design_run.run_design`, or for stacked layers
    :func:`~kirigami_cli.app.stack_run.design_stack`."""
    if _kind(path) == "stack":
        from kirigami_cli.app.stack_run import design_stack

        return design_stack(_document(path, dict(sheet_overrides or {})), options)
    from kirigami_cli.app.design_run import run_design

    return run_design(path, options, sheet_overrides=sheet_overrides)


def predict_file(path: str | Path, strains, **options) -> PredictionRun | StackPrediction | KneeRun:
    """:func:`~kirigami_cli.app.predict_run.run_prediction` (its keyword arguments);
    for stacked layers :func:`~kirigami_cli.app.stack_run.predict_stack`, for a sheet
    on a knee :func:`~kirigami_cli.app.knee_run.predict_knee` (``material``,
    ``thickness`` and ``sheet_overrides`` replace the file's ``[sheet]`` keys;
    ``dxf_units`` does not apply)."""
    overrides = dict(options.get("sheet_overrides") or {})
    overrides |= {"material": options.get("material"), "thickness": options.get("thickness")}
    kind = _kind(path)
    if kind is None:
        from kirigami_cli.app.predict_run import run_prediction

        return run_prediction(path, strains, **options)
    doc = _document(path, overrides)
    if options.get("dxf_units") is not None:
        raise InputError("applies to a DXF, and this is a .toml file", field="units")
    if kind == "stack":
        from kirigami_cli.app.stack_run import predict_stack

        for key in ("material", "thickness", "sheet_overrides", "dxf_units"):
            options.pop(key, None)
        return predict_stack(doc, strains, **options)
    from kirigami_cli.app.knee_run import predict_knee

    return predict_knee(
        doc,
        strains,
        model=options.get("model", "shell"),
        refinement=options.get("refinement", MESH_REFINEMENT),
        buckling=options.get("buckling", False),
    )


def _kind(path: str | Path) -> str | None:
    """``"stack"`` for a ``[[layer]]`` file, ``"knee"`` for a ``[precursor]`` file with a
    ``[knee]`` table, None for anything else (read by the one-sheet runs)."""
    path = Path(path)
    if path.suffix.lower() != ".toml":
        return None
    from kirigami_cli.io.precursor_file import is_precursor_file
    from kirigami_cli.io.stack_file import is_stack_file
    from kirigami_cli.io.target_file import _read_toml

    data = _read_toml(path)
    if is_stack_file(data):
        return "stack"
    if is_precursor_file(data) and "knee" in data:
        return "knee"
    return None


def _document(path: str | Path, overrides: dict):
    from kirigami_cli.io.documents import load_document

    return load_document(path, overrides)
