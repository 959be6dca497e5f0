"""Adaptive refinement, c_r continuation and the static posture solver on the small biped."""

import io
import re

import numpy as np
import pytest

from motionopt.optimize.strategy import optimize
from motionopt.optimize.posture import solve_posture
from motionopt.problem.build import build_problem
from motionopt.verify.verify import verify

from optim_cases import study_config


def _without_geometry(config):
    """Switch off the default geometry families of issue 11 (in place)."""
    for c in config["constraints"]:
        if c["type"] in ("self_collision", "ground_clearance", "rest_contacts"):
            c["enabled"] = False


def test_refinement_adds_points_until_the_dense_check_passes():
    """With 4 constraint points and a voltage limit tight enough to be active, the limit is violated
    between points; refinement adds the violating dense points to the voltage limit only (the
    constraint grid and the other terms keep their points) and re-solves warm until the dense
    violation is <= 1%."""
    config = study_config("mini_kick", **{"discretization.constraint_points": 4,
                                          "discretization.refinement": {"enabled": True,
                                                                        "tolerance": 0.01,
                                                                        "max_rounds": 4}})
    _without_geometry(config)  # the voltage limit alone is refined (clearance: test_geometry_families)
    (voltage,) = [c for c in config["constraints"] if c["type"] == "voltage_limits"]
    voltage["scale"] = 0.35
    problem = build_problem(config)
    log = io.StringIO()
    result = optimize(problem, solver=dict(config["solver"]), progress=log)
    out, ver, rounds, s_con = result.outcome, result.verification, result.rounds, result.s_con
    checks = re.findall(r"^dense check: worst violation (\S+) \((.*)\)$", log.getvalue(), re.M)
    # the coarse grid really misses violations, of the voltage limit only
    first = {name: float(v) for name, v in (item.rsplit(" ", 1) for item in checks[0][1].split(", "))}
    assert float(checks[0][0]) > 0.01
    assert {name for name, v in first.items() if v > 0.01} == {"voltage_limits"}
    assert out.converged
    assert ver.max_violation <= 0.01
    assert rounds >= 1 and len(checks) == rounds + 1
    assert np.array_equal(s_con, np.linspace(0, 1, 4))  # every term keeps the base grid
    refinement_points = {k: len(v) for k, v in out.extra_points.items()}
    assert refinement_points.keys() == {"voltage_limits"}
    assert refinement_points["voltage_limits"] == sum(
        int(n) for n in re.findall(r"^refinement: round \d+: voltage_limits \+(\d+) points \(",
                                   log.getvalue(), re.M))
    assert not set(np.round(out.extra_points["voltage_limits"], 9)) & set(np.round(s_con, 9))
    # the added points are points of the dense check (multiples of 1 / (10 (4 - 1)))
    k = out.extra_points["voltage_limits"] * 30
    assert np.allclose(k, np.round(k), atol=1e-6)


def test_continuation_on_c_r_ends_on_the_stiff_problem():
    """Solving c_r = 10 first then 100 (warm) converges; the final criterion is that of c_r = 100
    (it matches the dense Pinocchio energy at c_r = 100; at c_r = 10 friction would differ ~5%),
    and the local optimum found is no worse than the direct solve's."""
    config = study_config("mini_kick")
    # the kick as the paper states it: with the geometry families the soft stage ends in another
    # local optimum (8.0 J against 7.64 J direct, measured), which this comparison is not about
    _without_geometry(config)
    direct = optimize(build_problem(config), solver=dict(config["solver"])).outcome
    config["friction"]["continuation"] = [10.0]
    result = optimize(build_problem(config), solver=dict(config["solver"]))
    staged, ver = result.outcome, result.verification
    assert direct.converged and staged.converged
    assert staged.criterion == pytest.approx(ver.energy["energy_signed"], rel=5e-3)
    assert staged.criterion <= direct.criterion * 1.01


def test_continuation_stages_start_from_the_previous_stage(monkeypatch):
    """Every stage after the first, and the final solve at c_r, is warm: it receives the previous
    stage's outcome (x and multipliers), and its c_r is the next value of the schedule. A warm
    final solve that fails is solved again from the stage's x alone (whether it fails depends on
    round-off: with one-thread BLAS, as the CLI runs, this one does), and that solve counts too."""
    import motionopt.optimize.solve as solve_module

    calls = []
    real = solve_module.solve

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        calls.append((kwargs.get("c_r"), kwargs.get("warm"), out, out.iterations))
        return out

    monkeypatch.setattr(solve_module, "solve", spy)
    config = study_config("mini_kick", **{"discretization.refinement": {"enabled": False}})
    config["friction"]["continuation"] = [3.0, 10.0]
    out = optimize(build_problem(config), solver=dict(config["solver"])).outcome
    assert [c[0] for c in calls][:3] == [3.0, 10.0, None] and len(calls) in (3, 4)
    assert calls[0][1] is None
    assert calls[1][1] is calls[0][2] and calls[2][1] is calls[1][2]
    if len(calls) == 4:  # the warm final solve failed: again from the stage's x, not warm
        assert not calls[2][2].converged and calls[3][0] is None and calls[3][1] is None
    assert calls[0][2].converged and calls[1][2].converged and calls[-1][2].converged
    assert out.iterations == sum(c[3] for c in calls)  # the summary counts every stage
    assert out.timing["solve_iterations"] == [c[3] for c in calls]


def test_static_posture_is_stable_and_meets_its_target():
    config = study_config("mini_kick")
    config["motion"]["contacts"] = ["right_foot", "left_foot"]
    config["postures"] = {"reach": {"from": "crouch", "contacts": None, "fixed_joints": {},
                                    "torque_scale": 0.8,
                                    "targets": [{"frame": "hand", "position": [0.25, 0.0, 0.55],
                                                 "axes": "xz", "orientation": None}]}}
    spec, summary = solve_posture(config, "reach")
    assert summary["status"] == "converged"
    assert summary["max_constraint_violation_dense"] <= 1e-6
    # the solved posture, used as a fixed initial posture, puts the hand on the target at rest
    config["motion"].update({"initial_posture": spec, "free_initial": False, "final_posture": "initial"})
    config["constraints"] = [c for c in config["constraints"] if c["type"] in
                             ("joint_limits", "contact_stability", "torque_limits")]
    problem = build_problem(config)
    import pinocchio as pin

    data = problem.robot.model.createData()
    pin.framesForwardKinematics(problem.robot.model, data, problem.initial_q)
    hand = data.oMf[problem.robot.frame_id("hand")].translation
    assert hand[[0, 2]] == pytest.approx([0.25, 0.55], abs=1e-6)
    static = {"joint_limits", "contact_stability"}
    assert static <= set(summary["violations_dense"])
