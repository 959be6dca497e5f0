"""Which contacts a transition keeps on the ground, and where (`transition_stance`).

A transition from the rest posture to the motion's start (or back from its end) moves every joint
with ruckig; the feet that stay on the ground must not move, so the stage holds them by closure
(`physics.hold_contacts`). This module decides which ones, by the `transition_contacts` option.
"""

from __future__ import annotations

from difflib import get_close_matches

import numpy as np

from ..core.errors import UserError
from .physics import STANCE_MATCH_TOL, contact_placements, on_ground, support_placement


def transition_stance(robot, reference, at, rest, support, others, option):
    """Contacts held on the ground during the transition at end `at` (0 or -1) of the motion.

    option "stance": the motion's contacts plus every other contact of the robot whose sole lies
    flat on the support sole's plane at that end while the motion is at rest there (the kick's
    left foot: on the ground before the kick starts); "motion": the motion's contacts only; a list:
    those contacts (each must be on the ground there). A contact is held only where the rest
    posture puts it at the same place (a foot elsewhere would need a step). Returns (targets:
    contact -> world placement, info)."""
    if not robot.floating_base:
        return {}, {"contacts": [c for c in ((support,) if support else ()) + tuple(others)],
                    "rule": "fixed base: contact wrenches held at the motion's end values"}
    placement = support_placement(robot, reference, at, support)
    at_end = contact_placements(robot, support, placement, reference.q[at])
    at_rest_posture = contact_placements(robot, support, placement, rest)
    motion_at_rest = bool(np.max(np.abs(reference.qd[at])) <= 1e-6)
    ground = _ground(robot, support, at_end)
    wanted, rule = _wanted(robot, option, support, others, ground, at, motion_at_rest)
    targets, not_held = _held(wanted, others, at_end, at_rest_posture)
    info = {"contacts": [support] + list(targets), "rule": rule, "ground": ground}
    if not_held:
        info["not_held"] = not_held
    return targets, info


def _ground(robot, support, at_end) -> dict:
    """Every other contact: is its sole flat on the support sole's plane (height, angle)."""
    ground = {}
    for c in robot.contacts:
        if c == support:
            continue
        flat, height, angle = on_ground(at_end[support], at_end[c])
        ground[c] = {"on_ground": flat, "height": height, "angle": angle}
    return ground


def _wanted(robot, option, support, others, ground, at, motion_at_rest):
    """(contacts the option asks to hold besides the support, the rule as reported)."""
    if option in (None, "stance"):
        wanted = list(others) + [c for c in robot.contacts if c not in others and c != support
                                 and ground[c]["on_ground"] and motion_at_rest]
        rule = ("stance: the motion's contacts and every foot flat on the support sole's plane "
                f"(within {1e3 * 2e-3:g} mm, 0.02 rad) while the motion is at rest there")
        return wanted, rule
    if option == "motion":
        return list(others), "motion: the motion's own contacts"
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
    return [c for c in names if c != support], "given"


def _held(wanted, others, at_end, at_rest_posture):
    """(targets held where they are at the motion's end, the others with why they are not)."""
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
    return targets, not_held


def pin_log3(R):
    import pinocchio as pin

    return pin.log3(np.asarray(R, dtype=float))
