"""Physical limits: joint positions, speeds, the motors' voltage (torque-speed line) and torques; as
coefficient bounds (convex hull) where they can be, point rows otherwise."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ...core.errors import FieldError
from ..options import term_option
from .base import Block, CoefficientBounds, _name, constraint


@constraint("joint_limits")
def _joint_limits(spec, ctx, path, terms):
    robot = ctx.robot
    lo, hi = robot.lower.copy(), robot.upper.copy()
    margin = float(term_option(spec, "margin"))
    lo, hi = lo + margin, hi - margin
    for jname, bounds in (spec.get("overrides") or {}).items():
        j = ctx.joint(jname, path + ("overrides", jname))
        if bounds[0] is not None:
            lo[j] = max(lo[j], float(bounds[0]))
        if bounds[1] is not None:
            hi[j] = min(hi[j], float(bounds[1]))
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        j = bad[0]
        raise FieldError(path, f"impossible limits for joint '{robot.joint_names[j]}': "
                         f"lower {lo[j]:g} > upper {hi[j]:g}")
    limit = np.maximum(np.abs(lo), np.abs(hi))
    limit = np.where(limit > 0, limit, 1.0)
    if ctx.convex_hull:
        terms.coefficient_bounds.append(CoefficientBounds(_name(spec), "joint_limits", 0, lo, hi))
        lo_closing, hi_closing = lo.copy(), hi.copy()
        for _, chain in ctx.setup.closed_legs:  # the closed form is singular at a straight knee
            knee = chain.dofs[3]
            lo_closing[knee] = max(lo_closing[knee], KNEE_MARGIN)
        for _, chain, _ in ctx.setup.closed_arms:  # ... and its arm twin at a straight elbow
            elbow = chain.dofs[3]
            if ctx.initial_q[robot.q_index[elbow]] < chain.straight:
                hi_closing[elbow] = min(hi_closing[elbow], chain.straight - KNEE_MARGIN)
            else:
                lo_closing[elbow] = max(lo_closing[elbow], chain.straight + KNEE_MARGIN)
        _driven_rows(ctx, terms, _name(spec), "joint_limits", lambda pt: pt.q, lo_closing, hi_closing,
                     limit)
    else:
        terms.blocks.append(Block(_name(spec), "joint_limits", lambda pt: pt.q, lo, hi, limit,
                                  labels=robot.joint_names))
    ctx.joint_bounds = (lo, hi)


KNEE_MARGIN = 0.05  # rad: a closing leg's knee stays this bent (d acos / dx is infinite at 1)


def _driven_rows(ctx, terms, name, family, expr, lo, hi, limit):
    """Point rows for the joints a closing leg computes (no coefficients of theirs to bound)."""
    dofs = list(ctx.setup.driven_dofs)
    if dofs:
        terms.blocks.append(Block(f"{name}:closing_legs", family, lambda pt: expr(pt)[dofs],
                                  lo[dofs], hi[dofs], limit[dofs],
                                  labels=tuple(ctx.robot.joint_names[d] for d in dofs)))


@constraint("speed_limits")
def _speed_limits(spec, ctx, path, terms):
    qd_max = ctx.robot.actuators.qd_max * float(term_option(spec, "scale"))
    if ctx.convex_hull:
        terms.coefficient_bounds.append(CoefficientBounds(_name(spec), "speed_limits", 1, -qd_max, qd_max))
        _driven_rows(ctx, terms, _name(spec), "speed_limits", lambda pt: pt.qd, -qd_max, qd_max, qd_max)
    else:
        terms.blocks.append(Block(_name(spec), "speed_limits", lambda pt: pt.qd, -qd_max, qd_max,
                                  qd_max, labels=ctx.robot.joint_names))


@constraint("voltage_limits")
def _voltage_limits(spec, ctx, path, terms):
    """Torque-speed line of a DC motor: -u_max <= u + u_max/qd_max qd <= u_max."""
    act = ctx.robot.actuators
    scale = float(term_option(spec, "scale"))
    u_max = act.u_max * scale
    slope = ca.DM(act.u_max / act.qd_max)
    terms.blocks.append(Block(_name(spec), "voltage_limits", lambda pt: pt.u + slope * pt.qd,
                              -u_max, u_max, u_max, labels=ctx.robot.joint_names))


@constraint("torque_limits")
def _torque_limits(spec, ctx, path, terms):
    u_max = ctx.robot.actuators.u_max * float(term_option(spec, "scale"))
    terms.blocks.append(Block(_name(spec), "torque_limits", lambda pt: pt.u, -u_max, u_max, u_max,
                              labels=ctx.robot.joint_names))
