"""All post-processing checks of one reference, as the content of `post.json`.

`post_process(reference, robot, options)` runs, in order:

1. `limits`: dense check of the reference itself (`check_limits`);
2. `toppra`: the optimized timing against toppra's feasible and controllable sets, and the
   time-optimal duration of the same path (`check_path_toppra`), whose own dense post-check covers
   what toppra cannot hold (viscous friction, voltage, contacts);
3. `jerk`: velocity / acceleration / jerk of the sampled positions (`check_jerk`);
4. `retime`: for every speed factor of `options.retime_factors` (default 0.5), the retimed
   reference recomputed with Pinocchio and checked again (limits and jerk);
5. `transitions`: ruckig transitions from the rest posture to the first state and from the last
   state back to rest, their physics (Pinocchio, contact wrenches shared by least squares) and the
   jerk check of the whole command sequence transition + motion + transition.

It writes nothing: `write_post_report(path, report)` does, atomically. Every number is JSON-safe
(NaN and infinities become null).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from difflib import get_close_matches
from pathlib import Path

import numpy as np

from ..atomic import write_text_atomic
from ..errors import UserError
from .limits import DEFAULT_TOL, check_limits, summary
from .physics import contact_setup, friction_setup, support_placement
from .resample import sample_period
from .ruckig_checks import KinematicLimits, chain, check_jerk, transition

FORMAT = "motionopt.post/1"


@dataclass(frozen=True)
class PostOptions:
    """Options of `post_process` (all optional; a study passes them as a mapping).

    support, others, friction, c_r: contact setup and friction model (default: reference.meta).
    tol: relative tolerance of every ratio check. toppra: run the toppra check; toppra_gridpoints:
    at most this many gridpoints; accel_limits: acceleration limits for toppra and the jerk check
    (None: derived u_max / max M_jj). time_optimal_check: recompute and check the time-optimal
    profile. retime_factors: speed factors to retime and re-check. transitions: compute ruckig
    transitions from/to `rest_posture` (a posture name of the robot or joint values; None: the
    robot's first posture, none: skipped). transition_*: velocity fraction of qd_max, time to reach
    it, jerk time of the transition limits. jerk_*: the same for the motion's jerk check (accel
    time None: use the toppra acceleration limits when available, else 0.25 s).
    """

    support: str | None = None
    others: tuple | None = None
    friction: bool | None = None
    c_r: float | None = None
    tol: float = DEFAULT_TOL
    toppra: bool = True
    toppra_gridpoints: int = 401
    accel_limits: object = None
    time_optimal_check: bool = True
    retime_factors: tuple = (0.5,)
    transitions: bool = True
    rest_posture: object = None
    transition_contacts: object = "stance"
    transition_velocity_fraction: float = 0.5
    transition_accel_time: float = 0.5
    transition_jerk_time: float = 0.1
    jerk_velocity_fraction: float = 1.0
    jerk_accel_time: float | None = None
    jerk_time: float = 0.05

    @classmethod
    def coerce(cls, options) -> "PostOptions":
        if options is None:
            return cls()
        if isinstance(options, cls):
            return options
        if not isinstance(options, dict):
            raise UserError(f"post options must be a mapping, got {type(options).__name__}")
        known = {f.name for f in fields(cls)}
        for key in options:
            if key not in known:
                hint = get_close_matches(str(key), sorted(known), n=1)
                extra = f" (did you mean '{hint[0]}'?)" if hint else ""
                raise UserError(f"unknown post option '{key}'{extra}", field=f"post.{key}")
        values = dict(options)
        for key in ("others", "retime_factors"):
            if values.get(key) is not None:
                values[key] = tuple(values[key])
        return cls(**values)


def json_safe(value):
    """Plain JSON types: numpy to Python, tuples to lists, NaN / inf to None, keys to str."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, Path):
        return str(value)
    return str(value)


def write_post_report(path, report: dict) -> Path:
    """Write `report` as JSON to `path` atomically (a crash never leaves half a file)."""
    text = json.dumps(json_safe(report), indent=2, allow_nan=False, sort_keys=False)
    return write_text_atomic(path, text + "\n")


def _rest_posture(robot, option):
    if option is None:
        if not robot.postures:
            return None, None
        name = next(iter(robot.postures))
        return name, np.asarray(robot.postures[name])[robot.q_index]
    if isinstance(option, str):
        if option not in robot.postures:
            hint = get_close_matches(option, list(robot.postures), n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise UserError(f"unknown posture '{option}' for robot '{robot.name}'{extra}",
                            field="post.rest_posture")
        return option, np.asarray(robot.postures[option])[robot.q_index]
    values = np.asarray(option, dtype=float)
    if values.shape != (robot.n_joints,):
        raise UserError(f"rest_posture needs {robot.n_joints} joint values, got shape {values.shape}",
                        field="post.rest_posture")
    return "given", values


def _strip(tr: dict) -> dict:
    return {k: v for k, v in tr.items() if k not in ("t", "q", "qd", "qdd", "jerk")}


def _transition_physics(robot, reference, tr, at: int, support, others, friction, c_r, tol):
    from .retime import reference_from_states

    placement = support_placement(robot, reference, at, support) if robot.floating_base else None
    others_ref = None
    if others and not robot.floating_base:  # fixed base: hold the motion's end wrenches
        others_ref = {c: np.tile(reference.wrenches[c][at], (len(tr["t"]), 1)) for c in others}
    dist = {}
    ref = reference_from_states(robot, tr["t"], tr["q"], tr["qd"], tr["qdd"], support=support,
                                placement=placement, others=others, others_ref=others_ref,
                                friction=friction, c_r=c_r, distribution="feasible", info=dist)
    out = summary(check_limits(ref, robot, tol=tol))
    if not others:
        out["wrenches"] = "support wrench from the base rows" if robot.floating_base else "none"
    elif robot.floating_base:
        out["wrenches"] = ("whole base wrench shared among the contacts: least squares subject to "
                           "every contact's limits (plain least squares where no such share exists)")
        out["no_feasible_distribution"] = dist
    else:
        out["wrenches"] = "contact wrenches held at the motion's end values"
    return out


def post_process(reference, robot, options=None) -> dict:
    """Every post-processing check of `reference`; the returned dict is the post.json content.

    Parameters
    ----------
    reference : Reference
        Optimized motion sampled at the controller rate, meta with support/others/friction/c_r.
    robot : RobotModel
    options : PostOptions or mapping, optional

    Returns
    -------
    dict
        {"format", "robot", "reference", "options", "ok", "verdict", "limits", "toppra", "jerk",
        "retime", "transitions", "notes"}; see docs/post.md.
    """
    from .retime import retime
    from .toppra_checks import check_path_toppra

    opt = PostOptions.coerce(options)
    tol = opt.tol
    support, others = contact_setup(reference, robot, opt.support, opt.others)
    friction, c_r = friction_setup(reference, opt.friction, opt.c_r)
    dt = sample_period(reference.t)
    report = {
        "format": FORMAT,
        "robot": robot.name,
        "reference": {"duration": reference.duration, "samples": int(len(reference.t)), "rate": 1.0 / dt,
                      "support": support, "others": list(others), "friction": friction, "c_r": c_r,
                      "start_at_rest": bool(np.allclose(reference.qd[0], 0)),
                      "end_at_rest": bool(np.allclose(reference.qd[-1], 0))},
        "options": {f.name: getattr(opt, f.name) for f in fields(opt)},
    }
    verdict = {}

    lim = check_limits(reference, robot, tol=tol)
    report["limits"] = lim
    verdict["limits"] = lim["ok"]

    accel = opt.accel_limits
    if opt.toppra:
        tp = check_path_toppra(reference, robot, support=support, others=others, friction=friction,
                               c_r=c_r, accel_limits=accel, max_gridpoints=opt.toppra_gridpoints,
                               tol=tol, post_check=opt.time_optimal_check)
        report["toppra"] = tp
        verdict["toppra"] = tp["ok"]
        if accel is None and "acceleration" in tp["constraints"]:
            accel = np.array([tp["constraints"]["acceleration"]["limits"][j] for j in robot.joint_names])
    else:
        report["toppra"] = {"status": "skipped"}
    if accel is False:
        accel = None

    if opt.jerk_accel_time is not None or accel is None:
        jerk_limits = KinematicLimits.from_robot(robot, velocity_fraction=opt.jerk_velocity_fraction,
                                                 accel_time=opt.jerk_accel_time or 0.25,
                                                 jerk_time=opt.jerk_time)
        jerk_source = "qd_max based"
    else:
        jerk_limits = KinematicLimits.from_robot(robot, velocity_fraction=opt.jerk_velocity_fraction,
                                                 accel=accel, jerk_time=opt.jerk_time)
        jerk_source = "acceleration limits of the toppra check"
    jk = check_jerk(reference, jerk_limits, tol=tol)
    jk["accel_source"] = jerk_source
    report["jerk"] = jk
    verdict["jerk"] = jk["ok"]

    retimed = []
    for f in opt.retime_factors:
        r = retime(reference, robot, factor=float(f), support=support, others=others, friction=friction,
                   c_r=c_r, check=False)
        entry = {"factor": r.meta["retime"]["factor"], "requested_factor": float(f),
                 "duration": r.duration, "limits": check_limits(r, robot, tol=tol),
                 "jerk": check_jerk(r, jerk_limits, tol=tol)}
        entry["ok"] = bool(entry["limits"]["ok"] and entry["jerk"]["ok"])
        verdict[f"retime_{f:g}"] = entry["ok"]
        retimed.append(entry)
    report["retime"] = retimed

    report["transitions"] = _transitions(reference, robot, opt, support, others, friction, c_r, dt,
                                         jerk_limits, verdict)

    report["verdict"] = verdict
    report["ok"] = bool(all(verdict.values()))
    report["notes"] = [
        "ratios: 1 is exactly at the limit; a check passes when its worst ratio <= 1 + tol",
        "toppra's form holds velocity, acceleration, rigid-body torque and dry friction; viscous "
        "friction, the voltage limit and contact stability are checked by Pinocchio numerics on the "
        "reference (limits), the retimed references (retime) and the time-optimal profile "
        "(toppra.time_optimal.post_check)",
        "double support: extra contact wrenches = reference wrenches + least-squares share of the "
        "change of the base wrench (retime, toppra); transitions share the whole base wrench",
    ]
    return report


def _stance(robot, reference, at, rest, support, others, option, dt):
    """Contacts held on the ground during the transition at end `at` (0 or -1) of the motion.

    option "stance": the motion's contacts plus every other contact of the robot whose sole lies
    flat on the support sole's plane at that end while the motion is at rest there (the kick's
    left foot: on the ground before the kick starts); "motion": the motion's contacts only; a list:
    those contacts (each must be on the ground there). A contact is held only where the rest
    posture puts it at the same place (a foot elsewhere would need a step). Returns (targets:
    contact -> world placement, info)."""
    from .physics import STANCE_MATCH_TOL, contact_placements, on_ground

    if not robot.floating_base:
        return {}, {"contacts": [c for c in ((support,) if support else ()) + tuple(others)],
                    "rule": "fixed base: contact wrenches held at the motion's end values"}
    placement = support_placement(robot, reference, at, support)
    at_end = contact_placements(robot, support, placement, reference.q[at])
    at_rest_posture = contact_placements(robot, support, placement, rest)
    motion_at_rest = bool(np.max(np.abs(reference.qd[at])) <= 1e-6)
    ground = {}
    for c in robot.contacts:
        if c == support:
            continue
        flat, height, angle = on_ground(at_end[support], at_end[c])
        ground[c] = {"on_ground": flat, "height": height, "angle": angle}
    if option in (None, "stance"):
        wanted = list(others) + [c for c in robot.contacts if c not in others and c != support
                                 and ground[c]["on_ground"] and motion_at_rest]
        rule = ("stance: the motion's contacts and every foot flat on the support sole's plane "
                f"(within {1e3 * 2e-3:g} mm, 0.02 rad) while the motion is at rest there")
    elif option == "motion":
        wanted, rule = list(others), "motion: the motion's own contacts"
    else:
        names = [option] if isinstance(option, str) else list(option)
        for c in names:
            if c not in robot.contacts:
                hint = get_close_matches(str(c), list(robot.contacts), n=1)
                extra = f" (did you mean '{hint[0]}'?)" if hint else ""
                raise UserError(f"unknown transition contact '{c}' for robot '{robot.name}'{extra}",
                                field="post.transition_contacts")
            if c != support and c not in others and not ground[c]["on_ground"]:
                raise UserError(f"transition contact '{c}' is not on the ground at the motion's "
                                f"{'start' if at == 0 else 'end'} (height {ground[c]['height']:.3g} m, "
                                f"normal angle {ground[c]['angle']:.3g} rad)",
                                field="post.transition_contacts")
        wanted = [c for c in names if c != support]
        rule = "given"
    targets, not_held = {}, {}
    for c in wanted:
        rel = at_end[c].actInv(at_rest_posture[c])
        dist = float(np.linalg.norm(rel.translation))
        ang = float(np.linalg.norm(pin_log3(rel.rotation)))
        if c in others or (dist <= STANCE_MATCH_TOL and ang <= STANCE_MATCH_TOL):
            targets[c] = at_end[c]
        else:
            not_held[c] = {"rest_posture_offset": dist, "rest_posture_angle": ang,
                           "reason": "the rest posture puts this foot elsewhere: a step, not a transition"}
    info = {"contacts": [support] + list(targets), "rule": rule, "ground": ground}
    if not_held:
        info["not_held"] = not_held
    return targets, info


def pin_log3(R):
    import pinocchio as pin

    return pin.log3(np.asarray(R, dtype=float))


def _transitions(reference, robot, opt, support, others, friction, c_r, dt, jerk_limits, verdict):
    from .physics import hold_contacts
    from .ruckig_checks import transition_check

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
    rate = 1.0 / dt
    tr_in = transition(robot, rest, first, limits, rate=rate, tol=opt.tol)
    tr_out = transition(robot, last, rest, limits, rate=rate, tol=opt.tol)
    out = {"status": "ok", "rest_posture": name, "rest": rest}
    for key, tr, at in (("to_start", tr_in, 0), ("from_end", tr_out, -1)):
        targets, stance = _stance(robot, reference, at, rest, support, others, opt.transition_contacts, dt)
        if tr["status"] == "ok" and targets:
            placement = support_placement(robot, reference, at, support)
            q, qd, qdd, closure = hold_contacts(robot, support, placement, targets, tr["q"], tr["qd"],
                                                tr["qdd"])
            held_cols = sorted({robot.joint_index(j) for c in closure.values() for j in c["joints"]})
            planned = [j for j in range(robot.n_joints) if j not in held_cols]
            jerk, check = transition_check(robot, tr["t"], q, qd, qdd, limits, opt.tol, columns=planned)
            # The held legs follow from the closure, not from ruckig: their ratios to the ruckig
            # design limits are reported, not judged (their robot limits are in `physics`).
            _, legs = transition_check(robot, tr["t"], q, qd, qdd, limits, opt.tol, columns=held_cols)
            legs.pop("joint_position", None)
            legs.pop("ok", None)
            closure_report = {"design_limit_ratios": legs}
            tr.update(q=q, qd=qd, qdd=qdd, jerk=jerk, check=check)
            stance["closure"] = {**closure, **closure_report}
        entry = _strip(tr)
        entry["stance"] = stance
        if tr["status"] == "ok":
            held = tuple(targets) if robot.floating_base else others
            entry["physics"] = _transition_physics(robot, reference, tr, at, support, held, friction,
                                                   c_r, opt.tol)
            entry["ok"] = bool(tr["check"]["ok"] and entry["physics"]["ok"])
        else:
            entry["ok"] = False
        out[key] = entry
        verdict[f"transition_{key}"] = entry["ok"]
    if tr_in["status"] == "ok" and tr_out["status"] == "ok":
        motion = {"t": reference.t, "q": reference.q}
        seq = chain([tr_in, motion, tr_out], robot.joint_names)
        js = check_jerk(seq, jerk_limits, tol=opt.tol, hold=True)
        js["sequence"] = "rest hold + transition + motion + transition + rest hold"
        out["sequence_jerk"] = js
        verdict["sequence_jerk"] = js["ok"]
    return out
