"""Clearance: between the robot's own bodies (`self_collision`, rows built in geometry) and between
a swinging sole and the ground (`ground_clearance`, its margin ramped near the placements)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...core.errors import FieldError
from ...model.robot import Sole
from ...motion.rows import _fine_points, placement_instants
from ..options import term_option
from .base import INF, Block, _name, constraint
from .switches import swing_of


@constraint("self_collision")
def _self_collision(spec, ctx, path, terms):
    """Distance between the robot's own bodies (collision hulls) >= margin: geometry/constraint.py."""
    from ...geometry.constraint import collision_block

    from ...geometry import collision_model

    if collision_model(ctx.robot) is None:
        terms.notes.append(f"{_name(spec)}: robot '{ctx.robot.name}' has no collision shapes in its "
                           "URDF: self-collision is not constrained")
        return
    if term_option(spec, "rows") == "planes":
        from ...geometry.planes import plane_block

        block = plane_block(spec, ctx, forced=ctx.forced_pairs, points=_fine_points(spec, ctx, term_option(spec, "grid_factor")))
    else:
        block = collision_block(spec, ctx, path, linearization=ctx.linearization,
                                forced=ctx.forced_pairs)
    if block is not None:
        terms.blocks.append(block)
    else:
        terms.notes.append(f"{_name(spec)}: no pair of bodies comes within margin + activation along "
                           "the first iterate (pairs join when the dense check finds them close)")


PLACED = -1.0  # m: the clearance asked of a sole at an instant where it is placed (no row)


def clearance_ramp(s: float, placed: list, margin: float, ramp: float) -> float:
    """The clearance a swinging sole needs at s: `margin`, reduced to 0 within `ramp` (fraction
    of T) of the instants where it is placed, as the cube of the distance to them: a foot that
    lifts off at rest (zero velocity and acceleration) rises like the cube of time. At a
    placement itself the study's position and orientation equalities put the corners on the
    ground: rows there would repeat them (dependent active constraints, on which IPOPT's warm
    starts fall into restoration), so they ask for nothing (PLACED)."""
    if not placed:
        return margin
    gap = min(abs(s - p) for p in placed)
    if gap < 1e-9:
        return PLACED
    return margin * min(1.0, gap / ramp) ** 3 if ramp > 0 else margin


@constraint("ground_clearance")
def _ground_clearance(spec, ctx, path, terms):
    """Eq. (clearance): every corner of a non-support contact's sole stays at z >= margin(s)
    (world, ground z = 0) between the instants it is placed, with margin(s) = `clearance_ramp`,
    a per-point constant, so one compiled Function serves every point."""
    robot, setup = ctx.robot, ctx.setup
    names = spec.get("contacts")
    if names is None:
        names = [c for c in robot.contacts if c not in setup.always_contacts] if robot.floating_base else []
    if not names:
        terms.notes.append(f"{_name(spec)}: no contact of the robot swings in this motion")
        return
    margin = float(term_option(spec, "margin"))
    ramp = float(term_option(spec, "ramp"))
    for k, cname in enumerate(names):
        if cname not in robot.contacts:
            from ...core.errors import did_you_mean

            raise FieldError(path + ("contacts", k), f"robot '{robot.name}' has no contact '{cname}'"
                             + did_you_mean(str(cname), list(robot.contacts)))
        if cname in setup.always_contacts:
            raise FieldError(path + ("contacts", k), f"'{cname}' is a contact of this motion (on the "
                             "ground throughout): ground_clearance is for swinging contacts")
        contact = robot.contacts[cname]
        fid = contact.frame_id
        corners = contact.sole.corners()
        swing = swing_of(setup, cname)  # a phased contact: rows in its swing, placed at its switches
        if swing is None:
            heights = [ctx.reference_frame_placement(fid, w).act(c)[2] for w in ("initial", "final")
                       for c in corners]
            placed = placement_instants(ctx.config, contact.frame, min(heights[:4]) < 1e-3,
                                        min(heights[4:]) < 1e-3)
        else:
            placed = sorted(set(placement_instants(ctx.config, contact.frame, False, False)) | set(swing[1]))

        def rows(pt, pp, fid=fid, corners=corners):
            R, p = pt.frame_placement(fid)
            z = ca.vertcat(*[sum(R[2, i] * float(c[i]) for i in range(3)) + p[2] for c in corners])
            return z - pp[0]

        terms.blocks.append(Block(f"{_name(spec)}:{cname}", "ground_clearance", rows, np.zeros(4),
                                  np.full(4, INF), np.full(4, max(margin, 0.01)),
                                  labels=Sole.CORNERS,
                                  n_params=1,
                                  params=lambda s, placed=placed: np.array(
                                      [clearance_ramp(s, placed, margin, ramp)]),
                                  separate=True, points=_fine_points(spec, ctx, term_option(spec, "grid_factor")),
                                  key=f"{cname}|{margin:.9g}|{ramp:.9g}",
                                  window=None if swing is None else swing[0]))
