"""The energy model's solver settings: its single-threaded BLAS block."""

from __future__ import annotations

import sys
import types

from threadpoolctl import threadpool_info

from kirigami_cli.mechanics import equilibrium


def _blas_threads() -> list[int]:
    return [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]


def test_single_threaded_blas_limits_then_restores():
    before = _blas_threads()
    assert before, "numpy's BLAS is not seen by threadpoolctl"
    with equilibrium.single_threaded_blas():
        assert _blas_threads() == [1] * len(before)
    assert _blas_threads() == before


def test_thread_pools_are_found_again_only_after_an_import(monkeypatch):
    first = equilibrium._blas_controller()
    assert equilibrium._blas_controller() is first
    # a module imported since may have brought a BLAS of its own
    monkeypatch.setitem(sys.modules, "kirigami_test_new_module", types.ModuleType("x"))
    again = equilibrium._blas_controller()
    assert again is not first
    assert equilibrium._blas_controller() is again
