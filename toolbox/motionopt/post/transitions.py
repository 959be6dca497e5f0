"""The ruckig transitions from the rest posture to the motion's start and from its end back to rest.

`transitions_report` plans both with ruckig, holds the feet that stay on the ground
(`stance.transition_stance`, `physics.hold_contacts`) and a carried object's second hands
(`grasps.hold_grasps`), recomputes each transition's physics with Pinocchio on the robot with or
without the study's payload (`transition_payload`), and checks the jerk of the whole command
sequence rest + transition + motion + transition + rest. It fills the `transition_*` and
`sequence_jerk` verdicts of the stage.
"""

from __future__ import annotations

import numpy as np

from .limits import check_limits, summary
from .physics import support_placement
from .ruckig_checks import KinematicLimits, chain, check_jerk, transition, transition_check
from .stance import transition_stance

# what a transition entry keeps of ruckig's result: the samples are not reported
_SAMPLE_KEYS = ("t", "q", "qd", "qdd", "jerk", "_held_joints")


def transitions_report(reference, robot, opt, setup, jerk_limits, advisory, verdict,
                       robot_without_payload=None) -> dict:
    """The report's "transitions" section; adds the transition verdicts to `verdict`.

    `opt`: resolved PostOptions; `setup`: the stage's contact setup (support, others, friction,
    c_r, dt); `jerk_limits`, `advisory`: the motion's jerk-check limits, used for the sequence."""
    from .options import _rest_posture

    if not opt.transitions:
        return {"status": "skipped", "reason": "transitions disabled"}
    name, rest = _rest_posture(robot, opt.rest_posture)
    if rest is None:
        return {"status": "skipped",
                "reason": f"robot '{robot.name}' has no posture and no rest_posture given"}
    limits = KinematicLimits.from_robot(robot, velocity_fraction=opt.transition_velocity_fraction,
                                        accel_time=opt.transition_accel_time,
                                        jerk_time=opt.transition_jerk_time)
    first = {"q": reference.q[0], "qd": reference.qd[0], "qdd": reference.qdd[0]}
    last = {"q": reference.q[-1], "qd": reference.qd[-1], "qdd": reference.qdd[-1]}
    rate = 1.0 / setup.dt
    tr_in = transition(robot, rest, first, limits, rate=rate, tol=opt.tol)
    tr_out = transition(robot, last, rest, limits, rate=rate, tol=opt.tol)
    out = {"status": "ok", "rest_posture": name, "rest": rest}
    for key, tr, at in (("to_start", tr_in, 0), ("from_end", tr_out, -1)):
        out[key] = _end_entry(reference, robot, opt, setup, key, tr, at, rest, limits,
                              robot_without_payload)
        verdict[f"transition_{key}"] = out[key]["ok"]
    if tr_in["status"] == "ok" and tr_out["status"] == "ok":
        motion = {"t": reference.t, "q": reference.q}
        seq = chain([tr_in, motion, tr_out], robot.joint_names)
        js = check_jerk(seq, jerk_limits, tol=opt.tol, hold=True, advisory=advisory)
        js["sequence"] = "rest hold + transition + motion + transition + rest hold"
        out["sequence_jerk"] = js
        verdict["sequence_jerk"] = js["ok"]
    return out


def _end_entry(reference, robot, opt, setup, key, tr, at, rest, limits, robot_without_payload) -> dict:
    """One transition's entry (`key` to_start at end 0, from_end at end -1). Updates `tr` in place
    where feet or hands are held, so the sequence check sees the held joints' motion."""
    support, others = setup.support, setup.others
    targets, stance = transition_stance(robot, reference, at, rest, support, others,
                                        opt.transition_contacts)
    if tr["status"] == "ok" and targets:
        stance["closure"] = _hold_stance(robot, reference, tr, at, support, targets, limits, opt.tol)
    carried = robot_without_payload is None or opt.transition_payload[key]
    moved = robot if carried else robot_without_payload
    grasp_closure = None
    if tr["status"] == "ok" and moved.grasps and robot.floating_base:
        grasp_closure, tr = _hold_grasps(moved, reference, tr, at, support, limits, opt.tol, targets)
    entry = {k: v for k, v in tr.items() if k not in _SAMPLE_KEYS}
    entry["stance"] = stance
    if grasp_closure is not None:
        entry["grasp_closure"] = grasp_closure
    entry["payload"] = {"carried": bool(carried), "robot": (
        "as given (no payload-free robot: the study's extra masses, if any, are in it)"
        if robot_without_payload is None else
        "with the study's extra masses" if carried else "without the study's extra masses")}
    if tr["status"] == "ok":
        held = tuple(targets) if robot.floating_base else others
        entry["physics"] = _transition_physics(robot if carried else robot_without_payload,
                                               reference, tr, at, setup, held, opt.tol)
        entry["ok"] = bool(tr["check"]["ok"] and entry["physics"]["ok"]
                           and (grasp_closure is None or grasp_closure["held"]))
    else:
        entry["ok"] = False
    return entry


def _hold_stance(robot, reference, tr, at, support, targets, limits, tol) -> dict:
    """Feet held on the ground by closure during ruckig's transition `tr` (updated in place: the
    held legs' joints follow the closure). Returns the closure report for the stance entry."""
    from .physics import hold_contacts

    placement = support_placement(robot, reference, at, support)
    q, qd, qdd, closure = hold_contacts(robot, support, placement, targets, tr["q"], tr["qd"], tr["qdd"])
    held_cols = sorted({robot.joint_index(j) for c in closure.values() for j in c["joints"]})
    planned = [j for j in range(robot.n_joints) if j not in held_cols]
    jerk, check = transition_check(robot, tr["t"], q, qd, qdd, limits, tol, columns=planned)
    # The held legs follow from the closure, not from ruckig: their ratios to the ruckig
    # design limits are reported, not judged (their robot limits are in `physics`).
    _, legs = transition_check(robot, tr["t"], q, qd, qdd, limits, tol, columns=held_cols)
    legs.pop("joint_position", None)
    legs.pop("ok", None)
    tr.update(q=q, qd=qd, qdd=qdd, jerk=jerk, check=check,
              _held_joints={c: v["joints"] for c, v in closure.items()})
    return {**closure, "design_limit_ratios": legs}


def _hold_grasps(robot, reference, tr, at, support, limits, tol, targets):
    """A carried object's second hands held on it during a transition (`grasps.hold_grasps`): the
    arms follow the object, their ruckig ratios reported, not judged (like the held legs). Where
    a hand cannot stay on the object, the transition is cut there (its physics is checked up to
    that sample) and fails: ruckig's joint path would drop the object from that hand."""
    from .grasps import hold_grasps

    placement = support_placement(robot, reference, at, support)
    q, qd, qdd, info = hold_grasps(robot, support, placement, tr["q"], tr["qd"], tr["qdd"])
    held = info["lost_at"] is None
    m = len(q) if held else max(int(info["held_samples"]), 1)
    arm_cols = sorted({robot.joint_index(j) for js in info["joints"].values() for j in js})
    leg_cols = sorted({robot.joint_index(j) for c in (targets or {}) for j in
                       ((tr.get("_held_joints") or {}).get(c, []))})
    planned = [j for j in range(robot.n_joints) if j not in arm_cols and j not in leg_cols]
    t = tr["t"][:m]
    jerk, check = transition_check(robot, t, q[:m], qd[:m], qdd[:m], limits, tol, columns=planned)
    _, arms = transition_check(robot, t, q[:m], qd[:m], qdd[:m], limits, tol, columns=arm_cols)
    arms.pop("joint_position", None)
    arms.pop("ok", None)
    out = {"held": bool(held), "joints": info["joints"], "residual": info["residual"],
           "design_limit_ratios": arms}
    if not held:
        out["lost_at_time"] = float(tr["t"][info["lost_at"]])
        out["lost_error"] = info.get("lost_error")
        out["note"] = ("the hand cannot stay on the object from this time: the transition's joint "
                       "path leaves it there; physics checked on the samples before")
    tr = {**tr, "t": t, "q": q[:m], "qd": qd[:m], "qdd": qdd[:m], "jerk": jerk, "check": check}
    return out, tr


def _transition_physics(robot, reference, tr, at: int, setup, others, tol):
    """Limits of the transition recomputed with Pinocchio; `others`: the contacts held besides
    the support (their wrenches shared, contact-feasible where possible)."""
    from .retime import reference_from_states

    support = setup.support
    placement = support_placement(robot, reference, at, support) if robot.floating_base else None
    others_ref = None
    if others and not robot.floating_base:  # fixed base: hold the motion's end wrenches
        others_ref = {c: np.tile(reference.wrenches[c][at], (len(tr["t"]), 1)) for c in others}
    dist = {}
    ref = reference_from_states(robot, tr["t"], tr["q"], tr["qd"], tr["qdd"], support=support,
                                placement=placement, others=others, others_ref=others_ref,
                                friction=setup.friction, c_r=setup.c_r, distribution="feasible",
                                info=dist)
    out = summary(check_limits(ref, robot, tol=tol))
    if "grasp_wrench" in dist:
        out["grasp_wrench"] = dist.pop("grasp_wrench")
    if not others:
        out["wrenches"] = "support wrench from the base rows" if robot.floating_base else "none"
    elif robot.floating_base:
        out["wrenches"] = ("whole base wrench shared among the contacts: least squares subject to "
                           "every contact's limits (plain least squares where no such share exists)")
        out["no_feasible_distribution"] = dist
    else:
        out["wrenches"] = "contact wrenches held at the motion's end values"
    return out
