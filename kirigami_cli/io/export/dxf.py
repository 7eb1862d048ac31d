"""DXF R2000 writer for laser cutters.

What the file contains
----------------------
* DXF R2000 (AC1015), the oldest version that stores drawing units:
  ``$INSUNITS = 4`` (mm), ``$MEASUREMENT = 1`` (metric), ``$LUNITS = 2``
  (decimal), 1:1 scale in precursor coordinates (mm).
* One layer per operation with its ACI colour (CUT_INNER 5 blue, REFERENCE 3
  green, CUT_OUTER 1 red) plus NOTES (ACI 7) for labels. Every entity also
  carries its layer's ACI colour explicitly (not BYLAYER), for laser software
  that maps entity colours to operations. No true colour: DXF R2000 has no
  group code 420, and ACI 1/3/5 are already pure red/green/blue.
* Closed paths are closed LWPOLYLINEs, open 2-point paths (centre-line slits)
  are LINEs, other open paths open LWPOLYLINEs; no SPLINE, no bulges.
* Entities are written in the layout's cutting order (slits before the outline,
  as some machines cut in file order); labels are TEXT entities written last.
* The returned string is pure ASCII: non-ASCII label characters are written as
  DXF ``\\U+hhhh`` escapes (characters outside the Basic Multilingual Plane,
  which DXF cannot express, as "?"), so any ASCII-compatible file encoding works.

Byte-stable output
------------------
ezdxf stamps every document with random GUIDs ($FINGERPRINTGUID,
$VERSIONGUID) and the current time ($TDCREATE, $TDUPDATE, and the ezdxf
"created/written by" marker), and re-stamps them inside ``Drawing.write``, so
setting the header variables beforehand is not enough. The document is
therefore built and written with ezdxf's documented
``options.write_fixed_meta_data_for_testing`` switched on (temporarily, under
a lock, restored afterwards): GUIDs become ``{00000000-...}`` and all dates
2000-01-01. Entity handles are allocated sequentially in a fresh document, so
they are identical for identical input.
"""

from __future__ import annotations

import contextlib
import io
import threading
from collections.abc import Iterator

import ezdxf
from ezdxf import units

from kirigami_cli.geometry.layout import NOTES, NOTES_COLOR, CutLayout, CutPath

_OPTIONS_LOCK = threading.Lock()

#: Display precision written to $LUPREC (digits after the decimal point).
_LUPREC = 4


@contextlib.contextmanager
def _fixed_metadata() -> Iterator[None]:
    """Make ezdxf write constant GUIDs and timestamps while the block runs."""
    with _OPTIONS_LOCK:
        previous = ezdxf.options.write_fixed_meta_data_for_testing
        ezdxf.options.write_fixed_meta_data_for_testing = True
        try:
            yield
        finally:
            ezdxf.options.write_fixed_meta_data_for_testing = previous


def _add_path(msp, path: CutPath, layer: str, aci: int) -> None:
    attribs = {"layer": layer, "color": aci}
    pts = path.points.tolist()  # Python floats; ~10x faster than a loop over rows
    if not path.closed and len(pts) == 2:
        msp.add_line(pts[0], pts[1], dxfattribs=attribs)
    else:
        msp.add_lwpolyline(pts, format="xy", close=path.closed, dxfattribs=attribs)


def _build(layout: CutLayout):
    doc = ezdxf.new("R2000", setup=False, units=units.MM)
    doc.units = units.MM
    doc.header["$INSUNITS"] = units.MM
    doc.header["$MEASUREMENT"] = 1
    doc.header["$LUNITS"] = 2
    doc.header["$LUPREC"] = _LUPREC

    for op in layout.operations:
        doc.layers.add(op.name, color=op.aci)
    if layout.labels:
        doc.layers.add(NOTES, color=NOTES_COLOR[1])

    msp = doc.modelspace()
    for op in layout.operations:
        for path in op.paths:
            _add_path(msp, path, op.name, op.aci)
    for label in layout.labels:
        text = msp.add_text(
            label.text,
            height=label.height,
            dxfattribs={"layer": NOTES, "color": NOTES_COLOR[1]},
        )
        text.set_placement((float(label.position[0]), float(label.position[1])))

    x0, y0, x1, y1 = layout.extent
    msp.dxf.extmin = (x0, y0, 0.0)
    msp.dxf.extmax = (x1, y1, 0.0)
    doc.header["$EXTMIN"] = (x0, y0, 0.0)
    doc.header["$EXTMAX"] = (x1, y1, 0.0)
    doc.header["$LIMMIN"] = (x0, y0)
    doc.header["$LIMMAX"] = (x1, y1)
    msp.dxf.limmin = (x0, y0)
    msp.dxf.limmax = (x1, y1)
    height = max(y1 - y0, (x1 - x0) * 0.75, 1.0) * 1.1
    doc.set_modelspace_vport(height, center=(0.5 * (x0 + x1), 0.5 * (y0 + y1)))
    return doc


def dxf_string(layout: CutLayout) -> str:
    """Render a layout as DXF R2000 text.

    Parameters
    ----------
    layout : CutLayout

    Returns
    -------
    str
        The complete DXF file (ASCII, ``\\n`` line ends); byte-identical for
        identical layouts.

    Raises
    ------
    RuntimeError
        If ezdxf's audit finds errors or applies fixes (a bug in this writer).
    """
    with _fixed_metadata():
        doc = _build(layout)
        auditor = doc.audit()
        if auditor.has_errors or auditor.has_fixes:
            details = "; ".join(str(e.message) for e in [*auditor.errors, *auditor.fixes])
            raise RuntimeError(f"internal error: ezdxf audit of the DXF output failed: {details}")
        stream = io.StringIO()
        doc.write(stream)
    return _ascii(stream.getvalue())


def _ascii(text: str) -> str:
    """Replace non-ASCII characters by DXF ``\\U+hhhh`` escapes (outside the BMP: "?")."""
    if text.isascii():
        return text
    return "".join(
        c if ord(c) < 0x80 else (f"\\U+{ord(c):04X}" if ord(c) <= 0xFFFF else "?") for c in text
    )
