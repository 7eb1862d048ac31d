"""The ``optimize`` inverse method: reshape the precursor until its prediction matches.

The paper notes that high accuracy "will need local optimization of the boundary curve". We
start from the affine precursor, first slide its slit grid along X (``GRID_OFFSETS`` offsets
over one pitch, :func:`~kirigami_cli.design.grid_slide.slide_grid`) to the offset of lowest
surface distance, then adjust

* its half-width profile, ``Y(x) = Y_0(x) exp(sum_k a_k phi_k(x))`` with piecewise linear
  hat functions ``phi_k`` on ``nodes`` stations along X (the exponential keeps pointed ends
  pointed and the outline positive), and
* the strain, ``eps = eps_0 exp(b)``, with the precursor's X rescaled so that the stretched
  sheet keeps the target's grip-to-grip length,

minimising, by scipy's trust-region least squares (its Jacobian by forward differences, each
trial solved from the equilibrium of the point it steps from, not from the flat sheet), the
deviation of the energy-model prediction from the target at fixed stations: the ribbon
apexes from the backbone (front view) and the deformed outline from the target's (top view),
the two parts of the surface error a straight-ribbon sheet can trade against each other. The
slit positions are frozen during the search (relative to the grips), so no ribbon appears or
vanishes between two evaluations: the residual stays continuous in the parameters.

Last, where the target file leaves the ribbon widths to the method (no
``end_ribbon_width``), the result's outline is laid once more with graded ends (narrower
ribbons beyond the constant pitch, down to ``GRADED_END_SHARE`` of the width), which
shortens the solid ends, and that sheet is kept if it is closer. Where it is closer but its
outline error a hair above the start's (the narrower end ribbons move the ends' outline), a
short polish (``GRADED_POLISH`` solves, below) with the graded slits looks for one as close
whose outline error is not.

The search is judged by the headline error, the surface distance
(:attr:`~kirigami_cli.design.metrics.ShapeError.score`): its result is kept only if its
surface distance is lower than the start's and its outline error not higher; otherwise the
start is returned.

With a ``polish`` budget, a derivative-free search (Nelder-Mead, the same parameters) of the
surface distance itself follows, from the best sheet so far, its outline error held to the
start's. The least squares fit the parts of the surface error the sheet's outline moves; the
polish the headline itself, which is a maximum (not smooth) and costs a surface distance per
trial: about five least-squares trials each, for tenths of a % of length on the bench
targets (README), so it is off by default.

Given a more accurate model (the 3D one), rounds of defect correction follow: the accurate
model's deviation at the energy optimum minus the energy model's is added to the residual,
the energy-model search runs again from the optimum, and the accurate model checks the
result, which is kept only if it is better there (closer to the target than the last kept
sheet, its outline error no higher than the uncorrected optimum's); from a kept sheet the
next round corrects again with the defect measured there, up to ``CORRECTION_ROUNDS``,
stopping at the first round that does not improve. Last, where the energy search moved away
from the start, the accurate model checks the start as well and the start is returned unless
the result beats it there (lower surface distance, outline error no higher), or, where the
rounds went on with graded ends, the sheet at a constant pitch checked beside them does: so
optimize is never worse than its start in the model that verifies it. A sheet whose ribbons
touch in the accurate model (which would refuse the design) is never kept over one whose
ribbons do not (``admissible``). Each search costs energy-model solves (a few ms); each
round one solve of the accurate model (seconds to minutes), the energy optimum's check one
more, the start's another.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from kirigami_cli import progress
from kirigami_cli.defaults import BOUNDARY_SAMPLES, OPTIMIZE_STATIONS
from kirigami_cli.design.grid_slide import slide_grid
from kirigami_cli.design.refinement import Refinement, SearchOutcome
from kirigami_cli.design.verify import TargetShape, Verification, verify
from kirigami_cli.errors import ConvergenceError, DesignError
from kirigami_cli.geometry.curves import hat_functions
from kirigami_cli.geometry.outline import close_upper_half, upper_half
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.tolerances import IMPROVEMENT_RTOL

#: Residual of a parameter set the forward model cannot solve (mm): large, finite,
#: so the trust region shrinks away from it.
_FAILED = 1e3

#: Whether the correction rounds may change the strain as well as the outline.
CORRECT_STRAIN = False

#: Rounds of defect correction at most (each one solve of the accurate model);
#: they stop at the first that does not improve on the last kept sheet (a lower
#: surface distance, an outline error no higher than the uncorrected optimum's).
CORRECTION_ROUNDS = 3

#: Trust-region iterations of one search at most, each a solve and a Jacobian.
SEARCH_ITERATIONS = 10

#: Size of the polish's first simplex in each parameter (a log factor: 5 % of
#: the half-width about a station, or of the strain).
POLISH_STEP = 0.05

#: Solves of the polish that looks, with the graded slits, for a sheet whose outline
#: error is not above the start's, where the graded layout is closer but its outline
#: error is a hair above it (droplet: +0.002 mm, 7.34 -> 6.44 % with 16 solves).
GRADED_POLISH = 16

#: Relative step of the search's forward-difference Jacobian.
JACOBIAN_STEP = 1e-3

#: Offsets of the slit grid tried, evenly over one pitch (the centred one included).
GRID_OFFSETS = 9


class _Layout(NamedTuple):
    """A sheet at one slit layout, kept while another is tried: its precursor,
    strain, energy-model verification, slit positions relative to the grips,
    search parameters and cached trials."""

    precursor: Precursor
    strain: float
    check: Verification
    slit_frac: np.ndarray
    p: np.ndarray
    cache: dict


def _checked(correct_with, precursor: Precursor, eps: float):
    """``correct_with(precursor, eps)``, or None where that model cannot follow the
    sheet."""
    try:
        return correct_with(precursor, eps)
    except (ConvergenceError, DesignError):
        return None


def refine(
    target: TargetShape,
    outline: np.ndarray,
    strain: float,
    build,
    *,
    youngs_modulus: float,
    poisson: float,
    thickness: float,
    nodes: int = OPTIMIZE_STATIONS,
    max_evaluations: int | None = None,
    boundary_samples: int | None = None,
    correct_with=None,
    admissible=None,
    polish: int = 0,
    try_graded: bool = False,
    given_start: tuple[Precursor, Verification] | None = None,
) -> Refinement:
    """Refine a precursor so its energy-model prediction meets the target.

    Parameters
    ----------
    target : TargetShape
    outline : ndarray, shape (n, 2)
        Starting precursor outline (the affine map), mirror-symmetric about y = 0.
    strain : float
        Starting eps_re.
    build : callable
        ``build(outline, slit_x=None) -> Precursor``: lays the slits with the sheet's
        parameters (at ``slit_x`` when given).
    nodes : int
        Stations of the half-width correction (>= 2).
    max_evaluations : int, optional
        Forward solves the outline search may spend (default
        ``SEARCH_ITERATIONS (nodes + 2)``: each iteration costs one solve and a
        Jacobian of ``nodes + 1``; the grid's slide spends ``GRID_OFFSETS - 1``
        more, the start one; a correction round as many again).
    correct_with : callable, optional
        ``correct_with(precursor, eps) -> Verification`` by a more accurate model
        (the 3D one): the energy-model optimum is then corrected against it by
        rounds of defect correction, and the verification returned is that model's.
    admissible : callable, optional
        ``admissible(precursor, verification) -> bool`` for the correcting model's
        checks: a sheet it rejects (ribbons that touch in the 3D model, which
        would refuse the design) is never kept over one it accepts. Default:
        every sheet.
    polish : int
        Energy-model solves (>= 0) for a search of the surface distance itself
        after the least squares (Nelder-Mead over the same parameters, from the
        best sheet found so far, its outline error held to the start's). Each
        costs a surface distance as well as a solve (about 5 least-squares
        trials' time); 0 (the default) skips it.
    try_graded : bool
        After the search, also lay its result's outline with graded ends
        (``build(outline, graded=True)``: narrower ribbons beyond the constant
        pitch) and keep that where it is closer still and its outline error no
        higher than the start's (:func:`better`); a correction's trials then keep
        its slits. One solve, and ``GRADED_POLISH`` more where the graded layout is
        closer but its outline error above the start's.
    given_start : (Precursor, Verification), optional
        The start's sheet (``build(outline)``) and its energy-model verification
        at ``strain`` against ``target`` (this very object), where the caller has
        them (``auto``, from its affine design): used instead of laying and
        solving the start again. It still counts as the start's one solve in
        :attr:`Refinement.evaluations`, so that the report is the same either way.

    Raises
    ------
    DesignError
        If the starting precursor cannot be predicted at ``strain``.
    """
    from scipy.optimize import least_squares

    if not (isinstance(nodes, int) and nodes >= 2):
        raise ValueError(f"nodes must be an integer >= 2 (got {nodes!r})")
    if not (isinstance(polish, int) and polish >= 0):
        raise ValueError(f"polish must be an integer >= 0 (got {polish!r})")
    if max_evaluations is None:
        max_evaluations = SEARCH_ITERATIONS * (nodes + 2)
    samples = BOUNDARY_SAMPLES if boundary_samples is None else boundary_samples

    def predicted(precursor: Precursor, eps: float, begin=None) -> Verification:
        return verify(
            target,
            precursor,
            eps,
            youngs_modulus=youngs_modulus,
            poisson=poisson,
            thickness=thickness,
            boundary_samples=samples,
            start=begin,
        )

    upper0 = upper_half(outline)
    x0, x1 = float(upper0[0, 0]), float(upper0[-1, 0])
    if given_start is None:
        start = build(outline)
        first = predicted(start, strain)
    else:
        start, first = given_start
        if first.target is not target or first.model != "energy" or first.strain != strain:
            raise ValueError(
                "given_start must be the energy model's verification of the start "
                "against this target at this strain"
            )
    evaluations = [1]

    def better(check: Verification, than: Verification = first, outline=None) -> bool:
        """Lower surface distance than ``than`` (by more than rounding), outline error
        no higher than ``than``'s (or than ``outline``, mm, where given)."""
        limit = than.boundary_max if outline is None else outline
        # the outline first: it costs no surface distance
        return check.boundary_max <= limit and (
            check.error.score < than.error.score * (1.0 - IMPROVEMENT_RTOL)
        )

    def attempt(ring: np.ndarray, slit_x: np.ndarray, eps: float, begin=None):
        """``(precursor, eps, verification)`` of one trial, or None where the slits
        cannot be laid or the forward model does not converge (a poor trial);
        solved from ``begin`` (a neighbouring trial's prediction) where given and
        it converges from there, else from the flat sheet."""
        evaluations[0] += 1
        progress.report(f"optimize: {evaluations[0]} energy-model solves")
        try:
            pre = build(ring, slit_x=slit_x)
        except DesignError:
            return None
        if len(pre.slits) != len(slit_x):
            return None  # a slit left the sheet: not the same layout
        if begin is not None:
            try:
                return pre, eps, predicted(pre, eps, begin)
            except ConvergenceError:
                pass
        try:
            return pre, eps, predicted(pre, eps)
        except ConvergenceError:
            return None

    slid, slid_check = slide_grid(attempt, outline, strain, start, first, GRID_OFFSETS)
    graded = None
    slit_frac = (np.array([s.x for s in slid.slits]) - x0) / (x1 - x0)
    basis = hat_functions(upper0[:, 0], np.linspace(x0, x1, nodes))
    apex = first.predicted_apex()
    stations = np.linspace(apex[0, 0], apex[-1, 0], 3 * len(apex))
    z_target = np.interp(stations, target.backbone[:, 0], target.backbone[:, 1])
    y_target = np.interp(stations, target.upper[:, 0], target.upper[:, 1])
    cache: dict[bytes, tuple[Precursor, float, Verification] | None] = {}
    centre = 0.5 * (x0 + x1)

    def key_of(p: np.ndarray) -> bytes:
        """Parameters to the rounding below which two are the same trial."""
        return np.round(p, 12).tobytes()

    def candidate(p: np.ndarray, begin=None):
        key = key_of(p)
        if key in cache:
            return cache[key]
        eps = strain * float(np.exp(p[-1]))
        stretch = (1.0 + strain) / (1.0 + eps)
        xs = centre + (upper0[:, 0] - centre) * stretch
        ys = upper0[:, 1] * np.exp(basis @ p[:-1])
        ring = close_upper_half(np.column_stack([xs, ys]))
        lo, hi = x_span(p)
        cache[key] = attempt(ring, lo + slit_frac * (hi - lo), eps, begin)
        return cache[key]

    def x_span(p: np.ndarray) -> tuple[float, float]:
        """The sheet's X-extent at parameters ``p`` (its X rescaled with the strain)."""
        stretch = (1.0 + strain) / (1.0 + strain * float(np.exp(p[-1])))
        return centre + (x0 - centre) * stretch, centre + (x1 - centre) * stretch

    def deviation(check: Verification) -> np.ndarray:
        """Front view (apex heights) then top view (outline half-width) from the
        target at the stations, mm."""
        a = check.predicted_apex()
        upper = check.predicted_upper()
        order = np.argsort(upper[:, 0], kind="stable")
        y = np.interp(stations, upper[order, 0], upper[order, 1])
        return np.concatenate(
            [np.interp(stations, a[:, 0], np.abs(a[:, 1])) - z_target, y - y_target]
        )

    def residual(p: np.ndarray, defect: np.ndarray | None = None, begin=None) -> np.ndarray:
        """:func:`deviation` of the energy model's prediction, plus ``defect``."""
        got = candidate(p, begin)
        if got is None:
            return np.full(2 * stations.size, _FAILED)
        out = deviation(got[2])
        return out if defect is None else out + defect

    def jacobian(p: np.ndarray, free: int, defect: np.ndarray | None) -> np.ndarray:
        """Forward differences of :func:`residual` in the first ``free`` parameters,
        steps of ``JACOBIAN_STEP max(1, |p_i|)`` (backwards at the upper bound).
        Each trial is solved from the equilibrium at ``p``, one small step away,
        instead of along the strain path from the flat sheet: about a third of the
        solver's iterations, and the same equilibrium (to 1e-7 mm, where the step
        moves the sheet by 1e-3 mm: tests/test_forward.py)."""
        base = candidate(p)
        r0 = residual(p, defect)
        begin = None if base is None else base[2].prediction
        columns = []
        for i in range(free):
            q = p.copy()
            h = JACOBIAN_STEP * max(1.0, abs(p[i]))
            q[i] = p[i] + h if p[i] + h <= 1.0 else p[i] - h
            columns.append((residual(q, defect, begin) - r0) / (q[i] - p[i]))
        return np.column_stack(columns)

    def search(
        start_p: np.ndarray, defect: np.ndarray | None = None, vary_strain: bool = True
    ) -> np.ndarray:
        """Least-squares parameters from ``start_p``; the strain held at its start
        value unless ``vary_strain``."""
        free = nodes + 1 if vary_strain else nodes

        def full(q: np.ndarray) -> np.ndarray:
            return np.concatenate([q, start_p[free:]])

        sol = least_squares(
            lambda q: residual(full(q), defect),
            start_p[:free],
            jac=lambda q: jacobian(full(q), free, defect),
            method="trf",
            x_scale=0.1,
            bounds=(np.full(free, -1.0), np.full(free, 1.0)),
            max_nfev=max(2, max_evaluations // (nodes + 2)),
            xtol=1e-6,
            ftol=1e-6,
        )
        return full(sol.x)

    def polish_search(p_from: np.ndarray, at: Verification, budget: int):
        """``((precursor, eps, verification), p)`` of the lowest surface distance a
        Nelder-Mead search from ``p_from`` finds in ``budget`` solves, if it beats
        ``at`` and the start (as :func:`better` judges); else None. Trials whose
        outline error exceeds the start's, or that cannot be solved, count as
        failures; each is solved from ``at``'s equilibrium."""
        from scipy.optimize import minimize

        begin = at.prediction
        trials: list[tuple[np.ndarray, tuple[Precursor, float, Verification]]] = []

        def surface(p: np.ndarray) -> float:
            got = candidate(p, begin)
            if got is None or got[2].boundary_max > first.boundary_max:
                return _FAILED
            trials.append((p.copy(), got))
            return got[2].error.score

        step = POLISH_STEP * np.eye(p_from.size)
        minimize(
            surface,
            p_from,
            method="Nelder-Mead",
            options={"maxfev": budget, "initial_simplex": np.vstack([p_from, p_from + step])},
        )
        # the best trial, wherever the simplex ended (ties: the first found)
        limit = first.boundary_max
        kept = [(got, p) for p, got in trials if better(got[2], at, limit) and better(got[2])]
        return min(kept, key=lambda gp: gp[0][2].error.score) if kept else None

    p0 = np.zeros(nodes + 1)
    spent0 = evaluations[0]
    p_found = search(p0)
    # the better of the slid grid and the outline search, if either beats the start
    searched = candidate(p_found)
    found = [(c, p) for c, p in ((searched, p_found), ((slid, strain, slid_check), p0)) if c]
    found = [(c, p) for c, p in found if better(c[2])]
    pre, eps, check, p_best = start, strain, first, p0
    if found:
        (pre, eps, check), p_best = min(found, key=lambda cp: cp[0][2].error.score)
    outcome = SearchOutcome.judge(evaluations[0] - spent0, searched and searched[2], check, first)

    def relaid(pre: Precursor, check: Verification, graded: bool):
        """The sheet with its slits laid afresh at its outline, so the cut file
        follows the rules, where that keeps their count and is no farther."""
        final = build(pre.outline, graded=True) if graded else build(pre.outline)
        if len(final.slits) == len(pre.slits):
            check_final = predicted(final, eps)
            if better(check_final) and check_final.error.score <= check.error.score:
                return final, check_final
        return pre, check

    if found:
        pre, check = relaid(pre, check, False)
    if try_graded:
        try:
            laid = build(pre.outline, graded=True)
            check_graded = None
            if len(laid.slits) > len(pre.slits):
                evaluations[0] += 1
                check_graded = predicted(laid, eps)
        except (DesignError, ConvergenceError):
            check_graded = None
        if check_graded is not None and check_graded.error.score < check.error.score:
            # the constant pitch's sheet, strain, parameters and trials, for the
            # accurate model's check below (a polish here may change the strain)
            constant = _Layout(pre, eps, check, slit_frac, p_best, dict(cache))
            # the correction's trials (and a polish here) keep these slits,
            # relative to the grips
            lo, hi = x_span(p_best)
            slit_frac = (np.array([s.x for s in laid.slits]) - lo) / (hi - lo)
            cache.clear()
            cache[key_of(p_best)] = (laid, eps, check_graded)
            chosen: tuple[tuple[Precursor, float, Verification], np.ndarray] | None = (
                (laid, eps, check_graded),
                p_best,
            )
            if not better(check_graded):
                # closer, but its outline error a hair above the start's (the
                # narrower end ribbons move the ends' outline): a short polish
                # with the graded slits looks for one that is not (the least
                # squares, which fit stations and not the maxima, do not find it)
                chosen = polish_search(p_best, check, GRADED_POLISH)
            if chosen is not None:
                before = check.error.score
                (pre, eps, check), p_best = chosen
                if chosen[0][0] is not laid:
                    pre, check = relaid(pre, check, True)
                graded = (before, check.error.score)
                found = found or [chosen]
            else:
                slit_frac = constant.slit_frac
                cache.clear()
                cache.update(constant.cache)
    polished = None
    if polish:
        # after the graded try: the polish keeps its slits, and never ends farther
        spent = evaluations[0]
        before = check.error.score
        got = polish_search(p_best, slid_check if not found else check, polish)
        if got is not None:
            (pre, eps, check), p_best = got
            found = found or [(got[0], got[1])]
            pre, check = relaid(pre, check, graded is not None)
        polished = (before, check.error.score, evaluations[0] - spent)
    history = (first.error.score, check.error.score) if found else (first.error.score,)
    if correct_with is None:
        kept_graded = graded if len(pre.slits) > len(start.slits) else None
        return Refinement(
            pre,
            eps,
            check,
            history,
            evaluations[0],
            polished=polished,
            graded=kept_graded,
            search=outcome,
        )

    # Defect correction (output space mapping): the accurate model's deviation from
    # the target minus the energy model's, at the energy optimum, is what the energy
    # model gets wrong about this sheet. Search again with it added to the residual,
    # so the energy model aims where the accurate one says the sheet will land; keep
    # the new sheet only if the accurate model finds it better, and correct again
    # from it (the defect changes with the sheet) while it keeps improving.
    def makeable(precursor: Precursor, check: Verification) -> bool:
        return admissible is None or bool(admissible(precursor, check))

    progress.report("optimize: checking with the accurate model")
    graded_accurate: tuple[float, float, bool] | None = None
    # the sheet at a constant pitch, checked beside the graded one the rounds go
    # on with: where those lose to the start, it may still beat it
    fallback: tuple[Precursor, float, Verification] | None = None
    if graded is None:
        accurate = correct_with(pre, eps)
    else:
        # the graded ends are the energy model's choice: the accurate model may
        # prefer the constant pitch (the dome's pointed ends, held at points)
        plain_pre, plain_eps = constant.precursor, constant.strain
        accurate = _checked(correct_with, pre, eps)
        plain = _checked(correct_with, plain_pre, plain_eps)
        if accurate is None and plain is None:
            accurate = correct_with(pre, eps)  # raises as the check of a lone optimum
        keep_plain = accurate is None
        if accurate is not None and plain is not None:
            if makeable(pre, accurate) != makeable(plain_pre, plain):
                keep_plain = makeable(plain_pre, plain)
            else:
                keep_plain = plain.error.score < accurate.error.score
            graded_accurate = (accurate.error.score, plain.error.score, not keep_plain)
        if keep_plain:
            pre, eps, check, accurate = plain_pre, plain_eps, constant.check, plain
            slit_frac, p_best = constant.slit_frac, constant.p
            cache.clear()
            cache.update(constant.cache)
            cache[key_of(p_best)] = (pre, eps, check)
            graded = None
        elif plain is not None:
            fallback = (plain_pre, plain_eps, plain)
        history = (first.error.score, check.error.score)
    first_accurate = len(history)
    history = (*history, accurate.error.score)
    kept = (pre, eps, accurate)
    kept_makeable = makeable(pre, accurate)
    p_at, energy_at = p_best, check
    for _ in range(CORRECTION_ROUNDS):
        defect = deviation(kept[2]) - deviation(energy_at)
        p_next = search(p_at, defect, vary_strain=CORRECT_STRAIN)
        if key_of(p_next) == key_of(p_at):
            break  # the search did not move: no corrected sheet to check
        corrected = candidate(p_next)
        if corrected is None:
            break
        progress.report("optimize: checking the correction with the accurate model")
        check_corrected = correct_with(corrected[0], corrected[1])
        history = (*history, check_corrected.error.score)
        # closer than the last kept sheet, its outline no worse than the uncorrected
        # optimum's: what the user would get without the correction; and never a
        # sheet the accurate model would refuse, unless the kept one is refused too
        if not makeable(corrected[0], check_corrected):
            break
        if kept_makeable and not better(check_corrected, kept[2], accurate.boundary_max):
            break
        kept = (corrected[0], corrected[1], check_corrected)
        kept_makeable = True
        p_at, energy_at = p_next, corrected[2]
    rounds = len(history) - first_accurate

    def result(
        sheet: tuple[Precursor, float, Verification],
        start_accurate: float | None = None,
        kept_start: bool = False,
        fell_back: bool = False,
    ) -> Refinement:
        return Refinement(
            sheet[0],
            sheet[1],
            sheet[2],
            history,
            evaluations[0],
            accurate_evaluations=rounds,
            start_accurate=start_accurate,
            kept_start=kept_start,
            fell_back=fell_back,
            polished=polished,
            graded=graded if len(sheet[0].slits) > len(start.slits) else None,
            graded_accurate=graded_accurate,
            search=outcome,
        )

    if kept[0] is start or pre is start:
        # the start is the result, or the rounds began from it (checked above)
        return result(kept)
    # The energy model found this sheet better than the start, and the rounds kept
    # it only against the uncorrected optimum: the accurate model may still put the
    # start nearer the target (the droplet held by jaws). One more solve settles it.
    progress.report("optimize: checking the start with the accurate model")
    try:
        at_start = correct_with(start, strain)
    except ConvergenceError:
        return result(kept)

    def beats_start(is_makeable: bool, check: Verification) -> bool:
        if is_makeable != makeable(start, at_start):
            return is_makeable  # the one the accurate model would not refuse
        return better(check, at_start)

    if beats_start(kept_makeable, kept[2]):
        return result(kept, at_start.error.score)
    if (
        fallback is not None
        and fallback[0] is not start
        and beats_start(makeable(fallback[0], fallback[2]), fallback[2])
    ):
        return result(fallback, at_start.error.score, fell_back=True)
    return result((start, strain, at_start), at_start.error.score, kept_start=True)
