"""Forward model: the 3D shape a precursor takes when stretched along X.

Two ways to close the paper's shape functions (Eqs. 2-6), selected by ``model``:

``"kinematic"``
    The deformed boundary is the affine image ``(x, y) -> ((1 + eps) x, s y)``
    of the flat one (about the grips' midpoint), with ``s`` chosen so that the
    boundary ribbon keeps its length; every ribbon chord becomes ``s l``. Fast,
    closed form, but it cannot show sequential buckling
    (:mod:`kirigami_cli.mechanics.kinematic`).
``"energy"``
    The boundary ribbon is an inextensible rod with in-plane bending stiffness
    ``B_b = E t w_b^3 / 12``; the ribbons are elastica whose energy depends on
    their chord only. The equilibrium minimises the total energy subject to the
    grip distance and ``chord <= length`` (:mod:`kirigami_cli.mechanics.equilibrium`).

Both then place each ribbon's elastica in a plane tilted by ``alpha1``
(:func:`kirigami_cli.mechanics.surface.tilt`). A straight end edge of the outline is part
of the boundary, gripped at its midpoint (``end_edges="boundary"``, default), or
an extra ribbon between its corners, held at the grip's x
(``end_edges="ribbon"``, the inverse mapping's assumption). See
``docs/forward-model.md``. Sequential buckling: :mod:`kirigami_cli.mechanics.buckling`.
Arguments out of range raise ``ValueError``: user input is validated where it
enters (the target reader, the command line), so that is a bug of the caller.

Units: mm, MPa, N, N*mm, radians. X is the stretch axis, slits run along Y.
Strain ``eps = (x_span - X_span) / X_span`` of the grip-to-grip distance.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import Polygon

from kirigami_cli import progress
from kirigami_cli.defaults import BOUNDARY_SAMPLES
from kirigami_cli.geometry.basic_units import (  # noqa: F401  (forward's public names)
    BASIC_SHEET,
    BICONCAVE_ASPECT,
    BICONCAVE_K_BAR,
    basic_outline,
    basic_precursor,
    curved_rectangle_outline,
)
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.limits import MAX_BOUNDARY_SAMPLES, MIN_BOUNDARY_SAMPLES
from kirigami_cli.mechanics import (
    boundary,
    boundary_state,
    elastica,
    equilibrium,
    kinematic,
    ribbon_energy,
    surface,
)
from kirigami_cli.mechanics.arguments import (
    check_choice,
    check_count,
    check_poisson,
    check_positive_number,
    check_strain,
)
from kirigami_cli.tolerances import BUCKLED_RTOL

__all__ = [
    "PAPER_SHEET",
    "ForwardModel",
    "Prediction",
    "basic_outline",
    "basic_precursor",
    "curved_rectangle_outline",
    "predict",
    "sweep",
]

MODELS = ("energy", "kinematic")

#: How a straight end edge of the outline is modelled (``end_edges=``):
#: ``"ribbon"``, an extra ribbon between its corners, which the grip holds at the
#: grip's x (the inverse mapping's assumption); ``"boundary"``, part of the
#: in-plane boundary ribbon, gripped at its midpoint, its halves rotating about it.
END_EDGE_MODES = ("ribbon", "boundary")

#: ``"boundary"``: with end-edge ribbons a sheet with straight top and bottom
#: edges (the Fig. 1 square, any rectangle) cannot be stretched at all, and in the
#: energy model the end edges of a design end up as taut ties anyway
#: (docs/forward-model.md, section 3).
DEFAULT_END_EDGES = "boundary"

#: The paper's sheet: PET, E = 3.5 GPa, nu = 0.38, t = 127 um (Hong et al. 2022).
PAPER_SHEET = {"youngs_modulus": 3500.0, "poisson": 0.38, "thickness": 0.127}


# --------------------------------------------------------------------------
# the prediction
# --------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Prediction:
    """The predicted shape of a stretched precursor.

    Per-ribbon arrays have shape ``(n,)`` (or ``(n, 2)``), ribbons in order of
    increasing X. With ``end_edges="ribbon"`` a straight end edge of the outline
    is a ribbon too (see :func:`kirigami_cli.mechanics.boundary.end_edges`): it is the first
    and / or last entry of every per-ribbon array, flagged in ``end_edge``, so the
    mesh and the front profile include the cross-section at the grip. Lengths mm,
    energies N*mm, angles rad.

    Attributes
    ----------
    strain : float
        Applied strain.
    model : str
        ``"energy"`` or ``"kinematic"``.
    boundary : ndarray, shape (k, 2)
        Deformed centre line of the boundary ribbon, closed counter-clockwise,
        first point not repeated; it stays in the sheet plane z = 0. At an end
        edge the ring closes along the edge's chord (its top view).
    ribbon_x : ndarray
        X of each ribbon's chord midpoint in the deformed state.
    ribbon_top, ribbon_bottom : ndarray, shape (n, 2)
        Deformed ribbon ends.
    chord, length, width : ndarray
        End-to-end distance, free length and width of each ribbon; for an end edge
        its centre-line corner-to-corner distance, length and the boundary width.
    m : ndarray
        Elliptic parameter (scipy's ``m = k^2``); 0 where unbuckled.
    apex_height : ndarray
        Elastica apex height ``k l / K(m)`` above the chord.
    tilt : ndarray
        ``alpha1``, the tilt of each ribbon's plane from the sheet plane, (0, pi);
        ``pi/2`` for an end edge (its midpoint is held on the grip line).
    tilt_fallback : ndarray of bool
        Where the joint model of the tilt broke down (steep boundary).
    buckled : ndarray of bool
        ``chord < length``.
    grip_distance : float
        Deformed grip-to-grip distance, ``(1 + strain) X_span``.
    energy_ribbons, energy_boundary : float
        Bending energy of the ribbons (end edges included) and (in-plane) of the
        boundary ribbon.
    gaussian_curvature : float
        K at the centre (1/mm^2).
    curvature_sign : int
        +1 dome, -1 saddle, 0 where ``|K| (X_span/2)^2 < K_ZERO_TOL``.
    peak_bending_strain : float
        Largest ``t kappa_max / 2`` over the ribbons, end edges included.
    boundary_curvature, boundary_curvature_flat : float
        Curvature of the upper boundary above the centre (1/mm; > 0 convex),
        deformed and in the precursor: ``k_b`` and ``k_bo`` of the paper's Eq. 7.
    boundary_scale : float
        The kinematic model's Y-scale ``s`` (NaN for the energy model).
    end_edge : ndarray of bool
        True for the ribbons that are straight end edges of the outline.
    end_edge_segments : tuple of int
        Indices ``i`` of ``boundary`` whose segment to ``i + 1`` (cyclically) is an
        end edge's chord rather than boundary ribbon.
    state : ndarray
        Solver state (boundary segment angles, then the left end edge's chord if
        any); pass the Prediction as ``start`` to continue.
    cap_lengths : tuple of float
        Length along X of the solid ends beyond the outermost slits, low-X end
        first, in the precursor (mm): flat material the mesh includes.
    """

    strain: float
    model: str
    boundary: np.ndarray = field(repr=False)
    ribbon_x: np.ndarray = field(repr=False)
    ribbon_top: np.ndarray = field(repr=False)
    ribbon_bottom: np.ndarray = field(repr=False)
    chord: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    width: np.ndarray = field(repr=False)
    m: np.ndarray = field(repr=False)
    apex_height: np.ndarray = field(repr=False)
    tilt: np.ndarray = field(repr=False)
    tilt_fallback: np.ndarray = field(repr=False)
    buckled: np.ndarray = field(repr=False)
    grip_distance: float
    energy_ribbons: float
    energy_boundary: float
    gaussian_curvature: float
    curvature_sign: int
    peak_bending_strain: float
    boundary_curvature: float
    boundary_curvature_flat: float
    boundary_scale: float
    boundary_width: float = field(repr=False)
    end_edge: np.ndarray = field(repr=False)
    end_edge_segments: tuple[int, ...] = field(repr=False)
    state: np.ndarray = field(repr=False)
    cap_lengths: tuple[float, float] = (0.0, 0.0)

    @property
    def energy(self) -> float:
        """Total elastic energy (N*mm)."""
        return self.energy_ribbons + self.energy_boundary

    def _frames(self):
        return surface.frames(self.ribbon_top, self.ribbon_bottom, self.tilt)

    def ribbon_curves(self, samples: int = 33) -> np.ndarray:
        """Centre lines of the ribbons, shape (n, samples, 3) (mm)."""
        mid, cdir, defl = self._frames()
        return surface.ribbon_curves(mid, cdir, defl, self.m, self.length, samples)

    def surface_mesh(
        self, samples: int = 33, include_boundary: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """Triangle mesh of the ribbons (and the flat boundary ribbon and solid ends).

        Parameters
        ----------
        samples : int
            Points along each ribbon (>= 2).
        include_boundary : bool
            Add the boundary ribbon as a flat strip of width ``w_b`` at z = 0 (not
            across end edges, which are ribbons in the mesh), and the solid ends
            inside it beyond the outermost ribbons, flat too.

        Returns
        -------
        vertices : ndarray, shape (v, 3)
            mm.
        faces : ndarray of int, shape (f, 3)
            Vertex indices, counter-clockwise seen from the side the ribbons bulge to.
        """
        mid, cdir, defl = self._frames()
        curves = surface.ribbon_curves(mid, cdir, defl, self.m, self.length, samples)
        verts, faces = surface.ribbon_strips(curves, cdir, defl, self.width)
        if include_boundary:
            bv, bf = surface.boundary_strip(
                self.boundary, self.boundary_width, skip=self.end_edge_segments
            )
            faces = np.vstack([faces, bf + verts.shape[0]])
            verts = np.vstack([verts, bv])
            cv, cf = surface.solid_ends(
                self.boundary,
                self.boundary_width,
                curves[~self.end_edge],
                self.width[~self.end_edge],
                self.cap_lengths,
            )
            faces = np.vstack([faces, cf + verts.shape[0]])
            verts = np.vstack([verts, cv])
        return verts, faces

    def ribbon_mesh(self, samples: int = 33) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The ribbons' mid-surfaces: ``(vertices (v, 3), faces (f, 3), ribbon of
        each face (f,))`` (mm), for the contact check."""
        verts, faces = self.surface_mesh(samples, include_boundary=False)
        return verts, faces, faces[:, 0] // (2 * samples)

    def front_profile(self) -> np.ndarray:
        """Backbone in the X-Z plane: the ribbons' apexes, shape (n, 2) (mm)."""
        mid, _, defl = self._frames()
        apex = surface.apexes(mid, defl, self.apex_height)
        return apex[:, [0, 2]]

    def top_profile(self) -> np.ndarray:
        """Deformed boundary in the X-Y plane, shape (k, 2), closed, not repeated (mm)."""
        return self.boundary.copy()

    def outer_outline(self) -> np.ndarray:
        """Outer edge of the sheet seen from above: the boundary centre line offset by
        ``w_b / 2``, shape (k, 2), closed, not repeated (mm)."""
        poly = Polygon(self.boundary).buffer(
            0.5 * self.boundary_width, join_style="mitre", mitre_limit=10.0
        )
        return np.asarray(poly.exterior.coords)[:-1]

    def side_profile(self, samples: int = 101) -> np.ndarray:
        """The longest discrete ribbon's cross-section on the Y-Z plane, shape (samples, 2).

        Ties between equally long ribbons go to the one nearest the sheet's centre.
        End edges are left out: the side view shows the representative geodesic
        of the paper's Fig. 2, a ribbon inside the sheet.
        """
        centre = 0.5 * (self.boundary[:, 0].min() + self.boundary[:, 0].max())
        inner = np.where(self.end_edge, 0.0, self.length)
        longest = inner >= inner.max() * (1.0 - 1e-9)
        dist = np.where(longest, np.abs(self.ribbon_x - centre), np.inf)
        i = int(np.argmin(dist))
        return self.ribbon_curves(samples)[i][:, [1, 2]]


# --------------------------------------------------------------------------
# building predictions
# --------------------------------------------------------------------------


def _check_inputs(model, youngs_modulus, poisson, thickness, boundary_samples, end_edges):
    """Refuse arguments outside their documented ranges (``ValueError``)."""
    check_choice(model, MODELS, "forward model")
    check_choice(end_edges, END_EDGE_MODES, "end-edge model")
    check_positive_number(youngs_modulus, "youngs_modulus")
    check_positive_number(thickness, "thickness")
    check_poisson(poisson)
    check_count(boundary_samples, MIN_BOUNDARY_SAMPLES, MAX_BOUNDARY_SAMPLES, "boundary_samples")


class ForwardModel:
    """One precursor with one material and model: predictions along a strain path.

    Parameters as for :func:`predict`; ``model``, the material and the resolution
    are checked here (``ValueError``).
    """

    def __init__(
        self, precursor, model, youngs_modulus, poisson, thickness, boundary_samples, end_edges
    ):
        _check_inputs(model, youngs_modulus, poisson, thickness, boundary_samples, end_edges)
        self.model = model
        self.thickness = float(thickness)
        self.ref = boundary.reference(precursor, boundary_samples, end_edges == "ribbon")
        w_b = precursor.boundary_width
        self.bb = youngs_modulus * thickness * w_b**3 / 12.0
        self.bd = np.asarray(
            ribbon_energy.bending_stiffness(youngs_modulus, poisson, thickness, self.ref.widths)
        )
        self.solver = (
            equilibrium.EnergySolver(self.ref, self.bb, self.bd) if model == "energy" else None
        )
        self.k_flat = boundary_state.centre_curvature(self.ref.upper.points, self.ref)
        self.cap_lengths = precursor.cap_lengths

    # -- configurations -------------------------------------------------------

    def configuration(
        self, strain: float, start: tuple[float, np.ndarray] | None
    ) -> boundary_state.Configuration:
        """Boundary configuration at ``strain``, continuing from ``start = (eps, state)``.

        The energy model follows the path by continuation (``EnergySolver.follow``);
        raises ``ConvergenceError`` or ``DesignError`` as that does.
        """
        if self.solver is None:
            return kinematic.kinematic(self.ref, strain, self.bb)
        return self.solver.follow(strain, start)

    # -- predictions ----------------------------------------------------------

    def prediction(self, strain: float, cfg: boundary_state.Configuration) -> Prediction:
        """The :class:`Prediction` of a boundary configuration at ``strain``."""
        ref = self.ref
        ell = ref.lengths
        if cfg.scale is not None:
            chord = cfg.scale * ell
        else:
            chord = np.minimum(np.linalg.norm(cfg.top - cfg.bottom, axis=1), ell)
        buckled = chord < ell * (1.0 - BUCKLED_RTOL)
        chord = np.where(buckled, chord, ell)
        m = np.zeros(ell.size)
        if np.any(buckled):
            m[buckled] = elastica.m_from_chord_ratio(chord[buckled] / ell[buckled])
        h = np.asarray(elastica.apex_height(m, ell))
        alpha, fallback = surface.tilt(cfg.top, cfg.bottom, cfg.top_tangent, cfg.bottom_tangent, m)
        # the grip holds an end edge's midpoint on the grip line and its corners are
        # at the grip's x too: its elastica stands in the plane x = x_grip
        alpha = np.where(ref.end_edge, 0.5 * np.pi, alpha)
        fallback = fallback & ~ref.end_edge
        mid, _, defl = surface.frames(cfg.top, cfg.bottom, alpha)
        apex = surface.apexes(mid, defl, h)
        kappa = np.asarray(elastica.max_curvature(m, ell))
        gauss = (
            surface.centre_gaussian_curvature(ref.ribbon_x, apex, defl, kappa, ref.centre[0]) + 0.0
        )
        sign = surface.curvature_sign(gauss, ref.x_span)
        d0x = ref.upper.points[-1, 0] - ref.upper.points[0, 0]
        ring, chords = boundary_state.closed_ring(cfg, ref)
        return Prediction(
            strain=strain,
            model=self.model,
            boundary=ring,
            ribbon_x=mid[:, 0],
            ribbon_top=cfg.top,
            ribbon_bottom=cfg.bottom,
            chord=chord,
            length=ell.copy(),
            width=ref.widths.copy(),
            m=m,
            apex_height=h,
            tilt=alpha,
            tilt_fallback=fallback,
            buckled=buckled,
            grip_distance=float(cfg.upper[-1, 0] - cfg.upper[0, 0] + ref.x_span - d0x),
            energy_ribbons=float(np.sum(ribbon_energy.energy(m, ell, self.bd))),
            energy_boundary=cfg.energy_boundary,
            gaussian_curvature=gauss,
            curvature_sign=sign,
            peak_bending_strain=float(np.max(elastica.peak_bending_strain(m, ell, self.thickness))),
            boundary_curvature=boundary_state.centre_curvature(cfg.upper, ref),
            boundary_curvature_flat=self.k_flat,
            boundary_scale=float("nan") if cfg.scale is None else cfg.scale,
            boundary_width=ref.boundary_width,
            end_edge=ref.end_edge.copy(),
            end_edge_segments=chords,
            state=cfg.state,
            cap_lengths=self.cap_lengths,
        )


def predict(
    precursor: Precursor,
    strain: float,
    *,
    model: str = "energy",
    youngs_modulus: float,
    poisson: float,
    thickness: float,
    boundary_samples: int = BOUNDARY_SAMPLES,
    end_edges: str = DEFAULT_END_EDGES,
    start: Prediction | None = None,
) -> Prediction:
    """Predict the shape of ``precursor`` stretched to ``strain``.

    Parameters
    ----------
    precursor : Precursor
    strain : float
        Applied strain ``eps >= 0`` of the grip-to-grip distance.
    model : {"energy", "kinematic"}
    youngs_modulus : float
        MPa.
    poisson : float
    thickness : float
        Sheet thickness (mm).
    boundary_samples : int
        Segments per half of the boundary (energy model; also the resolution of
        the deformed boundary in both models).
    end_edges : {"boundary", "ribbon"}
        How straight end edges of the outline are modelled (``END_EDGE_MODES``):
        as in-plane boundary gripped at their midpoint, or as ribbons between
        their corners, which stay at the grip's x.
    start : Prediction, optional
        A prediction of the same precursor, material and model to continue from
        (energy model), or of a neighbouring precursor laid out alike (as many
        slits, the same end edges and ``boundary_samples``: its state is then a
        starting guess, as in the optimizer's finite differences); without it the
        energy model starts flat at strain 0 and is continued in steps of at most
        ``equilibrium.MAX_STRAIN_STEP``.

    Returns
    -------
    Prediction

    Raises
    ------
    ValueError
        If an argument is out of range (``TypeError`` if it is not a number).
    ConvergenceError
        If the energy model does not converge even in sub-steps.
    DesignError
        If the strain is beyond what the model (or the sheet) can reach.
    """
    fwd = ForwardModel(
        precursor, model, youngs_modulus, poisson, thickness, boundary_samples, end_edges
    )
    eps = check_strain(strain)
    begin = None
    if start is not None and model == "energy":
        begin = (start.strain, start.state)
    return fwd.prediction(eps, fwd.configuration(eps, begin))


def sweep(
    precursor: Precursor,
    strains: Sequence[float],
    *,
    model: str = "energy",
    youngs_modulus: float,
    poisson: float,
    thickness: float,
    boundary_samples: int = BOUNDARY_SAMPLES,
    end_edges: str = DEFAULT_END_EDGES,
) -> tuple[Prediction, ...]:
    """Predictions along a strain path, each step continued from the previous one.

    The energy model starts flat at strain 0; gaps wider than
    ``equilibrium.MAX_STRAIN_STEP``
    are bridged by intermediate steps. Arguments as for :func:`predict`.

    Returns
    -------
    tuple of Prediction
        One per strain, in the given order.
    """
    fwd = ForwardModel(
        precursor, model, youngs_modulus, poisson, thickness, boundary_samples, end_edges
    )
    out = []
    begin = None
    strains = list(strains)
    for strain in strains:
        eps = check_strain(strain)
        cfg = fwd.configuration(eps, begin)
        begin = (eps, cfg.state)
        out.append(fwd.prediction(eps, cfg))
        progress.report(f"{model} model: eps = {eps:.4f} ({len(out)} of {len(strains)})")
    return tuple(out)
