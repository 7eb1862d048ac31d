"""Sequential buckling: when each ribbon of a stretched precursor starts to buckle.

Ribbons of a concave boundary do not buckle together: the outer ones go first,
the central ones last, at the *critical strain*. :func:`buckling_sequence` sweeps
the forward model (:mod:`kirigami_cli.mechanics.forward`) from 0 to a largest
strain, interpolates each ribbon's onset between sweep steps and refines the
last onset by bisection.

Strains are dimensionless (of the grip-to-grip distance); X in mm. Arguments out
of range raise ``ValueError`` (a bug of the caller: user input is validated where
it enters).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kirigami_cli.defaults import BOUNDARY_SAMPLES
from kirigami_cli.geometry.precursor import Precursor
from kirigami_cli.mechanics.arguments import check_strain
from kirigami_cli.mechanics.forward import (
    DEFAULT_END_EDGES,
    ForwardModel,
)

__all__ = ["BucklingSequence", "buckling_sequence", "critical_strain"]


@dataclass(frozen=True, eq=False)
class BucklingSequence:
    """When each ribbon buckles as the strain grows.

    Attributes
    ----------
    ribbon_x : ndarray, shape (n,)
        X of the discrete ribbons in the precursor (mm); end edges are not listed.
    onset : ndarray, shape (n,)
        Strain at which each ribbon starts to buckle: interpolated between sweep
        steps (to zero shortening); NaN if it is still straight at ``strain_max``.
    critical_strain : float
        Onset of the last ribbon to buckle (the central ones of a concave
        boundary), refined by bisection; NaN if some ribbon never buckles.
    strains : ndarray
        The sweep's strains.
    """

    ribbon_x: np.ndarray
    onset: np.ndarray
    critical_strain: float
    strains: np.ndarray


def buckling_sequence(
    precursor: Precursor,
    strain_max: float,
    *,
    steps: int = 30,
    tol: float = 1e-4,
    model: str = "energy",
    youngs_modulus: float,
    poisson: float,
    thickness: float,
    boundary_samples: int = BOUNDARY_SAMPLES,
    end_edges: str = DEFAULT_END_EDGES,
) -> BucklingSequence:
    """Sweep from 0 to ``strain_max`` and find where each ribbon starts to buckle.

    Parameters
    ----------
    strain_max : float
        Largest strain swept (> 0).
    steps : int
        Sweep steps (uniform in strain).
    tol : float
        Bisection tolerance of the critical strain.
    Other parameters as for :func:`predict`.

    Returns
    -------
    BucklingSequence

    Raises
    ------
    ValueError
        If ``strain_max <= 0``, ``steps < 2`` or another argument is out of range.
    ConvergenceError, DesignError
        As :func:`kirigami_cli.mechanics.forward.predict`.
    """
    eps_max = check_strain(strain_max)
    if eps_max <= 0.0 or steps < 2:
        raise ValueError("buckling_sequence needs strain_max > 0 and steps >= 2")
    fwd = ForwardModel(
        precursor, model, youngs_modulus, poisson, thickness, boundary_samples, end_edges
    )
    strains = np.linspace(0.0, eps_max, steps + 1)[1:]
    # the discrete ribbons only: end edges are the sheet's ends, not its slits
    inner = np.flatnonzero(~fwd.ref.end_edge)
    ell = fwd.ref.lengths[inner]
    short = np.zeros((strains.size, ell.size))
    states = []
    begin = None
    for k, eps in enumerate(strains):
        cfg = fwd.configuration(float(eps), begin)
        begin = (float(eps), cfg.state)
        states.append(begin)
        p = fwd.prediction(float(eps), cfg)
        short[k] = np.where(p.buckled[inner], 1.0 - p.chord[inner] / ell, 0.0)
    onset = np.full(ell.size, np.nan)
    for i in range(ell.size):
        hit = np.flatnonzero(short[:, i] > 0.0)
        if hit.size == 0:
            continue
        k = int(hit[0])
        lo = strains[k - 1] if k > 0 else 0.0
        est = strains[k]
        if k + 1 < strains.size and short[k + 1, i] > short[k, i]:
            slope = (short[k + 1, i] - short[k, i]) / (strains[k + 1] - strains[k])
            est = strains[k] - short[k, i] / slope
        onset[i] = float(np.clip(est, lo, strains[k]))
    critical = float("nan")
    if not np.any(np.isnan(onset)):
        last = int(np.argmax(onset))
        k = int(np.flatnonzero(short[:, last] > 0.0)[0])
        critical = _bisect_onset(
            fwd, int(inner[last]), states[k - 1] if k > 0 else None, strains[k], tol
        )
    return BucklingSequence(
        ribbon_x=fwd.ref.ribbon_x[inner], onset=onset, critical_strain=critical, strains=strains
    )


def _bisect_onset(fwd: ForwardModel, i: int, lo_state, hi: float, tol: float) -> float:
    """Smallest strain (to ``tol``) at which ribbon ``i`` is buckled."""
    lo = lo_state[0] if lo_state is not None else 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        cfg = fwd.configuration(mid, lo_state)
        if fwd.prediction(mid, cfg).buckled[i]:
            hi = mid
        else:
            lo, lo_state = mid, (mid, cfg.state)
    return 0.5 * (lo + hi)


def critical_strain(precursor: Precursor, strain_max: float, **kwargs) -> float:
    """Strain at which the last ribbon buckles (see :func:`buckling_sequence`)."""
    return buckling_sequence(precursor, strain_max, **kwargs).critical_strain
