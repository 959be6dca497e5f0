"""Compiled per-point Functions give the interpreted SX results (mini_biped): f, g, grad_f, jac_g and
the exact and Gauss-Newton Hessians to 1e-9 relative, on 2 threads; a second transcription loads the
libraries without building the large symbolic graphs. Compiles with the system compiler into the
per-user cache (about a minute the first time, seconds afterwards)."""

import functools
import shutil

import casadi as ca
import numpy as np
import pytest

from motionopt.problem.build import build_problem
from motionopt.optimize.nlp import Transcription
from motionopt.optimize.solve import default_guess

from optim_cases import study_config

pytestmark = [pytest.mark.codegen,
              pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                                 reason="no C compiler")]


@pytest.fixture(scope="module")
def problem():
    return build_problem(study_config("mini_kick"))


def _values(tr, x, p, lg):
    out = {"f,g": [np.array(v) for v in ca.Function("fg", [tr.x, tr.p], [tr.f, tr.g])(x, p)],
           "grad_f": [np.array(v) for v in tr.grad_f_function()(x, p)],
           "jac_g": [np.array(ca.densify(v)) for v in tr.jac_g_function()(x, p)]}
    if tr.hessian != "limited-memory":
        out["hess"] = [np.array(ca.densify(tr.hessian_function()(x, p, 0.9, lg)))]
    return out


@pytest.mark.parametrize("mode", ["exact", "gauss-newton"])
def test_compiled_equals_interpreted(problem, mode, monkeypatch):
    s_con = np.linspace(0, 1, 13)
    sx = Transcription(problem, s_con, hessian=mode, compile=False, cache={})
    compiled = Transcription(problem, s_con, hessian=mode, compile=True, cache={}, threads=2)
    rng = np.random.default_rng(5)
    x = default_guess(problem) + 0.05 * rng.normal(size=problem.layout.n_x)
    x[problem.layout.time_index] = 0.7
    p, lg = [100.0, 1.0], rng.normal(size=sx.g.numel())
    ref, got = _values(sx, x, p, lg), _values(compiled, x, p, lg)
    for name in ref:
        for a, b in zip(ref[name], got[name]):
            assert a.shape == b.shape
            assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(a))), name
    # warm: the same transcription again loads every library, compiles nothing and never builds
    # the large symbolic graphs (the dynamics' Jacobian and curvature)
    for name in ("_jacobian_sx", "_curvature_sx"):
        # functools.wraps keeps inspect.getsource (part of the libraries' keys) unchanged
        @functools.wraps(getattr(Transcription, name))
        def never(*args, **kwargs):
            raise AssertionError("a warm compiled build built a large symbolic graph")

        monkeypatch.setattr(Transcription, name, never)
    again = Transcription(problem, s_con, hessian=mode, compile=True, cache={}, threads=2)
    assert again.timing["libraries_built"] == 0
    for name, b in _values(again, x, p, lg).items():
        assert np.max(np.abs(b[0] - got[name][0])) == 0.0, name
