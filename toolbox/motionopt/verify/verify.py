"""Dense verification of an optimized motion with Pinocchio numerics (not the CasADi graph).

The solution is sampled at `dense_factor` times the constraint points; torques, wrenches, frame
placements and velocities are recomputed with Pinocchio; every constraint family's definition is
evaluated on those numbers and its worst violation is reported relative to its limit. Also reported:
contact drift of the extra contacts, and the dynamics residual between the optimizer's torques and
Pinocchio's. These figures, not the solver's own, are what `summary.json` calls violations.
The closure of extra contacts is an equality of the formulation, not a limit: it holds at the
constraint points and its error between them is reported as the contact drift (m and rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..physics.numeric import close_chains, friction_torque, support_base_state, support_wrench
from .phases import contact_drift, phase_report
from ..problem.options import MOTION, option
from ..problem.build import MotionProblem
from ..motion.solution import Solution
from .options import DenseCheck


class PointNumeric:
    """The attributes of `PointSymbols`, as Pinocchio numbers at one instant.

    Each point computes in a Pinocchio `data` of its own and keeps what it needs from it when it is
    built: the world placement and twist of every joint, from which `frame_placement` and
    `frame_velocity_world` follow (a frame is a fixed offset from its parent joint). A point never
    reads a workspace later, so a point built after it cannot change its numbers; the `data` itself
    (2 MB on Talos) is not kept."""

    def __init__(self, problem: MotionProblem, sol: Solution, t: float):
        import pinocchio as pin

        setup, robot = problem.setup, problem.robot
        self.robot, self.setup = robot, setup
        model = robot.model
        data = robot.new_data()  # this point's workspace, also lent to the numeric helpers
        q, qd, qdd = (a[0] for a in sol.joints(np.array([t])))
        q, qd, qdd = close_chains(robot, setup, q, qd, qdd, data=data)
        self.t = float(t)
        self.q, self.qd, self.qdd, self.T = q, qd, qdd, sol.T
        self.q_s, self.q_ss = qd * sol.T, qdd * sol.T ** 2
        self.w = {c: v[0] for c, v in sol.wrenches(np.array([t])).items()}
        if robot.floating_base:
            fid = robot.contacts[setup.support].frame_id
            qf, vf, af = support_base_state(robot, fid, setup.support_placement, q, qd, qdd, data=data)
            f_s, tau = support_wrench(robot, qf, vf, af, setup.support, self.w, data=data)
        else:
            qf = robot.configuration(q)
            vf = np.zeros(robot.nv); vf[robot.v_index] = qd
            af = np.zeros(robot.nv); af[robot.v_index] = qdd
            from ..physics.numeric import contact_fext

            tau = np.array(pin.rnea(model, data, qf, vf, af, contact_fext(robot, data, self.w))
                           if self.w else pin.rnea(model, data, qf, vf, af))[robot.v_index]
            f_s = None
        self.q_full, self.v_full, self.a_full = qf, vf, af
        self.tau_m, self.support_wrench = tau, f_s
        act = robot.actuators
        self.friction = friction_torque(qd, act.u_v, act.u_d, setup.c_r) if setup.friction else 0 * qd
        self.u = tau + self.friction
        self.com = np.array(pin.centerOfMass(model, data, qf))
        pin.forwardKinematics(model, data, qf, vf)
        self._oMi = tuple(M.copy() for M in data.oMi)  # world placement of each joint
        self._v = tuple(v.copy() for v in data.v)      # twist of each joint, in its own frame

    def wrench(self, contact):
        return self.support_wrench if contact == self.setup.support else self.w[contact]

    def joint_placement(self, joint_id: int):
        """World placement (pinocchio.SE3, a copy) of a joint of the model at this instant."""
        return self._oMi[joint_id].copy()

    def _frame(self, fid):
        frame = self.robot.model.frames[fid]
        return self._oMi[frame.parentJoint] * frame.placement, frame

    def frame_placement(self, fid):
        """World (R (3, 3), p (3,)) of a frame, as Pinocchio's updateFramePlacement gives it."""
        M, _ = self._frame(fid)
        return M.rotation.copy(), M.translation.copy()

    def frame_velocity_world(self, fid):
        """Twist (6,) of a frame, linear part first, in world-aligned axes (Pinocchio's
        LOCAL_WORLD_ALIGNED): the parent joint's twist moved to the frame, then rotated."""
        M, frame = self._frame(fid)
        local = frame.placement.actInv(self._v[frame.parentJoint])
        return np.concatenate([M.rotation @ local.linear, M.rotation @ local.angular])


@dataclass
class Verification:
    """Per family: worst violation relative to its limit (0 = satisfied), and where."""

    families: dict = field(default_factory=dict)
    terms: dict = field(default_factory=dict)  # the same per constraint term name of the study
    terms_at: dict = field(default_factory=dict)  # term name -> s of its worst value (None: 0)
    criteria: dict = field(default_factory=dict)  # criterion term name -> value, Pinocchio numbers
    worst_points: dict = field(default_factory=dict)  # family -> list of s with violation > tol
    contact_drift: float = 0.0           # m: worst distance of an extra contact from its place
    contact_drift_at: float | None = None  # s of that worst distance
    contact_drift_rotation: float = 0.0  # rad: worst rotation of an extra contact
    object_drift: float = 0.0            # m: worst distance of a second hand from its grasp
    object_drift_rotation: float = 0.0   # rad: worst rotation of a second hand from its grasp
    rest: dict = field(default_factory=dict)  # rest instant -> contact -> tangential ratio, CoP margin
    dynamics_residual: float = 0.0
    energy: dict = field(default_factory=dict)
    n_dense: int = 0
    too_close_pairs: list = field(default_factory=list)  # collision pairs below their margin
    stale_linearization: bool = False  # a linearized term is violated at its own points
    min_self_distance: dict = field(default_factory=dict)  # distance [m], pair, s on the dense grid
    phases: dict = field(default_factory=dict)  # a contact sequence, phase by phase (verify.phases)

    @property
    def max_violation(self) -> float:
        return max(self.families.values(), default=0.0)


def _violation(g, lb, ub, limit):
    g = np.asarray(g, float).ravel()
    v = np.maximum(np.maximum(lb - g, g - ub), 0.0)
    return v / limit


def verify(problem: MotionProblem, sol: Solution, *, dense_factor: int = 10, tol: float = 0.01,
           dyn_function=None, extra_points: dict | None = None) -> Verification:
    """Dense check of `sol`; `dyn_function(z) -> y` (optional) for the dynamics residual;
    `extra_points`: the refinement points each term held at (term name -> s values)."""
    import pinocchio as pin

    robot = problem.robot
    disc = problem.config["discretization"]
    n_con = int(disc["constraint_points"])
    s_dense = DenseCheck(dense_factor, tol).grid(n_con)
    out = Verification(n_dense=len(s_dense))
    points = [PointNumeric(problem, sol, s * sol.T) for s in s_dense]
    terms = problem.terms
    lo, hi = problem.joint_bounds
    span = np.maximum(np.abs(lo), np.abs(hi))
    span = np.where(span > 0, span, 1.0)
    for cb in terms.coefficient_bounds:
        vals = [(_violation(pt.q if cb.order == 0 else pt.qd, cb.lower, cb.upper,
                            span if cb.order == 0 else np.maximum(cb.upper, 1e-9)).max(), s)
                for pt, s in zip(points, s_dense)]
        _record(out, cb.family, vals, tol, cb.name)
    for b in terms.blocks:
        if b.family == "contact_closure":  # an equality of the formulation, not a limit: see drift
            continue
        if b.family == "self_collision":  # the truth: coal distances of every candidate pair
            from ..geometry.constraint import dense_check

            grid = sol.s_con if sol.s_con is not None else np.linspace(0.0, 1.0, n_con)
            held = np.union1d(grid, (extra_points or {}).get(b.name, []))
            check = dense_check(problem, b, [pt.q_full for pt in points], s_dense, tol, held)
            _record(out, b.family, check.violations, tol, b.name, points=check.refine)
            out.too_close_pairs = sorted(set(out.too_close_pairs) | check.too_close)
            out.stale_linearization = out.stale_linearization or check.stale
            d, pair, s = check.minimum
            out.min_self_distance = {"distance": d, "pair": pair, "s": s}
            continue
        if b.at:
            pts = [(PointNumeric(problem, sol, a * sol.T), a) for a in b.at]
        else:  # a block with a window (contact phases) holds at its points only
            pts = [(pt, s) for pt, s in zip(points, s_dense) if b.holds_at(float(s))]
        vals = []
        for pt, s in pts:
            value = b.expr(pt, b.params(float(s))) if b.n_params else b.expr(pt)
            g = np.array(_numeric(value)).ravel()
            vals.append((_violation(g, b.lb, b.ub, b.limit).max() if g.size else 0.0, s))
        _record(out, b.family, vals, tol, b.name)
    # contact drift of extra contacts (metres; closure equality is a family too), in their stance
    out.contact_drift, out.contact_drift_at, out.contact_drift_rotation = contact_drift(problem, points,
                                                                                        s_dense)
    out.rest = rest_state(problem, sol)
    out.phases = phase_report(problem, sol, points, s_dense, lambda s: PointNumeric(problem, sol, s * sol.T))
    # the hands holding a carried object keep their relative placement (the grasp closure)
    for name in problem.setup.grasps:
        grasp = robot.grasps[name]
        for pt in points:
            R, p = pt.frame_placement(grasp.frame_id)
            Rg, pg = pt.frame_placement(grasp.object_frame_id)
            out.object_drift = max(out.object_drift, float(np.linalg.norm(p - pg)))
            out.object_drift_rotation = max(out.object_drift_rotation,
                                            float(np.linalg.norm(pin.log3(Rg.T @ R))))
    if dyn_function is not None:
        res = 0.0
        u_max = robot.actuators.u_max
        for pt in points:
            scale = problem.setup.wrench_scale
            z = np.concatenate([pt.q, pt.q_s, pt.q_ss,
                                *[pt.w[c] / scale for c in problem.setup.wrench_names], [pt.T]])
            y = np.array(dyn_function(z)).ravel()
            res = max(res, float(np.max(np.abs(y[: robot.n_joints] - pt.tau_m) / u_max)))
        out.dynamics_residual = res
    out.energy = energy_terms(points, s_dense * sol.T, robot)
    out.criteria = criterion_values(problem, sol)
    return out


def rest_state(problem: MotionProblem, sol: Solution) -> dict:
    """At the instants the motion is at rest ("start", "end"), per contact: the tangential force
    over the normal force and the CoP's distance to the nearest sole edge over that axis'
    half-extent (1: at the centre, 0: on the edge). Pinocchio numbers."""
    motion = problem.config.get("motion")
    out = {}
    for label, s, key in (("start", 0.0, "rest_start"), ("end", 1.0, "rest_end")):
        if not option(motion, MOTION, key) or not problem.setup.contacts or not problem.robot.floating_base:
            continue
        pt = PointNumeric(problem, sol, s * sol.T)
        entry = {}
        for c in problem.setup.contacts:
            f = np.asarray(pt.wrench(c), float)
            sole = problem.robot.contacts[c].sole
            if f[2] <= 1e-9:
                entry[c] = {"fz": float(f[2]), "tangential_ratio": None, "cop_margin": None}
                continue
            px, py = -(f[4] + sole.z_surf * f[0]) / f[2], (f[3] - sole.z_surf * f[1]) / f[2]
            hx, hy = 0.5 * (sole.x_pos + sole.x_neg), 0.5 * (sole.y_pos + sole.y_neg)
            margin = min((sole.x_pos - px) / hx, (px + sole.x_neg) / hx,
                         (sole.y_pos - py) / hy, (py + sole.y_neg) / hy)
            entry[c] = {"fz": float(f[2]), "tangential_ratio": float(np.hypot(f[0], f[1]) / f[2]),
                        "cop_margin": float(margin)}
        out[label] = entry
    return out


def _numeric(x):
    try:
        return x.full()
    except AttributeError:
        return x


def _scalar(x) -> float:
    return float(np.asarray(_numeric(x), dtype=float).reshape(-1)[0])


def _record(out: Verification, family: str, vals: list, tol: float, name: str, points=None):
    """Worst violation of a term and where; `points` (default: where it exceeds tol) are where
    refinement would add rows."""
    worst, at = max(vals, key=lambda vs: vs[0], default=(0.0, None))
    out.families[family] = max(out.families.get(family, 0.0), float(worst))
    if name not in out.terms or worst > out.terms[name]:
        out.terms[name] = float(worst)
        out.terms_at[name] = float(at) if at is not None and worst > 0 else None
    bad = [s for v, s in vals if v > tol] if points is None else list(points)
    if bad:
        out.worst_points.setdefault(family, []).extend(bad)


def criterion_values(problem: MotionProblem, sol: Solution) -> dict:
    """Each criterion term's weighted value at the solution, on the study's integration grid
    (trapezoid, as the optimizer sums them) but with Pinocchio numbers."""
    terms = problem.terms
    n_int = int(problem.config["discretization"]["integration_points"])
    s = np.linspace(0.0, 1.0, n_int)
    w = np.full(n_int, 1.0 / (n_int - 1))
    w[[0, -1]] *= 0.5
    points = [PointNumeric(problem, sol, si * sol.T) for si in s] if terms.integrands else []
    out = {}
    for it in terms.integrands:
        vals = np.array([_scalar(it.expr(pt)) for pt in points])
        out[it.name] = out.get(it.name, 0.0) + it.weight * float(w @ vals) * (sol.T if it.per_time else 1.0)
    for e in terms.endpoints:
        out[e.name] = out.get(e.name, 0.0) + e.weight * _scalar(
            e.expr(PointNumeric(problem, sol, e.s * sol.T)))
    for tc in terms.time_costs:
        out[tc.name] = out.get(tc.name, 0.0) + tc.weight * sol.T
    return out


def energy_terms(points, t, robot) -> dict:
    """Trapezoidal integrals [J]: Joule losses, friction losses, mechanical work, and eq. 5."""
    act = robot.actuators
    joule = np.array([np.sum(act.R * pt.u ** 2 / act.K_em ** 2) for pt in points])
    fric = np.array([np.sum(pt.friction * pt.qd) for pt in points])
    mech = np.array([np.sum(pt.tau_m * pt.qd) for pt in points])
    integ = lambda y: float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(t)))  # noqa: E731
    J, F, M = integ(joule), integ(fric), integ(mech)
    return {"joule_losses": J, "friction_losses": F, "mechanical_work": M,
            "energy_signed": J + F + M,
            "energy_positive": J + integ(np.array([np.sum(np.maximum(pt.u * pt.qd, 0)) for pt in points]))}
