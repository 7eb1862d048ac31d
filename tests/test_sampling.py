"""geometry/sampling.py: points spread over triangles, checked by barycentric
coordinates solved afresh and by random probes of the triangles."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from kirigami_cli.geometry.sampling import sample_triangles


@settings(max_examples=25, deadline=None, derandomize=True)
@given(seed=st.integers(0, 2**32 - 1), spacing=st.floats(0.05, 2.0))
def test_triangle_samples_lie_on_the_triangles_and_are_dense(seed, spacing):
    rng = np.random.default_rng(seed)
    verts = rng.uniform(-3.0, 3.0, (5, 3))
    faces = np.array([[0, 1, 2], [1, 3, 2], [2, 3, 4]])
    pts = sample_triangles(verts, faces, spacing)
    # every sample is a convex combination of one triangle's corners: its distance
    # to that triangle's plane is zero and its barycentric weights are in [0, 1]
    on_some = np.zeros(len(pts), dtype=bool)
    for f in faces:
        a, b, c = verts[f]
        m = np.column_stack([b - a, c - a])
        w, *_ = np.linalg.lstsq(m, (pts - a).T, rcond=None)
        back = a + (m @ w).T
        inside = (w >= -1e-9).all(axis=0) & (w.sum(axis=0) <= 1 + 1e-9)
        on_some |= inside & (np.linalg.norm(back - pts, axis=1) < 1e-9)
    assert on_some.all()
    # dense: any point of a triangle is within one spacing of a sample
    w = rng.dirichlet([1.0, 1.0, 1.0], size=200)
    probe = np.einsum("nc,cd->nd", w, verts[faces[1]])
    gap = np.min(np.linalg.norm(probe[:, None] - pts[None], axis=2), axis=1)
    assert gap.max() <= spacing


def test_only_the_vertices_the_faces_use_are_returned():
    verts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]])
    pts = sample_triangles(verts, np.array([[0, 1, 2]]), 10.0)
    assert pts.shape == (3, 3) and not np.any(np.all(pts == [5.0, 5.0, 5.0], axis=1))
