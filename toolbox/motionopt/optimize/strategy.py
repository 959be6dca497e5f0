"""The optimizer's strategy for one point: the friction continuation (`optimize.continuation`), then
refinement rounds while the dense check fails; `optimize` returns an `Optimized` record.

A refinement round adds the dense points where a per-point term was violated to that term only
(`outcome.extra_points`: term name -> s values) and the collision pairs found too close, and
re-solves warm on the problem relinearized about the last solution. A round that fails keeps the
last converged solution and its check.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from .continuation import Solves, continuation, friction_schedule, relinearize, relinearize_x
from ..problem.options import DISCRETIZATION, REFINEMENT, option
from .options import DEFAULT_GUESS, DEFAULT_HESSIAN


@dataclass(frozen=True, eq=False)
class Optimized:
    """What `optimize` found. `outcome`: the last kept solve (a `SolveOutcome`), its iterations
    and solve_seconds the sums over every solve, timing["solve_iterations"] each one's;
    `verification`: its dense check (`verify.Verification`); `rounds`: the refinement rounds kept;
    `s_con`: the constraint grid, the same in every round; `problem`: the problem the optimization
    ended on (its linearized terms included), which the stages after it read."""

    outcome: Any
    verification: Any
    rounds: int
    s_con: np.ndarray
    problem: Any


def plan(problem, solver: dict, disc: dict) -> str:
    """What the optimization will do, in one line (the 'solve' phase's announcement)."""
    schedule = friction_schedule(problem)
    stages = [f"c_r={c:g}" for c in schedule] + ([f"c_r={problem.setup.c_r:g}"] if schedule else [])
    refine = disc.get("refinement")
    what = (f"{len(stages)} friction stages ({', then '.join(stages)}), each warm from the previous"
            if schedule else "one IPOPT solve")
    if solver.get("guess", DEFAULT_GUESS) == "kinematic":
        what = "a kinematic guess (kinematic rows only), then " + what
    if option(refine, REFINEMENT, "enabled"):
        what += f"; then up to {int(option(refine, REFINEMENT, 'max_rounds'))} refinement rounds while the dense check fails"
    hessian = solver.get("hessian", DEFAULT_HESSIAN)
    return f"{what} ({hessian} Hessian, {'compiled' if solver.get('compile') else 'interpreted'} functions)"


def optimize(problem, *, solver: dict, warm_x=None, progress=None, cache=None, phases=None) -> Optimized:
    """Continuation on c_r, then refinement rounds (the module's docstring). s_con is the
    linspace of `constraint_points`. `phases` (a `core.phases.Phases`): announces each solve and
    dense check on its stream and times them (default: a silent one)."""
    from ..core.phases import Phases, announce

    phases = phases if phases is not None else Phases(progress)
    disc = problem.config["discretization"]
    s_con = np.linspace(0.0, 1.0, int(disc["constraint_points"]))
    cache = {} if cache is None else cache
    time_limit = float(solver.get("time_limit") or 0) or None
    solves = Solves(solver, cache, progress, phases, time_limit, time.perf_counter())
    announce(progress, "solve", plan(problem, solver, disc))
    if warm_x is None and solver.get("guess", DEFAULT_GUESS) == "kinematic":
        warm_x = _kinematic_start(problem, s_con, solves)
    if warm_x is not None:
        problem = relinearize_x(problem, warm_x, s_con)
    stages, problem = continuation(problem, s_con, solver=solver, cache=cache, x0=warm_x,
                                   progress=progress, time_limit=time_limit, phases=phases)
    for o in stages:
        solves.log.add(o)
    x = stages[-1].x if stages else warm_x
    stage = stages[-1] if stages and stages[-1].converged else None
    label = f"[c_r={problem.setup.c_r:g}] " if stages else ""
    result = refinement_rounds(problem, s_con, solves, disc, x=x, stage=stage, label=label)
    solves.log.stamp(result.outcome)
    return result


def _kinematic_start(problem, s_con, solves: Solves):
    """The start of `solver.guess: kinematic` (optimize.guess), or None (the straight line) when
    its pre-solve did not converge, said on the progress stream."""
    from ..core.phases import announce
    from .guess import kinematic_guess

    x, out = kinematic_guess(problem, s_con, solves)
    if x is None:
        announce(solves.progress or sys.stderr, "solve", f"kinematic guess ended {out.status}: "
                 "from the straight line instead")
    return x


def refinement_rounds(problem, s_con, solves: Solves, disc: dict, *, x, stage, label: str) -> Optimized:
    """The solve at the study's c_r (warm from the last converged continuation `stage`), then
    refinement rounds while it converges, the dense check fails and a round adds something."""
    from ..core.phases import announce

    refine = disc.get("refinement")
    tol = float(option(refine, REFINEMENT, "tolerance"))
    extra: dict = {}  # term name -> refinement points (off s_con) of that term
    forced: list = []  # collision pairs the dense check found too close (names)
    rounds, previous = 0, None
    while True:
        warm = ((previous[0] if option(refine, REFINEMENT, "warm_start") else None) if previous is not None
                else stage)
        out = solves(problem, s_con, x0=x, label=f"[round {rounds}] " if rounds else label,
                     extra_points=extra or None, warm=warm)
        if previous is None and stage is not None and not out.converged and out.status != "timeout":
            out = _again_from_x(problem, s_con, solves, x, extra, out)
        if previous is not None and not out.converged:
            announce(solves.progress or sys.stderr, "refinement",
                     f"round {rounds} did not converge ({out.solver_status}); keeping round {rounds - 1}")
            out, ver, extra = previous
            return Optimized(out, ver, rounds - 1, s_con, problem)
        x = out.x
        ver = dense_check(problem, out, s_con, disc, tol, solves)
        # collision pairs too close on the dense grid join the active set; the next solve is
        # linearized about this one
        new_pairs = sorted(set(ver.too_close_pairs) - set(forced))
        forced = sorted(set(forced) | set(ver.too_close_pairs))
        if (not option(refine, REFINEMENT, "enabled") or not out.converged
                or ver.max_violation <= tol
                or rounds >= int(option(refine, REFINEMENT, "max_rounds"))):
            return Optimized(out, ver, rounds, s_con, problem)
        new = refinement_points(problem, ver, s_con, extra, tol)
        if not new and not new_pairs and not ver.stale_linearization:
            return Optimized(out, ver, rounds, s_con, problem)
        _announce_round(solves.progress, rounds + 1, new, new_pairs, ver, tol)
        previous = (out, ver, extra)
        problem = relinearize(problem, out, forced)
        extra = {**extra, **{k: np.union1d(extra.get(k, []), v) for k, v in new.items()}}
        rounds += 1


def _again_from_x(problem, s_con, solves: Solves, x, extra: dict, failed):
    """The solve at c_r again from the last stage's x alone, after the warm one ended `failed`.

    Why: warm multipliers at a small barrier parameter are a fragile start: measured on mini_kick,
    a 1e-13 change of the stage's x turned the warm c_r=100 solve from converged into infeasible
    or 500 iterations; from the x alone it converges."""
    from ..core.phases import announce

    announce(solves.progress or sys.stderr, "solve", f"warm from the last stage the solve ended "
             f"{failed.status}; again from that stage's x alone")
    return solves(problem, s_con, x0=x, label=f"[c_r={problem.setup.c_r:g}, from x] ",
                  extra_points=extra or None)


def dense_check(problem, out, s_con, disc: dict, tol: float, solves: Solves):
    """The verify stage (`verify.stage.verify_stage`) on `out`, at the study's `dense_factor`."""
    from ..verify.options import DenseCheck
    from ..verify.stage import verify_stage

    check = DenseCheck(int(option(disc, DISCRETIZATION, "dense_factor")), tol)
    return verify_stage(problem, out, s_con, check, phases=solves.phases, progress=solves.progress,
                        dyn_function=solves.cache.get("dyn"))


def _announce_round(progress, number: int, new: dict, new_pairs: list, ver, tol: float) -> None:
    from ..core.phases import announce

    announce(progress, "refinement", f"round {number}: "
             + ", ".join([f"{k} +{len(v)} points" for k, v in new.items()]
                         + ([f"self_collision +{len(new_pairs)} pairs"] if new_pairs else [])
                         + (["self_collision relinearized"] if ver.stale_linearization else []))
             + f" (violations above the tolerance {tol:g}), warm re-solve")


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
