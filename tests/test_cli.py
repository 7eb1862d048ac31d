"""The `kirigami` command: in-process (click's CliRunner) for speed, and a few runs of
the installed command as a user runs it (start-up, a whole design, byte-identical
files across processes)."""

import json
import os
import subprocess
import sys

import click
import pytest
from conftest import DESIGNS, DOME, ROOT, run_cli

from kirigami_cli import defaults
from kirigami_cli.cli import design, predict
from kirigami_cli.mechanics import forward


def run(exe, *args, cwd=None):
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, cwd=cwd)


# ------------------------------------------------------- the installed command


def test_version_and_help(kirigami_exe):
    out = run(kirigami_exe, "--version")
    assert out.returncode == 0 and "0.1.0" in out.stdout
    out = run(kirigami_exe, "design", "--help")
    assert out.returncode == 0
    assert "Example:" in out.stdout and "kirigami design designs/droplet.toml" in out.stdout


def test_each_commands_help_says_where_its_sheet_defaults_come_from(cli):
    """design takes no DXF, so its help does not talk of one; both show where the
    thickness and the material come from when not given."""
    design = " ".join(cli("design", "--help").stdout.split())
    predict = " ".join(cli("predict", "--help").stdout.split())
    assert "DXF" not in design.split("Options:")[1].split("--ribbon-count")[0]
    assert (
        "Sheet thickness in mm (default: the file's [sheet] table, else the material's)." in design
    )
    assert "Material preset: PET or PDMS (default: the file's [sheet] table, else PET)." in design
    assert (
        "Ribbon width in mm (default: the target's [sheet] table or the report; inferred from a DXF)."
        in predict
    )


def test_design_writes_files_and_prints_eps_re_first(kirigami_exe, tmp_path):
    out = run(kirigami_exe, "design", DESIGNS / "droplet.toml", "-o", tmp_path, "--preview")
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[0].startswith("droplet: eps_re = 0.15")
    for ext in ("dxf", "svg", "json", "png"):
        assert (tmp_path / f"droplet.{ext}").stat().st_size > 0


def test_same_input_gives_byte_identical_files(kirigami_exe, tmp_path):
    """The installed command in a fresh process, and the command in this one."""
    a, b = tmp_path / "a", tmp_path / "b"
    out = run(kirigami_exe, "design", DESIGNS / "droplet.toml", "-o", a, "--preview")
    assert out.returncode == 0, out.stderr
    here = run_cli("design", DESIGNS / "droplet.toml", "-o", b, "--preview")
    assert here.code == 0, here.stderr
    assert here.stdout == out.stdout.replace(str(a), str(b))
    for ext in ("dxf", "svg", "json", "png"):
        assert (a / f"droplet.{ext}").read_bytes() == (b / f"droplet.{ext}").read_bytes(), ext


# ------------------------------------------------------------------- in-process


def test_format_option_limits_outputs(cli, tmp_path):
    out = cli("design", DESIGNS / "vase.toml", "-o", tmp_path, "--format", "svg")
    assert out.code == 0, out.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["vase.svg"]


@pytest.mark.parametrize(
    "args, code, message",
    [
        (["design", "missing.toml"], 2, "kirigami: error: target file not found: missing.toml"),
        (["design", "{target}", "--thickness", "-1"], 2, "sheet.thickness: must be > 0, not -1"),
        (["design", "{target}", "--thickness", "nan"], 2, "sheet.thickness: must be finite"),
        (["design", "{target}", "--format", "pdf"], 2, "--format: unknown format 'pdf'"),
        (["design", "{target}", "--thickness", "thin"], 2, "'thin' is not a valid float"),
        (["design", "{target}", "--no-such-option"], 2, "No such option '--no-such-option'"),
        (["design", "{target}", "--material", "gold"], 2, "sheet.material: unknown material"),
        (["design", "{target}", "--stroke-width", "0"], 2, "--stroke-width: must be > 0"),
        (["design", "{target}", "--kerf", "-1"], 2, "--kerf: must be >= 0, not -1"),
        (
            ["design", "{target}", "--boundary-samples", "3"],
            2,
            "--boundary-samples: must be >= 8, not 3",
        ),
        (["design", "{target}", "--kerf", "11"], 2, "--kerf: must be <= 10, not 11"),
        (["design", "{target}", "--reference-square", "0"], 2, "--reference-square: must be > 0"),
        (["design", "{target}", "--tolerance", "200"], 2, "--tolerance: must be <= 100, not 200"),
        (["design", "{target}", "--max-error", "-5"], 2, "--max-error: must be > 0, not -5"),
        (["design", "{target}", "--method", "best"], 2, "Invalid value for '--method'"),
        (
            ["design", "{target}", "--polish", "10"],
            2,
            "kirigami: error: --polish: only applies with --method optimize or auto",
        ),
        (
            ["design", "{target}", "--method", "optimize", "--polish", "-1"],
            2,
            "--polish: must be >= 0, not -1",
        ),
        (
            ["design", "{target}", "--method", "auto", "--no-verify"],
            2,
            "kirigami: error: --method auto needs the forward model; drop --no-verify",
        ),
        (
            ["design", "{target}", "--rounded-ends"],
            2,
            "kirigami: error: rounded_ends: rounded ends need slit_style='slot'",
        ),
        (
            ["design", "{target}", "--end-ribbon-width", "2"],
            2,
            "kirigami: error: sheet.end_ribbon_width: 2 mm is wider than the ribbons (1.5 mm)",
        ),
        (["design", "{target}", "--boundary-width", "30"], 3, "leaves no room for ribbons"),
        (["design", "{target}", "--thickness", "6"], 3, "peak bending strain"),
    ],
)
def test_errors_are_one_line_with_distinct_exit_codes(cli, write_target, args, code, message):
    target = write_target(DOME)
    out = cli(*[a.replace("{target}", str(target)) for a in args], cwd=target.parent)
    assert out.code == code, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert "Traceback" not in out.stderr and out.stdout == ""
    assert not any(p.suffix in {".dxf", ".svg", ".json"} for p in target.parent.iterdir())


def test_graded_ends_say_how_wide_the_ribbons_are(cli, tmp_path):
    lemon = ROOT / "bench" / "targets" / "lemon.toml"
    out = cli("design", lemon, "-o", tmp_path, "--end-ribbon-width", "0.75", "--format", "json")
    assert out.code == 0, out.stderr
    assert "35 ribbons 4.43-40.68 mm long and 0.75-1.50 mm wide" in out.stdout
    uniform = cli("design", lemon, "-o", tmp_path, "--format", "json")
    assert "31 ribbons" in uniform.stdout and "mm wide" not in uniform.stdout


def test_a_searching_method_says_how_long_it_took_and_no_file_does(cli, write_target):
    import re

    target = write_target(DOME)
    runs = [
        cli(
            "design",
            target,
            "-o",
            target.parent / name,
            "--method",
            "optimize",
            "--boundary-samples",
            "32",
            "--format",
            "json",
        )
        for name in ("a", "b")
    ]
    for out in runs:
        assert out.code == 0, out.stderr
        (took,) = re.findall(
            r"^  optimize took (\d+\.\d) s, its verification included$", out.stdout, re.M
        )
        assert float(took) > 0.0
        assert re.search(r"^  refined in \d+ energy-model solves", out.stdout, re.M)
    # the time is the terminal's only: the reports stay byte-identical
    first, second = ((target.parent / n / "dome.json").read_bytes() for n in ("a", "b"))
    assert first == second and b"took" not in first
    affine = cli("design", target, "-o", target.parent / "c", "--format", "json")
    assert affine.code == 0 and " took " not in affine.stdout


def test_failed_run_leaves_existing_outputs_untouched(cli, write_target):
    target = write_target(DOME)
    out_dir = target.parent / "out"
    assert cli("design", target, "-o", out_dir).code == 0
    before = {p.name: p.read_bytes() for p in out_dir.iterdir()}
    bad = cli("design", target, "-o", out_dir, "--boundary-width", "30")
    assert bad.code == 3
    assert {p.name: p.read_bytes() for p in out_dir.iterdir()} == before


def test_unwritable_output_is_an_output_error(cli, write_target):
    target = write_target(DOME)
    blocker = target.parent / "file"
    blocker.write_text("not a directory")
    out = cli("design", target, "-o", blocker / "sub")
    assert out.code == 4, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr


def test_quiet_prints_nothing_and_the_summary_ends_with_the_files(cli, write_target):
    target = write_target(DOME)
    quiet = cli("design", target, "-o", target.parent / "q", "-q")
    assert quiet.code == 0 and quiet.stdout == "" and quiet.stderr == ""
    loud = cli("design", target, "-o", target.parent / "l", "--format", "json,svg")
    lines = loud.stdout.splitlines()
    assert lines[0].startswith("dome: eps_re = ")
    assert (
        lines[-1]
        == f"  wrote {target.parent / 'l' / 'dome.svg'}, {target.parent / 'l' / 'dome.json'}"
    )


# ------------------------------------------------------------- the defaults


def _option(command: click.Command, name: str) -> click.Option:
    (option,) = [p for p in command.params if p.name == name]
    assert isinstance(option, click.Option)
    return option


@pytest.mark.parametrize(
    "command, name, default",
    [
        (design, "method", defaults.METHOD),
        (design, "tolerance", defaults.TOLERANCE),
        (design, "max_error", defaults.MAX_ERROR),
        (design, "slit_style", defaults.SLIT_STYLE),
        (design, "kerf", defaults.KERF),
        (design, "stroke_width", defaults.STROKE_WIDTH),
        (design, "min_ligament", defaults.MIN_LIGAMENT),
        (design, "formats", ",".join(defaults.DESIGN_OUTPUTS)),
        (predict, "model", defaults.MODEL),
        (predict, "boundary_samples", defaults.BOUNDARY_SAMPLES),
        (predict, "formats", ",".join(defaults.PREDICT_OUTPUTS)),
    ],
)
def test_options_show_the_librarys_defaults(command, name, default):
    option = _option(command, name)
    assert option.default == default and option.show_default


def test_choices_are_the_librarys():
    assert tuple(_option(design, "method").type.choices) == defaults.METHODS
    assert tuple(_option(design, "slit_style").type.choices) == defaults.SLIT_STYLES
    assert tuple(_option(predict, "model").type.choices) == defaults.MODELS


def test_the_forward_model_uses_the_shared_resolution():
    import inspect

    assert inspect.signature(forward.predict).parameters["boundary_samples"].default == (
        defaults.BOUNDARY_SAMPLES
    )


def test_with_grip_tabs_the_summary_and_report_give_the_cut_parts_length(cli, tmp_path):
    """The laser cuts the sheet plus its tabs: both lengths are reported."""
    out = cli("design", DESIGNS / "droplet.toml", "--grip-tabs", "15", "-o", tmp_path)
    assert out.code == 0
    report = json.loads((tmp_path / "droplet.json").read_text())
    sheet, tabs = report["sheet"], report["grip_tabs"]
    assert sheet["width_with_tabs_mm"] == tabs["tab_ends_mm"]["flat"]
    assert sheet["width_with_tabs_mm"] == pytest.approx(sheet["width_mm"] + 2 * 15.0)
    line = out.stdout.splitlines()[2]
    assert line.startswith(
        f"  sheet {sheet['width_mm']:.2f} ({sheet['width_with_tabs_mm']:.2f} with grip tabs) x "
    )


class _Terminal:
    """A stream that says it is a terminal and keeps what is written."""

    def __init__(self, tty: bool = True):
        self.text, self.tty = "", tty

    def isatty(self) -> bool:
        return self.tty

    def write(self, text: str) -> None:
        self.text += text

    def flush(self) -> None:
        pass


def test_progress_lines_go_to_a_terminal_over_each_other_and_are_wiped():
    from kirigami_cli import progress
    from kirigami_cli.app.terminal import progress_lines as _progress

    ticks = iter([0.0, 0.1, 0.3, 0.35, 0.6])
    term = _Terminal()
    with _progress(False, stream=term, clock=lambda: next(ticks)):
        for k in range(5):
            progress.report(f"step {k}")
    # at most five a second: steps 1 and 3 come too soon after the one before
    assert term.text == "\r\x1b[Kstep 0\r\x1b[Kstep 2\r\x1b[Kstep 4\r\x1b[K"
    progress.report("after")  # no listener any more: nothing, nowhere
    assert term.text.endswith("step 4\r\x1b[K")


@pytest.mark.parametrize("quiet, tty", [(True, True), (False, False)])
def test_no_progress_with_quiet_or_off_a_terminal(quiet, tty):
    from kirigami_cli import progress
    from kirigami_cli.app.terminal import progress_lines as _progress

    term = _Terminal(tty)
    with _progress(quiet, stream=term):
        progress.report("step")
    assert term.text == ""


def test_a_planar_sweep_reports_which_strain_it_is_at():
    from kirigami_cli import progress
    from kirigami_cli.mechanics import forward

    lines: list[str] = []
    with progress.listening(lines.append):
        forward.sweep(forward.basic_precursor("circle"), [0.1, 0.2], **forward.PAPER_SHEET)
    assert lines == ["energy model: eps = 0.1000 (1 of 2)", "energy model: eps = 0.2000 (2 of 2)"]


def test_examples_copies_the_bundled_targets_which_then_design(cli, tmp_path):
    out = cli("examples", tmp_path / "ex")
    assert out.code == 0, out.stderr
    root = DESIGNS.parent
    count = len(list(DESIGNS.glob("*.toml"))) + len(list(DESIGNS.glob("fig1/*.toml"))) + 1
    assert out.stdout.startswith(f"wrote {count} files into {tmp_path / 'ex'}")
    for rel in ("designs/droplet.toml", "designs/fig1/circle.toml", "docs/target-format.md"):
        assert (tmp_path / "ex" / rel).read_bytes() == (root / rel).read_bytes()
    done = cli("design", tmp_path / "ex" / "designs" / "vase.toml", "-o", tmp_path / "o", "-q")
    assert done.code == 0 and (tmp_path / "o" / "vase.dxf").exists()


def test_examples_never_replace_an_edited_copy_unless_forced(cli, tmp_path):
    """Copied again over an untouched copy: fine. Over one the user edited: refused
    with one line, nothing written (the other files' mtimes stay); --force replaces."""
    assert cli("examples", tmp_path / "ex", "-q").code == 0
    assert cli("examples", tmp_path / "ex", "-q").code == 0
    edited = tmp_path / "ex" / "designs" / "vase.toml"
    edited.write_bytes(edited.read_bytes() + b"# my change\n")
    other = tmp_path / "ex" / "designs" / "droplet.toml"
    os.utime(other, (1_000_000_000, 1_000_000_000))
    out = cli("examples", tmp_path / "ex")
    assert out.code == 2 and out.stdout == ""
    assert out.stderr == (
        f"kirigami: error: {edited} is there already and differs from the bundled example: "
        "nothing was written (--force replaces it)\n"
    )
    assert edited.read_bytes().endswith(b"# my change\n")
    assert other.stat().st_mtime == 1_000_000_000
    assert cli("examples", tmp_path / "ex", "--force", "-q").code == 0
    assert edited.read_bytes() == (DESIGNS / "vase.toml").read_bytes()


def test_python_dash_m_runs_the_command():
    out = subprocess.run(
        [sys.executable, "-m", "kirigami_cli", "--version"], capture_output=True, text=True
    )
    assert out.returncode == 0 and out.stdout.strip().endswith("0.1.0")


@pytest.mark.parametrize(
    ("argv", "code", "stream", "text"),
    [
        (["--version"], 0, "out", "0.1.0"),
        (["design", "no-such.toml"], 2, "err", "kirigami: error:"),
    ],
)
def test_the_process_entry_keeps_exit_code_and_output_and_freezes_at_exit(
    monkeypatch, capsys, argv, code, stream, text
):
    import gc

    from kirigami_cli.__main__ import run

    frozen = []
    monkeypatch.setattr(gc, "freeze", lambda: frozen.append(True))
    monkeypatch.setattr(sys, "argv", ["kirigami", *argv])
    with pytest.raises(SystemExit) as exit_:
        run()
    assert exit_.value.code == code and frozen == [True]
    captured = capsys.readouterr()
    assert text in (captured.out if stream == "out" else captured.err)


def test_installed_command_reports_bad_input_with_its_exit_code(tmp_path):
    # through the console script (the process entry, frozen at exit): the same
    # one line and exit code as in process, and nothing written
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "kirigami_cli",
            "design",
            str(tmp_path / "none.toml"),
            "-o",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and out.stderr.startswith("kirigami: error:")
    assert len(out.stderr.strip().splitlines()) == 1 and not (tmp_path / "o").exists()
