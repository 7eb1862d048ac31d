"""One design end to end: target -> mapping -> precursor -> report.

Pure numerics and geometry: no click, no file formats (see :mod:`kirigami_cli.io.export`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from kirigami_cli import progress
from kirigami_cli.defaults import (
    BOUNDARY_SAMPLES,
    GRADED_END_SHARE,
    GRIP,
    MAX_ERROR,
    METHOD,
    METHODS,
    MIN_SLIT_LENGTH_WIDTHS,
    OPTIMIZE_STATIONS,
    POLISH,
    TOLERANCE,
    VERIFY_MODEL,
)
from kirigami_cli.design.inverse import Mapping, affine_mapping, local_mapping
from kirigami_cli.design.refusals import (
    outside_validity,
    refuse_contact,
    refuse_flat_cap,
    refuse_if_missed,
    refuse_too_little_strain,
)
from kirigami_cli.design.report import (
    PeakBending,
    design_report,
    grip_distance,
    peak_bending,
)
from kirigami_cli.design.target import PrecursorSpec, Sheet, Target
from kirigami_cli.errors import ConvergenceError, DesignError, InputError, MethodRefused
from kirigami_cli.geometry.precursor import Precursor, build_precursor, inner_region
from kirigami_cli.validation import check_end_ribbon_width

if TYPE_CHECKING:
    from kirigami_cli.design.verify import Verification


@dataclass(frozen=True)
class Design:
    """A finished design.

    Attributes
    ----------
    target : Target or PrecursorSpec
        What was designed: a target, or a flat sheet given directly.
    mapping : Mapping or None
        The inverse map (None for a flat sheet given directly).
    precursor : Precursor
    report : dict
        JSON-ready summary (see :func:`design_report`).
    warnings : tuple of str
        Things the user should know that do not stop the design.
    verification : Verification or None
        The forward model's prediction at eps_re against the target.
    notes : tuple of str
        What the method did (e.g. which method ``auto`` picked, and why).
    bending : PeakBending or None
        The ribbons' peak bending strain at eps_re (None for a flat sheet given
        directly, which has no eps_re).
    ribbon_pop : tuple of int or None
        Side each ribbon pops to (+1 up, -1 down, 0 left to the mechanics) where
        the sheet sets it (a multi-unit sheet); None: all up.
    """

    target: Target | PrecursorSpec
    mapping: Mapping | None
    precursor: Precursor = field(repr=False)
    report: dict = field(repr=False)
    warnings: tuple[str, ...] = ()
    verification: Verification | None = field(default=None, repr=False)
    notes: tuple[str, ...] = ()
    bending: PeakBending | None = None
    ribbon_pop: tuple[int, ...] | None = None

    @property
    def name(self) -> str:
        """The stem of the output files."""
        return self.target.name

    @property
    def grip_distance(self) -> tuple[float, float]:
        """Grip-to-grip distance (mm): (flat, stretched to eps_re)."""
        if self.mapping is None:
            raise ValueError("a flat sheet given directly has no eps_re")
        return grip_distance(self.precursor, self.mapping.eps_re)


def ribbon_width(sheet: Sheet, outline: np.ndarray) -> float:
    """The sheet's ribbon width (mm), or the one that lays its ``ribbon_count``
    ribbons across ``outline`` (see :func:`ribbon_width_for_count`)."""
    if sheet.ribbon_width is not None:
        return sheet.ribbon_width
    if sheet.ribbon_count is None:
        raise InputError("is required (or give ribbon_count)", field="sheet.ribbon_width")
    return ribbon_width_for_count(
        outline, sheet.ribbon_count, sheet.cut_width, sheet.boundary_width
    )


def min_slit_length(sheet: Sheet, ribbon_width: float) -> float:
    """The sheet's ``min_slit_length``, by default
    :data:`~kirigami_cli.defaults.MIN_SLIT_LENGTH_WIDTHS` ribbon widths (mm)."""
    return sheet.min_slit_length or MIN_SLIT_LENGTH_WIDTHS * ribbon_width


def end_ribbon_width(sheet: Sheet, ribbon_width: float) -> float | None:
    """The sheet's ``end_ribbon_width`` (mm; None: a constant pitch), checked
    against the ``ribbon_width`` laid out (from ``ribbon_count`` where the file
    gives a count).

    Raises
    ------
    InputError
        If it is wider than the ribbons.
    """
    return check_end_ribbon_width(sheet.end_ribbon_width, ribbon_width, "sheet.end_ribbon_width")


def ribbon_width_for_count(
    outline: np.ndarray, count: int, cut_width: float, boundary_width: float
):
    """Ribbon width (mm) that lays ``count`` ribbons across the sheet.

    Matches the slit layout of :func:`build_precursor`: ``count + 1`` slits at pitch
    ``p`` with one ribbon width of material before the first and after the last,
    so ``(count + 2) p = span + cut_width``.
    """
    from shapely.geometry import Polygon

    x0, _, x1, _ = inner_region(Polygon(outline), boundary_width).bounds
    pitch = (x1 - x0 + cut_width) / (count + 2)
    width = pitch - cut_width
    if width <= 0:
        raise DesignError(
            f"{count} ribbons do not fit: with {cut_width:g} mm cuts the ribbons would be "
            f"{width:.3g} mm wide"
        )
    return width


@dataclass(frozen=True)
class Options:
    """How to design: inverse method, verification, and the forward model's resolution.

    Attributes
    ----------
    method : str
        ``affine`` (paper Eq. 8), ``local`` (per-piece isometry), ``optimize``
        (outline refined against the energy model) or ``auto`` (the cheapest of
        these that meets ``tolerance``).
    verify : bool
        Run the energy-based forward model on the precursor at eps_re.
    tolerance : float
        Surface distance (% of target length) ``auto`` aims for.
    boundary_samples : int
        Boundary segments per half in the forward model.
    max_error : float
        Refuse a verified design whose surface distance exceeds this
        (% of target length).
    verify_model : str
        The model the final check uses: ``energy`` (planar) or ``shell`` (3D; its
        peak strain over ribbons and band is then the material check's).
        ``optimize`` searches with the energy model either way.
    grip : str
        How the 3D model holds the sheet (:data:`~kirigami_cli.defaults.GRIPS`).
    grip_size : float or None
        Its size (mm; None: the 3D model's default for the grip).
    stations : int
        Stations of the outline's half-width profile that ``optimize`` adjusts
        (:data:`~kirigami_cli.defaults.OPTIMIZE_STATIONS` by default); its search
        gets :data:`~kirigami_cli.design.refine.SEARCH_ITERATIONS` iterations
        whatever their number.
    polish : int
        Energy-model solves ``optimize`` spends after its least squares on a
        search of the surface distance itself (0: none; each costs about five
        least-squares trials' time, see ``refine``).
    """

    method: str = METHOD
    verify: bool = True
    tolerance: float = TOLERANCE
    boundary_samples: int = BOUNDARY_SAMPLES
    max_error: float = MAX_ERROR
    verify_model: str = VERIFY_MODEL
    grip: str = GRIP
    grip_size: float | None = None
    stations: int = OPTIMIZE_STATIONS
    polish: int = POLISH


def make_design(target: Target, options: Options | None = None) -> Design:
    """Design the precursor of ``target``.

    Raises
    ------
    DesignError
        If the target has no working design with the chosen method.
    """
    opts = options or Options()
    if opts.method not in METHODS:
        raise InputError(f"unknown method '{opts.method}' (use {', '.join(METHODS)})", "method")
    refuse_flat_cap(target.backbone)
    if opts.method == "auto":
        return _auto(target, opts)
    mapping, precursor, check, notes = _run_method(target, opts.method, opts)
    refuse_if_missed(check, opts.max_error, mapping.method)
    return _finish(target, mapping, precursor, check, notes)


def _builder(target: Target, outline_for_width: np.ndarray):
    sheet = target.sheet
    width = ribbon_width(sheet, outline_for_width)
    min_len = min_slit_length(sheet, width)
    end_width = end_ribbon_width(sheet, width)
    graded_width = GRADED_END_SHARE * width if end_width is None else end_width

    def build(
        outline: np.ndarray, slit_x: np.ndarray | None = None, graded: bool = False
    ) -> Precursor:
        """The sheet's layout of ``outline`` (at ``slit_x`` where given); ``graded``:
        with graded ends even where the file sets none (``GRADED_END_SHARE`` of the
        ribbon width; optimize's freedom)."""
        return build_precursor(
            outline,
            ribbon_width=width,
            cut_width=sheet.cut_width,
            boundary_width=sheet.boundary_width,
            min_slit_length=min_len,
            slit_x=slit_x,
            end_ribbon_width=graded_width if graded else end_width,
        )

    return build


def _material_kwargs(target: Target | PrecursorSpec) -> dict:
    sheet = target.sheet
    return {
        "youngs_modulus": sheet.material.youngs_modulus,
        "poisson": sheet.material.poisson,
        "thickness": sheet.thickness,
    }


def verify_design(design: Design, boundary_samples: int = BOUNDARY_SAMPLES):
    """Predict a finished design afresh at its eps_re and compare it with its target.

    Returns
    -------
    Verification
    """
    from kirigami_cli.design.verify import TargetShape, verify
    from kirigami_cli.geometry.outline import upper_half

    mp = design.mapping
    if mp is None:
        raise ValueError("a flat sheet given directly has no target to verify against")
    return verify(
        TargetShape(mp.backbone, upper_half(mp.boundary), mp.m),
        design.precursor,
        mp.eps_re,
        boundary_samples=boundary_samples,
        **_material_kwargs(design.target),
    )


@dataclass
class _Shared:
    """What the methods of one ``auto`` design share, so that none is done twice.

    Attributes
    ----------
    shapes : dict
        The target in the comparison's form (a ``TargetShape``) by its curves: one
        object for every method, its surface samples made once.
    checks : dict
        Verifications by model, sheet and strain (:func:`_sheet_key`): optimize
        starts from affine's sheet, which affine's check has already solved and
        measured, in the energy model its search starts from and in the 3D model
        that corrects it.
    """

    shapes: dict = field(default_factory=dict)
    checks: dict = field(default_factory=dict)

    def shape(self, shape):
        """The first ``TargetShape`` seen with the same curves as ``shape``, or it."""
        key = b"".join(
            np.ascontiguousarray(a, dtype=float).tobytes() + repr(np.shape(a)).encode()
            for a in (shape.backbone, shape.upper, shape.m)
        )
        return self.shapes.setdefault(key, shape)

    def known(self, model: str, precursor, eps: float):
        """The check of ``precursor`` at ``eps`` by ``model`` made so far, or None."""
        return self.checks.get((model, _sheet_key(precursor, eps)))

    def keep(self, model: str, precursor, eps: float, check) -> None:
        """Remember ``check``, the verification of ``precursor`` at ``eps`` by ``model``."""
        self.checks[(model, _sheet_key(precursor, eps))] = check


def _run_method(target: Target, method: str, opts: Options, shared: _Shared | None = None):
    """One inverse method: (mapping, precursor, verification or None, notes).

    ``shared`` (:class:`_Shared`) carries the target's shape and the
    verifications across the methods of one design: optimize does not solve
    again the start that the affine method's check already has.

    Raises :class:`MethodRefused` if the method's mapping does not exist for the
    target (or needs too little strain); other failures (fabrication, the forward
    model) are raised as they come.
    """
    try:
        mapping = local_mapping(target) if method == "local" else affine_mapping(target)
        refuse_too_little_strain(mapping)
    except DesignError as exc:
        raise MethodRefused(exc.message, exc.field) from exc
    build = _builder(target, mapping.outline)
    notes: list[str] = []
    if not opts.verify and method != "optimize":
        return mapping, build(mapping.outline), None, notes
    # Imported only here: the forward model and the checks after it (with scipy's
    # compiled k-d tree and scipy.sparse, ~0.05 s), which --no-verify never loads.
    from kirigami_cli.design.verify import TargetShape, verify
    from kirigami_cli.geometry.outline import upper_half

    shape = TargetShape(mapping.backbone, upper_half(mapping.boundary), mapping.m)
    if shared is not None:
        shape = shared.shape(shape)
    kwargs = _material_kwargs(target)
    if method == "optimize":
        from kirigami_cli.design.refine import refine
        from kirigami_cli.design.refine_notes import refine_notes

        correct_with = admissible = None
        if opts.verify_model != "energy":
            from kirigami_cli.geometry.contact import sheet_contacts

            def admissible(precursor, check):
                # the 3D model's contacts refuse a design (refuse_contact)
                return not sheet_contacts(check.prediction, precursor, target.sheet.thickness)

            def correct_with(precursor, eps):
                known = None if shared is None else shared.known(opts.verify_model, precursor, eps)
                if known is not None:
                    return known
                return verify(
                    shape,
                    precursor,
                    eps,
                    model=opts.verify_model,
                    grip=opts.grip,
                    grip_size=opts.grip_size,
                    **kwargs,
                )

        given_start = None
        if shared is not None and opts.verify_model == "energy":
            start = build(mapping.outline)
            start_check = shared.known("energy", start, mapping.eps_re)
            if start_check is not None:
                given_start = (start, start_check)
        result = refine(
            shape,
            mapping.outline,
            mapping.eps_re,
            build,
            given_start=given_start,
            boundary_samples=opts.boundary_samples,
            correct_with=correct_with,
            admissible=admissible,
            nodes=opts.stations,
            polish=opts.polish,
            try_graded=target.sheet.end_ribbon_width is None,
            **kwargs,
        )
        mapping = replace(
            mapping,
            method="optimize",
            outline=result.precursor.outline,
            eps_re=result.strain,
            eta_x=1.0 / (1.0 + result.strain),
        )
        notes.extend(refine_notes(result, opts.verify_model))
        check = result.verification
        return mapping, result.precursor, check, notes
    precursor = build(mapping.outline)
    check = verify(
        shape,
        precursor,
        mapping.eps_re,
        boundary_samples=opts.boundary_samples,
        model=opts.verify_model,
        grip=opts.grip,
        grip_size=opts.grip_size,
        **kwargs,
    )
    if shared is not None:
        shared.keep(opts.verify_model, precursor, mapping.eps_re, check)
    return mapping, precursor, check, notes


def _sheet_key(precursor, eps: float) -> bytes:
    """A sheet (outline and slits) at a strain as bytes: equal only for equal ones."""
    slits = np.array([(s.x, s.y_start, s.y_end) for s in precursor.slits], dtype=float)
    return (
        np.asarray(precursor.outline, dtype=float).tobytes()
        + slits.tobytes()
        + (np.float64(eps).tobytes())
    )


def _auto(target: Target, opts: Options) -> Design:
    """The cheapest method whose verified shape error meets the tolerance.

    A method whose finished design is refused (the 3D model finds its ribbons
    touching) counts as tried and refused: auto moves on to the next method, or at
    the end to the next closest one.
    """
    tried: list[dict] = []
    candidates: list[tuple] = []
    shared = _Shared()  # optimize starts at affine's sheet, already checked
    for method in ("affine", "local", "optimize"):
        progress.report(f"auto: trying {method}")
        try:
            mapping, precursor, check, notes = _run_method(
                target, method, replace(opts, verify=True), shared
            )
        except (MethodRefused, ConvergenceError) as exc:
            # the method cannot handle the target, or its verification did not
            # converge: try the next one (any other failure is final)
            tried.append({"method": method, "refused": str(exc)})
            continue
        score = check.error.score
        tried.append(
            {
                "method": method,
                "surface_max_percent": score,
                "backbone_max_percent": check.error.backbone_score,
            }
        )
        if score <= opts.tolerance:
            reason = (
                f"auto picked {method}: surface distance {score:.2f} % <= tolerance "
                f"{opts.tolerance:g} %"
                + ("" if method == "affine" else " (cheaper methods did not meet it)")
            )
            design = _finish_or_refuse(tried, target, mapping, precursor, check, notes + [reason])
            if design is not None:
                return design
            continue
        candidates.append((score, len(candidates), mapping, precursor, check, notes))
    for score, _, mapping, precursor, check, notes in sorted(candidates, key=lambda c: c[:2]):
        refuse_if_missed(check, opts.max_error, mapping.method, tuple(t["method"] for t in tried))
        reason = (
            f"auto picked {mapping.method}: no method met the tolerance {opts.tolerance:g} %; "
            f"this one came closest ({score:.2f} %)"
        )
        design = _finish_or_refuse(
            tried, target, mapping, precursor, check, notes + [reason], warn=True
        )
        if design is not None:
            return design
    refusals = [t["refused"] for t in tried if "refused" in t]
    raise DesignError("no inverse method works for this target: " + refusals[-1])


def _finish_or_refuse(tried, target, mapping, precursor, check, notes, warn=False):
    """:func:`_finish`, or None (the refusal recorded in ``tried``) when it refuses."""
    try:
        return _finish(target, mapping, precursor, check, notes, tried, warn)
    except MethodRefused as exc:
        for entry in tried:
            if entry["method"] == mapping.method:
                entry["refused"] = str(exc)
        return None


def _finish(target, mapping, precursor, check, notes, tried=None, warn=False) -> Design:
    bending = peak_bending(target, mapping, precursor, check)
    report, warnings = design_report(target, mapping, precursor, check, bending=bending)
    report["verification"] = None if check is None else check.as_dict()
    report["notes"] = list(notes)
    if tried is not None:
        report["methods_tried"] = tried
    contacts, line = refuse_contact(check, precursor, target.sheet.thickness, mapping.method)
    if line is not None:
        warnings.append(line)
        report["warnings"] = list(warnings)
    report["contacts"] = [c.as_dict() for c in contacts]
    silly = outside_validity(mapping, precursor)
    if silly:
        warnings.extend(silly)
        report["warnings"] = list(warnings)
    if warn:
        warnings.append(notes[-1])
        report["warnings"] = list(warnings)
    return Design(target, mapping, precursor, report, tuple(warnings), check, tuple(notes), bending)
