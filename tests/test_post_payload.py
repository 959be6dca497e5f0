"""Contact-feasible wrench share of retimed references, and the payload of the transitions.

mini_biped (free-flyer, left foot support, right foot the second contact), double-support motions.
The references are independent: Pinocchio's RNEA, frame Jacobians and centre of mass, and closed-form
statics (a static CoM outside every sole has no contact-feasible wrench share)."""

import numpy as np
import pinocchio as pin
import pytest

from motionopt.physics import numeric
from motionopt.core.errors import UserError
from motionopt.model import load_robot
from motionopt.post import check_limits, post_process, retime
from motionopt.post.physics import full_state, support_placement
from motionopt.post.options import _payload_option
from motionopt.post.retime import reference_from_states
from test_post_biped import joint_motion

TOL = 1e-3  # the post stage's default ratio tolerance


@pytest.fixture(scope="module")
def biped():
    return load_robot("mini_biped")


def sole_frames(robot, reference, k):
    data = robot.new_data()
    P = support_placement(robot, reference, 0, "left_foot")
    qf, _, _ = full_state(robot, "left_foot", P, reference.q[k], reference.qd[k], reference.qdd[k])
    pin.framesForwardKinematics(robot.model, data, qf)
    return {c: data.oMf[robot.contacts[c].frame_id].copy() for c in robot.contacts}


@pytest.fixture(scope="module")
def edge(biped):
    return edge_reference(biped)


def edge_reference(biped):
    """Double-support reference whose right-foot CoP is at 0.999 of its sole's x range, on the
    side where the least-squares share of the half-speed change pushes it, wherever the left sole
    has room for the other half of the internal moment couple that puts it there (+m on the right
    foot, -m on the left, same world axis: the base wrench does not change)."""
    t, q, v, a, P = joint_motion(biped, 0.8, double=True)
    meta = {"support": "left_foot", "others": ["right_foot"]}
    ls = reference_from_states(biped, t, q, v, a, support="left_foot", placement=P,
                               others=("right_foot",), friction=False, meta=meta)
    half = retime(ls, biped, factor=0.5, distribution="least_squares", check=False)
    assert half.meta["retime"]["factor"] == pytest.approx(0.5)
    sole = biped.contacts["right_foot"].sole
    right = ls.wrenches["right_foot"].copy()
    M = sole_frames(biped, ls, 0)
    R_rl = M["left_foot"].rotation.T @ M["right_foot"].rotation  # right-foot axes in the left frame
    left_extra = np.zeros((len(t), 6))
    left_sole, left = biped.contacts["left_foot"].sole, ls.wrenches["left_foot"]
    edited = 0
    for k in range(len(t)):
        dmy = half.wrenches["right_foot"][2 * k, 4] - right[k, 4]  # same path point at half speed
        fx, fz = right[k, 0], right[k, 2]
        px = 0.999 * (sole.x_pos if dmy < 0 else -sole.x_neg)  # px = -(my + z fx) / fz
        couple = np.array([0.0, -px * fz - sole.z_surf * fx - right[k, 4], 0.0])
        extra = -R_rl @ couple
        px_left = -(left[k, 4] + extra[1] + left_sole.z_surf * left[k, 0]) / left[k, 2]
        if not -0.95 * left_sole.x_neg <= px_left <= 0.95 * left_sole.x_pos:
            continue  # the left foot has no room for the couple's other half here
        right[k, 4] += couple[1]
        left_extra[k, 3:] = extra
        edited += 1
    assert edited > 0
    ref = numeric.reference_from_joint_motion(biped, t, q, v, a, support="left_foot", support_placement=P,
                                              other_wrenches={"right_foot": right}, friction=False, meta=meta)
    # the couple is internal: the support wrench changes by exactly its other half
    assert np.allclose(ref.wrenches["left_foot"] - ls.wrenches["left_foot"], left_extra, atol=1e-8)
    return ref


def test_retime_least_squares_share_leaves_the_sole_feasible_share_passes(biped, edge):
    assert check_limits(edge, biped)["ok"]  # the reference itself is inside every sole
    plain = retime(edge, biped, factor=0.5, distribution="least_squares", check=False)
    lim = check_limits(plain, biped)
    assert lim["contacts"]["right_foot"]["cop_x"]["worst_ratio"] > 1 + TOL  # LS share leaves the sole
    r = retime(edge, biped, factor=0.5, check=False)
    assert r.meta["retime"]["no_feasible_distribution"]["infeasible_samples"] == 0
    assert check_limits(r, biped)["ok"]
    # Independent equilibrium: Pinocchio RNEA of the full state = sum of J_c^T f_c (both feet), the
    # joint rows giving the torques (friction off).
    model, data = biped.model, biped.model.createData()
    P = support_placement(biped, r, 0, "left_foot")
    moved = 0.0
    for k in range(0, len(r.t), 9):
        qf, vf, af = full_state(biped, "left_foot", P, r.q[k], r.qd[k], r.qdd[k])
        rnea = pin.rnea(model, data, qf, vf, af)
        pin.computeJointJacobians(model, data, qf)
        pin.framesForwardKinematics(model, data, qf)
        gen = sum(pin.getFrameJacobian(model, data, biped.contacts[c].frame_id, pin.LOCAL).T @ r.wrenches[c][k]
                  for c in ("left_foot", "right_foot"))
        scale = np.abs(rnea[:6]).max()
        assert np.allclose(rnea[:6], gen[:6], atol=1e-7 * scale)
        assert np.allclose(r.tau[k], (rnea - gen)[biped.v_index], atol=1e-7 * scale)
        moved = max(moved, np.abs(r.wrenches["right_foot"][k] - plain.wrenches["right_foot"][k]).max())
    assert moved > 1e-3  # the feasible share really differs from the least-squares one somewhere
    # the post stage judges the half-speed replay with that share
    report = post_process(edge, biped, {"toppra": False, "transitions": False})
    assert report["verdict"]["retime_0.5"] is True
    assert report["retime"][0]["no_feasible_distribution"]["infeasible_samples"] == 0


def test_retime_at_factor_one_keeps_a_feasible_reference(biped, edge):
    r = retime(edge, biped, factor=1.0, check=False)
    assert r.meta["retime"]["no_feasible_distribution"]["infeasible_samples"] == 0
    for c in ("left_foot", "right_foot"):
        assert np.allclose(r.wrenches[c], edge.wrenches[c], atol=1e-6 * np.abs(edge.wrenches[c]).max())


def test_retime_reports_samples_without_a_feasible_share(biped, edge):
    # Every sole shrunk to 1 mm around its origin while the reference's CoPs sit 0.1 m off it: no
    # share can put the total ZMP back inside, at every sample.
    from dataclasses import replace

    tiny = replace(biped, contacts={c: replace(ct, sole=replace(ct.sole, x_neg=1e-3, x_pos=1e-3))
                                    for c, ct in biped.contacts.items()})
    report = post_process(edge, tiny, {"toppra": False, "transitions": False})
    dist = report["retime"][0]["no_feasible_distribution"]
    assert dist["infeasible_samples"] > 0 and report["verdict"]["retime_0.5"] is False
    entries = [f for f in report["failures"] if f["quantity"] == "no feasible wrench share"]
    assert entries and entries[0]["verdict"] == "retime_0.5" and entries[0]["time"] == dist["infeasible_times"][0]


def heavy_robot(biped, q0, x_target=0.13, mass=10.0):
    """biped with `mass` at the hand placed so that the static CoM at q0 lies at x_target in the
    support foot's frame (its sole spans x in [-0.06, 0.10]): closed form, M x_m = (m + M) x - m x_c."""
    data = biped.new_data()
    q = biped.configuration(q0)
    pin.framesForwardKinematics(biped.model, data, q)
    foot = data.oMf[biped.contacts["left_foot"].frame_id]
    com = foot.actInv(pin.centerOfMass(biped.model, data, q))
    m = pin.computeTotalMass(biped.model)
    p = com.copy()
    p[0] = ((m + mass) * x_target - m * com[0]) / mass
    hand = data.oMf[biped.model.getFrameId("hand")]
    offset = hand.actInv(foot.act(p))
    heavy = numeric.with_extra_masses(biped, [("hand", mass, offset)])
    hd = heavy.new_data()
    c = foot.actInv(pin.centerOfMass(heavy.model, hd, heavy.configuration(q0)))
    assert c[0] == pytest.approx(x_target, abs=1e-9)  # independent: Pinocchio's CoM of the new model
    return heavy


@pytest.fixture(scope="module")
def loaded(biped):
    """(heavy robot, its double-support reference): the rest posture crouch has the static CoM
    3 cm in front of both soles with the payload, inside them without."""
    rest = biped.postures["crouch"][biped.q_index]
    heavy = heavy_robot(biped, rest)
    t, q, v, a, P = joint_motion(heavy, 0.8, double=True)
    ref = reference_from_states(heavy, t, q, v, a, support="left_foot", placement=P, others=("right_foot",),
                                meta={"support": "left_foot", "others": ["right_foot"]})
    return heavy, ref


def transitions(ref, robot, unloaded, payload=None):
    opt = {"toppra": False, "retime_factors": [], "rest_posture": "crouch"}
    if payload is not None:
        opt["transition_payload"] = payload
    report = post_process(ref, robot, opt, robot_without_payload=unloaded)
    tr = report["transitions"]
    return report, {k: tr[k]["ok"] for k in ("to_start", "from_end")}, tr


def test_transition_fails_with_the_payload_and_passes_without(biped, loaded):
    heavy, ref = loaded
    # the same transitions on the payload-free robot pass: the failure is the payload's
    _, base, _ = transitions(ref, biped, None)
    assert base == {"to_start": True, "from_end": True}
    # heavy robot, no payload-free robot given: both carry the payload and fail at the rest posture
    report, ok, tr = transitions(ref, heavy, None)
    assert ok == {"to_start": False, "from_end": False}
    assert all(tr[k]["payload"]["carried"] for k in ok)
    assert tr["to_start"]["physics"]["no_feasible_distribution"]["infeasible_samples"] > 0
    assert any(f["verdict"] == "transition_to_start" and f["quantity"] == "no feasible wrench share"
               for f in report["failures"])
    # default option: walks up empty-handed (to_start without), returns holding it (from_end with)
    _, ok, tr = transitions(ref, heavy, biped)
    assert ok == {"to_start": True, "from_end": False}
    assert (tr["to_start"]["payload"]["carried"], tr["from_end"]["payload"]["carried"]) == (False, True)
    # the option selects which transition carries it
    assert transitions(ref, heavy, biped, {"to_start": True, "from_end": False})[1] == \
        {"to_start": False, "from_end": True}
    assert transitions(ref, heavy, biped, False)[1] == {"to_start": True, "from_end": True}
    assert transitions(ref, heavy, biped, True)[1] == {"to_start": False, "from_end": False}


def test_transition_without_payload_matches_the_payload_free_robot(biped, loaded):
    heavy, ref = loaded
    _, _, tr = transitions(ref, heavy, biped, {"to_start": False})
    _, _, plain = transitions(ref, biped, None)
    assert tr["to_start"]["physics"]["worst"] == pytest.approx(plain["to_start"]["physics"]["worst"], rel=1e-9)


@pytest.mark.parametrize("value, message", [
    ("yes", r"post\.transition_payload: expected \{to_start"),
    ([True, False], r"post\.transition_payload: expected"),
    ({"to_strat": False}, r"post\.transition_payload: unknown key 'to_strat' \(did you mean 'to_start'\?\)"),
    ({"from_end": "no"}, r"post\.transition_payload\.from_end: from_end must be true or false"),
    ({"to_start": 1}, r"post\.transition_payload\.to_start: to_start must be true or false"),
])
def test_bad_transition_payload_is_a_one_line_error(biped, edge, value, message):
    with pytest.raises(UserError, match=message) as info:
        post_process(edge, biped, {"transition_payload": value, "toppra": False})
    assert "\n" not in str(info.value)


def test_payload_option_defaults():
    assert _payload_option(None) == {"to_start": False, "from_end": True}
    assert _payload_option({"from_end": False}) == {"to_start": False, "from_end": False}


def test_payload_free_robot_must_be_the_same_robot(biped, edge):
    from dataclasses import replace

    wrong = replace(biped, contacts={"left_foot": biped.contacts["left_foot"]})
    with pytest.raises(UserError, match=r"post\.robot_without_payload: .*joints and contacts") as info:
        post_process(edge, biped, {"toppra": False}, robot_without_payload=wrong)
    assert "\n" not in str(info.value)
