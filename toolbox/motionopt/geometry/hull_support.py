"""Hull geometry in body frames for the collision rows: a body frame's placement in the root's
frame, the Pinocchio frame of each collision body, and the smooth support function of a hull.

Its own module so that the plane rows (`planes`) and the linearized rows (`constraint`) share it
without importing each other."""

from __future__ import annotations

import casadi as ca

from .collision_model import CollisionModel


def _root_placement(pt, fid):
    """(R, p) of frame `fid` in the root body's frame (the world for a fixed base)."""
    from ..dynamics import rnea as dyn

    if pt.floating:
        return dyn.frame_in_base(pt.tree, fid, pt.q)
    return pt.frame_placement(fid)


_SOFT_SUPPORT: dict = {}


def soft_support(cm: CollisionModel, b: int, beta: float, hull: bool = False) -> ca.Function:
    """c -> soft minimum of c . v over body b's support subset (its frame), as a Function of its
    own that the rows call (never inlined): their derivatives go through its 3 inputs, so a
    row's Hessian costs the kinematics plus one 3x3 block, not 64 vertices times the joints
    (benchmarks/collision_rows.py: 4 kick pairs' rows, Jacobian and Hessian in 30k
    instructions, against 99k inlined)."""
    vertices = cm.bodies[b].vertices if hull else cm.bodies[b].support_set
    key = (cm.robot, b, float(beta), vertices.tobytes())
    if key not in _SOFT_SUPPORT:
        from ..core.cache import content_hash

        c = ca.SX.sym("c", 3)
        x = ca.mtimes(ca.DM(vertices), c)
        m = ca.mmin(x)
        value = m - ca.log(ca.sum1(ca.exp(-beta * (x - m)))) / beta
        name = f"mo_support_{b}_{content_hash(*map(str, key[:3]), key[3], length=8)}"
        _SOFT_SUPPORT[key] = ca.Function(name, [c], [value], {"never_inline": True})
    return _SOFT_SUPPORT[key]


def body_frames(robot, cm: CollisionModel) -> dict:
    """Body index -> the Pinocchio frame of its joint (where its hull's vertices are given)."""
    return {k: int(robot.model.getFrameId(b.joint)) for k, b in enumerate(cm.bodies)}
