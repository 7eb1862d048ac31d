"""PNG preview of a cut layout (for humans, not for the laser).

Rendered by :func:`kirigami_cli.io.export.png.figure_png`: identical layouts give
identical bytes with the same matplotlib version.
"""

from __future__ import annotations

from kirigami_cli.geometry.layout import NOTES_COLOR, CutLayout
from kirigami_cli.io.export.png import check_dpi, figure_png

#: Figure width (inches); the height follows the layout's aspect ratio within limits.
_FIG_WIDTH = 8.0
_FIG_HEIGHT_RANGE = (3.0, 10.0)


def preview_png(layout: CutLayout, *, title: str | None = None, dpi: int = 150) -> bytes:
    """Render a layout as a PNG image.

    Each operation is drawn in its own colour (paths closed where the layout says
    so), labels as black text, equal axis scaling, axes in mm, with a legend of
    the operations.

    Parameters
    ----------
    layout : CutLayout
    title : str, optional
        Figure title.
    dpi : int
        Resolution, 10..MAX_DPI.

    Returns
    -------
    bytes
        PNG file contents.

    Raises
    ------
    InputError
        If ``dpi`` is out of range (field ``dpi``).
    """
    check_dpi(dpi)
    from matplotlib.collections import LineCollection

    x0, y0, x1, y1 = layout.extent
    w, h = max(x1 - x0, 1e-3), max(y1 - y0, 1e-3)
    pad = 0.03 * max(w, h)
    lo, hi = _FIG_HEIGHT_RANGE
    fig_h = min(max(_FIG_WIDTH * h / w + 1.0, lo), hi)

    def draw(fig):
        ax = fig.add_subplot()
        for op in layout.operations:
            segments = [
                list(map(tuple, path.points)) + ([tuple(path.points[0])] if path.closed else [])
                for path in op.paths
            ]
            color = tuple(c / 255.0 for c in op.rgb)
            lines = LineCollection(segments, colors=[color], linewidths=0.8, label=op.name)
            ax.add_collection(lines)
        for label in layout.labels:
            ax.text(
                label.position[0],
                label.position[1],
                label.text,
                color=tuple(c / 255.0 for c in NOTES_COLOR[0]),
                fontsize=8,
                ha="left",
                va="baseline",
            )
        ax.set_xlim(x0 - pad, x1 + pad)
        ax.set_ylim(y0 - pad, y1 + pad)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        if title is not None:
            ax.set_title(str(title))
        # beside the drawing, not over it: a tall sheet fills its axes to the corners
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, framealpha=0.8)
        ax.grid(True, linewidth=0.3, alpha=0.5)

    return figure_png(draw, (_FIG_WIDTH, fig_h), dpi)
