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
  (`toppra_torque.dry_friction`; toppra's own u_d sign(qd) jumps to u_d where the path comes to rest). With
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

The check runs in named steps: the gridpoints and contact setup (`_grid`), one toppra constraint
family per limit (`_velocity_family`, `_acceleration_family`, `_torque_family`, whose per-gridpoint
inverse dynamics is in `toppra_torque.py`), each family alone (`_family_reports`, the advisory
ones included), every counted family together (feasible and controllable sets), then the
time-optimal duration of the same path and its dense post-check (`toppra_time_optimal.py`).
The keywords travel as one `ToppraSettings`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..core.errors import UserError
from .limits import DEFAULT_TOL, worst
from .physics import (DEFAULT_MOMENT_LENGTH, contact_setup, derived_accel_limits, friction_setup,
                      support_placement)
from .resample import path_of
from .toppra_time_optimal import time_optimal_report
from .toppra_torque import dry_friction, torque_constraint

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


def _gridpoint_indices(n_samples: int, max_gridpoints: int) -> np.ndarray:
    g = max(2, min(n_samples, int(max_gridpoints)))
    return np.unique(np.round(np.linspace(0, n_samples - 1, g)).astype(int))

@dataclass(frozen=True)
class ToppraSettings:
    """The keywords of `check_path_toppra` as one value, so its steps read what they need."""

    support: str | None = None
    others: object = None
    friction: bool | None = None
    c_r: float | None = None
    vel_limits: object = None
    accel_limits: object = None
    torque_limits: object = None
    max_gridpoints: int = 401
    tol: float = DEFAULT_TOL
    sd_cap: float = 100.0
    rest_tol: float = 1e-6
    post_check: bool = True
    moment_length: float = DEFAULT_MOMENT_LENGTH


@dataclass(frozen=True)
class _Grid:
    """Where the check looks: the resolved contact setup, the Hermite path, the gridpoints (indices
    `idx` of reference samples, their path parameters and times), the support's start placement."""

    support: str | None
    others: tuple
    friction: bool
    c_r: float | None
    path: object
    idx: np.ndarray
    gridpoints: np.ndarray
    times: np.ndarray
    placement: object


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
        return _check_path_toppra(reference, robot, inv_dyn, ToppraSettings(
            support=support, others=others, friction=friction, c_r=c_r, vel_limits=vel_limits,
            accel_limits=accel_limits, torque_limits=torque_limits, max_gridpoints=max_gridpoints,
            tol=tol, sd_cap=sd_cap, rest_tol=rest_tol, post_check=post_check,
            moment_length=moment_length))
    finally:
        logger.setLevel(level)


def _check_path_toppra(reference, robot, inv_dyn, s: ToppraSettings) -> dict:
    grid = _grid(reference, robot, s)
    families, described, advisory, advisory_families = {}, {}, {}, {}
    velocity = _velocity_family(robot, s)
    if velocity is not None:
        families["velocity"], described["velocity"] = velocity
    acceleration = _acceleration_family(reference, robot, s, grid)
    if acceleration is not None:
        cons, entry = acceleration
        if s.accel_limits is None:  # derived, not a robot limit: reported, not judged
            advisory_families["acceleration"] = cons
            entry["note"] = ADVISORY_NOTE
            advisory = {"acceleration": entry}
        else:
            families["acceleration"], described["acceleration"] = cons, entry
    memo = None
    if s.torque_limits is not False:
        families["torque"], described["torque"], memo = _torque_family(reference, robot, inv_dyn, s, grid)
    if not families:
        raise UserError("check_path_toppra: every constraint family is disabled")

    fam_reports = _family_reports(reference, robot, s, grid, families, advisory_families, described,
                                  advisory)
    inst = _toppra(grid, [c for cons in families.values() for c in cons])
    X = inst.compute_feasible_sets()
    feasible = _set_report(X, grid.times, s.tol)
    rest_start = bool(np.max(np.abs(reference.qd[0])) <= s.rest_tol)
    rest_end = bool(np.max(np.abs(reference.qd[-1])) <= s.rest_tol)
    controllable, end_set = _controllable(inst, X, grid, s, rest_end)
    timeopt = time_optimal_report(reference, robot, s, grid, inst, X, rest_start, rest_end)
    return {
        "ok": bool(feasible["ok"] and controllable["ok"]),
        "tol": s.tol,
        "gridpoints": int(len(grid.gridpoints)),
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


def _grid(reference, robot, s: ToppraSettings) -> _Grid:
    """The contact setup (arguments over reference.meta), the path and its gridpoints."""
    support, others = contact_setup(reference, robot, s.support, s.others)
    friction, c_r = friction_setup(reference, s.friction, s.c_r)
    path = path_of(reference)
    idx = _gridpoint_indices(len(reference.t), s.max_gridpoints)
    placement = support_placement(robot, reference, 0, support) if robot.floating_base else None
    return _Grid(support, others, friction, c_r, path, idx, path.s[idx], reference.t[idx], placement)


def _toppra(grid: _Grid, constraints):
    """toppra's problem of these constraints on the check's path and gridpoints."""
    import toppra.algorithm as algo

    return algo.TOPPRA(constraints, grid.path, gridpoints=grid.gridpoints, solver_wrapper="seidel",
                       parametrizer="ParametrizeConstAccel")


def _limits_entry(robot, source, lim) -> dict:
    return {"source": source, "limits": dict(zip(robot.joint_names, lim[:, 1].tolist()))}


def _velocity_family(robot, s: ToppraSettings):
    """([toppra velocity constraint], described entry); None when `vel_limits` is False."""
    from toppra import constraint as tc

    if s.vel_limits is False:
        return None
    vlim = _limits_pair(robot.actuators.qd_max if s.vel_limits is None else s.vel_limits,
                        robot.n_joints, "velocity")
    return ([tc.JointVelocityConstraint(vlim)],
            _limits_entry(robot, "qd_max" if s.vel_limits is None else "parameter", vlim))


def _acceleration_family(reference, robot, s: ToppraSettings, grid: _Grid):
    """([toppra acceleration constraint], entry) from the given or the derived limits; None when
    `accel_limits` is False. The caller files it as advisory when the limits are derived."""
    from toppra import constraint as tc

    accel_limits = s.accel_limits
    if accel_limits is False:
        return None
    if accel_limits is None or (isinstance(accel_limits, str) and accel_limits == "derived"):
        amax = derived_accel_limits(robot, reference.q[grid.idx])
        source = DERIVED_ACCEL_SOURCE
    elif isinstance(accel_limits, str):
        raise UserError(f"acceleration limits must be numbers, 'derived', None or False, got "
                        f"'{accel_limits}'", field="accel_limits")
    else:
        amax = accel_limits
        source = "parameter"
    alim = _limits_pair(amax, robot.n_joints, "acceleration")
    cons = [tc.JointAccelerationConstraint(alim, discretization_scheme=tc.DiscretizationType.Interpolation)]
    return cons, _limits_entry(robot, source, alim)


def _torque_family(reference, robot, inv_dyn, s: ToppraSettings, grid: _Grid):
    """([toppra torque constraint], described entry, inverse-dynamics cache)."""
    n = robot.n_joints
    act = robot.actuators
    tlim = _limits_pair(act.u_max if s.torque_limits is None else s.torque_limits, n, "torque")
    fric = dry_friction(act.u_d if grid.friction else np.zeros(n), grid.c_r)
    cons, memo, how = torque_constraint(reference, robot, inv_dyn, grid, tlim, fric, s.moment_length)
    entry = _limits_entry(robot, "u_max" if s.torque_limits is None else "parameter", tlim)
    entry.update({"inverse_dynamics": how, "dry_friction_fs": bool(grid.friction),
                  "dry_friction": ("2 u_d / pi atan(c_r qd) (eq. 4) at the optimized "
                                   "speeds, added to c" if grid.friction else "off")})
    return [cons], entry, memo


def _family_reports(reference, robot, s, grid, families, advisory_families, described, advisory) -> dict:
    """Each family's set report alone; the advisory ones filed into `advisory` (with `within`
    instead of `ok`, and the worst ratio at every sample of the optimized timing)."""
    loads = {"velocity": np.abs(reference.qd[grid.idx]), "acceleration": np.abs(reference.qdd[grid.idx]),
             "torque": np.abs(reference.tau[grid.idx])}
    bounds = {name: np.array([entry["limits"][j] for j in robot.joint_names])
              for name, entry in {**described, **advisory}.items()}

    def family_report(name, cons):
        rep = _set_report(_toppra(grid, cons).compute_feasible_sets(), grid.times, s.tol)
        # the most loaded joint at the worst gridpoint, by the reference's own value over the limit
        r = loads[name][rep["gridpoint"]] / bounds[name]
        j = int(np.argmax(r))
        rep["joint"], rep["joint_ratio"] = robot.joint_names[j], float(r[j])
        return rep

    reports = {name: family_report(name, cons) for name, cons in families.items()}
    for name, cons in advisory_families.items():
        entry = advisory[name]
        entry["family"] = family_report(name, cons)
        entry["family"]["within"] = entry["family"].pop("ok")
        dense = worst(np.abs(reference.qdd) / bounds[name], robot.joint_names, reference.t, s.tol)
        dense["within"] = dense.pop("ok")
        entry["reference"] = dense
    return reports


def _controllable(inst, X, grid, s, rest_end):
    """(controllable-set report, end set of sd): free at a rest end (capped at sd_cap), else 1."""
    x_end_max = X[-1, 1] if np.isfinite(X[-1, 1]) else 0.0
    sd_end_free = float(min(np.sqrt(max(x_end_max, 0.0)), s.sd_cap))
    end_set = (0.0, sd_end_free) if rest_end else (1.0, 1.0)
    K = inst.compute_controllable_sets(*end_set)
    return _set_report(K, grid.times, s.tol), end_set
