"""Optimize's first step: the slit grid slid along X to its closest offset.

The slit grid is laid centred on the sheet; on a sheet whose two ends differ (a
round end and a point) that leaves the round end solid for up to a pitch more
than it needs. Sliding the grid over one pitch and keeping the offset of lowest
surface distance gives that solid length back where the target rises.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from kirigami_cli.design.verify import Verification
    from kirigami_cli.geometry.precursor import Precursor

#: ``attempt(outline, slit_x, eps, begin) -> (precursor, eps, verification)``, or
#: None where the layout cannot be laid or solved.
Attempt = Callable[..., "tuple[Precursor, float, Verification] | None"]


def slide_grid(
    attempt: Attempt,
    outline: np.ndarray,
    strain: float,
    start: Precursor,
    start_check: Verification,
    offsets: int,
) -> tuple[Precursor, Verification]:
    """The sheet of lowest surface distance among its grid's offsets.

    Parameters
    ----------
    attempt : callable
        Lays and solves one layout (see :data:`Attempt`); each offset is solved
        from ``start_check``'s equilibrium.
    outline : ndarray, shape (n, 2)
        The sheet's outline (mm), kept at every offset.
    strain : float
        The strain every offset is solved at.
    start, start_check : Precursor, Verification
        The sheet with its grid centred, and its prediction.
    offsets : int
        Offsets tried, evenly over one pitch, the centred one (the start) included.

    Returns
    -------
    (Precursor, Verification)
        The closest sheet (the start where no offset is closer) and its prediction.
        An offset already no closer at the place where the best so far, or an
        offset measured before, had its largest distance is turned down by a lower
        bound (:meth:`Verification.closer_than`) without its own surface distance.
    """
    grid = np.array([s.x for s in start.slits])
    slid, slid_check = start, start_check
    # where each offset measured had its largest distance: a neighbouring offset
    # is likely as far there, which a bound says without its surface distance
    worst_places = [start_check.error.surface_max_at]
    for offset in np.linspace(-0.5, 0.5, offsets) * start.pitch:
        if offset == 0.0:
            continue
        got = attempt(outline, grid + offset, strain, start_check.prediction)
        if got is None:
            continue
        if got[2].closer_than(slid_check, worst_places[::-1]):
            slid, _, slid_check = got
        if got[2].measured:
            worst_places.append(got[2].error.surface_max_at)
    return slid, slid_check
