"""The flat precursor: closed outline and straight parallel slits, as shapely geometry.

Coordinates are precursor coordinates in mm: X is the stretch axis, slits run
along Y. The outline is the mapped boundary curve Gamma^P, closed by mirroring.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import shapely
from shapely.geometry import LineString, Polygon

from kirigami_cli.errors import DesignError, InputError
from kirigami_cli.geometry.outline import ccw_ring
from kirigami_cli.limits import MAX_SLITS
from kirigami_cli.tolerances import GEOM_TOL, KERF_MITRE_LIMIT


@dataclass(frozen=True)
class Slit:
    """One straight cut along Y.

    Attributes
    ----------
    index : int
        Position in the slit sequence, 0 at the smallest X.
    x : float
        X of the slit's centre line (mm).
    y_start, y_end : float
        Y of its two ends, ``y_start < y_end`` (mm).
    unit : int
        The stacked unit whose slit family it belongs to (0 with one family).
    """

    index: int
    x: float
    y_start: float
    y_end: float
    unit: int = 0

    @property
    def length(self) -> float:
        """Length of the cut centre line (mm)."""
        return self.y_end - self.y_start


@dataclass(frozen=True)
class Ribbon:
    """One discrete ribbon: the strip of material between two neighbouring slits.

    Attributes
    ----------
    index : int
        0 at the smallest X.
    x : float
        X of the ribbon's centre line (mm).
    y_start, y_end : float
        Where the centre line meets the inner edge of the boundary ribbon (mm).
    width : float
        Ribbon width along X (mm): slit pitch minus cut width.
    unit : int
        The stacked unit it belongs to (0 with one slit family).
    """

    index: int
    x: float
    y_start: float
    y_end: float
    width: float
    unit: int = 0

    @property
    def length(self) -> float:
        """Free length of the ribbon between its two attachments (mm)."""
        return self.y_end - self.y_start


@dataclass(frozen=True)
class Precursor:
    """A laser-cuttable flat kirigami sheet.

    Attributes
    ----------
    outline : ndarray, shape (n, 2)
        Closed outer boundary, counter-clockwise, first point not repeated (mm).
    slits : tuple of Slit
        Cuts sorted by X (then Y).
    ribbon_width, cut_width, boundary_width : float
        Sheet parameters (mm) the slits were laid out with.
    stacked_units : tuple of ndarray, shape (k, 2)
        Outlines of units stacked along Y, each with its own slit family
        (``Slit.unit``) and its own boundary band; empty for one slit family
        across the whole sheet.
    """

    outline: np.ndarray = field(repr=False)
    slits: tuple[Slit, ...]
    ribbon_width: float
    cut_width: float
    boundary_width: float
    stacked_units: tuple[np.ndarray, ...] = field(default=(), repr=False)

    @property
    def stacked(self) -> bool:
        """Whether the sheet has units stacked along Y (several slit families)."""
        return len(self.stacked_units) > 0

    @property
    def polygon(self) -> Polygon:
        """The outline as a shapely Polygon (no holes)."""
        return Polygon(self.outline)

    @property
    def pitch(self) -> float:
        """Distance between neighbouring slit centre lines (mm)."""
        return self.ribbon_width + self.cut_width

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the outline (mm)."""
        lo = self.outline.min(axis=0)
        hi = self.outline.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    @property
    def size(self) -> tuple[float, float]:
        """(width along X, height along Y) of the sheet (mm)."""
        x0, y0, x1, y1 = self.bounds
        return x1 - x0, y1 - y0

    @property
    def cap_lengths(self) -> tuple[float, float]:
        """Length along X of the solid ends beyond the outermost slits' cuts, at the
        low-X end and the high-X end (mm); (0, 0) without slits."""
        if not self.slits:
            return 0.0, 0.0
        x_min, _, x_max, _ = self.bounds
        xs = [s.x for s in self.slits]
        half_cut = 0.5 * self.cut_width
        return min(xs) - half_cut - x_min, x_max - max(xs) - half_cut

    @cached_property
    def ribbons(self) -> tuple[Ribbon, ...]:
        """The discrete ribbons between consecutive slits (of one unit, unit by
        unit, where units are stacked), attached where their centre line meets
        the inner edge of the boundary band (the unit's own band). Computed once
        per sheet (a frozen dataclass: the fields it comes from never change)."""
        families = (
            [(0, self.polygon, self.slits)]
            if not self.stacked
            else [
                (k, Polygon(unit), tuple(s for s in self.slits if s.unit == k))
                for k, unit in enumerate(self.stacked_units)
            ]
        )
        out: list[Ribbon] = []
        for unit, region, slits in families:
            inner = inner_region(region, self.boundary_width)
            xs = np.array([s.x for s in slits])
            mids = 0.5 * (xs[:-1] + xs[1:])
            spans = vertical_spans(inner, mids) if mids.size else []
            for a, b, x, span in zip(slits[:-1], slits[1:], mids, spans, strict=True):
                if span is None:
                    continue
                width = b.x - a.x - self.cut_width
                out.append(Ribbon(len(out), float(x), span[0], span[1], width, unit))
        return tuple(out)

    def moved(self, dx: float, dy: float) -> Precursor:
        """The same sheet moved by ``(dx, dy)`` (mm)."""
        slits = tuple(
            Slit(s.index, s.x + dx, s.y_start + dy, s.y_end + dy, s.unit) for s in self.slits
        )
        units = tuple(u + [dx, dy] for u in self.stacked_units)
        return replace(self, outline=self.outline + [dx, dy], slits=slits, stacked_units=units)

    def inset(self, distance: float) -> Precursor:
        """The outline moved ``distance`` (mm) inwards, mitre-joined as the laser
        layout offsets it (from a kerf-compensated path back to the part's edge);
        the slits stay."""
        part = self.polygon.buffer(-distance, join_style="mitre", mitre_limit=KERF_MITRE_LIMIT)
        return replace(self, outline=ccw_ring(part))

    def cropped(self, x0: float, x1: float) -> Precursor | None:
        """The sheet cut back to ``x0 <= x <= x1`` (mm), or None if that is not one
        piece; the slits stay."""
        _, y0, _, y1 = self.bounds
        cut = self.polygon.intersection(shapely.box(x0, y0 - 1.0, x1, y1 + 1.0))
        if cut.geom_type != "Polygon" or cut.is_empty:
            return None
        return replace(self, outline=ccw_ring(cut))

    @property
    def total_cut_length(self) -> float:
        """Outline perimeter plus all slit lengths (mm): what the laser travels while cutting."""
        return float(self.polygon.exterior.length + sum(s.length for s in self.slits))


def slit_grid(inner: Polygon, ribbon_width: float, cut_width: float) -> np.ndarray:
    """X of the slits at a constant pitch, centred on ``inner``'s X-extent (mm).

    At least one ribbon width of material is left between the inner edge and the
    first / last slit, so the end ribbons are as wide as the others.

    Raises
    ------
    DesignError
        If not even one slit fits.
    InputError
        If more than :data:`MAX_SLITS` would.
    """
    x_lo, _, x_hi, _ = inner.bounds
    pitch = ribbon_width + cut_width
    usable = (x_hi - x_lo) - 2.0 * ribbon_width - cut_width
    if usable < 0:
        raise DesignError(
            f"the sheet is too short along X ({x_hi - x_lo:.3g} mm inside the boundary "
            f"ribbon) for ribbons {ribbon_width:g} mm wide"
        )
    n_slits = int(math.floor(usable / pitch + 1e-9)) + 1
    if n_slits > MAX_SLITS:
        raise InputError(
            f"the layout needs {n_slits} slits (limit {MAX_SLITS}); use wider ribbons",
            field="sheet.ribbon_width",
        )
    centre = 0.5 * (x_lo + x_hi)
    return centre + (np.arange(n_slits) - 0.5 * (n_slits - 1)) * pitch


#: Ribbon widths a graded end chooses from, evenly from the constant pitch's down
#: to ``end_ribbon_width`` (:func:`build_precursor`).
GRADE_STEPS = 11


def _graded_end(
    inner: Polygon, x_from: float, direction: float, share: float, *, widths, cut
) -> list[tuple[float, tuple[float, float]]]:
    """Slits beyond ``x_from`` towards the end ``direction`` (+1: high X), each
    with its span: see ``end_ribbon_width`` in :func:`build_precursor`. ``share``:
    the shortest slit in ribbon widths; ``widths``: (widest, narrowest) ribbon."""
    x_lo, _, x_hi, _ = inner.bounds
    candidates = np.linspace(widths[0], widths[1], GRADE_STEPS)
    out: list[tuple[float, tuple[float, float]]] = []
    x = x_from
    while len(out) < MAX_SLITS:
        xs = x + direction * (candidates + cut)
        room = x_hi - xs if direction > 0 else xs - x_lo
        step = None
        for w, xc, left, span in zip(candidates, xs, room, vertical_spans(inner, xs), strict=True):
            if span is not None and span[1] - span[0] >= share * w and left >= w + 0.5 * cut:
                step = (float(xc), span, w)
                break
        if step is None:
            return out
        out.append(step[:2])
        x = step[0]
        # a ribbon never widens again towards the end
        candidates = candidates[candidates <= step[2]]
    return out


def inner_region(outline: Polygon, boundary_width: float) -> Polygon:
    """Region of the sheet farther than ``boundary_width`` from the outline.

    The inset is remembered for the last few outlines (shapely geometries are
    immutable): a sheet's layout and its ribbons ask for the same one, and an
    optimizer lays several slit grids into one outline.
    """
    if outline.interiors:
        return _inset(outline, boundary_width)
    ring = np.asarray(outline.exterior.coords, dtype=float)
    return _inset_ring(ring.tobytes(), ring.shape, float(boundary_width))


@functools.lru_cache(maxsize=16)
def _inset_ring(ring: bytes, shape: tuple[int, int], boundary_width: float) -> Polygon:
    """:func:`_inset` of the polygon whose exterior ring has these bytes."""
    return _inset(Polygon(np.frombuffer(ring).reshape(shape)), boundary_width)


def _inset(outline: Polygon, boundary_width: float) -> Polygon:
    inner = outline.buffer(-boundary_width, join_style="mitre", mitre_limit=10.0)
    if inner.is_empty:
        raise DesignError(
            f"boundary ribbon of width {boundary_width:g} mm leaves no room for ribbons "
            "inside the outline"
        )
    if inner.geom_type == "MultiPolygon":
        # A thin neck pinches the inset region apart; keep the largest piece so the
        # slits stay one connected family (the neck becomes solid boundary ribbon).
        inner = max(inner.geoms, key=lambda g: g.area)
    return inner


def vertical_span(region: Polygon, x: float) -> tuple[float, float] | None:
    """(y_min, y_max) where the line X = x crosses ``region``, or None if it misses."""
    return vertical_spans(region, np.array([x], dtype=float))[0]


def vertical_spans(region: Polygon, xs: np.ndarray) -> list[tuple[float, float] | None]:
    """:func:`vertical_span` at each of ``xs``, shape (n,) (mm).

    Where the line crosses the region in several pieces (a re-entrant outline),
    the longest (of equally long ones, the lowest). The crossings of all lines
    with the region's rings are found at once (each edge counted half-open in X,
    so a line through a vertex crosses once per side it passes); a line through a
    vertex exactly, where touching and crossing differ, is left to shapely's
    intersection instead.
    """
    rings = [np.asarray(region.exterior.coords)] + [np.asarray(r.coords) for r in region.interiors]
    a = np.vstack([r[:-1] for r in rings])
    b = np.vstack([r[1:] for r in rings])
    xs = np.asarray(xs, dtype=float)
    # (line, edge): the edge runs across the line, its low-X end included
    lo_x, hi_x = np.minimum(a[:, 0], b[:, 0]), np.maximum(a[:, 0], b[:, 0])
    across = (lo_x[None, :] <= xs[:, None]) & (xs[:, None] < hi_x[None, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (xs[:, None] - a[None, :, 0]) / (b[:, 0] - a[:, 0])[None, :]
    y_cross = a[None, :, 1] + t * (b[:, 1] - a[:, 1])[None, :]
    at_vertex = np.isin(xs, a[:, 0])
    out: list[tuple[float, float] | None] = []
    for i, x in enumerate(xs):
        if at_vertex[i]:
            out.append(_vertical_span_exact(region, float(x)))
            continue
        ys = np.sort(y_cross[i, across[i]])
        if ys.size < 2:
            out.append(None)
            continue
        lengths = ys[1::2] - ys[0::2]
        # the longest, ties (a sheet symmetric about the X axis) to the lowest
        k = int(np.flatnonzero(lengths >= lengths.max() - GEOM_TOL)[0])
        out.append(None if lengths[k] <= GEOM_TOL else (float(ys[2 * k]), float(ys[2 * k + 1])))
    return out


def _vertical_span_exact(region: Polygon, x: float) -> tuple[float, float] | None:
    """:func:`vertical_span` by shapely's intersection with the line."""
    y0, y1 = region.bounds[1] - 1.0, region.bounds[3] + 1.0
    cut = region.intersection(LineString([(x, y0), (x, y1)]))
    if cut.is_empty or cut.length <= GEOM_TOL:
        return None
    if cut.geom_type != "LineString":
        # Several pieces: a re-entrant outline. Use the longest piece, ties to the
        # lowest, as the batched search does.
        pieces = [g for g in getattr(cut, "geoms", [cut]) if g.geom_type == "LineString"]
        if not pieces:
            return None
        longest = max(g.length for g in pieces)
        cut = min((g for g in pieces if g.length >= longest - GEOM_TOL), key=lambda g: g.bounds[1])
    ys = np.asarray(cut.coords)[:, 1]
    return float(ys.min()), float(ys.max())


def build_precursor(
    outline: np.ndarray,
    ribbon_width: float,
    cut_width: float,
    boundary_width: float,
    min_slit_length: float | None = None,
    slit_x: np.ndarray | None = None,
    end_ribbon_width: float | None = None,
) -> Precursor:
    """Lay straight parallel slits along Y into a closed outline.

    Slits sit at a constant pitch ``ribbon_width + cut_width``, centred on the
    X-extent of the inner region (outline inset by ``boundary_width``), and end
    where they meet that inner region, so every slit end lies exactly
    ``boundary_width`` from the outline.

    Parameters
    ----------
    outline : ndarray, shape (n, 2)
        Closed outline in mm, first point not repeated.
    ribbon_width, cut_width, boundary_width : float
        mm, all > 0.
    min_slit_length : float, optional
        Slits shorter than this are dropped (default: ``ribbon_width``): a cut
        shorter than the ribbon is wide produces no ribbon that can buckle.
    slit_x : ndarray, optional
        Put the slits at these X (mm) instead of laying them out; every one that
        crosses the inner region is kept, whatever its length. Refinement uses it
        so that reshaping the outline never adds or drops a ribbon.
    end_ribbon_width : float, optional
        Narrowest ribbon of a graded end (mm, ``0 < end_ribbon_width <=
        ribbon_width``). Beyond the outermost slits of the constant pitch, more
        slits are laid towards each end, each ribbon the widest of
        :data:`GRADE_STEPS` widths from the last one's down to this one whose slit
        is still ``min_slit_length`` scaled by that width's share of
        ``ribbon_width`` long (4 of its own widths by default) and leaves one of
        its widths of material before the inner region's end: the solid ends
        shorten where the outline narrows. None (default): a constant pitch.

    Returns
    -------
    Precursor

    Raises
    ------
    DesignError
        If the outline is invalid or no slit fits.
    """
    outline = np.asarray(outline, dtype=float)
    polygon = Polygon(outline)
    if not polygon.is_valid:
        reason = shapely.is_valid_reason(polygon)
        raise DesignError(f"the precursor outline is not a simple closed curve ({reason})")
    if polygon.exterior.is_ccw is False:
        outline = outline[::-1].copy()
        polygon = Polygon(outline)
    if min_slit_length is None:
        min_slit_length = ribbon_width
    inner = inner_region(polygon, boundary_width)
    xs = slit_grid(inner, ribbon_width, cut_width)
    if slit_x is not None:
        xs, min_slit_length = np.asarray(slit_x, float), GEOM_TOL
    kept: list[tuple[float, tuple[float, float]]] = []
    too_short = 0
    for x, span in zip(xs, vertical_spans(inner, xs), strict=True):
        if span is None:
            continue
        if span[1] - span[0] < min_slit_length:
            too_short += 1
            continue
        kept.append((float(x), span))
    if end_ribbon_width is not None and slit_x is None and kept:
        if not 0.0 < end_ribbon_width <= ribbon_width:
            raise ValueError(
                f"end_ribbon_width must be in (0, ribbon_width] (got {end_ribbon_width!r})"
            )
        share = min_slit_length / ribbon_width
        grade = functools.partial(
            _graded_end, inner, widths=(ribbon_width, end_ribbon_width), cut=cut_width
        )
        kept = grade(kept[0][0], -1.0, share)[::-1] + kept + grade(kept[-1][0], 1.0, share)
    slits = [Slit(k, x, span[0], span[1]) for k, (x, span) in enumerate(kept)]
    if len(slits) < 2:
        if too_short:
            # wide ribbons: their slits must be long too (4 widths by default)
            raise DesignError(
                f"fewer than two slits fit inside the outline: {too_short} of the "
                f"{too_short + len(slits)} the pitch lays across it are shorter than the "
                f"shortest slit allowed ({min_slit_length:.3g} mm); make the ribbons "
                "narrower (more of them) or the shortest slit shorter (min_slit_length)"
            )
        raise DesignError(
            "fewer than two slits fit inside the outline; make the sheet larger or the "
            "ribbons narrower"
        )
    return Precursor(
        outline=outline,
        slits=tuple(slits),
        ribbon_width=ribbon_width,
        cut_width=cut_width,
        boundary_width=boundary_width,
    )
