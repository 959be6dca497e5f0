"""Contacts at rest (`rest_contacts`): small internal forces and a CoP margin at the instants the
motion is at rest, relaxed to what a fixed posture allows on one contact."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..options import MOTION, option, term_option
from .base import INF, Block, _name, constraint


@constraint("rest_contacts")
def _rest_contacts(spec, ctx, path, terms):
    """At the instants the motion is at rest (rest_start / rest_end): each contact's tangential
    force within `tangential_ratio` of its normal force when two or more contacts share the load
    (the internal, self-cancelling part of the wrenches stays small), and every contact's CoP at
    least `cop_margin` of the sole's half-length (half-width) away from its edges."""
    motion = ctx.config.get("motion")
    instants = [s for s, key in ((0.0, "rest_start"), (1.0, "rest_end")) if option(motion, MOTION, key)]
    # with contact phases: the contacts on the ground at every rest instant
    contacts = [c for c in ctx.setup.contacts if c not in ctx.setup.phased_contacts
                or all(ctx.setup.phases.active(c, s) for s in instants)]
    if not instants or not contacts or not ctx.robot.floating_base:
        terms.notes.append(f"{_name(spec)}: the motion has no contact at rest (rest_start / rest_end)")
        return
    ratio = float(term_option(spec, "tangential_ratio"))
    frac = float(term_option(spec, "cop_margin"))
    weight = ctx.robot.total_mass * 9.81
    shared = len(contacts) > 1
    margins = {s: frac for s in instants}
    if not shared:  # one contact at rest in a given posture: its CoP is the CoM's, not a choice
        for s in instants:
            margins[s] = _fixed_rest_margin(spec, ctx, contacts[0], s, frac, terms)
    for cname in contacts:
        sole = ctx.robot.contacts[cname].sole
        hx, hy = 0.5 * (sole.x_pos + sole.x_neg), 0.5 * (sole.y_pos + sole.y_neg)

        def edges_at(s, sole=sole, hx=hx, hy=hy):
            m = margins[min(margins, key=lambda t: abs(t - s))]
            return np.array([sole.x_pos - m * hx, sole.x_neg - m * hx, sole.y_pos - m * hy,
                             sole.y_neg - m * hy])

        def rows(pt, pp, c=cname, z=sole.z_surf, shared=shared):
            f = pt.wrench(c)
            fx, fy, fz, mx, my = f[0], f[1], f[2], f[3], f[4]
            x_pos, x_neg, y_pos, y_neg = pp[0], pp[1], pp[2], pp[3]
            out = [-(my + z * fx) - x_pos * fz, (my + z * fx) - x_neg * fz,
                   (mx - z * fy) - y_pos * fz, -(mx - z * fy) - y_neg * fz]
            if shared:
                out.append((fx ** 2 + fy ** 2) / weight - ratio ** 2 * fz ** 2 / weight)
            return ca.vertcat(*out)

        n = 5 if shared else 4
        labels = ("cop_x_pos", "cop_x_neg", "cop_y_pos", "cop_y_neg") + (("tangential",) if shared else ())
        limit = np.array([weight * 0.1] * 4 + ([weight] if shared else []))
        terms.blocks.append(Block(f"{_name(spec)}:{cname}", "rest_contacts", rows, np.full(n, -INF),
                                  np.zeros(n), limit, at=tuple(instants), labels=labels,
                                  n_params=4, params=edges_at))


def _fixed_rest_margin(spec, ctx, cname: str, s: float, frac: float, terms) -> float:
    """The CoP margin asked at rest instant s on the only contact: `frac`, unless the posture there
    is given (not free) and its static CoP (the CoM's projection along the sole's normal) has less
    room; then that room (what the posture allows), with a note: no motion can move the CoP of a
    robot standing still on one foot in a fixed posture, so asking more is infeasible by
    construction, not by the optimizer's fault. At the end of a motion that returns to the
    initial posture it chose (free_initial), 0: the start's row holds the margin."""
    import pinocchio as pin

    motion = ctx.config.get("motion")
    free_initial = bool(option(motion, MOTION, "free_initial"))
    final = option(motion, MOTION, "final_posture")
    if s == 1.0 and free_initial and final == "initial":
        # it ends at rest in the posture it chose to start in, whose row (s = 0) asks the margin
        # of the same CoP, so this row only keeps it on the sole (asking the margin twice sent
        # the kick on another path: 180 instead of 128 first-stage iterations, its forearm into
        # the pelvis at the end)
        return 0.0
    if (s == 0.0 and free_initial) or (s == 1.0 and final == "free"):
        return frac
    q = ctx.initial_q if s == 0.0 else ctx.final_q
    model, data = ctx.robot.model, ctx.robot.model.createData()
    com = pin.centerOfMass(model, data, q)
    pin.framesForwardKinematics(model, data, q)
    contact = ctx.robot.contacts[cname]
    local = data.oMf[contact.frame_id].actInv(com)
    sole = contact.sole
    hx, hy = 0.5 * (sole.x_pos + sole.x_neg), 0.5 * (sole.y_pos + sole.y_neg)
    room = min((sole.x_pos - local[0]) / hx, (local[0] + sole.x_neg) / hx,
               (sole.y_pos - local[1]) / hy, (local[1] + sole.y_neg) / hy)
    if room >= frac:
        return frac
    relaxed = max(0.0, room - 0.01)
    which = "initial" if s == 0.0 else "final"
    if room < 0:
        terms.notes.append(f"{_name(spec)}: the {which} posture cannot stand still on '{cname}' "
                           f"alone: its CoM projects outside the sole ({-room:.0%} of the half-size "
                           f"beyond the edge); the problem is infeasible as posed (a posture that "
                           f"stands on it, or free_initial: true, lets the optimizer choose)")
        return 0.0
    terms.notes.append(f"{_name(spec)}: the {which} posture stands on '{cname}' alone with its CoP "
                       f"{room:.0%} of the sole's half-size from the edge (cop_margin {frac:.0%}): "
                       f"the margin at t/T={s:g} is {relaxed:.0%}, what the posture allows")
    return relaxed
