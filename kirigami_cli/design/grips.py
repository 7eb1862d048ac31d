"""Where a sheet with grip tabs is held, and how far its grips move at eps_re.

Pure arithmetic on the precursor's extent and the tabs; the tabs themselves are
drawn by :func:`~kirigami_cli.geometry.layout.layout_from_precursor` and checked
by :mod:`~kirigami_cli.design.fabrication`.
"""

from __future__ import annotations

from dataclasses import dataclass

from kirigami_cli.geometry.layout import GripTabs


@dataclass(frozen=True)
class GripDistances:
    """Grip-to-grip distances of a sheet with grip tabs, flat and at ``eps_re``.

    ``eps_re`` is the strain between the tab roots, the X-extremes of the designed
    outline. The tabs are solid and much stiffer than the cut sheet, so they do
    not stretch: a grip anywhere on a tab moves its root by as much as itself,
    and the distance between the grips grows by ``eps_re`` times the root-to-root
    distance only.

    Attributes
    ----------
    tabs : GripTabs
    roots, tab_ends : tuple of float
        (flat, stretched) distance between the tab roots and between the tab ends (mm).
    hole_centres : tuple of float or None
        (flat, stretched) distance between the pin holes (mm); None without holes.
    strain_between_grips : float
        The strain between the holes (or, without holes, the tab ends).
    """

    tabs: GripTabs
    roots: tuple[float, float]
    tab_ends: tuple[float, float]
    hole_centres: tuple[float, float] | None
    strain_between_grips: float

    def as_dict(self) -> dict:
        """JSON-ready, lengths in mm, distances as ``{"flat", "stretched"}``."""

        def span(pair: tuple[float, float]) -> dict:
            return {"flat": pair[0], "stretched": pair[1]}

        out = {
            "length_mm": self.tabs.length,
            "width_mm": self.tabs.width,
            "hole_diameter_mm": self.tabs.hole_diameter,
            "eps_re_between": "tab roots (the X-extremes of the designed outline)",
            "roots_mm": span(self.roots),
            "tab_ends_mm": span(self.tab_ends),
        }
        if self.hole_centres is not None:
            out["hole_centres_mm"] = span(self.hole_centres)
        out["strain_between_grips"] = self.strain_between_grips
        return out

    def summary(self) -> str:
        """One line of a design's summary."""
        holes = self.hole_centres is not None
        grips = self.hole_centres if self.hole_centres is not None else self.tab_ends
        what = "hole to hole" if holes else "tab end to tab end"
        hole = f", {self.tabs.hole_diameter:g} mm holes" if holes else ""
        return (
            f"  grip tabs {self.tabs.length:g} x {self.tabs.width:g} mm{hole}: {what} "
            f"{grips[0]:.2f} -> {grips[1]:.2f} mm "
            f"(strain {self.strain_between_grips:.4f}); eps_re is the strain between the "
            f"tab roots, {self.roots[0]:.2f} -> {self.roots[1]:.2f} mm"
        )


def grip_distances(precursor, eps_re: float, tabs: GripTabs) -> GripDistances:
    """Grip-to-grip distances of ``precursor`` with ``tabs``, flat and at ``eps_re``.

    Parameters
    ----------
    precursor : kirigami_cli.geometry.precursor.Precursor
    eps_re : float
        Required strain between the tab roots.
    tabs : GripTabs
    """
    x0, _, x1, _ = precursor.bounds
    roots = x1 - x0
    grow = eps_re * roots

    def span(extra: float) -> tuple[float, float]:
        return roots + extra, roots + grow + extra

    grips = 2.0 * tabs.length
    holes = None
    if tabs.hole_diameter > 0.0:
        grips = tabs.length
        holes = span(grips)
    return GripDistances(tabs, span(0.0), span(2.0 * tabs.length), holes, grow / (roots + grips))


def grip_report(precursor, eps_re: float, tabs: GripTabs) -> dict:
    """:func:`grip_distances` as a JSON-ready dict (see :meth:`GripDistances.as_dict`)."""
    return grip_distances(precursor, eps_re, tabs).as_dict()
