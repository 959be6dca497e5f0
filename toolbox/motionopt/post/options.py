"""Checking a study's `post.checks` values when the study loads, not after its solve.

`option_problems(checks)` checks what needs no robot (types, ranges, keywords) and runs inside the
study schema; `robot_option_problems(checks, robot)` checks joint, contact and posture names and
per-joint counts, run with the other robot names (study/checks.py). Both reuse the post stage's
own parsers (`post.report._limit_option`, `_payload_option`, `_rest_posture`), so what loads is
what the post stage accepts. Ranges bound what a value can cost: a transition at a millionth of
the joints' speed would be sampled for days.
"""

from __future__ import annotations

import math

from ..errors import UserError
from ..limits import LIMITS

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
    from .report import _payload_option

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
    from .report import _limit_option, _rest_posture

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
    from ..errors import did_you_mean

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
