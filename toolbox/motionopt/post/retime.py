"""The same path at another speed, re-sampled at the controller rate and recomputed with Pinocchio.

`retime(reference, robot, factor=0.5)` plays the optimized joint path at half speed (a first trial
on hardware): q'(t') = q(s), qd' = f qd(s), qdd' = f^2 qdd(s) with s = f t' and f the speed factor,
on the reference's own sample period. The duration is rounded up to a whole number of periods so the
last sample is exactly the last state of the path (the factor actually used is in
meta["retime"]["factor"]). Between the reference samples the path is the quintic Hermite curve of
`resample.HermitePath` (exact at the samples).

Everything physical is then recomputed by `numeric.reference_from_joint_motion`: base from the
support contact held where the reference had it, torques with friction (meta "friction", "c_r"),
support wrench, centres of pressure, ZMP. Further contacts (double support) keep the reference's
wrenches plus a least-squares share of the change of the base wrench (`physics.WrenchSplit`):
slower motions need less dynamic force, and that difference is spread over all feet as evenly as
the kinematics allow; where that share leaves a contact's limits (a CoP outside its sole), the
closest contact-feasible share replaces it (`WrenchSplit.feasible_share`, as for the transitions),
and samples where none exists are counted (meta["retime"]["no_feasible_distribution"]). On a fixed base, extra contact wrenches are kept as they were at that point of
the path. The result is re-checked (`limits.check_limits`) and the verdict stored in
meta["retime"]["check"].
"""

from __future__ import annotations

import numpy as np

from ..physics import numeric
from ..core.errors import UserError
from .limits import DEFAULT_TOL, check_limits, summary
from .phases import air_at, retimed_phases
from .physics import (DEFAULT_MOMENT_LENGTH, WrenchSplit, contact_setup, friction_setup, full_state,
                      support_placement)
from .resample import path_of, sample_period, uniform_grid, warp


def _interp_wrench(reference, name, s):
    t = reference.t - reference.t[0]
    w = reference.grasp[name] if name in reference.grasp else reference.wrenches[name]
    return np.stack([np.interp(s, t, w[:, i]) for i in range(6)], axis=1)


def reference_from_states(robot, t, q, v, a, *, support, placement, others=(), others_ref=None,
                          base_ref=None, friction=True, c_r=100.0, moment_length=DEFAULT_MOMENT_LENGTH,
                          meta=None, distribution="least_squares", info=None, grasp=None, air=None):
    """Full Reference of joint states with the extra contacts' wrenches shared among the contacts.

    others_ref: contact -> (M, 6) wrenches to start from (reference distribution); base_ref: (M, 6)
    base rows of RNEA they balance: the others get those wrenches plus their least-squares share of
    the change of the base wrench (`WrenchSplit.others_for`). Both None: the whole base wrench is
    shared by least squares. distribution "feasible": that least-squares share is the preferred one
    of `WrenchSplit.feasible_share`, kept where it is inside every contact's limits, else replaced
    by the closest share that is (the preferred one at samples where none exists); `info` (a dict)
    then receives "infeasible_samples" and "infeasible_times" (the first 20). grasp: a carried
    object's grasp wrenches (name -> (M, 6)), applied as given (internal: they change no base row).
    air: per state the contacts in the air (contact phases, `post.phases.air_at`): they take no
    share of the change (`WrenchSplit.air`).
    """
    if distribution not in ("least_squares", "feasible"):
        raise ValueError(f"unknown wrench distribution {distribution!r}")
    other_wrenches = {}
    if others and robot.floating_base:
        split = WrenchSplit(robot, support, others, moment_length)
        other_wrenches = {c: np.zeros((len(t), 6)) for c in others}
        bad = []
        data = robot.new_data()  # one scratch workspace for the base states of this call
        for k in range(len(t)):
            qf, vf, af = full_state(robot, support, placement, q[k], v[k], a[k], data=data)
            ref_k = {c: others_ref[c][k] for c in others} if others_ref is not None else None
            split.air = air[k] if air is not None else frozenset()
            w = split.others_for(qf, vf, af, base_ref[k] if base_ref is not None else None, ref_k)
            if distribution == "feasible":
                w, ok = split.feasible_share(qf, split.base_rows(qf, vf, af), prefer=w)
                if not ok:
                    bad.append(k)
            for c in others:  # a contact in the air carries nothing (the solvers' last 1e-6 too)
                other_wrenches[c][k] = 0.0 if c in split.air else w[c]
        if info is not None and distribution == "feasible":
            info["infeasible_samples"] = len(bad)
            info["infeasible_times"] = [float(t[k]) for k in bad[:20]]
    elif others:
        if others_ref is None:
            raise UserError("a fixed-base motion with extra contacts needs their wrenches")
        other_wrenches = {c: np.asarray(others_ref[c]) for c in others}
    if robot.grasps and robot.floating_base:
        other_wrenches.update(_grasp_wrenches(robot, t, q, v, a, support, placement, other_wrenches,
                                              grasp, friction, c_r, info))
    else:
        other_wrenches.update({g: np.asarray(w, float) for g, w in (grasp or {}).items()})
    return numeric.reference_from_joint_motion(
        robot, t, q, v, a, support=support if robot.floating_base else None,
        support_placement=placement, other_wrenches=other_wrenches or None,
        friction=friction, c_r=c_r, meta=meta)


def _grasp_wrenches(robot, t, q, v, a, support, placement, wrenches, prefer, friction, c_r, info):
    """Per sample, a carried object's grasp wrenches chosen within the joint limits
    (`grasps.choose_grasp_wrench`, `prefer` = the reference's where given); counts into `info`."""
    from ..dynamics.friction import joint_friction
    from .grasps import choose_grasp_wrench, grasp_torque_map

    names = list(robot.grasps)
    act = robot.actuators
    out = {g: np.zeros((len(q), 6)) for g in names}
    counts = {"preferred": 0, "least_squares": 0, "minimax": 0}
    bad = []
    data = robot.new_data()
    for k in range(len(q)):
        qf, vf, af = full_state(robot, support, placement, q[k], v[k], a[k], data=data)
        fr = joint_friction(v[k], act.u_v, act.u_d, c_r) if friction else np.zeros(robot.n_joints)
        tau0, B = grasp_torque_map(robot, qf, vf, af, support, {c: w[k] for c, w in wrenches.items()},
                                   names, fr, data=data)
        pref = np.concatenate([prefer[g][k] for g in names]) if prefer else None
        w, r, how = choose_grasp_wrench(robot, tau0, B, v[k], prefer=pref)
        counts[how] += 1
        if r > 1.0:
            bad.append(k)
        for i, g in enumerate(names):
            out[g][k] = w[6 * i:6 * i + 6]
    if info is not None:
        info["grasp_wrench"] = {**counts, "no_wrench_within_limits": len(bad),
                                "no_wrench_times": [float(t[k]) for k in bad[:20]]}
    return out


def retime_profile(reference, robot, t_rel, s, sd, sdd, *, support=None, others=None, friction=None,
                   c_r=None, moment_length=DEFAULT_MOMENT_LENGTH, meta=None, distribution="feasible",
                   info=None):
    """Reference of the reference's path under the timing law s(t) given at times `t_rel` (from 0).

    distribution, info: as in `reference_from_states` (the reference's wrenches plus the
    least-squares share of the change, kept inside the contacts' limits where possible)."""
    support, others = contact_setup(reference, robot, support, others)
    friction, c_r = friction_setup(reference, friction, c_r)
    path = path_of(reference)
    s = np.clip(np.asarray(s, float), *path.path_interval)
    sd = np.broadcast_to(np.asarray(sd, float), s.shape)
    sdd = np.broadcast_to(np.asarray(sdd, float), s.shape)
    q, v, a = warp(path, s, sd, sdd)
    placement = support_placement(robot, reference, 0, support) if robot.floating_base else None
    others_ref = base_ref = None
    air = air_at(reference, reference.t[0] + s)  # contact phases: the contacts in the air at s
    if others:
        others_ref = {c: _interp_wrench(reference, c, s) for c in others}
        for k, names in enumerate(air or ()):  # zero in the air, not a blend of the rows around a switch
            for c in names & set(others_ref):
                others_ref[c][k] = 0.0
        if robot.floating_base:
            # Base rows at the reference timing (sd = 1, sdd = 0) at the same path points.
            split = WrenchSplit(robot, support, others, moment_length)
            qr, vr, ar = warp(path, s, np.ones_like(s), np.zeros_like(s))
            data = robot.new_data()
            base_ref = np.array([split.base_rows(*full_state(robot, support, placement, qr[k], vr[k], ar[k],
                                                             data=data)) for k in range(len(s))])
    t_new = reference.t[0] + np.asarray(t_rel, float)
    full_meta = {**(reference.meta or {}), "support": support, "others": list(others),
                 "friction": friction, "c_r": c_r, **(meta or {})}
    if full_meta.get("contact_phases"):  # the phases move with the timing law
        full_meta["contact_phases"] = retimed_phases(full_meta["contact_phases"], s, t_new)
    return reference_from_states(robot, t_new, q, v, a,
                                 support=support, placement=placement, others=others,
                                 others_ref=others_ref, base_ref=base_ref, friction=friction, c_r=c_r,
                                 moment_length=moment_length, meta=full_meta,
                                 distribution=distribution, info=info,
                                 air=air,
                                 grasp={g: _interp_wrench(reference, g, s) for g in reference.grasp})


def retime(reference, robot, factor: float | None = None, duration: float | None = None, *,
           rate: float | None = None, support=None, others=None, friction=None, c_r=None,
           moment_length: float = DEFAULT_MOMENT_LENGTH, check: bool = True, tol: float = DEFAULT_TOL,
           distribution: str = "feasible"):
    """The reference's path at speed `factor` (0.5 = half speed) or lasting `duration` [s].

    Parameters
    ----------
    reference : Reference
        Sampled motion (its sample period is kept unless `rate` [Hz] is given).
    robot : RobotModel
    factor, duration : float
        Exactly one: speed factor (> 0) or new duration (> 0, rounded up to whole periods).
    support, others, friction, c_r
        Contact setup and friction model; default from reference.meta.
    moment_length : float
        Length [m] scaling moments against forces in the least-squares wrench sharing.
    distribution : "feasible" or "least_squares"
        Double support: the reference's wrenches plus the least-squares share of the change of the
        base wrench, replaced by the closest contact-feasible share where it leaves a contact's
        limits ("feasible", `WrenchSplit.feasible_share`); or kept as it is ("least_squares").
    check : bool
        Run `check_limits` on the result and store its summary in meta["retime"]["check"].

    Returns
    -------
    Reference
        Same path, new timing, physics recomputed; meta["retime"] = {factor, requested, duration,
        source_duration, rate, wrench_sharing, check}, plus no_feasible_distribution
        {infeasible_samples, infeasible_times} for a floating base with further contacts and the
        feasible distribution.
    """
    if (factor is None) == (duration is None):
        raise UserError("retime: give exactly one of factor or duration")
    T = reference.duration
    if T <= 0:
        raise UserError("retime: the reference has no duration")
    if factor is not None:
        if not np.isfinite(factor) or factor <= 0:
            raise UserError(f"retime: speed factor must be > 0, got {factor}")
        target = T / factor
    else:
        if not np.isfinite(duration) or duration <= 0:
            raise UserError(f"retime: duration must be > 0, got {duration}")
        target = float(duration)
    dt = 1.0 / rate if rate else sample_period(reference.t)
    grid, T_new = uniform_grid(target, dt)
    f = T / T_new
    s = f * grid
    s[-1] = T
    info = {"factor": f, "requested": {"factor": factor, "duration": duration}, "duration": T_new,
            "source_duration": T, "rate": 1.0 / dt,
            "wrench_sharing": "reference wrenches + least-squares share of the base-wrench change "
                              f"(moments / {moment_length} m)"
                              + (", the closest contact-feasible share where it leaves a contact's "
                                 "limits" if distribution == "feasible" else "")}
    dist = {}
    out = retime_profile(reference, robot, grid, s, f, 0.0, support=support, others=others,
                         friction=friction, c_r=c_r, moment_length=moment_length, meta={"retime": info},
                         distribution=distribution, info=dist)
    grasp_info = dist.pop("grasp_wrench", None)
    if grasp_info is not None:
        info = {**info, "grasp_wrench": grasp_info}
        out = out.with_meta(retime=info)
    if dist:
        info = {**info, "no_feasible_distribution": dist}
        out = out.with_meta(retime=info)
    if check:
        info = {**info, "check": summary(check_limits(out, robot, tol=tol))}
        out = out.with_meta(retime=info)
    return out
