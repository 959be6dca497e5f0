"""The post stage: every post-processing check of one reference, as the content of `post.json`.

`post_process(reference, robot, options)` runs, in order:

1. `limits`: dense check of the reference itself (`check_limits`);
2. `toppra`: the optimized timing against toppra's feasible and controllable sets, and the
   time-optimal duration of the same path (`check_path_toppra`), whose own dense post-check covers
   what toppra cannot hold (viscous friction, voltage, contacts);
3. `jerk`: velocity / acceleration / jerk of the sampled positions (`check_jerk`);
4. `retime`: for every speed factor of `options.retime_factors` (default 0.5), the retimed
   reference recomputed with Pinocchio and checked again (limits and jerk);
5. `transitions`: ruckig transitions from the rest posture to the first state and from the last
   state back to rest, their physics (Pinocchio, contact wrenches shared by least squares) and the
   jerk check of the whole command sequence transition + motion + transition (`transitions.py`);
6. `geometry`: self distance and ground clearance (`geometry.py`);
7. `phases` (a contact sequence only): per phase the contacts on the ground and their drift, the
   wrench and lowest sole corner of those in the air, the sole speed at touch-down (`phases.py`).

Limits derived from others (acceleration u_max / max M_jj, jerk a / jerk_time) are *advisory*
unless the options give real ones (`accel_limits`, `jerk_limits`, or "derived" to count them):
reported with joint, ratio and time ("advisory"), outside toppra's sets and the verdicts.
`failures` lists every failing check flat (verdict, quantity, joint or contact, worst ratio, time;
`failures.py`); `summary_text.format_post_summary(report)` (or `python -m motionopt.post
post.json`) prints it as text. The options and their parsers are in `options.py`.

It writes nothing: `write_post_report(path, report)` does, atomically. Every number is JSON-safe
(NaN and infinities become null, `motionopt.core.jsonsafe`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from ..core.atomic import write_text_atomic
from ..core.jsonsafe import json_safe
from .failures import collect_advisory, collect_failures
from .limits import check_limits
from .options import resolve_options
from .physics import contact_setup, friction_setup
from .resample import sample_period
from .ruckig_checks import KinematicLimits, check_jerk

# /2: derived acceleration / jerk limits are advisory (toppra.advisory, jerk.advisory, top-level
# "advisory"), jerk.limit_sources replaces jerk.accel_source, top-level "failures" (docs/post.md).
FORMAT = "motionopt.post/2"

NOTES = [
    "ratios: 1 is exactly at the limit; a check passes when its worst ratio <= 1 + tol",
    "toppra's form holds velocity, acceleration, rigid-body torque and dry friction; viscous "
    "friction, the voltage limit and contact stability are checked by Pinocchio numerics on the "
    "reference (limits), the retimed references (retime) and the time-optimal profile "
    "(toppra.time_optimal.post_check)",
    "double support: extra contact wrenches = reference wrenches + least-squares share of the "
    "change of the base wrench (toppra; retime: the closest contact-feasible share where that "
    "one leaves a sole); transitions share the whole base wrench, contact-feasible where possible",
    "advisory: limits derived from others (u_max / max M_jj, a / jerk_time), not the robot's: "
    "reported with joint, ratio and time, not judged; accel_limits / jerk_limits make real ones count",
]


@dataclass(frozen=True)
class ContactSetup:
    """The contact setup every step shares (options over reference.meta), and the sample period."""

    support: str | None
    others: tuple
    friction: bool
    c_r: float | None
    dt: float


def write_post_report(path, report: dict) -> Path:
    """Write `report` as JSON to `path` atomically (a crash never leaves half a file)."""
    text = json.dumps(json_safe(report), indent=2, allow_nan=False, sort_keys=False)
    return write_text_atomic(path, text + "\n")


def post_process(reference, robot, options=None, *, robot_without_payload=None) -> dict:
    """Every post-processing check of `reference`; the returned dict is the post.json content.

    Parameters
    ----------
    reference : Reference
        Optimized motion sampled at the controller rate, meta with support/others/friction/c_r.
    robot : RobotModel
        The robot the motion was optimized for (with the study's extra masses merged in).
    options : PostOptions or mapping, optional
    robot_without_payload : RobotModel, optional
        The same robot without the study's extra masses (the pipeline gives it when the study has
        some): the transitions the `transition_payload` option marks as not carrying are checked
        on it. None: every transition is checked on `robot`.

    Returns
    -------
    dict
        {"format", "robot", "reference", "options", "limits", "toppra", "jerk", "retime",
        "transitions", "geometry", "verdict", "ok", "failures", "advisory", "notes"}; see
        docs/post.md.
    """
    from .transitions import transitions_report

    opt = resolve_options(options, robot, robot_without_payload)
    setup = _contact_setup(reference, robot, opt)
    report = _header(reference, robot, opt, setup)
    verdict = {}

    lim = check_limits(reference, robot, tol=opt.tol)
    report["limits"] = lim
    verdict["limits"] = lim["ok"]

    tp = _toppra_step(reference, robot, opt, setup, report, verdict)
    jerk_limits, advisory, sources = _motion_check_limits(robot, reference, opt, opt.accel_limits, tp)
    jk = check_jerk(reference, jerk_limits, tol=opt.tol, advisory=advisory)
    jk["limit_sources"] = sources
    report["jerk"] = jk
    verdict["jerk"] = jk["ok"]

    report["retime"] = _retime_step(reference, robot, opt, setup, jerk_limits, advisory, verdict)
    report["transitions"] = transitions_report(reference, robot, opt, setup, jerk_limits, advisory,
                                               verdict, robot_without_payload)
    _geometry_step(reference, robot, opt, setup, report, verdict)
    _phases_step(reference, robot, report, verdict)

    report["verdict"] = verdict
    report["ok"] = bool(all(verdict.values()))
    report["failures"] = collect_failures(report)
    report["advisory"] = collect_advisory(report)
    report["notes"] = list(NOTES)
    return report


def _contact_setup(reference, robot, opt) -> ContactSetup:
    support, others = contact_setup(reference, robot, opt.support, opt.others)
    friction, c_r = friction_setup(reference, opt.friction, opt.c_r)
    return ContactSetup(support, others, friction, c_r, sample_period(reference.t))


def _header(reference, robot, opt, setup) -> dict:
    """The report's first keys: format, robot, what the reference is, the options as resolved."""
    return {
        "format": FORMAT,
        "robot": robot.name,
        "reference": {"duration": reference.duration, "samples": int(len(reference.t)),
                      "rate": 1.0 / setup.dt, "support": setup.support, "others": list(setup.others),
                      "friction": setup.friction, "c_r": setup.c_r,
                      "start_at_rest": bool(np.allclose(reference.qd[0], 0)),
                      "end_at_rest": bool(np.allclose(reference.qd[-1], 0))},
        "options": {f.name: getattr(opt, f.name) for f in fields(opt)},
    }


def _toppra_step(reference, robot, opt, setup, report, verdict):
    """report["toppra"] (and its verdict unless skipped); returns the toppra report or None."""
    from .toppra_checks import check_path_toppra

    if not opt.toppra:
        report["toppra"] = {"status": "skipped"}
        return None
    tp = check_path_toppra(reference, robot, support=setup.support, others=setup.others,
                           friction=setup.friction, c_r=setup.c_r, accel_limits=opt.accel_limits,
                           max_gridpoints=opt.toppra_gridpoints, tol=opt.tol,
                           post_check=opt.time_optimal_check)
    report["toppra"] = tp
    verdict["toppra"] = tp["ok"]
    return tp


def _retime_step(reference, robot, opt, setup, jerk_limits, advisory, verdict) -> list:
    """One entry per speed factor: the retimed reference's limits and jerk (a verdict each)."""
    from .retime import retime

    retimed = []
    for f in opt.retime_factors:
        r = retime(reference, robot, factor=float(f), support=setup.support, others=setup.others,
                   friction=setup.friction, c_r=setup.c_r, check=False)
        entry = {"factor": r.meta["retime"]["factor"], "requested_factor": float(f),
                 "duration": r.duration, "limits": check_limits(r, robot, tol=opt.tol),
                 "jerk": check_jerk(r, jerk_limits, tol=opt.tol, advisory=advisory)}
        for key in ("grasp_wrench", "no_feasible_distribution"):
            if key in r.meta["retime"]:
                entry[key] = r.meta["retime"][key]
        entry["ok"] = bool(entry["limits"]["ok"] and entry["jerk"]["ok"])
        verdict[f"retime_{f:g}"] = entry["ok"]
        retimed.append(entry)
    return retimed


def _geometry_step(reference, robot, opt, setup, report, verdict) -> None:
    if not opt.geometry:
        report["geometry"] = {"status": "skipped"}
        return
    from .geometry import geometry_check

    report["geometry"] = geometry_check(reference, robot, setup.support, setup.others)
    verdict["geometry"] = report["geometry"]["ok"]


def _phases_step(reference, robot, report, verdict) -> None:
    """A contact sequence's figures phase by phase (post.phases); nothing for one set of
    supports, so single-phase reports keep their keys."""
    from .phases import phase_figures

    figures = phase_figures(reference, robot)
    if figures:
        report["phases"] = figures
        verdict["phases"] = figures["ok"]


def _motion_check_limits(robot, reference, opt, accel, toppra_report):
    """Limits of the motion's jerk checks and which of them count: (KinematicLimits, advisory
    quantities, limit_sources)."""
    from .physics import derived_accel_limits
    from .toppra_checks import DERIVED_ACCEL_SOURCE, _gridpoint_indices

    v = opt.jerk_velocity_fraction * np.asarray(robot.actuators.qd_max, dtype=float)
    sources = {"velocity": {"source": f"{opt.jerk_velocity_fraction:g} qd_max", "counts": True}}
    if opt.jerk_accel_time is not None:
        a = v / opt.jerk_accel_time
        sources["acceleration"] = {"source": f"post option jerk_accel_time: velocity limit / "
                                             f"{opt.jerk_accel_time:g} s", "counts": True}
    elif isinstance(accel, np.ndarray):
        a = accel
        sources["acceleration"] = {"source": "post option accel_limits", "counts": True}
    elif accel is False:
        a = v / 0.25
        sources["acceleration"] = {"source": "velocity limit / 0.25 s (accel_limits false: none given)",
                                   "counts": False}
    else:
        tp = (toppra_report or {})
        entry = tp.get("constraints", {}).get("acceleration") or tp.get("advisory", {}).get("acceleration")
        if entry is not None:
            a = np.array([entry["limits"][j] for j in robot.joint_names])
        else:  # toppra skipped: the same derived limits, from the same gridpoints
            a = derived_accel_limits(robot, reference.q[_gridpoint_indices(len(reference.t),
                                                                           opt.toppra_gridpoints)])
        sources["acceleration"] = {"source": DERIVED_ACCEL_SOURCE, "counts": accel == "derived"}
    if isinstance(opt.jerk_limits, np.ndarray):
        j = opt.jerk_limits
        sources["jerk"] = {"source": "post option jerk_limits", "counts": True}
    else:
        j = a / opt.jerk_time
        sources["jerk"] = {"source": f"derived: acceleration limit / {opt.jerk_time:g} s",
                           "counts": opt.jerk_limits == "derived"}
    advisory = [k for k, src in sources.items() if not src["counts"]]
    return KinematicLimits(v, a, j), advisory, sources
