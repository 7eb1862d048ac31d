"""The 3D model of the whole sheet on a small circular sheet: shape, symmetry, report.

A 14 mm circle with 1.5 mm ribbons (five ribbons) keeps each solve to seconds;
the Fig. 1 sheets are run by ``make validate`` (bench/shell_validation.py).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import DESIGNS

from kirigami_cli.geometry.precursor import build_precursor
from kirigami_cli.mechanics.forward import basic_outline
from kirigami_cli.mechanics.shell import ShellModel, shell_prediction

PET = {"youngs_modulus": 3500.0, "poisson": 0.38, "thickness": 0.127}


def small_circle():
    return build_precursor(
        basic_outline("circle", 14.0), ribbon_width=1.5, cut_width=0.2, boundary_width=0.75
    )


@pytest.fixture(scope="module")
def dome():
    model = ShellModel(small_circle(), **PET)
    states = [model.solve(eps) for eps in (0.1, 0.2, 0.3)]
    return model, states, shell_prediction(model, states[-1])


def test_circle_pops_into_a_dome_with_the_band_sinking(dome):
    _, _, pred = dome
    assert pred.curvature_sign == 1 and pred.gaussian_curvature > 0
    assert np.all(pred.buckled)
    assert np.all(pred.apex[:, 2] > 0)  # every ribbon popped up, as asked
    # the free band leaves the grip plane: downward for a dome
    assert pred.lift_min < -0.5 and pred.lift_max <= 1e-9


def test_ribbons_lean_out_towards_the_grips(dome):
    _, _, pred = dome
    tilt = np.degrees(pred.tilt)
    assert tilt[0] > 100 and tilt[-1] < 80
    assert np.all(np.diff(tilt) < 0)
    # mirror symmetry of the sheet about X = 0 holds in the solution
    assert tilt + tilt[::-1] == pytest.approx(np.full(tilt.size, 180.0), abs=3.0)


def test_grip_force_rises_ever_faster(dome):
    """The J-shaped force-displacement curve of the paper's Fig. 1g."""
    _, states, _ = dome
    force = np.array([s.grip_force for s in states])
    assert np.all(force > 0)
    assert force[2] - force[1] > force[1] - force[0] > 0


def test_pop_direction_is_the_users_and_the_mirror_costs_the_same(dome):
    model, states, pred = dome
    down = ShellModel(small_circle(), **PET, pop=-np.ones(len(pred.apex)))
    state = down.solve(0.3)
    mirrored = shell_prediction(down, state)
    assert np.all(mirrored.apex[:, 2] < 0)
    assert mirrored.energy == pytest.approx(pred.energy, rel=1e-6)
    # the mirror image in z, possibly also in x (the two halves of a state that
    # broke the sheet's left-right symmetry are equally good)
    up = pred.apex[:, 2]
    gap = min(np.max(np.abs(mirrored.apex[:, 2] + up)), np.max(np.abs(mirrored.apex[::-1, 2] + up)))
    assert gap < 1e-4
    del model, states


def test_same_input_same_solution():
    a = ShellModel(small_circle(), **PET).solve(0.15)
    b = ShellModel(small_circle(), **PET).solve(0.15)
    assert np.array_equal(a.u, b.u)


def test_a_clamped_end_is_stiffer_than_a_held_point():
    point = ShellModel(small_circle(), **PET).solve(0.1)
    clamp = ShellModel(small_circle(), **PET, grip="clamp").solve(0.1)
    assert clamp.grip_force > point.grip_force


def test_predict_command_writes_the_3d_report(cli, tmp_path):
    target = tmp_path / "small.toml"
    text = (DESIGNS / "fig1" / "circle.toml").read_text()
    target.write_text(text.replace("radius = 15.0", "radius = 7.0"))
    out = cli(
        "predict", target, "--strain", "0.3", "--model", "shell", "-o", tmp_path,
        "--format", "json,csv,ply",
    )  # fmt: skip
    assert out.code == 0, out.stderr
    assert "(shell model)" in out.stdout and "dome, K > 0" in out.stdout
    assert "grip force" in out.stdout and "boundary lift" in out.stdout
    report = json.loads((tmp_path / "fig1-circle-pred.json").read_text())
    shell = report["shell"]
    assert set(shell["peak_strain"]) == {
        "ribbons",
        "boundary_band",
        "caps",
        "grip_zone",
        "slit_tips",
    }
    assert len(shell["ribbons"]) == report["strains"][-1]["ribbons"] == 5
    assert shell["grip"] == {"condition": "point", "size_mm": 0.75}
    row = report["strains"][-1]
    assert row["grip_force_n"] > 0 and row["boundary_lift_min_mm"] < 0
    assert row["peak_bending_strain"] == max(row["peak_strain_ribbons"], row["peak_strain_band"])
    ply = (tmp_path / "fig1-circle-pred.ply").read_text()
    assert f"element vertex {shell['mesh']['vertices']}" in ply


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--mesh-refinement", "0"], "--mesh-refinement"),
        (["--grip-size", "-1"], "--grip-size"),
        (["--buckling"], "buckling: the buckling sequence comes from the planar models"),
    ],
)
def test_bad_3d_options_are_one_line(cli, tmp_path, args, message):
    out = cli(
        "predict", DESIGNS / "fig1" / "circle.toml", "--strain", "0.3", "--model", "shell",
        "-o", tmp_path, *args,
    )  # fmt: skip
    assert out.code == 2
    assert len(out.error_lines) == 1 and message in out.error_lines[0]
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("model", ["energy", "kinematic"])
@pytest.mark.parametrize("args", [["--grip", "jaw"], ["--grip-size", "2"]])
def test_a_grip_for_a_planar_model_is_refused_not_ignored(cli, tmp_path, model, args):
    out = cli(
        "predict", DESIGNS / "fig1" / "circle.toml", "--strain", "0.3", "--model", model,
        "-o", tmp_path, *args,
    )  # fmt: skip
    assert out.code == 2
    assert out.error_lines == [
        f"kirigami: error: {args[0]}: applies to the 3D model, and the {model} model's "
        "grips are fixed: use --model shell"
    ]
    assert not list(tmp_path.iterdir())


def test_auto_takes_the_cheapest_model_within_the_tolerance():
    from kirigami_cli.app.predict_run import pick_model
    from kirigami_cli.defaults import KNOWN_ERROR, LADDER

    assert pick_model(100.0) == LADDER[0]
    assert pick_model(0.0) == "shell"
    for tol in (0.1, 1.0, 5.0, 9.5, 20.0):
        picked = pick_model(tol)
        cheaper = LADDER[: LADDER.index(picked)]
        assert all(KNOWN_ERROR[m] > tol for m in cheaper)
        assert KNOWN_ERROR[picked] <= tol or picked == "shell"


def test_predict_auto_says_what_it_picked(cli, tmp_path):
    out = cli(
        "predict", DESIGNS / "fig1" / "circle.toml", "--strain", "0.3", "--model", "auto",
        "--tolerance", "50", "-o", tmp_path, "--format", "json",
    )  # fmt: skip
    assert out.code == 0, out.stderr
    assert "(kinematic model)" in out.stdout and "--model auto picked kinematic" in out.stdout
    report = json.loads((tmp_path / "fig1-circle-pred.json").read_text())
    assert report["model"] == "kinematic" and report["model_known_error_pct"] > 0


def test_a_clamp_that_holds_the_caps_reports_them_empty(cli, tmp_path):
    target = tmp_path / "small.toml"
    text = (DESIGNS / "fig1" / "circle.toml").read_text()
    target.write_text(text.replace("radius = 15.0", "radius = 7.0"))
    out = cli(
        "predict", target, "--strain", "0.1", "--model", "shell", "--grip", "clamp",
        "--grip-size", "2.5", "-o", tmp_path, "--format", "json",
    )  # fmt: skip
    assert out.code == 0, out.stderr
    caps = json.loads((tmp_path / "fig1-circle-pred.json").read_text())["shell"]["peak_strain"]
    assert caps["caps"]["x_mm"] is None and caps["caps"]["strain"] == 0.0
    assert caps["ribbons"]["x_mm"] is not None


def test_jaws_keep_the_ends_in_the_grip_plane():
    model = ShellModel(small_circle(), **PET, grip="jaw")
    state = model.solve(0.2)
    x = model.energy.positions(state.u)
    v = model.mesh.vertices
    x0, _, x1, _ = model.precursor.bounds
    faces = (v[:, 0] <= x0 + model.grip_size) | (v[:, 0] >= x1 - model.grip_size)
    assert model.grip_size == 2 * model.precursor.boundary_width
    assert np.all(x[faces, 2] == 0.0) and np.any(x[~faces, 2] != 0.0)
    # free to slide in the plane: the faces' vertices outside the held patch move in y
    patch = np.isin(np.arange(len(v)), np.concatenate([model.left, model.right]))
    assert np.max(np.abs(x[faces & ~patch, 1] - v[faces & ~patch, 1])) > 1e-3
    assert shell_prediction(model, state).curvature_sign == 1


def test_sway_is_the_distance_from_the_mirror_image(dome):
    from kirigami_cli.mechanics.shell.prediction import _sway

    model, _, pred = dome
    mirror, rest = model.mesh.mirror, model.mesh.vertices
    assert mirror is not None  # the circle is symmetric about the X axis
    assert pred.report()["sway_mm"] == pred.sway
    # a state as symmetric as the sheet, then its upper half moved 0.4 mm sideways
    x = np.column_stack([rest, np.sin(rest[:, 0]) * np.cos(rest[:, 1])])
    assert _sway(x, mirror, rest)[0] == pytest.approx(0.0, abs=1e-12)
    x[rest[:, 1] > 1e-9, 1] += 0.4
    sway, at = _sway(x, mirror, rest)
    assert sway == pytest.approx(0.4, abs=1e-9) and at[1] != 0.0
    assert _sway(x, None, rest) == (None, None)


def test_on_a_mirrored_mesh_the_small_circle_does_not_sway():
    """The default mesh's triangles are not mirror images and start a sway of their
    own; on a mirrored mesh the small circle keeps its symmetry to rounding.

    Checked at eps = 0.06, before the continuation's first hard step (near 0.08).
    Beyond it the sheet has a swayed stable state beside the symmetric one, and
    which the continuation lands on depends on its adaptive steps, so on the
    machine's rounding: at 0.3 one machine here gave the symmetric state and
    another a sway of 1.9 mm."""
    swayed = ShellModel(small_circle(), **PET)
    assert shell_prediction(swayed, swayed.solve(0.06)).sway > 0.01
    model = ShellModel(small_circle(), mirrored_mesh=True, **PET)
    assert shell_prediction(model, model.solve(0.06)).sway < 1e-9


def test_a_swayed_sheet_gets_a_note_and_a_symmetric_one_does_not():
    from types import SimpleNamespace

    from kirigami_cli.app.predict_run import SWAY, sway_note

    swayed = SimpleNamespace(sway=8.03, sway_at=(-1.88, 2.97), grip="point")
    note = sway_note(swayed)
    assert note is not None
    assert (
        "swayed to one side" in note
        and "8.03 mm" in note
        and "x = -1.88 mm on the flat sheet" in note
    )
    assert "--grip jaw" in note
    assert "--grip jaw" not in sway_note(SimpleNamespace(**{**vars(swayed), "grip": "jaw"}))
    assert sway_note(SimpleNamespace(**{**vars(swayed), "sway": SWAY})) is None
    assert sway_note(SimpleNamespace(**{**vars(swayed), "sway": None})) is None


def test_a_rolled_sheet_gets_a_warning_and_a_sunk_one_does_not(dome):
    from types import SimpleNamespace

    from kirigami_cli.app.predict_run import _rolled

    _, _, pred = dome
    assert _rolled([pred]) == []  # the dome's band sinks on both sides
    rolled = SimpleNamespace(strain=0.65, grip="point", lift_min=-5.6, lift_max=6.2)
    (line,) = _rolled([rolled])
    assert "rolled about its grip axis" in line and "--grip jaw" in line
    assert _rolled([SimpleNamespace(**{**vars(rolled), "grip": "jaw"})]) == []


@pytest.mark.slow  # about 3 minutes: make validate runs it
def test_design_verified_by_the_3d_model(cli, tmp_path, write_target):
    from conftest import DOME

    small = DOME
    target = write_target(small)
    out = cli("design", target, "--verify-model", "shell", "-o", tmp_path, "--format", "json")
    assert out.code == 0, out.stderr
    assert "verified (shell model at eps_re)" in out.stdout
    report = json.loads((tmp_path / "dome.json").read_text())
    assert report["verification"]["model"] == "shell"
    assert report["peak_bending_strain_source"] == "from the verified 3D prediction"
    # the material check takes the 3D model's peak over ribbons and band
    assert report["peak_bending_strain"] == pytest.approx(
        report["verification"]["peak_bending_strain"]
    )


def test_the_material_check_takes_the_3d_peak_over_ribbons_and_band(dome):
    """The design's peak strain from a 3D verification: the sheet-wide peak, placed
    in the band when the band carries it (the small case of the slow test above)."""
    from types import SimpleNamespace

    from kirigami_cli.design.report import peak_bending
    from kirigami_cli.design.verify import TargetShape, compare, outer_upper

    model, _, pred = dome
    shape = TargetShape(pred.front_profile(), outer_upper(pred), 0.3)
    check = compare(shape, pred)
    target = SimpleNamespace(sheet=SimpleNamespace(thickness=PET["thickness"]))
    bending = peak_bending(target, SimpleNamespace(m=0.3), model.precursor, check)
    assert bending.strain == pred.peak_bending_strain
    assert bending.source == "from the verified 3D prediction"
    if pred.peak_band.value > pred.peak_ribbons.value:
        assert bending.ribbon == -1 and bending.place.startswith("in the boundary band")
    else:
        assert bending.place.startswith(f"in ribbon {bending.ribbon}")


def test_the_3d_check_holds_the_sheet_as_asked():
    from kirigami_cli.design.inverse import affine_mapping
    from kirigami_cli.design.verify import TargetShape, verify
    from kirigami_cli.geometry.outline import upper_half
    from kirigami_cli.io.target_file import load_target

    mp = affine_mapping(load_target(DESIGNS / "droplet.toml"))
    shape = TargetShape(mp.backbone, upper_half(mp.boundary), mp.m)
    held = {
        grip: verify(shape, small_circle(), 0.2, model="shell", grip=grip, **PET)
        for grip in ("point", "jaw")
    }
    point, jaw = held["point"].as_dict(), held["jaw"].as_dict()
    assert point["grip"] == "point" and point["grip_size_mm"] == 0.75
    assert jaw["grip"] == "jaw" and jaw["grip_size_mm"] == 1.5
    sway = held["point"].prediction.sway
    assert sway is not None and point["sway_mm"] == sway
    # jaws keep the ends in the grip plane: the sheet takes another shape
    lift = {g: v.prediction.lift_min for g, v in held.items()}
    assert lift["jaw"] != pytest.approx(lift["point"], rel=1e-3)
    planar = verify(shape, small_circle(), 0.2, **PET).as_dict()
    assert "grip" not in planar  # the planar models' grips are fixed
    assert "sway_mm" not in planar


def test_a_design_passes_its_grip_to_the_3d_check(monkeypatch):
    """The options reach the check (here answered by the energy model, in a second)."""
    from kirigami_cli.app.design_run import design_options, run_design
    from kirigami_cli.design import verify as verify_module

    seen = []
    plain = verify_module.verify

    def recording(*args, model="energy", grip="point", grip_size=None, **kwargs):
        seen.append((model, grip, grip_size))
        return plain(*args, **kwargs)

    monkeypatch.setattr(verify_module, "verify", recording)
    opts = design_options(verify_model="shell", grip="jaw", grip_size=2.5)
    run_design(DESIGNS / "droplet.toml", opts)
    assert seen == [("shell", "jaw", 2.5)]


def test_a_design_whose_3d_check_sways_says_so(monkeypatch):
    """The design's summary carries the sway note under its verification (the check
    answered by the energy model, its prediction given a sway)."""
    import dataclasses

    from kirigami_cli.app.design_run import design_options, run_design
    from kirigami_cli.design import verify as verify_module

    plain = verify_module.verify

    class Swayed:
        sway, sway_at, grip = 6.0, (1.5, 2.0), "point"

        def __init__(self, prediction):
            self._prediction = prediction

        def __getattr__(self, name):
            return getattr(self._prediction, name)

    def swaying(*args, model="energy", grip="point", grip_size=None, **kwargs):
        check = plain(*args, **kwargs)
        return dataclasses.replace(check, prediction=Swayed(check.prediction))

    monkeypatch.setattr(verify_module, "verify", swaying)
    summary = run_design(DESIGNS / "droplet.toml", design_options(verify_model="shell")).summary()
    (line,) = [ln for ln in summary.splitlines() if "swayed" in ln]
    assert line.startswith("    the sheet swayed to one side") and "6.00 mm" in line
    monkeypatch.setattr(verify_module, "verify", plain)
    assert "swayed" not in run_design(DESIGNS / "droplet.toml", design_options()).summary()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--grip", "jaw"],
            r"--grip: only applies to the 3D model's check \(--verify-model shell\)$",
        ),
        (
            ["--grip-size", "2", "--verify-model", "shell", "--no-verify"],
            r"--grip-size: only applies to the 3D model's check",
        ),
        (["--grip-size", "-2", "--verify-model", "shell"], r"--grip-size: must be > 0, not -2$"),
        (["--grip", "vice", "--verify-model", "shell"], r"'--grip': 'vice' is not one of 'point'"),
    ],
)
def test_a_grip_without_the_3d_check_is_refused(cli, tmp_path, args, message):
    out = cli("design", DESIGNS / "droplet.toml", *args, "-o", tmp_path)
    assert out.code == 2
    (line,) = out.stderr.strip().splitlines()
    assert re.search(message, line), line
    assert list(tmp_path.iterdir()) == []


def test_mirror_image_peaks_are_reported_at_the_lowest_x_whatever_the_rounding():
    from kirigami_cli.mechanics.shell.prediction import _peak

    # four triangles: mirror images at x = +-3 whose strains differ by rounding,
    # the larger one on the +x side, and a smaller peak at x = 0
    def diag(e):
        return np.array([[e, 0.0], [0.0, 0.0]])

    strains = np.array([diag(0.02 * (1 + 1e-12)), diag(0.01), diag(0.02), diag(0.019)])
    centroid = np.array([[3.0, 1.0], [0.0, 0.0], [-3.0, 1.0], [5.0, 5.0]])
    zeros = np.zeros(4)
    for order in ([0, 1, 2, 3], [2, 3, 1, 0]):
        peak = _peak(
            strains[order], strains[order], strains[order], zeros, centroid[order], np.ones(4, bool)
        )
        assert (peak.x, peak.y) == (-3.0, 1.0) and peak.value == pytest.approx(0.02)
    # a real difference is not a tie: the larger peak wins wherever it is
    strains[0] = diag(0.021)
    peak = _peak(strains, strains, strains, zeros, centroid, np.ones(4, bool))
    assert (peak.x, peak.y) == (3.0, 1.0)


def test_the_last_try_before_the_smallest_step_gets_the_snap_iterations(monkeypatch):
    """A continuation whose steps have shrunk to near MIN_STEP, at a fold only
    Newton's long run crosses, tries that run before giving up. The steps here
    are faked: each converges within STEP_ITERATIONS only if shorter than 1.5e-4,
    and any step given SNAP_ITERATIONS converges (as after a snap-through)."""
    from kirigami_cli.mechanics.shell import model as shell_model
    from kirigami_cli.mechanics.shell.model import ShellState

    sheet = ShellModel(small_circle(), **PET)
    tries = []

    def step(state, strain, max_iter):
        long_run = max_iter == shell_model.SNAP_ITERATIONS
        tries.append(long_run)
        if not long_run and strain - state.strain > 1.5e-4:
            raise shell_model.ConvergenceError("did not converge")
        iterations = 20 if strain - state.strain > 1e-4 else 2
        return ShellState(strain, state.u, 0.0, iterations)

    monkeypatch.setattr(sheet, "_step", step)
    assert sheet.solve(0.002).strain == pytest.approx(0.002)
    # some long runs were tried at steps a halving from MIN_STEP
    assert any(tries)


def test_tiny_steps_that_only_long_runs_take_do_not_crawl_forever(monkeypatch):
    """Where every step converges only in SNAP_ITERATIONS, each taking many of them
    (so the steps keep shrinking), the continuation gives up with a clear error
    instead of crawling towards a strain it never reaches."""
    from kirigami_cli.errors import DesignError
    from kirigami_cli.mechanics.shell import model as shell_model
    from kirigami_cli.mechanics.shell.model import ShellState

    sheet = ShellModel(small_circle(), **PET)
    calls = []

    def step(state, strain, max_iter):
        calls.append(strain)
        assert len(calls) < 10_000, "the continuation crawls"
        if max_iter != shell_model.SNAP_ITERATIONS:
            raise shell_model.ConvergenceError("did not converge")
        return ShellState(strain, state.u, 0.0, 20)

    monkeypatch.setattr(sheet, "_step", step)
    with pytest.raises(DesignError, match=r"could not follow the sheet past eps = 0\.0"):
        sheet.solve(0.05)
