"""Reading a precursor back from DXF files written by hand with ezdxf."""

from __future__ import annotations

import io
import math
import os
import re

import ezdxf
import numpy as np
import pytest

from kirigami_cli.errors import InputError
from kirigami_cli.io.dxf_import import read_dxf_sheet, read_precursor_dxf
from kirigami_cli.limits import MAX_BLOCK_DEPTH
from kirigami_cli.mechanics import forward
from kirigami_cli.tolerances import JOIN_TOL_DXF


@pytest.fixture(scope="module")
def circle():
    return forward.basic_precursor("circle")


def _rotate(points, angle_deg):
    a = math.radians(angle_deg)
    r = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return np.asarray(points) @ r.T


def dxf_text(
    outline, slits, *, rotate=0.0, units=4, scale=1.0, slit_style="line", extra=None
) -> str:
    """A DXF with a closed LWPOLYLINE outline and one entity per slit."""
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = units
    msp = doc.modelspace()
    for x, y0, y1 in slits:
        ends = _rotate([[x, y0], [x, y1]], rotate) * scale
        if slit_style == "line":
            msp.add_line(tuple(ends[0]), tuple(ends[1]), dxfattribs={"layer": "CUT_INNER"})
        else:  # a closed thin rectangle 0.2 mm wide around the centre line
            w = 0.1
            box = _rotate(
                [[x - w, y0 - w], [x + w, y0 - w], [x + w, y1 + w], [x - w, y1 + w]], rotate
            )
            msp.add_lwpolyline([tuple(p) for p in box * scale], close=True)
    msp.add_lwpolyline(
        [tuple(p) for p in _rotate(outline, rotate) * scale],
        close=True,
        dxfattribs={"layer": "CUT_OUTER"},
    )
    if extra is not None:
        extra(msp)
    buf = io.StringIO()
    doc.write(buf)
    return buf.getvalue()


def slit_rows(precursor):
    return [(s.x, s.y_start, s.y_end) for s in precursor.slits]


def test_round_trip_keeps_outline_and_slits(circle):
    text = dxf_text(circle.outline, slit_rows(circle))
    back = read_precursor_dxf(
        text, ribbon_width=1.5, cut_width=0.2, boundary_width=circle.boundary_width
    )
    np.testing.assert_allclose(np.array(slit_rows(back)), np.array(slit_rows(circle)), atol=1e-9)
    assert back.polygon.symmetric_difference(circle.polygon).area < 1e-9
    assert len(back.ribbons) == len(circle.ribbons)
    assert back.polygon.exterior.is_ccw


def test_widths_are_inferred(circle):
    back = read_precursor_dxf(dxf_text(circle.outline, slit_rows(circle)), cut_width=0.2)
    assert back.ribbon_width == pytest.approx(1.5, abs=1e-9)
    assert back.boundary_width == pytest.approx(circle.boundary_width, abs=2e-3)


def test_reads_a_file_path(circle, tmp_path):
    path = tmp_path / "sheet.dxf"
    path.write_text(dxf_text(circle.outline, slit_rows(circle)), encoding="utf-8")
    back = read_precursor_dxf(path, cut_width=0.2)
    assert len(back.slits) == len(circle.slits)
    assert len(read_precursor_dxf(str(path), cut_width=0.2).slits) == len(circle.slits)


@pytest.mark.parametrize("angle", [90.0, 30.0, -57.0])
def test_rotated_sheet_is_turned_so_slits_run_along_y(circle, angle):
    back = read_precursor_dxf(
        dxf_text(circle.outline, slit_rows(circle), rotate=angle), cut_width=0.2
    )
    lengths = sorted(s.length for s in back.slits)
    np.testing.assert_allclose(lengths, sorted(s.length for s in circle.slits), atol=1e-9)
    assert back.polygon.area == pytest.approx(circle.polygon.area, rel=1e-9)
    assert back.ribbon_width == pytest.approx(1.5, abs=1e-9)
    # rotated back onto the original, up to a half turn
    diff = min(
        back.polygon.symmetric_difference(circle.polygon).area,
        back.polygon.symmetric_difference(
            type(circle.polygon)(_rotate(circle.outline, 180.0))
        ).area,
    )
    assert diff < 1e-6


def test_drawing_units_are_converted(circle):
    text = dxf_text(circle.outline, slit_rows(circle), units=5, scale=0.1)  # centimetres
    back = read_precursor_dxf(text, cut_width=0.2)
    np.testing.assert_allclose(np.array(slit_rows(back)), np.array(slit_rows(circle)), atol=1e-9)


def test_thin_slots_become_centre_line_slits(circle):
    back = read_precursor_dxf(dxf_text(circle.outline, slit_rows(circle), slit_style="slot"))
    np.testing.assert_allclose(np.array(slit_rows(back)), np.array(slit_rows(circle)), atol=1e-9)


def test_outline_chained_from_lines_and_arcs():
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4  # ezdxf's default is metres
    msp = doc.modelspace()
    # a 30 x 20 stadium: two lines and two half-circle arcs
    msp.add_line((-15, -10), (15, -10))
    msp.add_arc((15, 0), 10, -90, 90)
    msp.add_line((15, 10), (-15, 10))
    msp.add_arc((-15, 0), 10, 90, 270)
    for x in np.arange(-12.0, 12.1, 2.0):
        msp.add_line((x, -8.0), (x, 8.0))
    buf = io.StringIO()
    doc.write(buf)
    back = read_precursor_dxf(buf.getvalue())
    assert len(back.slits) == 13
    assert back.ribbon_width == pytest.approx(2.0)
    assert back.boundary_width == pytest.approx(2.0, abs=1e-6)
    assert back.size[0] == pytest.approx(50.0, abs=1e-3)


def test_the_forward_model_runs_on_an_imported_sheet(circle):
    back = read_precursor_dxf(dxf_text(circle.outline, slit_rows(circle)), cut_width=0.2)
    p = forward.predict(back, 0.3, **forward.PAPER_SHEET)
    assert p.curvature_sign == 1


# -- bad files -------------------------------------------------------------------


def test_no_closed_outline(circle):
    doc = ezdxf.new("R2000")
    msp = doc.modelspace()
    for x, y0, y1 in slit_rows(circle):
        msp.add_line((x, y0), (x, y1))
    msp.add_lwpolyline([(-15, -15), (15, -15), (15, 15)])  # open
    buf = io.StringIO()
    doc.write(buf)
    with pytest.raises(InputError, match="no closed outline"):
        read_precursor_dxf(buf.getvalue())


def test_slits_not_parallel_names_the_entity(circle):
    handles = []

    def crooked(msp):
        handles.append(msp.add_line((0.3, -5.0), (1.0, 5.0)).dxf.handle)

    text = dxf_text(circle.outline, slit_rows(circle)[:-1], extra=crooked)
    with pytest.raises(InputError, match=rf"slits are not parallel: LINE #{handles[0]} is at"):
        read_precursor_dxf(text)


def test_slit_crossing_the_outline(circle):
    handles = []

    def long_slit(msp):
        handles.append(msp.add_line((0.05, -20.0), (0.05, 5.0)).dxf.handle)

    text = dxf_text(circle.outline, slit_rows(circle), extra=long_slit)
    with pytest.raises(InputError, match=rf"slit LINE #{handles[0]} crosses the outline"):
        read_precursor_dxf(text)


def test_slit_outside_the_outline(circle):
    text = dxf_text(
        circle.outline, slit_rows(circle), extra=lambda msp: msp.add_line((40, -5), (40, 5))
    )
    with pytest.raises(InputError, match="lies outside the outline"):
        read_precursor_dxf(text)


def test_curved_open_entity_is_not_a_slit(circle):
    text = dxf_text(
        circle.outline,
        slit_rows(circle),
        extra=lambda msp: msp.add_lwpolyline([(0.1, -3), (0.5, 0), (0.1, 3)]),
    )
    with pytest.raises(InputError, match="open curve that is not straight"):
        read_precursor_dxf(text)


@pytest.mark.parametrize("text", ["this is not a DXF\n", "0\nSECTION\n2\nNONSENSE\n"])
def test_unreadable_text(text):
    with pytest.raises(InputError, match="cannot read DXF"):
        read_precursor_dxf(text)


def test_missing_file(tmp_path):
    with pytest.raises(InputError, match="cannot read DXF"):
        read_precursor_dxf(tmp_path / "nope.dxf")


# -- many slits: the import is near-linear -----------------------------------------


def _sheet_with_chained_outline(n, seed=0):
    """DXF text: n LINE slits, the outline as 2 n + 2 shuffled, half-reversed LINEs."""
    rng = np.random.default_rng(seed)
    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    xs = 3.0 + 2.0 * np.arange(n)
    width = xs[-1] + 3.0
    for x in xs:
        msp.add_line((x, 2.0), (x, 38.0))
    stops = [0.0, *(xs[:-1] + 1.0), width]
    edges = [((a, 0.0), (b, 0.0)) for a, b in zip(stops, stops[1:], strict=False)]
    edges += [((b, 40.0), (a, 40.0)) for a, b in zip(stops, stops[1:], strict=False)]
    edges += [((width, 0.0), (width, 40.0)), ((0.0, 40.0), (0.0, 0.0))]
    for k in rng.permutation(len(edges)):
        a, b = edges[k]
        msp.add_line(*((a, b) if rng.random() < 0.5 else (b, a)))
    buf = io.StringIO()
    doc.write(buf)
    return buf.getvalue()


def test_joining_end_points_takes_time_linear_in_the_number_of_pieces(monkeypatch):
    """Joining once compared every end with every other: 5,000 slits took 125 s."""
    from kirigami_cli.io import dxf_import

    calls = [0]
    near = dxf_import._near

    def counting(a, b):
        calls[0] += 1
        return near(a, b)

    monkeypatch.setattr(dxf_import, "_near", counting)
    counts = {}
    for n in (250, 2000):
        calls[0] = 0
        back = read_precursor_dxf(_sheet_with_chained_outline(n))
        assert len(back.slits) == n
        assert back.size == pytest.approx((2.0 * n + 4.0, 40.0))
        counts[n] = calls[0]
    # comparisons per piece stay bounded (a scan over all pieces: ~n per piece)
    assert counts[2000] / counts[250] < 8.0 * 1.3
    assert counts[2000] < 5 * (3 * 2000 + 2)  # 3 n + 2 pieces


def _old_chains(pieces):
    """The join as it was before the spatial hash: a full scan per growth step."""
    open_pieces = [p for p in pieces if not p.closed]
    used = [False] * len(open_pieces)
    closed, lone = [], []
    tol = JOIN_TOL_DXF
    for i, start in enumerate(open_pieces):
        if used[i]:
            continue
        used[i] = True
        chain, pts, grown = [start], start.points.copy(), True
        while grown and np.hypot(*(pts[0] - pts[-1])) > tol:
            grown = False
            for j, other in enumerate(open_pieces):
                if used[j]:
                    continue
                q = other.points
                if np.hypot(*(pts[-1] - q[0])) <= tol:
                    pts = np.vstack([pts, q[1:]])
                elif np.hypot(*(pts[-1] - q[-1])) <= tol:
                    pts = np.vstack([pts, q[::-1][1:]])
                elif np.hypot(*(pts[0] - q[-1])) <= tol:
                    pts = np.vstack([q[:-1], pts])
                elif np.hypot(*(pts[0] - q[0])) <= tol:
                    pts = np.vstack([q[::-1][:-1], pts])
                else:
                    continue
                used[j], grown = True, True
                chain.append(other)
        if len(chain) > 1 and np.hypot(*(pts[0] - pts[-1])) <= tol:
            closed.append((pts[:-1], [p.label for p in chain]))
        else:
            lone.extend(p.label for p in chain)
    return closed, lone


@pytest.mark.parametrize("seed", range(40))
def test_chains_join_exactly_as_a_full_scan_did(seed):
    """Same chains, same points in the same order: outlines read as before, to the bit."""
    from kirigami_cli.io.dxf_entities import Piece
    from kirigami_cli.io.dxf_import import join_chains

    rng = np.random.default_rng(seed)
    corners = rng.uniform(-50, 50, size=(int(rng.integers(3, 9)), 2))
    pieces = []
    for k in range(len(corners)):  # a closed loop, cut into pieces of 2 or 3 points
        a, b = corners[k], corners[(k + 1) % len(corners)]
        pts = np.array([a, (a + b) / 2 + rng.uniform(-1, 1, 2), b])
        pts = pts if rng.random() < 0.5 else np.array([a, b])
        pts[-1] += rng.uniform(-4e-4, 4e-4, 2)  # ends meet within JOIN_TOL_DXF
        pieces.append(pts if rng.random() < 0.5 else pts[::-1])
    star = rng.uniform(-50, 50, 2)
    for _ in range(int(rng.integers(0, 4))):  # pieces meeting at one point, or a corner
        pieces.append(np.array([star, rng.uniform(-50, 50, 2)]))
        if rng.random() < 0.3:
            pieces.append(np.array([corners[0], rng.uniform(-50, 50, 2)]))
    for _ in range(int(rng.integers(0, 6))):  # lone slits
        pieces.append(rng.uniform(-50, 50, size=(2, 2)))
    order = rng.permutation(len(pieces))
    objs = [Piece(np.asarray(pieces[k], float), False, f"P{k}") for k in order]
    closed, lone = join_chains(objs)
    old_closed, old_lone = _old_chains(objs)
    assert [p.label for p in lone] == old_lone
    assert len(closed) == len(old_closed)
    for new, (pts, labels) in zip(closed, old_closed, strict=True):
        assert [p.label for p in new.parts] == labels
        np.testing.assert_array_equal(new.points, pts)


# -- what once escaped as a traceback ------------------------------------------------


def _sheet(extra=None, *, units=4, setup=None):
    """DXF text of a 40 x 20 sheet (LWPOLYLINE) with five LINE slits at x = 10..26."""
    doc = ezdxf.new("R2000")
    if units is not None:
        doc.header["$INSUNITS"] = units
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (40, 0), (40, 20), (0, 20)], close=True)
    for k in range(5):
        msp.add_line((10 + 4 * k, 2), (10 + 4 * k, 18))
    if extra is not None:
        extra(doc, msp)
    buf = io.StringIO()
    doc.write(buf)
    return buf.getvalue()


def assert_one_line_error(source, match, **kwargs):
    with pytest.raises(InputError, match=match) as info:
        read_dxf_sheet(source, **kwargs)
    assert "\n" not in str(info.value) and "\r" not in str(info.value)
    return str(info.value)


def test_the_same_line_drawn_twice():
    """Two copies once joined into a closed 'chain' of two points: a shapely ValueError."""
    text = _sheet(lambda doc, msp: msp.add_line((26, 2), (26, 18)))
    assert_one_line_error(text, r"^LINE #\w+ and LINE #\w+ are the same line drawn twice")
    text = _sheet(lambda doc, msp: [msp.add_line((26, 18), (26, 2)) for _ in range(2)])
    assert_one_line_error(text, r"^slits LINE #\w+ and LINE #\w+ are the same slit drawn twice")


def test_the_same_slot_drawn_twice():
    def slots(doc, msp):
        for _ in range(2):
            msp.add_lwpolyline([(31.9, 2), (32.1, 2), (32.1, 18), (31.9, 18)], close=True)

    assert_one_line_error(_sheet(slots), r"LWPOLYLINE #\w+ and LWPOLYLINE #\w+ are the same slit")


def test_a_point_is_not_a_slit():
    text = _sheet(lambda doc, msp: msp.add_line((30, 5), (30.0002, 5)))
    assert_one_line_error(text, r"^LINE #\w+ is a point, not a slit")


def _header_cuts():
    text = _sheet()
    end = text.index("ENDSEC")
    return text, [int(end * f) for f in (0.05, 0.2, 0.35, 0.5, 0.65, 0.8, 0.95)]


@pytest.mark.parametrize("as_file", [True, False])
def test_a_dxf_cut_short_inside_its_header(tmp_path, as_file):
    """A file cut inside the HEADER once let StopIteration escape from ezdxf."""
    text, cuts = _header_cuts()
    for cut in cuts:
        source = text[:cut]
        if as_file:
            source = tmp_path / f"cut{cut}.dxf"
            source.write_text(text[:cut], encoding="utf-8")
        assert_one_line_error(source, "cannot read DXF .*not a valid or complete DXF file")


@pytest.mark.parametrize(
    "data", [bytes(range(256)) * 8, b"\x00" * 500, b"AutoCAD Binary DXF\r\n\x1a\x00\x00\x00"]
)
def test_binary_garbage(tmp_path, data):
    path = tmp_path / "garbage.dxf"
    path.write_bytes(data)
    assert_one_line_error(path, f"^cannot read DXF file {path}: not a valid or complete DXF file")
    assert_one_line_error(data, "^cannot read DXF text: not a valid or complete DXF file")


def test_empty_inputs(tmp_path):
    path = tmp_path / "empty.dxf"
    path.write_bytes(b"")
    assert_one_line_error(path, f"^cannot read DXF file {path}: the file is empty$")
    for empty in ("", b"", "  \n"):
        assert_one_line_error(empty, "^cannot read DXF: the DXF text is empty$")


def test_text_beyond_the_size_limit(monkeypatch):
    from kirigami_cli.io import dxf_entities

    monkeypatch.setattr(dxf_entities, "MAX_DXF_BYTES", 1000)
    assert_one_line_error(_sheet(), r"^cannot read DXF: the DXF text is 0\.\d MiB; the limit is")


def test_a_directory_and_a_fifo_are_refused_before_ezdxf_opens_them(tmp_path):
    assert_one_line_error(tmp_path, "^cannot read DXF file .*: it is a directory")
    fifo = tmp_path / "pipe.dxf"
    os.mkfifo(fifo)
    assert_one_line_error(fifo, r"^cannot read DXF file .*: not a regular file \(a FIFO\)")


def test_what_ezdxf_repairs_is_a_warning_not_a_line_on_stderr(capfd):
    """ezdxf logs repairs; unhandled, Python printed them around the one line."""
    text = _sheet()
    handles = re.findall(r"\nLINE\n  5\n(\w+)\n", text)
    text = text.replace(f"\nLINE\n  5\n{handles[1]}\n", f"\nLINE\n  5\n{handles[0]}\n")
    sheet = read_dxf_sheet(text)
    assert len(sheet.precursor.slits) == 5
    assert sheet.warnings == (
        f"ezdxf worked around 1 problem(s) in the DXF (first: Found non-unique entity handle "
        f"#{handles[0]}, data validation is required.)",
    )
    assert capfd.readouterr().err == ""


# -- blocks ----------------------------------------------------------------------------


def test_blocks_inside_blocks_are_exploded():
    """A block inserted in a block inserted in model space was once silently dropped."""

    def nested(doc, msp):
        doc.blocks.new("INNER").add_line((0, 2), (0, 18))
        outer = doc.blocks.new("OUTER")
        outer.add_blockref("INNER", (4, 0))
        outer.add_blockref("INNER", (8, 0))
        msp.add_blockref("OUTER", (26, 0))

    back = read_precursor_dxf(_sheet(nested))
    assert [s.x for s in back.slits] == pytest.approx([10, 14, 18, 22, 26, 30, 34])


def test_minsert_copies_are_exploded():
    def grid(doc, msp):
        doc.blocks.new("SLIT").add_line((0, 2), (0, 18))
        ref = msp.add_blockref("SLIT", (30, 0))
        ref.dxf.column_count, ref.dxf.column_spacing = 3, 2.0

    back = read_precursor_dxf(_sheet(grid))
    assert [s.x for s in back.slits] == pytest.approx([10, 14, 18, 22, 26, 30, 32, 34])


def test_an_entity_in_a_nested_block_is_named_with_its_block():
    def crooked(doc, msp):
        doc.blocks.new("INNER").add_line((0, 2), (1, 18))
        doc.blocks.new("OUTER").add_blockref("INNER", (0, 0))
        msp.add_blockref("OUTER", (30, 0))

    assert_one_line_error(
        _sheet(crooked), r"LINE #\w+ of block 'INNER' \(INSERT #\w+\) is at 3\.\d+ deg to LINE #"
    )


def _chain_of_blocks(depth):
    def make(doc, msp):
        doc.blocks.new("B0").add_line((0, 2), (0, 18))
        for k in range(1, depth):
            doc.blocks.new(f"B{k}").add_blockref(f"B{k - 1}", (0, 0))
        msp.add_blockref(f"B{depth - 1}", (30, 0))

    return make


def test_blocks_nested_deeper_than_the_limit():

    assert len(read_precursor_dxf(_sheet(_chain_of_blocks(MAX_BLOCK_DEPTH))).slits) == 6
    assert_one_line_error(
        _sheet(_chain_of_blocks(MAX_BLOCK_DEPTH + 1)),
        rf"^blocks are nested more than {MAX_BLOCK_DEPTH} deep \(at INSERT #\w+ of block 'B1'",
    )


def test_a_block_that_inserts_itself():
    def loop(doc, msp):
        a, b = doc.blocks.new("A"), doc.blocks.new("B")
        a.add_line((0, 2), (0, 18))
        a.add_blockref("B", (1, 0))
        b.add_blockref("A", (1, 0))
        msp.add_blockref("A", (30, 0))

    assert_one_line_error(_sheet(loop), r"^block 'A' inserts itself \(A -> B -> A, at INSERT #")


def test_a_missing_block_and_a_huge_minsert():
    def missing(doc, msp):
        msp.add_blockref("NOPE", (0, 0))

    assert_one_line_error(
        _sheet(missing), r"^INSERT #\w+ inserts block 'NOPE', which the DXF does not"
    )

    def huge(doc, msp):
        doc.blocks.new("EMPTY")
        ref = msp.add_blockref("EMPTY", (0, 0))
        ref.dxf.row_count, ref.dxf.row_spacing = 100_000, 1.0
        ref.dxf.column_count, ref.dxf.column_spacing = 100_000, 1.0

    assert_one_line_error(
        _sheet(huge), r"^INSERT #\w+ makes 10,000,000,000 copies of block 'EMPTY'$"
    )


def test_blocks_that_multiply_beyond_the_entity_limit(monkeypatch):
    from kirigami_cli.io import dxf_entities

    monkeypatch.setattr(dxf_entities, "MAX_ENTITIES", 1000)

    def fan_out(doc, msp):  # 10 ** 4 copies of one line
        doc.blocks.new("F0").add_line((0, 2), (0, 18))
        for k in range(1, 5):
            block = doc.blocks.new(f"F{k}")
            for _ in range(10):
                block.add_blockref(f"F{k - 1}", (0, 0))
        msp.add_blockref("F4", (30, 0))

    assert_one_line_error(_sheet(fan_out), r"^the DXF has more than 1,000 entities, counting each")


# -- coordinates -----------------------------------------------------------------------


def test_huge_coordinates_are_refused_naming_entity_and_value():
    """1e12 once read as 'an open curve that is not straight'."""
    handles = []

    def far(doc, msp):
        handles.append(msp.add_line((1e12, 2), (1e12, 18)).dxf.handle)

    message = assert_one_line_error(
        _sheet(far), rf"^LINE #{handles[0]} has the coordinate 1e\+12 mm"
    )
    assert "1.5e+06 mm" in message
    text = _sheet(lambda doc, msp: msp.add_circle((20, 10), 1e300))
    assert_one_line_error(text, r"^CIRCLE #\w+ has the radius 1e\+300 mm, beyond the")
    inches = _sheet(lambda doc, msp: msp.add_line((1e6, 2), (1e6, 18)), units=1)
    assert_one_line_error(
        inches, r"has the coordinate 1e\+06 in \(2\.54e\+07 mm\).*not in in, give"
    )


@pytest.mark.parametrize("value", [math.inf, -math.inf, math.nan])
def test_non_finite_numbers_are_refused_naming_the_entity(value):
    """inf once went through numpy as RuntimeWarnings ('invalid value in divide')."""
    cases = {
        r"LINE #\w+ has a coordinate": lambda d, m: m.add_line((value, 2), (30, 18)),
        r"CIRCLE #\w+ has a radius": lambda d, m: m.add_circle((5, 5), value),
        r"LWPOLYLINE #\w+ has a bulge": lambda d, m: m.add_lwpolyline(
            [(1, 1, 0, 0, value), (3, 2)]
        ),
        r"LWPOLYLINE #\w+ has a coordinate": lambda d, m: m.add_lwpolyline([(1, 1), (value, 2)]),
    }
    for match, extra in cases.items():
        assert_one_line_error(_sheet(extra), f"^{match} that is not a finite number")


def test_a_bulge_that_overflows():
    text = _sheet(lambda doc, msp: msp.add_lwpolyline([(1, 1, 0, 0, 1e200), (3, 2)]))
    assert_one_line_error(text, r"^LWPOLYLINE #\w+ has values too large to draw")


# -- units -----------------------------------------------------------------------------


def test_ezdxf_default_metres_are_reported_and_warned_about():
    """ezdxf.new() stamps $INSUNITS 6: a script's 40 mm sheet silently became 40 m."""
    sheet = read_dxf_sheet(_sheet(units=None))
    assert sheet.precursor.size == pytest.approx((40000.0, 20000.0))
    assert sheet.units.as_dict() == {
        "insunits": 6,
        "name": "m",
        "mm_per_unit": 1000.0,
        "unset": False,
        "given": None,
    }
    assert sheet.units.describe() == "m ($INSUNITS 6)"
    (warning,) = sheet.warnings
    assert warning.startswith("the sheet is 40000 x 20000 mm, longer than 2000 mm: read in m")
    assert "in mm it would be 40 x 20 mm" in warning and "--dxf-units (mm, cm," in warning


def test_units_given_replace_insunits():
    sheet = read_dxf_sheet(_sheet(units=None), units="mm")
    assert sheet.precursor.size == pytest.approx((40.0, 20.0))
    assert sheet.warnings == ()
    assert (sheet.units.insunits, sheet.units.name, sheet.units.given) == (6, "mm", "mm")
    assert sheet.units.describe() == "mm (given instead of the file's $INSUNITS 6 (m))"
    inches = read_dxf_sheet(_sheet(), units="IN")
    assert inches.precursor.size == pytest.approx((40 * 25.4, 20 * 25.4))
    assert read_dxf_sheet(_sheet(units=None), units="cm").precursor.size == pytest.approx(
        (400, 200)
    )


def test_unknown_units_name_the_known_ones():
    assert_one_line_error(
        _sheet(),
        r"^units: unknown DXF units 'furlong' \(known: mm, cm, .*, in, ft",
        units="furlong",
    )


def test_unset_units_are_taken_as_mm():
    sheet = read_dxf_sheet(_sheet(units=0))
    assert sheet.units.unset and sheet.units.name == "mm" and sheet.warnings == ()
    assert sheet.units.describe() == "mm ($INSUNITS 0: no units, taken as mm)"
    assert sheet.precursor.size == pytest.approx((40.0, 20.0))


def test_an_unknown_insunits_code_is_taken_as_mm_with_a_warning():
    sheet = read_dxf_sheet(_sheet(units=99))
    assert sheet.precursor.size == pytest.approx((40.0, 20.0))
    assert sheet.warnings == (
        "$INSUNITS 99 is not a unit code: the DXF was read in mm; if it is not, give "
        "--dxf-units (mm, cm, dm, m, um, in, ft, yd, mil)",
    )


def test_a_tiny_sheet_is_warned_about():
    def tiny(doc, msp):
        for e in list(msp):
            msp.delete_entity(e)
        msp.add_lwpolyline([(0, 0), (0.04, 0), (0.04, 0.02), (0, 0.02)], close=True)
        for k in range(5):
            msp.add_line((0.01 + 0.004 * k, 0.002), (0.01 + 0.004 * k, 0.018))

    (warning,) = read_dxf_sheet(_sheet(tiny, units=4)).warnings
    assert warning.startswith("the sheet is 0.04 x 0.02 mm, shorter than 2 mm: read in mm")


def test_a_dxf_source_carries_units_and_warnings_into_the_prediction(tmp_path):
    from kirigami_cli.app.predict_run import PredictionRun
    from kirigami_cli.app.sources import load_source

    path = tmp_path / "sheet.dxf"
    path.write_text(_sheet(units=None), encoding="utf-8")
    metres = load_source(path)
    assert metres.units.name == "m" and len(metres.warnings) == 1
    source = load_source(path, dxf_units="mm")
    assert source.units.given == "mm" and source.warnings == ()
    prediction = forward.predict(source.precursor, 0.2, **forward.PAPER_SHEET)
    run = PredictionRun(metres, "energy", (prediction,))
    assert run.warnings == metres.warnings
    assert run.report()["dxf_units"]["insunits"] == 6
    assert "\n  read the DXF in m ($INSUNITS 6)" in run.summary()
    run = PredictionRun(source, "energy", (prediction,))
    assert run.report()["dxf_units"]["given"] == "mm" and run.warnings == ()
