"""The verify stage: the dense Pinocchio check of a solve (`verify.verify`) as the optimizer's
strategy calls it after the solve at the study's c_r and after each refinement round, timed as the
'dense_check' phase, its worst violations announced. It returns the `Verification` whose figures
summary.json calls violations (the pipeline writes them); it writes no file of its own."""

from __future__ import annotations

from .options import DenseCheck


def verify_stage(problem, outcome, s_con, check: DenseCheck, *, phases, progress=None,
                 dyn_function=None):
    """The dense check of `outcome` (a `SolveOutcome` of `problem` on the constraint grid
    `s_con`) on `check`'s grid; `dyn_function`: the optimizer's dynamics, for the residual."""
    from ..core.phases import announce
    from .verify import verify

    if not isinstance(check, DenseCheck):
        raise TypeError(f"the dense check's options must be a verify.options.DenseCheck, got "
                        f"{type(check).__name__}")
    n_dense = len(check.grid(len(s_con)))
    with phases("dense_check", f"{n_dense} points ({check.factor}x the constraint grid) recomputed "
                               "with Pinocchio"):
        ver = verify(problem, outcome.solution, dense_factor=check.factor, tol=check.tolerance,
                     dyn_function=dyn_function, extra_points=outcome.extra_points)
    announce(progress, "dense check", f"worst violation {ver.max_violation:.3g} "
             f"({', '.join(f'{k} {v:.2g}' for k, v in ver.families.items() if v > 0) or 'none'})")
    return ver
