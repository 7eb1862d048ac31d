"""Points spread over a triangle mesh, for distances measured on samples. Units: mm."""

from __future__ import annotations

import numpy as np

__all__ = ["sample_triangles"]


def sample_triangles(vertices: np.ndarray, faces: np.ndarray, spacing: float) -> np.ndarray:
    """Points on a triangle mesh no farther than about ``spacing`` apart.

    Each triangle gets a barycentric grid of ``k`` divisions per edge, ``k``
    from its longest edge, so a nearest-point distance measured on the samples
    is within about ``spacing / 2`` of the distance to the surface itself.

    Parameters
    ----------
    vertices : ndarray, shape (v, 3)
    faces : ndarray of int, shape (f, 3)
    spacing : float
        mm.

    Returns
    -------
    ndarray, shape (p, 3)
        The vertices the faces use, then the new points (shared edges sampled
        twice).
    """
    if spacing <= 0:
        raise ValueError(f"spacing must be > 0 (got {spacing!r})")
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    p = vertices[faces]  # (f, 3, 3)
    edge = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2).max(axis=1)
    divisions = np.maximum(1, np.ceil(edge / spacing).astype(int))
    out = [vertices[np.unique(faces)]]
    for k in np.unique(divisions):
        if k == 1:
            continue
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = (i + j <= k) & ~(
            ((i == 0) & (j == 0)) | ((i == k) & (j == 0)) | ((i == 0) & (j == k))
        )
        w = np.column_stack([i[keep], j[keep]]) / k  # weights of corners 1 and 2
        bary = np.column_stack([1.0 - w.sum(axis=1), w])  # (q, 3)
        tri = p[divisions == k]
        # (1, q, 3) @ (f, 3, 3): every triangle's corners weighted at once
        out.append(np.matmul(bary[None], tri).reshape(-1, 3))
    return np.vstack(out)
