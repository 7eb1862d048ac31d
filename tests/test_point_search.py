"""geometry.point_search: scipy.spatial's compiled searches without scipy.spatial's import."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree
from scipy.spatial.distance import directed_hausdorff as public_hausdorff

from kirigami_cli.geometry import point_search


def _brute(a: np.ndarray, b: np.ndarray) -> tuple[float, int]:
    d = np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    return float(d.max()), int(np.argmax(d))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(st.integers(1, 60), st.integers(1, 60), st.integers(2, 3), st.integers(0, 2**31 - 1))
def test_hausdorff_is_the_brute_force_distance(p, q, dims, seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(p, dims)), rng.normal(size=(q, dims)) + 0.5
    dist, index = point_search.directed_hausdorff(a, b)
    ref, _ = _brute(a, b)
    assert dist == pytest.approx(ref, rel=1e-12, abs=1e-12)
    # the index is a point of a that reaches it (ties may pick any)
    reached = np.sqrt(((b - a[index]) ** 2).sum(axis=1)).min()
    assert reached == pytest.approx(ref, rel=1e-12, abs=1e-12)


def test_hausdorff_matches_scipy_public_function_on_surface_sized_sets():
    rng = np.random.default_rng(7)
    a = rng.uniform(-30.0, 30.0, size=(20_000, 3)) * [1.0, 0.6, 0.2]
    b = a[::3] + rng.normal(scale=0.5, size=(len(a[::3]), 3))
    ours = point_search.directed_hausdorff(a, b)
    theirs = public_hausdorff(a, b, seed=0)
    assert ours == (theirs[0], theirs[1])


def test_kd_tree_is_scipys_class():
    tree = point_search.kd_tree(np.eye(3))
    assert type(tree) is cKDTree
    assert tree.query([0.9, 0.1, 0.0])[1] == 0


def test_bad_point_sets_are_our_bug():
    with pytest.raises(ValueError, match="non-empty"):
        point_search.directed_hausdorff(np.zeros((0, 3)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="non-empty"):
        point_search.directed_hausdorff(np.zeros((2, 3)), np.zeros((4, 2)))


def test_falls_back_to_the_public_import_where_the_layout_differs(monkeypatch):
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(500, 3)), rng.normal(size=(400, 3))
    expected = point_search.directed_hausdorff(a, b)
    monkeypatch.setattr(point_search, "_loaded", {})
    monkeypatch.setattr(point_search, "_direct", lambda name: None)
    assert point_search.directed_hausdorff(a, b) == expected
    assert type(point_search.kd_tree(a)) is cKDTree


def test_a_missing_compiled_module_is_no_module(monkeypatch, tmp_path):
    import scipy

    monkeypatch.setattr(scipy, "__file__", str(tmp_path / "__init__.py"))
    monkeypatch.delitem(sys.modules, "scipy.spatial._hausdorff", raising=False)
    assert point_search._direct("_hausdorff") is None
    assert "scipy.spatial._hausdorff" not in sys.modules


def test_a_fresh_process_loads_neither_scipy_spatial_nor_scipy_linalg():
    # what makes the direct load worth having; and a later public import reuses
    # the loaded modules rather than initialising a compiled module twice
    code = (
        "import sys, numpy as np\n"
        "from kirigami_cli.geometry import point_search as ps\n"
        "a = np.random.default_rng(0).normal(size=(200, 3))\n"
        "d = ps.directed_hausdorff(a, a[::2]); t = ps.kd_tree(a)\n"
        "print(sorted(m for m in ('scipy.spatial', 'scipy.linalg') if m in sys.modules))\n"
        "import scipy.spatial, scipy.spatial.distance as dist\n"
        "print(type(t) is scipy.spatial.cKDTree, dist.directed_hausdorff(a, a[::2])[0] == d[0])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split("\n")[:2] == ["[]", "True True"]


def test_a_private_search_with_other_arguments_falls_back_to_the_public_one(monkeypatch):
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(300, 3)), rng.normal(size=(200, 3))
    expected = point_search.directed_hausdorff(a, b)

    def other_signature(ar1, ar2, *, rng):
        raise AssertionError("not called this way")

    monkeypatch.setattr(point_search, "_loaded", {"_hausdorff": other_signature})
    assert point_search.directed_hausdorff(a, b) == expected
    assert point_search._loaded["_hausdorff"] is not other_signature
