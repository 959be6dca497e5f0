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

Limits derived from others (acceleration u_max / max M_jj, jerk a / jerk_time) are *advisory*
unless the options give real ones (`accel_limits`, `jerk_limits`, or "derived" to count them):
reported with joint, ratio and time ("advisory"), outside toppra's sets and the verdicts.
`failures` lists every failing check flat (verdict, quantity, joint or contact, worst ratio, time);
`format_post_summary(report)` (or `python -m motionopt.post post.json`) prints it as text.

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

# /2: derived acceleration / jerk limits are advisory (toppra.advisory, jerk.advisory, top-level
# "advisory"), jerk.limit_sources replaces jerk.accel_source, top-level "failures" (docs/post.md).
FORMAT = "motionopt.post/2"


@dataclass(frozen=True)
class PostOptions:
    """Options of `post_process` (all optional; a study passes them as a mapping).

    support, others, friction, c_r: contact setup and friction model (default: reference.meta).
    tol: relative tolerance of every ratio check. toppra: run the toppra check; toppra_gridpoints:
    at most this many gridpoints; accel_limits, jerk_limits: real acceleration / jerk limits of the
    robot's controller for toppra and the jerk checks (a number, one per joint, or {joint: value}
    for every joint; None: none given, the derived u_max / max M_jj and a / jerk_time are reported
    as advisory and do not count; "derived": the derived ones count; accel_limits False: no
    acceleration family in toppra). time_optimal_check: recompute and check the time-optimal
    profile. retime_factors: speed factors to retime and re-check. transitions: compute ruckig
    transitions from/to `rest_posture` (a posture name of the robot or joint values; None: the
    robot's first posture, none: skipped). transition_payload: whether the transition into the
    start / out of the end carries the study's extra masses ({to_start, from_end} booleans or one
    boolean for both; default to_start false, from_end true; needs `robot_without_payload`).
    transition_*: velocity fraction of qd_max, time to reach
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
    jerk_limits: object = None
    time_optimal_check: bool = True
    retime_factors: tuple = (0.5,)
    transitions: bool = True
    rest_posture: object = None
    transition_contacts: object = "stance"
    transition_payload: object = None
    transition_velocity_fraction: float = 0.5
    transition_accel_time: float = 0.5
    transition_jerk_time: float = 0.1
    jerk_velocity_fraction: float = 1.0
    jerk_accel_time: float | None = None
    jerk_time: float = 0.05
    geometry: bool = True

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


def _limit_option(value, robot, name: str, allow_false: bool = False):
    """A real-limit option as None, "derived", False or a (n,) array > 0; a one-line error else."""
    field = f"post.{name}"
    n = robot.n_joints
    if value is None:
        return None
    if value is False and allow_false:
        return False
    if isinstance(value, bool):
        raise UserError(f"{str(value).lower()} is not a limit: give a number, one per joint, "
                        "{joint: value}, 'derived' or null", field=field)
    if isinstance(value, str):
        if value == "derived":
            return "derived"
        raise UserError(f"unknown value '{value}': give a number, one per joint, {{joint: value}}, "
                        f"'derived' or null", field=field)
    if isinstance(value, dict):
        unknown = [k for k in value if k not in robot.joint_names]
        if unknown:
            hint = get_close_matches(str(unknown[0]), list(robot.joint_names), n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise UserError(f"unknown joint '{unknown[0]}' for robot '{robot.name}'{extra}", field=field)
        missing = [j for j in robot.joint_names if j not in value]
        if missing:
            more = f" and {len(missing) - 1} more" if len(missing) > 1 else ""
            raise UserError(f"no limit for joint '{missing[0]}'{more}: a mapping names every joint "
                            "(or give one number for all)", field=field)
        value = [value[j] for j in robot.joint_names]
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise UserError(f"not a number or a list of numbers: {value!r}", field=field) from None
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise UserError(f"needs one number or {n} (one per joint of '{robot.name}'), got {arr.size}",
                        field=field)
    bad = np.flatnonzero(~np.isfinite(arr) | (arr <= 0))
    if bad.size:
        raise UserError(f"limits must be finite and > 0, got {arr[bad[0]]:g} for joint "
                        f"'{robot.joint_names[bad[0]]}'", field=field)
    return arr


def _motion_check_limits(robot, reference, opt, accel, toppra_report):
    """Limits of the motion's jerk checks and which of them count: (KinematicLimits, advisory
    quantities, limit_sources)."""
    from .physics import derived_accel_limits
    from .toppra_checks import DERIVED_ACCEL_SOURCE, _gridpoint_indices

    v = opt.jerk_velocity_fraction * np.asarray(robot.actuators.qd_max, dtype=float)
    advisory = []
    sources = {"velocity": {"source": f"{opt.jerk_velocity_fraction:g} qd_max", "counts": True}}
    if opt.jerk_accel_time is not None:
        a = v / opt.jerk_accel_time
        sources["acceleration"] = {"source": f"post option jerk_accel_time: velocity limit / "
                                             f"{opt.jerk_accel_time:g} s", "counts": True}
    elif isinstance(accel, np.ndarray):
        a = accel
        sources["acceleration"] = {"source": "post option accel_limits", "counts": True}
    elif accel is False:
        a = v / 0.25
        sources["acceleration"] = {"source": "velocity limit / 0.25 s (accel_limits false: none given)",
                                   "counts": False}
    else:
        tp = (toppra_report or {})
        entry = tp.get("constraints", {}).get("acceleration") or tp.get("advisory", {}).get("acceleration")
        if entry is not None:
            a = np.array([entry["limits"][j] for j in robot.joint_names])
        else:  # toppra skipped: the same derived limits, from the same gridpoints
            a = derived_accel_limits(robot, reference.q[_gridpoint_indices(len(reference.t),
                                                                           opt.toppra_gridpoints)])
        sources["acceleration"] = {"source": DERIVED_ACCEL_SOURCE, "counts": accel == "derived"}
    if isinstance(opt.jerk_limits, np.ndarray):
        j = opt.jerk_limits
        sources["jerk"] = {"source": "post option jerk_limits", "counts": True}
    else:
        j = a / opt.jerk_time
        sources["jerk"] = {"source": f"derived: acceleration limit / {opt.jerk_time:g} s",
                           "counts": opt.jerk_limits == "derived"}
    advisory = [k for k, src in sources.items() if not src["counts"]]
    return KinematicLimits(v, a, j), advisory, sources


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
    return {k: v for k, v in tr.items() if k not in ("t", "q", "qd", "qdd", "jerk", "_held_joints")}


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


def post_process(reference, robot, options=None, *, robot_without_payload=None) -> dict:
    """Every post-processing check of `reference`; the returned dict is the post.json content.

    Parameters
    ----------
    reference : Reference
        Optimized motion sampled at the controller rate, meta with support/others/friction/c_r.
    robot : RobotModel
        The robot the motion was optimized for (with the study's extra masses merged in).
    options : PostOptions or mapping, optional
    robot_without_payload : RobotModel, optional
        The same robot without the study's extra masses (the pipeline gives it when the study has
        some): the transitions the `transition_payload` option marks as not carrying are checked
        on it. None: every transition is checked on `robot`.

    Returns
    -------
    dict
        {"format", "robot", "reference", "options", "limits", "toppra", "jerk", "retime",
        "transitions", "verdict", "ok", "failures", "advisory", "notes"}; see docs/post.md.
    """
    from .retime import retime
    from .toppra_checks import check_path_toppra

    from dataclasses import replace

    opt = PostOptions.coerce(options)
    opt = replace(opt, accel_limits=_limit_option(opt.accel_limits, robot, "accel_limits", allow_false=True),
                  jerk_limits=_limit_option(opt.jerk_limits, robot, "jerk_limits"),
                  transition_payload=_payload_option(opt.transition_payload))
    payload = opt.transition_payload
    if robot_without_payload is not None:
        _check_same_robot(robot, robot_without_payload)
    for name in ("jerk_time", "jerk_velocity_fraction") + (("jerk_accel_time",) if opt.jerk_accel_time
                                                           is not None else ()):
        value = getattr(opt, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value > 0):
            raise UserError(f"must be a number > 0, got {value!r}", field=f"post.{name}")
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
    tp = None
    if opt.toppra:
        tp = check_path_toppra(reference, robot, support=support, others=others, friction=friction,
                               c_r=c_r, accel_limits=accel, max_gridpoints=opt.toppra_gridpoints,
                               tol=tol, post_check=opt.time_optimal_check)
        report["toppra"] = tp
        verdict["toppra"] = tp["ok"]
    else:
        report["toppra"] = {"status": "skipped"}

    jerk_limits, advisory, sources = _motion_check_limits(robot, reference, opt, accel, tp)
    jk = check_jerk(reference, jerk_limits, tol=tol, advisory=advisory)
    jk["limit_sources"] = sources
    report["jerk"] = jk
    verdict["jerk"] = jk["ok"]

    retimed = []
    for f in opt.retime_factors:
        r = retime(reference, robot, factor=float(f), support=support, others=others, friction=friction,
                   c_r=c_r, check=False)
        entry = {"factor": r.meta["retime"]["factor"], "requested_factor": float(f),
                 "duration": r.duration, "limits": check_limits(r, robot, tol=tol),
                 "jerk": check_jerk(r, jerk_limits, tol=tol, advisory=advisory)}
        if "grasp_wrench" in r.meta["retime"]:
            entry["grasp_wrench"] = r.meta["retime"]["grasp_wrench"]
        if "no_feasible_distribution" in r.meta["retime"]:
            entry["no_feasible_distribution"] = r.meta["retime"]["no_feasible_distribution"]
        entry["ok"] = bool(entry["limits"]["ok"] and entry["jerk"]["ok"])
        verdict[f"retime_{f:g}"] = entry["ok"]
        retimed.append(entry)
    report["retime"] = retimed

    report["transitions"] = _transitions(reference, robot, opt, support, others, friction, c_r, dt,
                                         jerk_limits, advisory, verdict, robot_without_payload, payload)

    if opt.geometry:
        from .geometry import geometry_check

        report["geometry"] = geometry_check(reference, robot, support, others)
        verdict["geometry"] = report["geometry"]["ok"]
    else:
        report["geometry"] = {"status": "skipped"}

    report["verdict"] = verdict
    report["ok"] = bool(all(verdict.values()))
    report["failures"] = collect_failures(report)
    report["advisory"] = collect_advisory(report)
    report["notes"] = [
        "ratios: 1 is exactly at the limit; a check passes when its worst ratio <= 1 + tol",
        "toppra's form holds velocity, acceleration, rigid-body torque and dry friction; viscous "
        "friction, the voltage limit and contact stability are checked by Pinocchio numerics on the "
        "reference (limits), the retimed references (retime) and the time-optimal profile "
        "(toppra.time_optimal.post_check)",
        "double support: extra contact wrenches = reference wrenches + least-squares share of the "
        "change of the base wrench (toppra; retime: the closest contact-feasible share where that "
        "one leaves a sole); transitions share the whole base wrench, contact-feasible where possible",
        "advisory: limits derived from others (u_max / max M_jj, a / jerk_time), not the robot's: "
        "reported with joint, ratio and time, not judged; accel_limits / jerk_limits make real ones count",
    ]
    return report


PAYLOAD_DEFAULT = {"to_start": False, "from_end": True}


def _payload_option(value) -> dict:
    """transition_payload as {to_start: bool, from_end: bool}; a one-line error for anything else.

    None: the default (the robot walks up to the object empty-handed and returns holding it); one
    boolean: both transitions; a mapping: the keys it names, the default for the others."""
    field = "post.transition_payload"
    if value is None:
        return dict(PAYLOAD_DEFAULT)
    if isinstance(value, (bool, np.bool_)):
        return {k: bool(value) for k in PAYLOAD_DEFAULT}
    if not isinstance(value, dict):
        raise UserError(f"expected {{to_start: true|false, from_end: true|false}} or one true|false, "
                        f"got {value!r}", field=field)
    out = dict(PAYLOAD_DEFAULT)
    for key, v in value.items():
        if key not in PAYLOAD_DEFAULT:
            hint = get_close_matches(str(key), list(PAYLOAD_DEFAULT), n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise UserError(f"unknown key '{key}'{extra}: the keys are to_start, from_end", field=field)
        if not isinstance(v, (bool, np.bool_)):
            raise UserError(f"{key} must be true or false, got {v!r}", field=f"{field}.{key}")
        out[key] = bool(v)
    return out


def _check_same_robot(robot, other):
    """The payload-free robot must be the same robot (joints, contacts) as the one optimized."""
    if (list(other.joint_names) != list(robot.joint_names) or set(other.contacts) != set(robot.contacts)
            or other.floating_base != robot.floating_base):
        raise UserError(f"the payload-free robot '{other.name}' does not have the joints and contacts "
                        f"of robot '{robot.name}'", field="post.robot_without_payload")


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


def _hold_grasps(robot, reference, tr, at, support, limits, tol, targets):
    """A carried object's second hands held on it during a transition (`grasps.hold_grasps`): the
    arms follow the object, their ruckig ratios reported, not judged (like the held legs). Where
    a hand cannot stay on the object, the transition is cut there (its physics is checked up to
    that sample) and fails: ruckig's joint path would drop the object from that hand."""
    from .grasps import hold_grasps
    from .ruckig_checks import transition_check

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


def _transitions(reference, robot, opt, support, others, friction, c_r, dt, jerk_limits, advisory,
                 verdict, robot_without_payload=None, payload=None):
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
            tr.update(q=q, qd=qd, qdd=qdd, jerk=jerk, check=check,
                      _held_joints={c: v["joints"] for c, v in closure.items()})
            stance["closure"] = {**closure, **closure_report}
        carried = robot_without_payload is None or payload[key]
        moved = robot if carried else robot_without_payload
        grasp_closure = None
        if tr["status"] == "ok" and moved.grasps and robot.floating_base:
            grasp_closure, tr = _hold_grasps(moved, reference, tr, at, support, limits, opt.tol,
                                             targets)
        entry = _strip(tr)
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
                                                   reference, tr, at, support, held, friction, c_r,
                                                   opt.tol)
            entry["ok"] = bool(tr["check"]["ok"] and entry["physics"]["ok"]
                               and (grasp_closure is None or grasp_closure["held"]))
        else:
            entry["ok"] = False
        out[key] = entry
        verdict[f"transition_{key}"] = entry["ok"]
    if tr_in["status"] == "ok" and tr_out["status"] == "ok":
        motion = {"t": reference.t, "q": reference.q}
        seq = chain([tr_in, motion, tr_out], robot.joint_names)
        js = check_jerk(seq, jerk_limits, tol=opt.tol, hold=True, advisory=advisory)
        js["sequence"] = "rest hold + transition + motion + transition + rest hold"
        out["sequence_jerk"] = js
        verdict["sequence_jerk"] = js["ok"]
    return out


# ---------------------------------------------------------------------------------------------
# Why `ok` is false: one flat entry per failing check; advisory (derived) limits; a text summary

JOINT_LIMITS = ("joint_position", "joint_speed", "torque", "voltage")
CONTACT_LIMITS = ("friction_cone", "cop_x", "cop_y")


def _entry(verdict, where, quantity, *, joint=None, contact=None, ratio=None, time=None, note=None):
    return {"verdict": verdict, "where": where, "quantity": quantity, "joint": joint, "contact": contact,
            "worst_ratio": ratio, "time": time, "note": note}


def _limits_failures(verdict, where, check) -> list:
    """Entries of a full `check_limits` result."""
    out = []
    for key in JOINT_LIMITS:
        e = check[key]
        if not e["ok"]:
            out.append(_entry(verdict, f"{where}.{key}", key, joint=e["at"], ratio=e["worst_ratio"],
                              time=e["time"]))
    for name, c in check.get("contacts", {}).items():
        for key in CONTACT_LIMITS:
            e = c[key]
            if not e["ok"]:
                out.append(_entry(verdict, f"{where}.contacts.{name}.{key}", key, contact=name,
                                  ratio=e["worst_ratio"], time=e["time"]))
        u = c["unilateral"]
        if not u["ok"]:
            out.append(_entry(verdict, f"{where}.contacts.{name}.unilateral", "unilateral", contact=name,
                              time=u["time"], note=f"min fz {u['min_fz']:.4g} N (pulls)"))
    return out


def _summary_failures(verdict, where, summ) -> list:
    """Entries of a `limits.summary` (worst + worst_at)."""
    out = []
    for key, at in (summ.get("worst_at") or {}).items():
        if at["ok"]:
            continue
        value = summ["worst"][key]
        if "." in key:
            contact, quantity = key.rsplit(".", 1)
            if quantity == "min_fz":
                out.append(_entry(verdict, f"{where}.{key}", "unilateral", contact=contact, time=at["time"],
                                  note=f"min fz {value:.4g} N (pulls)"))
            else:
                out.append(_entry(verdict, f"{where}.{key}", quantity, contact=contact, ratio=value,
                                  time=at["time"]))
        else:
            out.append(_entry(verdict, f"{where}.{key}", key, joint=at["at"], ratio=value, time=at["time"]))
    return out


def _kinematic_failures(verdict, where, check) -> list:
    """Entries of a `check_jerk` / transition check (velocity, acceleration, jerk, joint range)."""
    if check.get("status") == "too few samples":
        return [_entry(verdict, where, "samples", note=f"too few samples ({check.get('samples')})")]
    out = []
    for key in ("velocity", "acceleration", "jerk", "joint_position"):
        e = check.get(key)
        if isinstance(e, dict) and not e.get("ok", True):
            out.append(_entry(verdict, f"{where}.{key}", key, joint=e["at"], ratio=e["worst_ratio"],
                              time=e["time"]))
    return out


def _share_failures(verdict, where, entry) -> list:
    """The entry for samples where no contact-feasible wrench share exists (retime, transitions)."""
    dist = entry.get("no_feasible_distribution") or {}
    if not dist.get("infeasible_samples"):
        return []
    times = dist.get("infeasible_times") or [None]
    return [_entry(verdict, f"{where}.no_feasible_distribution", "no feasible wrench share", time=times[0],
                   note=f"{dist['infeasible_samples']} samples where no contact-feasible share exists "
                        "(first time given)")]


def _grasp_failures(verdict, where, closure) -> list:
    """The entry for a transition whose hand cannot stay on the carried object."""
    if not closure or closure.get("held", True):
        return []
    return [_entry(verdict, where, "grasp closure", time=closure.get("lost_at_time"),
                   note="a second hand cannot stay on the object from here (placement error "
                        f"{closure.get('lost_error') or float('nan'):.2g}): the transition would drop it")]


def _toppra_failures(tp) -> list:
    out = []
    for name, fam in tp.get("families", {}).items():
        if not fam["ok"]:
            out.append(_entry("toppra", f"toppra.families.{name}", f"{name} family", joint=fam.get("joint"),
                              ratio=fam["worst_ratio"], time=fam["time"],
                              note=f"optimized path velocity over the largest one of this family alone "
                                   f"({fam['bound']} bound); joint: the most loaded there"))
    for key in ("feasible", "controllable"):
        e = tp.get(key, {})
        if not e.get("ok", True):
            out.append(_entry("toppra", f"toppra.{key}", f"{key} set", ratio=e["worst_ratio"], time=e["time"],
                              note=f"all families together ({e['bound']} bound, "
                                   f"{e['outside_gridpoints']} gridpoints outside)"))
    return out


def collect_failures(report: dict) -> list:
    """Flat list, one entry per failing check: {verdict, where (path in the report), quantity,
    joint, contact, worst_ratio, time, note}. Every false verdict has at least one entry."""
    out = []
    retimed = {f"retime_{r['requested_factor']:g}": r for r in report.get("retime", [])}
    transitions = report.get("transitions", {})
    for verdict, ok in report.get("verdict", {}).items():
        if ok:
            continue
        found = []
        if verdict == "limits":
            found = _limits_failures(verdict, "limits", report["limits"])
        elif verdict == "toppra":
            found = _toppra_failures(report["toppra"])
        elif verdict == "jerk":
            found = _kinematic_failures(verdict, "jerk", report["jerk"])
        elif verdict in retimed:
            r = retimed[verdict]
            i = report["retime"].index(r)
            found = (_limits_failures(verdict, f"retime[{i}].limits", r["limits"])
                     + _kinematic_failures(verdict, f"retime[{i}].jerk", r["jerk"])
                     + _share_failures(verdict, f"retime[{i}]", r))
        elif verdict.startswith("transition_"):
            key = verdict[len("transition_"):]
            tr = transitions.get(key, {})
            where = f"transitions.{key}"
            if tr.get("status") != "ok":
                found = [_entry(verdict, f"{where}.status", "status",
                                note=f"{tr.get('status')}: {tr.get('message') or 'no transition'}")]
            else:
                found = (_kinematic_failures(verdict, f"{where}.check", tr.get("check", {}))
                         + _summary_failures(verdict, f"{where}.physics", tr.get("physics", {}))
                         + _share_failures(verdict, f"{where}.physics", tr.get("physics", {}))
                         + _grasp_failures(verdict, f"{where}.grasp_closure", tr.get("grasp_closure")))
        elif verdict == "sequence_jerk":
            found = _kinematic_failures(verdict, "transitions.sequence_jerk", transitions["sequence_jerk"])
        elif verdict == "geometry":
            found = _geometry_failures(report["geometry"])
        if not found:
            found = [_entry(verdict, verdict, "verdict", note="false, no failing entry identified")]
        out.extend(found)
    return out


def _geometry_failures(geo: dict) -> list:
    out = []
    d = geo.get("self_distance")
    if d and d["min_self_distance"] < 0:
        out.append(_entry("geometry", "geometry.self_distance", "self_distance", time=d["time"],
                          note=f"{d['pair']} penetrate by {-d['min_self_distance'] * 1000:.1f} mm"))
    c = geo.get("ground_clearance")
    if c and c["min_ground_clearance"] < -c.get("tolerance", 0.0):
        out.append(_entry("geometry", "geometry.ground_clearance", "ground_clearance", contact=c["contact"],
                          time=c["time"], note=f"the {c['corner']} corner of {c['contact']} is "
                          f"{-c['min_ground_clearance'] * 1000:.1f} mm below the ground"))
    return out


def collect_advisory(report: dict) -> list:
    """Flat list of the advisory checks (derived limits, not judged): {check, where, quantity,
    joint, worst_ratio, time, within, source}."""
    out = []

    def add(check, where, quantity, e, source):
        out.append({"check": check, "where": where, "quantity": quantity, "joint": e.get("at", e.get("joint")),
                    "worst_ratio": e["worst_ratio"], "time": e["time"], "within": e["within"],
                    "source": source})

    for name, entry in (report.get("toppra", {}).get("advisory") or {}).items():
        add("toppra", f"toppra.advisory.{name}.reference", f"{name} (samples)", entry["reference"],
            entry["source"])
        add("toppra", f"toppra.advisory.{name}.family", f"{name} family (toppra set)", entry["family"],
            entry["source"])
    sources = report.get("jerk", {}).get("limit_sources", {})
    checks = [("jerk", "jerk", report.get("jerk", {}))]
    checks += [(f"retime_{r['requested_factor']:g}", f"retime[{i}].jerk", r["jerk"])
               for i, r in enumerate(report.get("retime", []))]
    seq = report.get("transitions", {}).get("sequence_jerk")
    if seq:
        checks.append(("sequence_jerk", "transitions.sequence_jerk", seq))
    for check, where, jk in checks:
        for key, e in (jk.get("advisory") or {}).items():
            add(check, f"{where}.advisory.{key}", key, e, sources.get(key, {}).get("source"))
    return out


def _fmt(x, spec=".3g"):
    return "-" if x is None else format(x, spec)


def format_post_summary(report: dict) -> str:
    """Plain-text summary of a post report (post.json content): verdicts, failures, advisory."""
    ref = report.get("reference", {})
    lines = [f"post-processing ({report.get('format')}): robot {report.get('robot')}, "
             f"{_fmt(ref.get('duration'))} s, {ref.get('samples')} samples: "
             f"{'ok' if report.get('ok') else 'NOT ok'}"]
    verdicts = report.get("verdict", {})
    lines.append("verdicts: " + ", ".join(f"{k} {'ok' if v else 'FAIL'}" for k, v in verdicts.items()))
    to = report.get("toppra", {}).get("time_optimal") or {}
    if to.get("ratio") is not None:
        lines.append(f"time-optimal: {_fmt(to['duration'], '.4g')} s, optimized / time-optimal "
                     f"{_fmt(to['ratio'], '.4g')}")
    failures = report.get("failures") or []
    if failures:
        lines.append(f"failures ({len(failures)}):")
        for f in failures:
            who = f["joint"] or f["contact"] or ""
            at = f" at {_fmt(f['time'], '.4g')} s" if f["time"] is not None else ""
            ratio = f" ratio {_fmt(f['worst_ratio'], '.4g')}" if f["worst_ratio"] is not None else ""
            note = f" ({f['note']})" if f.get("note") else ""
            lines.append(f"  {f['verdict']:<20} {f['quantity']:<30} {who:<22}{ratio}{at}{note}")
    advisory = report.get("advisory") or []
    if advisory:
        lines.append("advisory (derived limits, not judged):")
        for a in advisory:
            flag = "within" if a["within"] else "exceeds"
            lines.append(f"  {a['check']:<20} {a['quantity']:<32} {a['joint'] or '':<22} ratio "
                         f"{_fmt(a['worst_ratio'], '.4g')} at {_fmt(a['time'], '.4g')} s ({flag})")
    return "\n".join(lines)
