"""The per-point Functions built without casadi's common-subexpression elimination (the separate
blocks' derivatives, the local Hessian assembly: `optimize.nlp.functions.SX_OPTIONS`) evaluate to
the same bits as the same graphs with it: leaving it out costs the symbolic build nothing and
changes no result (interpreted SX, mini_biped with a separate kinematic block)."""

import dataclasses

import casadi as ca
import numpy as np
import pytest

from motionopt.optimize.nlp import Transcription
from motionopt.problem.build import build_problem
from motionopt.problem.terms import Block
from optim_cases import study_config

WITHOUT_CSE = ("_jac", "_hess", "mo_hess_local_h", "mo_hess_local_m")


def _hand_rows(pt):
    fid = pt.robot.model.getFrameId("forearm")
    p = pt.frame_placement(fid)[1]
    return ca.vertcat(ca.sumsqr(p - ca.DM([0.1, -0.2, 0.5])), pt.q[0] * pt.q[-1])


@pytest.fixture(scope="module")
def functions():
    base = build_problem(study_config("mini_kick"))
    extra = Block(name="hand_sep", family="test", expr=_hand_rows, lb=np.array([-np.inf, -1.0]),
                  ub=np.array([1.0, 1.0]), limit=np.ones(2), labels=("dist", "prod"),
                  separate=True, key="hand_sep:sx-options")
    problem = dataclasses.replace(base, terms=dataclasses.replace(
        base.terms, blocks=list(base.terms.blocks) + [extra]))
    tr = Transcription(problem, np.linspace(0, 1, 7), hessian="exact", cache={})
    tr.solver_functions(hessian=True)
    found = []

    def walk(value):
        if isinstance(value, ca.Function):
            found.append(value)
        elif isinstance(value, (list, tuple)):
            for v in value:
                walk(v)
        elif isinstance(value, dict):
            for v in value.values():
                walk(v)

    walk(tr.cache)
    return [f for f in found if f.is_a("SXFunction") and not f.name().startswith("jac_")
            and f.name().endswith(WITHOUT_CSE)]


def test_functions_without_cse_evaluate_to_the_same_bits_as_with_it(functions):
    names = {f.name() for f in functions}
    assert any(n.startswith("mo_sep_") for n in names) and any(n.startswith("mo_hess_local") for n in names)
    rng = np.random.default_rng(7)
    shorter = []  # Functions whose cse'd rebuild is smaller: proof that they were built without it
    for f in functions:
        symbols = f.sx_in()
        with_cse = ca.Function(f.name() + "_cse", symbols, f.call(symbols), {"cse": True})
        assert with_cse.n_instructions() <= f.n_instructions()
        if with_cse.n_instructions() < f.n_instructions():
            shorter.append(f.name())
        for _ in range(3):
            args = [ca.DM(f.sparsity_in(i), 0.3 * rng.standard_normal(f.sparsity_in(i).nnz()))
                    for i in range(f.n_in())]
            for a, b in zip(f.call(args), with_cse.call(args)):
                assert np.array_equal(np.array(a.nonzeros()), np.array(b.nonzeros()), equal_nan=True), f.name()
    assert shorter, "every Function equals its cse'd rebuild: were they built with cse?"
