"""A sheet on a bending knee: mechanics/shell/knee.py (the knee's geometry, the
contact, the model), app/knee_run.py and the [knee] table, through the CLI.

The geometry is checked against closed forms (a point lifted off the skin by h is
h from it; the front line over the joint lengthens by radius * angle), the contact's
gradient against finite differences of its energy, and the model on a small sheet.
"""

import json
import math

import numpy as np
import pytest
from conftest import DESIGNS

from kirigami_cli.errors import InputError
from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.io.documents import load_document
from kirigami_cli.mechanics.shell.knee import Knee, KneeModel, measure

KNEE = Knee(radius=30.0, bend_radius=8.0)
ANGLES = [0.0, math.radians(40.0), math.radians(90.0)]


def _skin_points(n=200, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(-60.0, 60.0, n), rng.uniform(-1.2, 1.2, n)


# ------------------------------------------------------------------ the knee


@pytest.mark.parametrize("angle", ANGLES)
def test_a_point_lifted_off_the_skin_is_that_far_from_it(angle):
    s, psi = _skin_points()
    for lift in (0.0, 0.7, -0.4):
        gap, normal = KNEE.gap(KNEE.skin(s, psi, angle, lift), angle)
        np.testing.assert_allclose(gap, lift, atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0)
    # the normal points away from the leg: a step along it lifts the point
    lifted = KNEE.skin(s, psi, angle, 1.0) + 0.5 * KNEE.gap(KNEE.skin(s, psi, angle, 1.0), angle)[1]
    np.testing.assert_allclose(KNEE.gap(lifted, angle)[0], 1.5, atol=1e-9)


def test_the_front_line_over_the_joint_lengthens_by_radius_times_angle():
    s = np.linspace(-50.0, 50.0, 20001)
    for angle in ANGLES:
        front = KNEE.skin(s, np.zeros_like(s), angle)
        length = np.sum(np.linalg.norm(np.diff(front, axis=0), axis=1))
        assert length == pytest.approx(100.0 + KNEE.radius * angle, rel=1e-6)
        # and the axis itself (the skin less its radius) keeps its length
        axis = KNEE.skin(s, np.zeros_like(s), angle, -KNEE.radius)
        assert np.sum(np.linalg.norm(np.diff(axis, axis=0), axis=1)) == pytest.approx(100.0)


def test_skin_moved_with_the_leg_stays_on_the_skin():
    s, psi = _skin_points()
    old, new = math.radians(20.0), math.radians(70.0)
    moved = KNEE.moved(KNEE.skin(s, psi, old, 0.3), s, old, new)
    np.testing.assert_allclose(moved, KNEE.skin(s, psi, new, 0.3), atol=1e-9)
    np.testing.assert_allclose(KNEE.moved(moved, s, new, new), moved, atol=1e-12)


def test_the_knee_refuses_a_radius_that_is_not_positive():
    with pytest.raises(ValueError, match="radius"):
        Knee(radius=0.0, bend_radius=5.0)


# ------------------------------------------------------------------ the model


@pytest.fixture(scope="module")
def small():
    """A 40 x 24 mm PDMS sheet on a 30 mm leg, followed to 30 degrees (about 5 s)."""
    outline = np.array([[-20.0, -12.0], [20.0, -12.0], [20.0, 12.0], [-20.0, 12.0]])
    precursor = build_precursor(outline, ribbon_width=2.0, cut_width=0.4, boundary_width=2.0)
    model = KneeModel(
        precursor, KNEE, youngs_modulus=1.8, poisson=0.49, thickness=0.3, bond_radius=3.0
    )
    states = [model.solve(math.radians(a)) for a in (0.0, 30.0)]
    return model, states


def test_the_contact_gradient_is_the_derivative_of_its_energy(small):
    model, states = small
    u = states[-1].u.copy()
    # push some points into the leg, so the penalty is on
    n = model.energy.n
    x = model.energy.positions(u).copy()
    gap, normal = model.knee.gap(x, model.angle)
    x -= 0.3 * normal
    u[: 3 * n] = x.ravel()
    g = model.gradient(u)
    rng = np.random.default_rng(3)
    for i in rng.choice(3 * n, 12, replace=False):
        h = 1e-6
        up, down = u.copy(), u.copy()
        up[i] += h
        down[i] -= h
        fd = (model.total_energy(up) - model.total_energy(down)) / (2 * h)
        assert g[i] == pytest.approx(fd, rel=1e-4, abs=1e-9)


def test_the_sheet_follows_the_knee_bonded_at_its_corners(small):
    model, states = small
    flat, bent = (measure(model, s) for s in states)
    assert bent.angle == pytest.approx(30.0)
    # the skin between the bonded corners is stretched by radius * angle / their distance
    s = model.s[model.bonded]
    assert bent.skin_strain == pytest.approx(
        KNEE.radius * math.radians(30.0) / (s.max() - s.min()), rel=1e-4
    )
    # the bonded patches sit on the skin; nothing sinks into the leg
    assert np.max(np.abs(bent.gap[model.bonded])) < 1e-6
    assert bent.gap.min() > -0.05
    # stretched over the bending knee the sheet lies on it more than when straight
    assert bent.on_skin > 0.9 and bent.on_skin > flat.on_skin
    assert bent.gap_p95 < flat.gap_p95
    # the bend strains the ribbons more than laying the sheet on the straight leg
    assert bent.peak_ribbons.value > flat.peak_ribbons.value
    # the long edge, held at both ends, stretches as the skin line under it does:
    # radius cos(psi) angle over the free run between the bonds
    v = model.mesh.vertices
    loop = model.mesh.outer_loop
    run = loop[~np.isin(loop, model.bonded) & (np.abs(v[loop, 1] + 12.0) < 1e-9)]
    closed = KNEE.radius * math.cos(12.0 / KNEE.radius) * math.radians(30.0) / np.ptp(v[run, 0])
    assert bent.edge_strain == pytest.approx(closed, rel=0.05)
    assert flat.edge_strain < 0.01


def test_bonded_at_its_ends_the_sheet_stretches_less_and_lies_on_the_knee_less(small):
    """Held at its ends' middles, as a grip holds it, the outline can straighten out
    (the paper's mechanism): its edges stretch far less than with the corners held,
    but the sheet unwraps off the leg."""
    corners_model, corner_states = small
    held = measure(corners_model, corner_states[-1])
    model = KneeModel(
        corners_model.precursor,
        KNEE,
        youngs_modulus=1.8,
        poisson=0.49,
        thickness=0.3,
        bond_radius=3.0,
        bonds="ends",
    )
    ends = measure(model, model.solve(math.radians(30.0)))
    np.testing.assert_allclose(np.abs(model.anchors[:, 1]), 0.0, atol=1e-9)
    assert ends.edge_strain < 0.5 * held.edge_strain
    assert ends.on_skin < held.on_skin


# ------------------------------------------------------------------ the file


def test_the_bundled_heater_reads_with_its_knee():
    spec = load_document(DESIGNS / "knee-heater.toml")
    assert spec.knee is not None
    assert spec.knee.angles == (0.0, 30.0, 60.0, 90.0)
    assert spec.sheet.material.name == "PDMS"


@pytest.mark.parametrize(
    ("edit", "field", "message"),
    [
        (
            ("angles = [0.0, 30.0, 60.0, 90.0]", "angles = [0.0, 60.0, 30.0]"),
            "knee.angles",
            "must increase",
        ),
        (("angles = [0.0, 30.0, 60.0, 90.0]", "angles = [0.0, 170.0]"), "knee.angles[1]", None),
        (("bond_radius = 6.0", "bond_radius = 40.0"), "knee.bond_radius", None),
        (("bend_radius = 15.0", "bend_radius = 15.0\nstiffness = 2"), "knee.stiffness", None),
        (
            ("bond_radius = 6.0", 'bond_radius = 6.0\nbonds = "edges"'),
            "knee.bonds",
            "must be one of corners, ends, not 'edges'",
        ),
    ],
)
def test_a_bad_knee_is_refused_naming_its_field(tmp_path, edit, field, message):
    text = (DESIGNS / "knee-heater.toml").read_text().replace(*edit)
    path = tmp_path / "heater.toml"
    path.write_text(text)
    with pytest.raises(InputError) as refused:
        load_document(path)
    assert refused.value.field == field
    if message is not None:
        assert refused.value.message == message


def test_the_heater_design_report_carries_its_knee(tmp_path, cli):
    done = cli("design", DESIGNS / "knee-heater.toml", "-o", tmp_path, "-q")
    assert done.code == 0, done.stderr
    report = json.loads((tmp_path / "knee-heater.json").read_text())
    assert report["knee"] == {
        "radius_mm": 45.0,
        "bend_radius_mm": 15.0,
        "angles_deg": [0.0, 30.0, 60.0, 90.0],
        "bond_radius_mm": 6.0,
        "bonds": "corners",
    }


@pytest.mark.parametrize(
    ("args", "line"),
    [
        (
            ("--model", "shell", "--strain", "0.2"),
            "kirigami: error: --strain: the knee stretches this sheet (knee.angles in its "
            "file): leave it out",
        ),
        (
            (),
            "kirigami: error: --model: only the 3D model has a knee, not the energy model: "
            "use --model shell",
        ),
    ],
)
def test_predict_refuses_what_a_knee_cannot_take(tmp_path, cli, args, line):
    done = cli("predict", DESIGNS / "knee-heater.toml", *args, "-o", tmp_path)
    assert done.code == 2
    assert done.error_lines == [line]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_the_bundled_heater_conforms_as_the_knee_bends(tmp_path, cli):
    """The bundled heater through 0-90 degrees (about a minute): ever more of it on
    the skin, the stretch the knee's closed form gives, files for every angle."""
    done = cli("predict", DESIGNS / "knee-heater.toml", "--model", "shell", "-o", tmp_path, "-q")
    assert done.code == 0, done.stderr
    report = json.loads((tmp_path / "knee-heater-knee.json").read_text())
    rows = report["angles"]
    assert [r["angle_deg"] for r in rows] == [0.0, 30.0, 60.0, 90.0]
    assert rows[-1]["area_on_skin"] > 0.9 > rows[0]["area_on_skin"]
    assert all(r["gap_max_mm"] < 5.0 for r in rows)
    assert (tmp_path / "knee-heater-knee-90.ply").exists()
