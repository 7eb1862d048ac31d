"""Options that several ``kirigami`` commands share (click decorators).

Part of the command line (:mod:`kirigami_cli.cli`): the defaults and choices come
from :mod:`kirigami_cli.defaults`, as every other option's.
"""

from __future__ import annotations

from pathlib import Path

import click

from kirigami_cli import defaults

output_dir = click.option(
    "-o",
    "--output-dir",
    # readable=False: a write-only directory is fine for writing (a permission
    # problem there is an output error, exit 4, found when writing).
    type=click.Path(file_okay=False, readable=False, path_type=Path),
    default=Path("."),
    show_default=True,
    help="Directory for the output files (created if missing).",
)


def sheet_options(source: str, material_source: str):
    """The sheet overrides ``design`` and ``predict`` share; ``source`` says where a
    width comes from when the option is not given, ``material_source`` the material
    and thickness."""

    def apply(command):
        for option in reversed(
            [
                click.option(
                    "--thickness",
                    type=float,
                    help=f"Sheet thickness in mm (default: {material_source}, else the "
                    "material's).",
                ),
                click.option(
                    "--material",
                    help=f"Material preset: PET or PDMS (default: {material_source}, else PET).",
                ),
                click.option(
                    "--ribbon-width", type=float, help=f"Ribbon width in mm (default: {source})."
                ),
                click.option(
                    "--cut-width", type=float, help=f"Slit width in mm (default: {source})."
                ),
                click.option(
                    "--boundary-width",
                    type=float,
                    help=f"Boundary ribbon width in mm (default: {source}).",
                ),
            ]
        ):
            command = option(command)
        return command

    return apply


#: The energy model's resolution, for the commands that run it.
boundary_samples = click.option(
    "--boundary-samples",
    type=int,
    default=defaults.BOUNDARY_SAMPLES,
    show_default=True,
    help="Boundary segments per half of the energy model.",
)


def grip_options(model: str):
    """``--grip`` and ``--grip-size``, how the 3D model holds the sheet, for the
    commands that run it; ``model`` starts their help (where they apply)."""

    def apply(command):
        command = click.option(
            "--grip-size",
            type=float,
            help=f"{model}: radius of the held patch (point), depth of the jaws' faces "
            "(jaw) or of the clamp (clamp) in mm [default: the boundary width; twice it "
            "for jaw].",
        )(command)
        return click.option(
            "--grip",
            type=click.Choice(defaults.GRIPS),
            help=f"{model}: hold a patch round each grip point (point); that and keep the "
            "ends in the grip plane, free to slide (jaw); or clamp the whole ends rigidly "
            f"(clamp) [default: {defaults.GRIP}].",
        )(command)

    return apply
