"""The dense check of a contact sequence, phase by phase (problem/phases.py): for each contact
active in some phases only, how far it moved in its stance, the wrench it carries in its swing
(zero by the layout: a check of the layout, not of the solve), how low its sole came in its swing,
and its sole's speed at lift-off and touch-down. Pinocchio numbers of the dense points
(`verify.verify.PointNumeric`).

The figures themselves (`stance_figures`, `swing_figures`, `switch_speeds`) take plain
placements, wrenches and twists, so that the post stage computes the same figures from the
sampled reference (`post.phases`) instead of writing twins of them.
"""

from __future__ import annotations

import numpy as np


def contact_drift(problem, points, s_dense) -> tuple:
    """(worst distance [m], its s, worst rotation [rad]) of the extra contacts from their
    placements, at the dense points where each is on the ground (all of them but in a swing)."""
    import pinocchio as pin

    setup, robot = problem.setup, problem.robot
    drift, at, turn = 0.0, None, 0.0
    for c in setup.extra_contacts:
        fid = robot.contacts[c].frame_id
        M0 = setup.contact_placements[c]
        for pt, s in zip(points, s_dense):
            if setup.phases is not None and not setup.phases.active(c, float(s)):
                continue
            R, p = pt.frame_placement(fid)
            d = float(np.linalg.norm(p - M0.translation))
            if d > drift:
                drift, at = d, float(s)
            turn = max(turn, float(np.linalg.norm(pin.log3(M0.rotation.T @ R))))
    return drift, at, turn


def phase_report(problem, sol, points, s_dense, point_at) -> dict:
    """{"phases": the sequence with its times, "contacts": per phased contact its figures};
    empty for a motion of one set of supports. `point_at(s)`: a PointNumeric at s."""
    setup = problem.setup
    if setup.phases is None:
        return {}
    out = {"phases": setup.phases.describe(sol.T), "contacts": {}}
    for c in setup.phased_contacts:
        fid = problem.robot.contacts[c].frame_id
        stance = [pt.frame_placement(fid) for pt, s in zip(points, s_dense) if setup.phases.active(c, s)]
        swing = [pt for pt, s in zip(points, s_dense) if not setup.phases.active(c, s)]
        entry = stance_figures(setup.contact_placements[c], stance)
        entry.update(swing_figures(problem.robot.contacts[c], [pt.wrench(c) for pt in swing],
                                   [pt.frame_placement(fid) for pt in swing]))
        lifts, lands = setup.phases.switches(c)
        for key, instants in (("lift_off", lifts), ("touch_down", lands)):
            entry.update(switch_speeds(key, [point_at(s).frame_velocity_world(fid) for s in instants]))
        out["contacts"][c] = entry
    return out


def stance_figures(M0, placements) -> dict:
    """Worst distance [m] and rotation [rad] of a contact frame from its placement `M0`
    (pinocchio SE3) over `placements` [(R, p)] where it is on the ground."""
    import pinocchio as pin

    drift, turn = 0.0, 0.0
    for R, p in placements:
        drift = max(drift, float(np.linalg.norm(np.asarray(p, float) - M0.translation)))
        turn = max(turn, float(np.linalg.norm(pin.log3(M0.rotation.T @ np.asarray(R, float)))))
    return {"drift": drift, "drift_rotation": turn}


def swing_figures(contact, wrenches, placements) -> dict:
    """The largest wrench component [N, N m] a contact carries in its swing (`wrenches`), and
    the lowest corner of its sole there [m] (world z, ground at 0) from the contact frame's
    `placements` [(R, p)]; None without a swing sample."""
    corners = np.asarray(contact.sole.corners(), float)
    wrench, low = 0.0, None
    for w in wrenches:
        wrench = max(wrench, float(np.max(np.abs(np.asarray(w, float)))))
    for R, p in placements:
        z = float(np.min(corners @ np.asarray(R, float)[2] + np.asarray(p, float)[2]))
        low = z if low is None else min(low, z)
    return {"swing_wrench": wrench, "min_swing_clearance": low}


def switch_speeds(key: str, twists) -> dict:
    """`<key>_speed` and `<key>_angular_speed`: the largest linear [m/s] and angular [rad/s]
    speed of the contact frame's world twists (linear, angular) at its switch instants (None:
    no such switch)."""
    return {f"{key}_speed": max((float(np.linalg.norm(np.asarray(v)[:3])) for v in twists), default=None),
            f"{key}_angular_speed": max((float(np.linalg.norm(np.asarray(v)[3:])) for v in twists),
                                        default=None)}
