"""Contact sequences in the terms: where a phased contact's rows hold (problem/phases.py).

A contact active in some phases only gets its contact rows inside its stance (without the switch
instants, where its wrench is zero by the layout), its closure rows over its stance (the switch
instants included: it is placed there; within CLOSURE_BAND), a zero sole twist at each
touch-down (an impact-free landing) and the sole above the floor in its swing (ground_clearance,
with the switches as its placements).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ...problem.phases import EPS
from ..options import DISCRETIZATION, MOTION, option
from .base import INF, Block


# A phased contact's closure rows hold within this band (m, rad) rather than as equalities: at
# the points of a stance its joints have fewer free spline coefficients than conditions (the
# stance's points and its touch-down velocity), so equalities there are nearly dependent (LICQ
# fails: on the mini kick from standing, 5 of 35 at the guess, 18 of 48 with the yaw rows of
# legs without hip yaw), and IPOPT ran 500 iterations with inertia corrections of 1e5-1e8
# without converging, the kinematic rows alone too; within the band (an interior: MFCQ holds)
# the kinematic rows converge in 22 iterations (docs/formulation.md, section 4).
CLOSURE_BAND = 1e-4
SWITCH_SPEED = 3e-4  # m/s, rad/s per component: the switch twist's band (norm <= 0.52 mm/s)


def closure_band(ctx, cname: str) -> tuple[np.ndarray, np.ndarray]:
    """(lb, ub) of a contact's closure rows (x, y, z, rx, ry, rz): zero (equalities), or for a
    phased contact +-CLOSURE_BAND with z in [0, CLOSURE_BAND] (never below its placement)."""
    if cname not in ctx.setup.phased_contacts:
        return np.zeros(6), np.zeros(6)
    lb = np.full(6, -CLOSURE_BAND)
    lb[2] = 0.0
    return lb, np.full(6, CLOSURE_BAND)


def span(ctx) -> float:
    """One knot span of the spline in s: the ramp of a phased contact's no-take-off row."""
    disc = ctx.config.get("discretization")
    n, p = (int(option(disc, DISCRETIZATION, key)) for key in ("coefficients", "degree"))
    return 1.0 / (n - p)


def phased_stability(block: Block, ctx, cname: str, fz_min: float, torsion: float) -> Block:
    """`block` (eq. 6 rows of contact `cname`) for a phased contact: held inside its stance, the
    no-take-off row fz >= fz_min r(s) with r = min(1, d / h)^3, d the distance to the nearest
    switch, h one knot span: its wrench reaches zero at a switch like the cube of d (the last
    free basis function there), so a constant fz_min could not hold up to the switch; and its
    yaw moment within +-torsion fz (contacts.TORSION_ARM)."""
    phases = ctx.setup.phases
    lifts, lands = phases.switches(cname)
    switches = lifts + lands
    h = span(ctx)
    rows = block.expr

    def ramp(s, switches=switches, h=h):
        d = min((abs(s - w) for w in switches), default=INF)
        return np.array([min(1.0, d / h) ** 3])

    def expr(pt, pp, rows=rows):
        g = rows(pt)
        f = pt.wrench(cname)
        return ca.vertcat(g[0], g[1] - fz_min * pp[0], g[2:], f[5] - torsion * f[2],
                          -f[5] - torsion * f[2])

    lb = np.append(np.array(block.lb, float), [-INF, -INF])
    lb[1] = 0.0
    return dataclasses.replace(block, expr=expr, lb=lb, ub=np.append(block.ub, [0.0, 0.0]),
                               limit=np.append(block.limit, [block.limit[2]] * 2),
                               labels=tuple(block.labels) + ("torsion_pos", "torsion_neg"),
                               n_params=1, params=ramp, window=phases.open_stance(cname))


def switch_blocks(ctx, terms) -> None:
    """At each lift-off and touch-down of a phased contact its frame's twist (linear and angular,
    world axes) within SWITCH_SPEED of zero per component: it lands without impact, and it is
    still in its stance at both instants (no sliding before it leaves). Dense-check limit 1 mm/s
    (1 mrad/s): a violation of 1 is the issue's touch-down bound."""
    setup = ctx.setup
    for cname in setup.phased_contacts:
        lifts, lands = setup.phases.switches(cname)
        at = tuple(sorted(set(lifts + lands)))
        if not at:
            continue
        fid = ctx.robot.contacts[cname].frame_id

        def expr(pt, fid=fid):
            return pt.frame_velocity_world(fid)

        terms.blocks.append(Block(f"contact_switch:{cname}", "contact_switch", expr,
                                  np.full(6, -SWITCH_SPEED), np.full(6, SWITCH_SPEED),
                                  np.full(6, 1e-3), at=at,
                                  labels=("vx", "vy", "vz", "wx", "wy", "wz")))


def stance_window(ctx, cname: str):
    """Where a phased contact's closure holds: its closed stance intervals, without s = 0 (1)
    when the initial (final) posture is given: the row would be a constant there, a zero row of
    the equality Jacobian (None: not phased, every point)."""
    setup = ctx.setup
    if cname not in setup.phased_contacts:
        return None
    motion = ctx.config.get("motion")
    start_fixed = not option(motion, MOTION, "free_initial")
    final = option(motion, MOTION, "final_posture")
    end_fixed = final not in ("free", "initial") or (final == "initial" and start_fixed)
    out = []
    for lo, hi in setup.phases.stance(cname):
        lo = lo + 1e-7 if (lo < EPS and start_fixed) else lo
        hi = hi - 1e-7 if (hi > 1.0 - EPS and end_fixed) else hi
        out.append((lo, hi))
    return tuple(out)


def swing_of(setup, cname: str):
    """(swing intervals, switch instants) of a phased contact, else None."""
    if cname not in setup.phased_contacts:
        return None
    lifts, lands = setup.phases.switches(cname)
    return setup.phases.swing(cname), sorted(set(lifts + lands))
