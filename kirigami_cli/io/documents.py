"""Read a TOML document: a target, a ``[precursor]`` sheet or ``[[layer]]`` stacked sheets."""

from __future__ import annotations

from pathlib import Path

from kirigami_cli.design.target import PrecursorSpec, StackSpec, Target
from kirigami_cli.io.precursor_file import is_precursor_file, parse_precursor
from kirigami_cli.io.stack_file import is_stack_file, parse_stack
from kirigami_cli.io.target_file import _parse_target_data, _read_toml

__all__ = ["load_document"]


def load_document(
    path: str | Path, overrides: dict | None = None
) -> Target | PrecursorSpec | StackSpec:
    """Read a TOML file: a target, a ``[precursor]`` sheet or stacked ``[[layer]]`` sheets.

    ``overrides`` replaces ``[sheet]`` keys (None values are ignored).
    """
    path = Path(path)
    data = _read_toml(path)
    stack = is_stack_file(data)
    if not (stack or is_precursor_file(data)):
        return _parse_target_data(path, data, overrides)
    if overrides:
        sheet = data.setdefault("sheet", {})
        if isinstance(sheet, dict):
            sheet.update({k: v for k, v in overrides.items() if v is not None})
    if stack:
        return parse_stack(data, base=path.parent, default_name=path.stem)
    return parse_precursor(data, base=path.parent, default_name=path.stem)
