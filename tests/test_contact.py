"""geometry/contact.py: ribbons that touch or pass through each other.

Known answers on strips placed by hand (apart, a hair apart, crossing in an X,
crossing a ribbon two away), then the check on real predictions: the planar
energy model's Fig. 1 square at 0.65 puts its outer ribbons through each other,
the vase at its eps_re does not.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import DESIGNS
from hypothesis import given, settings
from hypothesis import strategies as st

from kirigami_cli.app.predict_run import run_prediction
from kirigami_cli.design import refusals
from kirigami_cli.design import verify as verify_module
from kirigami_cli.design.pipeline import Options, make_design
from kirigami_cli.errors import DesignError
from kirigami_cli.geometry.contact import (
    Contact,
    clearance,
    closest_between_segments,
    closest_on_triangles,
    describe_contacts,
    ribbon_contacts,
    sheet_contacts,
)
from kirigami_cli.io.target_file import load_target
from kirigami_cli.mechanics.forward import PAPER_SHEET, basic_precursor, predict


def strip(x0: float, tilt: float, n: int = 20, width: float = 1.5, length: float = 10.0):
    """A flat strip along Y centred at x = x0, its width turned by ``tilt`` about Y."""
    s = np.linspace(0.0, length, n)
    half = np.array([np.cos(tilt), 0.0, np.sin(tilt)]) * width / 2
    centre = np.column_stack([np.full(n, x0), s, np.zeros(n)])
    verts = np.stack([centre - half, centre + half], axis=1).reshape(-1, 3)
    base = 2 * np.arange(n - 1)
    faces = np.concatenate(
        [
            np.column_stack([base, base + 1, base + 2]),
            np.column_stack([base + 1, base + 3, base + 2]),
        ]
    )
    return verts, faces


def sheet(*strips):
    verts, faces, owner, offset = [], [], [], 0
    for k, (v, f) in enumerate(strips):
        verts.append(v)
        faces.append(f + offset)
        owner.append(np.full(len(f), k))
        offset += len(v)
    return np.vstack(verts), np.vstack(faces), np.concatenate(owner)


def test_strips_a_slit_apart_are_not_in_contact():
    assert ribbon_contacts(*sheet(strip(0.0, 0.0), strip(1.7, 0.0)), clearance=0.127) == []


def test_strips_closer_than_the_clearance_touch_with_the_gap_found():
    (c,) = ribbon_contacts(*sheet(strip(0.0, 0.0), strip(1.55, 0.0)), clearance=0.127)
    assert c.ribbons == (0, 1) and not c.crossing
    assert c.gap == pytest.approx(0.05, abs=1e-9)
    assert c.point[0] == pytest.approx(0.775, abs=1e-9)


def test_strips_crossing_in_an_x_pass_through_each_other_where_they_meet():
    (c,) = ribbon_contacts(*sheet(strip(0.0, 0.5), strip(1.0, -0.5)), clearance=0.127)
    assert c.crossing and c.gap == 0.0
    # the two tilted lines x tan(0.5) and (1 - x) tan(0.5) meet at x = 0.5
    assert c.point[0] == pytest.approx(0.5, abs=1e-9)
    assert c.point[2] == pytest.approx(0.5 * np.tan(0.5), abs=1e-9)


def test_a_ribbon_leaning_past_its_neighbour_reaches_the_next_one():
    leaning = strip(0.0, 0.15, width=6.0)  # reaches x = +-2.97 at a shallow angle
    # the neighbour, thin and upright, stays 0.16 mm below it; the next one, leaning
    # the other way, meets it at x = 2.9 tan(0.5) / (tan(0.15) + tan(0.5))
    found = ribbon_contacts(
        *sheet(leaning, strip(1.7, np.pi / 2, width=0.2), strip(2.9, -0.5)), clearance=0.127
    )
    assert [c.ribbons for c in found] == [(0, 2)] and found[0].crossing
    meet = 2.9 * np.tan(0.5) / (np.tan(0.15) + np.tan(0.5))
    assert found[0].point[0] == pytest.approx(meet, abs=1e-9)


def test_clearance_is_the_thickness_or_half_a_narrow_slit():
    assert clearance(0.127, 0.3) == 0.127
    assert clearance(0.127, 0.1) == 0.05
    assert clearance(0.127, 0.0) == 0.0  # slits drawn as lines: crossings only
    near = sheet(strip(0.0, 0.0), strip(1.55, 0.0))
    assert ribbon_contacts(*near, clearance=0.0) == []
    crossing = sheet(strip(0.0, 0.5), strip(1.0, -0.5))
    assert [c.crossing for c in ribbon_contacts(*crossing, clearance=0.0)] == [True]
    with pytest.raises(ValueError, match="clearance must be >= 0"):
        ribbon_contacts(*near, clearance=-1.0)


def test_the_energy_models_square_puts_its_outer_ribbons_through_each_other():
    precursor = basic_precursor("square")
    found = sheet_contacts(predict(precursor, 0.65, **PAPER_SHEET), precursor, 0.127)
    assert any(c.crossing and c.ribbons == (0, 1) for c in found)
    line = describe_contacts(found, "energy", 0.65, ": check with --model shell")
    assert line.startswith(f"in the energy model at eps = 0.65, {len(found)} pairs of ribbons")
    assert line.endswith("3D model: check with --model shell)")


def test_the_vase_at_its_design_strain_has_no_contact_and_says_so_in_its_report():
    run = run_prediction(DESIGNS / "vase.toml", None, boundary_samples=48)
    assert run.contacts == () and run.report()["contacts"] == []
    assert not any("pass through" in w for w in run.warnings)


def test_a_design_whose_3d_check_finds_contact_is_refused_and_a_planar_one_warned(monkeypatch):
    """The verdict depends on the verifying model: the 3D model's contact refuses the
    design (the file would not work), a planar model's is a warning."""
    touching = [Contact((3, 4), True, 0.0, (1.0, 2.0, 3.0))]
    monkeypatch.setattr(refusals, "sheet_contacts", lambda *a, **k: touching)
    target = load_target(DESIGNS / "vase.toml")
    warned = make_design(target, Options(boundary_samples=32))
    assert warned.report["contacts"] == [touching[0].as_dict()]
    assert any("ribbons 3 and 4 pass through each other" in w for w in warned.warnings)
    # the same finding from the 3D model (its check stood in for by relabelling)
    original = verify_module.verify
    monkeypatch.setattr(
        verify_module, "verify", lambda *a, **k: replace(original(*a, **k), model="shell")
    )
    with pytest.raises(DesignError, match=r"^the affine design cannot be made: in the shell"):
        make_design(target, Options(boundary_samples=32))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_closest_points_on_triangles_beat_every_point_of_a_dense_sampling(seed):
    """Against brute force: the exact closest point is never farther than the best of
    ~1300 points spread over the triangle, and lies on it (barycentric weights >= 0)."""
    rng = np.random.default_rng(seed)
    tri = rng.normal(size=(3, 3))
    p = rng.normal(scale=2.0, size=(1, 3))
    q = closest_on_triangles(p, tri[0][None], tri[1][None], tri[2][None])[0]
    w = rng.dirichlet([1.0, 1.0, 1.0], size=1000)
    i, j = np.meshgrid(np.linspace(0, 1, 51), np.linspace(0, 1, 51))
    keep = i + j <= 1
    grid = np.column_stack([1 - i[keep] - j[keep], i[keep], j[keep]])
    samples = np.vstack([w, grid]) @ tri
    assert np.linalg.norm(p[0] - q) <= np.min(np.linalg.norm(samples - p[0], axis=1)) + 1e-12
    m = np.column_stack([tri[1] - tri[0], tri[2] - tri[0]])
    coef, *_ = np.linalg.lstsq(m, q - tri[0], rcond=None)
    assert np.allclose(m @ coef + tri[0], q, atol=1e-9)
    assert coef.min() >= -1e-9 and coef.sum() <= 1 + 1e-9


@settings(max_examples=40, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), parallel=st.booleans())
def test_closest_points_between_segments_beat_a_dense_sampling(seed, parallel):
    """Against brute force over 2001 x 2001 points of the two segments (parallel
    ones too): never farther than the best pair, and on both segments."""
    rng = np.random.default_rng(seed)
    p1, q1, p2 = rng.normal(size=(3, 3))
    q2 = p2 + (q1 - p1) * rng.uniform(-2.0, 2.0) if parallel else rng.normal(size=3)
    c1, c2 = closest_between_segments(p1[None], q1[None], p2[None], q2[None])
    t = np.linspace(0.0, 1.0, 2001)[:, None]
    a, b = p1 + t * (q1 - p1), p2 + t * (q2 - p2)
    # coordinate by coordinate: no (2001, 2001, 3) array of differences
    squared = sum((a[:, None, k] - b[None, :, k]) ** 2 for k in range(3))
    brute = float(np.sqrt(squared.min()))
    assert np.linalg.norm(c1[0] - c2[0]) <= brute + 1e-12
    for c, p, q in ((c1[0], p1, q1), (c2[0], p2, q2)):
        s = np.dot(c - p, q - p) / np.dot(q - p, q - p)
        assert -1e-12 <= s <= 1 + 1e-12
        assert np.allclose(p + s * (q - p), c, atol=1e-9)


def test_edges_crossing_at_a_distance_give_the_exact_gap():
    """Two triangles whose closest points lie inside an edge of each (skew edges
    0.0373 apart, off every vertex): the gap is that distance exactly. Points
    sampled along the edges a clearance apart (as this check did before) found
    0.0532."""
    g = 0.0373
    vertices = np.array(
        [
            [-1.03, 0.0, 0.0], [1.3, 0.0, 0.0], [0.1, -1.0, -1.0],  # z = y, y <= 0
            [0.0, -0.73, g], [0.0, 1.1, g], [-1.0, 0.2, g + 1.0],  # z = g - x, x <= 0
        ]
    )  # fmt: skip
    (c,) = ribbon_contacts(vertices, np.array([[0, 1, 2], [3, 4, 5]]), np.array([0, 1]), 0.1)
    assert not c.crossing
    assert c.gap == pytest.approx(g, abs=1e-12)
    assert c.point == pytest.approx((0.0, 0.0, 0.5 * g), abs=1e-12)


def test_a_tie_is_reported_at_its_highest_y_whatever_the_rounding():
    """Parallel strips are equally close all along their length (and a symmetric
    sheet has mirror pairs): the point reported is the tie's highest in y, so that
    rounding, which differs between BLAS kernels, does not choose it."""
    a, b = strip(0.0, 0.0), strip(1.55, 0.0)
    for shift in (0.0, 1e-13):  # a rounding-level nudge of one strip
        vb = b[0] + [0.0, 0.0, shift]
        (c,) = ribbon_contacts(*sheet(a, (vb, b[1])), clearance=0.127)
        assert c.gap == pytest.approx(0.05, abs=1e-9)
        assert c.point[1] == pytest.approx(10.0, abs=1e-9)  # the strips run y = 0..10


def _brute_force_contacts(vertices, faces, owner, clearance, reach=2):
    """Every pair of ribbons tested triangle against triangle, no broad phase:
    {pair: (crosses, gap)}. Crossing by solving each edge-triangle system afresh."""
    tri = vertices[faces]
    found = {}
    ids = np.unique(owner)
    for a in ids:
        for b in ids:
            if not 0 < b - a <= reach:
                continue
            ta, tb = tri[owner == a], tri[owner == b]
            crosses = any(
                _pierces(s[k], s[(k + 1) % 3], t)
                for one, other in ((ta, tb), (tb, ta))
                for s in one
                for k in range(3)
                for t in other
            )
            gap = np.inf
            for s in ta:
                for t in tb:
                    for p in s:
                        q = closest_on_triangles(p[None], *(t[i][None] for i in range(3)))
                        gap = min(gap, float(np.linalg.norm(p - q)))
                    for p in t:
                        q = closest_on_triangles(p[None], *(s[i][None] for i in range(3)))
                        gap = min(gap, float(np.linalg.norm(p - q)))
                    for k in range(3):
                        for m in range(3):
                            p, q = closest_between_segments(
                                s[k][None], s[(k + 1) % 3][None], t[m][None], t[(m + 1) % 3][None]
                            )
                            gap = min(gap, float(np.linalg.norm(p - q)))
            if crosses or gap < clearance:
                found[(int(a), int(b))] = (crosses, gap)
    return found


def _pierces(p0, p1, t) -> bool:
    system = np.column_stack([p1 - p0, t[0] - t[1], t[0] - t[2]])
    if abs(np.linalg.det(system)) < 1e-12:
        return False
    s, u, v = np.linalg.solve(system, t[0] - p0)
    eps = 1e-9
    return eps < s < 1 - eps and u > eps and v > eps and u + v < 1 - eps


@settings(max_examples=15, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1))
def test_the_search_finds_what_testing_every_pair_of_triangles_finds(seed):
    # three or four jittered strips close enough to touch, cross, or miss
    rng = np.random.default_rng(seed)
    strips = []
    for k in range(rng.integers(3, 5)):
        v, f = strip(1.2 * k, rng.uniform(-1.2, 1.2), n=int(rng.integers(2, 7)), length=6.0)
        strips.append((v + rng.normal(scale=0.3, size=v.shape), f))
    vertices, faces, owner = sheet(*strips)
    contacts = ribbon_contacts(vertices, faces, owner, clearance=0.2)
    expected = _brute_force_contacts(vertices, faces, owner, 0.2)
    assert [c.ribbons for c in contacts] == sorted(expected)
    for c in contacts:
        crosses, gap = expected[c.ribbons]
        assert c.crossing == crosses
        if not crosses:
            assert c.gap == pytest.approx(gap, abs=1e-12)
