"""Transitions in the stance's support phase: rest snapping, holding a foot by leg closure, the
contact-feasible wrench distribution. Checked against independent Pinocchio evaluations."""

import numpy as np
import pinocchio as pin
import pytest

from motionopt.model import load_robot
from motionopt.post import KinematicLimits, transition
from motionopt.post.physics import (WrenchSplit, chain_dofs, contact_placements, full_state,
                                    hold_contacts, on_ground)


@pytest.fixture(scope="module")
def biped():
    return load_robot("mini_biped")


def stance(biped):
    """Crouch (both feet flat) with the left foot as support, placed where the crouch puts it."""
    q0 = biped.postures["crouch"][biped.q_index].copy()
    data = biped.new_data()
    pin.framesForwardKinematics(biped.model, data, biped.configuration(q0))
    P = data.oMf[biped.contacts["left_foot"].frame_id].copy()
    return q0, P


def test_rest_target_with_solver_noise_stays_straight(biped):
    q0, _ = stance(biped)
    q1 = q0.copy()
    j = biped.joint_index
    q1[j("shoulder_pitch")] -= 0.8
    q1[j("torso_tilt")] += 0.2
    lim = KinematicLimits.for_transitions(biped)
    noisy = {"q": q1, "qd": np.full(biped.n_joints, 1e-15), "qdd": np.full(biped.n_joints, -1e-13)}
    tr = transition(biped, q0, noisy, lim, rate=200)
    assert tr["status"] == "ok"
    # straight line in joint space, measured independently of the report's own number
    d = q1 - q0
    lam = ((tr["q"] - q0) @ d) / (d @ d)
    assert np.max(np.abs(tr["q"] - q0 - lam[:, None] * d)) < 1e-9
    assert tr["straightness"] < 1e-9
    assert np.all(noisy["qd"] == 1e-15)  # the caller's arrays are not modified


def test_held_foot_stays_put_with_zero_twist_and_acceleration(biped):
    q0, P = stance(biped)
    j = biped.joint_index
    q1 = q0.copy()
    q1[j("left_knee")] += 0.3        # the support leg moves the pelvis: the right foot must follow
    q1[j("left_hip_pitch")] -= 0.15
    tr = transition(biped, q0, q1, KinematicLimits.for_transitions(biped), rate=200)
    target = contact_placements(biped, "left_foot", P, q0)["right_foot"]
    q, qd, qdd, info = hold_contacts(biped, "left_foot", P, {"right_foot": target}, tr["q"], tr["qd"],
                                     tr["qdd"])
    assert info["right_foot"]["max_change"] > 1e-3  # the straight line alone would move the foot
    dofs = chain_dofs(biped, "right_foot", "left_foot")
    assert [biped.joint_names[k] for k in dofs] == info["right_foot"]["joints"]
    model = biped.model
    data = model.createData()
    fid = biped.contacts["right_foot"].frame_id
    for k in range(0, len(q), 7):
        qf, vf, af = full_state(biped, "left_foot", P, q[k], qd[k], qdd[k])
        pin.forwardKinematics(model, data, qf, vf, af)
        pin.updateFramePlacements(model, data)
        assert np.allclose(data.oMf[fid].homogeneous, target.homogeneous, atol=1e-9)
        assert np.allclose(pin.getFrameVelocity(model, data, fid, pin.LOCAL).vector, 0, atol=1e-9)
        acc = pin.getFrameClassicalAcceleration(model, data, fid, pin.LOCAL).vector
        assert np.allclose(acc, 0, atol=1e-7)
    # other joints untouched
    rest = [k for k in range(biped.n_joints) if k not in dofs]
    assert np.array_equal(q[:, rest], tr["q"][:, rest])


def test_feasible_share_balances_the_base_and_respects_the_soles(biped):
    q0, P = stance(biped)
    split = WrenchSplit(biped, "left_foot", ("right_foot",))
    qf, vf, af = full_state(biped, "left_foot", P, q0, np.zeros(biped.n_joints), np.zeros(biped.n_joints))
    W = split.base_rows(qf, vf, af)
    M_left = contact_placements(biped, "left_foot", P, q0)
    assert on_ground(M_left["left_foot"], M_left["right_foot"])[0]
    # Base wrench of a robot pushed sideways towards its support foot: its total ZMP sits above
    # the left sole's outer half, so the least-squares split (even forces, small moments) puts the
    # right foot's CoP outside while a share loading the left foot more exists.
    data = biped.new_data()
    com = pin.centerOfMass(biped.model, data, qf)
    mg = pin.computeTotalMass(biped.model) * 9.81
    y_left = M_left["left_foot"].translation[1]
    shift = (y_left - com[1]) + 0.6 * biped.contacts["left_foot"].sole.y_pos * np.sign(y_left - com[1])
    extra = np.zeros(6)
    extra[3] = -mg * shift  # moment about world x at the base: what moving the CoM by `shift` needs
    W2 = W + data.oMi[1].toActionMatrix().T @ extra  # that world moment in the base frame
    ls = split.share(qf, W2)
    G = split.contact_rows()
    assert np.min(G @ np.r_[ls["left_foot"], ls["right_foot"]]) < 0  # the LS split violates
    w, ok = split.feasible_share(qf, W2)
    assert ok
    x = np.r_[w["left_foot"], w["right_foot"]]
    assert np.all(G @ x >= -1e-6 * mg)
    # independent equilibrium: the contact wrenches' base rows (frame Jacobians transposed) are W2
    pin.computeJointJacobians(biped.model, data, qf)
    pin.framesForwardKinematics(biped.model, data, qf)
    total = sum(pin.getFrameJacobian(biped.model, data, biped.contacts[c].frame_id, pin.LOCAL)[:, :6].T @ w[c]
                for c in w)
    assert np.allclose(total, W2, atol=1e-6 * mg)


def test_feasible_share_reports_a_pulling_base_wrench(biped):
    q0, P = stance(biped)
    split = WrenchSplit(biped, "left_foot", ("right_foot",))
    qf, vf, af = full_state(biped, "left_foot", P, q0, np.zeros(biped.n_joints), np.zeros(biped.n_joints))
    W = -split.base_rows(qf, vf, af)  # the ground would have to pull the robot down
    w, ok = split.feasible_share(qf, W)
    assert not ok


def test_held_leg_that_ends_stretched_follows_its_positions(talos):
    """The friction-off Talos kick starts with the kick knee stretched at its limit 0 and the foot
    flat: the transition from half-sitting holds that foot while ruckig moves the rest. Near the
    stretched knee, the held leg's velocities must be the derivative of its positions (central
    differences, an independent reference) and the transition's torques stay within the robot's
    limits. Before hold_contacts started Newton from the previous sample, the second-to-last sample
    stopped on the singularity: knee speed 2.4 rad/s against 0.07 from the positions, knee
    acceleration 1.5e7 rad/s^2, torque ratio 18937.9 on leg_right_5_joint."""
    import json
    from pathlib import Path

    from motionopt.post.limits import check_limits, summary
    from motionopt.post.options import PostOptions
    from motionopt.post.retime import reference_from_states

    start = json.loads((Path(__file__).parent / "data" / "talos_kick_nofriction_start.json").read_text())
    assert start["joint_names"] == list(talos.joint_names)
    q0 = np.array(start["q"])
    data = talos.new_data()
    pin.framesForwardKinematics(talos.model, data, talos.configuration(q0, base=np.array(start["base_pose"])))
    support = data.oMf[talos.contacts["right_foot"].frame_id].copy()
    target = data.oMf[talos.contacts["left_foot"].frame_id].copy()
    knee = talos.joint_index("leg_left_4_joint")
    assert q0[knee] < 1e-6  # stretched, at its lower limit
    opt = PostOptions.coerce({})
    lim = KinematicLimits.from_robot(talos, velocity_fraction=opt.transition_velocity_fraction,
                                     accel_time=opt.transition_accel_time, jerk_time=opt.transition_jerk_time)
    rest = talos.postures["half_sitting"][talos.q_index]
    tr = transition(talos, rest, {"q": q0, "qd": np.array(start["qd"]), "qdd": np.array(start["qdd"])},
                    lim, rate=200)
    assert tr["status"] == "ok"
    q, qd, qdd, info = hold_contacts(talos, "right_foot", support, {"left_foot": target},
                                     tr["q"], tr["qd"], tr["qdd"])
    assert info["left_foot"]["residual"] < 1e-9
    leg = [talos.joint_index(j) for j in info["left_foot"]["joints"]]
    t = tr["t"]
    fd = (q[2:, leg] - q[:-2, leg]) / (t[2:] - t[:-2])[:, None]
    # the velocity changes by at most ~0.07 rad/s between samples near the end: 0.05 rad/s of slack
    assert np.max(np.abs(qd[1:-1, leg] - fd)) < 0.05
    assert np.max(np.abs(qdd[:, leg])) < 100.0  # rad/s^2; the singular closure gave 1.5e7
    end = slice(len(t) - 40, None)  # the physics of the last 0.2 s, where the leg stretches
    ref = reference_from_states(talos, t[end], q[end], qd[end], qdd[end], support="right_foot",
                                placement=support, others=("left_foot",), friction=False, c_r=100.0,
                                distribution="feasible")
    worst = summary(check_limits(ref, talos))["worst"]
    assert worst["torque"] < 1.0 and worst["voltage"] < 1.0
