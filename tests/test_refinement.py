"""Adaptive refinement, c_r continuation and the static posture solver on the small biped."""

import numpy as np
import pytest

from motionopt.pipeline import optimize
from motionopt.posture import solve_posture
from motionopt.problem.build import build_problem
from motionopt.verify import verify

from optim_cases import study_config


def test_refinement_adds_points_until_the_dense_check_passes():
    """With 4 constraint points and a voltage limit tight enough to be active, the limit is violated
    between points; refinement inserts the violating dense points and re-solves warm until the
    dense violation is <= 1%."""
    config = study_config("mini_kick", **{"discretization.constraint_points": 4,
                                          "discretization.refinement": {"enabled": False}})
    (voltage,) = [c for c in config["constraints"] if c["type"] == "voltage_limits"]
    voltage["scale"] = 0.35
    problem = build_problem(config)
    out0, ver0, rounds0, s0 = optimize(problem, solver=dict(config["solver"]))
    assert out0.converged and rounds0 == 0
    assert ver0.max_violation > 0.01  # the coarse grid really misses violations
    config["discretization"]["refinement"] = {"enabled": True, "tolerance": 0.01, "max_rounds": 4}
    problem = build_problem(config)
    out, ver, rounds, s_con = optimize(problem, solver=dict(config["solver"]))
    assert out.converged
    assert rounds >= 1 and len(s_con) > 4
    assert ver.max_violation <= 0.01


def test_continuation_on_c_r_ends_on_the_stiff_problem():
    """Solving c_r = 10 first then 100 (warm) converges; the final criterion is that of c_r = 100
    (it matches the dense Pinocchio energy at c_r = 100; at c_r = 10 friction would differ ~5%),
    and the local optimum found is no worse than the direct solve's."""
    config = study_config("mini_kick")
    direct, _, _, _ = optimize(build_problem(config), solver=dict(config["solver"]))
    config["friction"]["continuation"] = [10.0]
    staged, ver, _, _ = optimize(build_problem(config), solver=dict(config["solver"]))
    assert direct.converged and staged.converged
    assert staged.criterion == pytest.approx(ver.energy["energy_signed"], rel=5e-3)
    assert staged.criterion <= direct.criterion * 1.01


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
