"""The bundled example targets, for ``kirigami examples DIR``.

A pip install puts them under ``<prefix>/share/kirigami_cli`` (the project's
``data-files``); a source checkout has them beside the package. Either way the
same files: ``designs/*.toml``, ``designs/fig1/*.toml`` and
``docs/target-format.md``.
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

from kirigami_cli.errors import InputError

__all__ = ["example_files", "examples_root"]

#: What is copied, relative to the root (glob patterns).
PATTERNS = ("designs/*.toml", "designs/fig1/*.toml", "docs/target-format.md")


def examples_root() -> Path:
    """Where the examples are: the installed share directory, else the checkout.

    Raises
    ------
    InputError
        If neither holds them (an install without its data files).
    """
    candidates = [
        Path(sysconfig.get_path("data")) / "share" / "kirigami_cli",
        Path(sys.prefix) / "share" / "kirigami_cli",
        Path(__file__).resolve().parent.parent.parent,
    ]
    for root in candidates:
        if (root / "designs" / "droplet.toml").is_file():
            return root
    raise InputError("the bundled examples are not installed with this copy of kirigami_cli")


def example_files(root: Path | None = None) -> dict[str, bytes]:
    """The examples' contents by relative path (``designs/droplet.toml``, ...)."""
    root = examples_root() if root is None else root
    out = {}
    for pattern in PATTERNS:
        for path in sorted(root.glob(pattern)):
            out[path.relative_to(root).as_posix()] = path.read_bytes()
    return out
