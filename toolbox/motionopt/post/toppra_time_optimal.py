"""The time-optimal profile of the toppra check's path, and its dense post-check.

Time-optimal duration of the same path: toppra's forward pass with the `seidel` solver wrapper and
the `ParametrizeConstAccel` parametrizer (toppra issues #56 and #150: the default spline
parametrizer can overshoot the limits between gridpoints). At an end where the reference is at rest
(qd = 0, so q'(s) = 0) any path velocity is still rest in joint space: the end is left free (largest
controllable value, capped at `sd_cap`); at an end in motion sd = 1 keeps the reference's end
velocity. The margin is optimized duration / time-optimal duration (>= 1 unless the optimized timing
is outside toppra's set). Its discretisation error is of the order of one grid step per end.

The profile is then sampled at the reference's rate, recomputed with Pinocchio and checked with
`limits.check_limits` (`post_check`): viscous friction, voltage and contacts, which toppra's form
cannot hold.
"""

from __future__ import annotations

import numpy as np

from .limits import check_limits, summary
from .resample import const_accel_profile, eval_const_accel, sample_period


def time_optimal_report(reference, robot, s, grid, inst, X, rest_start, rest_end) -> dict:
    """toppra's time-optimal duration, the margin optimized / time-optimal, and the post-check.

    `s`, `grid`: the check's `toppra_checks.ToppraSettings` and gridpoints; `inst`, `X`: toppra's
    problem of every counted family and its feasible sets."""
    timeopt = _time_optimal(inst, X, grid.path, grid.gridpoints, rest_start, rest_end, s.sd_cap)
    timeopt["optimized_duration"] = reference.duration
    if timeopt.get("duration"):
        timeopt["ratio"] = reference.duration / timeopt["duration"]
        if s.post_check:
            timeopt["post_check"] = _post_check(reference, robot, grid.gridpoints, timeopt.pop("_sd"),
                                                grid.support, grid.others, grid.friction, grid.c_r,
                                                s.tol, s.moment_length)
    timeopt.pop("_sd", None)
    return timeopt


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
