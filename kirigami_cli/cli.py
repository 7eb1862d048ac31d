"""The ``kirigami`` command: parse, call, print. No numerics here."""

from __future__ import annotations

import signal
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import click

from kirigami_cli import __version__, cli_options, defaults
from kirigami_cli.app.terminal import (
    Terminated,
    handle_termination,
    progress_lines,
    restore_handlers,
)
from kirigami_cli.errors import InputError, KirigamiError
from kirigami_cli.io.inputs import printable
from kirigami_cli.limits import (
    MAX_BOUNDARY_SAMPLES,
    MAX_REFINEMENT,
    MAX_SIZE,
    MAX_STRAIN,
    MAX_SWEEP,
    MAX_THICKNESS,
    MIN_BOUNDARY_SAMPLES,
    MIN_THICKNESS,
)
from kirigami_cli.validation import check_number, check_optional


def _choose(value: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    chosen = tuple(dict.fromkeys(f.strip().lower() for f in value.split(",") if f.strip()))
    bad = [f for f in chosen if f not in allowed]
    if bad or not chosen:
        raise InputError(
            f"unknown format '{bad[0] if bad else value}' (choose from {', '.join(allowed)})",
            field="--format",
        )
    return chosen


@contextmanager
def _as_options(*params: str, **renamed: str) -> Iterator[None]:
    """Name the command-line option, not the library parameter, in an InputError
    about one of ``params`` (``kerf: ...`` is shown as ``--kerf: ...``) or of
    ``renamed`` (parameter=option, for options named otherwise)."""
    try:
        yield
    except InputError as exc:
        if exc.field in renamed:
            raise InputError(exc.message, field=renamed[exc.field]) from None
        if exc.field not in params:
            raise
        raise InputError(exc.message, field=_flag(exc.field)) from None


def _flag(param: str) -> str:
    """The option that sets a library parameter: ``grip_tab_width`` -> ``--grip-tab-width``."""
    return "--" + param.replace("_", "-")


def _print_run(run, files, quiet: bool) -> None:
    """The summary of a finished run and the files it wrote; then its warnings on stderr."""
    if not quiet:
        click.echo(printable(run.summary()))
        click.echo(printable("  wrote " + ", ".join(str(p) for p in files)))
    for warning in run.warnings:
        click.echo(f"kirigami: warning: {printable(warning)}", err=True)


class _Group(click.Group):
    """Every error becomes one line on stderr and a distinct exit code, never a traceback.

    Exit codes: 2 input (including bad command-line syntax), 3 infeasible design,
    4 output could not be written; see :mod:`kirigami_cli.errors`.
    """

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        handlers = handle_termination()
        try:
            result = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except KirigamiError as exc:
            _fail(str(exc), exc.exit_code)
        except click.exceptions.NoArgsIsHelpError as exc:
            click.echo(exc.ctx.get_help())
            sys.exit(0)
        except click.UsageError as exc:
            where = f" (see '{exc.ctx.command_path} --help')" if exc.ctx else ""
            _fail(f"{exc.format_message()}{where}", InputError.exit_code)
        except click.ClickException as exc:
            _fail(exc.format_message(), exc.exit_code)
        except click.Abort:
            _fail("interrupted", 130)
        except Terminated as exc:
            _fail(f"terminated by {signal.Signals(exc.signum).name}", 128 + exc.signum)
        finally:
            restore_handlers(handlers)
        sys.exit(result if isinstance(result, int) else 0)


def _fail(message: str, code: int):
    click.echo(f"kirigami: error: {printable(' '.join(message.split()))}", err=True)
    sys.exit(code)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="kirigami")
def main():
    """Design shape-morphing kirigami sheets for laser cutting.

    Describe a 3D target shape by its curves in a TOML file; get a flat sheet with
    parallel cuts that pops up into that shape when stretched by the strain printed.
    """


#: The options of ``design`` that override the target's ``[sheet]`` keys of that name.
_SHEET_KEYS = (
    "thickness",
    "material",
    "ribbon_width",
    "ribbon_count",
    "cut_width",
    "boundary_width",
    "min_slit_length",
)

#: ``design``'s, with the one that applies to a single sheet only (not a gripper's units).
_DESIGN_SHEET_KEYS = (*_SHEET_KEYS, "end_ribbon_width")


@main.command(
    epilog="Example:\n\n\b\n  kirigami design designs/droplet.toml -o out "
    "--format dxf,svg --preview"
)
@click.argument("target", type=click.Path(dir_okay=False, path_type=Path))
@cli_options.output_dir
@click.option(
    "--format",
    "formats",
    default=",".join(defaults.DESIGN_OUTPUTS),
    show_default=True,
    help="Comma-separated outputs: dxf, svg, json (report), png (preview).",
)
@click.option("--preview", is_flag=True, help="Also write a PNG preview (same as adding png).")
@cli_options.sheet_options("the file's [sheet] table", "the file's [sheet] table")
@click.option("--ribbon-count", type=int, help="Number of ribbons (instead of a width).")
@click.option(
    "--min-slit-length",
    type=float,
    help="Shorter slits are not cut (mm; default "
    f"{defaults.MIN_SLIT_LENGTH_WIDTHS:g} ribbon widths).",
)
@click.option(
    "--end-ribbon-width",
    type=float,
    help="Grade the ends: beyond the constant pitch, narrower ribbons down to this "
    "width (mm) wherever their slits are long enough, so the solid ends shorten.",
)
@click.option(
    "--slit-style",
    type=click.Choice(defaults.SLIT_STYLES),
    default=defaults.SLIT_STYLE,
    show_default=True,
    help="Slits as single centre lines, or as closed slots of the cut width.",
)
@click.option("--rounded-ends", is_flag=True, help="Round slot ends (stress relief; slot style).")
@click.option(
    "--kerf",
    type=float,
    default=defaults.KERF,
    show_default=True,
    help="Laser kerf in mm (0: leave it).",
)
@click.option(
    "--stroke-width",
    type=float,
    default=defaults.STROKE_WIDTH,
    show_default=True,
    help="SVG stroke in mm.",
)
@click.option("--reference-square", type=float, help="Add a scale-check square of this side (mm).")
@click.option(
    "--min-ligament",
    type=float,
    default=defaults.MIN_LIGAMENT,
    show_default=True,
    help="Narrowest material between two cuts or a cut and the edge, mm.",
)
@click.option("--bed-size", metavar="WxH", help="Laser bed in mm, e.g. 600x400: refuse larger.")
@click.option(
    "--grip-tabs", type=float, metavar="LENGTH", help="Add a grip tab this long (mm) at each end."
)
@click.option(
    "--grip-tab-width",
    type=float,
    help=f"Grip tab width in mm (default {defaults.GRIP_TAB_WIDTH:g}).",
)
@click.option(
    "--grip-hole",
    type=float,
    help=f"Pin hole in each grip tab, mm (default {defaults.GRIP_HOLE_DIAMETER:g}; 0: none).",
)
@click.option(
    "--method",
    type=click.Choice(defaults.METHODS),
    default=defaults.METHOD,
    show_default=True,
    help="Inverse method: the paper's affine map, per-piece isometry, refinement against "
    "the forward model, or the cheapest that meets --tolerance.",
)
@click.option(
    "--tolerance",
    type=float,
    default=defaults.TOLERANCE,
    show_default=True,
    help="For --method auto: surface distance to the target, % of target length.",
)
@click.option(
    "--max-error",
    type=float,
    default=defaults.MAX_ERROR,
    show_default=True,
    help="Refuse a design whose predicted shape misses the target by more (% of length).",
)
@click.option("--no-verify", is_flag=True, help="Skip the forward-model check of the design.")
@click.option(
    "--verify-model",
    type=click.Choice(defaults.VERIFY_MODELS),
    default=defaults.VERIFY_MODEL,
    show_default=True,
    help="Model of the check: planar (energy) or the 3D model of the whole sheet (shell, "
    "slower; its peak strain over ribbons and band is then the material check's).",
)
@click.option(
    "--polish",
    type=int,
    default=defaults.POLISH,
    show_default=True,
    help="With --method optimize (or auto, when it gets there): energy-model solves spent "
    "after the search on the surface distance itself; each costs about five of the "
    "search's trials.",
)
@cli_options.boundary_samples
@cli_options.grip_options("With --verify-model shell, the 3D model")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
def design(target, output_dir, formats, preview, no_verify, quiet, **options):
    """Design the flat precursor of TARGET (a .toml file) and write its cut files.

    TARGET describes the 3D shape by its curves (the format: docs/target-format.md,
    also written by `kirigami examples DIR`); a
    file with a [precursor] table gives a flat sheet directly and is laid out
    and exported as it is; one with [[layer]] tables, a file per layer.
    """
    from kirigami_cli.app.design_run import design_options
    from kirigami_cli.app.dispatch import design_file
    from kirigami_cli.io.export import write_outputs

    chosen = _choose(formats, defaults.DESIGN_FORMATS) + (("png",) if preview else ())
    sheet = {key: options.pop(key) for key in _DESIGN_SHEET_KEYS}
    if options["grip_tabs"] is None:
        for name in ("grip_tab_width", "grip_hole"):
            if options[name] is not None:
                raise InputError("only applies with --grip-tabs LENGTH", field=_flag(name))
    # every other option is a parameter of design_options, named alike
    with _as_options(*options):
        run_options = design_options(verify=not no_verify, **options)
    if no_verify and options["method"] in ("optimize", "auto"):
        raise InputError(f"--method {options['method']} needs the forward model; drop --no-verify")
    with progress_lines(quiet):
        run = design_file(target, run_options, sheet_overrides=sheet)
    files = run.files(output_dir, chosen)
    write_outputs(files)
    _print_run(run, files, quiet)


@main.command(
    epilog="Example:\n\n\b\n  kirigami examples my-targets\n"
    "  kirigami design my-targets/designs/droplet.toml -o out\n",
)
@click.argument("directory", type=click.Path(file_okay=False, path_type=Path))
@click.option("--force", is_flag=True, help="Replace example files edited since they were copied.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
def examples(directory, force, quiet):
    """Copy the bundled example targets into DIRECTORY.

    DIRECTORY/designs/ gets the droplet and vase targets and the multi-unit wave,
    DIRECTORY/designs/fig1/ the paper's Fig. 1 sheets, DIRECTORY/docs/ the target
    format. A file already there that differs from its example (one you edited)
    stops the copy before anything is written, unless --force.
    """
    from kirigami_cli.app.examples import files_to_write
    from kirigami_cli.io.export import write_outputs

    files = files_to_write(directory, force)
    write_outputs(files)
    if not quiet:
        click.echo(f"wrote {len(files)} files into {printable(str(directory))}")
        for path in files:
            click.echo(f"  {printable(str(path))}")


def _strains(value: str) -> list[float]:
    """``0.3`` or ``START:STOP:COUNT`` (inclusive, like numpy.linspace)."""
    parts = value.split(":")
    try:
        if len(parts) == 1:
            values = [float(parts[0])]
        elif len(parts) == 3:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if not 1 <= count <= MAX_SWEEP:
                raise InputError(
                    f"a sweep has 1 to {MAX_SWEEP} strains, not {count}", field="--strain"
                )
            step = (stop - start) / (count - 1) if count > 1 else 0.0
            values = [start + k * step for k in range(count)]
        else:
            raise ValueError
    except ValueError:
        raise InputError(
            f"'{value}' is neither a strain (0.3) nor a sweep START:STOP:COUNT (0:1.5:31)",
            field="--strain",
        ) from None
    return [check_number(v, "--strain", positive=False, lo=0.0, hi=MAX_STRAIN) for v in values]


@main.command(
    epilog="Examples:\n\n\b\n  kirigami predict designs/fig1/circle.toml --strain 0.3 -o out\n"
    "  kirigami predict out/droplet.json -o out          (at the design's eps_re)\n"
    "  kirigami predict mysheet.dxf --strain 0:1.5:31 --buckling -o out"
)
@click.argument("source", type=click.Path(dir_okay=False, path_type=Path))
@click.option(
    "--strain",
    "strain_text",
    help="Strain, or a sweep START:STOP:COUNT. Default: the design's eps_re.",
)
@click.option(
    "--model",
    type=click.Choice(defaults.MODELS),
    default=defaults.MODEL,
    show_default=True,
    help="Forward model: planar, with the boundary an inextensible elastic rod (energy) or "
    "the affine map (kinematic); the 3D model of the whole sheet (shell); or auto, the "
    "cheapest whose known error is within --tolerance.",
)
@click.option(
    "--tolerance",
    type=float,
    default=defaults.TOLERANCE,
    show_default=True,
    help="--model auto: largest known error accepted (% of the sheet's length).",
)
@cli_options.output_dir
@click.option(
    "--format",
    "formats",
    default=",".join(defaults.PREDICT_OUTPUTS),
    show_default=True,
    help="Comma-separated outputs: ply, obj, stl (surface mesh), csv (profiles), png, json.",
)
@cli_options.sheet_options(
    "the target's [sheet] table or the report; inferred from a DXF",
    "the target's [sheet] table or the report",
)
@cli_options.boundary_samples
@click.option(
    "--buckling", is_flag=True, help="Report when each ribbon buckles, and the critical strain."
)
@click.option(
    "--dxf-units",
    metavar="UNIT",
    help="Units of a DXF's coordinates (mm, cm, m, in, ...), replacing its $INSUNITS.",
)
@click.option(
    "--mesh-refinement",
    type=int,
    default=defaults.MESH_REFINEMENT,
    show_default=True,
    help="3D model: each ribbon is 2 x this many elements wide.",
)
@cli_options.grip_options("3D model")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
def predict(
    source,
    strain_text,
    model,
    output_dir,
    formats,
    material,
    thickness,
    ribbon_width,
    cut_width,
    boundary_width,
    boundary_samples,
    buckling,
    dxf_units,
    mesh_refinement,
    grip,
    grip_size,
    tolerance,
    quiet,
):
    """Predict the 3D shape SOURCE takes when stretched.

    SOURCE is a target (.toml, designed first), a flat sheet (.toml with a
    [precursor] table, e.g. designs/fig1/; with a [knee] table, on a bending
    knee), stacked layers (.toml with [[layer]] tables, each at its own strain),
    a design report (.json, read with the DXF beside it) or any DXF of a
    parallel-cut sheet.
    """
    from kirigami_cli.app.dispatch import predict_file
    from kirigami_cli.io.export import write_outputs

    chosen = _choose(formats, defaults.PREDICT_FORMATS)
    check_number(
        boundary_samples,
        "--boundary-samples",
        integer=True,
        lo=MIN_BOUNDARY_SAMPLES,
        hi=MAX_BOUNDARY_SAMPLES,
    )
    check_optional(thickness, "--thickness", lo=MIN_THICKNESS, hi=MAX_THICKNESS)
    widths = {
        "ribbon_width": ribbon_width,
        "cut_width": cut_width,
        "boundary_width": boundary_width,
    }
    for name, value in widths.items():
        check_optional(value, _flag(name), hi=MAX_SIZE)
    check_number(mesh_refinement, "--mesh-refinement", integer=True, lo=1, hi=MAX_REFINEMENT)
    check_optional(grip_size, "--grip-size", hi=MAX_SIZE)
    check_number(tolerance, "--tolerance", lo=0.0, hi=100.0)
    strains = _strains(strain_text) if strain_text is not None else None
    with (
        _as_options(
            "strain", "material", "buckling", "model", "grip", "grip_size", units="--dxf-units"
        ),
        progress_lines(quiet),
    ):
        run = predict_file(
            source,
            strains,
            model=model,
            material=material,
            thickness=thickness,
            sheet_overrides=widths,
            boundary_samples=boundary_samples,
            buckling=buckling,
            dxf_units=dxf_units,
            refinement=mesh_refinement,
            grip=grip,
            grip_size=grip_size,
            tolerance=tolerance,
        )
    files = run.files(output_dir, chosen)
    write_outputs(files)
    _print_run(run, files, quiet)


@main.command(
    epilog="Examples:\n\n\b\n  kirigami gripper 1 -o out      (two circles: designs/gripper.toml)\n"
    "  kirigami gripper 0.5 --strain 0.1:0.3:3 -o out"
)
@click.argument("k_bo", type=float)
@click.option(
    "--width",
    type=float,
    default=30.0,
    show_default=True,
    help="Length along the stretch (mm): the end units' and the gripped edges'.",
)
@click.option(
    "--gap",
    type=float,
    default=8.0,
    show_default=True,
    help="Distance between the two end units (mm).",
)
@click.option("--name", help="File stem [default: gripper-k<K_BO>].")
@click.option(
    "--strain",
    "strain_text",
    help="Also predict it with the 3D model at this strain or sweep START:STOP:COUNT "
    "and report its closing angle (about half a minute a strain).",
)
@click.option(
    "--grip",
    type=click.Choice(defaults.GRIPS),
    default="jaw",
    show_default=True,
    help="3D model's grip (as predict's).",
)
@cli_options.output_dir
@click.option(
    "--format",
    "formats",
    default="dxf,svg,json",
    show_default=True,
    help="Comma-separated design outputs: dxf, svg, json, png (NAME.toml is always "
    "written; NAME-closing.csv with --strain).",
)
@cli_options.sheet_options("the bundled gripper's", "the bundled gripper's")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
def gripper(k_bo, width, gap, name, strain_text, grip, output_dir, formats, quiet, **sheet):
    """Lay out a gripper of normalised boundary curvature K_BO, and how far it closes.

    Two elliptical end units (semi-axes WIDTH/2 along the stretch, K_BO times that
    across it: their boundary curvature at the far tip is K_BO / (WIDTH/2)) bridged
    by a biconcave unit; K_BO = 1 is two circles. Writes NAME.toml (a [precursor]
    file for design and predict) and its cut files. The sheet is the bundled
    gripper's (PET 0.127 mm, 1.5 mm ribbons, 0.2 mm slits, 1 mm band) unless the
    options say otherwise.
    """
    from kirigami_cli.app.gripper_run import run_gripper
    from kirigami_cli.io.export import write_outputs

    chosen = _choose(formats, defaults.DESIGN_FORMATS)
    strains = _strains(strain_text) if strain_text is not None else None
    if strains is not None and any(b <= a for a, b in zip(strains, strains[1:], strict=False)):
        raise InputError("the strains of a gripper's sweep must increase", field="--strain")
    fields = {f"sheet.{key}": _flag(key) for key in _SHEET_KEYS}
    with _as_options("width", "gap", *_SHEET_KEYS, k_bo="K_BO", **fields), progress_lines(quiet):
        run = run_gripper(
            k_bo, width=width, gap=gap, name=name, sheet=sheet, strains=strains, grip=grip
        )
    files = run.files(output_dir, chosen)
    write_outputs(files)
    _print_run(run, files, quiet)


if __name__ == "__main__":  # pragma: no cover
    main()
