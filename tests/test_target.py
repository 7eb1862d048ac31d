"""Target files: valid ones parse to the right curves, bad ones get one clear line."""

import math

import numpy as np
import pytest
from conftest import DESIGNS, DOME

from kirigami_cli.errors import InputError
from kirigami_cli.io.target_file import load_target


def test_bundled_droplet_parses_to_its_documented_geometry():
    t = load_target(DESIGNS / "droplet.toml")
    assert t.name == "droplet" and t.apex_to_chord == 0.5 and t.boundary is None
    bb = t.backbone
    np.testing.assert_allclose(bb[0], [-48.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(bb[-1], [12.0, 0.0], atol=1e-12)
    assert np.all(np.diff(bb[:, 0]) >= 0)
    # the round end lies on the circle of radius 12 about the origin
    arc = bb[bb[:, 0] >= -3.0]
    np.testing.assert_allclose(np.hypot(*arc.T), 12.0, rtol=1e-12)
    assert t.sheet.material.name == "PET" and t.sheet.thickness == 0.127


def test_bundled_vase_has_tangent_arcs_and_grip_edges():
    t = load_target(DESIGNS / "vase.toml")
    bb = t.backbone
    np.testing.assert_allclose(bb[0], [0.0, math.sqrt(40**2 - 25**2) - 25], atol=1e-9)
    np.testing.assert_allclose(bb[-1], [60.0, 40 * math.sin(math.pi / 3) - 25], atol=1e-9)
    slope = np.diff(bb[:, 1]) / np.diff(bb[:, 0])
    # C1 at the body/neck joint: no jump in slope larger than the sampling step makes
    assert np.max(np.abs(np.diff(slope))) < 0.05


def test_csv_segment_is_read_relative_to_the_toml(tmp_path):
    (tmp_path / "profile.csv").write_text("x,z\n# comment\n-10,0\n0,5\n10,0\n")
    text = DOME.replace(
        '[{ type = "arc", center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, end_angle = 36.86989764584402 }]',
        '[{ type = "csv", file = "profile.csv" }]',
    )
    (tmp_path / "t.toml").write_text(text)
    t = load_target(tmp_path / "t.toml")
    assert t.backbone[:, 1].max() == pytest.approx(5.0)


def test_overrides_replace_sheet_values_and_are_validated(write_target):
    path = write_target(DOME)
    t = load_target(path, {"thickness": 0.2, "ribbon_count": 12})
    assert t.sheet.thickness == 0.2 and t.sheet.ribbon_count == 12 and t.sheet.ribbon_width is None
    with pytest.raises(InputError, match=r"^sheet.thickness: must be > 0, not -1$"):
        load_target(path, {"thickness": -1.0})


def test_half_geodesic_is_mirrored(write_target):
    text = DOME.replace(
        "apex_to_chord = 0.5",
        'segments = [{ type = "arc", center = [0.0, 0.0], radius = 3.0, '
        "start_angle = 90.0, end_angle = 0.0 }]",
    )
    t = load_target(write_target(text))
    g = t.geodesic
    assert g[:, 0].min() == pytest.approx(-3.0) and g[:, 0].max() == pytest.approx(3.0)
    assert g[:, 1].max() == pytest.approx(3.0)


ARC = '{ type = "arc", center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, end_angle = 36.86989764584402 }'

BAD_CASES = [
    ("malformed TOML", DOME.replace("[sheet]", "[sheet"), r"is not valid TOML"),
    (
        "wrong units",
        DOME.replace('units = "mm"', 'units = "inch"'),
        r"^units: unsupported unit 'inch'",
    ),
    ("missing units", DOME.replace('units = "mm"', ""), r"^units: is required but missing$"),
    (
        "unknown key",
        DOME.replace("cut_width", "cutwidth"),
        r"^sheet.cut_width: is required but missing \(found unknown key 'cutwidth': misspelt\?\)$",
    ),
    (
        "misspelt key hint",
        DOME.replace("ribbon_width = 1.5", "ribbon_width = 1.5\nboundary_widht = 1"),
        r"did you mean 'boundary_width'",
    ),
    (
        "missing key",
        DOME.replace("cut_width = 0.2", ""),
        r"^sheet.cut_width: is required but missing$",
    ),
    (
        "zero",
        DOME.replace("thickness = 0.127", "thickness = 0"),
        r"^sheet.thickness: must be > 0, not 0$",
    ),
    (
        "negative",
        DOME.replace("cut_width = 0.2", "cut_width = -0.2"),
        r"^sheet.cut_width: must be > 0",
    ),
    (
        "nan",
        DOME.replace("cut_width = 0.2", "cut_width = nan"),
        r"^sheet.cut_width: must be finite",
    ),
    (
        "inf",
        DOME.replace("thickness = 0.127", "thickness = inf"),
        r"^sheet.thickness: must be finite",
    ),
    (
        "string for number",
        DOME.replace("cut_width = 0.2", 'cut_width = "0.2"'),
        r"must be a number, not a string",
    ),
    (
        "bool for number",
        DOME.replace("cut_width = 0.2", "cut_width = true"),
        r"must be a number, not a boolean",
    ),
    (
        "unknown segment",
        DOME.replace('type = "arc"', 'type = "spline"'),
        r"^backbone.segments\[0\].type: unknown segment type",
    ),
    (
        "radius nan",
        DOME.replace("radius = 25.0", "radius = nan"),
        r"segments\[0\].radius: must be finite",
    ),
    (
        "point shape",
        DOME.replace("center = [0.0, -15.0]", "center = [0.0]"),
        r"center: must be a point",
    ),
    (
        "gap between segments",
        DOME.replace(ARC, ARC + ', { type = "line", start = [25.0, 0.0], end = [30.0, 0.0] }'),
        r"^backbone.segments\[1\]: starts 5 mm away",
    ),
    (
        "degenerate curve",
        DOME.replace(ARC, '{ type = "line", start = [1.0, 1.0], end = [1.0, 1.0] }'),
        r"segment has zero length",
    ),
    (
        "backbone below the sheet",
        DOME.replace(
            "center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, "
            "end_angle = 36.86989764584402",
            "center = [0.0, 15.0], radius = 25.0, start_angle = 216.86989764584402, "
            "end_angle = 323.13010235415598",
        ),
        r"^backbone: z must be >= 0",
    ),
    (
        "backbone turns back in x",
        DOME.replace(ARC, '{ type = "polyline", points = [[0, 0], [10, 5], [5, 8], [12, 0]] }'),
        r"^backbone: must be a graph over x .* turns back near x = 9.9",
    ),
    (
        "self-intersecting closed boundary",
        DOME.replace(
            "[geodesic]",
            '[boundary]\nsegments = [{ type = "polyline", points = [[-20,0],[20,10],[20,-10],[-20,10],[-20,0]] }]\n\n[geodesic]',
        ),
        r"^boundary: curve intersects itself$",
    ),
    (
        "missing csv",
        DOME.replace(ARC, '{ type = "csv", file = "nope.csv" }'),
        r"^backbone.segments\[0\].file: CSV file not found",
    ),
    ("absurd size", DOME.replace("radius = 25.0", "radius = 1e6"), r"radius: must be <= 1500"),
    (
        "absurd ribbon count",
        DOME.replace("ribbon_width = 1.5", "ribbon_count = 1000000"),
        r"^sheet.ribbon_count: must be <= 5000",
    ),
    (
        "both width and count",
        DOME.replace("ribbon_width = 1.5", "ribbon_width = 1.5\nribbon_count = 3"),
        r"either ribbon_width or ribbon_count",
    ),
    (
        "fractional count",
        DOME.replace("ribbon_width = 1.5", "ribbon_count = 2.5"),
        r"must be a whole number",
    ),
    (
        "unknown material",
        DOME.replace("[sheet]", '[sheet]\nmaterial = "unobtainium"'),
        r"^sheet.material: unknown material",
    ),
    (
        "poisson out of range",
        DOME.replace("[sheet]", "[sheet]\nmaterial = { youngs_modulus = 10, poisson = 0.7 }"),
        r"^sheet.material.poisson: must be <= 0.5",
    ),
    (
        "no shape",
        DOME.replace(f"[backbone]\nsegments = [{ARC}]", ""),
        r"needs a \[backbone\] or a \[boundary\]",
    ),
    (
        "no geodesic",
        DOME.replace("apex_to_chord = 0.5", ""),
        r"^geodesic: needs apex_to_chord or segments$",
    ),
    (
        "ribbon wider than target",
        DOME.replace("ribbon_width = 1.5", "ribbon_width = 50"),
        r"^sheet.ribbon_width: 50 mm is not smaller than the target",
    ),
    (
        "end ribbon wider than the ribbons",
        DOME.replace("ribbon_width = 1.5", "ribbon_width = 1.5\nend_ribbon_width = 2"),
        r"^sheet.end_ribbon_width: 2 mm is wider than the ribbons \(1.5 mm\): the graded "
        r"ends narrow towards the ends$",
    ),
    (
        "end ribbon not positive",
        DOME.replace("ribbon_width = 1.5", "ribbon_width = 1.5\nend_ribbon_width = 0"),
        r"^sheet.end_ribbon_width: must be > 0, not 0$",
    ),
    (
        "table expected",
        "sheet = 3\n" + DOME.replace("[sheet]", "[other]"),
        r"^sheet: must be a table",
    ),
]


@pytest.mark.parametrize("text, message", [c[1:] for c in BAD_CASES], ids=[c[0] for c in BAD_CASES])
def test_bad_target_is_refused_with_its_field(write_target, text, message):
    with pytest.raises(InputError, match=message) as info:
        load_target(write_target(text))
    assert "\n" not in str(info.value)


def test_reference_values_are_read_and_checked(write_target):
    t = load_target(DESIGNS / "droplet.toml")
    assert t.reference == {"eps_re": 0.14, "source": "Hong et al. 2022, Fig. 5"}
    bad = DOME + "\n[reference]\neps_re = -1\n"
    with pytest.raises(InputError, match=r"^reference.eps_re: must be > 0, not -1$"):
        load_target(write_target(bad))
    typo = DOME + "\n[reference]\neps = 0.1\n"
    with pytest.raises(InputError, match=r"^reference.eps: unknown key"):
        load_target(write_target(typo))


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="target file not found"):
        load_target(tmp_path / "absent.toml")


PRECURSOR = """
units = "mm"
[precursor]
segments = SEGMENTS
[sheet]
ribbon_width = 1.5
cut_width = 0.2
boundary_width = 0.75
"""


@pytest.mark.parametrize(
    "segments, message",
    [
        ("[]", r"^precursor.segments: must be a non-empty array of segments$"),
        (
            '[{ type = "polyline", points = [[0,0],[10,-5],[20,0]] }]',
            r"^precursor: an open outline is the upper half",
        ),
        (
            '[{ type = "polyline", points = [[0,0],[10,5],[5,8],[20,0]] }]',
            r"^precursor: must be a graph over x .* turns back near x = 9\.9",
        ),
        (
            '[{ type = "polyline", points = [[0,0],[20,10],[20,0],[0,10],[0,0]] }]',
            r"^precursor: curve intersects itself$",
        ),
    ],
)
def test_bad_precursor_file_is_refused(write_target, segments, message):
    from kirigami_cli.io.documents import load_document

    with pytest.raises(InputError, match=message):
        load_document(write_target(PRECURSOR.replace("SEGMENTS", segments)))


def test_precursor_file_upper_half_is_mirrored(write_target):
    from kirigami_cli.design.target import PrecursorSpec
    from kirigami_cli.io.documents import load_document

    spec = load_document(
        write_target(
            PRECURSOR.replace("SEGMENTS", '[{ type = "polyline", points = [[0,0],[10,5],[20,0]] }]')
        )
    )
    assert isinstance(spec, PrecursorSpec)
    assert spec.outline[:, 1].min() == pytest.approx(-5.0) and spec.outline[
        :, 1
    ].max() == pytest.approx(5.0)


RECT = '[{ type = "polyline", points = [[0,0],[0,12],[20,12],[20,0]] }]'
UNITS = """
units = "mm"
[precursor]
units = UNITS
[sheet]
ribbon_width = 1.5
cut_width = 0.2
boundary_width = 0.75
"""


def test_units_are_placed_side_by_side_sharing_one_band(write_target):
    from kirigami_cli.io.documents import load_document

    spec = load_document(
        write_target(
            UNITS.replace(
                "UNITS",
                f'[{{ segments = {RECT} }}, {{ segments = {RECT}, pop = "down" }}, '
                f'{{ segments = {RECT}, pop = "auto" }}]',
            )
        )
    )
    assert [u.pop for u in spec.units] == [1, -1, 0]
    # each unit's left end overlaps the previous one's right end by the band width
    lefts = [u.outline[:, 0].min() for u in spec.units]
    assert lefts == pytest.approx([0.0, 19.25, 38.5])
    assert spec.outline[:, 0].min() == 0.0 and spec.outline[:, 0].max() == pytest.approx(58.5)
    assert spec.outline[:, 1].max() == pytest.approx(12.0)


@pytest.mark.parametrize(
    "units, message",
    [
        ("[]", r"^precursor.units: must be a non-empty array of units$"),
        ("5", r"^precursor.units: must be a non-empty array of units$"),
        (
            f'[{{ segments = {RECT}, pop = "sideways" }}]',
            r"^precursor.units\[0\].pop: must be one of up, down, auto, not 'sideways'$",
        ),
        (f"[{{ segments = {RECT}, colour = 1 }}]", r"^precursor.units\[0\].colour: unknown key"),
        ('[{ pop = "up" }]', r"^precursor.units\[0\].segments: is required but missing$"),
        (
            f'[{{ segments = {RECT} }}, {{ segments = [{{ type = "polyline", '
            'points = [[0,0],[0,3],[20,3],[20,0]] }], pop = "up" }]',
            None,
        ),
    ],
)
def test_bad_units_are_refused_naming_the_unit(write_target, units, message):
    from kirigami_cli.io.documents import load_document

    path = write_target(UNITS.replace("UNITS", units))
    if message is None:  # a lower unit still shares part of the edge: joined
        assert len(load_document(path).units) == 2
        return
    with pytest.raises(InputError, match=message):
        load_document(path)


def test_a_column_of_units_is_stacked_sharing_one_band(write_target):
    from kirigami_cli.io.documents import load_document

    narrow = '[{ type = "polyline", points = [[0, 0], [0, 6], [10, 6], [10, 0]] }]'
    spec = load_document(
        write_target(
            UNITS.replace(
                "UNITS", f'[{{ segments = {RECT} }}, {{ segments = {narrow}, pop = "down" }}]'
            ).replace("[precursor]\n", '[precursor]\narrange = "column"\n')
        )
    )
    assert spec.arrange == "column" and [u.pop for u in spec.units] == [1, -1]
    low, high = (u.outline for u in spec.units)
    # the second sits on the first, overlapping it by the band width, centred on it
    assert high[:, 1].min() == pytest.approx(low[:, 1].max() - 0.75)
    assert high[:, 0].min() + high[:, 0].max() == pytest.approx(low[:, 0].min() + low[:, 0].max())
    assert spec.outline[:, 1].max() == pytest.approx(12.0 - 0.75 + 12.0)


@pytest.mark.parametrize(
    "arrange, units, message",
    [
        (
            '"diagonal"',
            True,
            r"^precursor.arrange: must be one of row, column, drawn, not 'diagonal'$",
        ),
        (
            '"column"',
            False,
            r"^precursor.arrange: places units, and this sheet has none: give \[precursor\] units$",
        ),
    ],
)
def test_a_bad_arrangement_is_refused(write_target, arrange, units, message):
    from kirigami_cli.io.documents import load_document

    body = f"units = [{{ segments = {RECT} }}]" if units else f"segments = {RECT}"
    path = write_target(
        UNITS.replace("units = UNITS", body).replace(
            "[precursor]\n", f"[precursor]\narrange = {arrange}\n"
        )
    )
    with pytest.raises(InputError, match=message):
        load_document(path)


def test_graded_ends_are_refused_on_units(write_target):
    from kirigami_cli.io.documents import load_document

    path = write_target(
        UNITS.replace("UNITS", f"[{{ segments = {RECT} }}]").replace(
            "[sheet]\n", "[sheet]\nend_ribbon_width = 0.75\n"
        )
    )
    with pytest.raises(
        InputError,
        match=r"^sheet.end_ribbon_width: graded ends are laid on a single sheet, not on units$",
    ):
        load_document(path)


def test_units_that_do_not_join_are_refused(write_target):
    """A unit so low that, overlapped by the band, it meets its neighbour nowhere
    the neighbour has material: the two do not make one sheet."""
    from kirigami_cli.io.documents import load_document

    apart = '[{ type = "polyline", points = [[0,0],[0,12],[20,12],[20,0]] }]'
    # an outline given as a closed curve far above the axis: no shared edge
    floating = '[{ type = "polyline", points = [[0,20],[20,20],[20,30],[0,30],[0,20]] }]'
    path = write_target(
        UNITS.replace("UNITS", f"[{{ segments = {apart} }}, {{ segments = {floating} }}]")
    )
    with pytest.raises(
        InputError, match=r"^precursor.units: neighbouring units must share an edge"
    ):
        load_document(path)


# ------------------------------------------------------------------ the one validator


@pytest.mark.parametrize(
    "value, bounds, message",
    [
        ("1", {}, r"^f: must be a number, not a string$"),
        (True, {}, r"^f: must be a number, not a boolean$"),
        ([1.0], {}, r"^f: must be a number, not an array$"),
        (float("nan"), {}, r"^f: must be finite, not nan$"),
        (-float("inf"), {}, r"^f: must be finite, not -inf$"),
        (2.5, {"integer": True}, r"^f: must be a whole number, not 2\.5$"),
        (0, {}, r"^f: must be > 0, not 0$"),
        (-1, {"positive": False, "lo": 0.0}, r"^f: must be >= 0, not -1$"),
        (1e9, {"hi": 10.0}, r"^f: must be <= 10, not 1e\+09$"),
    ],
)
def test_check_number_names_the_field_in_one_style(value, bounds, message):
    from kirigami_cli.validation import check_number

    with pytest.raises(InputError, match=message):
        check_number(value, "f", **bounds)


def test_check_number_returns_plain_numbers():
    from kirigami_cli.validation import check_number, check_optional

    assert (
        check_number(np.float32(0.5), "f") == 0.5 and type(check_number(np.int64(2), "f")) is float
    )
    assert (
        check_number(4.0, "f", integer=True) == 4
        and type(check_number(4.0, "f", integer=True)) is int
    )
    assert check_optional(None, "f") is None and check_optional(2, "f", hi=3) == 2.0


@pytest.mark.parametrize(
    "value, bounds, message",
    [
        (4.0, {}, r"^n: must be an integer, not 4\.0$"),
        ("4", {}, r"^n: must be an integer, not a string$"),
        (True, {}, r"^n: must be an integer, not a boolean$"),
        (1, {"lo": 2}, r"^n: must be >= 2, not 1$"),
        (2000, {"hi": 1200}, r"^n: must be <= 1200, not 2000$"),
        (15, {"even": True}, r"^n: must be even, not 15$"),
    ],
)
def test_check_integer_takes_only_ints(value, bounds, message):
    from kirigami_cli.validation import check_integer

    with pytest.raises(InputError, match=message):
        check_integer(value, "n", **bounds)
    assert check_integer(np.int64(16), "n", lo=2, even=True) == 16


def test_check_choice():
    from kirigami_cli.validation import check_choice

    assert check_choice("slot", "style", ("line", "slot")) == "slot"
    with pytest.raises(InputError, match=r"^style: must be one of line, slot, not 'dotted'$"):
        check_choice("dotted", "style", ("line", "slot"))


def test_precursor_file_drops_slits_shorter_than_four_ribbon_widths(write_target):
    """min_slit_length defaults to 4 ribbon widths for a [precursor] sheet too, as for a
    target (docs/target-format.md)."""
    from kirigami_cli.design.flat_sheet import make_precursor_design
    from kirigami_cli.io.documents import load_document

    # a rhombus: the slits shorten towards its two tips
    rhombus = PRECURSOR.replace(
        "SEGMENTS", '[{ type = "polyline", points = [[0,0],[20,10],[40,0],[20,-10],[0,0]] }]'
    )

    def slits(text, name):
        return make_precursor_design(load_document(write_target(text, name))).precursor.slits

    default = slits(rhombus, "default.toml")
    one_width = slits(rhombus.replace("[sheet]", "[sheet]\nmin_slit_length = 1.5"), "one.toml")
    assert min(s.length for s in default) >= 4 * 1.5 > min(s.length for s in one_width)
    assert {s.x for s in default} < {s.x for s in one_width}
