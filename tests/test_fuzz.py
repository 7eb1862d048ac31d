"""Hard input: mutated and broken target files never get past the error handling.

The property: whatever a target file holds, reading and designing it either
succeeds with finite numbers and a valid outline, or raises a
:class:`~kirigami_cli.errors.KirigamiError` with a one-line message; through the
command, the user sees one ``kirigami: error:`` line and exit code 2 or 3, never
a traceback, and no output file appears.

The in-process fuzz runs a fixed sequence of examples (``derandomize``) so CI is
reproducible; set ``KIRIGAMI_FUZZ_EXAMPLES=2000`` to explore that many random
ones locally.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import subprocess
import tempfile
import tomllib
from pathlib import Path

import numpy as np
import pytest
from conftest import DESIGNS, DOME, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import Polygon

from kirigami_cli.design.fabrication import check_layout
from kirigami_cli.design.pipeline import make_design
from kirigami_cli.errors import InputError, KirigamiError
from kirigami_cli.geometry.layout import GripTabs, layout_from_precursor
from kirigami_cli.io.export import report_json
from kirigami_cli.io.target_file import load_target

BASES = {
    "droplet": (DESIGNS / "droplet.toml").read_text(encoding="utf-8"),
    "vase": (DESIGNS / "vase.toml").read_text(encoding="utf-8"),
    "dome": DOME,
}

_EXPLORE = os.environ.get("KIRIGAMI_FUZZ_EXAMPLES")
FUZZ = settings(
    max_examples=int(_EXPLORE) if _EXPLORE else 60,
    derandomize=not _EXPLORE,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)

ERROR_LINE = re.compile(r"^kirigami: error: \S.*$")


# ------------------------------------------------------------- TOML writer


def _toml_key(key: str) -> str:
    return key if re.fullmatch(r"[A-Za-z0-9_-]+", key) else json.dumps(key)


def _toml_value(value) -> str:
    """Inline TOML for the values a mutated target holds (tables inline)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in value.items())
        return "{ " + items + " }" if items else "{}"
    raise TypeError(type(value))


def to_toml(data: dict) -> str:
    return "".join(f"{_toml_key(k)} = {_toml_value(v)}\n" for k, v in data.items())


def test_toml_writer_round_trips_the_bases():
    for text in BASES.values():
        data = tomllib.loads(text)
        assert tomllib.loads(to_toml(data)) == data


# -------------------------------------------------------------- mutations


def _paths(node, prefix=()):
    """Every (path, value) below ``node``: keys of tables, indices of arrays."""
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        path = (*prefix, key)
        yield path, value
        if isinstance(value, dict | list):
            yield from _paths(value, path)


def _parent(data, path):
    node = data
    for key in path[:-1]:
        node = node[key]
    return node


NASTY_NUMBERS = st.one_of(
    st.sampled_from([0, 0.0, -0.0, -1, -1.5, math.nan, math.inf, -math.inf, 1e308, 1e-308]),
    st.sampled_from([1e6, -1e6, 5000, 1e-9, 2**63 - 1, 0.5, 1.3, 360.0, 720.5]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**7), 10**7),
)
OTHER_TYPES = st.sampled_from(
    ["0.5", "", "PET", True, False, [], {}, [1.0], [[0.0, 0.0]], {"a": 1}]
)
KNOWN_KEYS = st.sampled_from(
    ["units", "name", "sheet", "backbone", "boundary", "geodesic", "segments", "type", "radius",
     "thickness", "ribbon_width", "ribbon_count", "cut_width", "material", "points", "file",
     "samples", "sampling", "apex_to_chord", "start", "end", "center"]
)  # fmt: skip


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


@st.composite
def mutated_targets(draw):
    """(name, TOML text) of a bundled target with one to three mutations.

    Most mutations rescale a number (so many mutants stay valid and reach the
    design, layout and fabrication checks with unusual geometry) or replace it
    by a nasty one; the rest delete, rename or retype a key, or cut the file short.
    """
    name = draw(st.sampled_from(sorted(BASES)))
    text = BASES[name]
    data = tomllib.loads(text)
    for _ in range(draw(st.sampled_from([1, 1, 1, 2, 3]))):
        action = draw(
            st.sampled_from(["scale"] * 8 + ["number"] * 5 + ["delete", "delete"] + ["rename"] * 2
                            + ["type"] * 2 + ["truncate"])
        )  # fmt: skip
        if action == "truncate":
            # Anything from an empty file to all but the last byte.
            text = to_toml(data)
            return name, text[: draw(st.integers(0, len(text) - 1))]
        paths = list(_paths(data))
        if action in ("scale", "number"):
            paths = [(p, v) for p, v in paths if _is_number(v)]
        if not paths:
            break
        path, value = paths[draw(st.integers(0, len(paths) - 1))]
        parent, key = _parent(data, path), path[-1]
        if action == "scale":
            parent[key] = value * draw(st.floats(0.2, 5.0))
        elif action == "number":
            parent[key] = draw(NASTY_NUMBERS)
        elif action == "delete":
            del parent[key]
        elif action == "rename" and isinstance(parent, dict):
            new = draw(st.one_of(KNOWN_KEYS, st.just(f"{key}_x"), st.just(str(key).upper())))
            parent[new] = parent.pop(key)
        else:
            parent[key] = copy.deepcopy(draw(OTHER_TYPES))
    return name, to_toml(data)


SLIT_STYLES = st.sampled_from(
    [{"slit_style": "line"}, {"slit_style": "slot"}, {"slit_style": "slot", "rounded_ends": True}]
)
LAYOUTS = st.tuples(
    SLIT_STYLES,
    st.fixed_dictionaries(
        {
            "kerf": st.sampled_from([0.0, 0.05, 0.15]),
            "grip_tabs": st.sampled_from([None, GripTabs(10.0), GripTabs(6.0, 4.0, 0.0)]),
        }
    ),
).map(lambda parts: {**parts[0], **parts[1]})


def _all_finite(obj, where="$"):
    if isinstance(obj, dict):
        for k, v in obj.items():
            _all_finite(v, f"{where}.{k}")
    elif isinstance(obj, list | tuple):
        for i, v in enumerate(obj):
            _all_finite(v, f"{where}[{i}]")
    elif isinstance(obj, float | np.floating):
        assert math.isfinite(obj), f"{where} = {obj}"


@pytest.fixture(scope="module")
def fuzz_dir():
    with tempfile.TemporaryDirectory(prefix="kirigami-fuzz-") as d:
        yield Path(d)


@FUZZ
@given(case=mutated_targets(), options=LAYOUTS)
def test_mutated_targets_fail_only_with_one_line_kirigami_errors(fuzz_dir, case, options):
    name, text = case
    path = fuzz_dir / f"{name}.toml"
    path.write_text(text, encoding="utf-8")
    try:
        design = make_design(load_target(path))
        layout = layout_from_precursor(design.precursor, **options)
        warnings = check_layout(design.precursor, layout, kerf=options["kerf"])
    except KirigamiError as exc:
        message = str(exc)
        assert message.strip() and "\n" not in message, repr(message)
        assert exc.exit_code in (2, 3)
        return
    _all_finite(design.report)
    report_json(design.report)  # refuses NaN/inf and unsupported types itself
    assert Polygon(design.precursor.outline).is_valid
    assert all(isinstance(w, str) and "\n" not in w for w in [*design.warnings, *warnings])


# ------------------------------------------------------ through the command


def _run_all(exe, jobs):
    """Run ``[(args, cwd), ...]`` concurrently; return (code, stdout, stderr) of each."""
    procs = [
        subprocess.Popen(
            [exe, *map(str, args)],
            cwd=cwd,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for args, cwd in jobs
    ]
    results = []
    for proc in procs:
        out, err = proc.communicate(timeout=120)
        results.append((proc.returncode, out, err))
    return results


def _assert_clean_exit(code, stderr, out_dir):
    assert "Traceback" not in stderr, stderr
    if code == 0:
        return
    lines = stderr.strip().splitlines()
    assert code in (2, 3), stderr
    assert len(lines) == 1 and ERROR_LINE.match(lines[0]), stderr
    assert not out_dir.exists() or not any(out_dir.iterdir())


@settings(
    max_examples=int(_EXPLORE) // 10 if _EXPLORE else 10,
    derandomize=not _EXPLORE,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    database=None,
)
@given(case=mutated_targets())
def test_mutated_targets_through_the_command_in_process(case):
    name, text = case
    with tempfile.TemporaryDirectory(prefix="kirigami-cli-fuzz-") as d:
        root = Path(d)
        target = root / f"{name}.toml"
        target.write_text(text, encoding="utf-8")
        done = run_cli("design", target, "-o", root / "out", "-q", cwd=root)
        _assert_clean_exit(done.code, done.stderr, root / "out")
        if done.code == 0:
            assert done.stdout == ""
            assert all(line.startswith("kirigami: warning: ") for line in done.stderr.splitlines())


# One example of three mutants through the installed command, run side by side: each
# run starts a fresh interpreter, which is what dominates the time.
@settings(max_examples=1, deadline=None, derandomize=True, database=None)
@given(cases=st.lists(mutated_targets(), min_size=3, max_size=3))
def test_mutated_targets_through_the_command(kirigami_exe, cases):
    with tempfile.TemporaryDirectory(prefix="kirigami-cli-fuzz-") as d:
        root = Path(d)
        jobs = []
        for k, (name, text) in enumerate(cases):
            (root / f"{k}").mkdir()
            target = root / f"{k}" / f"{name}.toml"
            target.write_text(text, encoding="utf-8")
            jobs.append((["design", target, "-o", root / f"{k}" / "out", "-q"], root / f"{k}"))
        for k, (code, _, err) in enumerate(_run_all(kirigami_exe, jobs)):
            _assert_clean_exit(code, err, root / f"{k}" / "out")


# ------------------------------------------------- named kinds of bad input


def _csv_target(tmp_path, rows: str) -> Path:
    (tmp_path / "profile.csv").write_text(rows)
    arc = DOME.split("segments = ")[1].split("\n")[0]
    (tmp_path / "t.toml").write_text(DOME.replace(arc, '[{ type = "csv", file = "profile.csv" }]'))
    return tmp_path / "t.toml"


@pytest.mark.parametrize(
    "rows, message",
    [
        (
            "x,z\n-10,0\n0,nan\n10,0\n",
            r"^backbone.segments\[0\].file: profile.csv line 3: not a finite",
        ),
        (
            "x,z\n-10,0\n0,inf\n10,0\n",
            r"^backbone.segments\[0\].file: profile.csv line 3: not a finite",
        ),
        ("x,z\n-10,0\n0,five\n10,0\n", r"profile.csv line 3: not a number$"),
        ("x,z\n-10\n", r"profile.csv line 2: needs two columns$"),
        ("x,z\n", r"profile.csv has fewer than two points$"),
        ("-10,0\n0,1e9\n10,0\n", r"profile.csv line 2: coordinate beyond 1500 mm$"),
    ],
    ids=["nan", "inf", "word", "one column", "empty", "huge"],
)
def test_bad_csv_is_refused_with_its_line(tmp_path, rows, message):
    with pytest.raises(InputError, match=message) as info:
        load_target(_csv_target(tmp_path, rows))
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", r"^units: is required but missing$"),
        (b"\n\n# only a comment\n", r"^units: is required but missing$"),
        (b"\xff\xfeu\x00n\x00", r"^cannot read target file .*t\.toml: not UTF-8 text \(byte 0\)"),
        ('units = "mm"\nname = "caf\u00e9"\n'.encode("latin-1"), r"^cannot read target file"),
        (b'units = "mm"\n[sheet]\nthickness = 0.1\n[sheet]\n', r"t\.toml is not valid TOML"),
    ],
    ids=["empty", "comment only", "utf-16", "latin-1", "duplicate table"],
)
def test_unreadable_target_files(tmp_path, content, message):
    (tmp_path / "t.toml").write_bytes(content)
    with pytest.raises(InputError, match=message) as info:
        load_target(tmp_path / "t.toml")
    assert "\n" not in str(info.value)


def test_directory_as_target_in_process(tmp_path):
    with pytest.raises(InputError, match=r"^cannot read target file .*: it is a directory"):
        load_target(tmp_path)


def _command_cases(root: Path):
    """(id, args, expected code, regex of the one error line) through the command."""
    (root / "csv").mkdir()
    csv_target = _csv_target(root / "csv", "x,z\n-10,0\n0,nan\n10,0\n")
    files = {
        "dome.toml": DOME.encode(),
        "empty.toml": b"",
        "latin1.toml": 'units = "mm"\nname = "caf\u00e9"\n'.encode("latin-1"),
        "broken.toml": DOME[: len(DOME) // 2].encode(),
    }
    for file_name, content in files.items():
        (root / file_name).write_bytes(content)
    (root / "adir.toml").mkdir()
    dome = root / "dome.toml"
    return [
        ("million ribbons", [dome, "--ribbon-count", "1000000"], 2,
         r"sheet\.ribbon_count: must be <= 5000, not 1e\+06$"),
        ("zero ribbons", [dome, "--ribbon-count", "0"], 2, r"sheet\.ribbon_count: must be > 0"),
        ("csv with nan", [csv_target], 2, r"profile\.csv line 3: not a finite number$"),
        ("empty file", [root / "empty.toml"], 2, r"units: is required but missing$"),
        ("not utf-8", [root / "latin1.toml"], 2, r"cannot read target file .*: not UTF-8 text"),
        ("truncated", [root / "broken.toml"], 2, r"(is not valid TOML|is required but missing)"),
        ("directory", [root / "adir.toml"], 2, r"is a directory"),
        ("inf kerf", [dome, "--kerf", "inf"], 2, r"--kerf: must be finite"),
        ("absurd cut", [dome, "--cut-width", "1e300"], 2, r"sheet\.cut_width: must be <= 1500"),
    ]  # fmt: skip


def test_bad_input_through_the_command(tmp_path):
    cases = _command_cases(tmp_path)
    for k, (case, args, code, message) in enumerate(cases):
        done = run_cli("design", *args, "-o", tmp_path / f"out{k}", cwd=tmp_path)
        got, out, err = done.code, done.stdout, done.stderr
        assert got == code, f"{case}: exit {got}: {err}"
        lines = err.strip().splitlines()
        assert len(lines) == 1 and ERROR_LINE.match(lines[0]), f"{case}: {err}"
        assert re.search(message, lines[0]), f"{case}: {lines[0]}"
        assert out == "" and not (tmp_path / f"out{k}").exists(), case


def test_nearly_flat_cross_section_does_not_get_through(write_target):
    # h/c = 1e-5 is a valid number, but the outline derived from it is 2 km wide:
    # the design or, failing that, the fabrication checks must refuse it.
    text = DOME.replace("apex_to_chord = 0.5", "apex_to_chord = 1e-5")
    with pytest.raises(KirigamiError) as info:
        design = make_design(load_target(write_target(text)))
        check_layout(design.precursor, layout_from_precursor(design.precursor))
    assert "\n" not in str(info.value)


def test_vanishing_apex_to_chord_is_a_kirigami_error(write_target):
    text = DOME.replace("apex_to_chord = 0.5", "apex_to_chord = 1e-308")
    with pytest.raises(KirigamiError, match=r"^geodesic.apex_to_chord: must be >= 0.001"):
        make_design(load_target(write_target(text)))
