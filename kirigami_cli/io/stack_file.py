"""``[[layer]]`` files: flat sheets cut one by one, set stretched and stacked.

Each ``[[layer]]`` table is the body of a ``[precursor]`` table (``segments``, or
``units`` with ``arrange``) with two keys more: ``strain``, the grip-to-grip strain
the layer is stretched to and set at, and ``turn``, the angle (degrees) it is turned
by about the stack's axis. The ``[sheet]`` table is shared. The format is described
in docs/target-format.md, section "[[layer]]".
"""

from __future__ import annotations

import copy
from pathlib import Path

from kirigami_cli.design.target import LayerSpec, StackSpec
from kirigami_cli.errors import InputError
from kirigami_cli.io.precursor_file import parse_precursor
from kirigami_cli.io.target_file import _header, _sheet, _Table
from kirigami_cli.limits import MAX_STRAIN
from kirigami_cli.validation import check_number

__all__ = ["MAX_LAYERS", "is_stack_file", "parse_stack"]

#: Layers of one stack: a flower of a dozen petals is already dense.
MAX_LAYERS = 24


def is_stack_file(data: dict) -> bool:
    """True for a TOML document of stacked layers (``[[layer]]``)."""
    return isinstance(data, dict) and "layer" in data


def parse_stack(data: dict, *, base: Path, default_name: str) -> StackSpec:
    """Validate a ``[[layer]]`` document.

    Raises
    ------
    InputError
        Naming the first offending field (``layer[2].strain``,
        ``layer[0].segments[1].radius``).
    """
    root = _Table(data, "")
    name, description, _ = _header(root, default_name)
    sheet = _sheet(root.table("sheet"))
    raw = root.raw("layer")
    if not isinstance(raw, list) or not raw:
        raise InputError("must be an array of tables ([[layer]])", field="layer")
    if len(raw) > MAX_LAYERS:
        raise InputError(f"at most {MAX_LAYERS} layers", field="layer")
    if "precursor" in data:
        raise InputError(
            "a file gives either one sheet ([precursor]) or stacked layers ([[layer]])",
            field="precursor",
        )
    layers = []
    for k, item in enumerate(raw):
        path = f"layer[{k}]"
        if not isinstance(item, dict):
            raise InputError("must be a table", field=path)
        body = copy.deepcopy(item)
        strain = check_number(_pop(body, "strain", path), f"{path}.strain", hi=MAX_STRAIN)
        turn = check_number(
            body.pop("turn", 0.0), f"{path}.turn", positive=False, lo=-360.0, hi=360.0
        )
        doc = {key: data[key] for key in ("units", "sampling", "sheet") if key in data}
        doc |= {"name": f"{name}-layer{k + 1}", "description": description, "precursor": body}
        try:
            spec = parse_precursor(doc, base=base, default_name=default_name)
        except InputError as exc:
            raise _renamed(exc, path) from None
        layers.append(LayerSpec(spec, float(strain), float(turn)))
    root.finish()
    return StackSpec(name, description, tuple(layers), sheet)


def _pop(body: dict, key: str, path: str):
    if key not in body:
        raise InputError("is required but missing", field=f"{path}.{key}")
    return body.pop(key)


def _renamed(exc: InputError, path: str) -> InputError:
    """The layer's error with its field named in the stack file (``layer[1].segments``
    for the precursor reader's ``precursor.segments``)."""
    field = exc.field
    if field is not None and (field == "precursor" or field.startswith("precursor.")):
        field = path + field[len("precursor") :]
    return InputError(exc.message, field=field)
