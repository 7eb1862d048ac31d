"""Fabrication checks: the bundled designs pass, each kind of broken layout is refused."""

from __future__ import annotations

import io
import json
import re

import ezdxf
import numpy as np
import pytest
from conftest import DESIGNS, DOME, run_cli
from shapely.geometry import Point, Polygon

from kirigami_cli.defaults import MIN_LIGAMENT
from kirigami_cli.design.fabrication import (
    check_bed_size,
    check_layout,
    fabrication_options,
    parse_bed_size,
)
from kirigami_cli.design.grips import grip_report
from kirigami_cli.design.pipeline import make_design
from kirigami_cli.errors import DesignError, InputError
from kirigami_cli.geometry.layout import (
    CUT_INNER,
    CUT_OUTER,
    CUT_OUTER_COLOR,
    GRIP_HOLES,
    REFERENCE,
    REFERENCE_COLOR,
    CutLayout,
    CutPath,
    GripTabs,
    Operation,
    layout_from_precursor,
)
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.io.export import dxf_string
from kirigami_cli.io.target_file import load_target

NAMES = ["droplet", "vase"]

STYLES = {
    "lines": {},
    "slots": {"slit_style": "slot"},
    "rounded slots, kerf": {"slit_style": "slot", "rounded_ends": True, "kerf": 0.1},
    "lines, kerf, reference": {"kerf": 0.15, "reference_square": 10.0},
    "grip tabs": {"grip_tabs": GripTabs(15.0)},
    "grip tabs, slots, kerf": {
        "grip_tabs": GripTabs(12.0, 8.0, 2.5),
        "slit_style": "slot",
        "rounded_ends": True,
        "kerf": 0.1,
        "reference_square": 10.0,
    },
}


@pytest.fixture(scope="module")
def designs():
    return {n: make_design(load_target(DESIGNS / f"{n}.toml")) for n in NAMES}


@pytest.fixture(scope="module")
def rect():
    """A 60 x 30 mm rectangle about y = 0: 1.5 mm ribbons, 0.2 mm cuts, 1.5 mm boundary ribbon."""
    outline = np.array([[0.0, -15.0], [60.0, -15.0], [60.0, 15.0], [0.0, 15.0]])
    return build_precursor(outline, ribbon_width=1.5, cut_width=0.2, boundary_width=1.5)


def with_paths(layout: CutLayout, name: str, paths) -> CutLayout:
    """``layout`` with the paths of operation ``name`` replaced."""
    ops = tuple(
        Operation(op.name, op.rgb, op.aci, tuple(paths)) if op.name == name else op
        for op in layout.operations
    )
    return CutLayout(ops, layout.labels)


def line(x, y0, y1):
    return CutPath(np.array([[x, y0], [x, y1]]), closed=False)


# ------------------------------------------------------------ what must pass


@pytest.mark.parametrize("style", list(STYLES), ids=list(STYLES))
@pytest.mark.parametrize("name", NAMES)
def test_bundled_designs_pass_every_check(designs, name, style):
    d = designs[name]
    options = STYLES[style]
    layout = layout_from_precursor(d.precursor, **options)
    warnings = check_layout(
        d.precursor,
        layout,
        min_ligament=MIN_LIGAMENT,
        kerf=options.get("kerf", 0.0),
        bed_size=(600.0, 400.0),
    )
    tabs_on_a_point = name == "droplet" and "grip_tabs" in options
    assert all("grip tab" in w for w in warnings) and bool(warnings) == tabs_on_a_point


def test_line_slits_pass_with_ribbons_exactly_at_the_minimum_ligament():
    outline = np.array([[0.0, 0.0], [40.0, 0.0], [40.0, 20.0], [0.0, 20.0]])
    p = build_precursor(outline, ribbon_width=0.5, cut_width=0.2, boundary_width=1.5)
    assert check_layout(p, layout_from_precursor(p), min_ligament=0.5) == []


# -------------------------------------------------- each kind of broken layout


def test_slits_closer_than_the_minimum_ligament(rect):
    p = build_precursor(rect.outline, ribbon_width=0.4, cut_width=0.2, boundary_width=1.5)
    with pytest.raises(
        DesignError,
        match=r"^slit 0 at x = \d+\.\d\d mm comes 0\.40 mm from slit 1 \(minimum ligament 0\.5 mm\)$",
    ):
        check_layout(p, layout_from_precursor(p))


def test_a_moved_slit_is_named_with_its_place_and_gap(rect):
    layout = layout_from_precursor(rect)
    paths = list(layout.operation(CUT_INNER).paths)
    s12, s13 = paths[12], paths[13]
    x13 = s13.points[0, 0]
    # 0.21 mm of material left between slit 12 and 13 (cut width 0.2 mm)
    paths[12] = line(x13 - 0.41, s12.points[0, 1], s12.points[1, 1])
    with pytest.raises(
        DesignError,
        match=rf"^slit 12 at x = {x13 - 0.41:.2f} mm comes 0\.21 mm from slit 13 "
        r"\(minimum ligament 0\.5 mm\)$",
    ):
        check_layout(rect, with_paths(layout, CUT_INNER, paths), min_ligament=0.5)


def test_slots_count_their_width(rect):
    # 0.5 mm ribbons between 0.2 mm cuts: as slots (or lines) 0.5 mm of material.
    # With 0.4 mm slots at the same pitch only 0.3 mm remain.
    outline = rect.outline
    p = build_precursor(outline, ribbon_width=0.3, cut_width=0.4, boundary_width=1.5)
    with pytest.raises(DesignError, match=r"comes 0\.30 mm from slit 1 \(minimum ligament 0\.5"):
        check_layout(p, layout_from_precursor(p, slit_style="slot"), min_ligament=0.5)


def test_duplicate_slit(rect):
    layout = layout_from_precursor(rect)
    paths = list(layout.operation(CUT_INNER).paths)
    paths.insert(4, CutPath(paths[3].points[::-1], closed=False))
    with pytest.raises(DesignError, match=r"^slit 3 at x = .* mm is cut twice: slit 4 is the same"):
        check_layout(rect, with_paths(layout, CUT_INNER, paths))


def test_overlapping_slits(rect):
    layout = layout_from_precursor(rect)
    paths = list(layout.operation(CUT_INNER).paths)
    x, y0, y1 = paths[5].points[0, 0], paths[5].points[0, 1], paths[5].points[1, 1]
    paths.insert(6, line(x, 0.5 * (y0 + y1), y1))
    with pytest.raises(DesignError, match=rf"^slit 5 at x = {x:.2f} mm overlaps slit 6 at \("):
        check_layout(rect, with_paths(layout, CUT_INNER, paths))


def test_duplicate_grip_hole_across_operations(rect):
    layout = layout_from_precursor(rect, grip_tabs=GripTabs(10.0))
    holes = layout.operation(GRIP_HOLES).paths
    slits = [*layout.operation(CUT_INNER).paths, holes[0]]
    with pytest.raises(DesignError, match=r"is cut twice: grip hole is the same path"):
        check_layout(rect, with_paths(layout, CUT_INNER, slits))


def test_slit_crossing_the_outline(rect):
    layout = layout_from_precursor(rect)
    paths = list(layout.operation(CUT_INNER).paths)
    x = paths[7].points[0, 0]
    paths[7] = line(x, 0.0, 20.0)
    with pytest.raises(
        DesignError, match=rf"^slit 7 at x = {x:.2f} mm crosses the outline at \({x:.2f}, 15\.00\)"
    ):
        check_layout(rect, with_paths(layout, CUT_INNER, paths))


def test_slit_outside_the_outline(rect):
    layout = layout_from_precursor(rect)
    paths = [*layout.operation(CUT_INNER).paths, line(70.0, -5.0, 5.0)]
    with pytest.raises(DesignError, match=r"at x = 70\.00 mm lies outside the outline$"):
        check_layout(rect, with_paths(layout, CUT_INNER, paths))


def test_slit_reaching_into_the_boundary_ribbon(rect):
    layout = layout_from_precursor(rect)
    paths = list(layout.operation(CUT_INNER).paths)
    x, y0 = paths[2].points[0]
    paths[2] = line(x, y0, 14.0)
    with pytest.raises(
        DesignError,
        match=rf"^slit 2 at x = {x:.2f} mm ends 1\.00 mm from the outline at \({x:.2f}, 14\.00\) "
        r"mm, inside the 1\.5 mm boundary ribbon$",
    ):
        check_layout(rect, with_paths(layout, CUT_INNER, paths), min_ligament=0.5)


def test_boundary_ribbon_narrower_than_the_ligament(rect):
    p = build_precursor(rect.outline, ribbon_width=1.5, cut_width=0.2, boundary_width=0.5)
    with pytest.raises(
        DesignError, match=r"^slit 0 at x = .* comes 0\.40 mm from the outline at \(.*\(minimum"
    ):
        check_layout(p, layout_from_precursor(p), min_ligament=0.5)


def test_self_intersecting_outline(rect):
    layout = layout_from_precursor(rect)
    bowtie = CutPath(np.array([[0.0, -15], [60.0, 15], [60.0, -15], [0.0, 15.0]]), closed=True)
    with pytest.raises(
        DesignError, match=r"^the outline crosses or touches itself at \(30\.00, 0\.00\) mm"
    ):
        check_layout(rect, with_paths(layout, CUT_OUTER, [bowtie]))


def test_outline_with_a_zero_length_segment(rect):
    layout = layout_from_precursor(rect)
    pts = np.array([[0.0, -15], [60.0, -15], [60.0, -15], [60.0, 15], [0.0, 15.0]])
    with pytest.raises(
        DesignError, match=r"^the outline has a zero-length segment at \(60\.00, -15"
    ):
        check_layout(rect, with_paths(layout, CUT_OUTER, [CutPath(pts, closed=True)]))


def test_slit_running_back_over_itself(rect):
    layout = layout_from_precursor(rect)
    paths = list(layout.operation(CUT_INNER).paths)
    x = paths[1].points[0, 0]
    paths[1] = CutPath(np.array([[x, -5.0], [x, 10.0], [x, 0.0]]), closed=False)
    with pytest.raises(DesignError, match=r"^slit 1 at x = .* crosses or runs back over itself$"):
        check_layout(rect, with_paths(layout, CUT_INNER, paths))


def test_sheet_falling_apart_in_two(rect):
    # A C-shaped slot whose mouth (0.05 mm) closes once the kerf is taken out:
    # the disc inside it falls out.
    t = np.linspace(0.1, 2 * np.pi - 0.1, 60)
    outer = np.column_stack([30 + 5 * np.cos(t), 5 * np.sin(t)])
    inner = np.column_stack([30 + 4 * np.cos(t[::-1]), 4 * np.sin(t[::-1])])
    c_ring = np.vstack([outer, inner])
    layout = layout_from_precursor(rect)
    c_slot = CutPath(c_ring, closed=True)
    assert Polygon(c_ring).is_valid
    # only this one cut, so no ligament between slits gets in the way
    broken = with_paths(layout, CUT_INNER, [c_slot])
    with pytest.raises(
        DesignError, match=r"^the cuts split the sheet into 2 pieces; one of .* mm\^2 falls out at"
    ):
        check_layout(rect, broken, kerf=0.9)


def test_a_kerf_wider_than_the_slits_is_named_as_the_cause(rect):
    """1.5 mm ribbons between 0.2 mm cuts: a 1.4 mm beam leaves 0.3 mm between
    neighbouring slits. The message names the place and then the beam; a kerf
    within the designed cut width passes."""
    layout = layout_from_precursor(rect, kerf=1.4)
    with pytest.raises(
        DesignError,
        match=r"^slit 0 at x = .* comes 0\.30 mm from slit 1 \(minimum ligament 0\.5 mm\) "
        r"\(the 1\.4 mm kerf is wider than the 0\.2 mm slits the sheet was designed with: "
        r"the beam cuts each slit 1\.4 mm wide\)$",
    ):
        check_layout(rect, layout, kerf=1.4)
    assert check_layout(rect, layout_from_precursor(rect, kerf=0.2), kerf=0.2) == []


def test_grip_hole_too_close_to_the_tab_end(rect):
    layout = layout_from_precursor(rect, grip_tabs=GripTabs(3.5, 10.0, 3.0))
    with pytest.raises(
        DesignError,
        match=r"^grip hole at x = -1\.75 mm comes 0\.25 mm from the outline at \(-3\.50, .*\(minimum",
    ):
        check_layout(rect, layout)


def test_reference_square_on_the_sheet(rect):
    layout = layout_from_precursor(rect, reference_square=10.0)
    square = CutPath(np.array([[5.0, -5.0], [15.0, -5.0], [15.0, 5.0], [5.0, 5.0]]), closed=True)
    with pytest.raises(DesignError, match=r"^the reference square comes 0\.00 mm from the sheet"):
        check_layout(rect, with_paths(layout, REFERENCE, [square]))


def test_outline_must_be_cut_last(rect):
    layout = layout_from_precursor(rect)
    inner, outer = layout.operations
    square = CutPath(np.array([[0, -30], [10, -30], [10, -20], [0, -20.0]]), closed=True)
    late = Operation(REFERENCE, *REFERENCE_COLOR, (square,))
    with pytest.raises(DesignError, match=r"^the outline must be cut last, but REFERENCE follows"):
        check_layout(rect, CutLayout((inner, outer, late)))
    with pytest.raises(DesignError, match=r"^the layout has no outline"):
        check_layout(rect, CutLayout((inner,)))
    two = Operation(CUT_OUTER, *CUT_OUTER_COLOR, (outer.paths[0], square))
    with pytest.raises(DesignError, match=r"^the outline must be one closed path, not 2 paths$"):
        check_layout(rect, CutLayout((inner, two)))
    open_outline = Operation(CUT_OUTER, *CUT_OUTER_COLOR, (CutPath(square.points, closed=False),))
    with pytest.raises(DesignError, match=r"^the outline must be a closed path, not an open one$"):
        check_layout(rect, CutLayout((inner, open_outline)))


def test_bed_size(rect):
    layout = layout_from_precursor(rect)  # 60 x 30 mm
    assert check_layout(rect, layout, bed_size=(60.0, 30.0)) == []
    (warning,) = check_layout(rect, layout, bed_size=(40.0, 100.0))
    assert (
        warning
        == "the layout (60.00 x 30.00 mm) fits the 40 x 100 mm bed only turned by 90 degrees"
    )
    with pytest.raises(
        DesignError,
        match=r"^the layout is 60\.00 x 30\.00 mm and does not fit the 50 x 50 mm laser bed, "
        r"not even turned by 90 degrees$",
    ):
        check_layout(rect, layout, bed_size=(50.0, 50.0))
    assert check_bed_size((0.0, 0.0, 10.0, 5.0), (10.0, 5.0)) == []


def test_absurdly_large_sheet_is_refused_without_a_bed_size():
    outline = np.array([[0.0, -50.0], [1600.0, -50.0], [1600.0, 50.0], [0.0, 50.0]])
    p = build_precursor(outline, ribbon_width=40.0, cut_width=0.5, boundary_width=5.0)
    with pytest.raises(
        DesignError, match=r"^the layout is 1600 x 100 mm, beyond the 1500 mm of any laser bed$"
    ):
        check_layout(p, layout_from_precursor(p))


def test_slots_too_narrow_to_cut_are_refused(rect):
    p = build_precursor(rect.outline, ribbon_width=1.5, cut_width=1e-9, boundary_width=1.5)
    with pytest.raises(
        DesignError,
        match=r"^the slot of slit 0 collapses at the output resolution of 1e-06 mm",
    ):
        layout_from_precursor(p, slit_style="slot")
    assert check_layout(p, layout_from_precursor(p)) == []  # as centre lines they are fine


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf"), 51.0, "1", True])
def test_min_ligament_is_validated(rect, value):
    with pytest.raises(InputError, match=r"^min_ligament: must be"):
        check_layout(rect, layout_from_precursor(rect), min_ligament=value)


# ------------------------------------------------------------------- grip tabs


@pytest.mark.parametrize("kerf", [0.0, 0.1])
@pytest.mark.parametrize("name", NAMES)
def test_grip_tabs_merge_into_one_closed_outline_with_holes_cut_before_it(designs, name, kerf):
    p = designs[name].precursor
    tabs = GripTabs(15.0, 10.0, 3.0)
    layout = layout_from_precursor(p, grip_tabs=tabs, kerf=kerf)
    assert [op.name for op in layout.operations] == [CUT_INNER, GRIP_HOLES, CUT_OUTER]
    (outline,) = layout.operation(CUT_OUTER).paths
    sheet = Polygon(outline.points)
    assert outline.closed and sheet.is_valid and not sheet.interiors
    assert sheet.buffer(1e-6).contains(p.polygon)
    x0, y0, x1, y1 = outline.bounds
    px0, py0, px1, py1 = p.bounds
    assert x0 == pytest.approx(px0 - 15.0 - kerf / 2, abs=1e-5)
    assert x1 == pytest.approx(px1 + 15.0 + kerf / 2, abs=1e-5)
    assert (y0, y1) == pytest.approx((py0 - kerf / 2, py1 + kerf / 2), abs=1e-5)
    # the tab ends are W wide, centred on y = 0
    end = outline.points[np.abs(outline.points[:, 0] - x1) < 1e-6]
    assert sorted(end[:, 1]) == pytest.approx([-5.0 - kerf / 2, 5.0 + kerf / 2], abs=1e-5)
    holes = layout.operation(GRIP_HOLES).paths
    centres = [px0 - 7.5, px1 + 7.5]
    for hole, cx in zip(holes, sorted(centres), strict=True):
        ring = Polygon(hole.points)
        # the polygon circumscribes the pin: its flats are D/2 - kerf/2 from the centre
        assert ring.exterior.distance(Point(cx, 0.0)) == pytest.approx(1.5 - kerf / 2, abs=1e-5)
        assert ring.centroid.x == pytest.approx(cx, abs=1e-5)
    assert check_layout(p, layout, kerf=kerf) == [] or name == "droplet"


def test_grip_tabs_write_a_clean_dxf(designs):
    layout = layout_from_precursor(designs["vase"].precursor, grip_tabs=GripTabs(10.0))
    doc = ezdxf.read(io.StringIO(dxf_string(layout)))
    msp = doc.modelspace()
    layers = [e.dxf.layer for e in msp]
    assert layers.index(GRIP_HOLES) < layers.index(CUT_OUTER) == len(layers) - 1
    outer = [e for e in msp if e.dxf.layer == CUT_OUTER]
    assert len(outer) == 1 and outer[0].dxftype() == "LWPOLYLINE" and outer[0].closed
    holes = [e for e in msp if e.dxf.layer == GRIP_HOLES]
    assert len(holes) == 2 and all(e.dxftype() == "LWPOLYLINE" and e.closed for e in holes)
    assert doc.layers.get(GRIP_HOLES).color == 6


def test_grip_tab_on_a_point_warns_about_the_added_material(designs):
    p = designs["droplet"].precursor
    (warning,) = check_layout(p, layout_from_precursor(p, grip_tabs=GripTabs(15.0)))
    assert warning.startswith(f"the grip tab at the x = {p.bounds[0]:.2f} mm end adds material")


def test_grip_tabs_without_a_hole(rect):
    layout = layout_from_precursor(rect, grip_tabs=GripTabs(8.0, 6.0, 0.0))
    assert [op.name for op in layout.operations] == [CUT_INNER, CUT_OUTER]
    assert layout.bounds == pytest.approx((-8.0, -15.0, 68.0, 15.0))


def test_grip_tab_wider_than_the_sheet_is_refused(rect):
    with pytest.raises(DesignError, match=r"^a grip tab 40 mm wide does not fit"):
        layout_from_precursor(rect, grip_tabs=GripTabs(8.0, 40.0))


@pytest.mark.parametrize(
    "args, field",
    [
        ((0.0,), "grip_tabs.length"),
        ((10.0, -1.0), "grip_tabs.width"),
        ((10.0, 5.0, float("nan")), "grip_tabs.hole_diameter"),
        ((10.0, 5.0, 5.0), "grip_tabs.hole_diameter"),
    ],
)
def test_grip_tab_sizes_are_validated(args, field):
    with pytest.raises(InputError, match=rf"^{field}: "):
        GripTabs(*args)


def test_kerf_must_be_smaller_than_the_grip_hole(rect):
    with pytest.raises(
        InputError, match=r"^kerf: kerf \(3 mm\) must be smaller than the grip hole"
    ):
        layout_from_precursor(rect, grip_tabs=GripTabs(10.0, 10.0, 3.0), kerf=3.0)


def test_grip_report_keeps_eps_re_at_the_tab_roots(rect):
    r = grip_report(rect, 0.2, GripTabs(10.0))
    assert r["roots_mm"] == pytest.approx({"flat": 60.0, "stretched": 72.0})
    assert r["hole_centres_mm"] == pytest.approx({"flat": 70.0, "stretched": 82.0})
    assert r["tab_ends_mm"] == pytest.approx({"flat": 80.0, "stretched": 92.0})
    assert r["strain_between_grips"] == pytest.approx(12.0 / 70.0)
    r = grip_report(rect, 0.2, GripTabs(10.0, 10.0, 0.0))
    assert "hole_centres_mm" not in r and r["strain_between_grips"] == pytest.approx(12.0 / 80.0)


# ------------------------------------------------------------------ options


@pytest.mark.parametrize("text", ["600x400", "600 X 400", "600*400", "600\u00d7400", " 600x400 "])
def test_bed_size_forms(text):
    assert parse_bed_size(text) == (600.0, 400.0)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (
            {"bed_size": "600"},
            r"^bed_size: must be WIDTHxHEIGHT in mm, e\.g\. 600x400, not '600'$",
        ),
        ({"bed_size": "axb"}, r"^bed_size: must be WIDTHxHEIGHT"),
        ({"bed_size": "600x0"}, r"^bed_size: must be > 0, not 0$"),
        ({"bed_size": "nanx400"}, r"^bed_size: must be finite, not nan$"),
        ({"bed_size": "1e9x400"}, r"^bed_size: must be <= 10000, not 1e\+09$"),
        ({"min_ligament": 0.0}, r"^min_ligament: must be > 0, not 0$"),
        ({"min_ligament": float("inf")}, r"^min_ligament: must be finite, not inf$"),
        ({"min_ligament": "0.5"}, r"^min_ligament: must be a number, not a string$"),
        ({"grip_tabs": -5.0}, r"^grip_tabs: must be > 0, not -5$"),
        ({"grip_tabs": float("nan")}, r"^grip_tabs: must be finite, not nan$"),
        ({"grip_tab_width": 5.0}, r"^grip_tab_width: only applies with grip_tabs$"),
        ({"grip_hole": 2.0}, r"^grip_hole: only applies with grip_tabs$"),
        ({"grip_tabs": 10.0, "grip_hole": -1.0}, r"^grip_hole: must be >= 0, not -1$"),
        ({"grip_tabs": 10.0, "grip_tab_width": 0.0}, r"^grip_tab_width: must be > 0, not 0$"),
        ({"grip_tabs": 501.0}, r"^grip_tabs: must be <= 500, not 501$"),
        (
            {"grip_tabs": 4.0, "grip_hole": 5.0},
            r"^grip_hole: a 5 mm hole does not fit a 4 x 10 mm grip tab$",
        ),
    ],
)
def test_fabrication_options_are_validated(kwargs, message):
    with pytest.raises(InputError, match=message):
        fabrication_options(**kwargs)


def test_fabrication_option_defaults():
    opts = fabrication_options()
    assert (opts.min_ligament, opts.bed_size, opts.grip_tabs) == (0.5, None, None)
    assert fabrication_options(None) == opts  # None: not given
    opts = fabrication_options(grip_tabs=12.0, grip_hole=0.0, bed_size="300x200")
    assert opts.grip_tabs == GripTabs(12.0, 10.0, 0.0) and opts.bed_size == (300.0, 200.0)


# ------------------------------------------------------------- command line

BRITTLE = DOME.replace(
    "[sheet]",
    '[sheet]\nmaterial = { name = "brittle", youngs_modulus = 2000, poisson = 0.3, '
    "allowable_strain = 0.001, limit_strain = 0.002 }",
)
# The droplet in the PDMS preset at the preset's own thickness (0.5 mm): 13 % strain.
PDMS_DROPLET = (
    (DESIGNS / "droplet.toml")
    .read_text()
    # 1.5 mm: the verified prediction's peak bending strain is then 11.4 %
    .replace("thickness = 0.127\n", "thickness = 1.5\n")
    .replace('material = "PET"', 'material = "PDMS"')
)
VASE = DESIGNS / "vase.toml"

#: id: (target, options, exit code, regex the one stderr line must match)
REFUSALS = {
    "bed too small": (VASE, ["--bed-size", "50x40"], 3,
                      r"the layout is 55\.22 x 45\.50 mm and does not fit the 50 x 40 mm laser bed"),
    "ligament": (VASE, ["--min-ligament", "2"], 3,
                 r"slit 0 at x = 3\.81 mm comes 1\.40 mm from the outline at \(2\.71, 12\.69\) mm"),
    "bed size text": (VASE, ["--bed-size", "big"], 2, r"--bed-size: must be WIDTHxHEIGHT"),
    "bed size huge": (VASE, ["--bed-size", "1e9x400"], 2, r"--bed-size: must be <= 10000, not 1e\+09$"),
    "zero ligament": (VASE, ["--min-ligament", "0"], 2, r"--min-ligament: must be > 0, not 0$"),
    "tab without hole room": (VASE, ["--grip-tabs", "4", "--grip-hole", "5"], 2,
                              r"--grip-hole: a 5 mm hole does not fit a 4 x 10 mm grip tab$"),
    "hole without tabs": (VASE, ["--grip-hole", "2"], 2, r"--grip-hole: only applies with --grip-tabs LENGTH$"),
    "width without tabs": (VASE, ["--grip-tab-width", "5"], 2,
                           r"--grip-tab-width: only applies with --grip-tabs LENGTH$"),
    "nan tab": (VASE, ["--grip-tabs", "nan"], 2, r"--grip-tabs: must be finite"),
    "tab too wide": (VASE, ["--grip-tabs", "10", "--grip-tab-width", "60"], 3,
                     r"a grip tab 60 mm wide does not fit"),
    "strain limit": ("brittle.toml", [], 3, r"exceeds the brittle limit of 0\.2 %"),
}  # fmt: skip

#: id: (target, options) of runs that succeed
SUCCESSES = {
    "tabs and bed": (VASE, ["--grip-tabs", "12", "--bed-size", "60x100"]),
    "PET warning": (DESIGNS / "droplet.toml", ["-q", "--thickness", "0.8"]),
    "PDMS warning": ("pdms.toml", ["--format", "json"]),
}


@pytest.fixture(scope="module")
def cli_runs(tmp_path_factory):
    """Every command-line case of this file, run in-process:
    id -> (exit code, stdout, stderr, output directory)."""
    root = tmp_path_factory.mktemp("cli")
    (root / "brittle.toml").write_text(BRITTLE)
    (root / "pdms.toml").write_text(PDMS_DROPLET)
    cases = {k: v[:2] for k, v in {**REFUSALS, **SUCCESSES}.items()}
    runs = {}
    for k, (case, (target, options)) in enumerate(cases.items()):
        out_dir = root / f"out{k}"
        done = run_cli("design", root / target, "-o", out_dir, *options)
        runs[case] = (done.code, done.stdout, done.stderr, out_dir)
    return runs


@pytest.mark.parametrize("case", list(REFUSALS))
def test_cli_refusals_are_one_line_and_write_nothing(cli_runs, case):
    code, out, err, out_dir = cli_runs[case]
    assert code == REFUSALS[case][2], err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kirigami: error: "), err
    assert re.search(REFUSALS[case][3], lines[0]), lines[0]
    assert out == "" and not out_dir.exists()


def test_cli_grip_tabs_and_bed_size(cli_runs):
    code, out, err, out_dir = cli_runs["tabs and bed"]
    assert code == 0, err
    lines = out.splitlines()
    report = json.loads((out_dir / "vase.json").read_text())
    grips = report["grip_tabs"]
    flat = report["grip_distance_mm"]["flat"]
    assert grips["roots_mm"]["flat"] == pytest.approx(flat)
    assert grips["hole_centres_mm"]["flat"] == pytest.approx(flat + 12.0)
    assert lines[-2].startswith("  grip tabs 12 x 10 mm, 3 mm holes: hole to hole ")
    assert "eps_re is the strain between the tab roots" in lines[-2]
    assert "fits the 60 x 100 mm bed only turned by 90 degrees" in err
    assert report["warnings"] == [w.split("warning: ", 1)[1] for w in err.splitlines()]
    doc = ezdxf.readfile(out_dir / "vase.dxf")
    assert [e.dxf.layer for e in doc.modelspace()].count(GRIP_HOLES) == 2


def test_cli_bending_strain_warnings(cli_runs):
    code, out, err, _ = cli_runs["PET warning"]
    assert code == 0 and out == ""
    assert "is above the PET allowable 3 %: expect some permanent set there" in err
    code, out, err, _ = cli_runs["PDMS warning"]
    assert code == 0, err
    assert "(PDMS, 1.5 mm;" in out
    assert "above the PDMS allowable 10 %: a silver-nanowire heating layer" in err
