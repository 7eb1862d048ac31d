"""A forward prediction as text and pictures: profile CSVs and a PNG preview.

Pure functions: they return ``str`` / ``bytes`` and never touch the filesystem.
The PNG is rendered with matplotlib's Agg canvas on a private Figure under
matplotlib's default style and carries no "Software" chunk, so the same
prediction gives the same bytes with the same matplotlib version.
"""

from __future__ import annotations

import numpy as np

from kirigami_cli.io.export.png import check_dpi, figure_png
from kirigami_cli.mechanics.forward import Prediction
from kirigami_cli.tolerances import OUTPUT_DECIMALS


def _csv(header: str, rows: np.ndarray) -> str:
    r = np.round(np.asarray(rows, dtype=float), OUTPUT_DECIMALS) + 0.0
    fmt = f"%.{OUTPUT_DECIMALS}f"
    return header + "\n" + "".join(",".join(fmt % x for x in row) + "\n" for row in r)


def profiles_csv(prediction: Prediction, side_samples: int = 101) -> dict[str, str]:
    """The three profiles of the paper's Fig. 2 as CSV text (mm).

    Returns
    -------
    dict
        ``"front"``: backbone ``x_mm,z_mm`` (one row per ribbon apex, by x);
        ``"top"``: deformed boundary ``x_mm,y_mm`` (closed loop, first point
        repeated at the end); ``"side"``: the longest ribbon's cross-section
        ``y_mm,z_mm``.
    """
    top = prediction.top_profile()
    return {
        "front": _csv("x_mm,z_mm", prediction.front_profile()),
        "top": _csv("x_mm,y_mm", np.vstack([top, top[:1]])),
        "side": _csv("y_mm,z_mm", prediction.side_profile(side_samples)),
    }


def prediction_png(
    prediction: Prediction,
    *,
    title: str | None = None,
    dpi: int = 120,
    sweep: tuple[Prediction, ...] = (),
    target: tuple[np.ndarray, np.ndarray] | None = None,
    ribbon_units: np.ndarray | None = None,
) -> bytes:
    """PNG preview: front, top and side profiles and a 3D view of the surface.

    Parameters
    ----------
    prediction : Prediction
        The one drawn in full (the last strain of a sweep).
    title : str, optional
        Figure title (default: model and strain).
    dpi : int
        Resolution, 10..MAX_DPI.
    sweep : tuple of Prediction
        The sweep's other strains, drawn in the front view, lighter for smaller.
    target : (backbone, upper), optional
        The target's backbone (x, z) and upper outline half (x, y), shape (n, 2),
        in the prediction's frame (mm), drawn dashed over the front and top views.
    ribbon_units : ndarray of int, shape (r,), optional
        The unit of each ribbon of a sheet of stacked units: the front view draws
        one line of apexes per unit.

    Returns
    -------
    bytes
        PNG file contents.
    """
    check_dpi(dpi)
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    p = prediction
    front = p.front_profile()
    top = p.top_profile()
    top = np.vstack([top, top[:1]])
    side = p.side_profile()
    curves = p.ribbon_curves(25)
    verts, faces = p.surface_mesh(samples=17, include_boundary=False)
    if title is None:
        title = f"{p.model} model, strain {p.strain:.3g}, K R^2 sign {p.curvature_sign:+d}"

    def draw(fig):
        ax_front = fig.add_subplot(2, 2, 1)

        def apexes(points, label, **style):
            # one line per stacked unit, one legend entry
            for j, pts in enumerate(_runs(points, ribbon_units)):
                ax_front.plot(pts[:, 0], pts[:, 1], "o-", label=label if j == 0 else None, **style)

        for k, other in enumerate(sweep):
            shade = str(0.85 - 0.5 * k / max(len(sweep), 1))
            apexes(other.front_profile(), f"eps = {other.strain:.3g}", ms=2, lw=0.6, color=shade)
        apexes(front, f"ribbon apexes, eps = {p.strain:.3g}", ms=3, lw=1.0, color="tab:orange")
        ax_front.plot(p.boundary[:, 0], np.zeros(len(p.boundary)), ",", color="0.6")
        ax_front.plot([], [], ".", color="0.6", label="boundary band (grip plane z = 0)")
        if target is not None:
            ax_front.plot(
                target[0][:, 0], target[0][:, 1], "--", lw=1.0, color="k", label="target backbone"
            )
        ax_front.set_title("front (backbone, X-Z)", fontsize=9)
        ax_front.set_xlabel("x (mm)")
        ax_front.set_ylabel("z (mm)")

        ax_top = fig.add_subplot(2, 2, 2)
        ax_top.plot(top[:, 0], top[:, 1], lw=1.0, color="tab:red", label="outline")
        for k, c in enumerate(curves):
            ax_top.plot(
                c[:, 0],
                c[:, 1],
                lw=0.5,
                color="tab:blue",
                label="ribbon centre lines" if k == 0 else None,
            )
        if target is not None:
            upper = target[1]
            ax_top.plot(upper[:, 0], upper[:, 1], "--", lw=1.0, color="k", label="target")
            ax_top.plot(upper[:, 0], -upper[:, 1], "--", lw=1.0, color="k")
        ax_top.set_title("top (boundary, X-Y)", fontsize=9)
        ax_top.set_xlabel("x (mm)")
        ax_top.set_ylabel("y (mm)")

        ax_side = fig.add_subplot(2, 2, 3)
        for k, c in enumerate(curves):
            ax_side.plot(
                c[:, 1], c[:, 2], lw=0.4, color="0.7", label="all ribbons" if k == 0 else None
            )
        ax_side.plot(side[:, 0], side[:, 1], lw=1.2, color="tab:blue", label="longest ribbon")
        ax_side.set_title("side (ribbon cross-sections, Y-Z)", fontsize=9)
        ax_side.set_xlabel("y (mm)")
        ax_side.set_ylabel("z (mm)")
        for ax in (ax_front, ax_top, ax_side):
            ax.set_aspect("equal", adjustable="datalim")
            ax.grid(True, linewidth=0.3, alpha=0.5)
            ax.legend(fontsize=6, loc="best", framealpha=0.7)

        ax3 = fig.add_subplot(2, 2, 4, projection="3d")
        poly = Poly3DCollection(
            verts[faces], facecolor="tab:blue", edgecolor="none", alpha=0.85, linewidths=0.0
        )
        ax3.add_collection3d(poly)
        ax3.plot(top[:, 0], top[:, 1], np.zeros(len(top)), lw=0.8, color="tab:red")
        lo = np.minimum(verts.min(axis=0), np.append(top.min(axis=0), 0.0))
        hi = np.maximum(verts.max(axis=0), np.append(top.max(axis=0), 0.0))
        ax3.set_xlim(lo[0], hi[0])
        ax3.set_ylim(lo[1], hi[1])
        ax3.set_zlim(min(lo[2], 0.0), max(hi[2], 1e-3))
        ax3.set_box_aspect(tuple(np.maximum(hi - lo, 1e-3)))
        ax3.view_init(elev=28.0, azim=-60.0)
        # few, small ticks: a flat box's z ticks otherwise run into each other
        ax3.locator_params(nbins=4)
        ax3.tick_params(labelsize=6, pad=0)
        ax3.set_title("3D (mm)", fontsize=9)
        ax3.set_xlabel("x", fontsize=7)
        ax3.set_ylabel("y", fontsize=7)
        ax3.set_zlabel("z", fontsize=7)
        fig.suptitle(str(title), fontsize=10)

    return figure_png(draw, (10.0, 7.5), dpi)


def _runs(points: np.ndarray, units: np.ndarray | None) -> list[np.ndarray]:
    """``points`` (r, 2), one per ribbon, split where the ribbons' unit changes."""
    if units is None or len(units) != len(points):
        return [points]
    return np.split(points, np.flatnonzero(np.diff(units) != 0) + 1)


def stack_png(
    meshes: list[tuple[np.ndarray, np.ndarray]],
    *,
    labels: list[str],
    title: str,
    dpi: int = 120,
) -> bytes:
    """PNG of stacked layers: a 3D view and the view from above.

    Parameters
    ----------
    meshes : list of (vertices (n, 3), triangles (m, 3))
        Each layer's surface in the stack's frame (mm), bottom layer first.
    labels : list of str
        One legend entry per layer.
    title : str
    dpi : int
        Resolution, 10..MAX_DPI.

    Returns
    -------
    bytes
        PNG file contents.
    """
    check_dpi(dpi)
    if len(labels) != len(meshes):
        raise ValueError("one label per layer")
    from matplotlib.collections import PolyCollection
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    colours = [f"C{k % 10}" for k in range(len(meshes))]
    every = np.vstack([v for v, _ in meshes])
    lo, hi = every.min(axis=0), every.max(axis=0)
    half = 0.5 * float(np.max(hi - lo))

    def draw(fig):
        ax3 = fig.add_subplot(1, 2, 1, projection="3d")
        ax_top = fig.add_subplot(1, 2, 2)
        for (verts, faces), colour, label in zip(meshes, colours, labels, strict=True):
            ax3.add_collection3d(
                Poly3DCollection(
                    verts[faces], facecolor=colour, edgecolor="none", alpha=0.85, label=label
                )
            )
            # the view from above: each layer's triangles, the lower ones first
            ax_top.add_collection(
                PolyCollection(
                    verts[faces][:, :, :2], facecolor=colour, edgecolor="none", alpha=0.5
                )
            )
            ax_top.plot([], [], color=colour, lw=6, alpha=0.5, label=label)
        # true proportions, the height drawn at least a fifth of the width to be seen
        ax3.set_xlim(lo[0], hi[0])
        ax3.set_ylim(lo[1], hi[1])
        ax3.set_zlim(lo[2], max(hi[2], lo[2] + 0.2 * half))
        ax3.set_box_aspect((hi[0] - lo[0], hi[1] - lo[1], max(hi[2] - lo[2], 0.2 * half)))
        ax3.zaxis.set_major_locator(MaxNLocator(3))
        ax3.view_init(elev=35, azim=-60)
        ax3.set_xlabel("x (mm)")
        ax3.set_ylabel("y (mm)")
        ax3.set_zlabel("z (mm)")
        ax3.set_title("3D (mm)", fontsize=10)
        ax_top.set_xlim(lo[0] - 1.0, hi[0] + 1.0)
        ax_top.set_ylim(lo[1] - 1.0, hi[1] + 1.0)
        ax_top.set_aspect("equal")
        ax_top.set_xlabel("x (mm)")
        ax_top.set_ylabel("y (mm)")
        ax_top.set_title("from above", fontsize=10)
        ax_top.legend(fontsize=7, loc="upper right")
        ax_top.grid(alpha=0.3)
        fig.suptitle(title)

    return figure_png(draw, (11.0, 5.5), dpi)
