"""scipy.spatial's two compiled point searches, loaded without the rest of scipy.spatial.

A verified design needs a k-d tree (the contact check) and scipy's early-break
directed Hausdorff search (the surface distance), both compiled modules inside
scipy.spatial. ``import scipy.spatial`` also loads its convex hulls, rotations and
distance metrics, and with them scipy.linalg: four fifths of its import time
(about 80 of 100 ms here), a sixth of a verified design's own run. So the two
compiled modules are loaded straight from scipy's spatial folder, under their own
names: a later ``import scipy.spatial`` finds and reuses them, and the classes
are the very ones scipy.spatial exports.

Their names and the Hausdorff search's ``(ar1, ar2, seed)`` call are scipy's
private layout (unchanged from scipy 1.6 and 0.19 respectively to 1.17). Where a
scipy lays them out otherwise, or anything else in the direct load fails, the
public import is used instead: slower to load, the same searches.
"""

from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np

#: The compiled modules used, by their public name beside.
_COMPILED = {"_ckdtree": "cKDTree", "_hausdorff": "directed_hausdorff"}


def _direct(name: str) -> ModuleType | None:
    """scipy.spatial's compiled module ``name`` loaded from its file, or None
    where that cannot be done (another scipy layout)."""
    full = f"scipy.spatial.{name}"
    if full in sys.modules:
        return sys.modules[full]
    try:
        import scipy

        folder = Path(scipy.__file__).parent / "spatial"
        found = [
            folder / f"{name}{suffix}"
            for suffix in importlib.machinery.EXTENSION_SUFFIXES
            if (folder / f"{name}{suffix}").is_file()
        ]
        if not found:
            return None
        spec = importlib.util.spec_from_file_location(full, found[0])
        if spec is None or spec.loader is None:
            return None
        module = importlib.util.module_from_spec(spec)
        # registered before it runs, as the import system does, so that a later
        # ``import scipy.spatial`` reuses it rather than initialising it twice
        sys.modules[full] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[full]
            raise
    except (ImportError, OSError, AttributeError):
        return None
    if not hasattr(module, _COMPILED[name]):
        return None
    return module


def _public(name: str):
    """The public object for the compiled module ``name`` (the slow import)."""
    if name == "_ckdtree":
        from scipy.spatial import cKDTree

        return cKDTree
    from scipy.spatial.distance import directed_hausdorff

    return lambda a, b, seed: directed_hausdorff(a, b, seed)


_loaded: dict[str, object] = {}


def _search(name: str):
    """The class or function ``name`` stands for, loaded once per process."""
    if name not in _loaded:
        module = _direct(name)
        _loaded[name] = getattr(module, _COMPILED[name]) if module else _public(name)
    return _loaded[name]


def kd_tree(points: np.ndarray):
    """scipy's ``cKDTree`` of ``points`` (n, d)."""
    return _search("_ckdtree")(points)


def directed_hausdorff(a: np.ndarray, b: np.ndarray) -> tuple[float, int]:
    """Largest distance from a point of ``a`` (p, d) to the set ``b`` (q, d), in the
    points' unit, and the index in ``a`` where it is reached.

    scipy's early-break search with a fixed seed: exact, and far faster than
    nearest-neighbour queries of every point (a k-d tree slows down for points
    far from the other set)."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    if a.ndim != 2 or b.ndim != 2 or a.shape[1] != b.shape[1] or not len(a) or not len(b):
        raise ValueError(f"need two non-empty point sets (p, d), (q, d); got {a.shape}, {b.shape}")
    search = _search("_hausdorff")
    try:
        dist, index, _ = search(a, b, 0)
    except TypeError:
        # a scipy whose private search takes other arguments: the public function
        search = _loaded["_hausdorff"] = _public("_hausdorff")
        dist, index, _ = search(a, b, 0)
    return float(dist), int(index)
