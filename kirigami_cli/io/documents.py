"""Read a TOML document that is either a target or a ``[precursor]`` sheet."""

from __future__ import annotations

from pathlib import Path

from kirigami_cli.design.target import PrecursorSpec, Target
from kirigami_cli.io.precursor_file import is_precursor_file, parse_precursor
from kirigami_cli.io.target_file import _parse_target_data, _read_toml

__all__ = ["load_document"]


def load_document(path: str | Path, overrides: dict | None = None) -> Target | PrecursorSpec:
    """Read a TOML file that is either a target or a ``[precursor]`` sheet."""
    path = Path(path)
    data = _read_toml(path)
    if not is_precursor_file(data):
        return _parse_target_data(path, data, overrides)
    if overrides:
        sheet = data.setdefault("sheet", {})
        if isinstance(sheet, dict):
            sheet.update({k: v for k, v in overrides.items() if v is not None})
    return parse_precursor(data, base=path.parent, default_name=path.stem)
