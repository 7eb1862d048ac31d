"""What ``optimize`` did, in words for a design's report.

Reads a :class:`~kirigami_cli.design.refinement.Refinement`: its solves, the surface
distances of its stages, the graded ends, the polish and the correction rounds.
"""

from __future__ import annotations


def refine_notes(result, verify_model: str) -> list[str]:
    """What the optimizer did, for the report: its solves and surface distances."""
    history = result.history
    if result.accurate_evaluations == 0:
        searched = history[:2]
    else:
        searched = history[: len(history) - result.accurate_evaluations]
    if len(searched) > 1:
        notes = [
            f"refined in {result.evaluations} energy-model solves: surface distance "
            + " -> ".join(f"{h:.2f}" for h in searched)
            + " % of length"
        ]
    else:
        notes = [
            f"searched {result.evaluations} energy-model solves and found no sheet closer "
            f"to the target than the affine start (surface distance "
            f"{searched[0]:.2f} % of length): kept it"
        ]
    if result.search is not None:
        notes.append(search_note(result.search))
    if result.graded is not None:
        widths = [r.width for r in result.precursor.ribbons]
        notes.append(
            f"graded the ends (ribbons down to {min(widths):.2f} mm wide beyond the "
            f"constant pitch): surface distance {result.graded[0]:.2f} -> "
            f"{result.graded[1]:.2f} % of length"
        )
    if result.graded_accurate is not None:
        with_graded, plain, went_graded = result.graded_accurate
        layout = "the graded ends" if went_graded else "the constant pitch"
        notes.append(
            f"the {verify_model} model: graded ends {with_graded:.2f} %, constant pitch "
            f"{plain:.2f} % of length: went on with {layout}"
        )
    if result.polished is not None:
        before, after, solves = result.polished
        # enough digits to show the gain, however small
        digits = 2 if f"{before:.2f}" != f"{after:.2f}" else 4
        notes.append(
            f"of those, {solves} searched the surface distance itself (polish): "
            + (
                f"{before:.{digits}f} -> {after:.{digits}f} % of length"
                if after < before
                else f"none closer than {before:.2f} % of length"
            )
        )
    accurate = history[len(searched) :]
    if len(accurate) > 1:
        rounds = len(accurate) - 1
        if result.kept_start or result.fell_back:
            which = "the best of them lost to the affine start (below)"
        else:
            score = result.verification.error.score
            kept = [i for i, h in enumerate(accurate) if h == score][-1]
            which = (
                f"kept round {kept}'s sheet" if kept else "none better: kept the uncorrected sheet"
            )
        notes.append(
            f"corrected against the {verify_model} model (defect correction, {rounds} "
            f"round{'s' if rounds > 1 else ''}, {len(accurate)} solves): surface distance "
            + " -> ".join(f"{h:.2f}" for h in accurate)
            + f" % of length in that model; {which}"
        )
    elif len(accurate) == 1:
        notes.append(
            f"the {verify_model} model's correction could not be laid out: surface "
            f"distance {accurate[0]:.2f} % of length in that model, uncorrected"
        )
    if result.start_accurate is not None:
        notes.append(
            f"the affine start in the {verify_model} model: "
            f"{result.start_accurate:.2f} % of length: "
            + (
                "closer than the refined sheet, its outline error lower, or the refined "
                "sheet's ribbons touch in that model: kept the start"
                if result.kept_start
                else (
                    "closer than the graded sheets, its outline error lower, or their "
                    "ribbons touch in that model; the sheet at a constant pitch "
                    f"({result.verification.error.score:.2f} %) beats it: kept that"
                )
                if result.fell_back
                else "the refined sheet is closer, its outline error no higher: kept it"
            )
        )
    return notes


def search_note(search) -> str:
    """What the least-squares outline search (a
    :class:`~kirigami_cli.design.refinement.SearchOutcome`) reached, in words."""
    spent = f"its outline search ({search.solves} solves)"
    went_on = f"went on from {search.rival} ({search.rival_score:.2f} %)"
    if search.verdict == "unsolved":
        return f"{spent} ended on a sheet the energy model cannot solve: {went_on}"
    reached = f"{spent} reached {search.score:.2f} % of length"
    if search.verdict == "kept":
        return f"{reached}: went on from that sheet"
    if search.verdict == "outline":
        # enough digits to tell the two apart, however close
        digits = next(
            d
            for d in range(3, 18)
            if f"{search.boundary_max:.{d}g}" != f"{search.start_boundary_max:.{d}g}" or d == 17
        )
        return (
            f"{reached}, but its outline error {search.boundary_max:.{digits}g} mm is above "
            f"the start's {search.start_boundary_max:.{digits}g} mm: {went_on}"
        )
    return f"{reached}, no closer: {went_on}"
