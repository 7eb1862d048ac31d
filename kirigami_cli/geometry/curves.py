"""Planar curve primitives and arc-length sampling.

A target's curves (backbone in X-Z, geodesic in Y-Z, boundary in X-Y) are chains
of primitives: straight lines, circular arcs, cubic Bezier segments and
polylines. Everything here is pure geometry on (n, 2) arrays in mm; reading
curves from files lives in :mod:`kirigami_cli.io.target_file`.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field

import numpy as np

from kirigami_cli.errors import InputError
from kirigami_cli.tolerances import GEOM_TOL, JOIN_TOL

# A Bezier segment is tabulated with this many parameter steps to invert its
# arc length; the chord-vs-arc error of the table is ~(L/n)^2 * kappa / 24,
# below 1e-9 mm for any sane target.
_BEZIER_TABLE = 4096


class Segment(abc.ABC):
    """One primitive. Subclasses give ``length`` and ``at_arclength``."""

    @property
    @abc.abstractmethod
    def length(self) -> float:
        """Arc length (mm)."""

    @property
    def start(self) -> np.ndarray:
        return self.at_arclength(np.array([0.0]))[0]

    @property
    def end(self) -> np.ndarray:
        return self.at_arclength(np.array([self.length]))[0]

    @abc.abstractmethod
    def at_arclength(self, s: np.ndarray) -> np.ndarray:
        """Points at arc lengths ``s`` (shape (n,), 0 <= s <= length) -> shape (n, 2)."""


@dataclass(frozen=True)
class Line(Segment):
    """Straight segment from ``p0`` to ``p1`` (mm)."""

    p0: tuple[float, float]
    p1: tuple[float, float]

    @property
    def length(self) -> float:
        return math.dist(self.p0, self.p1)

    def at_arclength(self, s):
        p0, p1 = np.asarray(self.p0, float), np.asarray(self.p1, float)
        t = np.asarray(s, float)[:, None] / self.length
        return p0 + t * (p1 - p0)


@dataclass(frozen=True)
class Arc(Segment):
    """Circular arc.

    Attributes
    ----------
    centre : (float, float)
        mm.
    radius : float
        mm, > 0.
    start_angle, end_angle : float
        Polar angles of the end points (rad). The arc runs counter-clockwise
        if ``end_angle > start_angle``, clockwise otherwise.
    """

    centre: tuple[float, float]
    radius: float
    start_angle: float
    end_angle: float

    @property
    def length(self) -> float:
        return self.radius * abs(self.end_angle - self.start_angle)

    def at_arclength(self, s):
        sweep = self.end_angle - self.start_angle
        phi = self.start_angle + math.copysign(1.0, sweep) * np.asarray(s, float) / self.radius
        c = np.asarray(self.centre, float)
        return c + self.radius * np.column_stack([np.cos(phi), np.sin(phi)])


@dataclass(frozen=True)
class CubicBezier(Segment):
    """Cubic Bezier segment with control points ``p0..p3`` (mm)."""

    p0: tuple[float, float]
    p1: tuple[float, float]
    p2: tuple[float, float]
    p3: tuple[float, float]
    _table: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        u = np.linspace(0.0, 1.0, _BEZIER_TABLE + 1)
        pts = self._eval(u)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        object.__setattr__(self, "_table", (u, s))

    def _eval(self, u: np.ndarray) -> np.ndarray:
        p = np.asarray([self.p0, self.p1, self.p2, self.p3], float)
        u = np.asarray(u, float)[:, None]
        v = 1.0 - u
        return v**3 * p[0] + 3 * v**2 * u * p[1] + 3 * v * u**2 * p[2] + u**3 * p[3]

    @property
    def length(self) -> float:
        return float(self._table[1][-1])

    def at_arclength(self, s):
        u_tab, s_tab = self._table
        # Points lie exactly on the curve; only their spacing carries the table error.
        return self._eval(np.interp(np.asarray(s, float), s_tab, u_tab))


@dataclass(frozen=True)
class Polyline(Segment):
    """Straight pieces through ``points`` (shape (n, 2), mm, n >= 2)."""

    points: np.ndarray = field(repr=False)
    _s: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        pts = np.asarray(self.points, float)
        object.__setattr__(self, "points", pts)
        object.__setattr__(
            self, "_s", np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(pts, axis=0).T))])
        )

    @property
    def length(self) -> float:
        return float(self._s[-1])

    def at_arclength(self, s):
        s = np.asarray(s, float)
        return np.column_stack(
            [np.interp(s, self._s, self.points[:, 0]), np.interp(s, self._s, self.points[:, 1])]
        )

    @property
    def start(self):
        return self.points[0]

    @property
    def end(self):
        return self.points[-1]


@dataclass(frozen=True)
class Curve:
    """A chain of segments, each starting where the previous one ends.

    Attributes
    ----------
    segments : tuple of Segment
    """

    segments: tuple[Segment, ...]

    @property
    def length(self) -> float:
        """Total arc length (mm)."""
        return float(sum(seg.length for seg in self.segments))

    @property
    def start(self) -> np.ndarray:
        return self.segments[0].start

    @property
    def end(self) -> np.ndarray:
        return self.segments[-1].end

    @property
    def is_closed(self) -> bool:
        return bool(np.linalg.norm(self.end - self.start) <= JOIN_TOL)

    def sample(self, n: int) -> np.ndarray:
        """``n`` points equally spaced in arc length, both ends included.

        Every segment's end point is also included exactly, so corners of the
        chain are never cut off; the returned array therefore has
        ``n + len(segments) - 1`` rows at most.

        Returns
        -------
        ndarray, shape (k, 2)
        """
        total = self.length
        s_all = np.linspace(0.0, total, max(int(n), 2))
        bounds = np.concatenate([[0.0], np.cumsum([seg.length for seg in self.segments])])
        pieces = []
        for i, seg in enumerate(self.segments):
            lo, hi = bounds[i], bounds[i + 1]
            inside = s_all[(s_all > lo) & (s_all < hi)] - lo
            local = np.concatenate([[0.0], inside, [seg.length]])
            pts = seg.at_arclength(local)
            pieces.append(pts if i == 0 else pts[1:])
        return np.vstack(pieces)


def chain(segments: list[Segment], field_name: str) -> Curve:
    """Join segments into a :class:`Curve`, checking that each starts where the last ended.

    Raises
    ------
    InputError
        Naming ``field_name.segments[i]`` if a segment is degenerate or leaves a gap.
    """
    if not segments:
        raise InputError("needs at least one segment", field=f"{field_name}.segments")
    for i, seg in enumerate(segments):
        if not (seg.length > GEOM_TOL):
            raise InputError(
                "segment has zero length (degenerate curve)", field=f"{field_name}.segments[{i}]"
            )
    for i in range(1, len(segments)):
        gap = float(np.linalg.norm(segments[i].start - segments[i - 1].end))
        if gap > JOIN_TOL:
            raise InputError(
                f"starts {gap:.4g} mm away from where segment {i - 1} ends "
                f"(segments must join within {JOIN_TOL:g} mm)",
                field=f"{field_name}.segments[{i}]",
            )
    return Curve(tuple(segments))


def polyline_length(points: np.ndarray) -> float:
    """Length of the polyline through ``points`` (shape (n, 2), mm)."""
    d = np.diff(np.asarray(points, float), axis=0)
    return float(np.hypot(d[:, 0], d[:, 1]).sum())


def hat_functions(x: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Piecewise-linear hat functions on ``nodes`` (k,, increasing) at ``x`` (n,),
    shape (n, k): column j is 1 at node j, 0 at the others, linear between (and
    constant beyond the ends); the columns sum to 1."""
    eye = np.eye(len(nodes))
    return np.column_stack([np.interp(x, nodes, eye[j]) for j in range(len(nodes))])
