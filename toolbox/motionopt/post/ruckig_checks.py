"""Jerk-limited transitions (ruckig) to and from the motion, and a jerk check of sampled references.

Limits are a `KinematicLimits` value (v_max, a_max, j_max per joint, symmetric). Defaults come from
the robot's no-load speeds, in the same units for revolute [rad] and prismatic [m] joints:

===================  =========================  ==========================================
use                  velocity                   acceleration / jerk
===================  =========================  ==========================================
check_jerk (motion)  qd_max                     a = the accel_limits option, else derived
                                                u_max / max M_jj (advisory); j = the
                                                jerk_limits option, else a / 0.05 s (advisory)
transition (rest)    0.5 qd_max                 a = 0.5 qd_max / 0.5 s, j = a / 0.1 s
===================  =========================  ==========================================

`KinematicLimits.from_robot(robot, velocity_fraction=..., accel=..., accel_time=..., jerk_time=...)`
builds other sets; every post-processing option that sets them is listed in docs/post.md.

`transition` uses the community edition of ruckig (state to state, no intermediate waypoints):
`Ruckig(dofs, dt)` and `calculate(input, trajectory)` once, then `Trajectory.at_time` at every
control period. `DurationDiscretization.Discrete` makes the duration a whole number of periods, so
the last sample is the requested target; `Synchronization.Phase` keeps rest-to-rest transitions on a
straight line in joint space (ruckig falls back to time synchronization otherwise). Ruckig rejects a
target velocity or acceleration outside the limits (RuckigError); that is returned as a status,
not raised.

`check_jerk` differentiates the sampled positions, segment by segment at the sample rate, as a
controller receiving them would: v_k = (q_k+1 - q_k) / dt_k, a the difference of v over the mean of
the two periods, j the difference of a over the period between them. With `hold=True` the motion is
preceded and followed by the robot holding its first and last sample (3 samples each), so a motion
that does not start and end at rest with zero acceleration shows its jump.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .limits import DEFAULT_TOL, worst
from .resample import sample_period

QUANTITIES = ("velocity", "acceleration", "jerk")
REST_SNAP = 1e-9  # velocities / accelerations below this fraction of their limit are exactly zero


@dataclass(frozen=True)
class KinematicLimits:
    """Symmetric per-joint limits, shape (n,): velocity, acceleration, jerk (SI, rad or m)."""

    v_max: np.ndarray
    a_max: np.ndarray
    j_max: np.ndarray

    def __post_init__(self):
        shapes = {np.shape(self.v_max), np.shape(self.a_max), np.shape(self.j_max)}
        if len(shapes) != 1:
            raise ValueError(f"KinematicLimits: shapes differ {shapes}")
        for name in ("v_max", "a_max", "j_max"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if np.any(~np.isfinite(arr)) or np.any(arr <= 0):
                raise ValueError(f"KinematicLimits.{name} must be finite and > 0, got {arr}")
            object.__setattr__(self, name, arr)

    @classmethod
    def from_robot(cls, robot, *, velocity_fraction: float = 1.0, accel=None, accel_time: float = 0.25,
                   jerk_time: float = 0.05) -> "KinematicLimits":
        """v = fraction * qd_max; a = accel or v / accel_time; j = a / jerk_time."""
        v = velocity_fraction * np.asarray(robot.actuators.qd_max, dtype=float)
        a = np.broadcast_to(np.asarray(accel, dtype=float), v.shape).copy() if accel is not None \
            else v / accel_time
        return cls(v, a, a / jerk_time)

    @classmethod
    def for_transitions(cls, robot) -> "KinematicLimits":
        """Default transition limits: half the no-load speed, reached in 0.5 s, jerk time 0.1 s."""
        return cls.from_robot(robot, velocity_fraction=0.5, accel_time=0.5, jerk_time=0.1)

    @classmethod
    def coerce(cls, limits, n: int | None = None) -> "KinematicLimits":
        if isinstance(limits, cls):
            out = limits
        elif isinstance(limits, dict):
            keys = {"v_max", "a_max", "j_max"}
            if set(limits) != keys:
                raise ValueError(f"limits mapping needs exactly {sorted(keys)}, got {sorted(limits)}")
            shape = (n,) if n is not None else np.shape(limits["v_max"])
            out = cls(*(np.broadcast_to(np.asarray(limits[k], float), shape).copy()
                        for k in ("v_max", "a_max", "j_max")))
        else:
            raise TypeError(f"limits must be KinematicLimits or a mapping, got {type(limits).__name__}")
        if n is not None and out.v_max.shape != (n,):
            raise ValueError(f"limits have shape {out.v_max.shape}, expected ({n},)")
        return out

    def as_dict(self, names) -> dict:
        return {k: dict(zip(names, getattr(self, k).tolist())) for k in ("v_max", "a_max", "j_max")}


def _state(state, n: int):
    """(q, qd, qdd) from an array (a rest posture) or a mapping with q and optional qd, qdd."""
    if isinstance(state, dict):
        q = np.array(state["q"], dtype=float)  # copies: the caller's arrays stay untouched
        qd = np.array(state.get("qd", np.zeros(n)), dtype=float)
        qdd = np.array(state.get("qdd", np.zeros(n)), dtype=float)
    else:
        q, qd, qdd = np.array(state, dtype=float), np.zeros(n), np.zeros(n)
    for name, arr in (("q", q), ("qd", qd), ("qdd", qdd)):
        if arr.shape != (n,):
            raise ValueError(f"transition state {name} has shape {arr.shape}, expected ({n},)")
    return q, qd, qdd


def transition(robot, from_state, to_state, limits: KinematicLimits | dict | None = None, *,
               rate: float = 200.0, position_limits: bool = True, tol: float = DEFAULT_TOL) -> dict:
    """Jerk-limited state-to-state transition, sampled at `rate` [Hz].

    Parameters
    ----------
    robot : RobotModel
        Joint names, position limits (ruckig min/max_position when `position_limits`), qd_max.
    from_state, to_state : array (n,) or mapping {"q", "qd", "qdd"}
        An array is a rest posture (zero velocity and acceleration).
    limits : KinematicLimits or {"v_max", "a_max", "j_max"}
        Default `KinematicLimits.for_transitions(robot)`.

    Returns
    -------
    dict
        {"status": "ok" | ruckig's error, "message", "duration" [s], "rate", "joint_names",
        "t" (M,), "q", "qd", "qdd", "jerk" (M, n) (jerk: finite difference of qdd), "limits",
        "check": worst ratios to v/a/j at the samples}. Arrays are numpy; `jsonsafe.json_safe` drops
        them to lists.
    """
    from ruckig import (DurationDiscretization, InputParameter, Result, Ruckig, RuckigError,
                        Synchronization, Trajectory)

    n = robot.n_joints
    limits = KinematicLimits.for_transitions(robot) if limits is None else KinematicLimits.coerce(limits, n)
    q0, v0, a0 = _state(from_state, n)
    q1, v1, a1 = _state(to_state, n)
    # A motion at rest to solver precision (|qd| ~ 1e-15) is at rest: ruckig's phase
    # synchronization needs exact zeros, otherwise it silently falls back to time synchronization
    # and the rest-to-rest transition leaves the straight line (measured on the lift: 0.045 rad).
    for arr, lim in ((v0, limits.v_max), (v1, limits.v_max), (a0, limits.a_max), (a1, limits.a_max)):
        arr[np.abs(arr) <= REST_SNAP * lim] = 0.0
    dt = 1.0 / float(rate)
    base = {"rate": float(rate), "joint_names": list(robot.joint_names),
            "limits": limits.as_dict(robot.joint_names)}
    inp = InputParameter(n)
    inp.current_position, inp.current_velocity = q0.tolist(), v0.tolist()
    inp.current_acceleration = a0.tolist()
    inp.target_position, inp.target_velocity = q1.tolist(), v1.tolist()
    inp.target_acceleration = a1.tolist()
    inp.max_velocity = limits.v_max.tolist()
    inp.max_acceleration = limits.a_max.tolist()
    inp.max_jerk = limits.j_max.tolist()
    if position_limits:
        inp.min_position = robot.lower.tolist()
        inp.max_position = robot.upper.tolist()
    inp.synchronization = Synchronization.Phase
    inp.duration_discretization = DurationDiscretization.Discrete
    otg = Ruckig(n, dt)
    traj = Trajectory(n)
    try:
        result = otg.calculate(inp, traj)
    except RuckigError as exc:
        return {**base, "status": "invalid_input", "message": str(exc).strip(), "duration": None}
    except ValueError as exc:  # an error code the Python binding's Result enum does not know (-101)
        return {**base, "status": "ruckig_error", "message": str(exc).strip(), "duration": None}
    if result not in (Result.Working, Result.Finished):
        return {**base, "status": str(result), "message": "ruckig could not compute the transition",
                "duration": None}
    duration = float(traj.duration)
    m = int(round(duration / dt))
    t = np.arange(m + 1) * dt
    q = np.zeros((m + 1, n))
    qd = np.zeros((m + 1, n))
    qdd = np.zeros((m + 1, n))
    for k, tk in enumerate(t):
        p, v, a = traj.at_time(min(tk, duration))
        q[k], qd[k], qdd[k] = p, v, a
    # The requested states exactly (ruckig reaches them to ~1e-8 at the duration).
    q[0], qd[0], qdd[0] = q0, v0, a0
    q[-1], qd[-1], qdd[-1] = q1, v1, a1
    jerk, check = transition_check(robot, t, q, qd, qdd, limits, tol)
    out = {**base, "status": "ok", "message": "", "duration": duration, "t": t, "q": q, "qd": qd,
           "qdd": qdd, "jerk": jerk, "check": check}
    if not (np.any(v0) or np.any(a0) or np.any(v1) or np.any(a1)):
        out["straightness"] = straightness(q, q0, q1)
    return out


def straightness(q, q0, q1) -> float:
    """Largest distance [rad or m, per joint] of the samples q from the segment q0 -> q1."""
    d = np.asarray(q1, float) - np.asarray(q0, float)
    dd = float(d @ d)
    if dd == 0.0:
        return float(np.max(np.abs(q - q0))) if len(q) else 0.0
    lam = ((q - q0) @ d) / dd
    return float(np.max(np.abs(q - q0 - lam[:, None] * d)))


def transition_check(robot, t, q, qd, qdd, limits: KinematicLimits, tol: float = DEFAULT_TOL,
                     columns=None):
    """(jerk, check) of a sampled transition: jerk = finite difference of qdd; worst ratios of
    velocity, acceleration, jerk to `limits` (only the joint indices `columns`, default all: the
    joints ruckig planned) and of the joint range (all joints), at the samples."""
    jerk = np.zeros_like(q)
    if len(t) >= 2:
        jerk[1:] = np.diff(qdd, axis=0) / np.diff(t)[:, None]
    names = list(robot.joint_names)
    cols = np.arange(len(names)) if columns is None else np.asarray(columns, dtype=int)
    sub = [names[j] for j in cols]
    check = {
        "velocity": worst(np.abs(qd[:, cols]) / limits.v_max[cols], sub, t, tol),
        "acceleration": worst(np.abs(qdd[:, cols]) / limits.a_max[cols], sub, t, tol),
        "jerk": worst(np.abs(jerk[:, cols]) / limits.j_max[cols], sub, t, tol),
    }
    centre = 0.5 * (robot.upper + robot.lower)
    half = 0.5 * (robot.upper - robot.lower)
    check["joint_position"] = worst(np.abs(q - centre) / half, names, t, tol)
    for entry in check.values():
        entry.pop("per", None)
    check["ok"] = all(entry["ok"] for entry in check.values())
    return jerk, check


def finite_differences(t: np.ndarray, q: np.ndarray):
    """Segment velocities, accelerations and jerks of sampled positions, with their times.

    Returns ((v, tv), (a, ta), (j, tj)): v has N-1 rows at segment mid-times, a N-2 rows at the
    interior samples, j N-3 rows at the middle segments.
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    h = np.diff(t)
    v = np.diff(q, axis=0) / h[:, None]
    tv = 0.5 * (t[1:] + t[:-1])
    a = np.diff(v, axis=0) / (0.5 * (h[1:] + h[:-1]))[:, None] if len(v) > 1 else np.zeros((0, q.shape[1]))
    ta = t[1:-1]
    j = np.diff(a, axis=0) / h[1:-1][:, None] if len(a) > 1 else np.zeros((0, q.shape[1]))
    tj = tv[1:-1]
    return (v, tv), (a, ta), (j, tj)


def check_jerk(reference, limits: KinematicLimits | dict, *, tol: float = DEFAULT_TOL, hold: bool = False,
               joint_names=None, advisory=()) -> dict:
    """Velocity, acceleration and jerk of the sampled positions against `limits`, segment by segment.

    Parameters
    ----------
    reference : Reference, or any object / mapping with t (N,) and q (N, n)
    limits : KinematicLimits or {"v_max", "a_max", "j_max"}
    hold : bool
        Hold the first and last sample for 3 periods before and after (the robot at rest around it).
    advisory : iterable of "velocity" | "acceleration" | "jerk"
        Quantities whose limits are not the robot's (derived): reported under "advisory" with
        `within` instead of `ok`, left out of `ok`.

    Returns
    -------
    dict
        {"ok", "tol", "rate", "hold", "velocity", "acceleration", "jerk", "advisory": {...}}: each
        with worst_ratio, at (joint), time, index (row of the difference: segment for velocity,
        sample for the others) and per (joint -> worst ratio); an advisory quantity is under
        "advisory" instead of at the top.
    """
    advisory = tuple(advisory)
    for key in advisory:
        if key not in QUANTITIES:
            raise ValueError(f"check_jerk: unknown advisory quantity '{key}' (one of {QUANTITIES})")
    get = (lambda k: reference[k]) if isinstance(reference, dict) else (lambda k: getattr(reference, k))
    t = np.asarray(get("t"), dtype=float)
    q = np.asarray(get("q"), dtype=float)
    names = list(joint_names if joint_names is not None else get("joint_names"))
    limits = KinematicLimits.coerce(limits, q.shape[1])
    if hold:
        dt0, dt1 = t[1] - t[0], t[-1] - t[-2]
        t = np.concatenate([t[0] - dt0 * np.arange(3, 0, -1), t, t[-1] + dt1 * np.arange(1, 4)])
        q = np.concatenate([np.repeat(q[:1], 3, axis=0), q, np.repeat(q[-1:], 3, axis=0)])
    if len(t) < 4:
        return {"ok": False, "status": "too few samples", "samples": int(len(t)), "tol": tol,
                "hold": bool(hold), "limits": limits.as_dict(names)}
    (v, tv), (a, ta), (j, tj) = finite_differences(t, q)
    out = {
        "tol": tol,
        "rate": 1.0 / sample_period(t),
        "hold": bool(hold),
        "velocity": worst(np.abs(v) / limits.v_max, names, tv, tol),
        "acceleration": worst(np.abs(a) / limits.a_max, names, ta, tol),
        "jerk": worst(np.abs(j) / limits.j_max, names, tj, tol),
        "limits": limits.as_dict(names),
        "advisory": {},
    }
    for key in advisory:
        entry = out.pop(key)
        entry["within"] = entry.pop("ok")
        out["advisory"][key] = entry
    out["ok"] = bool(all(out[key]["ok"] for key in QUANTITIES if key not in advisory))
    return out


def chain(parts, joint_names) -> dict:
    """Concatenate sampled pieces {t, q} end to start (the shared sample once) on one time axis."""
    t_all, q_all = [], []
    offset = 0.0
    for i, part in enumerate(parts):
        t = np.asarray(part["t"], dtype=float)
        q = np.asarray(part["q"], dtype=float)
        t = t - t[0] + offset
        if i > 0:
            t, q = t[1:], q[1:]
        t_all.append(t)
        q_all.append(q)
        offset = t[-1] if len(t) else offset
    return {"t": np.concatenate(t_all), "q": np.concatenate(q_all), "joint_names": list(joint_names)}
