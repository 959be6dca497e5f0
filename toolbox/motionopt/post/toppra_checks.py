"""Is the optimized timing inside toppra's feasible set of its own path, and how far from time-optimal?

The joint path is the reference's samples joined by quintic Hermite pieces (`resample.HermitePath`)
with the path parameter s equal to the reference's time (from 0). The optimized timing is then the
path velocity sd(s) = 1 at every gridpoint, and "inside toppra's set" reads x = sd^2 = 1 inside the
interval toppra computes at each gridpoint.

Constraints, each an independent toppra constraint family (reported separately, then together):

* velocity: |qd_j| <= qd_max_j (`JointVelocityConstraint`);
* acceleration: |qdd_j| <= a_max_j (`JointAccelerationConstraint`) with a_max from the
  `accel_limits` parameter (real limits of the robot or its controller). Without them
  (`accel_limits=None`) `physics.derived_accel_limits` gives u_max_j / max_k M_jj(q_k), the
  acceleration the stall torque gives the joint's subtree alone at the heaviest posture of the
  path. That is not a limit of the robot: it is *advisory*, reported under "advisory" (its own
  family set, and the worst |qdd_j| / a_max_j at the samples with joint and time) but left out of
  the feasible / controllable sets and the time-optimal margin. `accel_limits="derived"` makes it
  count like a real limit;
* torque: |tau_j| <= u_max_j (toppra's `JointTorqueConstraint` form, `torque_coefficients`) with
  tau from an inverse-dynamics callable inv_dyn(q, qd, qdd) (rigid body; for a free-flyer the base
  follows from the support contact held at rest and the support wrench closes the base rows) plus,
  when friction is on, eq. 4's dry friction 2 u_d / pi atan(c_r qd) at the optimized speeds
  (`dry_friction`; toppra's own u_d sign(qd) jumps to u_d where the path comes to rest). With
  further contacts their wrenches follow `physics.WrenchSplit` (reference wrenches +
  least-squares share of the change), evaluated per gridpoint.

toppra's canonical form a(s) sdd + b(s) sd^2 + c(s) cannot hold viscous friction u_v qd nor the
voltage limit -u_max <= u + u_max/qd_max qd <= u_max (both are linear in sd, not in sd^2), nor
contact stability. Those are checked afterwards with Pinocchio numerics and `limits.check_limits`
on the reference itself and on the time-optimal retiming (`time_optimal.post_check`), and the report
says so (`not_in_toppra`).

Per gridpoint i with toppra's interval [x_lo, x_hi] the ratio is max(1 / sqrt(x_hi), sqrt(x_lo)):
the optimized path velocity against the largest admissible one (and the smallest one against it).
The timing is inside when the worst ratio is <= 1 + tol (default tol 1e-3). At the samples the
Hermite path has the reference's exact derivatives, so at the optimized timing toppra's
coefficients are exact and a constraint the optimizer made active gives a ratio of 1 up to the
optimizer's and the LP solver's precision, which the tolerance absorbs. The torque toppra sees at
the optimized timing is rigid body + eq. 4's dry term: the reference's torque without the viscous
term. The reference's exact torque and its voltage are judged by `check_limits`, not here. Only
the gridpoints are checked (the reference samples, thinned to `max_gridpoints`).

Time-optimal duration of the same path: toppra's forward pass with the `seidel` solver wrapper and
the `ParametrizeConstAccel` parametrizer (toppra issues #56 and #150: the default spline
parametrizer can overshoot the limits between gridpoints). At an end where the reference is at rest
(qd = 0, so q'(s) = 0) any path velocity is still rest in joint space: the end is left free (largest
controllable value, capped at `sd_cap`); at an end in motion sd = 1 keeps the reference's end
velocity. The margin is optimized duration / time-optimal duration (>= 1 unless the optimized timing
is outside toppra's set). Its discretisation error is of the order of one grid step per end.
"""

from __future__ import annotations

import logging

import numpy as np

from .. import numeric
from ..errors import UserError
from .limits import DEFAULT_TOL, check_limits, summary, worst
from .physics import (DEFAULT_MOMENT_LENGTH, WrenchSplit, contact_setup, derived_accel_limits,
                      friction_setup, full_state, support_inverse_dynamics, support_placement)
from .resample import const_accel_profile, eval_const_accel, path_of, sample_period

DERIVED_ACCEL_SOURCE = "derived: u_max / max_k M_jj(q_k) (CRBA diagonal along the path)"
ADVISORY_NOTE = ("advisory: derived from the torque limit and the inertia, not a limit of the robot; "
                 "reported, not in toppra's constraint sets, the time-optimal margin nor the verdicts "
                 "(give accel_limits to make acceleration limits count)")

NOT_IN_TOPPRA = [
    "viscous friction u_v qd (linear in sd, toppra's form is in sd^2): checked by Pinocchio numerics "
    "on the reference (limits) and on the time-optimal retiming (time_optimal.post_check)",
    "voltage limit -u_max <= u + u_max/qd_max qd <= u_max (same reason): checked the same way",
    "contact stability (friction cone, fz >= 0, CoP in the sole): checked the same way",
]


def _limits_pair(values, n, what):
    arr = np.broadcast_to(np.asarray(values, dtype=float), (n,)).copy()
    if np.any(~np.isfinite(arr)) or np.any(arr <= 0):
        raise UserError(f"{what} limits must be finite and > 0, got {arr}")
    return np.stack([-arr, arr], axis=1)


def _set_ratios(X: np.ndarray) -> np.ndarray:
    """Per-gridpoint ratio of sd_opt = 1 to the interval [x_lo, x_hi] of squared path velocities."""
    lo, hi = X[:, 0], X[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        upper = np.where(hi > 0, 1.0 / np.sqrt(np.maximum(hi, 1e-300)), np.inf)
        lower = np.sqrt(np.maximum(lo, 0.0))
    r = np.maximum(upper, lower)
    return np.where(np.isnan(hi) | np.isnan(lo), np.inf, r)


def _set_report(X: np.ndarray, times: np.ndarray, tol: float) -> dict:
    """Worst ratio of sd = 1 to toppra's intervals X (N+1, 2); `times`: the gridpoints' reference times."""
    r = _set_ratios(X)
    i = int(np.argmax(r))
    bad = np.isnan(X).any(axis=1)
    return {
        "ok": bool(r[i] <= 1.0 + tol),
        "worst_ratio": float(r[i]),
        "time": float(times[i]),
        "gridpoint": i,
        "bound": "lower" if np.sqrt(max(X[i, 0], 0.0)) > 1.0 / np.sqrt(max(X[i, 1], 1e-300)) else "upper",
        "outside_gridpoints": int(np.sum(r > 1.0 + tol)),
        "empty_gridpoints": int(np.sum(bad)),
    }


def dry_friction(u_d, c_r):
    """speeds (N, n) -> (N, n) dry friction of eq. 4, 2 u_d / pi atan(c_r qd) [N m], the optimizer's.

    Not toppra's u_d sign(q'): where the path comes to rest (q' -> 0, the end of a rest-to-rest
    motion) the sign jumps to +-u_d on a q' of 1e-13 while eq. 4 goes to 0. On the lift that was
    arm_right_5's last gridpoint: 2.919 N m rigid + 0.090 sign friction over its 3 N m limit, an
    empty set; eq. 4 adds 1.3e-12 N m there."""
    u_d = np.asarray(u_d, dtype=float)

    def at(speeds):
        return (2.0 / np.pi) * u_d[None, :] * np.arctan(c_r * np.asarray(speeds, dtype=float))

    return at


def torque_coefficients(inv_dyn_at, friction_at, path, gridpoints):
    """(a, b, c), each (N, n): toppra's torque form tau = a sdd + b sd^2 + c at the gridpoints.

    toppra's JointTorqueConstraint coefficients (c = f(q, 0, 0), a = f(q, 0, q') - c,
    b = f(q, q', q'') - c) with the inverse dynamics `inv_dyn_at(i, q, qd, qdd)` of gridpoint i,
    and the dry friction `friction_at(q')` added to c: friction evaluated at the joint speeds of the
    optimized timing (sd = 1), so the torque toppra sees there is rigid body + eq. 4's dry term,
    exactly what the optimizer bounded but for the viscous u_v qd (see `not_in_toppra`). Friction
    depends on sd, which toppra's form cannot hold: at sd = 1, where the feasible and controllable
    verdicts are taken (x = 1, sdd = 0 at every gridpoint), it is exact; at other sd (the
    time-optimal profile) it is held at that value, off by at most u_d (1 - 2/pi atan(c_r |qd|))
    per joint, and the profile's `post_check` recomputes the exact friction."""
    grid = np.asarray(gridpoints, dtype=float)
    p, ps, pss = path(grid, 0), path(grid, 1), path(grid, 2)
    z = np.zeros(p.shape[1])
    c = np.array([inv_dyn_at(i, p[i], z, z) for i in range(len(grid))])
    a = np.array([inv_dyn_at(i, p[i], z, ps[i]) for i in range(len(grid))]) - c
    b = np.array([inv_dyn_at(i, p[i], ps[i], pss[i]) for i in range(len(grid))]) - c
    return a, b, c + friction_at(ps)


def _grid_torque_constraint(inv_dyn_at, tau_lim, friction_at, gridpoints):
    """toppra LinearConstraint |tau| <= tau_lim with `torque_coefficients` (inverse dynamics per
    gridpoint index: extra contact wrenches depend on where along the path one is; eq. 4's dry
    friction instead of toppra's sign law)."""
    from toppra.constraint import DiscretizationType, LinearConstraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    grid = np.asarray(gridpoints, dtype=float)

    class GridTorqueConstraint(LinearConstraint):
        def __init__(self):
            super().__init__()
            self.dof = tau_lim.shape[0]
            self.set_discretization_type(DiscretizationType.Interpolation)
            self.identical = True
            self._format_string = "    Torque limit (per-gridpoint inverse dynamics, eq. 4 dry friction)\n"

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            if len(gridpoints) != len(grid) or np.any(np.asarray(gridpoints) != grid):
                raise ValueError("GridTorqueConstraint evaluated on other gridpoints than built for")
            a, b, c = torque_coefficients(inv_dyn_at, friction_at, path, gridpoints)
            F = np.vstack([np.eye(self.dof), -np.eye(self.dof)])
            g = np.concatenate([tau_lim[:, 1], -tau_lim[:, 0]])
            return canlinear_colloc_to_interpolate(a, b, c, F, g, None, None, gridpoints, identical=True)

    return GridTorqueConstraint()


class _Memo:
    """Caches inv_dyn(q, qd, qdd): the torque family and the combined problem share evaluations."""

    def __init__(self, fn):
        self.fn = fn
        self.cache = {}
        self.calls = 0

    def __call__(self, *args):
        key = tuple(np.asarray(a, dtype=float).tobytes() for a in args)
        if key not in self.cache:
            self.calls += 1
            self.cache[key] = np.asarray(self.fn(*args), dtype=float)
        return self.cache[key]


def _gridpoint_indices(n_samples: int, max_gridpoints: int) -> np.ndarray:
    g = max(2, min(n_samples, int(max_gridpoints)))
    return np.unique(np.round(np.linspace(0, n_samples - 1, g)).astype(int))


def check_path_toppra(reference, robot, inv_dyn=None, *, support=None, others=None, friction=None,
                      c_r=None, vel_limits=None, accel_limits=None, torque_limits=None,
                      max_gridpoints: int = 401, tol: float = DEFAULT_TOL, sd_cap: float = 100.0,
                      rest_tol: float = 1e-6, post_check: bool = True,
                      moment_length: float = DEFAULT_MOMENT_LENGTH) -> dict:
    """Check the optimized timing against toppra's feasible/controllable sets; time-optimal margin.

    Parameters
    ----------
    reference : Reference
        Sampled motion (q, qd, qdd at every sample; the path is rebuilt from them).
    robot : RobotModel
    inv_dyn : callable, optional
        (q (n,), qd (n,), qdd (n,)) -> (n,) rigid-body joint torques, no friction. Default: Pinocchio,
        base from the support contact held at rest, support wrench from the base rows.
    support, others, friction, c_r
        Contact setup and friction; default from reference.meta (see `physics.contact_setup`).
    vel_limits, accel_limits, torque_limits : array, float, None or False
        Symmetric limits per joint. None: qd_max, u_max; for accelerations None means none given:
        the derived u_max / max M_jj is reported as advisory, outside the sets ("derived": use it
        as a real limit). False: leave that family out.
    max_gridpoints : int
        The gridpoints are reference samples, evenly thinned to at most this many.
    tol : float
        Relative tolerance on the path-velocity ratios.
    sd_cap : float
        Largest path velocity allowed at a free (rest) end of the time-optimal profile.
    rest_tol : float
        |qd| below which an end of the reference counts as at rest [rad/s or m/s].
    post_check : bool
        Sample the time-optimal profile at the reference rate, recompute it with Pinocchio and run
        `check_limits` on it (viscous friction, voltage, contacts).

    Returns
    -------
    dict
        {"ok", "tol", "gridpoints", "solver", "parametrizer", "constraints", "families":
        {velocity|acceleration|torque: set report}, "advisory": {acceleration: {source, limits,
        note, family: set report, reference: limit entry}} (empty with real acceleration limits),
        "feasible", "controllable", "time_optimal": {"status", "duration", "optimized_duration",
        "ratio", "boundary", "post_check"}, "not_in_toppra"}; set reports carry ok, worst_ratio
        (optimized sd over the largest admissible one), time and gridpoint of the worst point,
        bound (upper/lower), outside_gridpoints, empty_gridpoints; a family's also joint and
        joint_ratio: the most loaded joint at that gridpoint (reference value over its limit).
        Advisory entries say `within` instead of `ok`.
    """
    logger = logging.getLogger("toppra")
    level = logger.level
    logger.setLevel(logging.ERROR)  # failures are reported as data; toppra's warnings would repeat them
    try:
        return _check_path_toppra(reference, robot, inv_dyn, support=support, others=others,
                                  friction=friction, c_r=c_r, vel_limits=vel_limits,
                                  accel_limits=accel_limits, torque_limits=torque_limits,
                                  max_gridpoints=max_gridpoints, tol=tol, sd_cap=sd_cap,
                                  rest_tol=rest_tol, post_check=post_check, moment_length=moment_length)
    finally:
        logger.setLevel(level)


def _check_path_toppra(reference, robot, inv_dyn, *, support, others, friction, c_r, vel_limits,
                       accel_limits, torque_limits, max_gridpoints, tol, sd_cap, rest_tol, post_check,
                       moment_length) -> dict:
    import toppra.algorithm as algo
    from toppra import constraint as tc

    n = robot.n_joints
    support, others = contact_setup(reference, robot, support, others)
    friction, c_r = friction_setup(reference, friction, c_r)
    path = path_of(reference)
    idx = _gridpoint_indices(len(reference.t), max_gridpoints)
    gridpoints = path.s[idx]
    times = reference.t[idx]
    act = robot.actuators
    placement = support_placement(robot, reference, 0, support) if robot.floating_base else None

    families = {}
    described = {}
    advisory = {}
    if vel_limits is not False:
        vlim = _limits_pair(act.qd_max if vel_limits is None else vel_limits, n, "velocity")
        families["velocity"] = [tc.JointVelocityConstraint(vlim)]
        described["velocity"] = {"source": "qd_max" if vel_limits is None else "parameter",
                                 "limits": dict(zip(robot.joint_names, vlim[:, 1].tolist()))}
    advisory_families = {}
    if accel_limits is not False:
        if accel_limits is None or (isinstance(accel_limits, str) and accel_limits == "derived"):
            amax = derived_accel_limits(robot, reference.q[idx])
            source = DERIVED_ACCEL_SOURCE
        elif isinstance(accel_limits, str):
            raise UserError(f"acceleration limits must be numbers, 'derived', None or False, got "
                            f"'{accel_limits}'", field="accel_limits")
        else:
            amax = accel_limits
            source = "parameter"
        alim = _limits_pair(amax, n, "acceleration")
        cons = [tc.JointAccelerationConstraint(alim, discretization_scheme=tc.DiscretizationType.Interpolation)]
        entry = {"source": source, "limits": dict(zip(robot.joint_names, alim[:, 1].tolist()))}
        if accel_limits is None:  # derived, not a robot limit: reported, not judged
            advisory_families["acceleration"] = cons
            entry["note"] = ADVISORY_NOTE
            advisory = {"acceleration": entry}
        else:
            families["acceleration"] = cons
            described["acceleration"] = entry
    memo = None
    if torque_limits is not False:
        tlim = _limits_pair(act.u_max if torque_limits is None else torque_limits, n, "torque")
        fric = dry_friction(act.u_d if friction else np.zeros(n), c_r)
        if inv_dyn is not None:
            memo = _Memo(inv_dyn)
            cons = _grid_torque_constraint(lambda i, q, qd, qdd: memo(q, qd, qdd), tlim, fric, gridpoints)
            how = "caller's inv_dyn"
        elif (others or reference.grasp) and robot.floating_base:
            split = WrenchSplit(robot, support, others, moment_length)
            data = robot.new_data()  # scratch workspace of this check's inverse dynamics
            base_ref = [split.base_rows(*full_state(robot, support, placement, reference.q[k],
                                                    reference.qd[k], reference.qdd[k], data=data))
                        for k in idx]
            others_ref = [{c: reference.wrenches[c][k] for c in others} for k in idx]
            # a carried object's grasp wrenches (internal: no base-row change) as in the reference
            grasp_ref = [{g: w[k] for g, w in reference.grasp.items()} for k in idx]

            def inv_dyn_at(i, q, qd, qdd):
                qf, vf, af = full_state(robot, support, placement, q, qd, qdd, data=data)
                w = split.others_for(qf, vf, af, base_ref[i], others_ref[i]) if others else {}
                return numeric.support_wrench(robot, qf, vf, af, support, {**w, **grasp_ref[i]},
                                              data=data)[1]

            memo = _Memo(inv_dyn_at)
            cons = _grid_torque_constraint(memo, tlim, fric, gridpoints)
            how = ("Pinocchio, base from support '%s' at rest, other contacts %s: reference wrenches + "
                   "least-squares share of the change" % (support, list(others)))
        elif others:
            import pinocchio as pin

            others_ref = [{c: reference.wrenches[c][k] for c in others} for k in idx]
            data = robot.new_data()

            def inv_dyn_at(i, q, qd, qdd):
                qf, vf, af = full_state(robot, None, None, q, qd, qdd, data=data)
                fext = numeric.contact_fext(robot, data, others_ref[i])
                return np.array(pin.rnea(robot.model, data, qf, vf, af, fext))[robot.v_index]

            memo = _Memo(inv_dyn_at)
            cons = _grid_torque_constraint(memo, tlim, fric, gridpoints)
            how = f"Pinocchio RNEA, fixed base, contact wrenches {list(others)} as in the reference"
        else:
            memo = _Memo(support_inverse_dynamics(robot, support, placement))
            cons = _grid_torque_constraint(lambda i, q, qd, qdd: memo(q, qd, qdd), tlim, fric, gridpoints)
            how = ("Pinocchio RNEA" if not robot.floating_base else
                   f"Pinocchio, base from support '{support}' held at rest, "
                   "support wrench from the base rows")
        families["torque"] = [cons]
        described["torque"] = {"source": "u_max" if torque_limits is None else "parameter",
                               "limits": dict(zip(robot.joint_names, tlim[:, 1].tolist())),
                               "inverse_dynamics": how, "dry_friction_fs": bool(friction),
                               "dry_friction": ("2 u_d / pi atan(c_r qd) (eq. 4) at the optimized "
                                                "speeds, added to c" if friction else "off")}
    if not families:
        raise UserError("check_path_toppra: every constraint family is disabled")

    def instance(constraints):
        return algo.TOPPRA(constraints, path, gridpoints=gridpoints, solver_wrapper="seidel",
                           parametrizer="ParametrizeConstAccel")

    loads = {"velocity": np.abs(reference.qd[idx]), "acceleration": np.abs(reference.qdd[idx]),
             "torque": np.abs(reference.tau[idx])}
    bounds = {name: np.array([entry["limits"][j] for j in robot.joint_names])
              for name, entry in {**described, **advisory}.items()}

    def family_report(name, cons):
        rep = _set_report(instance(cons).compute_feasible_sets(), times, tol)
        # the most loaded joint at the worst gridpoint, by the reference's own value over the limit
        r = loads[name][rep["gridpoint"]] / bounds[name]
        j = int(np.argmax(r))
        rep["joint"], rep["joint_ratio"] = robot.joint_names[j], float(r[j])
        return rep

    fam_reports = {name: family_report(name, cons) for name, cons in families.items()}
    for name, cons in advisory_families.items():
        entry = advisory[name]
        entry["family"] = family_report(name, cons)
        entry["family"]["within"] = entry["family"].pop("ok")
        # every sample of the optimized timing, not only the gridpoints
        dense = worst(np.abs(reference.qdd) / bounds[name], robot.joint_names, reference.t, tol)
        dense["within"] = dense.pop("ok")
        entry["reference"] = dense

    everything = [c for cons in families.values() for c in cons]
    inst = instance(everything)
    X = inst.compute_feasible_sets()
    feasible = _set_report(X, times, tol)

    rest_start = bool(np.max(np.abs(reference.qd[0])) <= rest_tol)
    rest_end = bool(np.max(np.abs(reference.qd[-1])) <= rest_tol)
    x_end_max = X[-1, 1] if np.isfinite(X[-1, 1]) else 0.0
    sd_end_free = float(min(np.sqrt(max(x_end_max, 0.0)), sd_cap))
    end_set = (0.0, sd_end_free) if rest_end else (1.0, 1.0)
    K = inst.compute_controllable_sets(*end_set)
    controllable = _set_report(K, times, tol)

    timeopt = _time_optimal(inst, X, path, gridpoints, rest_start, rest_end, sd_cap)
    timeopt["optimized_duration"] = reference.duration
    if timeopt.get("duration"):
        timeopt["ratio"] = reference.duration / timeopt["duration"]
        if post_check:
            timeopt["post_check"] = _post_check(reference, robot, gridpoints, timeopt.pop("_sd"),
                                                support, others, friction, c_r, tol, moment_length)
    timeopt.pop("_sd", None)

    ok = feasible["ok"] and controllable["ok"]
    return {
        "ok": bool(ok),
        "tol": tol,
        "gridpoints": int(len(gridpoints)),
        "path": "quintic Hermite through the reference samples, s = t - t0 (optimized timing sd = 1)",
        "solver": "seidel",
        "parametrizer": "ParametrizeConstAccel",
        "discretization": "interpolation",
        "constraints": described,
        "families": fam_reports,
        "advisory": advisory,
        "feasible": feasible,
        "controllable": {**controllable, "end_set_sd": list(end_set)},
        "time_optimal": timeopt,
        "inv_dyn_calls": memo.calls if memo is not None else 0,
        "not_in_toppra": NOT_IN_TOPPRA,
    }


def _time_optimal(inst, X, path, gridpoints, rest_start, rest_end, sd_cap) -> dict:
    """toppra's time-optimal profile with the documented boundary policy (free at rest ends).

    A free start takes the largest feasible path velocity; a free end the largest one reachable
    from that start (toppra's reachable sets), then the start is lowered to the largest value
    controllable to that end. sd = 0 at the free ends is tried too (where q'' also vanishes at an
    end, a large end velocity buys nothing and the greedy pass can dip after it); the shorter
    successful profile is the answer.
    """
    from toppra.algorithm import ParameterizationReturnCode
    from toppra.parametrizer import ParametrizeConstAccel

    def top(x):
        return float(min(np.sqrt(max(x, 0.0)), sd_cap)) if np.isfinite(x) else 0.0

    attempts = []
    sd_start_set = (0.0, top(X[0, 1])) if rest_start else (1.0, 1.0)
    if rest_end:
        L = inst.compute_reachable_sets(*sd_start_set)
        sd_end = top(min(L[-1, 1], X[-1, 1])) * (1 - 1e-6)
    else:
        sd_end = 1.0
    if rest_start:
        K = inst.compute_controllable_sets(sd_end, sd_end)
        sd_start = top(K[0, 1]) * (1 - 1e-9)
    else:
        sd_start = 1.0
    attempts.append((sd_start, sd_end))
    if rest_start or rest_end:
        attempts.append((0.0 if rest_start else 1.0, 0.0 if rest_end else 1.0))
    status = "not attempted"
    best = None
    for sd0, sd1 in attempts:
        if not (np.isfinite(sd0) and np.isfinite(sd1)):
            continue
        _, sd_vec, _ = inst.compute_parameterization(sd0, sd1)
        code = inst.problem_data.return_code
        status = str(code)
        if (code != ParameterizationReturnCode.Ok or sd_vec is None or not np.all(np.isfinite(sd_vec))
                or np.any(sd_vec < 0)):
            continue
        duration = float(ParametrizeConstAccel(path, gridpoints, sd_vec).duration)
        if np.isfinite(duration) and duration > 0 and (best is None or duration < best[0]):
            best = (duration, np.asarray(sd_vec, float))
    if best is None:
        return {"status": "failed", "duration": None, "ratio": None,
                "reason": f"toppra could not parametrize the path ({status}); the path is not "
                          "controllable under these limits or badly conditioned"}
    duration, sd_vec = best
    return {"status": "ok", "duration": duration,
            "boundary": {"start": "rest: free path velocity" if rest_start else "in motion: sd = 1",
                         "end": "rest: free path velocity" if rest_end else "in motion: sd = 1",
                         "sd_start": float(sd_vec[0]), "sd_end": float(sd_vec[-1])},
            "sd_max": float(np.max(sd_vec)), "_sd": sd_vec}


def _post_check(reference, robot, gridpoints, sd_vec, support, others, friction, c_r, tol,
                moment_length) -> dict:
    """Time-optimal profile at the reference's rate, recomputed with Pinocchio, checked densely."""
    from .retime import retime_profile

    times, u = const_accel_profile(gridpoints, sd_vec)
    dt = sample_period(reference.t)
    T = float(times[-1])
    t_rel = np.arange(0.0, T, dt)
    t_rel = np.append(t_rel[t_rel < T - 1e-9 * max(T, 1.0)], T)
    s, sd, sdd = eval_const_accel(gridpoints, sd_vec, times, u, t_rel)
    s[-1] = gridpoints[-1]
    ref = retime_profile(reference, robot, t_rel, s, sd, sdd, support=support, others=others,
                         friction=friction, c_r=c_r, moment_length=moment_length)
    check = check_limits(ref, robot, tol=tol)
    out = summary(check)
    out["samples"] = int(len(t_rel))
    out["note"] = ("toppra's time-optimal profile recomputed with Pinocchio (viscous friction, voltage, "
                   "contacts included); a failure here is expected where toppra's form cannot hold them")
    return out
