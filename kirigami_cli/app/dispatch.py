"""Which run a file gets: one sheet (a target, a ``[precursor]`` sheet, a report, a
DXF) or stacked layers (a ``[[layer]]`` file); the command line calls these two."""

from __future__ import annotations

from pathlib import Path

from kirigami_cli.app.design_run import DesignOptions, DesignRun, run_design
from kirigami_cli.app.predict_run import PredictionRun, run_prediction
from kirigami_cli.app.stack_run import (
    StackPrediction,
    StackRun,
    design_stack,
    load_stack,
    predict_stack,
)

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


def predict_file(path: str | Path, strains, **options) -> PredictionRun | StackPrediction:
    """:func:`~kirigami_cli.app.predict_run.run_prediction` (its keyword arguments),
    or for stacked layers :func:`~kirigami_cli.app.stack_run.predict_stack`
    (``material``, ``thickness`` and ``sheet_overrides`` replace the file's
    ``[sheet]`` keys; ``dxf_units`` does not apply)."""
    overrides = dict(options.get("sheet_overrides") or {})
    overrides |= {"material": options.get("material"), "thickness": options.get("thickness")}
    stack = load_stack(path, overrides)
    if stack is None:
        return run_prediction(path, strains, **options)
    if options.get("dxf_units") is not None:
        from kirigami_cli.errors import InputError

        raise InputError("applies to a DXF, and this is a file of stacked layers", field="units")
    for key in ("material", "thickness", "sheet_overrides", "dxf_units"):
        options.pop(key, None)
    return predict_stack(stack, strains, **options)
