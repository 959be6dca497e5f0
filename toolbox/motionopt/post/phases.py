"""Contact phases in the post stage: which contacts are on the ground at each sample, and the
figures of a contact sequence phase by phase.

The phases come from `reference.meta["contact_phases"]` (`ContactPhases.describe`, written when
the reference was sampled) through `motion.contacts`, the same reading the exported table's
`contact:<name>` columns come from: post, the exports and the simulation agree on when a foot is
down. A single-phase reference has none: every function here then returns None or {} and the
checks run as they always did.

Per phase (`phase_figures`): the contacts on the ground, the largest drift of each from where its
stance began (the support: zero by construction; a phased foot: what the closure band and the
sampling between points let it move), the largest wrench of each contact in the air (zero by the
wrench layout), the lowest sole corner of each contact in the air above the floor, and at a
touch-down the sole's speed at that instant. The figures are `verify.phases`' functions, fed
with Pinocchio numbers of the reference's rows instead of the optimizer's dense points.
"""

from __future__ import annotations

import numpy as np

# what post calls a foot lighter than this share of the robot's weight: its CoP is undefined
# (fz -> 0 at a switch), so its CoP and friction ratios are taken against this force instead
LIGHT_LOAD = 1e-3
# tolerances of the per-phase verdict (post.json `phases.ok`)
AIR_WRENCH = 1e-6     # N, N m: a contact in the air carries nothing
DRIFT = 1e-3          # m: a foot on the ground stays where its stance began
TOUCH_DOWN_SPEED = 1e-2  # m/s: it lands without an impact


def ground_states(reference) -> dict[str, np.ndarray] | None:
    """contact -> (N,) bool, on the ground at each row (switch instants included), for a
    reference with contact phases; None for one set of supports."""
    if not reference.meta.get("contact_phases"):
        return None
    from ..motion.contacts import contact_states

    return {c: s > 0.5 for c, s in contact_states(reference).items()}


def air_at(reference, times) -> list[frozenset] | None:
    """Per time [s] of `reference`'s clock, the contacts in the air (a switch instant counts as on
    the ground); None without contact phases."""
    given = reference.meta.get("contact_phases")
    if not given:
        return None
    from ..motion.contacts import down_at

    ts = np.atleast_1d(np.asarray(times, float))
    down = down_at(given["phases"], ts)
    return [frozenset(c for c, on in down.items() if not on[k]) for k in range(len(ts))]


def retimed_phases(given: dict | None, s, t_new) -> dict | None:
    """The phases of a reference played along the timing law s(t_new) (s: the source's time from
    its start, increasing): each instant moved to the time the law reaches it."""
    if not given:
        return given
    s, t_new = np.asarray(s, float), np.asarray(t_new, float)
    t0 = float(given["phases"][0]["start"])

    def moved(x):
        return float(np.interp(float(x) - t0, s, t_new))

    return {**given, "phases": [{**p, "start": moved(p["start"]), "end": moved(p["end"])}
                                for p in given["phases"]],
            "switches": {c: {k: [moved(x) for x in v] for k, v in sw.items()}
                         for c, sw in (given.get("switches") or {}).items()}}


def phase_figures(reference, robot) -> dict:
    """post.json `phases`: the sequence and, per phase, its contacts' figures (module docstring);
    {} for one set of supports."""
    from ..motion.contacts import phases_of

    states = ground_states(reference)
    if states is None:
        return {}
    described = phases_of(reference)
    frames = {c: _frames(reference, robot, c) for c in reference.wrenches}
    out = [_one_phase(reference, robot, p, states, frames) for p in described["phases"]]
    ok = all(e["ok"] for e in out)
    return {"ok": ok, "support": described["support"], "switches": described["switches"],
            "phases": out, "tolerances": {"air_wrench": AIR_WRENCH, "drift": DRIFT,
                                          "touch_down_speed": TOUCH_DOWN_SPEED}}


def summary_of(figures: dict) -> list[dict]:
    """summary.json `post_phases`: per phase its name, verdict and the worst figure of each kind
    (drift of the contacts on the ground, wrench and lowest sole corner of those in the air,
    touch-down speed), None where the phase has none."""
    out = []
    for p in figures["phases"]:
        ground, air = p["ground"].values(), p["air"].values()
        lows = [a["min_swing_clearance"] for a in air if a["min_swing_clearance"] is not None]
        landing = [g["touch_down_speed"] for g in ground if g.get("touch_down_speed") is not None]
        out.append({"name": p["name"], "ok": p["ok"], "drift": max((g["drift"] for g in ground), default=None),
                    "air_wrench": max((a["swing_wrench"] for a in air), default=None),
                    "min_swing_clearance": min(lows, default=None),
                    "touch_down_speed": max(landing, default=None)})
    return out


def _one_phase(reference, robot, phase, states, frames) -> dict:
    """One phase's entry: its contacts on the ground (drift, light samples), in the air (wrench,
    lowest sole corner) and landing at its start (sole speed)."""
    from ..verify.phases import stance_figures, swing_figures, switch_speeds

    t = reference.t
    rows = (t >= phase["start"] - 1e-9) & (t <= phase["end"] + 1e-9)
    entry = {"name": phase["name"], "start": phase["start"], "end": phase["end"],
             "contacts": list(phase["contacts"]), "ground": {}, "air": {}}
    for c, (R, p, twist) in frames.items():
        if c in phase["contacts"]:
            start = _stance_start(t, states[c], int(np.argmax(rows)))
            fig = stance_figures(_se3(R[start], p[start]), zip(R[rows], p[rows]))
            if phase["start"] > t[0] + 1e-9 and not states[c][max(0, int(np.argmax(rows)) - 1)]:
                v = [np.array([np.interp(phase["start"], t, twist[:, i]) for i in range(6)])]
                fig.update(switch_speeds("touch_down", v))
            entry["ground"][c] = fig
        else:
            air = rows & ~states[c]
            entry["air"][c] = swing_figures(robot.contacts[c], reference.wrenches[c][air],
                                            zip(R[air], p[air]))
    entry["ok"] = _phase_ok(entry)
    return entry


def _phase_ok(entry) -> bool:
    good = all(a["swing_wrench"] <= AIR_WRENCH and (a["min_swing_clearance"] is None
                                                    or a["min_swing_clearance"] >= -1e-4)
               for a in entry["air"].values())
    for g in entry["ground"].values():
        good &= g["drift"] <= DRIFT
        good &= (g.get("touch_down_speed") or 0.0) <= TOUCH_DOWN_SPEED
    return bool(good)


def _stance_start(t, on, k: int) -> int:
    """The first row of the stance that row k belongs to (back while the contact is down)."""
    while k > 0 and on[k - 1]:
        k -= 1
    return k


def _se3(R, p):
    import pinocchio as pin

    return pin.SE3(np.asarray(R, float), np.asarray(p, float))


def _frames(reference, robot, contact):
    """(R (N, 3, 3), p (N, 3), world twist (N, 6) linear, angular) of the contact frame along the
    reference, by Pinocchio from its joints and base."""
    import pinocchio as pin

    model, data = robot.model, robot.new_data()
    fid = robot.contacts[contact].frame_id
    n = len(reference.t)
    R, p, twist = np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((n, 6))
    for k in range(n):
        q = robot.configuration(reference.q[k], reference.base_pose[k])
        v = np.zeros(model.nv)
        v[robot.v_index] = reference.qd[k]
        if robot.floating_base:
            v[:6] = reference.base_twist[k]
        pin.forwardKinematics(model, data, q, v)
        M = pin.updateFramePlacement(model, data, fid)
        R[k], p[k] = M.rotation, M.translation
        twist[k] = pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).vector
    return R, p, twist
