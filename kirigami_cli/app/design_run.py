"""`kirigami design` without the command line: design, lay out, check, render.

:func:`run_design` loads a target (or a ``[precursor]`` sheet), designs it, lays
it out for the laser and refuses a layout that would not cut out one sound sheet;
the :class:`DesignRun` it returns renders its files as strings/bytes only
(:func:`kirigami_cli.io.export.write_outputs` writes them) and its summary.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path

from kirigami_cli.app.predict_run import sway_note
from kirigami_cli.defaults import (
    BOUNDARY_SAMPLES,
    DESIGN_FORMATS,
    GRIP,
    GRIPS,
    KERF,
    MAX_ERROR,
    METHOD,
    METHODS,
    MIN_LIGAMENT,
    POLISH,
    SEARCHING_METHODS,
    SLIT_STYLE,
    SLIT_STYLES,
    STROKE_WIDTH,
    SVG_MARGIN,
    TOLERANCE,
    VERIFY_MODEL,
    VERIFY_MODELS,
)
from kirigami_cli.design.fabrication import FabricationOptions, check_layout, fabrication_options
from kirigami_cli.design.flat_sheet import make_precursor_design
from kirigami_cli.design.grips import GripDistances, grip_distances
from kirigami_cli.design.pipeline import Design, Options, make_design
from kirigami_cli.design.target import PrecursorSpec, StackSpec, Target
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.layout import CutLayout, layout_from_precursor
from kirigami_cli.limits import (
    MAX_BOUNDARY_SAMPLES,
    MAX_KERF,
    MAX_MAX_ERROR,
    MAX_POLISH,
    MAX_REFERENCE_SQUARE,
    MAX_SIZE,
    MAX_STROKE_WIDTH,
    MAX_TOLERANCE,
    MIN_BOUNDARY_SAMPLES,
)
from kirigami_cli.tolerances import GEOM_TOL
from kirigami_cli.validation import check_choice, check_integer, check_number, check_optional


@dataclass(frozen=True)
class DesignOptions:
    """How to design and lay out, validated (build it with :func:`design_options`).

    Attributes
    ----------
    method : str
        Inverse method (:data:`~kirigami_cli.defaults.METHODS`).
    verify : bool
        Check the design with the forward model (``optimize`` and ``auto`` always do).
    tolerance, max_error : float
        % of target length: what ``auto`` aims for; the largest deviation accepted.
    boundary_samples : int
        Boundary segments per half of the forward model.
    verify_model : str
        ``energy`` or ``shell``: the model of the final check.
    grip, grip_size : str, float or None
        How the 3D model's check holds the sheet, and the size of that hold (mm;
        None: the grip's default).
    polish : int
        Energy-model solves ``optimize`` spends on the surface distance itself.
    slit_style : str
        ``line`` or ``slot``.
    rounded_ends : bool
        Round slot ends.
    kerf, stroke_width : float
        Laser kerf and SVG stroke width (mm).
    reference_square : float or None
        Side of a scale-check square (mm).
    fabrication : FabricationOptions
        Smallest ligament, laser bed, grip tabs.
    """

    method: str = METHOD
    verify: bool = True
    tolerance: float = TOLERANCE
    max_error: float = MAX_ERROR
    boundary_samples: int = BOUNDARY_SAMPLES
    verify_model: str = VERIFY_MODEL
    slit_style: str = SLIT_STYLE
    rounded_ends: bool = False
    kerf: float = KERF
    stroke_width: float = STROKE_WIDTH
    reference_square: float | None = None
    fabrication: FabricationOptions = field(default_factory=FabricationOptions)
    grip: str = GRIP
    grip_size: float | None = None
    polish: int = POLISH


def design_options(
    *,
    method: str = METHOD,
    verify: bool = True,
    tolerance: float = TOLERANCE,
    max_error: float = MAX_ERROR,
    boundary_samples: int = BOUNDARY_SAMPLES,
    verify_model: str = VERIFY_MODEL,
    slit_style: str = SLIT_STYLE,
    rounded_ends: bool = False,
    kerf: float = KERF,
    stroke_width: float = STROKE_WIDTH,
    reference_square: float | None = None,
    min_ligament: float | None = MIN_LIGAMENT,
    bed_size: str | None = None,
    grip_tabs: float | None = None,
    grip_tab_width: float | None = None,
    grip_hole: float | None = None,
    grip: str | None = None,
    grip_size: float | None = None,
    polish: int = POLISH,
) -> DesignOptions:
    """Validate the options of a design run.

    The fabrication options are those of
    :func:`~kirigami_cli.design.fabrication.fabrication_options`.

    Raises
    ------
    InputError
        Naming the parameter (``kerf``, ``grip_hole``, ...) of the first value out
        of range, checked in the order kerf, stroke_width, reference_square, the
        fabrication options, tolerance, max_error, method, boundary_samples,
        verify_model, grip and grip_size (which apply to the 3D model's check only:
        given with another, an error), polish (``optimize`` and ``auto`` only),
        slit_style.
    """
    kerf = check_number(kerf, "kerf", positive=False, lo=0.0, hi=MAX_KERF)
    stroke_width = check_number(stroke_width, "stroke_width", hi=MAX_STROKE_WIDTH)
    reference_square = check_optional(reference_square, "reference_square", hi=MAX_REFERENCE_SQUARE)
    fab = fabrication_options(min_ligament, bed_size, grip_tabs, grip_tab_width, grip_hole)
    verify_model = check_choice(verify_model, "verify_model", VERIFY_MODELS)
    for name, value in (("grip", grip), ("grip_size", grip_size)):
        if value is not None and (verify_model != "shell" or not verify):
            raise InputError(
                "only applies to the 3D model's check (--verify-model shell)", field=name
            )
    tolerance = check_number(tolerance, "tolerance", hi=MAX_TOLERANCE)
    max_error = check_number(max_error, "max_error", hi=MAX_MAX_ERROR)
    method = check_choice(method, "method", METHODS)
    polish = check_integer(polish, "polish", lo=0, hi=MAX_POLISH)
    if polish and method not in ("optimize", "auto"):
        raise InputError("only applies with --method optimize or auto", field="polish")
    return DesignOptions(
        verify=bool(verify),
        tolerance=tolerance,
        max_error=max_error,
        method=method,
        boundary_samples=check_integer(
            boundary_samples, "boundary_samples", lo=MIN_BOUNDARY_SAMPLES, hi=MAX_BOUNDARY_SAMPLES
        ),
        verify_model=verify_model,
        grip=GRIP if grip is None else check_choice(grip, "grip", GRIPS),
        grip_size=check_optional(grip_size, "grip_size", hi=MAX_SIZE),
        polish=polish,
        slit_style=check_choice(slit_style, "slit_style", SLIT_STYLES),
        rounded_ends=bool(rounded_ends),
        kerf=kerf,
        stroke_width=stroke_width,
        reference_square=reference_square,
        fabrication=fab,
    )


@dataclass(frozen=True)
class DesignRun:
    """One design, laid out for the laser and checked for fabrication.

    Attributes
    ----------
    design : Design
        The design (of a target, or of a ``[precursor]`` sheet: then its mapping is None).
    layout : CutLayout
        What the laser cuts.
    options : DesignOptions
    fabrication_warnings : tuple of str
        From the fabrication check (the bed fits only turned; a grip tab adds
        material beside a tapering end).
    grips : GripDistances or None
        Grip-to-grip distances, with grip tabs on a target's design.
    page_offset : tuple of float
        Where the sheet sits in the cut files: its point ``(x, y)`` is at
        ``(x + dx, y + dy)`` (mm), the layout's lower-left corner at the margin.
    design_seconds : float or None
        Wall time of the design, its method and verification (s), where
        :func:`run_design` timed it. Said in the summary of a searching method;
        never written to a file, which would then differ from run to run.
    """

    design: Design
    layout: CutLayout = field(repr=False)
    options: DesignOptions = field(repr=False, default_factory=DesignOptions)
    fabrication_warnings: tuple[str, ...] = ()
    grips: GripDistances | None = field(default=None, repr=False)
    page_offset: tuple[float, float] = (0.0, 0.0)
    design_seconds: float | None = None

    @property
    def name(self) -> str:
        """The stem of the output files."""
        return self.design.name

    @property
    def warnings(self) -> tuple[str, ...]:
        """One line each: the design's (bending strain, ``auto`` missing its
        tolerance), then the fabrication check's."""
        return (*self.design.warnings, *self.fabrication_warnings)

    def report(self) -> dict:
        """The JSON report: the design's, with every warning and the grip distances."""
        out = dict(self.design.report, warnings=list(self.warnings))
        if self.grips is not None:
            out["grip_tabs"] = self.grips.as_dict()
            # the part the laser cuts is longer than the designed sheet by its tabs
            out["sheet"] = dict(out["sheet"], width_with_tabs_mm=self.grips.tab_ends[0])
        dx, dy = self.page_offset
        x0, _, x1, _ = self.design.precursor.bounds
        out["cut_files"] = {
            "offset_mm": [dx, dy],
            "note": "the cut files start at the margin in the positive quadrant: a point "
            "(x, y) of this report is at (x + dx, y + dy) in the DXF; the SVG has the same "
            "x and measures y downwards from its top edge",
            "grip_axis_mm": {"y": dy, "x_from": x0 + dx, "x_to": x1 + dx},
            # the laser path lies kerf / 2 outside the part's edge
            "kerf_mm": self.options.kerf,
        }
        return out

    def title(self) -> str:
        """The preview's title."""
        mp = self.design.mapping
        if mp is None:
            return self.name
        return f"{self.name}: eps_re = {mp.eps_re:.4f} ({mp.method})"

    def files(self, directory: Path, formats: Iterable[str]) -> dict[Path, str | bytes]:
        """Rendered outputs by path, NAME.{dxf,svg,png} in the order of ``formats``,
        then the report NAME.json, which lists its siblings' checksums.

        Raises
        ------
        InputError
            For a format not in :data:`~kirigami_cli.defaults.DESIGN_FORMATS`.
        """
        from kirigami_cli.io.export import report_listing

        chosen = tuple(dict.fromkeys(formats))
        out = cut_files(
            self.layout,
            directory / self.name,
            chosen,
            stroke_width=self.options.stroke_width,
            title=self.title(),
        )
        if "json" in chosen:
            out[directory / f"{self.name}.json"] = report_listing(self.report(), out)
        return out

    def _with_tabs(self) -> str:
        """`` (81.99 with grip tabs)`` after the sheet's width, where it has tabs."""
        if self.grips is None:
            return ""
        return f" ({self.grips.tab_ends[0]:.2f} with grip tabs)"

    def summary(self) -> str:
        """What was designed, in a few lines (without the files written)."""
        d = self.design
        pre = d.precursor
        width, height = pre.size
        ribbons = pre.ribbons
        counts = f"{len(pre.slits)} slits, {len(ribbons)} ribbon{'' if len(ribbons) == 1 else 's'}"
        cut = f"cut length {pre.total_cut_length:.1f} mm"
        mp = d.mapping
        if mp is None:
            lines = [f"{d.name}: flat sheet {width:.2f} x {height:.2f} mm, {counts}, {cut}"]
            units = d.report.get("units")
            if units:
                how = {"row": "side by side", "column": "stacked", "drawn": "as drawn"}
                sides = ", ".join(u["pop"] for u in units)
                lines.append(f"  {len(units)} units {how[d.report['arrange']]}, popping {sides}")
            knee = d.report.get("knee")
            if knee:
                lines.append(
                    f"  to be bonded at its corners over a knee (leg radius "
                    f"{knee['radius_mm']:g} mm): kirigami predict --model shell bends it"
                )
            lines.append("  (a [precursor] file: no target, so no eps_re; see kirigami predict)")
            return "\n".join(lines)
        flat, stretched = d.grip_distance
        lengths = [r.length for r in ribbons]
        fit = mp.geodesic_fit
        fit_text = (
            f"geodesic fit rms {fit.residual_rms:.3g} mm"
            if fit is not None
            else "geodesic given as h/c"
        )
        ref = d.target.reference if isinstance(d.target, Target) else {}
        ref_text = ""
        if "eps_re" in ref:
            ref_text = f"; {ref.get('source') or 'reference'}: {ref['eps_re']:g}"
        sheet = d.target.sheet
        lines = [
            f"{d.name}: eps_re = {mp.eps_re:.4f}  (stretch grip to grip "
            f"{flat:.2f} -> {stretched:.2f} mm{ref_text})",
            f"  eta_x = {mp.eta_x:.4f}, eta_y = {mp.eta_y:.4f}, m = {mp.m:.4f}, "
            f"h/c = {mp.apex_to_chord:.4f} ({fit_text})",
            f"  sheet {width:.2f}{self._with_tabs()} x {height:.2f} mm, {counts} "
            f"{min(lengths):.2f}-{max(lengths):.2f} mm long{_graded(ribbons)}, {cut}",
        ]
        if d.bending is not None:
            lines.append(
                f"  peak bending strain {100 * d.bending.strain:.2f} % "
                f"({sheet.material.name}, {sheet.thickness:g} mm; {d.bending.source})"
            )
        check = d.verification
        if check is not None:
            e = check.error
            other_grip = check.model == "shell" and self.options.grip != GRIP
            held = f", {self.options.grip} grips" if other_grip else ""
            lines.append(f"  verified ({check.model} model at eps_re{held}): {e.summary()}")
            lines.append(f"    {check.end_floor_note()}")
            if note := sway_note(check.prediction):
                lines.append(f"    {note}")
        else:
            lines.append("  not verified (--no-verify)")
        lines += [f"  {note}" for note in d.notes]
        if self.design_seconds is not None and self.options.method in SEARCHING_METHODS:
            lines.append(
                f"  {self.options.method} took {self.design_seconds:.1f} s, "
                "its verification included"
            )
        if self.grips is not None:
            lines.append(self.grips.summary())
        return "\n".join(lines)


def cut_files(
    layout: CutLayout, stem: Path, formats, *, stroke_width: float, title: str
) -> dict[Path, str | bytes]:
    """A laser job rendered as STEM.{dxf,svg,png}, in the order of ``formats`` (a
    ``json`` among them is left to the caller's report).

    Raises
    ------
    InputError
        For a format not in :data:`~kirigami_cli.defaults.DESIGN_FORMATS`.
    """
    from kirigami_cli.io.export import dxf_string, preview_png, svg_string

    chosen = tuple(dict.fromkeys(formats))
    for fmt in chosen:
        check_choice(fmt, "formats", DESIGN_FORMATS)
    renderers: dict[str, Callable[[], str | bytes]] = {
        "dxf": lambda: dxf_string(layout),
        "svg": lambda: svg_string(layout, stroke_width=stroke_width),
        "png": lambda: preview_png(layout, title=title),
    }
    return {
        stem.with_name(f"{stem.name}.{fmt}"): renderers[fmt]() for fmt in chosen if fmt != "json"
    }


def run_design(
    path: str | Path,
    options: DesignOptions | None = None,
    *,
    sheet_overrides: dict | None = None,
) -> DesignRun:
    """Load ``path``, design it, lay it out and check the layout for fabrication.

    Parameters
    ----------
    path : str or Path
        A target file (``.toml``), or a ``[precursor]`` file, laid out as it is.
    options : DesignOptions, optional
        From :func:`design_options`; default: the defaults.
    sheet_overrides : dict, optional
        ``[sheet]`` keys to replace (``{"thickness": 0.2}``); None values are ignored.

    Raises
    ------
    InputError
        If the file is unreadable or invalid.
    DesignError
        If the target has no working design, or its layout would not cut out one
        sound sheet.
    """
    from kirigami_cli.io.documents import load_document

    opts = options or DesignOptions()
    doc = load_document(path, sheet_overrides)
    if isinstance(doc, StackSpec):
        raise ValueError("a file of stacked layers is designed by app.stack_run.design_stack")
    if isinstance(doc, PrecursorSpec):
        return lay_out_design(make_precursor_design(doc), opts)
    started = time.perf_counter()
    design = make_design(
        doc,
        Options(
            method=opts.method,
            verify=opts.verify,
            tolerance=opts.tolerance,
            boundary_samples=opts.boundary_samples,
            max_error=opts.max_error,
            verify_model=opts.verify_model,
            grip=opts.grip,
            grip_size=opts.grip_size,
            polish=opts.polish,
        ),
    )
    seconds = time.perf_counter() - started
    return replace(lay_out_design(design, opts), design_seconds=seconds)


def lay_out_design(design: Design, options: DesignOptions | None = None) -> DesignRun:
    """Lay a finished design out for the laser and check it for fabrication.

    Raises
    ------
    DesignError
        If the layout would not cut out one sound sheet.
    """
    opts = options or DesignOptions()
    fab = opts.fabrication
    layout = layout_from_precursor(
        design.precursor,
        slit_style=opts.slit_style,
        rounded_ends=opts.rounded_ends,
        reference_square=opts.reference_square,
        kerf=opts.kerf,
        grip_tabs=fab.grip_tabs,
    )
    # Refuse a layout that would not cut out one sound sheet before any file is touched.
    warnings = check_layout(
        design.precursor,
        layout,
        min_ligament=fab.min_ligament,
        kerf=opts.kerf,
        bed_size=fab.bed_size,
    )
    grips = None
    if fab.grip_tabs is not None and design.mapping is not None:
        grips = grip_distances(design.precursor, design.mapping.eps_re, fab.grip_tabs)
    page, offset = layout.on_page(SVG_MARGIN)
    return DesignRun(design, page, opts, tuple(warnings), grips, offset)


def _graded(ribbons) -> str:
    """`` and 0.75-1.5 mm wide`` where the ribbons' widths differ (graded ends)."""
    widths = [r.width for r in ribbons]
    if max(widths) - min(widths) <= GEOM_TOL:
        return ""
    return f" and {min(widths):.2f}-{max(widths):.2f} mm wide"
