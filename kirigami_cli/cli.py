"""The ``kirigami`` command: parse, call, print. No numerics here."""

from __future__ import annotations

import signal
import sys
import threading
from pathlib import Path

import click

from kirigami_cli import __version__
from kirigami_cli.errors import InputError, KirigamiError
from kirigami_cli.io.inputs import printable

FORMATS = ("dxf", "svg", "json", "png")


def _choose(value: str, allowed: tuple[str, ...]) -> tuple[str, ...]:
    chosen = tuple(dict.fromkeys(f.strip().lower() for f in value.split(",") if f.strip()))
    bad = [f for f in chosen if f not in allowed]
    if bad or not chosen:
        raise InputError(
            f"unknown format '{bad[0] if bad else value}' (choose from {', '.join(allowed)})",
            field="--format",
        )
    return chosen


_output_dir = click.option(
    "-o",
    "--output-dir",
    # readable=False: a write-only directory is fine for writing (a permission
    # problem there is an output error, exit 4, found when writing).
    type=click.Path(file_okay=False, readable=False, path_type=Path),
    default=Path("."),
    show_default=True,
    help="Directory for the output files (created if missing).",
)


def _sheet_options(command):
    """The sheet overrides ``design`` and ``predict`` share (a DXF infers the widths)."""
    for option in reversed(
        [
            click.option("--thickness", type=float, help="Sheet thickness in mm."),
            click.option("--material", help="Material preset (PET, PDMS)."),
            click.option(
                "--ribbon-width", type=float, help="Ribbon width in mm (a DXF's is inferred)."
            ),
            click.option("--cut-width", type=float, help="Slit width in mm."),
            click.option(
                "--boundary-width",
                type=float,
                help="Boundary ribbon width in mm (a DXF's is inferred).",
            ),
        ]
    ):
        command = option(command)
    return command


class _Group(click.Group):
    """Every error becomes one line on stderr and a distinct exit code, never a traceback.

    Exit codes: 2 input (including bad command-line syntax), 3 infeasible design,
    4 output could not be written; see :mod:`kirigami_cli.errors`.
    """

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        handlers = _handle_termination()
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
            _restore_handlers(handlers)
        sys.exit(result if isinstance(result, int) else 0)


def _fail(message: str, code: int):
    click.echo(f"kirigami: error: {printable(' '.join(message.split()))}", err=True)
    sys.exit(code)


class Terminated(BaseException):
    """Raised by the SIGTERM/SIGHUP handler, so cleanup runs as for Ctrl-C."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _raise_terminated(signum, frame):
    raise Terminated(signum)


def _handle_termination() -> dict:
    """Turn SIGTERM and SIGHUP into :class:`Terminated` (unless they are ignored, as
    under nohup), so an output set being written is finished or rolled back.

    Returns the previous handlers, for :func:`_restore_handlers`.
    """
    previous = {}
    if threading.current_thread() is not threading.main_thread():
        return previous  # only the main thread may set handlers
    for name in ("SIGTERM", "SIGHUP"):
        signum = getattr(signal, name, None)
        if signum is not None and signal.getsignal(signum) == signal.SIG_DFL:
            previous[signum] = signal.signal(signum, _raise_terminated)
    return previous


def _restore_handlers(previous: dict) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, handler)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="kirigami")
def main():
    """Design shape-morphing kirigami sheets for laser cutting.

    Describe a 3D target shape by its curves in a TOML file; get a flat sheet with
    parallel cuts that pops up into that shape when stretched by the strain printed.
    """


@main.command(
    epilog="Example:\n\n\b\n  kirigami design designs/droplet.toml -o out "
    "--format dxf,svg --preview"
)
@click.argument("target", type=click.Path(dir_okay=False, path_type=Path))
@_output_dir
@click.option(
    "--format",
    "formats",
    default="dxf,svg,json",
    show_default=True,
    help="Comma-separated outputs: dxf, svg, json (report), png (preview).",
)
@click.option("--preview", is_flag=True, help="Also write a PNG preview (same as adding png).")
@_sheet_options
@click.option("--ribbon-count", type=int, help="Number of ribbons (instead of a width).")
@click.option("--min-slit-length", type=float, help="Shorter slits are not cut (mm).")
@click.option(
    "--slit-style",
    type=click.Choice(["line", "slot"]),
    default="line",
    show_default=True,
    help="Slits as single centre lines, or as closed slots of the cut width.",
)
@click.option("--rounded-ends", is_flag=True, help="Round slot ends (stress relief; slot style).")
@click.option(
    "--kerf", type=float, default=0.0, show_default=True, help="Laser kerf in mm (0: leave it)."
)
@click.option(
    "--stroke-width", type=float, default=0.01, show_default=True, help="SVG stroke in mm."
)
@click.option("--reference-square", type=float, help="Add a scale-check square of this side (mm).")
@click.option(
    "--min-ligament",
    type=float,
    help="Narrowest material between two cuts or a cut and the edge, mm (default 0.5).",
)
@click.option("--bed-size", metavar="WxH", help="Laser bed in mm, e.g. 600x400: refuse larger.")
@click.option(
    "--grip-tabs", type=float, metavar="LENGTH", help="Add a grip tab this long (mm) at each end."
)
@click.option("--grip-tab-width", type=float, help="Grip tab width in mm (default 10).")
@click.option("--grip-hole", type=float, help="Pin hole in each grip tab, mm (default 3; 0: none).")
@click.option(
    "--method",
    type=click.Choice(["affine", "local", "optimize", "auto"]),
    default="affine",
    show_default=True,
    help="Inverse method: the paper's affine map, per-piece isometry, refinement against "
    "the forward model, or the cheapest that meets --tolerance.",
)
@click.option(
    "--tolerance",
    type=float,
    default=3.0,
    show_default=True,
    help="For --method auto: max backbone deviation, % of target length.",
)
@click.option(
    "--max-error",
    type=float,
    default=20.0,
    show_default=True,
    help="Refuse a design whose predicted shape misses the target by more (% of length).",
)
@click.option("--no-verify", is_flag=True, help="Skip the forward-model check of the design.")
@click.option("-q", "--quiet", is_flag=True, help="Print nothing on success.")
def design(
    target,
    output_dir,
    formats,
    preview,
    thickness,
    material,
    ribbon_width,
    ribbon_count,
    cut_width,
    boundary_width,
    min_slit_length,
    slit_style,
    rounded_ends,
    kerf,
    stroke_width,
    reference_square,
    min_ligament,
    bed_size,
    grip_tabs,
    grip_tab_width,
    grip_hole,
    method,
    tolerance,
    max_error,
    no_verify,
    quiet,
):
    """Design the flat precursor of TARGET (a .toml file) and write its cut files.

    TARGET describes the 3D shape by its curves (see docs/target-format.md); a
    file with a [precursor] table gives a flat sheet directly and is laid out
    and exported as it is.
    """
    from kirigami_cli.design.fabrication import (
        check_layout,
        fabrication_options,
        grip_report,
        grip_summary,
    )
    from kirigami_cli.design.pipeline import Options, make_design, make_precursor_design
    from kirigami_cli.design.target import PrecursorSpec
    from kirigami_cli.geometry.layout import layout_from_precursor
    from kirigami_cli.io.export import (
        checksums,
        dxf_string,
        preview_png,
        report_json,
        svg_string,
        write_outputs,
    )
    from kirigami_cli.io.target_file import check_number, load_document

    chosen = _choose(formats, FORMATS) + (("png",) if preview else ())
    for name, value in (("--kerf", kerf), ("--stroke-width", stroke_width)):
        check_number(value, name, positive=name != "--kerf", lo=0.0, hi=10.0)
    if reference_square is not None:
        check_number(reference_square, "--reference-square", hi=500.0)
    fab = fabrication_options(min_ligament, bed_size, grip_tabs, grip_tab_width, grip_hole)
    overrides = {
        "thickness": thickness,
        "material": material,
        "ribbon_width": ribbon_width,
        "ribbon_count": ribbon_count,
        "cut_width": cut_width,
        "boundary_width": boundary_width,
        "min_slit_length": min_slit_length,
    }
    check_number(tolerance, "--tolerance", hi=100.0)
    check_number(max_error, "--max-error", hi=1000.0)
    if no_verify and method in ("optimize", "auto"):
        raise InputError(f"--method {method} needs the forward model; drop --no-verify")
    tgt = load_document(target, overrides)
    if isinstance(tgt, PrecursorSpec):
        result = make_precursor_design(tgt)
    else:
        opts = Options(
            method=method, verify=not no_verify, tolerance=tolerance, max_error=max_error
        )
        result = make_design(tgt, opts)
    layout = layout_from_precursor(
        result.precursor,
        slit_style=slit_style,
        rounded_ends=rounded_ends,
        reference_square=reference_square,
        kerf=kerf,
        grip_tabs=fab.grip_tabs,
    )
    # Refuse a layout that would not cut out one sound sheet before any file is touched.
    fab_warnings = check_layout(
        result.precursor, layout, min_ligament=fab.min_ligament, kerf=kerf, bed_size=fab.bed_size
    )
    report = dict(result.report, warnings=[*result.report["warnings"], *fab_warnings])
    if fab.grip_tabs is not None and result.mapping is not None:
        report["grip_tabs"] = grip_report(result.precursor, result.mapping.eps_re, fab.grip_tabs)
    renderers = {
        "dxf": lambda: dxf_string(layout),
        "svg": lambda: svg_string(layout, stroke_width=stroke_width),
        "png": lambda: preview_png(layout, title=_title(result)),
    }
    files: dict[Path, str | bytes] = {
        output_dir / f"{tgt.name}.{fmt}": renderers[fmt]()
        for fmt in dict.fromkeys(chosen)
        if fmt != "json"
    }
    if "json" in chosen:
        # The report comes last and lists its siblings: a mixed set is detectable.
        report["outputs"] = checksums(files)
        files[output_dir / f"{tgt.name}.json"] = report_json(report)
    write_outputs(files)
    if not quiet:
        lines = _summary(result, files).splitlines()
        if "grip_tabs" in report:
            lines.insert(-1, grip_summary(report["grip_tabs"]))
        click.echo(printable("\n".join(lines)))
    for warning in report["warnings"]:
        click.echo(f"kirigami: warning: {printable(warning)}", err=True)


def _title(result) -> str:
    if result.mapping is None:
        return result.report["name"]
    return (
        f"{result.report['name']}: eps_re = {result.mapping.eps_re:.4f} ({result.mapping.method})"
    )


def _summary(result, files) -> str:
    r = result.report
    mp = result.mapping
    if mp is None:
        sheet = r["sheet"]
        return "\n".join(
            [
                f"{r['name']}: flat sheet {sheet['width_mm']:.2f} x {sheet['height_mm']:.2f} mm, "
                f"{r['slit_count']} slits, {r['ribbon_count']} ribbons, "
                f"cut length {r['total_cut_length_mm']:.1f} mm",
                "  (a [precursor] file: no target, so no eps_re; see kirigami predict)",
                "  wrote " + ", ".join(str(p) for p in files),
            ]
        )
    grip = r["grip_distance_mm"]
    lengths = r["ribbon_lengths_mm"]
    sheet = r["sheet"]
    fit = r["geodesic_fit"]
    fit_text = (
        f"geodesic fit rms {fit['residual_rms_mm']:.3g} mm" if fit else "geodesic given as h/c"
    )
    ref = r.get("reference") or {}
    ref_text = ""
    if "eps_re" in ref:
        ref_text = f"; {ref.get('source') or 'reference'}: {ref['eps_re']:g}"
    lines = [
        f"{r['name']}: eps_re = {mp.eps_re:.4f}  (stretch grip to grip "
        f"{grip['flat']:.2f} -> {grip['stretched']:.2f} mm{ref_text})",
        f"  eta_x = {mp.eta_x:.4f}, eta_y = {mp.eta_y:.4f}, m = {mp.m:.4f}, "
        f"h/c = {mp.apex_to_chord:.4f} ({fit_text})",
        f"  sheet {sheet['width_mm']:.2f} x {sheet['height_mm']:.2f} mm, "
        f"{r['slit_count']} slits, {r['ribbon_count']} ribbons "
        f"{min(lengths):.2f}-{max(lengths):.2f} mm long, "
        f"cut length {r['total_cut_length_mm']:.1f} mm",
        f"  peak bending strain {100 * r['peak_bending_strain']:.2f} % "
        f"({sheet['material']}, {sheet['thickness_mm']:g} mm; "
        f"{r['peak_bending_strain_source']})",
    ]
    v = r.get("verification")
    if v:
        lines.append(
            f"  verified ({v['model']} model at eps_re): backbone max "
            f"{v['backbone_max_mm']:.3g} mm ({v['backbone_max_percent']:.2f} % of length), "
            f"rms {v['backbone_rms_mm']:.3g} mm; outline max {v['boundary_max_mm']:.3g} mm"
        )
    else:
        lines.append("  not verified (--no-verify)")
    lines += [f"  {note}" for note in r.get("notes", [])]
    lines.append("  wrote " + ", ".join(str(p) for p in files))
    return "\n".join(lines)


def _strains(value: str) -> list[float]:
    """``0.3`` or ``START:STOP:COUNT`` (inclusive, like numpy.linspace)."""
    import math

    from kirigami_cli.io.target_file import check_number

    parts = value.split(":")
    try:
        if len(parts) == 1:
            values = [float(parts[0])]
        elif len(parts) == 3:
            start, stop, count = float(parts[0]), float(parts[1]), int(parts[2])
            if not 1 <= count <= 1000:
                raise InputError(f"a sweep has 1 to 1000 strains, not {count}", field="--strain")
            step = (stop - start) / (count - 1) if count > 1 else 0.0
            values = [start + k * step for k in range(count)]
        else:
            raise ValueError
    except ValueError:
        raise InputError(
            f"'{value}' is neither a strain (0.3) nor a sweep START:STOP:COUNT (0:1.5:31)",
            field="--strain",
        ) from None
    for v in values:
        if not math.isfinite(v):
            raise InputError(f"must be finite, not {v}", field="--strain")
        check_number(v, "--strain", positive=False, lo=0.0, hi=10.0)
    return values


PREDICT_FORMATS = ("ply", "obj", "stl", "csv", "png", "json")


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
    type=click.Choice(["energy", "kinematic"]),
    default="energy",
    show_default=True,
    help="Boundary model: inextensible elastic rod (energy) or the affine map (kinematic).",
)
@_output_dir
@click.option(
    "--format",
    "formats",
    default="ply,csv,png,json",
    show_default=True,
    help="Comma-separated outputs: ply, obj, stl (surface mesh), csv (profiles), png, json.",
)
@_sheet_options
@click.option(
    "--boundary-samples",
    type=int,
    default=128,
    show_default=True,
    help="Boundary segments per half.",
)
@click.option(
    "--buckling", is_flag=True, help="Report when each ribbon buckles, and the critical strain."
)
@click.option(
    "--dxf-units",
    metavar="UNIT",
    help="Units of a DXF's coordinates (mm, cm, m, in, ...), replacing its $INSUNITS.",
)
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
    quiet,
):
    """Predict the 3D shape SOURCE takes when stretched.

    SOURCE is a target (.toml, designed first), a flat sheet (.toml with a
    [precursor] table, e.g. designs/fig1/), a design report (.json, read with the
    DXF beside it) or any DXF of a parallel-cut sheet.
    """
    from kirigami_cli.app.predict_run import run_prediction
    from kirigami_cli.io.export import write_outputs
    from kirigami_cli.io.target_file import check_number
    from kirigami_cli.limits import MAX_THICKNESS, MIN_THICKNESS

    chosen = _choose(formats, PREDICT_FORMATS)
    check_number(boundary_samples, "--boundary-samples", integer=True, lo=8, hi=1024)
    if thickness is not None:
        check_number(thickness, "--thickness", lo=MIN_THICKNESS, hi=MAX_THICKNESS)
    for name, value in (
        ("--ribbon-width", ribbon_width),
        ("--cut-width", cut_width),
        ("--boundary-width", boundary_width),
    ):
        if value is not None:
            check_number(value, name, hi=1500.0)
    strains = _strains(strain_text) if strain_text is not None else None
    run = run_prediction(
        source,
        strains,
        model=model,
        material=material,
        thickness=thickness,
        sheet_overrides={
            "ribbon_width": ribbon_width,
            "cut_width": cut_width,
            "boundary_width": boundary_width,
        },
        boundary_samples=boundary_samples,
        buckling=buckling,
        dxf_units=dxf_units,
    )
    files = run.files(output_dir, chosen)
    write_outputs(files)
    if not quiet:
        click.echo(printable(run.summary()))
        click.echo(printable("  wrote " + ", ".join(str(p) for p in files)))
    for warning in run.warnings:
        click.echo(f"kirigami: warning: {printable(warning)}", err=True)


if __name__ == "__main__":  # pragma: no cover
    main()
