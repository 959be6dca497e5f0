"""Compiled casadi Functions: same numbers as the SX VM, cached by source hash, clear compiler errors."""

import numpy as np
import pytest

from motionopt.dynamics import codegen
from motionopt.dynamics.functions import SymbolicModel
from motionopt.core.errors import UserError


@pytest.mark.codegen
def test_compiled_function_equals_sx_and_is_cached(mini_biped, tmp_path, monkeypatch):
    """One small compile (mini_biped's rnea_fext, -O1, < 1 s); Talos's Jacobian is compiled only in
    benchmarks/dynamics.py."""
    monkeypatch.setenv("MOTIONOPT_CACHE_DIR", str(tmp_path))
    sm = SymbolicModel.for_robot(mini_biped)
    fun = sm.rnea_fext
    compiled = codegen.compile_function(fun)
    libs = list((tmp_path / "codegen").glob("*.so"))
    assert len(libs) == 1 and libs[0].name.startswith("rnea_fext_")
    assert compiled.name_in() == fun.name_in() and compiled.name_out() == fun.name_out()
    rng = np.random.default_rng(0)
    N = 5
    Q = np.zeros((mini_biped.nq, N))
    for k in range(N):
        Q[:, k] = mini_biped.configuration(rng.uniform(mini_biped.lower, mini_biped.upper),
                                           np.r_[rng.normal(size=3), rng.normal(size=4)])
    V, A = rng.normal(size=(mini_biped.nv, N)), rng.normal(size=(mini_biped.nv, N))
    W = [rng.normal(size=(6, N)) * 50 for _ in mini_biped.contacts]
    ours, ref = np.asarray(compiled.map(N)(Q, V, A, *W)), np.asarray(fun.map(N)(Q, V, A, *W))
    assert np.abs(ours - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max())  # same ops, C vs VM
    # Same expression: the library is reused, not rebuilt.
    mtime = libs[0].stat().st_mtime_ns
    again = codegen.compile_function(fun)
    assert libs[0].stat().st_mtime_ns == mtime and again.name() == fun.name()
    # A different expression never maps to that library.
    assert codegen.library_path(sm.rnea)[0] != libs[0]
    assert not list((tmp_path / "codegen").glob(".build-*"))  # temporary build folders removed


def test_missing_compiler_is_one_clear_user_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(UserError, match="no-such-cc.*not found") as exc:
        codegen.compiler_command()
    assert "\n" not in str(exc.value)
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(UserError, match="no C compiler found") as exc:
        codegen.compiler_command()
    assert "\n" not in str(exc.value)
