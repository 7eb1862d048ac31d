"""The grid slide (design/grid_slide.py) on stand-in sheets: which offset it keeps,
where it asks the bound to look, and that it never measures what it turns down."""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np
import pytest

from kirigami_cli.design.grid_slide import slide_grid


@dataclass
class _Check:
    """A stand-in prediction: its surface distance is ``score``; ``closer_than``
    records the places it was given and measures only where ``bounded`` is False."""

    score: float
    place: tuple[float, float, float]
    bounded: bool = False
    asked: list = field(default_factory=list)
    measured: bool = False
    prediction: object = None

    @property
    def error(self):
        self.measured = True
        return SimpleNamespace(score=self.score, surface_max_at=self.place)

    def closer_than(self, other, places=()):
        self.asked.append(list(places))
        if self.bounded:
            return False
        return self.error.score < other.error.score


def _sheet(pitch=2.0):
    return SimpleNamespace(slits=[SimpleNamespace(x=x) for x in (-2.0, 0.0, 2.0)], pitch=pitch)


def _attempts(checks):
    """An ``attempt`` returning ``checks`` in turn, recording the slit positions asked."""
    asked = []

    def attempt(outline, slit_x, eps, begin):
        asked.append(np.array(slit_x))
        check = checks[len(asked) - 1]
        return None if check is None else (SimpleNamespace(slits=slit_x), eps, check)

    return attempt, asked


def test_the_slide_keeps_the_closest_offset_and_skips_the_centred_one():
    start_check = _Check(5.0, (0.0, 0.0, 1.0))
    checks = [_Check(4.0, (1.0, 0, 0)), _Check(3.0, (2.0, 0, 0)), None, _Check(3.5, (3.0, 0, 0))]
    attempt, asked = _attempts(checks)
    slid, slid_check = slide_grid(attempt, np.zeros((4, 2)), 0.1, _sheet(), start_check, 5)
    assert slid_check is checks[1] and list(slid.slits) == pytest.approx([-2.5, -0.5, 1.5])
    # offsets -1, -0.5, +0.5, +1 mm (a pitch of 2 mm over 5 offsets; 0 is the start)
    assert [a[1] for a in asked] == pytest.approx([-1.0, -0.5, 0.5, 1.0])
    # each trial is bounded at the places of those measured before, latest first
    assert checks[3].asked == [[(2.0, 0, 0), (1.0, 0, 0), (0.0, 0.0, 1.0)]]


def test_an_offset_the_bound_turns_down_is_not_measured_nor_a_place_to_look():
    start_check = _Check(5.0, (0.0, 0.0, 1.0))
    checks = [_Check(4.0, (1.0, 0, 0), bounded=True), _Check(6.0, (2.0, 0, 0))]
    attempt, _ = _attempts(checks)
    start = _sheet()
    slid, slid_check = slide_grid(attempt, np.zeros((4, 2)), 0.1, start, start_check, 3)
    assert slid is start and slid_check is start_check  # no offset closer: the start
    assert not checks[0].measured
    assert checks[1].asked == [[(0.0, 0.0, 1.0)]]
