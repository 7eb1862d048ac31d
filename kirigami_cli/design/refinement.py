"""The result of the ``optimize`` method's search (:func:`~kirigami_cli.design.refine.refine`):
the sheet it returns, with what the search, the graded ends, the polish and the
correction rounds did on the way, for the report's notes
(:mod:`~kirigami_cli.design.refine_notes`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

from kirigami_cli.design.verify import Verification
from kirigami_cli.geometry.precursor import Precursor


class SearchOutcome(NamedTuple):
    """What the least-squares outline search reached, and whether optimize went on
    from it.

    Attributes
    ----------
    solves : int
        Energy-model solves the search spent.
    score : float or None
        Its result's surface distance (% of length, energy model); None where the
        forward model could not solve that sheet.
    boundary_max : float or None
        Its result's outline error (mm).
    verdict : str
        ``"kept"`` (optimize went on from it), ``"outline"`` (its outline error is
        above the start's), ``"farther"`` (no closer than ``rival``) or
        ``"unsolved"``.
    rival : str
        What optimize went on from instead: ``"the slid slit grid"`` or ``"the
        affine start"`` (or the search's result itself, where kept).
    rival_score : float
        That sheet's surface distance (% of length).
    start_boundary_max : float
        The start's outline error (mm), the search's limit.
    """

    solves: int
    score: float | None
    boundary_max: float | None
    verdict: str
    rival: str
    rival_score: float
    start_boundary_max: float

    @classmethod
    def judge(cls, solves, searched, chosen, start) -> SearchOutcome:
        """The outcome of a search whose result's verification is ``searched`` (None
        where unsolved), where optimize went on from the sheet verified as ``chosen``
        (the search's result, the slid grid or the ``start``)."""
        rival = "the affine start" if chosen is start else "the slid slit grid"
        common = (rival, chosen.error.score, start.boundary_max)
        if searched is None:
            return cls(solves, None, None, "unsolved", *common)
        if searched is chosen:
            verdict = "kept"
        elif searched.boundary_max > start.boundary_max:
            verdict = "outline"
        else:
            verdict = "farther"
        return cls(solves, searched.error.score, searched.boundary_max, verdict, *common)


@dataclass(frozen=True)
class Refinement:
    """Result of :func:`~kirigami_cli.design.refine.refine`.

    Attributes
    ----------
    precursor : Precursor
        The best precursor found.
    strain : float
        Its eps_re.
    verification : Verification
        Its prediction at eps_re against the target.
    history : tuple of float
        Surface distance (% of length): the start, then the result, in the
        energy model; with a correction, then the accurate model's at the energy
        optimum and at each round's corrected sheet.
    evaluations : int
        Energy-model solves spent.
    accurate_evaluations : int
        Solves of the correcting model in the rounds (0 without a correction).
    start_accurate : float or None
        The correcting model's surface distance of the start (% of length), where
        it was checked on its own: with a correction, whenever the energy search
        moved away from the start and a sheet other than the start came out.
    kept_start : bool
        The start came out better in the correcting model than the result, and
        was returned instead.
    fell_back : bool
        The graded sheet the correcting model went on with lost to the start
        there, and the sheet at a constant pitch it had checked beside it, which
        beats the start, was returned instead (no more solves).
    polished : (float, float, int) or None
        Where the surface distance itself was searched after the least squares
        (``polish``): its value before and after (% of length, energy model) and
        the solves spent on it.
    graded : (float, float) or None
        Where the result has graded ends (``try_graded``): the surface distance
        of the search's result at a constant pitch and with the graded ends (% of
        length, energy model).
    graded_accurate : (float, float, bool) or None
        Where the energy model chose graded ends and a correcting model checked
        both layouts: its surface distance of the graded sheet and of the one at
        a constant pitch (% of length), and whether the graded one went on to the
        correction's rounds (the closer, or the one whose ribbons do not touch).
    search : SearchOutcome or None
        What the least-squares outline search reached (None: not recorded).
    """

    precursor: Precursor = field(repr=False)
    strain: float
    verification: Verification
    history: tuple[float, ...]
    evaluations: int
    accurate_evaluations: int = 0
    start_accurate: float | None = None
    kept_start: bool = False
    fell_back: bool = False
    polished: tuple[float, float, int] | None = None
    graded: tuple[float, float] | None = None
    graded_accurate: tuple[float, float, bool] | None = None
    search: SearchOutcome | None = None
