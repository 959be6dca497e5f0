"""The friction continuation and the solves it is made of: each solve timed as a phase, within what
is left of the optimization's time limit, on a problem relinearized about the last solution.

Why a continuation: the regularised dry friction atan(c_r qd) is stiff at the study's c_r; measured
on the Talos showcases, a soft stage first takes fewer iterations in total (docs/performance.md).
"""

from __future__ import annotations

import sys
import time


def friction_schedule(problem) -> list:
    """The c_r values solved before the study's c_r (`friction.continuation`; none without friction)."""
    friction = problem.config.get("friction") or {}
    return list(friction.get("continuation") or []) if problem.setup.friction else []


def continuation(problem, s_con, *, solver: dict, cache: dict, x0=None, progress=None,
                 time_limit: float | None = None, phases=None) -> tuple[list, object]:
    """The study's friction continuation (`friction.continuation`: c_r values below c_r), one
    solve per value; each stage starts from the previous one's x and multipliers (a stage that did
    not converge passes on its x only). Returns the stages' outcomes (none without friction) and
    the problem to solve next: linearized about the last stage, with the pairs a stage ran
    through (`run_through`) kept."""
    from ..core.phases import announce
    from ..geometry.constraint import run_through, with_pairs

    started = time.perf_counter()
    stages, x, warm = [], x0, None
    for c_r in friction_schedule(problem):
        out = timed_solve(phases, problem, s_con, x0=x, c_r=c_r, options=solver, cache=cache,
                          progress=progress, time_limit=remaining(time_limit, started),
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
            out = timed_solve(phases, problem, s_con, x0=x, c_r=c_r, options=solver, cache=cache,
                              progress=progress, time_limit=remaining(time_limit, started),
                              label=f"[c_r={c_r:g}, with {len(through)} pairs] ", warm=warm)
        stages.append(out)
        x, warm = out.x, (out if out.converged else None)
        problem = relinearize(problem, out)
    return stages, problem


def relinearize(problem, outcome, forced=()):
    """The problem with its linearized terms (self-collision) about `outcome`'s solution."""
    from ..geometry.constraint import relinearized

    return relinearized(problem, outcome.solution, forced)


def relinearize_x(problem, x, s_con):
    """The problem linearized about a decision vector (a warm start)."""
    from ..geometry.constraint import relinearized
    from .solve import solution_from_x

    return relinearized(problem, solution_from_x(problem, x, s_con))


def timed_solve(phases, *args, **kwargs):
    """solve(*args, **kwargs) timed as the 'solve' phase, its compile and symbolic build moved to
    the 'compile' and 'build' phases."""
    from ..core.phases import Phases
    from .solve import solve

    phases = phases if phases is not None else Phases()
    with phases("solve"):
        out = solve(*args, **kwargs)
        phases.transfer(out.timing.get("build_compile", 0.0), "solve", "compile")
        phases.transfer(out.timing.get("build_symbolic", 0.0), "solve", "build")
    return out


def remaining(limit, started):
    """Seconds left of `limit` since `started` (at least one), or None without a limit."""
    if not limit:
        return None
    return max(1.0, limit - (time.perf_counter() - started))


class SolveLog:
    """Every IPOPT run of one optimization, in order (continuation stages, then refinement rounds):
    its iterations and seconds, and how many quick libraries it used (their optimized build queued)."""

    def __init__(self):
        self.solves: list[tuple[int, float]] = []
        self.queued = 0

    def add(self, out):
        """Record one solve's outcome; returns it."""
        self.solves.append((out.iterations, out.solve_seconds))
        self.queued += out.timing.get("optimized_queued", 0)
        return out

    def stamp(self, out) -> None:
        """The totals into the final outcome: iterations and solve_seconds summed over every solve,
        timing["solve_iterations"] each solve's iterations."""
        out.timing["optimized_queued"] = self.queued  # libraries used quick, their optimized build queued
        out.iterations = sum(n for n, _ in self.solves)
        out.solve_seconds = sum(t for _, t in self.solves)
        out.timing["solve_iterations"] = [n for n, _ in self.solves]  # continuation stages, then rounds


class Solves:
    """What every solve of one optimization shares: the study's solver section, the function cache,
    the progress stream and phases, the time limit (counted from `started`) and the log."""

    def __init__(self, solver: dict, cache: dict, progress, phases, time_limit, started: float):
        self.solver, self.cache, self.progress, self.phases = solver, cache, progress, phases
        self.time_limit, self.started = time_limit, started
        self.log = SolveLog()

    def __call__(self, problem, s_con, *, own_cache: bool = False, **kwargs):
        """One timed solve within what is left of the time limit, recorded in the log.
        `own_cache`: with a function cache of its own (another problem of the same points, whose
        per-point Functions have the same names: optimize.guess's pre-solve)."""
        cache = {} if own_cache else self.cache
        return self.log.add(timed_solve(self.phases, problem, s_con, options=self.solver, cache=cache,
                                        progress=self.progress,
                                        time_limit=remaining(self.time_limit, self.started), **kwargs))
