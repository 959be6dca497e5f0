"""The post stage's options: `PostOptions`, their parsers, and their check when a study loads.

`PostOptions` holds what `post_process` accepts; `resolve_options(options, robot)` turns a mapping
into one with every value parsed for the robot (limits as arrays, `transition_payload` as a
mapping), so the stage's steps read plain values. `option_problems(checks)` checks what needs no
robot (types, ranges, keywords) and runs inside the study schema; `robot_option_problems(checks,
robot)` checks joint, contact and posture names and per-joint counts, run with the other robot
names (study/checks.py). Both reuse the stage's own parsers (`_limit_option`, `_payload_option`,
`_rest_posture`), so what loads is what the post stage accepts. Ranges bound what a value can
cost: a transition at a millionth of the joints' speed would be sampled for days.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from difflib import get_close_matches

import numpy as np

from ..core.errors import UserError
from ..core.limits import LIMITS
from .limits import DEFAULT_TOL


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


def resolve_options(options, robot, robot_without_payload=None) -> PostOptions:
    """`options` (None, a mapping or PostOptions) with every value parsed for `robot`: the limit
    options as None, "derived", False or arrays, `transition_payload` as {to_start, from_end}, the
    motion's jerk-check numbers checked > 0; and the payload-free robot checked to be the same
    robot. One-line errors name the option."""
    opt = PostOptions.coerce(options)
    opt = replace(opt, accel_limits=_limit_option(opt.accel_limits, robot, "accel_limits", allow_false=True),
                  jerk_limits=_limit_option(opt.jerk_limits, robot, "jerk_limits"),
                  transition_payload=_payload_option(opt.transition_payload))
    if robot_without_payload is not None:
        _check_same_robot(robot, robot_without_payload)
    for name in ("jerk_time", "jerk_velocity_fraction") + (("jerk_accel_time",) if opt.jerk_accel_time
                                                           is not None else ()):
        value = getattr(opt, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and value > 0):
            raise UserError(f"must be a number > 0, got {value!r}", field=f"post.{name}")
    return opt


def _check_same_robot(robot, other):
    """The payload-free robot must be the same robot (joints, contacts) as the one optimized."""
    if (list(other.joint_names) != list(robot.joint_names) or set(other.contacts) != set(robot.contacts)
            or other.floating_base != robot.floating_base):
        raise UserError(f"the payload-free robot '{other.name}' does not have the joints and contacts "
                        f"of robot '{robot.name}'", field="post.robot_without_payload")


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


def _rest_posture(robot, option):
    """(name, joint values) of the transitions' rest posture; (None, None) for a robot without
    postures when none is given."""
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


# (low, high) of the number options, both included; None: unbounded on that side.
_NUMBERS = {
    "tol": (1e-9, 1.0),
    "c_r": (1e-6, 1e9),
    "transition_velocity_fraction": (1e-3, 1.0),
    "transition_accel_time": (1e-3, 60.0),
    "transition_jerk_time": (1e-3, 60.0),
    "jerk_velocity_fraction": (1e-3, 10.0),
    "jerk_accel_time": (1e-3, 60.0),
    "jerk_time": (1e-3, 60.0),
}
_BOOLS = ("friction", "toppra", "time_optimal_check", "transitions", "geometry")
# every option a study may set has a value check here (tests/test_hostile_inputs.py holds new
# PostOptions fields to that)
CHECKED = frozenset(_NUMBERS) | frozenset(_BOOLS) | {
    "toppra_gridpoints", "accel_limits", "jerk_limits", "support", "others", "rest_posture",
    "transition_contacts", "transition_payload"}
_NULLABLE = ("support", "others", "friction", "c_r", "jerk_accel_time", "accel_limits", "jerk_limits",
             "rest_posture", "transition_payload")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _names(value, what: str) -> str | None:
    if isinstance(value, str) and value:
        return None
    if isinstance(value, list) and value and all(isinstance(v, str) and v for v in value):
        return None
    return f"got {value!r} (expected {what})"


def _limit_shape(value, allow_false: bool) -> str | None:
    """Robot-free shape of accel_limits / jerk_limits (the counts and names need the robot)."""
    words = "a number > 0, one per joint, {joint: value}, 'derived' or null" + (
        " or false" if allow_false else "")
    if value is False and allow_false or value == "derived":
        return None
    if _is_number(value):
        return None if value > 0 else f"got {value!r} (expected {words})"
    if isinstance(value, list) and value and all(_is_number(v) for v in value):
        return None if all(v > 0 for v in value) else f"got {value!r} (expected limits > 0)"
    if isinstance(value, dict) and value and all(isinstance(k, str) for k in value):
        bad = [k for k, v in value.items() if not _is_number(v) or v <= 0]
        return f"{bad[0]}: got {value[bad[0]]!r} (expected a number > 0)" if bad else None
    return f"got {value!r} (expected {words})"


def option_problems(checks: dict) -> list[tuple[tuple, str]]:
    """(sub-path under post.checks, message) for every value that no robot could make valid."""
    out = []
    for key, value in checks.items():
        path = (key,)
        if value is None:
            if key not in _NULLABLE:
                out.append((path, "got null (expected a value; leave the option out for its default)"))
            continue
        if key in _NUMBERS:
            lo, hi = _NUMBERS[key]
            if not _is_number(value) or not lo <= value <= hi:
                out.append((path, f"got {value!r} (expected a number in [{lo:g}, {hi:g}])"))
        elif key in _BOOLS:
            if not isinstance(value, bool):
                out.append((path, f"got {value!r} (expected true or false)"))
        elif key == "toppra_gridpoints":
            cap = LIMITS["toppra_gridpoints"].value()
            if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= cap:
                out.append((path, f"got {value!r} (expected an integer in [2, {cap}]; "
                                  f"{LIMITS['toppra_gridpoints'].hint()})"))
        elif key in ("accel_limits", "jerk_limits"):
            problem = _limit_shape(value, allow_false=key == "accel_limits")
            if problem:
                out.append((path, problem))
        elif key == "support":
            if not isinstance(value, str) or not value:
                out.append((path, f"got {value!r} (expected a contact name)"))
        elif key == "others":
            if not (isinstance(value, list) and all(isinstance(v, str) and v for v in value)):
                out.append((path, f"got {value!r} (expected a list of contact names)"))
        elif key == "rest_posture":
            if not (isinstance(value, str) and value or isinstance(value, list) and value
                    and all(_is_number(v) for v in value)):
                out.append((path, f"got {value!r} (expected a posture name or one value per joint)"))
        elif key == "transition_contacts":
            problem = _names(value, "'stance', 'motion', a contact name or a list of them")
            if problem:
                out.append((path, problem))
        elif key == "transition_payload":
            try:
                _payload_option(value)
            except UserError as exc:
                out.append((path + _subfield(exc, "post.transition_payload"), _message(exc)))
    return out


def robot_option_problems(checks: dict, robot) -> list[tuple[tuple, str]]:
    """(sub-path under post.checks, message) for names and per-joint counts wrong for `robot`."""
    out = []
    for key in ("accel_limits", "jerk_limits"):
        if checks.get(key) is not None:
            try:
                _limit_option(checks[key], robot, key, allow_false=key == "accel_limits")
            except UserError as exc:
                out.append(((key,), _message(exc)))
    if checks.get("rest_posture") is not None:
        try:
            _rest_posture(robot, checks["rest_posture"])
        except (UserError, ValueError, TypeError) as exc:
            out.append((("rest_posture",), _message(exc) if isinstance(exc, UserError) else str(exc)))
    contacts = list(robot.contacts)
    named = []
    if isinstance(checks.get("support"), str):
        named.append((("support",), checks["support"]))
    for key in ("others", "transition_contacts"):
        value = checks.get(key)
        if isinstance(value, list):
            named += [((key, i), v) for i, v in enumerate(value) if isinstance(v, str)]
        elif key == "transition_contacts" and isinstance(value, str) and value not in ("stance", "motion"):
            named.append(((key,), value))
    from ..core.errors import did_you_mean

    for path, name in named:
        if name not in contacts:
            out.append((path, f"unknown contact '{name}' for robot '{robot.name}'" + did_you_mean(name, contacts)))
    return out


def _message(exc: UserError) -> str:
    """A UserError's message without its 'post.<option>: ' prefix (the caller locates it)."""
    text = str(exc)
    if exc.field and text.startswith(f"{exc.field}: "):
        return text[len(exc.field) + 2:]
    return text


def _subfield(exc: UserError, prefix: str) -> tuple:
    field = exc.field or ""
    return tuple(field[len(prefix) + 1:].split(".")) if field.startswith(prefix + ".") else ()
