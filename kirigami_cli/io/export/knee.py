"""A sheet on a bending knee as a PNG: one 3D view per flexion angle.

Pure: returns ``bytes`` (:func:`~kirigami_cli.io.export.png.figure_png`).
"""

from __future__ import annotations

import numpy as np

from kirigami_cli.io.export.png import check_dpi, figure_png
from kirigami_cli.mechanics.shell.knee import Knee

__all__ = ["knee_png"]


def knee_png(
    frames: list[tuple[np.ndarray, np.ndarray, float]],
    triangles: np.ndarray,
    knee: Knee,
    *,
    title: str,
    dpi: int = 110,
) -> bytes:
    """PNG of the sheet on the knee, one 3D view per angle, coloured by its gap.

    Parameters
    ----------
    frames : list of (positions (n, 3), gap (n,), angle)
        The sheet's points (mm), their distance off the skin (mm), the flexion
        (degrees).
    triangles : ndarray of int, shape (f, 3)
    knee : Knee
        Drawn as the skin under the sheet, a little wider and longer.
    title : str
    dpi : int
        Resolution, 10..MAX_DPI.
    """
    check_dpi(dpi)
    from matplotlib import cm, colors
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    top = max(1.0, max(float(np.percentile(g, 99)) for _, g, _ in frames))
    norm = colors.Normalize(0.0, top)
    cmap = cm.viridis

    n = len(frames)
    cols = min(n, 2)
    rows = -(-n // cols)

    def draw(fig):
        # the colour bar in a column of its own: every axes a grid cell, as
        # tight_layout wants
        grid = fig.add_gridspec(rows, cols + 1, width_ratios=[1.0] * cols + [0.04])
        for k, (x, gap, angle) in enumerate(frames):
            ax = fig.add_subplot(grid[k // cols, k % cols], projection="3d")
            span = np.ptp(x[:, 0])
            s = np.linspace(-0.75 * span, 0.75 * span, 41)
            psi = np.linspace(-1.2, 1.2, 25) * (np.ptp(x[:, 1]) / 2 + 5.0) / knee.radius
            ss, pp = np.meshgrid(s, psi)
            skin = knee.skin(ss.ravel(), pp.ravel(), np.radians(angle)).reshape(*ss.shape, 3)
            ax.plot_surface(
                skin[..., 0], skin[..., 1], skin[..., 2], color="0.85", alpha=0.35, linewidth=0
            )
            face_gap = gap[triangles].mean(axis=1)
            ax.add_collection3d(
                Poly3DCollection(x[triangles], facecolor=cmap(norm(face_gap)), edgecolor="none")
            )
            every = np.vstack([skin.reshape(-1, 3), x])
            lo, hi = every.min(axis=0), every.max(axis=0)
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
            ax.set_zlim(lo[2], hi[2])
            ax.set_box_aspect(tuple(np.maximum(hi - lo, 1e-3)))
            ax.view_init(elev=25, azim=-70)
            ax.set_title(f"{angle:g} degrees", fontsize=10)
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("y (mm)")
            ax.set_zlabel("z (mm)")
            ax.zaxis.set_major_locator(MaxNLocator(4))
        bar = fig.colorbar(
            cm.ScalarMappable(norm=norm, cmap=cmap), cax=fig.add_subplot(grid[:, -1])
        )
        bar.set_label("off the skin (mm)")
        fig.suptitle(title)

    return figure_png(draw, (5.2 * cols + 1.0, 4.2 * rows + 0.6), dpi)
