"""The dense check of a contact sequence, phase by phase (problem/phases.py): for each contact
active in some phases only, how far it moved in its stance, the wrench it carries in its swing
(zero by the layout: a check of the layout, not of the solve), how low its sole came in its swing,
and its sole's speed at lift-off and touch-down. Pinocchio numbers of the dense points
(`verify.verify.PointNumeric`)."""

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
        stance = [(pt, s) for pt, s in zip(points, s_dense) if setup.phases.active(c, s)]
        swing = [(pt, s) for pt, s in zip(points, s_dense) if not setup.phases.active(c, s)]
        entry = _stance_figures(problem, c, stance)
        entry.update(_swing_figures(problem, c, swing))
        lifts, lands = setup.phases.switches(c)
        fid = problem.robot.contacts[c].frame_id
        for key, instants in (("lift_off", lifts), ("touch_down", lands)):
            twists = [point_at(s).frame_velocity_world(fid) for s in instants]
            entry[f"{key}_speed"] = max((float(np.linalg.norm(v[:3])) for v in twists), default=None)
            entry[f"{key}_angular_speed"] = max((float(np.linalg.norm(v[3:])) for v in twists),
                                                default=None)
        out["contacts"][c] = entry
    return out


def _stance_figures(problem, contact: str, stance: list) -> dict:
    """Worst distance [m] and rotation [rad] of the contact from its placement in its stance."""
    import pinocchio as pin

    fid = problem.robot.contacts[contact].frame_id
    M0 = problem.setup.contact_placements[contact]
    drift, turn = 0.0, 0.0
    for pt, _ in stance:
        R, p = pt.frame_placement(fid)
        drift = max(drift, float(np.linalg.norm(p - M0.translation)))
        turn = max(turn, float(np.linalg.norm(pin.log3(M0.rotation.T @ R))))
    return {"drift": drift, "drift_rotation": turn}


def _swing_figures(problem, contact: str, swing: list) -> dict:
    """The largest wrench component [N, N m] the contact carries in its swing, and the lowest
    corner of its sole there [m] (world z, ground at 0)."""
    sole = problem.robot.contacts[contact]
    corners = sole.sole.corners()
    wrench, low = 0.0, None
    for pt, _ in swing:
        wrench = max(wrench, float(np.max(np.abs(pt.wrench(contact)))))
        R, p = pt.frame_placement(sole.frame_id)
        z = min(float((R @ np.asarray(c, float) + p)[2]) for c in corners)
        low = z if low is None else min(low, z)
    return {"swing_wrench": wrench, "min_swing_clearance": low}
