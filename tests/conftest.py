"""Shared fixtures: paths, a target-file writer, the command in-process and installed."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings

# CI replays the same examples every run (a landing must not hang on a new random
# draw); a developer's run keeps drawing new ones, and keeps any failure it finds
# in .hypothesis/ to replay
settings.register_profile("ci", derandomize=True)
if os.environ.get("CI"):
    settings.load_profile("ci")

ROOT = Path(__file__).resolve().parent.parent
DESIGNS = ROOT / "designs"


@pytest.fixture
def write_target(tmp_path):
    """Write TOML text to a file in a fresh directory and return its path."""

    def _write(text: str, name: str = "target.toml") -> Path:
        path = tmp_path / name
        path.write_text(text, encoding="utf-8")
        return path

    return _write


@pytest.fixture(scope="session")
def kirigami_exe() -> str:
    """The installed console script (tests run it as a user would)."""
    exe = Path(sys.executable).with_name("kirigami")
    if exe.exists():
        return str(exe)
    found = shutil.which("kirigami")
    if not found:
        pytest.fail("the `kirigami` command is not installed (pip install -e .)")
    return found


#: A minimal valid target: a circle-arc backbone (a spherical cap 10 mm high over
#: 40 mm), round cross-sections.
DOME = """
units = "mm"
name = "dome"

[backbone]
segments = [{ type = "arc", center = [0.0, -15.0], radius = 25.0, start_angle = 143.13010235415598, end_angle = 36.86989764584402 }]

[geodesic]
apex_to_chord = 0.5

[sheet]
thickness = 0.127
ribbon_width = 1.5
cut_width = 0.2
boundary_width = 1.5
"""


def circle_outline(radius=30.0, n=240):
    """Closed circular outline centred on the origin, shape (n, 2) (mm)."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([radius * np.cos(t), radius * np.sin(t)])


def droplet_outline(length=40.0, width=25.0, n=300):
    """Teardrop with its tip at (length, 0), shape (n, 2) (mm)."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.column_stack([length * np.cos(t), width * np.sin(t) * np.sin(t / 2.0)])


class CliResult:
    """Exit code and the two streams of one in-process ``kirigami`` run."""

    def __init__(self, code: int, stdout: str, stderr: str):
        self.code, self.stdout, self.stderr = code, stdout, stderr

    @property
    def error_lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.startswith("kirigami: error:")]


def run_cli(*args, cwd: Path | None = None) -> CliResult:
    """Run ``kirigami ARGS...`` in-process (click's CliRunner), in ``cwd`` if given.

    The command's own error handling runs as in the installed command (one
    ``kirigami: error:`` line, the exit code); an exception that escapes it is a
    bug and fails the test with its traceback.
    """
    import os

    from click.testing import CliRunner

    from kirigami_cli.cli import main

    before = os.getcwd()
    if cwd is not None:
        os.chdir(cwd)
    try:
        result = CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)
    finally:
        os.chdir(before)
    return CliResult(result.exit_code, result.stdout, result.stderr)


@pytest.fixture
def cli():
    """Run ``kirigami ARGS...`` in-process: ``cli(*args, cwd=None) -> CliResult``."""
    return run_cli


def bezier_target(length, height, c1, c2, apex_to_chord, ribbon_width=1.5) -> dict:
    """A target table with one cubic Bezier backbone over [0, length] rising to
    ``height * length / 2``, its inner control points ``c1``, ``c2`` (0..1) of the
    way in from the ends: the random targets of the property tests."""
    h = height * length / 2
    return {
        "units": "mm",
        "name": "random",
        "backbone": {
            "segments": [
                {
                    "type": "bezier",
                    "points": [
                        [0.0, 0.0],
                        [c1 * length / 2, h],
                        [length - c2 * length / 2, h],
                        [length, 0.0],
                    ],
                }
            ]
        },
        "geodesic": {"apex_to_chord": apex_to_chord},
        "sheet": {"ribbon_width": ribbon_width, "cut_width": 0.2, "boundary_width": 1.0},
        "sampling": {"samples": 201},
    }


def count_solves(monkeypatch) -> list[float]:
    """The strains of every energy-model equilibrium solve from now on (a list
    that fills as the test runs)."""
    from kirigami_cli.mechanics import equilibrium

    strains: list[float] = []
    original = equilibrium.EnergySolver.solve

    def counted(self, strain, state_start):
        strains.append(strain)
        return original(self, strain, state_start)

    monkeypatch.setattr(equilibrium.EnergySolver, "solve", counted)
    return strains


def sheet_builder(sheet):
    """``build(outline, slit_x=None, graded=False)`` laying slits by a target's
    ``[sheet]`` rules as the pipeline's builder does (4 ribbon widths the shortest
    slit; ``graded``: graded ends down to half the ribbon width)."""
    from kirigami_cli.defaults import GRADED_END_SHARE, MIN_SLIT_LENGTH_WIDTHS
    from kirigami_cli.geometry.precursor import build_precursor

    def build(outline, slit_x=None, graded=False):
        return build_precursor(
            outline,
            ribbon_width=sheet.ribbon_width,
            cut_width=sheet.cut_width,
            boundary_width=sheet.boundary_width,
            min_slit_length=MIN_SLIT_LENGTH_WIDTHS * sheet.ribbon_width,
            slit_x=slit_x,
            end_ribbon_width=GRADED_END_SHARE * sheet.ribbon_width if graded else None,
        )

    return build
