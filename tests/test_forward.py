"""Forward model: the paper's three basic shapes, sequential buckling, and the
invariants of the energy model (inextensible boundary, grips, symmetry,
convergence), straight end edges as ribbons, plus the mesh / profile / PNG
outputs."""

from __future__ import annotations

import dataclasses
import io

import ezdxf
import numpy as np
import pytest
from conftest import DESIGNS, count_solves
from shapely.geometry import LineString

from kirigami_cli.defaults import BOUNDARY_SAMPLES
from kirigami_cli.design.pipeline import make_design
from kirigami_cli.design.verify import TargetShape, compare
from kirigami_cli.errors import DesignError, InputError, KirigamiError
from kirigami_cli.geometry.outline import upper_half
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.io.dxf_import import read_precursor_dxf
from kirigami_cli.io.export.mesh import obj_string, ply_string, stl_string
from kirigami_cli.io.export.prediction import prediction_png, profiles_csv
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics import (
    boundary,
    buckling,
    elastica,
    equilibrium,
    forward,
    ribbon_energy,
    surface,
)

SHEET = forward.PAPER_SHEET

#: The Fig. 1 square and biconcave sheets reach the paper's strains only with
#: their straight end edges in the in-plane boundary, bending about the grips
#: (the default): as end-edge ribbons held at the grips' x their straight
#: (square) or short (biconcave) top and bottom edges cannot take up the stretch
#: (see test_basic_sheets_cannot_stretch_with_end_edge_ribbons).
FIG1 = {**SHEET, "end_edges": "boundary"}

#: Straight end edges as ribbons between their corners.
RIBBON = {"end_edges": "ribbon"}


def normalised_k(p: forward.Prediction, precursor) -> float:
    return p.gaussian_curvature * (0.5 * precursor.size[0]) ** 2


@pytest.fixture(scope="module")
def circle():
    return forward.basic_precursor("circle")


@pytest.fixture(scope="module")
def square():
    return forward.basic_precursor("square")


@pytest.fixture(scope="module")
def biconcave():
    return forward.basic_precursor("biconcave")


@pytest.fixture(scope="module")
def circle_energy(circle):
    return forward.predict(circle, 0.30, **SHEET)


# -- Fig. 1: the sign of K follows the sign of the boundary curvature ---------


@pytest.mark.parametrize("model", ["energy", "kinematic"])
def test_circle_becomes_a_dome(circle, model):
    p = forward.predict(circle, 0.30, model=model, **SHEET)
    assert p.gaussian_curvature > 0.0
    assert p.curvature_sign == 1
    assert np.all(p.buckled)


@pytest.mark.parametrize("model", ["energy", "kinematic"])
def test_square_becomes_a_cylinder(square, circle, model):
    p = forward.predict(square, 0.65, model=model, **FIG1)
    dome = forward.predict(circle, 0.30, model=model, **SHEET)
    assert p.curvature_sign == 0
    assert abs(normalised_k(p, square)) < 0.05 * normalised_k(dome, circle)
    assert np.all(p.buckled)


@pytest.mark.parametrize("model", ["energy", "kinematic"])
def test_biconcave_becomes_a_saddle(biconcave, model):
    p = forward.predict(biconcave, 1.47, model=model, **FIG1)
    assert p.gaussian_curvature < 0.0
    assert p.curvature_sign == -1


def test_kinematic_model_shares_one_m_and_keeps_boundary_length(circle):
    p = forward.predict(circle, 0.2, model="kinematic", **SHEET)
    assert np.ptp(p.m) < 1e-14
    ref = boundary.reference(circle, BOUNDARY_SAMPLES)
    ring = np.vstack([p.boundary, p.boundary[:1]])
    length = np.hypot(*np.diff(ring, axis=0).T).sum()
    assert length == pytest.approx(ref.upper.length + ref.lower.length, rel=1e-12)
    assert p.grip_distance == pytest.approx(1.2 * circle.size[0], rel=1e-12)
    np.testing.assert_allclose(p.chord, p.boundary_scale * p.length, rtol=1e-12)


def test_kinematic_model_refuses_unreachable_strain(circle):
    with pytest.raises(DesignError, match="beyond what the kinematic model can represent"):
        forward.predict(circle, 0.9, model="kinematic", **SHEET)


def test_energy_model_refuses_strain_past_a_straight_boundary(circle):
    with pytest.raises(DesignError, match="pulled straight"):
        forward.predict(circle, 0.9, **SHEET)


# -- Fig. 2: sequential buckling of the biconcave sheet ------------------------


@pytest.fixture(scope="module")
def biconcave_sequence(biconcave):
    return buckling.buckling_sequence(biconcave, 1.2, steps=24, **FIG1)


def test_biconcave_buckles_from_the_grips_inwards(biconcave_sequence):
    seq = biconcave_sequence
    assert not np.any(np.isnan(seq.onset))
    centre = 0.5 * (seq.ribbon_x.min() + seq.ribbon_x.max())
    left = seq.ribbon_x < centre
    right = ~left
    # ribbons nearer the centre buckle no earlier than those nearer the grips
    assert np.all(np.diff(seq.onset[left]) >= -1e-9)
    assert np.all(np.diff(seq.onset[right]) <= 1e-9)
    central = np.argsort(np.abs(seq.ribbon_x - centre))[:2]
    assert np.all(seq.onset[central] == pytest.approx(seq.onset.max(), abs=0.05))
    assert seq.onset.min() < 0.1 < 0.6 < seq.critical_strain


def test_critical_strain_separates_flat_and_buckled_centre(biconcave, biconcave_sequence):
    eps_c = biconcave_sequence.critical_strain
    centre = int(np.argmax(biconcave_sequence.onset))
    before, after = forward.sweep(biconcave, [eps_c - 0.01, eps_c + 0.01], **FIG1)
    assert not before.buckled[centre]
    assert after.buckled[centre]
    # below eps_c the flat centre carries no Gaussian curvature
    assert before.gaussian_curvature == pytest.approx(0.0, abs=1e-12)
    # the concave boundary above the centre has been pulled (at least) straight:
    # the taut central ribbons hold it up while their neighbours pull it down
    assert after.boundary_curvature_flat < 0.0
    assert after.boundary_curvature > -0.2 * abs(after.boundary_curvature_flat)


# -- energy-model invariants ---------------------------------------------------


def test_boundary_segments_keep_their_length(circle_energy, circle):
    ref = boundary.reference(circle, BOUNDARY_SAMPLES)
    ring = np.vstack([circle_energy.boundary, circle_energy.boundary[:1]])
    seg = np.hypot(*np.diff(ring, axis=0).T)
    expected = np.concatenate([ref.lower.h, ref.upper.h[::-1]])
    np.testing.assert_allclose(seg, expected, rtol=0.0, atol=1e-9)


def test_grip_distance_and_chords(circle_energy, circle):
    p = circle_energy
    assert p.grip_distance == pytest.approx(1.3 * circle.size[0], abs=1e-9)
    assert np.all(p.chord <= p.length)
    np.testing.assert_allclose(
        np.linalg.norm(p.ribbon_top - p.ribbon_bottom, axis=1)[p.buckled],
        p.chord[p.buckled],
        rtol=1e-12,
    )


def test_mirror_symmetric_sheet_gives_mirror_symmetric_ribbons(circle_energy):
    p = circle_energy
    np.testing.assert_allclose(p.m, p.m[::-1], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(p.tilt + p.tilt[::-1], np.pi, atol=1e-6)
    # a dome's ribbons lean outwards
    left = p.ribbon_x < 0.0
    assert np.all(p.tilt[left] > 0.5 * np.pi)


def test_general_two_half_solver_matches_the_symmetric_one(circle):
    ref = boundary.reference(circle, 48)
    assert ref.symmetric
    general = dataclasses.replace(ref, symmetric=False)
    bb = SHEET["youngs_modulus"] * SHEET["thickness"] * circle.boundary_width**3 / 12.0
    bd = np.asarray(ribbon_energy.bending_stiffness(3500.0, 0.38, 0.127, ref.widths))
    results = []
    for r in (ref, general):
        solver = equilibrium.EnergySolver(r, bb, bd)
        cfg = None
        for eps in (0.1, 0.2):
            cfg = solver.solve(eps, None if cfg is None else cfg.theta)
        results.append(np.linalg.norm(cfg.top - cfg.bottom, axis=1))
    np.testing.assert_allclose(results[1], results[0], rtol=1e-6)


def test_refining_the_boundary_converges(circle):
    centre = len(circle.ribbons) // 2
    ms = [
        forward.predict(circle, 0.25, boundary_samples=n, **SHEET).m[centre]
        for n in (24, 48, 96, 192)
    ]
    steps = np.abs(np.diff(ms))
    assert steps[1] < 0.6 * steps[0]
    assert steps[2] < 0.6 * steps[1]
    assert steps[2] < 1e-3 * ms[-1]


def test_sweep_continues_and_matches_predict(circle):
    strains = [0.05, 0.15, 0.25]
    path = forward.sweep(circle, strains, **SHEET)
    assert [p.strain for p in path] == strains
    energies = [p.energy for p in path]
    assert energies == sorted(energies)
    again = forward.predict(circle, 0.25, start=path[1], **SHEET)
    np.testing.assert_allclose(again.m, path[2].m, rtol=1e-6, atol=1e-9)


def test_a_neighbouring_sheets_equilibrium_starts_the_same_equilibrium(circle, monkeypatch):
    # the optimizer's finite differences start each trial from the base sheet's
    # equilibrium: the trial must land where a solve from the flat sheet lands
    # (its deviation far below the step's effect), in fewer solves
    x, y = circle.outline.T
    widened = np.column_stack([x, y * (1.0 + 1e-3 * np.cos(x / 9.0))])
    trial = build_precursor(
        widened,
        circle.ribbon_width,
        circle.cut_width,
        circle.boundary_width,
        slit_x=np.array([s.x for s in circle.slits]),
    )
    base = forward.predict(circle, 0.30, **SHEET)
    solves = count_solves(monkeypatch)
    flat = forward.predict(trial, 0.30, **SHEET)
    from_flat = len(solves)
    warm = forward.predict(trial, 0.30, start=base, **SHEET)
    assert len(solves) - from_flat < from_flat
    step = np.max(np.abs(flat.apex_height - base.apex_height))
    assert step > 1e-4
    np.testing.assert_allclose(warm.apex_height, flat.apex_height, rtol=0, atol=1e-3 * step)
    np.testing.assert_allclose(warm.boundary, flat.boundary, rtol=0, atol=1e-3 * step)


def test_asymmetric_sheet_is_solved_with_both_halves():
    # an egg: circular top, flatter bottom
    t = np.linspace(0.0, 2.0 * np.pi, 400, endpoint=False)
    y = np.where(np.sin(t) > 0, 15.0, 10.0) * np.sin(t)
    pre = build_precursor(np.column_stack([15.0 * np.cos(t), y]), 1.5, 0.2, 1.0)
    ref = boundary.reference(pre, 64)
    assert not ref.symmetric
    p = forward.predict(pre, 0.2, boundary_samples=64, **SHEET)
    assert p.grip_distance == pytest.approx(1.2 * pre.size[0], abs=1e-9)
    assert np.all(p.chord <= p.length) and np.all(p.buckled)
    assert p.gaussian_curvature > 0.0


def test_peak_bending_strain_is_the_largest_ribbon_strain(circle_energy):
    p = circle_energy
    expected = np.max(elastica.peak_bending_strain(p.m, p.length, SHEET["thickness"]))
    assert p.peak_bending_strain == pytest.approx(expected, rel=1e-12)
    assert 0.0 < p.peak_bending_strain < 0.03


# -- straight end edges: ribbons between their corners --------------------------


def rectangle(width, height, n_edge=1):
    """A CCW rectangle centred on the origin, each end edge split into n_edge pieces."""
    ys = np.linspace(-0.5 * height, 0.5 * height, n_edge + 1)
    right = np.column_stack([np.full(n_edge + 1, 0.5 * width), ys])
    left = np.column_stack([np.full(n_edge + 1, -0.5 * width), ys[::-1]])
    return np.vstack([right, left])


@pytest.fixture(scope="module")
def vase():
    """The bundled vase design: affine map, outline closed by straight end edges."""
    return make_design(load_target(DESIGNS / "vase.toml"))


@pytest.fixture(scope="module")
def vase_kwargs(vase):
    sheet = vase.target.sheet
    return {
        "youngs_modulus": sheet.material.youngs_modulus,
        "poisson": sheet.material.poisson,
        "thickness": sheet.thickness,
    }


@pytest.fixture(scope="module")
def vase_energy(vase, vase_kwargs):
    return forward.predict(vase.precursor, vase.mapping.eps_re, **RIBBON, **vase_kwargs)


@pytest.fixture(scope="module")
def vase_kinematic(vase, vase_kwargs):
    return forward.predict(
        vase.precursor, vase.mapping.eps_re, model="kinematic", **RIBBON, **vase_kwargs
    )


def test_end_edges_are_found_however_they_are_drawn(square, biconcave, circle, vase):
    w_b = 0.75
    assert boundary.end_edges(square.outline, w_b) == ((-15.0, 15.0), (-15.0, 15.0))
    assert boundary.end_edges(biconcave.outline, w_b) == ((-22.5, 22.5), (-22.5, 22.5))
    assert boundary.end_edges(circle.outline, w_b) == (None, None)
    droplet = make_design(load_target(DESIGNS / "droplet.toml")).precursor
    assert boundary.end_edges(droplet.outline, droplet.boundary_width) == (None, None)
    # inverse.close_upper_half: one segment across y = 0 at each end
    pre = vase.precursor
    left, right = boundary.end_edges(pre.outline, pre.boundary_width)
    assert left == pytest.approx((-9.4414, 9.4414), abs=1e-4)
    assert right == pytest.approx((-14.6225, 14.6225), abs=1e-4)
    # a DXF edge drawn as several collinear pieces, or leaning by 0.015 mm over 20 mm
    assert boundary.end_edges(rectangle(30.0, 20.0, 3), 1.0) == ((-10.0, 10.0), (-10.0, 10.0))
    lean = rectangle(30.0, 20.0)
    lean[1, 0] += 0.015
    assert boundary.end_edges(lean, 1.0) == ((-10.0, 10.0), (-10.0, 10.0))
    lean[1, 0] += 0.05  # a 0.2 deg taper is no longer perpendicular to X
    assert boundary.end_edges(lean, 1.0)[1] is None
    # rounded ends (a DXF stadium), and a straight part no longer than 2 w_b
    t = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 60)
    cap = np.column_stack([10.0 * np.cos(t), 10.0 * np.sin(t)])
    stadium = np.vstack([cap + [15.0, 0.0], -cap - [15.0, 0.0]])
    assert boundary.end_edges(stadium, 1.0) == (None, None)
    assert boundary.end_edges(rectangle(30.0, 1.9), 1.0) == (None, None)


def barrel_dxf(angle_deg: float) -> str:
    """A hand-drawn barrel, turned by ``angle_deg``: LINE end edges, ARC top and bottom."""
    a = np.radians(angle_deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])

    def p(x, y):
        return tuple(rot @ [x, y])

    doc = ezdxf.new("R2000")
    doc.header["$INSUNITS"] = 4
    msp = doc.modelspace()
    # arcs through (+-20, 8) and (0, +-14): sag 6 over a half-chord of 20
    r = (20.0**2 + 6.0**2) / (2.0 * 6.0)
    yc = 14.0 - r
    phi = np.degrees(np.arcsin(20.0 / r))
    msp.add_line(p(20.0, -8.0), p(20.0, 8.0))
    msp.add_arc(p(0.0, yc), r, 90.0 - phi + angle_deg, 90.0 + phi + angle_deg)
    msp.add_line(p(-20.0, 8.0), p(-20.0, -8.0))
    msp.add_arc(p(0.0, -yc), r, 270.0 - phi + angle_deg, 270.0 + phi + angle_deg)
    for x in np.arange(-17.0, 17.1, 1.7):
        half = np.sqrt(r * r - x * x) + yc - 1.0
        msp.add_line(p(x, -half), p(x, half))
    buf = io.StringIO()
    doc.write(buf)
    return buf.getvalue()


@pytest.mark.parametrize("angle", [0.0, 30.0])
def test_hand_drawn_dxf_end_edges_become_ribbons(angle):
    pre = read_precursor_dxf(barrel_dxf(angle), cut_width=0.2, boundary_width=1.0)
    spans = boundary.end_edges(pre.outline, pre.boundary_width)
    assert all(s is not None and s[1] - s[0] == pytest.approx(16.0, abs=1e-6) for s in spans)
    p = forward.predict(pre, 0.04, boundary_samples=64, **RIBBON, **SHEET)
    assert p.m.size == len(pre.ribbons) + 2 and p.end_edge[[0, -1]].all()
    assert p.grip_distance == pytest.approx(1.04 * pre.size[0], abs=1e-9)
    q = forward.predict(pre, 0.04, model="kinematic", boundary_samples=64, **RIBBON, **SHEET)
    np.testing.assert_allclose(q.chord, q.boundary_scale * q.length, rtol=1e-12)


def test_an_end_edge_becomes_a_ribbon_between_its_corners(vase, vase_energy):
    pre = vase.precursor
    ref = boundary.reference(pre, BOUNDARY_SAMPLES, end_edge_ribbons=True)
    n = len(pre.ribbons)
    assert ref.edges == (True, True) and ref.symmetric
    assert ref.n_ribbons == n + 2
    assert list(np.flatnonzero(ref.end_edge)) == [0, n + 1]
    w_b = pre.boundary_width
    np.testing.assert_allclose(ref.widths[ref.end_edge], w_b)
    # the halves run corner to corner; each edge's ribbon joins the halves' ends
    for k, end in ((0, 0), (n + 1, -1)):
        top, bottom = ref.upper.points[end], ref.lower.points[end]
        assert top[0] == bottom[0] == ref.ribbon_x[k] == ref.grips[min(k, 1), 0]
        assert ref.lengths[k] == pytest.approx(top[1] - bottom[1], abs=1e-12)
    # lengths at the centre line (outline inset by w_b / 2, mitre joins, as the
    # boundary ribbon): shorter than the outline's edge by (w_b / 2) cot(alpha / 2)
    # at a corner of interior angle alpha, 0.34 w_b at the obtuse base, 2.2 w_b
    # at the acute lip of the mouth
    assert ref.grips[:, 0] == pytest.approx([pre.bounds[0] + 0.5 * w_b, pre.bounds[2] - 0.5 * w_b])
    centre_line = pre.polygon.buffer(-0.5 * w_b, join_style="mitre", mitre_limit=10.0).exterior
    spans = boundary.end_edges(pre.outline, w_b)
    for k, x, (lo, hi), shorter in zip(
        (0, n + 1), ref.grips[:, 0], spans, (0.34, 2.2), strict=True
    ):
        edge = centre_line.intersection(LineString([(x, -100.0), (x, 100.0)]))
        assert ref.lengths[k] == pytest.approx(edge.length, abs=1e-9)
        assert (hi - lo - ref.lengths[k]) / w_b == pytest.approx(shorter, abs=0.05)
    # the prediction lists them with the discrete ribbons, in order of x
    p = vase_energy
    assert p.m.size == n + 2 and list(np.flatnonzero(p.end_edge)) == [0, n + 1]
    assert np.all(np.diff(p.ribbon_x) > 0.0)
    np.testing.assert_allclose(p.length, ref.lengths)
    np.testing.assert_allclose(p.tilt[p.end_edge], 0.5 * np.pi)
    # end_edges="boundary", the default, is the previous model: no end-edge ribbons
    old = boundary.reference(pre, BOUNDARY_SAMPLES)
    assert old.n_ribbons == n and not np.any(old.end_edge)
    assert old.upper.points[0, 1] == pytest.approx(0.0, abs=1e-12)


def test_kinematic_end_edges_shrink_like_the_ribbons(vase, vase_kinematic):
    p = vase_kinematic
    ref = boundary.reference(vase.precursor, BOUNDARY_SAMPLES, True)
    np.testing.assert_allclose(p.chord, p.boundary_scale * p.length, rtol=1e-12)
    edge = p.end_edge
    np.testing.assert_allclose(
        p.ribbon_top[edge, 1] - p.ribbon_bottom[edge, 1],
        p.boundary_scale * ref.lengths[edge],
        rtol=1e-12,
    )
    # the preserved length is that of the halves between the corners only
    ring = np.vstack([p.boundary, p.boundary[:1]])
    seg = np.hypot(*np.diff(ring, axis=0).T)
    keep = np.setdiff1d(np.arange(seg.size), p.end_edge_segments)
    assert seg[keep].sum() == pytest.approx(ref.upper.length + ref.lower.length, rel=1e-12)
    np.testing.assert_allclose(seg[list(p.end_edge_segments)], p.chord[edge][::-1], rtol=1e-12)
    # corners at the grips' x, chord along Y, symmetric about the grip axis
    np.testing.assert_allclose(p.ribbon_top[edge, 0], p.ribbon_bottom[edge, 0], atol=1e-12)
    np.testing.assert_allclose(p.ribbon_top[edge, 1], -p.ribbon_bottom[edge, 1], atol=1e-12)
    size = vase.precursor.size[0]
    assert p.grip_distance == pytest.approx((1.0 + vase.mapping.eps_re) * size, rel=1e-12)


def test_energy_model_invariants_with_end_edges(vase, vase_energy):
    p = vase_energy
    ref = boundary.reference(vase.precursor, BOUNDARY_SAMPLES, True)
    ring = np.vstack([p.boundary, p.boundary[:1]])
    seg = np.hypot(*np.diff(ring, axis=0).T)
    keep = np.setdiff1d(np.arange(seg.size), p.end_edge_segments)
    expected = np.concatenate([ref.lower.h, ref.upper.h[::-1]])
    np.testing.assert_allclose(seg[keep], expected, rtol=0.0, atol=1e-9)
    size = vase.precursor.size[0]
    assert p.grip_distance == pytest.approx((1.0 + vase.mapping.eps_re) * size, abs=1e-9)
    assert np.all(p.chord <= p.length)
    edge = p.end_edge
    np.testing.assert_allclose(p.ribbon_top[edge, 0], p.ribbon_bottom[edge, 0], atol=1e-12)
    # mirror symmetry about the grip axis
    np.testing.assert_allclose(p.ribbon_top[:, 1], -p.ribbon_bottom[:, 1], atol=1e-12)
    np.testing.assert_allclose(p.ribbon_top[:, 0], p.ribbon_bottom[:, 0], atol=1e-12)


def test_general_solver_with_end_edges_matches_the_symmetric_one(vase):
    ref = boundary.reference(vase.precursor, 48, True)
    general = dataclasses.replace(ref, symmetric=False)
    bb = SHEET["youngs_modulus"] * SHEET["thickness"] * vase.precursor.boundary_width**3 / 12.0
    bd = np.asarray(ribbon_energy.bending_stiffness(3500.0, 0.38, 0.127, ref.widths))
    chords = []
    for r in (ref, general):
        solver = equilibrium.EnergySolver(r, bb, bd)
        cfg = None
        for eps in (0.05, vase.mapping.eps_re):
            cfg = solver.solve(eps, None if cfg is None else cfg.state)
        chords.append(np.linalg.norm(cfg.top - cfg.bottom, axis=1))
        # corners at the grip's x, symmetric about the grip axis
        assert cfg.upper[0, 0] == pytest.approx(cfg.lower[0, 0], abs=1e-12)
        assert cfg.upper[-1, 1] + cfg.lower[-1, 1] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(chords[1], chords[0], rtol=1e-6)


def test_asymmetric_sheet_with_end_edges():
    # straight ends, a higher top than bottom: solved with both halves
    x = np.linspace(0.0, 40.0, 161)
    top = np.column_stack([x, 8.0 + 12.0 * np.sin(np.pi * x / 40.0)])
    bottom = np.column_stack([x, -(8.0 + 9.0 * np.sin(np.pi * x / 40.0))])
    pre = build_precursor(np.vstack([bottom, top[::-1]]), 1.5, 0.2, 0.75)
    ref = boundary.reference(pre, 64, True)
    assert ref.edges == (True, True) and not ref.symmetric
    p = forward.predict(pre, 0.1, boundary_samples=64, **RIBBON, **SHEET)
    assert p.grip_distance == pytest.approx(1.1 * pre.size[0], abs=1e-9)
    assert np.all(p.chord <= p.length) and p.gaussian_curvature > 0.0
    top_e, bottom_e = p.ribbon_top[p.end_edge], p.ribbon_bottom[p.end_edge]
    np.testing.assert_allclose(top_e[:, 0], bottom_e[:, 0], atol=1e-9)
    np.testing.assert_allclose(0.5 * (top_e[:, 1] + bottom_e[:, 1]), ref.grips[:, 1], atol=1e-9)


def test_vase_verification_with_end_edge_ribbons(vase, vase_kwargs, vase_kinematic, vase_energy):
    """The affine vase against its target, end edges as boundary (default) and as ribbons.

    With end-edge ribbons the kinematic model makes the inverse mapping's
    assumption (the end edges shrink like the ribbons) and reproduces the target
    to ~1 % of its length. In the energy model the buckled ribbons push the halves
    apart, and with the corners free in Y only taut members can hold them: the
    end edges become taut ties (the sheet's ends stay flat) while the inner
    ribbons buckle more.
    """
    mp = vase.mapping
    target = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    errors = {}
    for model, new in (("kinematic", vase_kinematic), ("energy", vase_energy)):
        old = forward.predict(
            vase.precursor, mp.eps_re, model=model, end_edges="boundary", **vase_kwargs
        )
        errors[model] = (compare(target, old).error, compare(target, new).error)
    before, after = errors["kinematic"]
    assert before.backbone_max > 5.0
    assert after.backbone_max < 0.2 * before.backbone_max
    assert after.backbone_rms < 0.1 * before.backbone_rms
    before, after = errors["energy"]
    assert after.backbone_rms < 0.9 * before.backbone_rms
    np.testing.assert_allclose(vase_energy.chord[vase_energy.end_edge], vase_energy.length[[0, -1]])
    assert not np.any(vase_energy.buckled[vase_energy.end_edge])


def test_basic_sheets_cannot_stretch_with_end_edge_ribbons(square, biconcave):
    # straight top and bottom edges between corners held at the grips' x
    assert boundary.reference(square, 64, True).max_strain() == pytest.approx(0.0, abs=1e-12)
    assert boundary.reference(biconcave, 64, True).max_strain() < 0.3
    with pytest.raises(DesignError, match="end_edges='boundary'"):
        forward.predict(square, 0.65, **RIBBON, **SHEET)
    with pytest.raises(DesignError, match="end_edges='boundary'"):
        forward.predict(biconcave, 1.47, model="kinematic", **RIBBON, **SHEET)
    # the default keeps them in the in-plane boundary
    assert forward.DEFAULT_END_EDGES == "boundary"
    assert not np.any(forward.predict(square, 0.3, **SHEET).end_edge)


def test_mesh_leaves_the_flat_strip_off_the_end_edges(vase_energy):
    p = vase_energy
    verts, faces = p.surface_mesh(samples=9)
    n, ring = p.m.size, len(p.boundary)
    assert len(p.end_edge_segments) == 2
    ribbons_and_strip = n * 9 * 2 + 2 * ring
    assert faces[: n * 8 * 2 + 2 * (ring - 2)].max() < ribbons_and_strip
    # then the solid ends: flat, at the sheet's two ends only
    caps = verts[ribbons_and_strip:]
    assert caps.size and np.all(caps[:, 2] == 0.0)
    inner = ~p.end_edge
    x_from = p.ribbon_x[inner].min()
    x_to = p.ribbon_x[inner].max()
    assert np.all((caps[:, 0] < x_from) | (caps[:, 0] > x_to))
    assert caps[:, 0].min() < x_from and caps[:, 0].max() > x_to
    front = p.front_profile()
    assert front.shape == (n, 2)
    assert front[0, 0] == pytest.approx(p.ribbon_x[0]) and front[-1, 0] == pytest.approx(
        p.ribbon_x[-1]
    )
    # the side view stays on a discrete ribbon
    side = p.side_profile(21)
    inner = np.where(p.end_edge, 0.0, p.length)
    assert np.ptp(side[:, 0]) == pytest.approx(p.chord[np.argmax(inner)], rel=1e-9)


# -- tilt model ----------------------------------------------------------------


def test_tilt_matches_the_closed_form_and_falls_back_where_the_boundary_is_steep():
    m = np.array([0.2, 0.2, 0.2])
    beta = np.array([0.0, 0.5, 1.4])  # boundary tangent angle from X, at the top end
    top = np.column_stack([np.zeros(3), np.full(3, 5.0)])
    bottom = np.column_stack([np.zeros(3), np.full(3, -5.0)])
    t_top = np.column_stack([np.cos(beta), np.sin(beta)])
    t_bot = np.column_stack([np.cos(beta), -np.sin(beta)])
    alpha, fallback = surface.tilt(top, bottom, t_top, t_bot, m)
    # valid where cos^2 beta >= m: 1 - cos psi = 2m / cos^2 beta, tan a1 = cot(psi/2) / sin beta
    assert list(fallback) == [False, False, True]
    assert alpha[0] == pytest.approx(0.5 * np.pi)
    psi = np.arccos(1.0 - 2.0 * m[1] / np.cos(beta[1]) ** 2)
    expected = np.pi - np.arctan(1.0 / np.tan(0.5 * psi) / np.sin(beta[1]))
    assert alpha[1] == pytest.approx(expected, rel=1e-12)
    assert alpha[2] == pytest.approx(np.pi)  # laid outwards, the limit of the formula
    # continuity at the breakdown: just inside it the tilt is already near the limit
    edge = np.arccos(np.sqrt(0.2)) - 1e-6
    a_edge, f_edge = surface.tilt(
        top[:1], bottom[:1], [[np.cos(edge), np.sin(edge)]], [[np.cos(edge), -np.sin(edge)]], m[:1]
    )
    assert not f_edge[0] and a_edge[0] > np.pi - 0.01


def test_unbuckled_ribbons_stand_upright():
    alpha, fallback = surface.tilt(
        np.array([[0.0, 5.0]]), np.array([[0.0, -5.0]]), [[1.0, 0.3]], [[1.0, -0.3]], np.zeros(1)
    )
    assert alpha[0] == pytest.approx(0.5 * np.pi) and not fallback[0]


# -- inputs ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"strain": -0.1}, "strain must be finite"),
        ({"strain": float("nan")}, "strain must be finite"),
        ({"model": "magic"}, "unknown forward model"),
        ({"thickness": 0.0}, "thickness must be a positive"),
        ({"poisson": 0.5}, "poisson must satisfy"),
        ({"boundary_samples": 4}, "boundary_samples must be"),
        ({"end_edges": "clamped"}, "unknown end-edge model"),
    ],
)
def test_bad_arguments_are_value_errors(circle, kwargs, message):
    """The library's argument checks: a caller's bug (ValueError), not a user's input
    error; the command line validates what the user gives before it gets here."""
    args = {"strain": 0.2, **SHEET, **kwargs}
    strain = args.pop("strain")
    with pytest.raises(ValueError, match=message) as info:
        forward.predict(circle, strain, **args)
    assert not isinstance(info.value, KirigamiError)


def test_basic_outlines():
    for kind in ("circle", "square", "biconcave"):
        outline = forward.basic_outline(kind, size=30.0)
        assert np.ptp(outline[:, 0]) == pytest.approx(30.0)
    with pytest.raises(ValueError, match="unknown basic precursor"):
        forward.basic_outline("hexagon")


# -- outputs -----------------------------------------------------------------------


def test_mesh_and_exports_are_deterministic(circle_energy):
    p = circle_energy
    verts, faces = p.surface_mesh(samples=9)
    n = len(p.m)
    ring = len(p.boundary)
    # ribbons, the strip, then the flat solid ends beyond the outermost ribbons
    assert faces[: n * 8 * 2 + 2 * ring].max() < n * 9 * 2 + 2 * ring
    assert np.all(verts[n * 9 * 2 + 2 * ring :, 2] == 0.0)
    assert faces.shape[0] > n * 8 * 2 + 2 * ring
    assert faces.max() < len(verts)
    again = p.surface_mesh(samples=9)
    assert np.array_equal(again[0], verts) and np.array_equal(again[1], faces)
    assert verts[:, 2].max() == pytest.approx(p.apex_height.max(), rel=1e-2)
    ply = ply_string(verts, faces)
    assert ply.startswith("ply\nformat ascii 1.0\n")
    assert f"element vertex {len(verts)}" in ply and ply == ply_string(verts, faces)
    obj = obj_string(verts, faces)
    assert obj.count("\nv ") == len(verts) and obj.count("\nf ") == len(faces)
    stl = stl_string(verts, faces)
    assert stl.count("facet normal") == len(faces) and stl.endswith("endsolid kirigami\n")
    with pytest.raises(InputError):
        ply_string(verts, faces + len(verts))


def test_profiles(circle_energy):
    p = circle_energy
    front = p.front_profile()
    assert front.shape == (len(p.m), 2)
    assert front[:, 1].max() == pytest.approx(p.apex_height.max(), rel=1e-3)
    side = p.side_profile(51)
    assert side.shape == (51, 2)
    assert side[0, 1] == pytest.approx(0.0, abs=1e-9) and side[:, 1].max() > 0.0
    csv = profiles_csv(p)
    assert set(csv) == {"front", "top", "side"}
    assert csv["front"].splitlines()[0] == "x_mm,z_mm"
    assert len(csv["top"].splitlines()) == len(p.boundary) + 2
    assert csv == profiles_csv(p)


def test_png_preview_is_byte_stable(circle_energy):
    png = prediction_png(circle_energy, dpi=40)
    assert png.startswith(b"\x89PNG\r\n\x1a\n")
    assert png == prediction_png(circle_energy, dpi=40)
    assert b"Software" not in png


def test_png_draws_the_target_and_the_sweep_when_given(circle_energy):
    """A target overlay and a sweep's other strains change the picture, each
    deterministically."""
    base = prediction_png(circle_energy, dpi=40)
    backbone = circle_energy.front_profile() + [0.0, 1.0]
    upper = np.column_stack([np.linspace(-15, 15, 20), np.full(20, 8.0)])
    with_target = prediction_png(circle_energy, dpi=40, target=(backbone, upper))
    with_sweep = prediction_png(circle_energy, dpi=40, sweep=(circle_energy,))
    assert len({base, with_target, with_sweep}) == 3
    assert with_target == prediction_png(circle_energy, dpi=40, target=(backbone, upper))
