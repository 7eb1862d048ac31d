"""What `kirigami predict` can analyse: a target file, a design report, or any DXF.

Each is turned into a :class:`Source`: a precursor plus the sheet's material and,
where known, the strain it was designed for and the target to compare with.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kirigami_cli.design.verify import TargetShape
from kirigami_cli.errors import InputError
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.geometry.precursor import Precursor, Slit
from kirigami_cli.io.inputs import (
    check_name,
    check_regular_file,
    read_bytes,
    read_text,
)
from kirigami_cli.limits import MAX_DXF_BYTES, MAX_REPORT_BYTES
from kirigami_cli.mechanics.materials import PRESETS, Material
from kirigami_cli.validation import check_number

if TYPE_CHECKING:
    from kirigami_cli.io.dxf_entities import DxfUnits


@dataclass(frozen=True)
class Source:
    """A precursor to analyse.

    Attributes
    ----------
    name : str
        Stem for output files.
    precursor : Precursor
    material : Material
    thickness : float
        mm.
    design_strain : float or None
        eps_re of the design, when the input is a design.
    target : TargetShape or None
        The target shape, when the input is a target file.
    units : DxfUnits or None
        The length unit a DXF input was read in (``$INSUNITS``, or as given), when
        the input is a DXF.
    warnings : tuple of str
        One line each, about the input (a DXF's size implausible for its units).
    pop : tuple of int or None
        Side each ribbon pops to, where the input sets it (a multi-unit sheet):
        +1 up, -1 down, 0 left to the mechanics; None: all up.
    """

    name: str
    precursor: Precursor = field(repr=False)
    material: Material
    thickness: float
    design_strain: float | None = None
    target: TargetShape | None = field(default=None, repr=False)
    units: DxfUnits | None = None
    warnings: tuple[str, ...] = ()
    pop: tuple[int, ...] | None = None

    @property
    def all_up(self) -> bool:
        """Every ribbon pops up (the only case the planar models describe)."""
        return self.pop is None or all(p == 1 for p in self.pop)


def _material(name: str | None, default: Material, field_name: str) -> Material:
    if name is None:
        return default
    key = name.upper()
    if key not in PRESETS:
        raise InputError(
            f"unknown material '{name}' (presets: {', '.join(PRESETS)})", field=field_name
        )
    return PRESETS[key]


def load_source(
    path: str | Path,
    *,
    sheet_overrides: dict | None = None,
    material: str | None = None,
    thickness: float | None = None,
    dxf_units: str | None = None,
) -> Source:
    """Load a precursor from ``.toml`` (target, designed first), ``.json`` or ``.dxf``.

    A ``.json`` design report is read with the DXF of the same stem beside it (the
    report gives material, thickness and eps_re; the DXF the geometry). A bare DXF
    gets the material ``material`` (default PET) and ``thickness`` (default the
    preset's); ribbon and boundary widths are inferred from the drawing unless
    ``sheet_overrides`` gives them, and ``dxf_units`` (``"mm"``, ``"in"``, ...)
    replaces the DXF's ``$INSUNITS``.

    Raises
    ------
    InputError
        Unknown file type, unreadable file or inconsistent geometry.
    DesignError
        If a target file has no working design.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    overrides = dict(sheet_overrides or {})
    if suffix == ".toml":
        from kirigami_cli.design.flat_sheet import make_precursor_design
        from kirigami_cli.design.pipeline import Options, make_design
        from kirigami_cli.design.target import PrecursorSpec, StackSpec
        from kirigami_cli.io.documents import load_document

        overrides.update({"material": material, "thickness": thickness})
        doc = load_document(path, overrides)
        if isinstance(doc, StackSpec):
            raise InputError(
                f"'{path.name}' stacks several sheets ([[layer]]): predict it with "
                "kirigami predict, which predicts each layer"
            )
        if isinstance(doc, PrecursorSpec):
            flat = make_precursor_design(doc)
            return Source(
                doc.name,
                flat.precursor,
                doc.sheet.material,
                doc.sheet.thickness,
                pop=flat.ribbon_pop,
            )
        design = make_design(doc, Options(verify=False))
        mp = design.mapping
        assert mp is not None  # a target's design has its mapping
        return Source(
            name=design.target.name,
            precursor=design.precursor,
            material=design.target.sheet.material,
            thickness=design.target.sheet.thickness,
            design_strain=mp.eps_re,
            target=TargetShape(mp.backbone, upper_half(mp.boundary), mp.m),
        )
    if suffix == ".json":
        return _from_report(path, overrides, material, thickness)
    if suffix == ".dxf":
        from kirigami_cli.io.dxf_import import read_dxf_sheet

        check_regular_file(path, what="DXF file", limit=MAX_DXF_BYTES)
        mat = _material(material, PRESETS["PET"], "material")
        sheet = read_dxf_sheet(
            path,
            ribbon_width=overrides.get("ribbon_width"),
            cut_width=overrides.get("cut_width") or 0.0,
            boundary_width=overrides.get("boundary_width"),
            units=dxf_units,
        )
        return Source(
            path.stem,
            sheet.precursor,
            mat,
            thickness or mat.default_thickness or 0.127,
            units=sheet.units,
            warnings=sheet.warnings,
        )
    raise InputError(
        f"cannot analyse '{path.name}': give a target (.toml), a design report (.json) "
        "or a DXF of a parallel-cut sheet (.dxf)"
    )


def _from_report(path: Path, overrides: dict, material, thickness) -> Source:
    from kirigami_cli.io.dxf_import import read_precursor_dxf

    text = read_text(path, what="design report", limit=MAX_REPORT_BYTES)
    try:
        report = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise InputError(f"cannot read design report {path.name}: {_short(exc)}") from None
    if not isinstance(report, dict):
        raise InputError(f"{path.name} is not a kirigami design report (not a JSON object)")
    try:
        sheet = report["sheet"]
        # a flat sheet's report ([precursor] file) has no design strain, but a stacked
        # layer's has the strain it is set at
        flat = report.get("kind") == "precursor"
        if flat:
            eps = float(report["set_strain"]) if "set_strain" in report else None
        else:
            eps = float(report["eps_re"])
        # a preset's strain limits where the report names one (a report gives none)
        preset = PRESETS.get(str(sheet["material"]).upper())
        mat = Material(
            sheet["material"],
            float(sheet["youngs_modulus_mpa"]),
            float(sheet["poisson"]),
            preset.allowable_strain if preset else 1.0,
            preset.limit_strain if preset else 1.0,
            float(sheet["thickness_mm"]),
        )
        widths = {
            "ribbon_width": float(sheet["ribbon_width_mm"]),
            "cut_width": float(sheet["cut_width_mm"]),
            "boundary_width": float(sheet["boundary_width_mm"]),
        }
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path.name} is not a kirigami design report (missing {exc})") from None
    # The report names the output files of predict: validate it like a target's name.
    name = check_name(report.get("name", path.stem), field="name", source=path.name)
    values: dict[str, float | None] = {f"sheet.{k}": v for k, v in widths.items()}
    if eps is not None:
        values["set_strain" if flat else "eps_re"] = eps
    values["sheet.thickness_mm"] = mat.default_thickness
    values["sheet.youngs_modulus_mpa"] = mat.youngs_modulus
    for key, value in values.items():
        check_number(value, f"{path.name}: {key}", positive=key != "sheet.cut_width", lo=0.0)
    nu = check_number(mat.poisson, f"{path.name}: sheet.poisson", positive=False, lo=-0.999)
    if nu >= 0.5:  # as a target's material: the forward model needs nu < 0.5
        raise InputError(f"must be < 0.5, not {nu:g}", field=f"{path.name}: sheet.poisson")
    if material is not None:
        mat = _material(material, mat, "material")
    widths.update({k: v for k, v in overrides.items() if v is not None})
    dxf = path.with_name(path.stem + ".dxf")
    if not dxf.exists():
        raise InputError(f"the report's cut file {dxf.name} is missing beside it")
    _check_listed(report, path, dxf)
    stacked = report.get("arrange") in ("column", "drawn")
    precursor = _in_design_frame(read_precursor_dxf(dxf, stacked=stacked, **widths), report, path)
    if stacked:
        precursor = _with_units(precursor, report, path)
    sheet_thickness = thickness or mat.default_thickness
    assert sheet_thickness is not None  # the report's material, or a preset: both have one
    pop = _report_pop(report, path, len(precursor.ribbons)) if "units" in report else None
    return Source(name, precursor, mat, sheet_thickness, design_strain=eps, pop=pop)


def _in_design_frame(precursor: Precursor, report: dict, path: Path) -> Precursor:
    """The sheet read from the cut file as the report designed it: moved back to the
    report's coordinates (the cut files sit in the positive quadrant,
    ``cut_files.offset_mm`` away), from the laser's path to the part's edge
    (``kerf_mm``), and without the grip tabs the cut file adds."""
    files = report.get("cut_files")
    if files is None:
        return precursor
    where = f"{path.name}: cut_files"
    offset = files.get("offset_mm") if isinstance(files, dict) else None
    if not isinstance(offset, list) or len(offset) != 2:
        raise InputError("must be [dx, dy] in mm", field=f"{where}.offset_mm")
    dx, dy = (check_number(v, f"{where}.offset_mm", positive=False) for v in offset)
    precursor = precursor.moved(-dx, -dy)
    kerf = check_number(files.get("kerf_mm", 0.0), f"{where}.kerf_mm", positive=False, lo=0.0)
    if kerf > 0.0:
        precursor = precursor.inset(0.5 * kerf)
    if "grip_tabs" in report:
        # tabs grow out of the designed sheet's X-extremes; eps_re is between them
        where = f"{path.name}: sheet.bounds_mm"
        bounds = report["sheet"].get("bounds_mm")
        if not isinstance(bounds, list) or len(bounds) != 4:
            raise InputError("must be [x0, y0, x1, y1] in mm", field=where)
        x0, _, x1, _ = (check_number(v, where, positive=False) for v in bounds)
        cropped = precursor.cropped(x0, x1)
        if cropped is None:
            raise InputError("the cut file's sheet does not span these bounds", field=where)
        precursor = cropped
    return precursor


def _with_units(precursor: Precursor, report: dict, path: Path) -> Precursor:
    """The cut file's sheet with the report's stacked units: each slit given to the
    unit whose outline holds its middle (the design frame's coordinates)."""
    from dataclasses import replace

    from shapely.geometry import Point, Polygon

    outlines = []
    units = report.get("units")
    for k, unit in enumerate(units if isinstance(units, list) else []):
        where = f"{path.name}: units[{k}].outline_mm"
        ring = unit.get("outline_mm") if isinstance(unit, dict) else None
        try:
            pts = np.asarray(ring, dtype=float)
        except (TypeError, ValueError):
            pts = np.zeros((0, 2))
        if pts.ndim != 2 or pts.shape[0] < 3 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
            raise InputError("must be a list of at least three [x, y] points in mm", field=where)
        outlines.append(pts)
    if not outlines:
        raise InputError(
            "a stacked sheet's report must list its units", field=f"{path.name}: units"
        )
    polys = [Polygon(o).buffer(1e-6) for o in outlines]
    slits = []
    for s in precursor.slits:
        middle = Point(s.x, 0.5 * (s.y_start + s.y_end))
        owner = next((k for k, poly in enumerate(polys) if poly.contains(middle)), None)
        if owner is None:
            raise InputError(
                f"slit {s.index + 1} of {path.with_suffix('.dxf').name} lies in none of the "
                "report's units: the cut file and the report do not belong together"
            )
        slits.append(Slit(s.index, s.x, s.y_start, s.y_end, owner))
    return replace(precursor, slits=tuple(slits), stacked_units=tuple(outlines))


def _report_pop(report: dict, path: Path, ribbons: int) -> tuple[int, ...]:
    """Per ribbon, the side the report's ``units`` set (0 where none: the joints)."""
    from kirigami_cli.io.precursor_file import POP_SIDES

    units = report["units"]
    sides = [0] * ribbons
    if not isinstance(units, list):
        raise InputError(f"must be a list, not {type(units).__name__}", field=f"{path.name}: units")
    for k, unit in enumerate(units):
        where = f"{path.name}: units[{k}]"
        if not isinstance(unit, dict) or unit.get("pop") not in POP_SIDES:
            raise InputError("must give pop (up, down or auto) and ribbons", field=where)
        members = unit.get("ribbons")
        if not isinstance(members, list) or not all(
            type(r) is int and 0 <= r < ribbons for r in members
        ):
            raise InputError(
                f"ribbons must be indices of the cut file's {ribbons} ribbons", field=where
            )
        for r in members:
            sides[r] = POP_SIDES[unit["pop"]]
    return tuple(sides)


def _check_listed(report: dict, path: Path, dxf: Path) -> None:
    """Refuse a DXF whose checksum differs from the one its report lists.

    A report is written last and lists the files of its set: a mismatch means the
    DXF is from another run (one interrupted, or two writing the same name) or
    was edited since, and the report's eps_re need not belong to it.
    """
    listed = report.get("outputs")
    if not isinstance(listed, dict) or dxf.name not in listed:
        return  # reports written before checksums were listed
    data = read_bytes(dxf, what="DXF file", limit=MAX_DXF_BYTES)
    from kirigami_cli.io.export.report import checksums  # the writers' own checksum

    actual = checksums({dxf: data})[dxf.name]
    if listed[dxf.name] != actual:
        raise InputError(
            f"{dxf.name} is not the cut file {path.name} was written with (edited since, or "
            "left by an interrupted or concurrent run): design again, or predict the DXF "
            "itself with --strain"
        )


def _short(exc: Exception) -> str:
    return "nested too deeply" if isinstance(exc, RecursionError) else str(exc)
