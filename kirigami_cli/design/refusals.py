"""Refusals of a design that exists but would not work: one line naming the cause.

Each raises :class:`~kirigami_cli.errors.DesignError` (the user's target cannot
be made as asked), never a plain ValueError; a finding too uncertain to refuse
on is returned as a warning instead.
"""

from __future__ import annotations

import numpy as np

from kirigami_cli.errors import DesignError, MethodRefused
from kirigami_cli.geometry.contact import Contact, describe_contacts, sheet_contacts
from kirigami_cli.tolerances import (
    CAP_DROP,
    CAP_WINDOW,
    MAX_VALID_STRAIN,
    MIN_GRIP_TRAVEL,
    MIN_RIBBONS,
)

__all__ = [
    "refuse_contact",
    "refuse_flat_cap",
    "refuse_if_missed",
    "refuse_too_little_strain",
    "outside_validity",
]


def refuse_if_missed(check, max_error: float, method: str, tried: tuple[str, ...] = ()) -> None:
    """Refuse a design whose own prediction misses the target by more than
    ``max_error`` (% of length), naming the place and the cause.

    ``tried`` are the methods already run (no refusal suggests one of them).
    """
    if check is None or check.error.score <= max_error:
        return
    err = check.error
    x, _, z = err.surface_max_at
    apex_x = check.predicted_apex()[:, 0]
    untried = [m for m in ("optimize",) if m != method and m not in tried]
    if x < apex_x.min() or x > apex_x.max():
        cause = (
            "beyond the outermost ribbons, where the sheet is solid and lies flat in the "
            "grip plane and the target does not (the slits stop a ribbon width inside "
            "the boundary band; a wide end is held flat by the grip)"
        )
        # optimize slides the slits towards a round end; nothing else moves them
        hint = f" (try --method {untried[0]}, which slides the slits)" if untried else ""
    else:
        cause = "straight ribbons cannot follow this shape closely there"
        hint = f" (try --method {untried[0]})" if untried else ""
    raise DesignError(
        f"the {method} design does not make the target: its predicted surface misses "
        f"the target's by up to {err.surface_max:.3g} mm ({err.score:.1f} % of the "
        f"length, limit {max_error:g} %) at x = {x:.4g} mm, z = {z:.3g} mm, "
        f"{cause}{hint}"
    )


def refuse_too_little_strain(mapping) -> None:
    """Refuse a strain too small to apply: the target is nearly flat."""
    span = float(np.ptp(mapping.outline[:, 0]))
    travel = mapping.eps_re * span
    if travel < MIN_GRIP_TRAVEL:
        raise DesignError(
            f"the required strain eps_re = {mapping.eps_re:.3g} moves the grips only "
            f"{travel:.3g} mm (minimum {MIN_GRIP_TRAVEL:g} mm): the target is too flat to "
            "pop up under control; raise its apex or cross-section height"
        )


def refuse_contact(check, precursor, thickness: float, method: str):
    """Ribbons of the verified prediction that touch or cross: ``(contacts, warning
    line or None)``. Refused when the 3D model found them (the file would not work);
    a planar model's finding, whose ribbons lean further, is a warning."""
    if check is None:
        return [], None
    contacts: list[Contact] = sheet_contacts(check.prediction, precursor, thickness)
    if not contacts:
        return contacts, None
    line = describe_contacts(
        contacts, check.model, check.strain, ": check with --verify-model shell"
    )
    if check.model == "shell":
        # MethodRefused: auto moves on to another method's design
        raise MethodRefused(f"the {method} design cannot be made: {line}")
    return contacts, line


def refuse_flat_cap(backbone: np.ndarray | None) -> None:
    """Refuse a target that ends in a flat cap: a wall across the stretch axis.

    Parameters
    ----------
    backbone : ndarray, shape (n, 2), or None
        The target's (x, z) backbone as given (mm), or None where it is derived
        from the boundary (whose straight end edges are open grip edges).

    Ribbons arch across Y between the slits, each in its own plane x = const, so
    none can fill a wall: the sheet can end round (an arc) or open (the backbone
    stopping at its height, a grip edge), never closed by a flat cap.
    """
    if backbone is None:
        return
    x, z = backbone[:, 0], backbone[:, 1]
    height = float(z.max())
    window = CAP_WINDOW * float(np.ptp(x))
    for end_x in (float(x.min()), float(x.max())):
        near = np.abs(x - end_x) <= window
        drop = float(np.ptp(z[near]))
        if drop > CAP_DROP * height:
            raise DesignError(
                f"the target ends in a flat cap at x = {end_x:.4g} mm: the backbone drops "
                f"{drop:.3g} mm (from z = {z[near].max():.3g} to {z[near].min():.3g} mm) "
                f"within {window:.2g} mm of its end, and a wall across the stretch axis "
                "cannot be made of ribbons, which arch across Y; end the shape round (an "
                "arc) or open (the backbone stopping at its height, a grip edge)",
                "backbone",
            )


def outside_validity(mapping, precursor) -> list[str]:
    """Warnings for a design far outside what the mapping is valid for: a strain
    beyond any the paper's sheets took, or too few ribbons to approximate a surface."""
    out = []
    if mapping.eps_re > MAX_VALID_STRAIN:
        out.append(
            f"eps_re = {mapping.eps_re:.3g} ({100 * mapping.eps_re:.0f} % stretch) is beyond "
            f"the {MAX_VALID_STRAIN:g} the mapping and the models have been checked to: "
            "the target is too steep for this sheet; expect the shape to differ"
        )
    ribbons = len(precursor.ribbons)
    if ribbons < MIN_RIBBONS:
        out.append(
            f"only {ribbons} ribbon{'' if ribbons == 1 else 's'}: too few to approximate a surface "
            f"(at least {MIN_RIBBONS}); use narrower ribbons (--ribbon-width) or a larger target"
        )
    return out
