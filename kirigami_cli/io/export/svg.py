"""SVG writer for laser cutters.

Coordinate mapping
------------------
``width``/``height`` are given in mm (``"123.456mm"``) and the viewBox is
``0 0 width height`` in the same numbers, so 1 user unit = 1 mm. The viewBox
covers the layout's :attr:`~kirigami_cli.geometry.layout.CutLayout.extent` (cut paths
plus estimated label boxes) plus ``margin`` (default 1 mm) on every side. A
layout point (x, y) in mm is drawn at::

    u = x - (x_min - margin)
    v = (y_max + margin) - y

i.e. translated to the viewBox origin and with Y flipped (SVG's y axis points
down), so the drawing is not mirrored. Coordinates are written with at most
:data:`~kirigami_cli.tolerances.OUTPUT_DECIMALS` decimals.

Content
-------
One ``<g>`` per operation, ``id`` = operation name, in cutting order (inner cuts
first, outline last). Closed paths are ``<polygon>``, open 2-point paths
``<line>``, other open paths ``<polyline>``. Every cut element carries
``fill="none"``, its operation's pure RGB ``stroke`` and the hairline
``stroke-width`` explicitly (laser software does not always inherit group
styles). Labels go to a last group ``id="NOTES"`` as ``<text>`` filled black
with no stroke, in a monospace font: laser software imports them as a separate
black (engrave/ignore) layer, never as a cut. No random ids; output is
byte-identical for identical input.
"""

from __future__ import annotations

import io

import svgwrite

from kirigami_cli.defaults import STROKE_WIDTH, SVG_MARGIN
from kirigami_cli.geometry.layout import NOTES, NOTES_COLOR, CutLayout, CutPath
from kirigami_cli.tolerances import OUTPUT_DECIMALS
from kirigami_cli.validation import check_number


def _num(value: float) -> str:
    """Shortest fixed-point text of a value rounded to OUTPUT_DECIMALS; never ``-0``."""
    text = f"{round(float(value), OUTPUT_DECIMALS) + 0.0:.{OUTPUT_DECIMALS}f}"
    text = text.rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def svg_string(
    layout: CutLayout, *, stroke_width: float = STROKE_WIDTH, margin: float = SVG_MARGIN
) -> str:
    """Render a layout as an SVG document.

    Parameters
    ----------
    layout : CutLayout
    stroke_width : float
        Stroke width of the cut lines in mm (hairline, default 0.01 mm); purely a
        display / operation-selection attribute, independent of the kerf.
    margin : float
        Blank border around the layout extent (mm, >= 0).

    Returns
    -------
    str
        The complete SVG file, ending in a newline.

    Raises
    ------
    InputError
        If ``stroke_width`` is not finite and > 0 (field ``stroke_width``) or
        ``margin`` is not finite and >= 0 (field ``margin``).
    """
    stroke_width = check_number(stroke_width, "stroke_width")
    margin = check_number(margin, "margin", positive=False, lo=0.0)
    x0, y0, x1, y1 = layout.extent
    ox, oy = x0 - margin, y1 + margin
    width = round(x1 - x0 + 2.0 * margin, OUTPUT_DECIMALS)
    height = round(y1 - y0 + 2.0 * margin, OUTPUT_DECIMALS)

    def uv(x: float, y: float) -> tuple[str, str]:
        return _num(x - ox), _num(oy - y)

    dwg = svgwrite.Drawing(
        size=(f"{_num(width)}mm", f"{_num(height)}mm"),
        viewBox=f"0 0 {_num(width)} {_num(height)}",
        profile="full",
        debug=False,
    )
    sw = _num(stroke_width)

    def element(path: CutPath, stroke: str):
        style = {"fill": "none", "stroke": stroke, "stroke_width": sw}
        coords = [uv(x, y) for x, y in path.points]
        if path.closed:
            return dwg.polygon(points=coords, **style)
        if len(coords) == 2:
            (u1, v1), (u2, v2) = coords
            return dwg.line(start=(u1, v1), end=(u2, v2), **style)
        return dwg.polyline(points=coords, **style)

    for op in layout.operations:
        stroke = _hex(op.rgb)
        group = dwg.g(id=op.name, fill="none", stroke=stroke, stroke_width=sw)
        for path in op.paths:
            group.add(element(path, stroke))
        dwg.add(group)
    if layout.labels:
        notes = dwg.g(id=NOTES, fill=_hex(NOTES_COLOR[0]), stroke="none")
        for label in layout.labels:
            u, v = uv(*label.position)
            notes.add(
                dwg.text(
                    label.text,
                    x=[u],
                    y=[v],
                    font_size=_num(label.height),
                    font_family="monospace",
                    fill=_hex(NOTES_COLOR[0]),
                    stroke="none",
                )
            )
        dwg.add(notes)

    stream = io.StringIO()
    dwg.write(stream, pretty=True, indent=1)
    text = stream.getvalue()
    return text if text.endswith("\n") else text + "\n"
