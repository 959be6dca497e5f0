"""The optimize stage of a point: the built `MotionProblem` and the study's `solver` section ->
the `Optimized` record (optimize.strategy) and the point's solution.npz, which every later stage
and the warm starts of later points read."""

from __future__ import annotations

from pathlib import Path

from ..core.sections import section


def optimize_stage(problem, solver, out_dir: Path, *, warm_x=None, progress=None, phases=None):
    """Optimize `problem` with `solver` (the schema's `Solver`), from `warm_x` when given; save
    the kept solution as out_dir/solution.npz and return the `Optimized` record."""
    from .strategy import optimize

    result = optimize(problem, solver=solve_options(section(solver, "solver")), warm_x=warm_x,
                      progress=progress, phases=phases)
    result.outcome.solution.save(Path(out_dir) / "solution.npz")
    return result


def solve_options(solver) -> dict:
    """The `Solver` section as the option mapping of the solves (`optimize.solve.solve`), which
    programmatic callers and the static postures' sub-studies give as plain data."""
    return solver.model_dump(mode="json")
