"""Constraints on bodies: a frame's position, velocity and orientation at instants, a half plane it
stays behind, the centre of mass over the support sole."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...core.errors import FieldError
from ...motion.rows import _fine_points
from ..options import term_option
from .base import INF, Block, _instants, _name, _vec3, constraint


def _target_position(spec, ctx, path, fid, key="position"):
    value = spec.get(key, "initial")
    if isinstance(value, str):
        if value not in ("initial", "final"):
            raise FieldError(path + (key,), f"expected [x, y, z], 'initial' or 'final', got '{value}'")
        return ctx.reference_frame_placement(fid, value).translation
    return _vec3(spec, key, path)


@constraint("body_position")
def _body_position(spec, ctx, path, terms):
    fid = ctx.frame(spec["frame"], path + ("frame",))
    target = _target_position(spec, ctx, path, fid)
    axes = term_option(spec, "axes")
    idx = ["xyz".index(a) for a in axes]
    sel = ca.DM(np.eye(3)[idx])
    terms.blocks.append(Block(_name(spec), "body_position",
                              lambda pt: ca.mtimes(sel, pt.frame_placement(fid)[1]),
                              target[idx], target[idx], np.full(len(idx), 0.01),
                              at=_instants(spec, path), labels=tuple(axes)))


@constraint("half_plane")
def _half_plane(spec, ctx, path, terms):
    """n . p_frame <= n . point at all points (self-collision clearance, paper section 3.3)."""
    fid = ctx.frame(spec["frame"], path + ("frame",))
    n = _vec3(spec, "normal", path)
    n = n / np.linalg.norm(n)
    point = _vec3(spec, "point", path)
    rel = term_option(spec, "relative_to")
    if rel == "world":
        expr = lambda pt: ca.dot(ca.DM(n), pt.frame_placement(fid)[1] - ca.DM(point))  # noqa: E731
    else:
        rid = ctx.frame(rel, path + ("relative_to",))

        def expr(pt):
            R, p = pt.frame_placement(rid)
            local = ca.mtimes(R.T, pt.frame_placement(fid)[1] - p)
            return ca.dot(ca.DM(n), local - ca.DM(point))
    terms.blocks.append(Block(_name(spec), "half_plane", expr, np.array([-INF]), np.array([0.0]),
                              np.array([0.01]), separate=True, points=_fine_points(spec, ctx, term_option(spec, "grid_factor")),
                              key=f"{rel}|{spec['frame']}|{n.tolist()}|{point.tolist()}"))


@constraint("body_velocity")
def _body_velocity(spec, ctx, path, terms):
    fid = ctx.frame(spec["frame"], path + ("frame",))
    n = _vec3(spec, "direction", path)
    n = n / np.linalg.norm(n)
    vmin = float(spec.get("min", 0.0))
    terms.blocks.append(Block(_name(spec), "body_velocity",
                              lambda pt: ca.dot(ca.DM(n), pt.frame_velocity_world(fid)[:3]),
                              np.array([vmin]), np.array([INF]), np.array([max(abs(vmin), 0.1)]),
                              at=_instants(spec, path)))


def rpy_matrix(rpy) -> np.ndarray:
    import pinocchio as pin

    return pin.rpy.rpyToMatrix(*[float(a) for a in rpy])


@constraint("body_orientation")
def _body_orientation(spec, ctx, path, terms):
    """Eq. 7: the body axes projected on the target's planes give three zero angles (atan2 form,
    so the solution is unique)."""
    fid = ctx.frame(spec["frame"], path + ("frame",))
    value = term_option(spec, "orientation")
    if isinstance(value, str):
        if value not in ("initial", "final"):
            raise FieldError(path + ("orientation",), "expected [roll, pitch, yaw], 'initial' or 'final'")
        Rt = ctx.reference_frame_placement(fid, value).rotation
    else:
        if len(value) != 3:
            raise FieldError(path + ("orientation",), "expected [roll, pitch, yaw] in rad")
        Rt = rpy_matrix(value)

    def expr(pt, Rt=ca.DM(Rt)):
        Rr = ca.mtimes(Rt.T, pt.frame_placement(fid)[0])  # body axes u, v, w in the target frame
        return ca.vertcat(ca.atan2(Rr[2, 0], Rr[0, 0]), ca.atan2(Rr[1, 0], Rr[0, 0]),
                          ca.atan2(Rr[2, 1], Rr[1, 1]))

    terms.blocks.append(Block(_name(spec), "body_orientation", expr, np.zeros(3), np.zeros(3),
                              np.full(3, 0.01), at=_instants(spec, path),
                              labels=("theta1", "theta2", "theta3")))


@constraint("com_over_support")
def _com_over_support(spec, ctx, path, terms):
    """Static-posture helper: the centre of mass projects inside the support sole (first contact)."""
    contact = ctx.robot.contacts[ctx.setup.contacts[0]]
    sole = contact.sole
    fid = contact.frame_id

    def expr(pt):
        R, p = pt.frame_placement(fid)
        local = ca.mtimes(R.T, pt.com - p)
        return local[:2]

    terms.blocks.append(Block(_name(spec), "com_over_support", expr, np.array([-sole.x_neg, -sole.y_neg]),
                              np.array([sole.x_pos, sole.y_pos]), np.array([0.01, 0.01])))
