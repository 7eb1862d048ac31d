"""Byte-stable PNG rendering shared by every picture the package draws.

A private :class:`~matplotlib.figure.Figure` on the Agg canvas (no pyplot, no
global figure state) under matplotlib's default style, so user rc settings do
not leak in; the PNG carries no "Software" chunk and no timestamp, so the same
drawing gives the same bytes with the same matplotlib version.
"""

from __future__ import annotations

import io
from collections.abc import Callable

from kirigami_cli.limits import MAX_DPI, MIN_DPI
from kirigami_cli.validation import check_integer

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def check_dpi(dpi) -> int:
    """Validate a resolution from a caller: an integer in MIN_DPI..MAX_DPI (10..1200).

    Raises
    ------
    InputError
        With field ``dpi``.
    """
    return check_integer(dpi, "dpi", lo=MIN_DPI, hi=MAX_DPI)


def figure_png(draw: Callable, figsize: tuple[float, float], dpi: int) -> bytes:
    """Draw on a fresh figure and return it as PNG bytes.

    Parameters
    ----------
    draw : callable
        ``draw(fig)`` adds the axes and artists to the
        :class:`~matplotlib.figure.Figure` it is given.
    figsize : (float, float)
        Inches.
    dpi : int
        Checked with :func:`check_dpi`.

    Returns
    -------
    bytes
        PNG file contents.
    """
    dpi = check_dpi(dpi)
    # matplotlib is imported here so the CLI starts fast when no picture is asked for.
    import matplotlib.style
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    with matplotlib.style.context("default"):
        fig = Figure(figsize=figsize, dpi=dpi)
        FigureCanvasAgg(fig)
        draw(fig)
        fig.tight_layout()
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    data = buf.getvalue()
    if not data.startswith(_PNG_SIGNATURE):
        raise RuntimeError("internal error: matplotlib did not produce a PNG")
    return data
