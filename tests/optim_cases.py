"""Small study configurations for the optimizer tests (resolved dicts, as the study layer gives)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from motionopt.study.loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def study_config(name: str, **overrides) -> dict:
    """Resolved config of the first point of studies/<name>.yaml, with dotted-path overrides."""
    config = copy.deepcopy(dict(load_study(STUDIES / f"{name}.yaml").points[0].resolved()))
    config = _thaw(config)
    for dotted, value in overrides.items():
        target = config
        keys = dotted.split(".")
        for k in keys[:-1]:
            target = target[k]
        target[keys[-1]] = value
    return config


def _thaw(value):
    if isinstance(value, dict):
        return {k: _thaw(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_thaw(v) for v in value]
    return value


def hessians(tr, x, p, lam_f, lam_g):
    """(own, reference) dense upper triangles of the Lagrangian Hessian of a Transcription: its
    own hess_lag Function and casadi's AD Hessian of lam_f f + lam_g . g."""
    import casadi as ca

    lf, lg = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", tr.g.numel())
    lag = lf * tr.f + ca.dot(lg, tr.g)
    ref = ca.Function("ref", [tr.x, tr.p, lf, lg], [ca.triu(ca.hessian(lag, tr.x)[0])])
    own = tr.hessian_function()(x, p, lam_f, lam_g)
    return np.array(ca.densify(own)), np.array(ca.densify(ref(x, p, lam_f, lam_g)))


def rotor_config(D=1.0, T=0.5, n_coef=9, n_int=201) -> dict:
    """Rest-to-rest rotation of a pure inertia in fixed time with the Joule criterion only."""
    return {
        "name": "rotor_closed_form", "robot": "rotor",
        "motion": {"duration": T, "free_time": False, "contacts": [],
                   "initial_posture": {"joints": {"spin": 0.0}},
                   "final_posture": {"joints": {"spin": D}},
                   "rest_start": True, "rest_end": True, "rest_order": 1},
        "discretization": {"degree": 3, "coefficients": n_coef, "integration_points": n_int,
                           "constraint_points": 5, "convex_hull_limits": True,
                           "refinement": {"enabled": False}},
        "friction": {"enabled": False, "c_r": 100.0},
        "criteria": [{"type": "energy", "power": "signed"}],
        "constraints": [{"type": "joint_limits"}, {"type": "speed_limits"}],
        "solver": {"hessian": "exact", "compile": False, "tol": 1e-10, "max_iter": 100},
    }


def rest_to_rest_cubic(D, T, n):
    """(t, q, qd, qdd) of the cubic q = D (3 tau^2 - 2 tau^3), tau = t / T: rest to rest over D in
    T, peak acceleration 6 D / T^2, as (n, 1) arrays (one joint)."""
    t = np.linspace(0.0, T, n)
    tau = t / T
    q = D * (3 * tau ** 2 - 2 * tau ** 3)
    v = D * 6 * (tau - tau ** 2) / T
    a = D * (6 - 12 * tau) / T ** 2
    return t, q[:, None], v[:, None], a[:, None]


def perturbed_guess(problem, seed: int, T: float = 0.7):
    """(x, p): the default guess plus seeded noise (0.05), final time T, c_r 100 with friction:
    a generic point to compare derivatives at."""
    from motionopt.optimize.solve import default_guess

    rng = np.random.default_rng(seed)
    x = default_guess(problem) + 0.05 * rng.normal(size=problem.layout.n_x)
    x[problem.layout.time_index] = T
    return x, [100.0, 1.0]


def assert_first_derivatives_match_ad(tr, x, p):
    """The transcription's objective, gradient, constraints and Jacobian at (x, p) against
    casadi's AD of its own expressions: the same values in another order, equal to rounding."""
    import casadi as ca
    import pytest

    ref = ca.Function("ref", [tr.x, tr.p], [tr.f, ca.gradient(tr.f, tr.x), tr.g, ca.jacobian(tr.g, tr.x)])
    f0, grad0, g0, J0 = (np.array(v) for v in ref(x, p))
    f1, grad1 = (np.array(v) for v in tr.grad_f_function()(x, p))
    g1, J1 = (np.array(v) for v in tr.jac_g_function()(x, p))
    assert f1 == pytest.approx(f0, rel=1e-13)
    assert np.max(np.abs(grad1 - grad0)) <= 1e-12 * np.max(np.abs(grad0))
    assert np.max(np.abs(g1 - g0)) <= 1e-12 * max(1.0, np.max(np.abs(g0)))
    assert np.max(np.abs(J1 - J0)) <= 1e-12 * np.max(np.abs(J0))


def bent_lift_problem():
    """The lift's problem (its rigid box held by both hands) from half-sitting with both elbows
    bent to -1.3 rad, joint limits only: the grasp closure without a posture solve (at
    half-sitting the hanging arms are 1 cm short of straight, so most hand displacements are
    out of reach)."""
    from motionopt.problem.build import build_problem

    config = study_config("lift")
    config["constraints"] = [{"type": "joint_limits", "name": "joint_limits"}]
    bent = {"from": "half_sitting", "joints": {"arm_left_4_joint": -1.3, "arm_right_4_joint": -1.3}}
    config["motion"].update(initial_posture=bent, final_posture="initial")
    return build_problem(config)
