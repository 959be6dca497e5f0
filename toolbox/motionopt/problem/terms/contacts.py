"""Contacts: stability of each contact's wrench (paper eq. 6: friction cone, no take-off, CoP in the
sole) and the closure of extra contacts (they stay where they are)."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...core.errors import FieldError
from ..options import term_option
from .base import INF, Block, Terms, _name, constraint
from .switches import closure_band, phased_stability, stance_window, switch_blocks


# |mz| <= TORSION_ARM mu min(half-length, half-width) fz: the torsional friction of a pressure
# spread evenly over the disc inscribed in the sole (2/3 mu fz R), below what the whole rectangle
# or its corners give. Held by phased contacts: in double support the two soles' yaw moments are
# internal, and on legs without a hip yaw joint nothing else bounds them (the mini kick from
# standing exported +-52 kN m on a 27 kg robot); elsewhere the dynamics fix the moment.
TORSION_ARM = 2.0 / 3.0


@constraint("contact_stability")
def _contact_stability(spec, ctx, path, terms):
    """Eq. 6 per contact: friction cone (squared form), no take-off (fz >= fz_min), CoP in the sole."""
    names = spec.get("contacts") or list(ctx.setup.contacts)
    fz_min = float(term_option(spec, "fz_min"))
    weight = ctx.robot.total_mass * 9.81
    for k, cname in enumerate(names):
        if cname not in ctx.setup.contacts:
            raise FieldError(path + ("contacts", k), f"'{cname}' is not a contact of this motion "
                             f"(motion.contacts: {', '.join(ctx.setup.contacts)})")
        contact = ctx.robot.contacts[cname]
        mu = float(spec.get("mu") or contact.mu)
        sole = contact.sole
        # a margin for the stabilizer (and for the refinement tolerance between points): the CoP
        # stays in the sole rectangle scaled by sole_scale about the sole frame's origin
        scale = float(term_option(spec, "sole_scale"))
        edges = tuple(scale * e for e in (sole.x_pos, sole.x_neg, sole.y_pos, sole.y_neg))

        def rows(pt, c=cname, mu=mu, z=sole.z_surf, edges=edges):
            f = pt.wrench(c)
            fx, fy, fz, mx, my = f[0], f[1], f[2], f[3], f[4]
            x_pos, x_neg, y_pos, y_neg = edges
            # CoP: px = -(my + z fx)/fz in [-x_neg, x_pos]; py = (mx - z fy)/fz in [-y_neg, y_pos]
            return ca.vertcat(
                (fx ** 2 + fy ** 2) / weight - mu ** 2 * fz ** 2 / weight,
                fz,
                -(my + z * fx) - x_pos * fz,
                (my + z * fx) - x_neg * fz,
                (mx - z * fy) - y_pos * fz,
                -(mx - z * fy) - y_neg * fz,
            )

        lb = np.array([-INF, fz_min, -INF, -INF, -INF, -INF])
        ub = np.array([0.0, INF, 0.0, 0.0, 0.0, 0.0])
        limit = np.array([weight, weight, weight * 0.1, weight * 0.1, weight * 0.1, weight * 0.1])
        block = Block(f"{_name(spec)}:{cname}", "contact_stability", rows, lb, ub, limit,
                      labels=("friction_cone", "no_take_off", "cop_x_pos", "cop_x_neg",
                              "cop_y_pos", "cop_y_neg"))
        if cname in ctx.setup.phased_contacts:  # in its stance only (contact phases)
            block = phased_stability(block, ctx, cname, fz_min, TORSION_ARM * mu * min(edges))
        terms.blocks.append(block)


def closure_blocks(ctx, terms: Terms):
    """Extra contacts stay where they are: position and orientation equalities at every point
    (a phased contact: at the points of its stance, within CLOSURE_BAND, and its touch-down
    twist bounded: `switches.switch_blocks`)."""
    for cname in ctx.setup.extra_contacts:
        if cname in ctx.setup.closed_contacts:
            continue  # its leg's joints are computed to hold it: nothing to constrain
        fid = ctx.robot.contacts[cname].frame_id
        M0 = ctx.setup.contact_placements[cname]

        def expr(pt, fid=fid, R0=ca.DM(M0.rotation), p0=ca.DM(M0.translation)):
            R, p = pt.frame_placement(fid)
            E = ca.mtimes(R0.T, R)
            return ca.vertcat(p - p0, 0.5 * (E[2, 1] - E[1, 2]), 0.5 * (E[0, 2] - E[2, 0]),
                              0.5 * (E[1, 0] - E[0, 1]))

        # a phased contact: within a band (switches.CLOSURE_BAND), not below the ground
        band = closure_band(ctx, cname)
        terms.blocks.append(Block(f"closure:{cname}", "contact_closure", expr, band[0], band[1],
                                  np.array([1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3]),
                                  labels=("x", "y", "z", "rx", "ry", "rz"),
                                  window=stance_window(ctx, cname)))
    switch_blocks(ctx, terms)
