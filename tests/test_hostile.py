"""Hostile names, files and interruptions: refused in one line, outputs all-or-nothing.

Each test pins one case that once broke a promise (a traceback, a write outside
``-o``, a mixed set of outputs, an unbounded read).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from conftest import DESIGNS, DOME, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from kirigami_cli.errors import InputError
from kirigami_cli.io.export import files as files_module
from kirigami_cli.io.export import write_outputs
from kirigami_cli.io.inputs import check_name, printable, read_bytes
from kirigami_cli.limits import MAX_TARGET_BYTES

ROOT = Path(__file__).resolve().parent.parent


def tree(root: Path) -> dict[str, bytes]:
    """Every file under ``root`` by relative path, with its contents."""
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


def dome_named(name_line: str) -> str:
    return DOME.replace('name = "dome"', name_line)


# -- names that become paths ------------------------------------------------------


@pytest.mark.parametrize(
    "name_line, message",
    [
        ('name = "."', r"^name: '\.' is not a file name$"),
        ('name = ".."', r"^name: '\.\.' is not a file name$"),
        ('name = "/elsewhere/x"', r"^name: must not contain '/'"),
        ('name = "../../e"', r"^name: must not start with '\.'"),
        ('name = "a/../../e"', r"^name: must not contain '/'"),
        ('name = "a\\\\b"', r"^name: must not contain '\\'"),
        ('name = "a\\u0000b"', r"^name: contains the control or format character U\+0000"),
        ('name = "a\\u001b[31mred"', r"control or format character U\+001B"),
        ('name = "abc\\u202etxt.exe"', r"control or format character U\+202E"),
        ('name = "line\\nbreak"', r"control or format character U\+000A"),
        ('name = ".hidden"', r"must not start with '\.'"),
        ('name = "-rf"', r"must not start with '-'"),
        ('name = " padded "', r"must not start or end with a space"),
        ('name = "a:b"', r"must not contain ':'"),
        ('name = ""', r"^name: must not be empty$"),
        ("name = 5", r"^name: must be a string, not int$"),
        (f'name = "{"x" * 300}"', r"^name: is 300 characters long; names are at most 120"),
    ],
)
def test_target_names_that_would_escape_or_garble_are_refused(cli, tmp_path, name_line, message):
    target = tmp_path / "t.toml"
    target.write_text(dome_named(name_line), encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()  # an existing -o: the long name once failed outside the try block
    before = tree(tmp_path)
    result = cli("design", target, "-o", out, "--no-verify")
    assert result.code == 2, result.stderr
    assert len(result.error_lines) == 1, result.stderr

    assert re.search(message, result.error_lines[0].removeprefix("kirigami: error: "))
    assert tree(tmp_path) == before


def test_dots_in_a_name_are_kept(cli, tmp_path):
    """``v1.2`` once wrote ``v1.dxf``, so two versions overwrote each other."""
    out = tmp_path / "out"
    for version in ("v1.2", "v1.3"):
        target = tmp_path / f"{version}.toml"
        target.write_text(dome_named(f'name = "{version}"'), encoding="utf-8")
        result = cli("design", target, "-o", out, "--no-verify", "-q")
        assert result.code == 0, result.stderr
    assert sorted(p.name for p in out.iterdir()) == [
        f"v1.{k}.{ext}" for k in (2, 3) for ext in ("dxf", "json", "svg")
    ]


def test_name_from_a_hidden_file_name_says_where_it_came_from(cli, tmp_path):
    target = tmp_path / ".dome.toml"
    target.write_text(DOME.replace('name = "dome"\n', ""), encoding="utf-8")
    result = cli("design", target, "-o", tmp_path / "o", "--no-verify")
    assert result.code == 2
    assert "taken from the file name" in result.error_lines[0]


def test_dot_name_with_the_default_output_dir(cli, tmp_path, monkeypatch):
    """``name = "."`` with the default ``-o .`` once gave a traceback."""
    monkeypatch.chdir(tmp_path)
    Path("t.toml").write_text(dome_named('name = "."'), encoding="utf-8")
    result = cli("design", "t.toml", "--no-verify")
    assert result.code == 2 and "'.' is not a file name" in result.stderr
    assert sorted(os.listdir(tmp_path)) == ["t.toml"]


@pytest.fixture(scope="module")
def design_dir(tmp_path_factory):
    """A droplet designed without verification: ``droplet.{dxf,json}`` in a fresh directory."""
    work = tmp_path_factory.mktemp("report")
    result = run_cli("design", DESIGNS / "droplet.toml", "-o", work, "--no-verify", "-q")
    assert result.code == 0, result.stderr
    return work


@pytest.mark.parametrize(
    "name, message",
    [
        ("/elsewhere/x", r"droplet\.json: name: must not contain '/'"),
        ("../../e", r"droplet\.json: name: must not start with '\.'"),
        (5, r"droplet\.json: name: must be a string, not int"),
        (None, r"droplet\.json: name: must be a string, not NoneType"),
        (["x"], r"droplet\.json: name: must be a string, not list"),
        ("\u202eevil", r"droplet\.json: name: contains the control or format character U\+202E"),
    ],
)
def test_report_names_are_validated_where_they_enter(cli, design_dir, tmp_path, name, message):
    """A report's ``name`` once became predict's output stem unchecked (path traversal)."""
    work = tmp_path / "w"
    work.mkdir()
    for ext in ("dxf", "json"):
        (work / f"droplet.{ext}").write_bytes((design_dir / f"droplet.{ext}").read_bytes())
    report = json.loads((work / "droplet.json").read_text())
    report["name"] = name
    (work / "droplet.json").write_text(json.dumps(report))
    out = tmp_path / "a" / "b" / "out"
    before = tree(tmp_path)
    result = cli("predict", work / "droplet.json", "-o", out, "--format", "json")
    assert result.code == 2, result.stderr

    assert re.search(message, result.error_lines[0]), result.stderr
    assert tree(tmp_path) == before and not (tmp_path / "a").exists()


def test_a_dxf_that_is_not_the_reports_is_detected(cli, design_dir, tmp_path):
    """What a killed or concurrent run leaves (a new DXF beside an old report) is refused."""
    work = tmp_path / "w"
    work.mkdir()
    (work / "droplet.json").write_bytes((design_dir / "droplet.json").read_bytes())
    other = tmp_path / "other"
    done = cli(
        "design", DESIGNS / "droplet.toml", "-o", other, "--ribbon-count", "12", "--no-verify", "-q"
    )
    assert done.code == 0, done.stderr
    (work / "droplet.dxf").write_bytes((other / "droplet.dxf").read_bytes())
    result = cli("predict", work / "droplet.json", "-o", tmp_path / "p")
    assert result.code == 2
    assert "droplet.dxf is not the cut file droplet.json was written with" in result.stderr
    # the matching pair is accepted, and the report lists exactly its siblings
    (work / "droplet.dxf").write_bytes((design_dir / "droplet.dxf").read_bytes())
    listed = json.loads((work / "droplet.json").read_text())["outputs"]
    assert sorted(listed) == ["droplet.dxf", "droplet.svg"]
    assert all(v.startswith("sha256:") and len(v) == 71 for v in listed.values())


def test_printable_escapes_what_would_act_on_a_terminal():
    assert printable("ok\nnext") == "ok\nnext"
    assert printable("a\x1b[31mb") == "a\\x1b[31mb"
    assert printable("x\u202ey") == "x\\u202ey"
    assert check_name("v1.2 final") == "v1.2 final"


# -- bounded reads -----------------------------------------------------------------


@pytest.mark.parametrize(
    "path, message",
    [
        (
            "/dev/zero",
            r"cannot read target file /dev/zero: not a regular file \(a character device\)",
        ),
        ("/dev/urandom", r"not a regular file \(a character device\)"),
    ],
)
def test_devices_are_not_read(cli, path, message):
    result = cli("design", path)
    assert result.code == 2 and len(result.error_lines) == 1

    assert re.search(message, result.error_lines[0])


def test_a_fifo_is_refused_without_blocking(cli, tmp_path):
    fifo = tmp_path / "pipe.toml"
    os.mkfifo(fifo)
    result = cli("design", fifo)  # would block forever if it were opened for reading
    assert result.code == 2 and "not a regular file (a FIFO)" in result.stderr
    dxf = tmp_path / "pipe.dxf"
    os.mkfifo(dxf)
    result = cli("predict", dxf, "--strain", "0.1")
    assert result.code == 2 and "not a regular file (a FIFO)" in result.stderr
    assert "not found" not in result.stderr


def test_a_link_to_dev_zero_named_dxf_is_not_not_found(cli, tmp_path):
    link = tmp_path / "zero.dxf"
    link.symlink_to("/dev/zero")
    result = cli("predict", link, "--strain", "0.1")
    assert result.code == 2 and "not a regular file (a character device)" in result.stderr


def test_csv_segment_from_a_device_or_too_large(cli, tmp_path):
    arc = DOME.splitlines()[5]
    assert arc.startswith('segments = [{ type = "arc"')
    text = DOME.replace(arc, 'segments = [{ type = "csv", file = "FILE" }]')
    target = tmp_path / "t.toml"
    target.write_text(text.replace("FILE", "/dev/zero"), encoding="utf-8")
    result = cli("design", target, "--no-verify", "-o", tmp_path / "o")
    assert result.code == 2
    assert "backbone.segments[0].file: cannot read CSV file /dev/zero: not a regular" in (
        result.stderr
    )
    big = tmp_path / "big.csv"
    with big.open("wb") as handle:
        handle.truncate(17 << 20)  # sparse: no 17 MiB written to disk
    target.write_text(text.replace("FILE", "big.csv"), encoding="utf-8")
    result = cli("design", target, "--no-verify", "-o", tmp_path / "o")
    assert result.code == 2 and "the limit is 16 MiB" in result.stderr


def test_a_target_beyond_the_size_limit_is_refused_unread(tmp_path):
    big = tmp_path / "big.toml"
    with big.open("wb") as handle:
        handle.truncate(MAX_TARGET_BYTES + 1)
    with pytest.raises(InputError, match=r"big\.toml is 1\.0 MiB; the limit is 1 MiB"):
        read_bytes(big, what="target file", limit=MAX_TARGET_BYTES)
    assert read_bytes(big, what="x", limit=MAX_TARGET_BYTES + 1) == bytes(MAX_TARGET_BYTES + 1)


# -- plausible input that once gave a traceback --------------------------------------


def test_toml_nested_500_deep(cli, tmp_path):
    target = tmp_path / "deep.toml"
    target.write_text("x = " + "[" * 500 + "]" * 500 + "\n", encoding="utf-8")
    result = cli("design", target)
    assert result.code == 2
    assert result.error_lines == ["kirigami: error: deep.toml nests arrays or tables too deeply"]


def test_a_too_long_output_directory_is_an_output_error(cli, tmp_path):
    target = tmp_path / "t.toml"
    target.write_text(DOME, encoding="utf-8")
    result = cli("design", target, "-o", tmp_path / ("d" * 300), "--no-verify")
    assert result.code == 4 and "File name too long" in result.stderr, result.stderr


def test_a_write_only_output_directory_is_not_an_input_error(cli, tmp_path, monkeypatch):
    """A 0333 directory was refused by option parsing (exit 2) as 'not readable'."""
    target = tmp_path / "t.toml"
    target.write_text(DOME, encoding="utf-8")
    out = tmp_path / "out"
    out.mkdir()
    real_access = os.access

    def no_read(path, mode, *args, **kwargs):  # what a non-root user sees in 0333
        if os.fspath(path) == os.fspath(out) and mode & os.R_OK:
            return False
        return real_access(path, mode, *args, **kwargs)

    monkeypatch.setattr(os, "access", no_read)
    result = cli("design", target, "-o", out, "--no-verify", "-q")
    assert result.code == 0, result.stderr
    assert (out / "dome.dxf").is_file()


@pytest.mark.parametrize("value", ["1e-300", "0.0001"])
def test_thickness_below_a_micrometre(cli, tmp_path, value):
    """Once the internal 'B must be positive'."""
    target = tmp_path / "t.toml"
    target.write_text(DOME, encoding="utf-8")
    result = cli("design", target, "--thickness", value, "--no-verify")
    assert result.code == 2
    assert "sheet.thickness: must be >= 0.001" in result.stderr
    result = cli(
        "predict", DESIGNS / "fig1" / "circle.toml", "--strain", "0.2", "--thickness", value
    )
    assert result.code == 2 and "--thickness: must be >= 0.001" in result.stderr


def test_an_inf_coordinate_is_one_line_without_warnings(tmp_path):
    target = tmp_path / "t.toml"
    target.write_text(
        DOME.replace(
            'segments = [{ type = "arc", center = [0.0, -15.0]',
            'segments = [{ type = "arc", center = [inf, 0.0]',
        ),
        encoding="utf-8",
    )
    exe = Path(sys.executable).with_name("kirigami")
    done = subprocess.run(
        [str(exe), "design", str(target), "-o", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "default"},
    )
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        "kirigami: error: backbone.segments[0].center[0]: must be finite, not inf"
    ]


# -- all-or-nothing writes ---------------------------------------------------------


@pytest.fixture
def sigint_raises():
    """SIGINT raising KeyboardInterrupt, as in a terminal: a shell starts background
    jobs (and so, often, CI runs) with SIGINT ignored."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_a_sigint_during_the_commit_is_delivered_after_it(tmp_path, monkeypatch, sigint_raises):
    """SIGINT between two renames once left a new DXF beside the old JSON."""
    paths = [tmp_path / f"set.{ext}" for ext in ("dxf", "svg", "json")]
    for p in paths:
        p.write_text("old")
    real_replace = os.replace
    calls = []

    def replace_then_signal(src, dst):
        real_replace(src, dst)
        calls.append(dst)
        if len(calls) == 1:
            signal.raise_signal(signal.SIGINT)  # pending: signals are blocked here

    monkeypatch.setattr(files_module.os, "replace", replace_then_signal)
    with pytest.raises(KeyboardInterrupt):
        write_outputs({p: "new" for p in paths})
    assert len(calls) == 3
    assert [p.read_text() for p in paths] == ["new"] * 3
    assert sorted(os.listdir(tmp_path)) == sorted(p.name for p in paths)


def test_an_interrupt_while_writing_temporaries_keeps_the_old_set(tmp_path, monkeypatch):
    paths = [tmp_path / f"set.{ext}" for ext in ("dxf", "svg", "json")]
    for p in paths:
        p.write_text("old")
    real_fsync = os.fsync
    count = []

    def fsync_then_interrupt(fd):
        real_fsync(fd)
        count.append(fd)
        if len(count) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(files_module.os, "fsync", fsync_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_outputs({p: "new" for p in paths})
    assert [p.read_text() for p in paths] == ["old"] * 3
    assert sorted(os.listdir(tmp_path)) == sorted(p.name for p in paths)


def test_stale_temporaries_of_a_killed_run_are_removed(tmp_path):
    target = tmp_path / "set.dxf"
    stale = [tmp_path / ".set.dxf.ab_cd123.tmp", tmp_path / ".set.dxf.zz9x_0k1.bak"]
    keep = [tmp_path / ".set.dxf.notours", tmp_path / ".other.dxf.ab_cd123.tmp"]
    for p in stale + keep:
        p.write_text("x")
    write_outputs({target: "new"})
    assert sorted(os.listdir(tmp_path)) == sorted(["set.dxf", *(p.name for p in keep)])


def test_two_writers_take_turns(tmp_path, monkeypatch):
    """Two runs writing one name into one directory: the last set wins whole."""
    a_paths = [tmp_path / f"x.{ext}" for ext in ("dxf", "svg", "json")]
    real_replace = os.replace
    state = {"second": None, "entered": threading.Event()}

    def second_writer():
        state["entered"].set()
        write_outputs({p: "second" for p in a_paths})

    def replace_and_race(src, dst):
        real_replace(src, dst)
        if state["second"] is None and threading.current_thread() is threading.main_thread():
            state["second"] = threading.Thread(target=second_writer)
            state["second"].start()
            state["entered"].wait()
            time.sleep(0.2)  # the second writer would interleave here without the lock
            assert not any(p.exists() and p.read_text() == "second" for p in a_paths)

    monkeypatch.setattr(files_module.os, "replace", replace_and_race)
    write_outputs({p: "first" for p in a_paths})
    assert [p.read_text() for p in a_paths] == ["first"] * 3
    state["second"].join(timeout=30)
    assert [p.read_text() for p in a_paths] == ["second"] * 3
    assert sorted(os.listdir(tmp_path)) == sorted(p.name for p in a_paths)


_WRITER = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    import signal
    from kirigami_cli.app.terminal import handle_termination as _handle_termination
    from kirigami_cli.io.export.files import write_outputs

    # as in a terminal, even when the tests run as a background job (SIGINT ignored)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    _handle_termination()
    directory = Path(sys.argv[1])
    files = {directory / f"set{k}.bin": bytes([65 + k]) * (4 << 20) for k in range(6)}
    print("ready", flush=True)
    write_outputs(files)
    print("done", flush=True)
    """
)


#: Interruptions tried by the property test (``make stress`` tries many more).
SIGNAL_EXAMPLES = int(os.environ.get("KIRIGAMI_SIGNAL_EXAMPLES", "6"))


@settings(
    max_examples=SIGNAL_EXAMPLES,
    deadline=None,
    derandomize="KIRIGAMI_SIGNAL_EXAMPLES" not in os.environ,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(
    delay=st.floats(min_value=0.0, max_value=0.08),
    signum=st.sampled_from([signal.SIGINT, signal.SIGTERM]),
)
def test_an_interrupted_run_leaves_the_old_or_the_new_set(tmp_path_factory, delay, signum):
    """Property: SIGINT/SIGTERM at a random moment: one complete set, no stray files."""
    directory = tmp_path_factory.mktemp("interrupted")
    old = {f"set{k}.bin": b"old" for k in range(6)}
    for name, data in old.items():
        (directory / name).write_bytes(data)
    with subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(directory)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        cwd=ROOT,
    ) as proc:
        assert proc.stdout.readline() == b"ready\n"
        time.sleep(delay)
        proc.send_signal(signum)
        proc.wait(timeout=60)
    now = {p.name: p.read_bytes() for p in directory.iterdir()}
    assert sorted(now) == sorted(old), f"stray files: {sorted(now)}"
    new = {f"set{k}.bin": bytes([65 + k]) * (4 << 20) for k in range(6)}
    assert now in (old, new), "a mixed set of outputs"


def _catches(pid: int, signum: int) -> bool:
    """Whether process ``pid`` has a handler for ``signum`` (Linux: /proc/PID/status)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    mask = next(line.split()[1] for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(mask, 16) >> (signum - 1) & 1)


def _signal_state(pid: int) -> str:
    """The blocked, ignored and caught signal masks of process ``pid`` (Linux)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return "no /proc status"
    return ", ".join(
        line for line in status.splitlines() if line.startswith(("SigBlk", "SigIgn", "SigCgt"))
    )


def test_sigterm_through_the_command_is_one_line(tmp_path):
    """The CLI turns SIGTERM into a clean exit 143 that leaves nothing behind.

    The signal goes once the command has its handler (on a loaded machine the
    start-up alone took more than the 0.8 s this test once waited blind, and the
    default action killed the process)."""
    exe = Path(sys.executable).with_name("kirigami")
    with subprocess.Popen(
        [str(exe), "design", str(DESIGNS / "vase.toml"), "-o", str(tmp_path / "o")]
        + ["--method", "optimize"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    ) as proc:
        deadline = time.monotonic() + 60.0
        caught = False
        while not (caught := _catches(proc.pid, signal.SIGTERM)) and time.monotonic() < deadline:
            if proc.poll() is not None or not Path("/proc").is_dir():
                break
            time.sleep(0.02)
        time.sleep(0.3)  # inside the design, long before any file is written
        # what the child's signals were when the signal went (for a failure's message)
        state = _signal_state(proc.pid)
        running = proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, (
        f"handler seen: {caught}; running when signalled: {running}; {state}; stderr: {err}"
    )
    assert err.strip().splitlines()[-1] == "kirigami: error: terminated by SIGTERM"
    assert not (tmp_path / "o").exists()


# -- messages that tell the truth ------------------------------------------------------


def test_an_absurd_thickness_is_warned_about_in_predict(cli, tmp_path):
    """A 10 mm PET sheet once printed a 93 % bending strain and nothing else."""
    result = cli(
        "predict",
        DESIGNS / "fig1" / "circle.toml",
        "--strain",
        "0.3",
        "--thickness",
        "10",
        "-o",
        tmp_path,
        "--format",
        "json",
    )
    assert result.code == 0, result.stderr
    warnings = [ln for ln in result.stderr.splitlines() if ln.startswith("kirigami: warning:")]
    assert len(warnings) == 1 and "past the PET limit of 10 %" in warnings[0]
    report = json.loads((tmp_path / "fig1-circle-pred.json").read_text())
    assert report["warnings"] == [warnings[0].removeprefix("kirigami: warning: ")]
    result = cli("predict", DESIGNS / "fig1" / "circle.toml", "--strain", "0.3", "-o", tmp_path)
    assert "warning" not in result.stderr


def _sheet_dxf_in_default_units(path: Path) -> None:
    """A 40 x 20 sheet drawn in mm by a script that never set units (ezdxf stamps m)."""
    import ezdxf

    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_lwpolyline([(0, 0), (40, 0), (40, 20), (0, 20)], close=True)
    for k in range(1, 20):
        msp.add_line((2.0 * k, 2.0), (2.0 * k, 18.0))
    doc.saveas(path)


def test_a_dxf_in_ezdxfs_default_metres_is_warned_about_and_can_be_overridden(cli, tmp_path):
    dxf = tmp_path / "sheet.dxf"
    _sheet_dxf_in_default_units(dxf)
    result = cli("predict", dxf, "--strain", "0.05", "-o", tmp_path / "m", "--format", "json")
    assert result.code == 0, result.stderr
    assert "read the DXF in m ($INSUNITS 6)" in result.stdout
    assert "the sheet is 40000 x 20000 mm" in result.stderr
    report = json.loads((tmp_path / "m" / "sheet-pred.json").read_text())
    assert report["dxf_units"]["name"] == "m" and report["warnings"]
    result = cli(
        "predict",
        dxf,
        "--strain",
        "0.05",
        "--dxf-units",
        "mm",
        "-o",
        tmp_path / "mm",
        "--format",
        "json",
    )
    assert result.code == 0, result.stderr
    assert "warning" not in result.stderr
    result = cli("predict", dxf, "--strain", "0.05", "--dxf-units", "furlong")
    assert result.code == 2 and len(result.error_lines) == 1


def test_a_directory_that_cannot_be_opened_is_locked_through_a_file(tmp_path, monkeypatch):
    """Mode 0333 (write, no read): the lock falls back to a lock file; the write succeeds."""
    real_open = os.open

    def no_read_dir(path, flags, *args, **kwargs):
        if os.fspath(path) == os.fspath(tmp_path) and not flags & (os.O_WRONLY | os.O_RDWR):
            raise PermissionError(13, "Permission denied")
        return real_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(files_module.os, "open", no_read_dir)
    write_outputs({tmp_path / "a.dxf": "new"})
    assert sorted(os.listdir(tmp_path)) == [files_module.LOCK_FILE, "a.dxf"]
