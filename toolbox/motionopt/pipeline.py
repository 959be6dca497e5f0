"""One study point, end to end: build, solve (continuation, refinement), verify, then the stages
downstream of the optimizer (reference at controller rate, post-processing, exports).

`run_point(config, out_dir, warm_start)` is the study runner's default job. It writes the point's
files (solution.npz, reference.npz, post.json, exports) atomically and returns the summary record,
which the study store writes last as summary.json. A solver failure is a status, not an exception.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from .core.errors import StorageError, UserError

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


def continuation(problem, s_con, *, solver: dict, cache: dict, x0=None, progress=None,
                 time_limit: float | None = None, phases=None) -> list:
    """The study's friction continuation (`friction.continuation`: c_r values below c_r), one
    solve per value; each stage starts from the previous one's x and multipliers (a stage that did
    not converge passes on its x only). Returns the stages' outcomes (none without friction) and
    the problem to solve next: linearized about the last stage, with the pairs a stage ran
    through (`run_through`) kept.

    Why: the regularised dry friction atan(c_r qd) is stiff at the study's c_r; measured on the
    Talos showcases, a soft stage first takes fewer iterations in total (docs/performance.md)."""
    from .geometry.constraint import run_through, with_pairs
    from .core.phases import announce

    friction = problem.config.get("friction") or {}
    schedule = list(friction.get("continuation") or []) if problem.setup.friction else []
    started = time.perf_counter()
    stages, x, warm = [], x0, None
    for c_r in schedule:
        out = _timed_solve(phases, problem, s_con, x0=x, c_r=c_r, options=solver, cache=cache,
                           progress=progress, time_limit=_remaining(time_limit, started),
                           label=f"[c_r={c_r:g}] ", warm=warm)
        through = run_through(problem, out.solution)
        if through:
            # the stage ran bodies through each other before their pair was constrained: redo it
            # from its own start with those pairs (measured on the box lift: the wrists 17 cm into
            # the thighs, from which the next stage diverged)
            announce(progress or sys.stderr, "solve", f"[c_r={c_r:g}] went through "
                     f"{', '.join(through)} (pairs not yet constrained): solved again with them")
            stages.append(out)
            problem = with_pairs(problem, through)
            out = _timed_solve(phases, problem, s_con, x0=x, c_r=c_r, options=solver, cache=cache,
                               progress=progress, time_limit=_remaining(time_limit, started),
                               label=f"[c_r={c_r:g}, with {len(through)} pairs] ", warm=warm)
        stages.append(out)
        x, warm = out.x, (out if out.converged else None)
        problem = relinearize(problem, out)
    return stages, problem


def relinearize(problem, outcome, forced=()):
    """The problem with its linearized terms (self-collision) about `outcome`'s solution."""
    from .geometry.constraint import relinearized

    return relinearized(problem, outcome.solution, forced)


def relinearize_x(problem, x, s_con):
    """The problem linearized about a decision vector (a warm start)."""
    from .geometry.constraint import relinearized
    from .optimize.solve import solution_from_x

    return relinearized(problem, solution_from_x(problem, x, s_con))


def _timed_solve(phases, *args, **kwargs):
    """solve(*args, **kwargs) timed as the 'solve' phase, its compile and symbolic build moved to
    the 'compile' and 'build' phases."""
    from .core.phases import Phases
    from .optimize.solve import solve

    phases = phases if phases is not None else Phases()
    with phases("solve"):
        out = solve(*args, **kwargs)
        phases.transfer(out.timing.get("build_compile", 0.0), "solve", "compile")
        phases.transfer(out.timing.get("build_symbolic", 0.0), "solve", "build")
    return out


def _plan(problem, solver: dict, disc: dict) -> str:
    """What the optimization will do, in one line (the 'solve' phase's announcement)."""
    friction = problem.config.get("friction") or {}
    schedule = list(friction.get("continuation") or []) if problem.setup.friction else []
    stages = [f"c_r={c:g}" for c in schedule] + ([f"c_r={problem.setup.c_r:g}"] if schedule else [])
    refine = disc.get("refinement") or {}
    what = (f"{len(stages)} friction stages ({', then '.join(stages)}), each warm from the previous"
            if schedule else "one IPOPT solve")
    if refine.get("enabled", True):
        what += f"; then up to {int(refine.get('max_rounds', 3))} refinement rounds while the dense check fails"
    hessian = solver.get("hessian", "gauss-newton")
    return f"{what} ({hessian} Hessian, {'compiled' if solver.get('compile') else 'interpreted'} functions)"


def optimize(problem, *, solver: dict, warm_x=None, progress=None, cache=None, phases=None):
    """Continuation on c_r, then refinement rounds; returns (outcome, verification, rounds, s_con).
    The outcome's iterations and solve_seconds are the sums over every solve;
    timing["solve_iterations"] lists each solve's iterations (continuation stages, then rounds).

    s_con is the constraint grid (linspace of `constraint_points`), the same in every round: a
    refinement round adds the dense points where a per-point term was violated to that term only
    (`outcome.extra_points`: term name -> s values; their counts are the refinement points).

    `phases` (a `phases.Phases`): announces each solve and dense check on its stream and times
    them (default: a silent one)."""
    from .core.phases import Phases, announce
    from .verify.verify import verify

    phases = phases if phases is not None else Phases(progress)
    disc = problem.config["discretization"]
    s_con = np.linspace(0.0, 1.0, int(disc["constraint_points"]))
    cache = {} if cache is None else cache
    time_limit = float(solver.get("time_limit") or 0) or None
    started = time.perf_counter()
    announce(progress, "solve", _plan(problem, solver, disc))
    if warm_x is not None:
        problem = relinearize_x(problem, warm_x, s_con)
    stages, problem = continuation(problem, s_con, solver=solver, cache=cache, x0=warm_x,
                                   progress=progress, time_limit=time_limit, phases=phases)
    solves = [(o.iterations, o.solve_seconds) for o in stages]  # every IPOPT run, in order
    queued = sum(o.timing.get("optimized_queued", 0) for o in stages)  # quick libraries in use
    x = stages[-1].x if stages else warm_x
    stage = stages[-1] if stages and stages[-1].converged else None
    refine = disc.get("refinement") or {}
    tol = float(refine.get("tolerance", 0.01))
    extra: dict = {}  # term name -> refinement points (off s_con) of that term
    forced: list = []  # collision pairs the dense check found too close (names)
    rounds = 0
    previous = None
    while True:
        out = _timed_solve(phases, problem, s_con, x0=x, options=solver, cache=cache, progress=progress,
                           time_limit=_remaining(time_limit, started),
                           label=(f"[round {rounds}] " if rounds
                                  else f"[c_r={problem.setup.c_r:g}] " if stages else ""),
                           extra_points=extra or None,
                           warm=(previous[0] if refine.get("warm_start", True) else None)
                           if previous is not None else stage)
        solves.append((out.iterations, out.solve_seconds))
        queued += out.timing.get("optimized_queued", 0)
        if previous is None and stage is not None and not out.converged and out.status != "timeout":
            # warm multipliers at a small barrier parameter are a fragile start: measured on
            # mini_kick, a 1e-13 change of the stage's x turned the warm c_r=100 solve from
            # converged into infeasible or 500 iterations; from the x alone it converges
            announce(progress or sys.stderr, "solve", f"warm from the last stage the solve ended "
                     f"{out.status}; again from that stage's x alone")
            out = _timed_solve(phases, problem, s_con, x0=x, options=solver, cache=cache,
                               progress=progress, time_limit=_remaining(time_limit, started),
                               label=f"[c_r={problem.setup.c_r:g}, from x] ",
                               extra_points=extra or None)
            solves.append((out.iterations, out.solve_seconds))
            queued += out.timing.get("optimized_queued", 0)
        if previous is not None and not out.converged:
            # a refinement round that fails keeps the last converged solution and its check
            announce(progress or sys.stderr, "refinement",
                     f"round {rounds} did not converge ({out.solver_status}); keeping round {rounds - 1}")
            out, ver, extra = previous
            rounds -= 1
            break
        x = out.x
        factor = int(disc.get("dense_factor", 10))
        n_dense = max(factor * (len(s_con) - 1) + 1, 2)
        with phases("dense_check", f"{n_dense} points ({factor}x the constraint grid) recomputed "
                                   "with Pinocchio"):
            ver = verify(problem, out.solution, dense_factor=factor, tol=tol,
                         dyn_function=cache.get("dyn"), extra_points=out.extra_points)
        announce(progress, "dense check", f"worst violation {ver.max_violation:.3g} "
                 f"({', '.join(f'{k} {v:.2g}' for k, v in ver.families.items() if v > 0) or 'none'})")
        # collision pairs too close on the dense grid join the active set; the next solve is
        # linearized about this one
        new_pairs = sorted(set(ver.too_close_pairs) - set(forced))
        forced = sorted(set(forced) | set(ver.too_close_pairs))
        if (not refine.get("enabled", True) or not out.converged
                or ver.max_violation <= tol
                or rounds >= int(refine.get("max_rounds", 3))):
            break
        new = refinement_points(problem, ver, s_con, extra, tol)
        if not new and not new_pairs and not ver.stale_linearization:
            break
        announce(progress, "refinement", f"round {rounds + 1}: "
                 + ", ".join([f"{k} +{len(v)} points" for k, v in new.items()]
                             + ([f"self_collision +{len(new_pairs)} pairs"] if new_pairs else [])
                             + (["self_collision relinearized"] if ver.stale_linearization else []))
                 + f" (violations above the tolerance {tol:g}), warm re-solve")
        previous = (out, ver, extra)
        problem = relinearize(problem, out, forced)
        extra = {**extra, **{k: np.union1d(extra.get(k, []), v) for k, v in new.items()}}
        rounds += 1
    out.timing["optimized_queued"] = queued  # libraries used quick, their optimized build queued
    out.iterations = sum(n for n, _ in solves)
    out.solve_seconds = sum(t for _, t in solves)
    out.timing["solve_iterations"] = [n for n, _ in solves]  # continuation stages, then rounds
    out.problem = problem  # the problem the outcome solved (its linearized terms included)
    return out, ver, rounds, s_con


def refinement_points(problem, ver, s_con, extra: dict, tol: float) -> dict:
    """Term name -> new refinement points after a dense check: the dense points violating a
    family go to the per-point terms of that family that are violated themselves (verify records
    points per family, worst values per term), minus the points they already hold at (s_con and
    their `extra` points). `at:` terms hold at their instants already; closure is no limit
    (never in worst_points)."""
    new = {}
    for b in problem.terms.blocks:
        if b.at is not None or ver.terms.get(b.name, 0.0) <= tol:
            continue
        pts = np.setdiff1d(np.round(ver.worst_points.get(b.family, []), 9), np.round(s_con, 9))
        pts = np.setdiff1d(pts, np.round(extra.get(b.name, []), 9))
        if pts.size:
            new[b.name] = pts
    return new


def _remaining(limit, started):
    if not limit:
        return None
    return max(1.0, limit - (time.perf_counter() - started))


def sample_reference(problem, sol, rate: float, meta: dict | None = None):
    """The optimized motion at controller rate, recomputed with Pinocchio numerics: rows at
    t_k = k / rate exactly, the end T as the last row (`reference.controller_times`: a grid row
    when T is within 1e-3 of a period of one, else a row at T); meta["grid"] says which."""
    from .physics.numeric import reference_from_joint_motion
    from .motion.reference import controller_times, grid_description

    t, at = controller_times(0.0, sol.T, rate)
    q, qd, qdd = sol.joints(at)
    setup = problem.setup
    if setup.closed_legs or setup.closed_arms:
        from .physics.numeric import close_chains

        for k in range(len(t)):
            q[k], qd[k], qdd[k] = close_chains(problem.robot, setup, q[k], qd[k], qdd[k])
    others = sol.wrenches(at)
    info = {"support": setup.support, "others": list(setup.extra_contacts), "rate": rate,
            "grid": grid_description(t, sol.T, rate),
            "friction": setup.friction, "c_r": setup.c_r if setup.friction else None, **(meta or {})}
    if problem.object is not None:
        info["object"] = problem.object
    return reference_from_joint_motion(problem.robot, t, q, qd, qdd, support=setup.support,
                                       support_placement=setup.support_placement,
                                       other_wrenches=others, friction=setup.friction,
                                       c_r=setup.c_r, meta=info)


def run_point(config: dict, out_dir: Path, warm_start: Path | None = None) -> dict:
    """Solve one resolved study point into `out_dir`; return its summary record."""
    from .problem.build import build_problem
    from .core.atomic import write_text_atomic

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    progress = _Tee(out_dir / "solve.log", os.environ.get(PROGRESS_ENV) == "1")
    t0 = time.perf_counter()
    try:
        from .core.errors import SolverFailure
        from .core.phases import Phases
        from .optimize.posture import resolve_postures

        phases = Phases(progress)
        try:
            with phases("postures"):
                motion_config, posture_summaries = resolve_postures(config, progress)
            phases.transfer(sum(p.get("compile_seconds", 0.0) for p in posture_summaries.values()),
                            "postures", "compile")
        except SolverFailure as exc:
            return {"status": "failed", "solver_status": "posture", "error": str(exc),
                    "iterations": 0, "criterion": None, "final_time": None,
                    "phases": phases.rounded()}
        with phases("build", _describe_build(motion_config)):
            problem = build_problem(motion_config)
        warm_x, warm_error = warm_start_x(problem, warm_start)
        if warm_error:
            print(f"warm start not used: {warm_error}", file=progress, flush=True)
        solver = dict(config.get("solver") or {})
        outcome, ver, rounds, s_con = optimize(problem, solver=solver, warm_x=warm_x, progress=progress,
                                               phases=phases)
        outcome.solution.save(out_dir / "solution.npz")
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
            "refinement_rounds": rounds,
            "refinement_points": {k: len(v) for k, v in (outcome.extra_points or {}).items()},
            "constraint_points": len(s_con),
            "dense_points": ver.n_dense,
            "warm_start": str(warm_start) if warm_x is not None else None,
            "warm_start_error": warm_error,
            "postures": posture_summaries,
            **ver.energy,
        }
        geometry = _geometry_summary(outcome.problem, outcome.solution, ver, progress)
        summary["min_self_distance"] = geometry.get("min_self_distance")
        summary["self_distance"] = geometry.get("self_distance")
        summary["min_ground_clearance"] = geometry.get("min_ground_clearance")
        summary["ground_clearance"] = geometry.get("ground_clearance")
        summary["object"] = geometry.get("object")
        summary["notes"] = list(problem.terms.notes)
        summary["rest_contacts"] = ver.rest
        _downstream(outcome.problem, outcome, config, out_dir, summary, progress, phases)
        _start_background_build(outcome, progress)
        summary["phases"] = phases.rounded()
        summary["total_seconds"] = round(time.perf_counter() - t0, 3)
        write_text_atomic(out_dir / "result.json", json.dumps(summary, indent=2, default=float))
        return summary
    finally:
        progress.close()


def _start_background_build(outcome, progress) -> None:
    """When this run used quick (-O0) libraries, start their optimized build in the background now
    that the run is done (problem.background_build; during the run it would share the cores)."""
    if not outcome.timing.get("optimized_queued"):
        return
    from .core.cache import cache_dir
    from .core.phases import announce
    from .optimize.background_build import start

    pid = start(cache_dir("codegen"))
    if pid is not None:
        announce(progress, "compile", f"optimized build of the compiled code started in the background "
                 f"(pid {pid}, nice 19, a few CPU minutes once per machine): later runs solve faster")


def _geometry_summary(problem, sol, ver, progress) -> dict:
    """What the motion's geometry really is (1 kHz, coal and Pinocchio: geometry.report): the
    minimum self distance and ground clearance, and a carried object's grasp drift."""
    from .geometry.report import RATE, motion_geometry
    from .core.phases import announce

    started = time.perf_counter()
    out = motion_geometry(problem, sol)
    if problem.object is not None:
        out["object"] = {**problem.object, "drift": ver.object_drift,
                         "drift_rotation": ver.object_drift_rotation}
    parts = []
    if "min_self_distance" in out:
        d = out["self_distance"]
        parts.append(f"min self distance {out['min_self_distance'] * 1000:.1f} mm ({d['pair']}, t={d['time']:.3f} s)")
    if "min_ground_clearance" in out:
        c = out["ground_clearance"]
        parts.append(f"min ground clearance {out['min_ground_clearance'] * 1000:.2f} mm ({c['contact']} "
                     f"{c['corner']}, t={c['time']:.3f} s)")
    if parts:
        announce(progress, "geometry", f"at {RATE:g} Hz (coal, Pinocchio): " + "; ".join(parts)
                 + f" [{time.perf_counter() - started:.1f} s]")
    return out


def _describe_build(config: dict) -> str:
    """The 'build' phase's announcement: what is being built, with its sizes."""
    disc, motion = config.get("discretization") or {}, config.get("motion") or {}
    contacts = ", ".join(motion.get("contacts") or []) or "no contact"
    return (f"the optimization problem of robot {config.get('robot')} on {contacts}: "
            f"{disc.get('coefficients')} spline coefficients per joint, "
            f"{disc.get('integration_points')} integration and {disc.get('constraint_points')} "
            f"constraint points, {len(config.get('constraints') or [])} constraint terms")


def warm_start_x(problem, folder) -> tuple[np.ndarray | None, str | None]:
    """(x0 from the finished point `folder`'s solution.npz, None), or (None, why not): a missing,
    truncated or corrupt file, or one that does not fit this problem, means a cold start, never a
    failed point."""
    from .motion.solution import Solution

    if not folder:
        return None, None
    try:
        return _warm_x(problem, Solution.load(Path(folder) / "solution.npz")), None
    except UserError as exc:
        return None, str(exc)
    except (ValueError, IndexError, TypeError, np.linalg.LinAlgError) as exc:
        return None, f"{Path(folder) / 'solution.npz'}: does not fit this problem ({exc})"


def _warm_x(problem, prev):
    """Decision vector of this problem closest to a previous solution (re-fitted if shapes differ)."""
    lay = problem.layout
    C = prev.coefficients
    if C.shape != (lay.n_coef, lay.n_joints) or prev.degree != problem.spline.degree:
        s = np.linspace(0, 1, 4 * max(lay.n_coef, C.shape[0]))
        q, _, _ = prev.joints(s * prev.T)
        C = problem.spline.fit(s, q)
    W = {}
    for c in lay.wrench_contacts:
        if c in prev.wrench_coefficients and prev.wrench_coefficients[c].shape[0] == lay.n_wrench_coef:
            W[c] = prev.wrench_coefficients[c]
    return lay.x_from(C, W, prev.T)


def _downstream(problem, outcome, config, out_dir: Path, summary: dict, progress, phases=None):
    """Reference at controller rate, post-processing report, exports (each failure is recorded)."""
    from .core.phases import Phases, announce

    phases = phases if phases is not None else Phases(progress)
    post_cfg = config.get("post") or {}
    if not post_cfg.get("enabled", True):
        return
    rate = float(post_cfg.get("rate", 200.0))
    meta = {"study": config.get("name"), "status": outcome.status,
            "criterion": outcome.criterion, "final_time": outcome.solution.T}
    n = max(int(round(outcome.solution.T * rate)), 1) + 1
    with phases("reference", f"the motion at {rate:g} Hz ({n} samples) recomputed with Pinocchio"):
        ref = sample_reference(problem, outcome.solution, rate, meta)
        ref = _with_plant(ref, problem, config)
        ref.save(out_dir / "reference.npz")
    summary["reference"] = "reference.npz"
    with phases("post", "checks against the robot's limits (between the points, toppra, retiming, "
                        "ruckig transitions from and to rest)"):
        _post(problem.robot, config, post_cfg, ref, out_dir, summary)
    if summary.get("post_error"):
        announce(progress, "post", f"failed: {summary['post_error']}")
    else:
        announce(progress, "post", "ok: every check passes" if summary.get("post_ok")
                 else f"FAILED: {summary.get('post_failure') or 'see post.json'}")
    formats = list((config.get("exports") or {}).get("formats") or [])
    if formats:
        with phases("export", f"{', '.join(formats)} into export/"
                              + (" (an FMU's C is compiled once per machine)"
                                 if any(f.startswith("fmu") for f in formats) else "")):
            _export(config, formats, ref, out_dir, summary, progress)
    sim_cfg = config.get("simulate") or {}
    if sim_cfg.get("enabled"):
        variants = len(sim_cfg.get("robustness") or [])
        with phases("simulate", "the motion on the MuJoCo plant, PD + feed-forward at "
                                f"{float(sim_cfg.get('control_rate', 1000.0)):g} Hz"
                                + (f", then {variants} robustness variants" if variants else "")):
            _simulate(sim_cfg, out_dir, summary, progress)


def _with_plant(ref, problem, config: dict):
    """The reference with what a simulation plant needs in its meta (extra masses, body targets,
    the plant section that exports carry: simulate.params)."""
    from .simulate.params import plant_section
    from .simulate.run import targets_from_config

    motion = config.get("motion") or {}
    ref = ref.with_meta(extra_masses=[dict(m) for m in motion.get("extra_masses") or []],
                        targets=targets_from_config(config))
    c_r = (config.get("friction") or {}).get("c_r")
    return ref.with_meta(plant=plant_section(problem.robot, ref, {**ref.meta, "c_r": c_r or ref.meta.get("c_r")}))


def _simulate(sim_cfg: dict, out_dir: Path, summary: dict, progress) -> None:
    """The simulation stage on the point folder; its verdict into the summary (a UserError
    becomes `simulate_error`)."""
    from .core.phases import announce
    from .simulate.run import simulate_result, summary_of

    try:
        summary["simulate"] = summary_of(simulate_result(out_dir, sim_cfg, progress=progress))
    except StorageError:
        raise  # a full disk: the point stays unfinished
    except UserError as exc:
        summary["simulate_error"] = str(exc)
        announce(progress, "simulate", f"failed: {exc}")


def _post(robot, config, post_cfg, ref, out_dir: Path, summary: dict) -> None:
    """post.json and the summary's post fields (a UserError becomes `post_error`). `robot`: the
    problem's (extra masses, carried object), the only thing of the problem the checks need, so
    that `motionopt post` can rerun them from the point folder (problem.build.saved_robot)."""
    try:
        from .post import post_process, write_post_report

        options = dict(post_cfg.get("checks") or {})
        if post_cfg.get("retime_factor"):
            options["retime_factors"] = [float(post_cfg["retime_factor"])]
        unloaded = None  # the robot without the study's extra masses, for the transition into the start
        motion = config.get("motion") or {}
        if motion.get("extra_masses") or motion.get("object"):
            from .model import load_robot

            unloaded = load_robot(config["robot"])
        report = post_process(ref, robot, options, robot_without_payload=unloaded)
        write_post_report(out_dir / "post.json", report)
        summary["post_ok"] = bool(report.get("ok"))
        failures = report.get("failures") or []
        summary["post_failure"] = describe_failure(failures[0]) if failures else None
    except StorageError:
        raise  # a full disk is not a post-processing result: the point stays unfinished
    except UserError as exc:
        summary["post_error"] = str(exc)


def describe_failure(entry: dict) -> str:
    """One line for a post.json `failures` entry: 'transition_to_start: torque ratio 1.3 on
    leg_right_5_joint at 0.12 s'."""
    who = entry.get("joint") or entry.get("contact")
    ratio, at = entry.get("worst_ratio"), entry.get("time")
    text = f"{entry.get('verdict')}: {entry.get('quantity')}"
    if ratio is not None:
        text += f" ratio {ratio:.4g}"
    if who:
        text += f" on {who}"
    if at is not None:
        text += f" at {at:.3g} s"
    if entry.get("note"):
        text += f" ({entry['note']})"
    return text


def _export(config, formats, ref, out_dir: Path, summary: dict, progress) -> None:
    """The study's exports into out_dir/export (a UserError becomes `exports_error`)."""
    from .core.phases import announce

    try:
        from .export import export_reference

        paths = export_reference(ref, out_dir / "export", formats, name=config.get("name") or "motion")
        summary["exports"] = [str(p.relative_to(out_dir)) for p in paths]
    except StorageError:
        raise  # a full disk: the point stays unfinished
    except UserError as exc:
        summary["exports_error"] = str(exc)
        announce(progress, "export", f"failed: {exc}")
