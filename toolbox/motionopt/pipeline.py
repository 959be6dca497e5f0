"""One study point, end to end, one call per stage in the order the data flows: postures, build,
optimize (continuation, refinement: optimize.strategy), the point's geometry, then the stages
downstream of the optimizer (reference at controller rate, post-processing, exports, simulation).

`run_point(config, out_dir, warm_start)` is the study runner's default job. It reads the point's
resolved config into the schema once (`study.point.point_config`) and hands each stage its frozen
section (`Solver`, `Post`, `Exports`, `Simulate`). It writes the point's files (solution.npz,
reference.npz, post.json, exports) atomically and returns the summary record, which the study
store writes last as summary.json. A solver failure is a status, not an exception.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

PROGRESS_ENV = "MOTIONOPT_PROGRESS"  # set to 1 to stream IPOPT iterations to stderr


class _Tee:
    """Write progress lines to a log file and, when asked, to stderr."""

    def __init__(self, path: Path, echo: bool):
        self.fh = open(path, "a", encoding="utf-8")
        self.echo = echo

    def write(self, text):
        self.fh.write(text)
        if self.echo:
            sys.stderr.write(text)

    def flush(self):
        self.fh.flush()
        if self.echo:
            sys.stderr.flush()

    def close(self):
        self.fh.close()


def run_point(config: dict, out_dir: Path, warm_start: Path | None = None) -> dict:
    """Solve one resolved study point into `out_dir`; return its summary record."""
    from .core.atomic import write_text_atomic
    from .core.errors import SolverFailure
    from .core.phases import Phases
    from .geometry.summary import geometry_summary
    from .optimize.background_build import start_after_run
    from .optimize.posture import resolve_postures
    from .optimize.stage import optimize_stage
    from .optimize.warm import warm_start_x
    from .problem.build import build_problem
    from .study.point import point_config

    study = point_config(config)  # read once: the stages get its sections
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    progress = _Tee(out_dir / "solve.log", os.environ.get(PROGRESS_ENV) == "1")
    t0 = time.perf_counter()
    try:
        phases = Phases(progress)
        try:
            with phases("postures"):
                motion_config, posture_summaries = resolve_postures(config, progress)
            phases.transfer(sum(p["compile_seconds"] for p in posture_summaries.values()),
                            "postures", "compile")
        except SolverFailure as exc:
            return {"status": "failed", "solver_status": "posture", "error": str(exc),
                    "iterations": 0, "criterion": None, "final_time": None,
                    "phases": phases.rounded()}
        with phases("build", _describe_build(study)):
            problem = build_problem(motion_config)
        warm_x, warm_error = warm_start_x(problem, warm_start)
        if warm_error:
            print(f"warm start not used: {warm_error}", file=progress, flush=True)
        result = optimize_stage(problem, study.solver, out_dir, warm_x=warm_x, progress=progress,
                                phases=phases)
        geometry = geometry_summary(result.problem, result.outcome.solution, result.verification, progress)
        summary = _summary(result, geometry, list(problem.terms.notes), posture_summaries,
                           warm_start if warm_x is not None else None, warm_error)
        _downstream(result.problem, result.outcome, study, out_dir, summary, progress, phases)
        start_after_run(result.outcome, progress)
        summary["phases"] = phases.rounded()
        summary["total_seconds"] = round(time.perf_counter() - t0, 3)
        write_text_atomic(out_dir / "result.json", json.dumps(summary, indent=2, default=float))
        return summary
    finally:
        progress.close()


def _summary(result, geometry: dict, notes: list, posture_summaries: dict, warm_start, warm_error) -> dict:
    """The summary record of the optimizer and what it found (`result`: an
    `optimize.strategy.Optimized`; `geometry`: `geometry.summary.geometry_summary`; `notes`: the
    problem's; `warm_start`: the folder the start came from, if one was used)."""
    outcome, ver = result.outcome, result.verification
    summary = {
        "status": outcome.status,
        "solver_status": outcome.solver_status,
        "error": outcome.error,
        "iterations": outcome.iterations,
        "solve_seconds": round(outcome.solve_seconds, 4),
        "build_seconds": round(outcome.build_seconds, 4),
        "criterion": outcome.criterion,
        "criteria": ver.criteria,
        "final_time": outcome.solution.T,
        "max_constraint_violation_dense": ver.max_violation,
        "violations_dense": ver.families,
        "violations_dense_by_term": ver.terms,
        "violations_dense_at": ver.terms_at,
        "contact_drift": ver.contact_drift,
        "contact_drift_rotation": ver.contact_drift_rotation,
        "dynamics_residual": ver.dynamics_residual,
        "refinement_rounds": result.rounds,
        "refinement_points": {k: len(v) for k, v in (outcome.extra_points or {}).items()},
        "constraint_points": len(result.s_con),
        "dense_points": ver.n_dense,
        "warm_start": str(warm_start) if warm_start is not None else None,
        "warm_start_error": warm_error,
        "postures": posture_summaries,
        **ver.energy,
        "min_self_distance": geometry.get("min_self_distance"),
        "self_distance": geometry.get("self_distance"),
        "min_ground_clearance": geometry.get("min_ground_clearance"),
        "ground_clearance": geometry.get("ground_clearance"),
        "object": geometry.get("object"),
        "notes": notes,
        "rest_contacts": ver.rest,
        **({"contact_phases": ver.phases} if ver.phases else {}),  # a contact sequence (verify.phases)
    }
    return summary


def _describe_build(study) -> str:
    """The 'build' phase's announcement: what is being built, with its sizes."""
    disc, motion = study.discretization, study.motion
    contacts = (" -> ".join("+".join(p.contacts) for p in motion.phases) if motion.phases
                else ", ".join(motion.contacts) or "no contact")
    return (f"the optimization problem of robot {study.robot} on {contacts}: "
            f"{disc.coefficients} spline coefficients per joint, "
            f"{disc.integration_points} integration and {disc.constraint_points} "
            f"constraint points, {len(study.constraints)} constraint terms")


def _downstream(problem, outcome, study, out_dir: Path, summary: dict, progress, phases=None):
    """Reference at controller rate, post-processing report, exports, simulation (each failure is
    recorded in the summary). `study`: the point's `StudyConfig`."""
    from .core.phases import Phases, announce
    from .export.stage import export_stage
    from .physics.sampling import sample_reference
    from .post.stage import post_stage
    from .simulate.stage import simulate_stage, with_plant

    phases = phases if phases is not None else Phases(progress)
    post = study.post
    if not post.enabled:
        return
    rate = float(post.rate)
    meta = {"study": study.name, "status": outcome.status,
            "criterion": outcome.criterion, "final_time": outcome.solution.T}
    n = max(int(round(outcome.solution.T * rate)), 1) + 1
    with phases("reference", f"the motion at {rate:g} Hz ({n} samples) recomputed with Pinocchio"):
        ref = with_plant(sample_reference(problem, outcome.solution, rate, meta), problem.robot, study)
        ref.save(out_dir / "reference.npz")
    summary["reference"] = "reference.npz"
    with phases("post", "checks against the robot's limits (between the points, toppra, retiming, "
                        "ruckig transitions from and to rest)"):
        post_stage(problem.robot, post, ref, out_dir, summary, motion=study.motion, robot_source=study.robot)
    if summary.get("post_error"):
        announce(progress, "post", f"failed: {summary['post_error']}")
    else:
        announce(progress, "post", "ok: every check passes" if summary.get("post_ok")
                 else f"FAILED: {summary.get('post_failure') or 'see post.json'}")
    formats = list(study.exports.formats)
    if formats:
        with phases("export", f"{', '.join(formats)} into export/"
                              + (" (an FMU's C is compiled once per machine)"
                                 if any(f.startswith("fmu") for f in formats) else "")):
            export_stage(study.exports, study.name, ref, out_dir, summary, progress)
    sim = study.simulate
    if sim.enabled:
        variants = len(sim.robustness)
        with phases("simulate", "the motion on the MuJoCo plant, PD + feed-forward at "
                                f"{float(sim.control_rate):g} Hz"
                                + (f", then {variants} robustness variants" if variants else "")):
            simulate_stage(sim, out_dir, summary, progress)
