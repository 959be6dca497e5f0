"""Closed-form leg closure: the IK against Pinocchio's kinematics, its derivatives against the
Pinocchio twin (Newton + Jacobians), and the problem it builds (no closure rows, clear errors)."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from motionopt.dynamics.leg_ik import leg_angles, leg_chain, parent_placement
from motionopt.core.errors import FieldError
from motionopt.physics.numeric import close_legs
from motionopt.problem.build import build_problem
from motionopt.problem.point import PointSymbols, tree_of

DOUBLE = {
    "name": "ik", "robot": "talos",
    "motion": {"duration": 1.0, "contacts": ["right_foot", "left_foot"],
               "initial_posture": "half_sitting", "final_posture": "initial"},
    "discretization": {"degree": 3, "coefficients": 7, "integration_points": 11,
                       "constraint_points": 5},
    "friction": {"enabled": True, "c_r": 100.0},
    "criteria": [{"type": "energy"}],
    "constraints": [{"type": "joint_limits"}, {"type": "speed_limits"}],
}


def _config(**motion):
    cfg = {**DOUBLE, "motion": {**DOUBLE["motion"], **motion}}
    return cfg


def test_leg_angles_reproduce_pinocchio_placements(talos):
    tree = tree_of(talos)
    model, data = talos.model, talos.model.createData()
    rng = np.random.default_rng(3)
    for foot in ("left_foot", "right_foot"):
        fid = talos.contacts[foot].frame_id
        chain = leg_chain(tree, fid)
        assert [talos.model.names[j] for j in chain.joints][3].endswith("_4_joint")
        for _ in range(20):
            q = talos.postures["half_sitting"].copy()
            q[talos.q_index] += rng.normal(0.0, 0.15, talos.n_joints)
            q[:3] = rng.normal(0.0, 0.3, 3)
            q[3:7] = pin.Quaternion(pin.rpy.rpyToMatrix(*rng.normal(0.0, 0.3, 3))).coeffs()
            pin.framesForwardKinematics(model, data, q)
            qj = q[talos.q_index]
            base = (data.oMi[1].rotation.tolist(), data.oMi[1].translation.tolist())
            Rp, pp = parent_placement(tree, chain, base, ca.DM(qj))
            got = np.array(leg_angles(chain, Rp, pp, ca.DM(data.oMf[fid].rotation),
                                      ca.DM(data.oMf[fid].translation))).ravel()
            assert np.max(np.abs(got - qj[list(chain.dofs)])) < 1e-10


def test_leg_chain_names_the_failing_geometry(mini_biped):
    # mini_biped legs have no hip yaw: five joints below the base, the first about x
    with pytest.raises(ValueError, match="hangs below 5 joints"):
        leg_chain(tree_of(mini_biped), mini_biped.contacts["left_foot"].frame_id)


def test_closed_leg_derivatives_match_the_pinocchio_twin(talos):
    problem = build_problem(_config())
    setup = problem.setup
    assert setup.closed_contacts == ("left_foot",)
    pt = PointSymbols(setup)
    f = ca.Function("closed", [pt.z], [pt.q, pt.qd, pt.qdd])
    rng = np.random.default_rng(5)
    n = talos.n_joints
    q0 = problem.initial_q[talos.q_index]
    dofs = list(setup.driven_dofs)
    for _ in range(5):
        q = q0 + rng.normal(0.0, 0.05, n)
        qd, qdd = rng.normal(0.0, 0.5, n), rng.normal(0.0, 2.0, n)
        T = 0.8
        z = np.concatenate([q, qd * T, qdd * T ** 2, np.zeros(6), [T]])
        sq, sqd, sqdd = (np.array(v).ravel() for v in f(z))
        nq, nqd, nqdd = close_legs(talos, setup, q, qd, qdd)
        free = [j for j in range(n) if j not in dofs]
        assert np.allclose(sq[free], q[free]) and np.allclose(sqd[free], qd[free])
        assert np.max(np.abs(sq - nq)) < 1e-10
        assert np.max(np.abs(sqd - nqd)) < 1e-9 * max(1.0, np.abs(nqd).max())
        assert np.max(np.abs(sqdd - nqdd)) < 1e-8 * max(1.0, np.abs(nqdd).max())
        # and the foot really stays: zero placement error, twist and acceleration
        model, data = talos.model, talos.model.createData()
        from motionopt.physics.numeric import support_base_state

        fid_s = talos.contacts["right_foot"].frame_id
        Q, V, A = support_base_state(talos, fid_s, setup.support_placement, nq, nqd, nqdd)
        pin.forwardKinematics(model, data, Q, V, A)
        pin.updateFramePlacements(model, data)
        fid = talos.contacts["left_foot"].frame_id
        M0 = setup.contact_placements["left_foot"]
        assert np.linalg.norm(pin.log6(M0.actInv(data.oMf[fid])).vector) < 1e-10
        assert np.linalg.norm(pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector) < 1e-9
        assert np.linalg.norm(pin.getFrameAcceleration(model, data, fid, pin.LOCAL).vector) < 1e-8


def test_ik_closure_has_no_closure_rows_and_bounds_the_leg(talos):
    from motionopt.optimize.nlp import Transcription

    ik = build_problem(_config())
    eq = build_problem(_config(closure="equality"))
    names_ik = {b.name for b in ik.terms.blocks}
    names_eq = {b.name for b in eq.terms.blocks}
    assert "closure:left_foot" in names_eq and "closure:left_foot" not in names_ik
    assert {"joint_limits:closing_legs", "speed_limits:closing_legs"} <= names_ik
    block = next(b for b in ik.terms.blocks if b.name == "joint_limits:closing_legs")
    knee = block.labels.index("leg_left_4_joint")
    assert block.lb[knee] >= 0.05 > talos.lower[talos.joint_names.index("leg_left_4_joint")]
    # the six leg joints carry no variables
    assert eq.layout.n_x - ik.layout.n_x == 6 * (7 - 6)  # 7 coefficients, 6 tied by rest/final
    tr = Transcription(ik, np.linspace(0, 1, 5), hessian="limited-memory")
    keys = [k for k in tr.row_keys() if k[0].startswith("closure")]
    assert keys == []


def test_closure_errors_name_the_field(talos, mini_biped):
    with pytest.raises(FieldError) as err:
        build_problem(_config(fixed_joints={"leg_left_2_joint": "initial"}))
    assert err.value.path == ("motion", "fixed_joints", "leg_left_2_joint")
    cfg = {**_config(closure="ik"), "robot": "mini_biped"}
    cfg["motion"]["initial_posture"] = "crouch"
    with pytest.raises(FieldError, match="closed-form leg needs 6") as err:
        build_problem(cfg)
    assert err.value.path == ("motion", "closure")
    # auto falls back to equalities where the geometry has no closed form
    cfg["motion"]["closure"] = "auto"
    assert build_problem(cfg).setup.closed_legs == ()


def test_solution_records_the_closed_joints(talos, tmp_path):
    from motionopt.motion.solution import Solution
    from motionopt.optimize.solve import default_guess, solution_from_x

    problem = build_problem(_config())
    sol = solution_from_x(problem, default_guess(problem), np.linspace(0, 1, 5))
    assert sol.closed_joints == tuple(f"leg_left_{k}_joint" for k in range(1, 7))
    back = Solution.load(sol.save(tmp_path / "solution.npz"))
    assert back.closed_joints == sol.closed_joints
    assert np.array_equal(back.coefficients, sol.coefficients)


def test_a_leg_carrying_the_support_cannot_close_a_contact(talos):
    from dataclasses import replace

    # a second contact on the support foot's own leg: its joints place the base, so they cannot
    # also be computed from it
    contacts = dict(talos.contacts, right_heel=replace(talos.contacts["right_foot"], name="right_heel"))
    robot = replace(talos, contacts=contacts)
    cfg = _config(contacts=["right_foot", "right_heel"], closure="ik")
    with pytest.raises(FieldError, match="carry the support 'right_foot'") as err:
        build_problem(cfg, robot=robot)
    assert err.value.path == ("motion", "closure")
