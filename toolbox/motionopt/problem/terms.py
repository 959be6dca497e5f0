"""Criteria and constraint families as named terms, looked up by the study's `type` in registries.

Each builder reads its plain-dict spec (the resolved study) and the problem context and returns
declarative pieces: integrands (criteria, integrated by the trapezoidal rule), per-point constraint
blocks evaluated at every constraint point or at given instants, and linear constraints on the
spline coefficients. The result report lists every term under the same name.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import casadi as ca
import numpy as np

from ..core.errors import FieldError
from ..model.robot import Sole
from ..motion.rows import Block, _fine_points, fine_grid, placement_instants  # noqa: F401 (callers import them from here)

INF = np.inf


@dataclass(frozen=True)
class Integrand:
    """Criterion term: weight * integral of expr dt (per_time) or ds."""

    name: str
    expr: Callable  # PointSymbols -> SX scalar
    weight: float
    per_time: bool = True


@dataclass(frozen=True)
class Endpoint:
    """Criterion term evaluated once: weight * expr(PointSymbols at s) (e.g. minus a body speed)."""

    name: str
    s: float
    expr: Callable
    weight: float


@dataclass(frozen=True)
class TimeCost:
    name: str
    weight: float


@dataclass(frozen=True)
class CoefficientBounds:
    """Convex-hull limits on the coefficients of q (order 0) or of its s-derivative (order 1,
    scaled by the final time: |q_s| <= qd_max T)."""

    name: str
    family: str
    order: int
    lower: np.ndarray  # (n_joints,) per joint limits (already including margins)
    upper: np.ndarray


@dataclass
class Terms:
    integrands: list = field(default_factory=list)
    endpoints: list = field(default_factory=list)
    time_costs: list = field(default_factory=list)
    blocks: list = field(default_factory=list)
    coefficient_bounds: list = field(default_factory=list)
    notes: list = field(default_factory=list)  # what a builder left out and why (summary.json)


CRITERIA: dict[str, Callable] = {}
CONSTRAINTS: dict[str, Callable] = {}


def criterion(kind: str):
    def register(fn):
        CRITERIA[kind] = fn
        return fn
    return register


def constraint(kind: str):
    def register(fn):
        CONSTRAINTS[kind] = fn
        return fn
    return register


def _name(spec: dict) -> str:
    return spec.get("name") or spec["type"]


def _vec3(spec: dict, key: str, path: tuple) -> np.ndarray:
    v = np.asarray(spec[key], dtype=float)
    if v.shape != (3,):
        raise FieldError(path + (key,), "expected a list of 3 numbers")
    return v


def _instants(spec: dict, path: tuple) -> tuple[float, ...]:
    at = spec.get("at", 0.0)
    values = tuple(float(a) for a in (at if isinstance(at, (list, tuple)) else [at]))
    for a in values:
        if not 0.0 <= a <= 1.0:
            raise FieldError(path + ("at",), f"instant {a:g} outside [0, 1] (fraction of the duration)")
    return values


# ---------------------------------------------------------------------------------------------
# Criteria

@criterion("energy")
def _energy(spec, ctx, path, terms: Terms):
    """Eq. 5: sum R u^2 / K^2 + u qd; 'positive' counts no regenerated power (smooth max(0, .))."""
    act = ctx.robot.actuators
    R_over_K2 = ca.DM(act.R / act.K_em ** 2)
    power = spec.get("power", "signed")
    eps = float(spec.get("positive_smoothing", 1.0))

    def integrand(pt):
        joule = ca.dot(R_over_K2, pt.u ** 2)
        mech = pt.u * pt.qd
        if power == "positive":
            mech = 0.5 * (mech + ca.sqrt(mech ** 2 + eps ** 2))
        return joule + ca.sum1(mech)

    terms.integrands.append(Integrand(_name(spec), integrand, float(spec.get("weight", 1.0))))


@criterion("time")
def _time(spec, ctx, path, terms):
    terms.time_costs.append(TimeCost(_name(spec), float(spec.get("weight", 1.0))))


@criterion("body_speed")
def _body_speed(spec, ctx, path, terms):
    """Maximise the speed of a body along a direction at an instant (a negative cost)."""
    fid = ctx.frame(spec["frame"], path + ("frame",))
    n = _vec3(spec, "direction", path)
    n = n / np.linalg.norm(n)
    for s in _instants(spec, path):
        terms.endpoints.append(Endpoint(_name(spec), s, lambda pt, fid=fid, n=n:
                                        -ca.dot(ca.DM(n), pt.frame_velocity_world(fid)[:3]),
                                        float(spec.get("weight", 1.0))))


@criterion("regularization")
def _regularization(spec, ctx, path, terms):
    """Small smoothness term: integral of |q_ss|^2 ds (scale-free in time)."""
    terms.integrands.append(Integrand(_name(spec), lambda pt: ca.sumsqr(pt.q_ss),
                                      float(spec.get("weight", 1e-6)), per_time=False))


@criterion("posture_deviation")
def _posture_deviation(spec, ctx, path, terms):
    """Squared distance of the joints to a posture, integrated over s (static posture solver)."""
    q_ref = ca.DM(ctx.posture_joints(spec.get("posture"), path + ("posture",)))
    terms.integrands.append(Integrand(_name(spec), lambda pt: ca.sumsqr(pt.q - q_ref),
                                      float(spec.get("weight", 1.0)), per_time=False))


# ---------------------------------------------------------------------------------------------
# Constraints: physical limits

@constraint("joint_limits")
def _joint_limits(spec, ctx, path, terms):
    robot = ctx.robot
    lo, hi = robot.lower.copy(), robot.upper.copy()
    margin = float(spec.get("margin", 0.0))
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
    qd_max = ctx.robot.actuators.qd_max * float(spec.get("scale", 1.0))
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
    scale = float(spec.get("scale", 1.0))
    u_max = act.u_max * scale
    slope = ca.DM(act.u_max / act.qd_max)
    terms.blocks.append(Block(_name(spec), "voltage_limits", lambda pt: pt.u + slope * pt.qd,
                              -u_max, u_max, u_max, labels=ctx.robot.joint_names))


@constraint("torque_limits")
def _torque_limits(spec, ctx, path, terms):
    u_max = ctx.robot.actuators.u_max * float(spec.get("scale", 1.0))
    terms.blocks.append(Block(_name(spec), "torque_limits", lambda pt: pt.u, -u_max, u_max, u_max,
                              labels=ctx.robot.joint_names))


@constraint("contact_stability")
def _contact_stability(spec, ctx, path, terms):
    """Eq. 6 per contact: friction cone (squared form), no take-off (fz >= fz_min), CoP in the sole."""
    names = spec.get("contacts") or list(ctx.setup.contacts)
    fz_min = float(spec.get("fz_min", 1.0))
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
        scale = float(spec.get("sole_scale", 1.0))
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
        terms.blocks.append(Block(f"{_name(spec)}:{cname}", "contact_stability", rows, lb, ub, limit,
                                  labels=("friction_cone", "no_take_off", "cop_x_pos", "cop_x_neg",
                                          "cop_y_pos", "cop_y_neg")))


# ---------------------------------------------------------------------------------------------
# Constraints on bodies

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
    axes = spec.get("axes", "xyz")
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
    rel = spec.get("relative_to", "world")
    if rel == "world":
        expr = lambda pt: ca.dot(ca.DM(n), pt.frame_placement(fid)[1] - ca.DM(point))  # noqa: E731
    else:
        rid = ctx.frame(rel, path + ("relative_to",))

        def expr(pt):
            R, p = pt.frame_placement(rid)
            local = ca.mtimes(R.T, pt.frame_placement(fid)[1] - p)
            return ca.dot(ca.DM(n), local - ca.DM(point))
    terms.blocks.append(Block(_name(spec), "half_plane", expr, np.array([-INF]), np.array([0.0]),
                              np.array([0.01]), separate=True, points=_fine_points(spec, ctx),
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
    value = spec.get("orientation", "initial")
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


@constraint("self_collision")
def _self_collision(spec, ctx, path, terms):
    """Distance between the robot's own bodies (collision hulls) >= margin: geometry/constraint.py."""
    from ..geometry.constraint import collision_block

    from ..geometry import collision_model

    if collision_model(ctx.robot) is None:
        terms.notes.append(f"{_name(spec)}: robot '{ctx.robot.name}' has no collision shapes in its "
                           "URDF: self-collision is not constrained")
        return
    if spec.get("rows", "planes") == "planes":
        from ..geometry.planes import plane_block

        block = plane_block(spec, ctx, forced=ctx.forced_pairs, points=_fine_points(spec, ctx, 1))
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
        names = [c for c in robot.contacts if c not in setup.contacts] if robot.floating_base else []
    if not names:
        terms.notes.append(f"{_name(spec)}: no contact of the robot swings in this motion")
        return
    margin = float(spec.get("margin", 0.005))
    ramp = float(spec.get("ramp", 0.2))
    for k, cname in enumerate(names):
        if cname not in robot.contacts:
            from ..core.errors import did_you_mean

            raise FieldError(path + ("contacts", k), f"robot '{robot.name}' has no contact '{cname}'"
                             + did_you_mean(str(cname), list(robot.contacts)))
        if cname in setup.contacts:
            raise FieldError(path + ("contacts", k), f"'{cname}' is a contact of this motion (on the "
                             "ground throughout): ground_clearance is for swinging contacts")
        contact = robot.contacts[cname]
        fid = contact.frame_id
        corners = contact.sole.corners()
        heights = [ctx.reference_frame_placement(fid, w).act(c)[2] for w in ("initial", "final")
                   for c in corners]
        placed = placement_instants(ctx.config, contact.frame, min(heights[:4]) < 1e-3,
                                    min(heights[4:]) < 1e-3)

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
                                  separate=True, points=_fine_points(spec, ctx),
                                  key=f"{cname}|{margin:.9g}|{ramp:.9g}"))


@constraint("rest_contacts")
def _rest_contacts(spec, ctx, path, terms):
    """At the instants the motion is at rest (rest_start / rest_end): each contact's tangential
    force within `tangential_ratio` of its normal force when two or more contacts share the load
    (the internal, self-cancelling part of the wrenches stays small), and every contact's CoP at
    least `cop_margin` of the sole's half-length (half-width) away from its edges."""
    motion = ctx.config.get("motion") or {}
    instants = [s for s, on in ((0.0, motion.get("rest_start", True)), (1.0, motion.get("rest_end", True))) if on]
    contacts = list(ctx.setup.contacts)
    if not instants or not contacts or not ctx.robot.floating_base:
        terms.notes.append(f"{_name(spec)}: the motion has no contact at rest (rest_start / rest_end)")
        return
    ratio = float(spec.get("tangential_ratio", 0.1))
    frac = float(spec.get("cop_margin", 0.2))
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

    motion = ctx.config.get("motion") or {}
    free_initial = bool(motion.get("free_initial"))
    if s == 1.0 and free_initial and motion.get("final_posture") == "initial":
        # it ends at rest in the posture it chose to start in, whose row (s = 0) asks the margin
        # of the same CoP, so this row only keeps it on the sole (asking the margin twice sent
        # the kick on another path: 180 instead of 128 first-stage iterations, its forearm into
        # the pelvis at the end)
        return 0.0
    if (s == 0.0 and free_initial) or (s == 1.0 and motion.get("final_posture") == "free"):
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


def closure_blocks(ctx, terms: Terms):
    """Extra contacts stay where they are: position and orientation equalities at every point."""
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

        terms.blocks.append(Block(f"closure:{cname}", "contact_closure", expr, np.zeros(6), np.zeros(6),
                                  np.array([1e-3, 1e-3, 1e-3, 1e-3, 1e-3, 1e-3]),
                                  labels=("x", "y", "z", "rx", "ry", "rz")))
