"""The bundled example targets, for ``kirigami examples DIR``.

They travel as package data: ``kirigami_cli/examples`` links to the checkout's
top-level ``designs/`` and ``docs/target-format.md``, and a wheel carries copies,
so a pip install and a checkout see the same files: ``designs/*.toml``,
``designs/fig1/*.toml`` and ``docs/target-format.md``.
"""

from __future__ import annotations

from pathlib import Path

from kirigami_cli.errors import InputError

__all__ = ["example_files", "examples_root", "files_to_write"]

#: What is copied, relative to the root (glob patterns).
PATTERNS = ("designs/*.toml", "designs/fig1/*.toml", "docs/target-format.md")


def examples_root() -> Path:
    """Where the examples are (``kirigami_cli/examples``).

    Raises
    ------
    InputError
        If they are missing (a copy of the package installed without its data).
    """
    root = Path(__file__).resolve().parent.parent / "examples"
    if not (root / "designs" / "droplet.toml").is_file():
        raise InputError("the bundled examples are not installed with this copy of kirigami_cli")
    return root


def example_files(root: Path | None = None) -> dict[str, bytes]:
    """The examples' contents by relative path (``designs/droplet.toml``, ...)."""
    root = examples_root() if root is None else root
    out = {}
    for pattern in PATTERNS:
        for path in sorted(root.glob(pattern)):
            out[path.relative_to(root).as_posix()] = path.read_bytes()
    return out


def files_to_write(directory: Path, force: bool = False) -> dict[Path, bytes]:
    """The examples' contents by destination path under ``directory``.

    A file already there with other contents (an example the user edited) is
    never replaced silently: without ``force`` the whole copy is refused, so
    nothing is written.

    A destination that is a folder is left to the writer, which refuses it as
    it refuses any output.

    Raises
    ------
    InputError
        If a destination exists and differs from its example, unless ``force``.
    """
    files = {directory / name: data for name, data in example_files().items()}
    for path, data in files.items():
        if not force and path.is_file() and path.read_bytes() != data:
            raise InputError(
                f"{path} is there already and differs from the bundled example: nothing "
                "was written (--force replaces it)"
            )
    return files
