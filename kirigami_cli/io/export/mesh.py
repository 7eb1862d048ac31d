"""Triangle meshes as text: ASCII PLY, Wavefront OBJ and ASCII STL.

Writers are pure (they return ``str``) and deterministic: coordinates are
printed with a fixed number of decimals (``-0`` written as ``0``), so the same
mesh always gives the same bytes.
"""

from __future__ import annotations

import numpy as np

from kirigami_cli.errors import InputError
from kirigami_cli.tolerances import OUTPUT_DECIMALS


def _check(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or not np.all(np.isfinite(v)):
        raise InputError(f"mesh vertices must be a finite (n, 3) array, got shape {v.shape}")
    if f.ndim != 2 or f.shape[1] != 3 or not np.issubdtype(f.dtype, np.integer):
        raise InputError(f"mesh faces must be an integer (m, 3) array, got shape {f.shape}")
    if f.size and (f.min() < 0 or f.max() >= v.shape[0]):
        raise InputError("mesh faces refer to vertices that do not exist")
    return v, f.astype(np.int64)


def _fmt(values: np.ndarray) -> list[str]:
    """Fixed-decimal text of each row of ``values`` (shape (n, k)), space separated."""
    r = np.round(values, OUTPUT_DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0
    fmt = f"%.{OUTPUT_DECIMALS}f"
    return [" ".join(fmt % x for x in row) for row in r]


def ply_string(vertices, faces) -> str:
    """ASCII PLY (1.0) of a triangle mesh.

    Parameters
    ----------
    vertices : array_like, shape (n, 3)
        mm.
    faces : array_like of int, shape (m, 3)
        Zero-based vertex indices.

    Returns
    -------
    str
    """
    v, f = _check(vertices, faces)
    lines = [
        "ply",
        "format ascii 1.0",
        "comment units mm",
        f"element vertex {v.shape[0]}",
        "property double x",
        "property double y",
        "property double z",
        f"element face {f.shape[0]}",
        "property list uchar int vertex_indices",
        "end_header",
    ]
    lines += _fmt(v)
    lines += [f"3 {a} {b} {c}" for a, b, c in f]
    return "\n".join(lines) + "\n"


def obj_string(vertices, faces, name: str = "kirigami") -> str:
    """Wavefront OBJ of a triangle mesh (one-based indices); arguments as :func:`ply_string`."""
    v, f = _check(vertices, faces)
    lines = ["# kirigami_cli forward prediction, units mm", f"o {name}"]
    lines += ["v " + row for row in _fmt(v)]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f]
    return "\n".join(lines) + "\n"


def stl_string(vertices, faces, name: str = "kirigami") -> str:
    """ASCII STL of a triangle mesh; facet normals from the vertex order (right hand).

    Degenerate triangles get a zero normal. Same arguments as :func:`ply_string`.
    """
    v, f = _check(vertices, faces)
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    n = np.cross(b - a, c - a)
    norm = np.linalg.norm(n, axis=1)
    n = np.divide(n, norm[:, None], out=np.zeros_like(n), where=norm[:, None] > 0.0)
    nt, at, bt, ct = _fmt(n), _fmt(a), _fmt(b), _fmt(c)
    lines = [f"solid {name}"]
    for i in range(f.shape[0]):
        lines += [
            f"  facet normal {nt[i]}",
            "    outer loop",
            f"      vertex {at[i]}",
            f"      vertex {bt[i]}",
            f"      vertex {ct[i]}",
            "    endloop",
            "  endfacet",
        ]
    lines.append(f"endsolid {name}")
    return "\n".join(lines) + "\n"


#: The mesh formats, in the order their files are rendered.
MESH_FORMATS = ("ply", "obj", "stl")


def mesh_texts(stem: str, vertices, faces, formats) -> dict[str, str]:
    """The mesh rendered as ``{stem}.{fmt}`` for each of :data:`MESH_FORMATS` in
    ``formats`` (file name -> text), in that order."""
    writers = {"ply": ply_string, "obj": obj_string, "stl": stl_string}
    return {
        f"{stem}.{fmt}": writers[fmt](vertices, faces) for fmt in MESH_FORMATS if fmt in formats
    }
