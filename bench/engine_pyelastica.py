"""Independent 3D reference for the Fig. 1 sheets: a Cosserat-rod network in PyElastica.

The flat precursor of :func:`kirigami_cli.mechanics.forward.basic_precursor` is
turned into a network of Cosserat rods (PyElastica's ``CosseratRod``), stretched
along X by two moving grips and relaxed dynamically (``PositionVerlet``,
``AnalyticalLinearDamper``, then kinetic damping) until it is at rest. The per-ribbon shape and the
boundary band are then measured, so they can be tabulated against the project's
own models. Nothing of the project's mechanics is used: only its geometry.

Run it in the separate engine venv (numba pins numpy; see ``bench/engine.mk``)::

    .venv-engine/bin/python bench/engine_pyelastica.py --out out/validation \
        [--convergence 12,16,24] [--variants biconcave:grip=hinge,circle:caps=none]

or, for one target's affine design (the paper's sheet, PET 0.127 mm) at a strain::

    .venv-engine/bin/python bench/engine_pyelastica.py --sheet TARGET.toml \
        --strain EPS [--jaw-depth MM] [--lateral 0.1] --out out/validation

Model
-----
* **Ribbons**: one rod each along Y, section ``w x t``: out-of-plane bending
  ``E t^3 w / 12``, in-plane ``E w^3 t / 12``, torsion ``G w t^3 / 3``,
  ``G = E / (2 (1 + nu))``, shear ``(5/6) G w t``, axial ``E w t``. A ribbon rod
  runs from the band's centre line to the band's centre line: its free length
  ``l`` (from ``Ribbon.y_start`` to ``y_end``, ``ribbon_elements`` elements) plus
  one *stub* element at each end inside the band, ``stub_stiffening`` times
  stiffer (the solid junction), whose outer node is joined to a band node; the
  bending spring where stub and free length meet is the free length's.
* **Boundary band**: the outline inset by ``w_b / 2`` (mitre joins, like the
  project), split at the grips into an upper and a lower half, each one rod from
  the left grip to the right grip, section ``w_b x t``, stress-free in the flat
  state (rest curvature = initial curvature). Its nodes include every attachment
  point and every corner of the centre line.
* **Caps** (``caps="grillage"``, default): the solid sheet between the outermost
  slit and the band near each grip is one *cap strip* (a rod along Y like a
  ribbon, as wide as the solid material from the slit edge to the band's inner
  edge at y = 0) plus *cap ties* (rods along X, as wide as their spacing) from
  the strip to the band at regularly spaced levels, the one at y = 0 ending in
  the grip. Together with the band they form a grillage: an orthotropic plate
  with no Poisson coupling. ``caps="none"`` leaves the caps out (the band alone,
  as the project's models do).
* **Joints**: the law of PyElastica's ``FixedJoint`` (penalty springs and dampers
  on the relative position of the two nodes and on the relative rotation of the
  two elements, with the flat sheet's relative rotation as rest rotation),
  stiffness ``joint_stiffness`` times one element's axial stiffness ``E A / dl``
  and in-plane bending stiffness ``E w^3 t / (12 dl)``. By default
  (``joints="vectorized"``) it is evaluated for all joints in one numba kernel on
  the memory block, reusing PyElastica's ``_inv_rotate``: one ``FixedJoint``
  connection per joint spent 80% of the run in Python calls.
  :func:`check_joint_kernel` compares the kernel with ``FixedJoint`` on the final
  state of every run (``joint_kernel_vs_fixedjoint`` in the results; ~1e-16);
  ``joints="pyelastica"`` uses the ``FixedJoint`` connections themselves.
* **Grips**: a custom ``ConstraintBase`` holds the position of the X-extreme node
  of the band centre line and (``grip="clamp"``, default) the orientation of the
  element at it, for both band halves and the y = 0 cap tie: the jaw on a small
  tab of the project's model. ``grip="hinge"`` holds the position only and leaves
  the rotation about the sheet normal free (the project's model of a straight end
  edge). The grips move apart along X with a smooth ramp (zero velocity at both
  ends) over ``ramp_periods`` lowest periods, to ``(1 + strain) X_span``; the
  grip plane is z = 0. **Jaws** (``jaw_depth``, default 1.5 mm, ``jaw="flat"``):
  every other band and cap node within ``jaw_depth`` of the outline's X-extremes
  is held in the grip plane (z = 0, no rotation about in-plane axes) but is free
  to move and turn in it: the jaws press the end tabs flat without adding any
  in-plane restraint. Without them (``jaw_depth=0``) the sheet is held only
  through the thin band at one point per side, and it rolls about the X axis
  (one band half rises, the other sinks, by several mm), which lets the ribbons'
  ends move apart; ``jaw="clamp"`` (the jaw region moved rigidly) over-constrains
  the band in plane (circle: 6% stretch, 35 N).
* **Imperfection**: an upward (+z) force on the ribbon nodes, ``imperfection``
  (default 0.1) times ``P_euler / l`` of the longest ribbon, during the ramp and a
  first relaxation (*hold*); once the nudged sheet moves less than
  ``hold_tolerance`` over one lowest period it is released smoothly over two
  periods and the sheet relaxes again (*relax*). The reported state carries no
  load but the grips; ``ribbons_up_before_release`` against the final count says
  whether the nudged up-state survived its release. With 0.01, or with the
  release straight after the ramp, some ribbons ended down (the band twists and
  sags easily, and a ribbon's tilt about its chord is a soft mode).
* **Dynamic relaxation**: during the ramp, PyElastica's ``AnalyticalLinearDamper``
  with a uniform rate ``damping`` times ``omega_1``, the lowest clamped-clamped
  bending frequency of the longest ribbon; from then on kinetic damping (every
  velocity and angular velocity set to zero at each peak of the total kinetic
  energy), with an optional viscous rate ``relax_damping``. Mass scaling, which
  changes the path but not the statics: density ``rho = E`` (axial wave speed
  1 mm per time unit; times are in those arbitrary units), and every node's mass
  and every element's rotary inertia raised to at least ``2 K dt^2``, ``K`` its
  Gershgorin stiffness (elements and joints), so that every degree of freedom is
  stable at the one time step ``dt = cfl * l_max / n / c``.
* **Convergence**: in the final relaxation, once per lowest period
  ``2 pi / omega_1`` the largest displacement of any node over that period is
  compared with ``tolerance`` (default 1e-4 mm); below it the sheet is at rest
  (``converged``). Also reported: the largest kinetic energy over that last
  period over the strain energy.

Units: mm, N, MPa (N/mm^2), N*mm. X is the stretch axis, slits run along Y, z up.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import platform
import sys
import time
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from shapely.geometry import LineString, Polygon

from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor

#: The paper's Fig. 1 strains (Hong et al. 2022): dome, cylinder, saddle.
FIG1_STRAINS = {"circle": 0.30, "square": 0.65, "biconcave": 1.47}

SHEAR_COEFFICIENT = 5.0 / 6.0  # rectangular section


# --------------------------------------------------------------------------
# geometry of the rod network (plain numpy, no PyElastica)
# --------------------------------------------------------------------------


@dataclass
class RodSpec:
    """One rod of the network in the flat sheet.

    Attributes
    ----------
    name : str
        ``"ribbon3"``, ``"band_upper"``, ``"cap_strip_right"``, ...
    role : str
        ``"ribbon"``, ``"band"``, ``"cap_strip"`` or ``"cap_tie"``.
    nodes : ndarray, shape (n + 1, 3)
        Node positions (mm), z = 0.
    width : float
        Section width in the sheet plane (mm).
    stiff : ndarray of bool, shape (n,)
        Elements that are stubs (stiffened).
    free : slice
        Node range of the free part (ribbons and cap strips).
    meta : dict
        Anything the measurements need (ribbon index, flat x, length).
    """

    name: str
    role: str
    nodes: np.ndarray
    width: float
    stiff: np.ndarray
    free: slice = field(default_factory=lambda: slice(None))
    meta: dict = field(default_factory=dict)


@dataclass
class JointSpec:
    """A rigid joint between node (and element) ``ia`` of rod ``a`` and ``ib`` of rod ``b``."""

    a: int
    ia: int
    b: int
    ib: int


@dataclass
class ClampSpec:
    """A grip holding node ``node`` and element ``elem`` of rod ``rod``; side -1 left, +1 right.

    ``flat``: the jaw only holds the node in the grip plane (z = 0) and the element
    parallel to it; it is free to move and turn in the plane.
    """

    rod: int
    node: int
    elem: int
    side: int
    flat: bool = False


@dataclass
class Network:
    """The rods, joints and clamps of one sheet, and its reference dimensions (mm)."""

    rods: list[RodSpec]
    joints: list[JointSpec]
    clamps: list[ClampSpec]
    x_span: float
    grip_x: tuple[float, float]
    thickness: float
    boundary_width: float


def _ccw(ring: np.ndarray) -> np.ndarray:
    area = 0.5 * np.sum(ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1])
    return ring if area > 0 else ring[::-1].copy()


def _band_halves(outline: np.ndarray, boundary_width: float) -> tuple[np.ndarray, np.ndarray]:
    """Upper and lower halves of the band centre line, each from the left to the right grip.

    The centre line is the outline inset by ``w_b / 2`` (mitre joins); the grips
    are its X-extreme points on y = 0.
    """
    centre = Polygon(outline).buffer(-0.5 * boundary_width, join_style="mitre", mitre_limit=10.0)
    ring = _ccw(np.asarray(centre.exterior.coords)[:-1])
    # insert the two grip points (where y = 0 crosses the ring at its X-extremes)
    pts: list[np.ndarray] = []
    n = len(ring)
    for i in range(n):
        a, b = ring[i], ring[(i + 1) % n]
        pts.append(a)
        if (a[1] < 0.0 < b[1]) or (a[1] > 0.0 > b[1]):
            s = a[1] / (a[1] - b[1])
            pts.append(np.array([a[0] + s * (b[0] - a[0]), 0.0]))
    ring = np.array(pts)
    on_axis = np.flatnonzero(np.abs(ring[:, 1]) < 1e-12)
    right = on_axis[np.argmax(ring[on_axis, 0])]
    left = on_axis[np.argmin(ring[on_axis, 0])]
    ring = np.roll(ring, -right, axis=0)  # start at the right grip, walk CCW (over the top)
    left = (left - right) % len(ring)
    upper = ring[: left + 1][::-1]  # left grip -> over the top -> right grip
    lower = np.vstack([ring[left:], ring[:1]])  # left grip -> under -> right grip
    return upper, lower


def _arclength(poly: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(poly, axis=0), axis=1))])


def _crossing(poly: np.ndarray, axis: int, value: float, pick) -> float:
    """Arc length along ``poly`` where coordinate ``axis`` equals ``value``.

    ``pick`` chooses among several crossings, given their points (k, 2).
    """
    s = _arclength(poly)
    c = poly[:, axis] - value
    hits_s, hits_p = [], []
    for i in range(len(poly) - 1):
        if c[i] == 0.0:
            hits_s.append(s[i])
            hits_p.append(poly[i])
        elif c[i] * c[i + 1] < 0.0:
            f = c[i] / (c[i] - c[i + 1])
            hits_s.append(s[i] + f * (s[i + 1] - s[i]))
            hits_p.append(poly[i] + f * (poly[i + 1] - poly[i]))
    if c[-1] == 0.0:
        hits_s.append(s[-1])
        hits_p.append(poly[-1])
    if not hits_s:
        raise ValueError(f"no crossing of coordinate {axis} = {value:g} on the band")
    return float(hits_s[pick(np.array(hits_p))])


def _point_at(poly: np.ndarray, s_query: np.ndarray) -> np.ndarray:
    s = _arclength(poly)
    return np.column_stack([np.interp(s_query, s, poly[:, 0]), np.interp(s_query, s, poly[:, 1])])


def _corners(poly: np.ndarray, angle_deg: float = 10.0) -> list[float]:
    """Arc lengths of the polyline's vertices that turn by more than ``angle_deg``."""
    s = _arclength(poly)
    d = np.diff(poly, axis=0)
    th = np.arctan2(d[:, 1], d[:, 0])
    turn = np.abs((np.diff(th) + np.pi) % (2.0 * np.pi) - np.pi)
    return [float(s[i + 1]) for i in np.flatnonzero(turn > math.radians(angle_deg))]


def _band_nodes(
    poly: np.ndarray, exact: list[float], snapped: list[float], h: float
) -> tuple[np.ndarray, list[int], list[int]]:
    """Node arc lengths of a band half: ends, ``exact`` points, ``snapped`` points, <= h apart.

    A snapped point closer than ``h / 3`` to an exact one uses that node. Returns
    the node positions (k, 2) and the node index of every exact and snapped point.
    """
    total = _arclength(poly)[-1]
    ex = sorted({0.0, total, *[float(e) for e in exact]})
    merged = list(ex)
    for q in snapped:
        if min(abs(q - e) for e in merged) >= h / 3.0:
            merged.append(float(q))
    merged = sorted(merged)
    s_nodes = [merged[0]]
    for a, b in zip(merged[:-1], merged[1:], strict=True):
        k = max(1, math.ceil((b - a) / h - 1e-9))
        s_nodes.extend(a + (b - a) * np.arange(1, k + 1) / k)
    s_nodes_arr = np.array(s_nodes)

    def index(q: float) -> int:
        return int(np.argmin(np.abs(s_nodes_arr - q)))

    return (
        _point_at(poly, s_nodes_arr),
        [index(e) for e in exact],
        [index(q) for q in snapped],
    )


def _straight_nodes(points: list[np.ndarray], counts: list[int]) -> np.ndarray:
    """Nodes along a straight polyline through ``points``, ``counts[i]`` elements per piece."""
    out = [points[0]]
    for a, b, k in zip(points[:-1], points[1:], counts, strict=True):
        for j in range(1, k + 1):
            out.append(a + (b - a) * j / k)
    nodes = np.zeros((len(out), 3))
    nodes[:, :2] = np.array(out)
    return nodes


def _precursor(kind: str):
    """A basic precursor by name, or the affine design of a target file (``*.toml``,
    of the paper's sheet: PET 0.127 mm, the engine's material), laid out unverified."""
    if not kind.endswith(".toml"):
        return basic_precursor(kind)
    from kirigami_cli.design.pipeline import Options, make_design
    from kirigami_cli.io.target_file import load_target

    target = load_target(kind)
    sheet = target.sheet
    paper = (PAPER_SHEET["youngs_modulus"], PAPER_SHEET["poisson"], PAPER_SHEET["thickness"])
    if (sheet.material.youngs_modulus, sheet.material.poisson, sheet.thickness) != paper:
        raise ValueError(f"{kind}: the engine runs the paper's sheet (PET 0.127 mm) only")
    return make_design(target, Options(method="affine", verify=False)).precursor


def build_network(
    kind: str,
    *,
    ribbon_elements: int = 16,
    band_element_length: float | None = None,
    caps: str = "grillage",
    cap_tie_spacing: float = 2.5,
    jaw_depth: float = 1.5,
    jaw: str = "flat",
) -> Network:
    """The rod network of a basic precursor, in the flat sheet.

    Parameters
    ----------
    kind : {"circle", "square", "biconcave"} or str
        A basic precursor, or a target file (``*.toml``) designed by the affine map.
    ribbon_elements : int
        Elements on the free length of every ribbon (and cap strip).
    band_element_length : float, optional
        Longest band element (mm); default: the longest ribbon's element length.
    caps : {"grillage", "none"}
        How the solid caps beyond the outermost slits are modelled.
    cap_tie_spacing : float
        Smallest spacing of the cap ties along Y (mm); at least the cap strip's width.
    jaw_depth : float
        Besides the grip node, also clamp every band and cap node within this
        distance (mm) of the outline's X-extreme in the flat sheet (0: the grip node
        only).
    jaw : {"flat", "clamp"}
        What the jaws do to those nodes: ``"flat"`` holds them in the grip plane
        (z = 0, no out-of-plane rotation) and lets them move in it; ``"clamp"``
        moves them rigidly with the grip.

    Returns
    -------
    Network
    """
    if caps not in ("grillage", "none"):
        raise ValueError(f"caps must be 'grillage' or 'none' (got {caps!r})")
    p = _precursor(kind)
    t = PAPER_SHEET["thickness"]
    wb = p.boundary_width
    ribbons = p.ribbons
    l_max = max(r.length for r in ribbons)
    h_rib = l_max / ribbon_elements
    h_band = band_element_length or h_rib
    upper, lower = _band_halves(p.outline, wb)
    x_lo, x_hi = float(upper[0, 0]), float(upper[-1, 0])

    # what attaches to the band: (half, point, kind of attachment)
    def cross_x(poly: np.ndarray, x: float) -> float:
        return _crossing(poly, 0, x, lambda pts: int(np.argmin(np.abs(pts[:, 1]))))

    attach: dict[str, dict[str, list]] = {
        "upper": {"exact": [], "snapped": []},
        "lower": {"exact": [], "snapped": []},
    }
    for half, poly in (("upper", upper), ("lower", lower)):
        attach[half]["exact"].extend(_corners(poly))

    ribbon_s = []
    for r in ribbons:
        s_lo, s_up = cross_x(lower, r.x), cross_x(upper, r.x)
        attach["lower"]["exact"].append(s_lo)
        attach["upper"]["exact"].append(s_up)
        ribbon_s.append((s_lo, s_up))

    cap_plan = []
    if caps == "grillage":
        inner = Polygon(p.outline).buffer(-wb, join_style="mitre", mitre_limit=10.0)
        ix_lo, _, ix_hi, _ = inner.bounds
        for side, slit, x_inner in ((-1, p.slits[0], ix_lo), (1, p.slits[-1], ix_hi)):
            x_edge = slit.x + side * 0.5 * p.cut_width  # the solid material starts here
            width = abs(x_inner - x_edge)
            xs = x_edge + side * 0.5 * width
            cut = inner.intersection(LineString([(xs, -1e3), (xs, 1e3)]))
            ys = np.asarray(cut.coords)[:, 1]
            y0, y1 = float(ys.min()), float(ys.max())
            spacing = max(width, cap_tie_spacing)
            n_int = max(2, 2 * round((y1 - y0) / (2.0 * spacing)))  # even: a tie at y = 0
            per = max(1, round((y1 - y0) / n_int / h_rib))
            levels = y0 + (y1 - y0) * np.arange(1, n_int) / n_int
            ties = []
            for i, y in enumerate(levels, start=1):
                if abs(y) < 1e-9:
                    ties.append((i, 0.0, None, None))  # ends in the grip
                    continue
                half, poly = ("upper", upper) if y > 0 else ("lower", lower)
                s = _crossing(
                    poly, 1, float(y), lambda pts, sd=side: int(np.argmax(sd * pts[:, 0]))
                )
                xb = _point_at(poly, np.array([s]))[0, 0]
                if side * (xb - xs) < 0.5 * width:  # too short to be a tie
                    continue
                attach[half]["snapped"].append(s)
                ties.append((i, float(y), half, s))
            s_lo, s_up = cross_x(lower, xs), cross_x(upper, xs)
            attach["lower"]["exact"].append(s_lo)
            attach["upper"]["exact"].append(s_up)
            cap_plan.append(
                dict(side=side, x=xs, width=width, y0=y0, y1=y1, n_int=n_int, per=per,
                     ties=ties, s=(s_lo, s_up), tie_width=(y1 - y0) / n_int)
            )  # fmt: skip

    rods: list[RodSpec] = []
    joints: list[JointSpec] = []
    clamps: list[ClampSpec] = []
    band_nodes = {}
    for half, poly in (("upper", upper), ("lower", lower)):
        nodes2, ex_idx, sn_idx = _band_nodes(
            poly, attach[half]["exact"], attach[half]["snapped"], h_band
        )
        nodes = np.zeros((len(nodes2), 3))
        nodes[:, :2] = nodes2
        band_nodes[half] = (nodes, dict(zip(attach[half]["exact"], ex_idx, strict=True)),
                            dict(zip(attach[half]["snapped"], sn_idx, strict=True)))  # fmt: skip
        rods.append(RodSpec(f"band_{half}", "band", nodes, wb, np.zeros(len(nodes) - 1, bool)))
    band_id = {"upper": 0, "lower": 1}
    for rid in (0, 1):
        n = len(rods[rid].nodes)
        clamps.append(ClampSpec(rid, 0, 0, -1))
        clamps.append(ClampSpec(rid, n - 1, n - 2, 1))

    def ribbon_like(name, role, x, y_lo, y_hi, s_pair, width, n_free, meta):
        lo_nodes, lo_map, _ = band_nodes["lower"]
        up_nodes, up_map, _ = band_nodes["upper"]
        j_lo, j_up = lo_map[s_pair[0]], up_map[s_pair[1]]
        a, b = lo_nodes[j_lo, :2], up_nodes[j_up, :2]
        pts = [a, np.array([x, y_lo]), np.array([x, y_hi]), b]
        nodes = _straight_nodes(pts, [1, n_free, 1])
        stiff = np.zeros(n_free + 2, bool)
        stiff[[0, -1]] = True
        rods.append(RodSpec(name, role, nodes, width, stiff, slice(1, n_free + 2), meta))
        rid = len(rods) - 1
        joints.append(JointSpec(band_id["lower"], j_lo, rid, 0))
        joints.append(JointSpec(band_id["upper"], j_up, rid, n_free + 2))  # last node
        return rid

    for r, s_pair in zip(ribbons, ribbon_s, strict=True):
        ribbon_like(f"ribbon{r.index}", "ribbon", r.x, r.y_start, r.y_end, s_pair, r.width,
                    ribbon_elements, {"index": r.index, "x": r.x, "length": r.length})  # fmt: skip

    for cap in cap_plan:
        side = cap["side"]
        tag = "left" if side < 0 else "right"
        n_free = cap["n_int"] * cap["per"]
        sid = ribbon_like(f"cap_strip_{tag}", "cap_strip", cap["x"], cap["y0"], cap["y1"],
                          cap["s"], cap["width"], n_free, {"side": side})  # fmt: skip
        strip_nodes = rods[sid].nodes
        for level, y, half, s in cap["ties"]:
            j_strip = 1 + level * cap["per"]
            start = strip_nodes[j_strip, :2]
            if half is None:  # to the grip
                end = np.array([x_lo if side < 0 else x_hi, 0.0])
            else:
                bn, _, sn_map = band_nodes[half]
                end = bn[sn_map[s], :2]
            n_el = max(2, math.ceil(np.linalg.norm(end - start) / h_rib))
            nodes = _straight_nodes([start, end], [n_el])
            rods.append(RodSpec(f"cap_tie_{tag}_{level}", "cap_tie", nodes, cap["tie_width"],
                                np.zeros(n_el, bool), meta={"side": side, "y": y}))  # fmt: skip
            tid = len(rods) - 1
            joints.append(JointSpec(sid, j_strip, tid, 0))
            if half is None:
                clamps.append(ClampSpec(tid, n_el, n_el - 1, side))
            else:
                joints.append(JointSpec(band_id[half], sn_map[s], tid, n_el))

    x0, _, x1, _ = p.bounds
    if jaw_depth > 0.0:  # the jaws also hold the band and cap material this close to the ends
        held = {(c.rod, c.node) for c in clamps}
        for rid, spec in enumerate(rods):
            if spec.role not in ("band", "cap_strip", "cap_tie"):
                continue
            n_el = len(spec.nodes) - 1
            for i, x in enumerate(spec.nodes[:, 0]):
                side = -1 if x < 0 else 1
                if (rid, i) not in held and abs(x) >= (x1 if side > 0 else -x0) - jaw_depth:
                    clamps.append(ClampSpec(rid, i, min(i, n_el - 1), side, flat=jaw == "flat"))
                    held.add((rid, i))
    return Network(rods, joints, clamps, x1 - x0, (x_lo, x_hi), t, wb)


# --------------------------------------------------------------------------
# the PyElastica model
# --------------------------------------------------------------------------


def _directors(nodes: np.ndarray) -> np.ndarray:
    """Directors (3, 3, n): d1 = +z (sheet normal), d3 = element tangent, d2 = d3 x d1."""
    tan = np.diff(nodes, axis=0)
    tan /= np.linalg.norm(tan, axis=1)[:, None]
    d1 = np.tile([0.0, 0.0, 1.0], (len(tan), 1))
    d2 = np.cross(tan, d1)
    return np.stack([d1.T, d2.T, tan.T], axis=0)


def _joint_kernel():
    """Numba kernel applying PyElastica's FixedJoint law to many joints in one call.

    Per joint, exactly the forces and torques of ``elastica.FixedJoint``
    (``apply_forces`` of ``FreeJoint`` and ``apply_torques`` of ``FixedJoint``,
    PyElastica 1.0), on the memory block's arrays through global node and element
    indices. ``elastica.joint.FixedJoint`` calls it once per joint from Python,
    which was 80% of the run time here; :func:`check_joint_kernel` compares the two.
    """
    from elastica._rotations import _inv_rotate
    from numba import njit

    @njit(cache=True)
    def apply(pos, vel, dirs, omega, ext_f, ext_t, na, nb, ea_, eb_, k, nu, kt, nut, rest):
        eye = np.eye(3)
        stack = np.empty((3, 3, 2))
        for j in range(na.shape[0]):
            a, b, p, q = na[j], nb[j], ea_[j], eb_[j]
            f = k[j] * (pos[:, b] - pos[:, a]) + nu[j] * (vel[:, b] - vel[:, a])
            ext_f[:, a] += f
            ext_f[:, b] -= f
            q1 = np.ascontiguousarray(dirs[:, :, p])
            q2 = np.ascontiguousarray(dirs[:, :, q])
            dev = (q1 @ q2.T).T @ np.ascontiguousarray(rest[:, :, j])
            stack[:, :, 0] = eye
            stack[:, :, 1] = dev.T
            rot_vec = _inv_rotate(stack)[:, 0]
            q1t = np.ascontiguousarray(q1.T)
            q2t = np.ascontiguousarray(q2.T)
            rot_vec = np.ascontiguousarray(rot_vec)
            torque = kt[j] * (q2t @ rot_vec) - nut[j] * (
                q2t @ np.ascontiguousarray(omega[:, q]) - q1t @ np.ascontiguousarray(omega[:, p])
            )
            ext_t[:, p] -= q1 @ torque
            ext_t[:, q] += q2 @ torque

    return apply


def _offset(view: np.ndarray, base: np.ndarray) -> int:
    """Index along the last axis of ``base`` where the view ``view`` starts."""
    d = view.__array_interface__["data"][0] - base.__array_interface__["data"][0]
    return d // base.itemsize


class NetworkJoints:
    """All FixedJoints of the network, evaluated together on the memory block.

    Parameters
    ----------
    joints : list of tuple
        ``(rod_a, rod_b, ia, ib, ea, eb, k, nu, kt, nut, rest)``: the two rods, the
        node and element indices on each (``FixedJoint`` semantics, -1 = last), the
        spring and damper constants (N/mm, N*s/mm, N*mm/rad, N*mm*s/rad) and the
        rest rotation (3, 3).
    """

    def __init__(self, joints: list[tuple]) -> None:
        self.joints = joints
        self.kernel = _joint_kernel()
        self.block = None

    def bind(self, block: Any) -> None:
        """Resolve every joint to global indices into the (single) memory block."""
        self.block = block
        na, nb, e_a, e_b = [], [], [], []
        for ra, rb, ia, ib, ea_el, eb_el, *_ in self.joints:
            for rod, i, e, nl, el in ((ra, ia, ea_el, na, e_a), (rb, ib, eb_el, nb, e_b)):
                n0 = _offset(rod.position_collection, block.position_collection)
                e0 = _offset(rod.director_collection, block.director_collection)
                nl.append(n0 + (i if i >= 0 else rod.n_nodes - 1))
                el.append(e0 + (e if e >= 0 else rod.n_elems - 1))
        self.na, self.nb = np.array(na, np.int64), np.array(nb, np.int64)
        self.ea, self.eb = np.array(e_a, np.int64), np.array(e_b, np.int64)
        cols = list(zip(*[j[6:10] for j in self.joints], strict=True))
        self.k, self.nu, self.kt, self.nut = (np.array(c, float) for c in cols)
        self.rest = np.ascontiguousarray(np.stack([j[10] for j in self.joints], axis=2))
        # the views must be views: check one node and one element of each joint
        for j, (ra, _rb, ia, _ib, ea_el, *_r) in enumerate(self.joints):
            assert np.shares_memory(ra.position_collection, block.position_collection)
            assert np.array_equal(block.position_collection[:, self.na[j]],
                                  ra.position_collection[:, ia])  # fmt: skip
            assert np.array_equal(block.director_collection[:, :, self.ea[j]],
                                  ra.director_collection[:, :, ea_el])  # fmt: skip

    def apply(self, ext_f: np.ndarray | None = None, ext_t: np.ndarray | None = None) -> None:
        """Add the joint forces and torques to the block's external loads (or to the given)."""
        b = self.block
        self.kernel(
            b.position_collection, b.velocity_collection, b.director_collection,
            b.omega_collection, b.external_forces if ext_f is None else ext_f,
            b.external_torques if ext_t is None else ext_t, self.na, self.nb, self.ea,
            self.eb, self.k, self.nu, self.kt, self.nut, self.rest,
        )  # fmt: skip


def check_joint_kernel(joints: NetworkJoints) -> float:
    """Largest difference of the kernel from ``elastica.FixedJoint``, relative to the largest load.

    Evaluated on the current state into scratch arrays (the simulation is not touched).
    """
    import elastica as ea

    b = joints.block
    f1, t1 = np.zeros_like(b.external_forces), np.zeros_like(b.external_torques)
    joints.apply(f1, t1)
    save_f, save_t = b.external_forces.copy(), b.external_torques.copy()
    b.external_forces[:] = 0.0
    b.external_torques[:] = 0.0
    for ra, rb, ia, ib, _ea, _eb, k, nu, kt, nut, rest in joints.joints:
        fj = ea.FixedJoint(k=k, nu=nu, kt=kt, nut=nut, rest_rotation_matrix=rest)
        fj.apply_forces(ra, ia, rb, ib)
        fj.apply_torques(ra, ia, rb, ib)
    f2, t2 = b.external_forces.copy(), b.external_torques.copy()
    b.external_forces[:] = save_f
    b.external_torques[:] = save_t
    scale = max(float(np.abs(f2).max()), float(np.abs(t2).max()), 1e-300)
    return max(float(np.abs(f1 - f2).max()), float(np.abs(t1 - t2).max())) / scale


@dataclass
class GripSchedule:
    """Grip displacement ``u(t)`` of the right grip (the left one moves by ``-u``), mm.

    A smooth ramp ``u_f (tau - sin(2 pi tau) / (2 pi))``, ``tau = t / t_ramp``,
    with zero velocity at both ends, then held.
    """

    u_final: float
    t_ramp: float

    def displacement(self, t: float) -> float:
        if t >= self.t_ramp:
            return self.u_final
        tau = t / self.t_ramp
        return self.u_final * (tau - math.sin(2.0 * math.pi * tau) / (2.0 * math.pi))

    def velocity(self, t: float) -> float:
        if t >= self.t_ramp:
            return 0.0
        tau = t / self.t_ramp
        return self.u_final * (1.0 - math.cos(2.0 * math.pi * tau)) / self.t_ramp


def simulate(
    kind: str,
    strain: float,
    *,
    ribbon_elements: int = 16,
    band_element_length: float | None = None,
    caps: str = "grillage",
    youngs_modulus: float = PAPER_SHEET["youngs_modulus"],
    poisson: float = PAPER_SHEET["poisson"],
    stub_stiffening: float = 20.0,
    joint_stiffness: float = 1.0,
    imperfection: float = 0.1,
    lateral: float = 0.0,
    damping: float = 1.0,
    cfl: float = 0.8,
    ramp_periods: float = 8.0,
    tolerance: float = 1e-4,
    hold_tolerance: float = 1e-3,
    max_periods: float = 300.0,
    kinetic_relaxation: bool = True,
    relax_damping: float = 0.0,
    joints: str = "vectorized",
    grip: str = "clamp",
    jaw_depth: float = 1.5,
    jaw: str = "flat",
    progress: bool = False,
) -> dict[str, Any]:
    """Stretch a basic precursor to ``strain`` in PyElastica and measure its shape.

    Parameters
    ----------
    kind : {"circle", "square", "biconcave"}
        Basic precursor (:func:`kirigami_cli.mechanics.forward.basic_precursor`).
    strain : float
        ``(grip distance - X_span) / X_span`` (-).
    ribbon_elements : int
        Elements on every ribbon's free length.
    band_element_length : float, optional
        Longest band element (mm); default the longest ribbon's element length.
    caps : {"grillage", "none"}
        Model of the solid caps near the grips (module docstring).
    youngs_modulus : float
        E (MPa).
    poisson : float
        nu, for G = E / (2 (1 + nu)) (-).
    stub_stiffening : float
        Stiffness factor of the stub elements inside the band (-).
    joint_stiffness : float
        FixedJoint springs as a multiple of one element's axial stiffness ``E A / dl``
        and bending stiffness ``E I_max / dl`` (-).
    imperfection : float
        Upward force per unit length on the ribbons during the ramp, as a fraction of
        ``P_euler / l`` of the longest ribbon, ``P_euler = 4 pi^2 B / l^2`` (-).
    lateral : float
        Sideways (+y) force on the ribbons, as ``imperfection`` and released with it,
        in the same units: a nudge that breaks the sheet's mirror symmetry (-).
    damping : float
        Uniform damping rate as a multiple of the lowest clamped-clamped bending
        frequency of the longest ribbon (-).
    cfl : float
        Time step as a fraction of the shortest element length over the axial wave
        speed (-).
    ramp_periods : float
        Ramp duration in lowest periods (-).
    tolerance : float
        At rest when no node moves more than this over one lowest period (mm).
    hold_tolerance : float
        The nudge is released once the sheet, nudged, moves less than this over one
        lowest period (mm).
    max_periods : float
        Give up (``converged = False``) after this many lowest periods in all (-).
    kinetic_relaxation : bool
        In the final relaxation, reset all velocities to zero at every peak of the
        kinetic energy (kinetic damping).
    relax_damping : float
        Viscous damping rate in the final relaxation, in units of the lowest
        frequency (-).
    joints : {"vectorized", "pyelastica"}
        Evaluate the FixedJoint law in one numba kernel for all joints, or through
        one ``elastica.FixedJoint`` connection per joint (same law, 5x slower).
    grip : {"clamp", "hinge"}
        ``"clamp"``: the grips hold position and orientation (the jaw on a tab);
        ``"hinge"``: position only, free to rotate about the sheet normal (the
        project's model of a straight end edge, whose halves rotate about the grip).
    jaw_depth : float
        Clamp also the band and cap nodes within this distance of the X-extremes
        (mm), see :func:`build_network`.
    jaw : {"flat", "clamp"}
        What the jaws do there, see :func:`build_network`.
    progress : bool
        Print a line per check.

    Returns
    -------
    dict
        Inputs, model parameters, per-ribbon and band measurements, grip force,
        steps, wall time and convergence (see :func:`measure`).
    """
    import elastica as ea

    if grip not in ("clamp", "hinge"):
        raise ValueError(f"grip must be 'clamp' or 'hinge' (got {grip!r})")
    if joints not in ("vectorized", "pyelastica"):
        raise ValueError(f"joints must be 'vectorized' or 'pyelastica' (got {joints!r})")
    t_wall0 = time.perf_counter()
    net = build_network(
        kind,
        ribbon_elements=ribbon_elements,
        band_element_length=band_element_length,
        caps=caps,
        jaw_depth=jaw_depth,
        jaw=jaw,
    )
    E = float(youngs_modulus)
    G = E / (2.0 * (1.0 + poisson))
    t = net.thickness
    rho = E  # mass scaling: axial wave speed 1 mm per time unit

    class Sheet(
        ea.BaseSystemCollection,
        ea.Constraints,
        ea.Connections,
        ea.Forcing,
        ea.Damping,
    ):
        pass

    sim = Sheet()
    rods = []
    k_node: list[np.ndarray] = []  # translational stiffness at each node (N/mm), for mass scaling
    k_rot: list[np.ndarray] = []  # rotational stiffness of each element, per axis (N*mm/rad)
    for spec in net.rods:
        nodes = spec.nodes
        n = len(nodes) - 1
        dl = np.linalg.norm(np.diff(nodes, axis=0), axis=1)
        w = spec.width
        area = w * t
        rod = ea.CosseratRod.straight_rod(
            n, nodes[0], np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]),
            float(dl.sum()), math.sqrt(area / math.pi), rho,
            youngs_modulus=E, shear_modulus=G,
            position=nodes.T.copy(), directors=_directors(nodes),
        )  # fmt: skip
        fac = np.where(spec.stiff, stub_stiffening, 1.0)
        i_in, i_out, j_tw = w**3 * t / 12.0, t**3 * w / 12.0, w * t**3 / 3.0
        bend_el = np.stack([E * i_in * fac, E * i_out * fac, G * j_tw * fac])  # (3, n)
        lv = 0.5 * (dl[1:] + dl[:-1])
        bend_v = (bend_el[:, 1:] * dl[1:] + bend_el[:, :-1] * dl[:-1]) / (2.0 * lv)
        # the Voronoi domain where a stub meets the free length bends like the free
        # length: the ribbon starts to bend at its attachment (averaging the stub's
        # stiffness in, as PyElastica does, would stiffen half an element more: an
        # O(dl) error in the free length)
        junction = spec.stiff[1:] != spec.stiff[:-1]
        soft = np.where(spec.stiff[1:], bend_el[:, :-1], bend_el[:, 1:])
        bend_v[:, junction] = soft[:, junction]
        shear = np.stack([SHEAR_COEFFICIENT * G * area * fac, SHEAR_COEFFICIENT * G * area * fac,
                          E * area * fac])  # fmt: skip
        inertia = (
            rho * dl * np.stack([np.full(n, i_in), np.full(n, i_out), np.full(n, i_in + i_out)])
        )
        rod.bend_matrix[:] = 0.0
        rod.shear_matrix[:] = 0.0
        rod.mass_second_moment_of_inertia[:] = 0.0
        rod.inv_mass_second_moment_of_inertia[:] = 0.0
        for k in range(3):
            rod.bend_matrix[k, k, :] = bend_v[k]
            rod.shear_matrix[k, k, :] = shear[k]
            rod.mass_second_moment_of_inertia[k, k, :] = inertia[k]
        rod.rest_kappa[:] = rod.kappa  # stress-free flat sheet (the band is curved)
        rod.rest_sigma[:] = rod.sigma
        # local stiffnesses (Gershgorin row sums) for the stability mass scaling below
        k_el = shear.max(axis=0) / dl + 12.0 * bend_el[0] / dl**3
        kn = np.zeros(n + 1)
        kn[:-1] += k_el
        kn[1:] += k_el
        kr = np.zeros((3, n))
        kr[0] += shear[1] * dl  # rotation about d1 shears along d2
        kr[1] += shear[0] * dl
        kb = 2.0 * bend_v / lv  # Voronoi springs act on both neighbouring elements
        kr[:, :-1] += kb
        kr[:, 1:] += kb
        k_node.append(kn)
        k_rot.append(kr)
        sim.append(rod)
        rods.append(rod)

    # time scales: lowest clamped-clamped bending mode of the longest ribbon
    ribbon_specs = [s for s in net.rods if s.role == "ribbon"]
    l_max = max(s.meta["length"] for s in ribbon_specs)
    w_rib = ribbon_specs[0].width
    c_wave = math.sqrt(E / rho)
    omega_1 = (4.730 / l_max) ** 2 * c_wave * t / math.sqrt(12.0)
    period = 2.0 * math.pi / omega_1
    dl_ref = l_max / ribbon_elements
    dt = cfl * dl_ref / c_wave
    gamma = damping * omega_1

    # joints: FixedJoint with the flat sheet's relative rotation as rest rotation
    joint_args = []
    for j in net.joints:
        ra, rb = rods[j.a], rods[j.b]
        sa, sb = net.rods[j.a], net.rods[j.b]
        # FixedJoint uses one index for the node and the element: the last node pairs
        # with the last element (index -1)
        ea_el = j.ia if j.ia < ra.n_elems else ra.n_elems - 1
        eb_el = j.ib if j.ib < rb.n_elems else rb.n_elems - 1
        ia = j.ia if j.ia < ra.n_elems else -1
        ib = j.ib if j.ib < rb.n_elems else -1
        rest = ra.director_collection[..., ea_el] @ rb.director_collection[..., eb_el].T
        dl_j = min(float(ra.rest_lengths[ea_el]), float(rb.rest_lengths[eb_el]))
        k_lin = joint_stiffness * E * min(sa.width, sb.width) * t / dl_j
        k_ang = joint_stiffness * E * max(sa.width, sb.width) ** 3 * t / 12.0 / dl_j
        k_node[j.a][j.ia] += k_lin
        k_node[j.b][j.ib] += k_lin
        k_rot[j.a][:, ea_el] += k_ang
        k_rot[j.b][:, eb_el] += k_ang
        joint_args.append((ra, rb, ia, ib, ea_el, eb_el, k_lin, k_ang, rest))

    # stability mass scaling (dynamic relaxation's fictitious masses): every node and
    # element gets at least the inertia that keeps it stable at the common time step
    # (m >= 2 K dt^2: Gershgorin bound with a safety factor of 2); statics unaffected
    scaled = 0
    for rod, kn, kr in zip(rods, k_node, k_rot, strict=True):
        m_req = 2.0 * kn * dt**2
        scaled += int(np.count_nonzero(m_req > rod.mass))
        rod.mass[:] = np.maximum(rod.mass, m_req)
        for k in range(3):
            j_k = np.maximum(rod.mass_second_moment_of_inertia[k, k, :], 2.0 * kr[k] * dt**2)
            rod.mass_second_moment_of_inertia[k, k, :] = j_k
            rod.inv_mass_second_moment_of_inertia[k, k, :] = 1.0 / j_k

    joint_list = []
    for ra, rb, ia, ib, ea_el, eb_el, k_lin, k_ang, rest in joint_args:
        m_j = min(float(ra.mass[ia]), float(rb.mass[ib]))
        j_j = min(
            float(ra.mass_second_moment_of_inertia[:, :, ea_el].diagonal().min()),
            float(rb.mass_second_moment_of_inertia[:, :, eb_el].diagonal().min()),
        )
        nu_j, nut_j = 0.1 * math.sqrt(k_lin * m_j), 0.1 * math.sqrt(k_ang * j_j)
        joint_list.append((ra, rb, ia, ib, ea_el, eb_el, k_lin, nu_j, k_ang, nut_j, rest))
        if joints == "pyelastica":
            sim.connect(ra, rb, ia, ib).using(
                ea.FixedJoint, k=k_lin, nu=nu_j, kt=k_ang, nut=nut_j, rest_rotation_matrix=rest
            )
    network_joints = NetworkJoints(joint_list)
    if joints == "vectorized":

        class JointLoads(ea.NoForces):
            """Adds all joint loads to the memory block once per force evaluation."""

            def apply_forces(self, system: Any, time: float = 0.0) -> None:
                network_joints.apply()

        sim.add_forcing_to(rods[0]).using(JointLoads)

    # grips
    u_final = 0.5 * strain * net.x_span
    t_ramp = ramp_periods * period
    schedule = GripSchedule(u_final, t_ramp)

    class GripClamp(ea.ConstraintBase):
        """Hold nodes at their flat position moved by the grip, and element orientations."""

        def __init__(
            self,
            position: np.ndarray,
            director: np.ndarray,
            *,
            side: int,
            flat: bool = False,
            **kwargs: Any,
        ) -> None:
            # PyElastica passes copies of the constrained node's position and the
            # constrained element's directors first
            super().__init__(**kwargs)
            self.side = float(side)
            self.flat = flat
            self.p0 = np.asarray(position, dtype=float).reshape(3, 1)
            self.d0 = np.asarray(director, dtype=float).reshape(3, 3, 1)

        def constrain_values(self, system: Any, time: np.float64) -> None:
            if self.flat:
                system.position_collection[2, self.constrained_position_idx] = 0.0
                return
            pos = self.p0.copy()
            pos[0] += self.side * schedule.displacement(float(time))
            system.position_collection[..., self.constrained_position_idx] = pos
            if grip == "clamp":
                system.director_collection[..., self.constrained_director_idx] = self.d0

        def constrain_rates(self, system: Any, time: np.float64) -> None:
            if self.flat:
                system.velocity_collection[2, self.constrained_position_idx] = 0.0
            else:
                v = np.zeros((3, len(self.constrained_position_idx)))
                v[0] = self.side * schedule.velocity(float(time))
                system.velocity_collection[..., self.constrained_position_idx] = v
                if grip == "clamp":
                    system.omega_collection[..., self.constrained_director_idx] = 0.0
                    return
            # hinge and flat jaw: only the rotation about the sheet normal (lab z) is free
            for e in self.constrained_director_idx:
                q = system.director_collection[..., e]
                w_lab = q.T @ system.omega_collection[..., e]
                system.omega_collection[..., e] = q @ np.array([0.0, 0.0, w_lab[2]])

    for c in net.clamps:
        sim.constrain(rods[c.rod]).using(
            GripClamp, side=c.side, flat=c.flat, constrained_position_idx=(c.node,),
            constrained_director_idx=(c.elem,),
        )  # fmt: skip

    # imperfection: an upward nudge on the ribbons, held through the ramp and the first
    # relaxation, then released smoothly over two periods (phase logic in the loop)
    b_out = E * t**3 * w_rib / 12.0
    q_imp = imperfection * 4.0 * math.pi**2 * b_out / l_max**3  # N/mm
    q_lat = lateral * 4.0 * math.pi**2 * b_out / l_max**3
    t_release_span = 2.0 * period
    phase = {"name": "ramp", "t_release": math.inf}

    def nudge_scale(time_: float) -> float:
        tau = (time_ - phase["t_release"]) / t_release_span
        if tau <= 0.0:
            return 1.0
        if tau >= 1.0:
            return 0.0
        return 0.5 * (1.0 + math.cos(math.pi * tau))

    class UpwardNudge(ea.NoForces):
        def __init__(self, force_per_node: np.ndarray, sideways_per_node: np.ndarray) -> None:
            super().__init__()
            self.f = force_per_node
            self.f_y = sideways_per_node
            self.sideways = bool(np.any(sideways_per_node))

        def apply_forces(self, system: Any, time: float = 0.0) -> None:
            s = nudge_scale(float(time))
            if s > 0.0:
                system.external_forces[2] += s * self.f
                if self.sideways:
                    system.external_forces[1] += s * self.f_y

    dampers: list[Any] = []

    class SwitchableDamper(ea.AnalyticalLinearDamper):
        """PyElastica's analytical damper whose rate can be changed between phases."""

        def __init__(self, **kwargs: Any) -> None:
            super().__init__(**kwargs)
            dampers.append(self)

    def set_damping(rate: float) -> None:
        for d in dampers:
            d._translational_damping_coefficient = math.exp(-rate * dt)
            d._rotational_damping_coefficient = math.exp(-rate * dt)

    for spec, rod in zip(net.rods, rods, strict=True):
        if spec.role == "ribbon":
            dl = np.linalg.norm(np.diff(spec.nodes, axis=0), axis=1)
            f = np.zeros(len(spec.nodes))
            f[:-1] += 0.5 * dl
            f[1:] += 0.5 * dl
            sim.add_forcing_to(rod).using(
                UpwardNudge, force_per_node=q_imp * f, sideways_per_node=q_lat * f
            )
        sim.dampen(rod).using(SwitchableDamper, uniform_damping_constant=gamma, time_step=dt)

    sim.finalize()
    blocks = list(sim.final_systems())
    if len(blocks) != 1:
        raise RuntimeError(f"expected one memory block, got {len(blocks)}")
    block = blocks[0]
    network_joints.bind(block)
    stepper = ea.PositionVerlet()
    t_setup = time.perf_counter() - t_wall0

    def kinetic_energy() -> float:
        v, w = block.velocity_collection, block.omega_collection
        jw = np.einsum("iik,ik->ik", block.mass_second_moment_of_inertia, w)
        return 0.5 * float(np.sum(block.mass * np.sum(v * v, axis=0)) + np.sum(w * jw))

    def ribbons_up() -> int:
        return sum(
            int(_deflection_up(r.position_collection.T, sp))
            for r, sp in zip(rods, net.rods, strict=True)
            if sp.role == "ribbon"
        )

    # phases: "ramp" (grips move, viscous damping, nudge on) -> "hold" (kinetic damping,
    # nudge on, until moved < hold_tolerance) -> "release" (nudge off over two
    # periods) -> "relax" (kinetic damping, no load but the grips, until moved < tolerance)
    steps_per_period = max(1, round(period / dt))
    max_steps = int(max_periods * steps_per_period)
    sim_time = np.float64(0.0)
    step = 0
    last = block.position_collection.copy()
    converged = False
    history = []
    resets = 0
    kinetic_on = False
    ke_prev = 0.0
    up_before_release = None
    t_loop0 = time.perf_counter()
    while step < max_steps:
        if phase["name"] == "ramp" and sim_time >= t_ramp:
            phase["name"] = "hold"
            kinetic_on = kinetic_relaxation
            set_damping(relax_damping * omega_1 if kinetic_relaxation else gamma)
        ke_window = 0.0  # largest kinetic energy over this check period
        for _ in range(steps_per_period):
            sim_time = stepper.step(sim, sim_time, dt)
            if kinetic_on:
                ke = kinetic_energy()
                ke_window = max(ke_window, ke)
                if ke < ke_prev:  # a peak of the kinetic energy: stop everything
                    block.velocity_collection[:] = 0.0
                    block.omega_collection[:] = 0.0
                    resets += 1
                    ke = 0.0
                ke_prev = ke
        step += steps_per_period
        pos = block.position_collection
        if not np.all(np.isfinite(pos)):
            raise FloatingPointError(f"{kind}: the simulation blew up at step {step}")
        moved = float(np.max(np.linalg.norm(pos - last, axis=0)))
        last = pos.copy()
        history.append({"step": step, "time": float(sim_time), "phase": phase["name"],
                        "max_move_per_period": moved})  # fmt: skip
        if progress:
            band_z = min(float(rods[i].position_collection[2].min()) for i in (0, 1))
            print(f"  {kind} step {step} t/T1 {sim_time / period:.1f} {phase['name']} moved "
                  f"{moved:.3e} mm resets {resets} up {ribbons_up()}/{len(ribbon_specs)} "
                  f"band min z {band_z:.3f}", flush=True)  # fmt: skip
        if phase["name"] == "hold" and sim_time > t_ramp + period and moved < hold_tolerance:
            phase["name"], phase["t_release"] = "release", float(sim_time)
            up_before_release = ribbons_up()
        elif phase["name"] == "release" and sim_time >= phase["t_release"] + t_release_span:
            phase["name"] = "relax"
        elif phase["name"] == "relax" and moved < tolerance:
            converged = True
            break
    t_loop = time.perf_counter() - t_loop0

    kinetic = ke_window if kinetic_relaxation else kinetic_energy()
    strain_energy = sum(float(r.compute_bending_energy() + r.compute_shear_energy())
                        for r in rods)  # fmt: skip
    # grip reactions: at rest, a clamped node's internal and joint forces are held by
    # the grip, which therefore exerts minus their sum on the sheet
    block.compute_internal_forces_and_torques(sim_time)
    f_joint = np.zeros_like(block.external_forces)
    network_joints.apply(f_joint, np.zeros_like(block.external_torques))
    reactions = {-1: np.zeros(3), 1: np.zeros(3)}
    for c in net.clamps:
        g = _offset(rods[c.rod].position_collection, block.position_collection) + c.node
        reactions[c.side] -= block.internal_forces[:, g] + f_joint[:, g]
    result = measure(net, rods, reactions)
    result.update(
        kind=kind,
        strain=strain,
        caps=caps,
        grip=grip,
        jaw_depth=jaw_depth,
        jaw=jaw,
        joints=joints,
        ribbon_elements=ribbon_elements,
        n_rods=len(rods),
        n_elements=int(sum(r.n_elems for r in rods)),
        n_joints=len(net.joints),
        n_clamped_nodes=len(net.clamps),
        grip_distance=net.x_span * (1.0 + strain),
        x_span=net.x_span,
        params={
            "youngs_modulus": E,
            "poisson": poisson,
            "thickness": t,
            "boundary_width": net.boundary_width,
            "stub_stiffening": stub_stiffening,
            "joint_stiffness": joint_stiffness,
            "imperfection": imperfection,
            "imperfection_force_per_length": q_imp,
            "damping": damping,
            "damping_rate": gamma,
            "cfl": cfl,
            "dt": dt,
            "density": rho,
            "lowest_period": period,
            "ramp_periods": ramp_periods,
            "tolerance": tolerance,
            "max_periods": max_periods,
            "reference_element_length": dl_ref,
            "mass_scaled_nodes": scaled,
        },  # fmt: skip
        steps=step,
        kinetic_resets=resets,
        phase=phase["name"],
        ribbons_up_before_release=up_before_release,
        release_time=phase["t_release"] if math.isfinite(phase["t_release"]) else None,
        joint_kernel_vs_fixedjoint=check_joint_kernel(network_joints),
        sim_time=float(sim_time),
        converged=converged,
        final_max_move_per_period=history[-1]["max_move_per_period"] if history else None,
        kinetic_energy_last_period_max=kinetic,
        strain_energy=strain_energy,
        kinetic_to_strain_energy=kinetic / strain_energy if strain_energy > 0 else None,
        wall_time_s=time.perf_counter() - t_wall0,
        setup_time_s=t_setup,
        loop_time_s=t_loop,
        history=history,
        # the deformed centre lines (mm), for plots and comparisons
        rods=[
            {
                "name": sp.name,
                "role": sp.role,
                "width": sp.width,
                "nodes": np.round(r.position_collection.T, 5).tolist(),
            }
            for sp, r in zip(net.rods, rods, strict=True)
        ],  # fmt: skip
    )
    return result


# --------------------------------------------------------------------------
# measurements
# --------------------------------------------------------------------------


def _increasing(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``x, y`` ordered by x, for :func:`numpy.interp`."""
    order = np.argsort(x, kind="stable")
    return x[order], y[order]


def _plane_curvature(points: np.ndarray) -> np.ndarray:
    """Unsigned curvature (1/mm) at the interior points of a 3D polyline (circumcircle)."""
    a, b, c = points[:-2], points[1:-1], points[2:]
    ab, bc, ca = b - a, c - b, a - c
    cross = np.linalg.norm(np.cross(ab, bc), axis=1)
    den = np.linalg.norm(ab, axis=1) * np.linalg.norm(bc, axis=1) * np.linalg.norm(ca, axis=1)
    return 2.0 * cross / den


def _deflection_up(pos: np.ndarray, spec: RodSpec) -> bool:
    """Whether the ribbon's largest deflection from its chord points up (+z)."""
    free = pos[spec.free]
    e = (free[-1] - free[0]) / np.linalg.norm(free[-1] - free[0])
    rel = free - free[0]
    dev = rel - np.outer(rel @ e, e)
    return bool(dev[int(np.argmax(np.linalg.norm(dev, axis=1))), 2] > 0.0)


def _ribbon_measure(
    pos: np.ndarray, kappa: np.ndarray, sigma_ax: np.ndarray, spec: RodSpec, t: float
) -> dict:
    """Apex, height above chord, tilt, bending strain and apex curvature of one ribbon."""
    free = pos[spec.free]  # (m, 3) nodes of the free length
    a, b = free[0], free[-1]
    chord = b - a
    c_len = float(np.linalg.norm(chord))
    e = chord / c_len
    rel = free - a
    dev = rel - np.outer(rel @ e, e)  # deflection from the chord
    dist = np.linalg.norm(dev, axis=1)
    i_apex = int(np.argmax(dist))
    # deflection plane: principal direction of the deflections
    _, _, vt = np.linalg.svd(dev, full_matrices=False)
    n = vt[0]
    if n @ dev[i_apex] < 0:
        n = -n
    tilt = math.degrees(math.atan2(n[2], n[0]))
    # curvature at the apex: circle through the apex and its neighbours two nodes away
    lo, hi = max(i_apex - 2, 0), min(i_apex + 2, len(free) - 1)
    kap = float(_plane_curvature(free[[lo, i_apex, hi]])[0]) if hi - lo == 4 else float("nan")
    # material curvature about d2 (the thin direction) on the free length
    k_free = kappa[1, spec.free.start : spec.free.stop - 1]
    k_in = kappa[0, spec.free.start : spec.free.stop - 1]
    z = free[:, 2]
    return {
        "x_flat": spec.meta.get("x"),
        "x_attach": float(0.5 * (a[0] + b[0])),
        "length": spec.meta.get("length"),
        "chord": c_len,
        "apex_z": float(z.max()),
        "apex_x": float(free[int(np.argmax(z)), 0]),
        "min_z": float(z.min()),
        "apex_height": float(dist[i_apex]),
        "tilt_deg": tilt,
        "bending_strain_max": float(0.5 * t * np.max(np.abs(k_free))),
        "inplane_bending_strain_max": float(0.5 * spec.width * np.max(np.abs(k_in))),
        "axial_strain_max": float(np.max(np.abs(sigma_ax[spec.free.start : spec.free.stop - 1]))),
        # signed like z'': negative where the ribbon humps upward (apex above the chord)
        "kappa_apex": -kap if n[2] > 0 else kap,
    }


def measure(
    net: Network, rods: list, reactions: dict[int, np.ndarray] | None = None
) -> dict[str, Any]:
    """Per-ribbon and band measurements of a relaxed network.

    Returns
    -------
    dict
        ``ribbons`` (list of dicts: x_flat, x_attach, length, chord, apex_z, apex_x,
        min_z, apex_height, tilt_deg, bending_strain_max, inplane_bending_strain_max,
        kappa_apex), ``band`` (max_lift, where, bending strains and where,
        half_width), ``gaussian_curvature`` (and its two factors), ``grip_force``
        (x reaction at the right and left grips, N), ``all_ribbons_up``.
    """
    t = net.thickness
    wb = net.boundary_width
    ribbons = []
    for spec, rod in zip(net.rods, rods, strict=True):
        if spec.role == "ribbon":
            ribbons.append(
                _ribbon_measure(rod.position_collection.T, rod.kappa,
                                rod.sigma[2] - rod.rest_sigma[2], spec, t)
            )  # fmt: skip

    band = {"max_lift": 0.0}
    best_out = best_in = -1.0
    y_max = -math.inf
    for spec, rod in zip(net.rods, rods, strict=True):
        if spec.role != "band":
            continue
        pos = rod.position_collection
        iz = int(np.argmax(np.abs(pos[2])))
        if abs(pos[2, iz]) > band["max_lift"]:
            band.update(max_lift=float(abs(pos[2, iz])), max_lift_z=float(pos[2, iz]),
                        max_lift_at=[float(pos[0, iz]), float(pos[1, iz])])  # fmt: skip
        dk = rod.kappa - rod.rest_kappa
        mid = pos[:, 1:-1]  # the Voronoi domains sit at the interior nodes
        i_out = int(np.argmax(np.abs(dk[1])))
        i_in = int(np.argmax(np.abs(dk[0])))
        if 0.5 * t * abs(dk[1, i_out]) > best_out:
            best_out = 0.5 * t * abs(dk[1, i_out])
            band.update(bending_strain_out=float(best_out),
                        bending_strain_out_at=[float(v) for v in mid[:, i_out]])  # fmt: skip
        if 0.5 * wb * abs(dk[0, i_in]) > best_in:
            best_in = 0.5 * wb * abs(dk[0, i_in])
            band.update(bending_strain_in=float(best_in),
                        bending_strain_in_at=[float(v) for v in mid[:, i_in]])  # fmt: skip
        y_max = max(y_max, float(np.max(np.abs(pos[1]))))
        ax = rod.sigma[2] - rod.rest_sigma[2]  # axial stretch strain of each element
        i_ax = int(np.argmax(np.abs(ax)))
        if abs(ax[i_ax]) > abs(band.get("axial_strain", 0.0)):
            centre = 0.5 * (pos[:, i_ax] + pos[:, i_ax + 1])
            band.update(axial_strain=float(ax[i_ax]),
                        axial_strain_at=[float(v) for v in centre])  # fmt: skip
    band["half_width"] = y_max + 0.5 * wb
    # the band's centre line where it crosses X = 0, each half (a lopsided sheet's differ)
    band["middle_y"] = sorted(
        float(np.interp(0.0, *_increasing(rod.position_collection[0], rod.position_collection[1])))
        for spec, rod in zip(net.rods, rods, strict=True)
        if spec.role == "band"
    )

    # Gaussian curvature at the centre: ribbon apex curvature x backbone curvature
    xs = np.array([r["x_attach"] for r in ribbons])
    order = np.argsort(np.abs(xs))
    d0 = abs(xs[order[0]])
    central = [i for i in order[:2] if abs(abs(xs[i]) - d0) < 1e-6 * (1.0 + d0)]
    k_rib = float(np.mean([ribbons[i]["kappa_apex"] for i in central]))
    n_fit = 5 if len(ribbons) % 2 else 6
    sel = np.sort(order[:n_fit])
    ax = np.array([ribbons[i]["apex_x"] for i in sel])
    az = np.array([ribbons[i]["apex_z"] for i in sel])
    c2, c1, _ = np.polyfit(ax, az, 2)
    k_back = float(2.0 * c2 / (1.0 + c1**2) ** 1.5)

    # grip reactions: the force each grip exerts on the sheet (from reactions)
    forces = {-1: np.zeros(3), 1: np.zeros(3)}
    for side, f in (reactions or {}).items():
        forces[side] = np.asarray(f, dtype=float)
    return {
        "ribbons": ribbons,
        "band": band,
        "kappa_ribbon_apex": k_rib,
        "kappa_backbone": k_back,
        "gaussian_curvature": k_rib * k_back,
        "central_ribbons": [int(i) for i in central],
        "backbone_ribbons": [int(i) for i in sel],
        "grip_force_right": [float(v) for v in forces[1]],
        "grip_force_left": [float(v) for v in forces[-1]],
        "grip_force_x": float(forces[1][0]),
        "all_ribbons_up": bool(all(r["apex_height"] > 0 and r["tilt_deg"] > 0 for r in ribbons)),
    }


# --------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------


def versions() -> dict[str, str]:
    """Versions of the interpreter and of the packages the engine runs on."""
    out = {"python": platform.python_version()}
    for name in ("pyelastica", "numba", "llvmlite", "numpy", "scipy", "shapely", "kirigami_cli"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


RIBBON_FIELDS = ["kind", "strain", "ribbon_elements", "index", "x_flat", "x_attach", "length",
                 "chord", "apex_z", "apex_x", "min_z", "apex_height", "tilt_deg",
                 "bending_strain_max", "inplane_bending_strain_max", "axial_strain_max",
                 "kappa_apex"]  # fmt: skip


def summary_row(res: dict[str, Any]) -> dict[str, Any]:
    """One line per run: central ribbon, ribbons nearest the grips, maxima, band, K, force."""
    rib = res["ribbons"]
    c = res["central_ribbons"][0]
    z = [r["apex_z"] for r in rib]
    b = res["band"]
    return {
        "kind": res["kind"], "strain": res["strain"], "caps": res["caps"], "grip": res["grip"],
        "jaw_depth": res["jaw_depth"], "jaw": res["jaw"],
        "ribbon_elements": res["ribbon_elements"], "n_ribbons": len(rib),
        "apex_z_central": rib[c]["apex_z"], "apex_height_central": rib[c]["apex_height"],
        "tilt_central": rib[c]["tilt_deg"],
        "apex_z_left_end": rib[0]["apex_z"], "apex_height_left_end": rib[0]["apex_height"],
        "tilt_left_end": rib[0]["tilt_deg"],
        "apex_z_right_end": rib[-1]["apex_z"], "apex_height_right_end": rib[-1]["apex_height"],
        "tilt_right_end": rib[-1]["tilt_deg"],
        "apex_z_max": max(z), "apex_z_min": min(z),
        "bending_strain_ribbon_max": max(r["bending_strain_max"] for r in rib),
        "band_max_lift": b["max_lift"], "band_max_lift_at": b.get("max_lift_at"),
        "band_bending_strain_out": b["bending_strain_out"],
        "band_bending_strain_out_at": b["bending_strain_out_at"],
        "band_bending_strain_in": b["bending_strain_in"],
        "band_bending_strain_in_at": b["bending_strain_in_at"],
        "band_axial_strain": b["axial_strain"], "band_axial_strain_at": b["axial_strain_at"],
        "half_width": b["half_width"], "kappa_ribbon_apex": res["kappa_ribbon_apex"],
        "kappa_backbone": res["kappa_backbone"], "K": res["gaussian_curvature"],
        "grip_force_x": res["grip_force_x"], "all_ribbons_up": res["all_ribbons_up"],
        "ribbons_up": sum(1 for r in rib if r["tilt_deg"] > 0.0),
        "ribbons_up_before_release": res["ribbons_up_before_release"],
        "converged": res["converged"], "steps": res["steps"],
        "kinetic_to_strain_energy": res["kinetic_to_strain_energy"],
        "wall_time_s": res["wall_time_s"],
    }  # fmt: skip


def _write(out: Path, results: list[dict[str, Any]], stem: str) -> None:
    out.mkdir(parents=True, exist_ok=True)
    with open(out / f"{stem}_ribbons.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=RIBBON_FIELDS)
        w.writeheader()
        for res in results:
            for i, r in enumerate(res["ribbons"]):
                row = {k: r.get(k) for k in RIBBON_FIELDS}
                row.update(kind=res["kind"], strain=res["strain"], index=i,
                           ribbon_elements=res["ribbon_elements"])  # fmt: skip
                w.writerow(row)
    rows = [summary_row(r) for r in results]
    with open(out / f"{stem}_summary.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    with open(out / f"{stem}.json", "w") as fh:
        json.dump({"versions": versions(), "runs": results}, fh, indent=1)


def _value(text: str) -> Any:
    """A command-line option value: int, float or string."""
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _run(job: dict[str, Any]) -> dict[str, Any]:
    """One simulation from a job dict (``kind``, ``strain`` and keyword arguments)."""
    job = dict(job)
    res = simulate(job.pop("kind"), job.pop("strain"), **job)
    print(json.dumps(summary_row(res)), flush=True)
    return res


def run_jobs(jobs: list[dict[str, Any]], workers: int) -> list[dict[str, Any]]:
    """Run simulations, ``workers`` at a time in separate processes (numba is single-threaded)."""
    if workers <= 1 or len(jobs) <= 1:
        return [_run(j) for j in jobs]
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_run, jobs))


def main(argv: list[str] | None = None) -> int:
    """Run the Fig. 1 sheets and, optionally, the mesh convergence check; write CSV/JSON.

    Writes ``engine_fig1.json`` (everything, with the package versions),
    ``engine_fig1_summary.csv`` (one line per sheet) and ``engine_fig1_ribbons.csv``
    (one line per ribbon) into ``--out``; likewise ``engine_convergence*`` for the
    circle at 0.30 at the ``--convergence`` element counts, and ``engine_variants*``
    for ``--variants``.
    """
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/validation"))
    ap.add_argument("--kinds", default="circle,square,biconcave")
    ap.add_argument("--ribbon-elements", type=int, default=16)
    ap.add_argument("--caps", default="grillage", choices=["grillage", "none"])
    ap.add_argument("--grip", default="clamp", choices=["clamp", "hinge"])
    ap.add_argument(
        "--convergence",
        default="",
        help="comma-separated element counts for the circle at 0.30, e.g. 12,16,24",
    )
    ap.add_argument(
        "--variants",
        default="",
        help="comma-separated KIND:OPTION=VALUE runs, e.g. biconcave:grip=hinge,circle:caps=none",
    )
    ap.add_argument(
        "--sheet",
        default="",
        help="a target file (TOML, the paper's sheet) to run instead, designed by the affine map",
    )
    ap.add_argument("--strain", type=float, help="with --sheet: the strain (its eps_re)")
    ap.add_argument("--jaw-depth", type=float, default=1.5)
    ap.add_argument("--lateral", type=float, default=0.0, help="with --sheet: a sideways nudge")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--progress", action="store_true")
    args = ap.parse_args(argv)  # fmt: skip

    print("versions:", json.dumps(versions()), flush=True)
    base = {"ribbon_elements": args.ribbon_elements, "caps": args.caps, "grip": args.grip,
            "progress": args.progress, "jaw_depth": args.jaw_depth}  # fmt: skip
    if args.sheet:
        if args.strain is None:
            ap.error("--sheet needs --strain")
        res = _run(dict(base, kind=args.sheet, strain=args.strain, lateral=args.lateral))
        _write(args.out, [res], f"engine_{Path(args.sheet).stem}")
        print("band's centre line at x = 0 (y, mm):", res["band"]["middle_y"])
        return 0
    jobs = [dict(base, kind=k, strain=FIG1_STRAINS[k]) for k in args.kinds.split(",") if k]
    conv_n = [int(v) for v in args.convergence.split(",") if v]
    conv_jobs = [dict(base, kind="circle", strain=FIG1_STRAINS["circle"], ribbon_elements=n)
                 for n in conv_n]  # fmt: skip
    var_jobs = []
    for item in [v for v in args.variants.split(",") if v]:
        kind, _, opts = item.partition(":")
        extra = {}
        for opt in opts.split("+"):
            key, _, value = opt.partition("=")
            extra[key] = _value(value)
        var_jobs.append(dict(base, kind=kind, strain=FIG1_STRAINS[kind], **extra))
    # the convergence runs that repeat a Fig. 1 run are not run twice
    todo = jobs + [j for j in conv_jobs if j not in jobs] + var_jobs
    results = run_jobs(todo, args.jobs)
    done = list(zip(todo, results, strict=True))

    def pick(wanted: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [next(r for j, r in done if j == w) for w in wanted]

    for stem, wanted in (("engine_fig1", jobs), ("engine_convergence", conv_jobs),
                         ("engine_variants", var_jobs)):  # fmt: skip
        if wanted:
            _write(args.out, pick(wanted), stem)
    if conv_jobs:
        rows = [summary_row(r) for r in pick(conv_jobs)]
        print("convergence (circle, 0.30):")
        for r in rows:
            print(f"  n={r['ribbon_elements']:3d}  apex z centre {r['apex_z_central']:.4f}  "
                  f"height centre {r['apex_height_central']:.4f}  apex z end "
                  f"{r['apex_z_left_end']:.4f}  K {r['K']:.5f}  steps {r['steps']}  "
                  f"wall {r['wall_time_s']:.0f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
