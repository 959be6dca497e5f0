"""Solve a transcribed problem with IPOPT and report the outcome as data (status plus record).

An infeasible or unconverged problem is a result, not an exception: the caller writes it down.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..core.phases import announce
from ..problem.build import MotionProblem
from .nlp import Transcription
from ..motion.solution import Solution
from .start import default_guess, solution_from_x  # noqa: F401 (callers import them here)

_STATUS = {
    "Solve_Succeeded": "converged",
    "Solved_To_Acceptable_Level": "converged",
    "Infeasible_Problem_Detected": "infeasible",
    "Maximum_Iterations_Exceeded": "max_iterations",
    # IPOPT's own time budget ends the iterations like max_iter does (solver_status tells which);
    # "timeout" is the study driver's word for a point it had to kill.
    "Maximum_WallTime_Exceeded": "max_iterations",
    "Maximum_CpuTime_Exceeded": "max_iterations",
}


@dataclass
class SolveOutcome:
    status: str
    solver_status: str
    iterations: int
    solve_seconds: float
    build_seconds: float
    criterion: float
    x: np.ndarray
    lam_g: np.ndarray
    solution: Solution
    timing: dict = field(default_factory=dict)
    max_violation_points: float = 0.0
    lam_x: np.ndarray | None = None           # bound multipliers (for warm starts)
    g_keys: list | None = None                # Transcription.row_keys() of lam_g's rows
    extra_points: dict | None = None          # refinement points per term the solve used
    aux_keys: list | None = None              # Transcription.aux_keys() of x's own variables
    error: str | None = None                  # why a failed solve failed, one line

    @property
    def converged(self) -> bool:
        return self.status == "converged"


class _Progress(ca.Callback):
    """IPOPT iteration callback: one line per `every` iterations (objective, constraint violation)."""

    def __init__(self, n_x, n_g, lbg, ubg, stream, every=1, label=""):
        ca.Callback.__init__(self)
        self.n_x, self.n_g, self.lbg, self.ubg = n_x, n_g, lbg, ubg
        self.stream, self.every, self.label, self.k = stream, every, label, 0
        self.start = time.perf_counter()
        self.construct("progress", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n == "f":
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.n_x)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.n_g)
        return ca.Sparsity(0, 0)

    def eval(self, args):
        if self.k % self.every == 0:
            g = np.array(args[ca.nlpsol_out().index("g")]).ravel()
            viol = float(np.max(np.concatenate([[0.0], self.lbg - g, g - self.ubg]))) if g.size else 0.0
            f = float(args[ca.nlpsol_out().index("f")])
            print(f"{self.label}iter {self.k:4d}  objective {f: .6e}  max violation {viol:.2e}  "
                  f"{time.perf_counter() - self.start:6.1f} s", file=self.stream, flush=True)
        self.k += 1
        return [0]


def failure_message(solver_status: str, ipopt: dict) -> str | None:
    """One line saying why IPOPT ended without a result (None for a converged or limited run)."""
    if _STATUS.get(solver_status, "failed") != "failed":
        return None
    if solver_status == "Invalid_Option":
        from .ipopt_options import BUILT_IN_SOLVERS

        ls = ipopt.get("linear_solver", "mumps")
        if ls not in BUILT_IN_SOLVERS:
            return (f"linear solver '{ls}' is not available: IPOPT could not load it at run time "
                    f"(HSL / Pardiso library not installed; expected one of: {', '.join(BUILT_IN_SOLVERS)})")
        return "IPOPT refused its options (Invalid_Option): a value outside IPOPT's range"
    return f"IPOPT ended with {solver_status}"


def linear_solver_available(name: str) -> bool:
    """Whether this IPOPT can use linear solver `name` (a two-variable problem, milliseconds)."""
    x = ca.SX.sym("x", 2)
    solver = ca.nlpsol("probe", "ipopt", {"x": x, "f": ca.sumsqr(x - 1)},
                       {"ipopt": {"linear_solver": name, "print_level": 0, "sb": "yes"},
                        "print_time": False, "error_on_fail": False})
    solver(x0=[0.0, 0.0])
    return solver.stats().get("return_status") != "Invalid_Option"


def _iterations(stats: dict, ipopt: dict) -> int:
    """IPOPT's iteration count; 0 when it never started (casadi then reports uninitialised memory:
    iterations -812998992 in a summary; also a small number, e.g. 1 after other solves in the
    same process, so an option IPOPT refused counts 0 whatever the stat says)."""
    if stats.get("return_status") == "Invalid_Option":
        return 0
    n = stats.get("iter_count", 0)
    try:
        n = int(n)
    except (TypeError, ValueError):
        return 0
    return n if 0 <= n <= int(ipopt.get("max_iter", 3000)) + 1 else 0


def default_threads() -> int:
    """Threads for the per-point evaluations: $MOTIONOPT_THREADS, else $OMP_NUM_THREADS (the study
    runner sets it to cores / workers for its point processes), else the cores this process may use."""
    for var in ("MOTIONOPT_THREADS", "OMP_NUM_THREADS"):
        value = os.environ.get(var, "").strip()
        if value.isdigit() and int(value) > 0:
            return int(value)
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


# Measured (docs/performance.md, Solve): on the Talos kick and lift the monotone barrier update
# needs about as many iterations as 'adaptive' but half the factorizations (fewer inertia
# corrections at very small mu), so IPOPT's own time halves. A study's solver.options override it.
# mumps_mem_percent: IPOPT asks MUMPS for 10x its workspace estimate by default; on these small,
# dense KKT systems zeroing that memory at every factorization cost ~20% of IPOPT's time (system
# time); IPOPT enlarges the workspace itself when MUMPS reports it is short.
IPOPT_DEFAULTS = {"mu_strategy": "monotone", "mumps_mem_percent": 10}


def _warm_multipliers(tr: Transcription, warm: SolveOutcome, keys: list) -> tuple[np.ndarray, np.ndarray]:
    """(lam_x0, lam_g0) from a previous outcome of the same problem: rows with the same key
    (`keys`: tr.row_keys()) keep their multiplier, new rows (added constraint points) start at 0."""
    lam_x = (np.zeros(tr.n_x) if warm.lam_x is None
             else tr.full_lam_x(warm.lam_x, warm.aux_keys))
    old = dict(zip(warm.g_keys or [], warm.lam_g))
    return lam_x, np.array([old.get(k, 0.0) for k in keys])


WARM_START_OPTIONS = {"warm_start_init_point": "yes", "warm_start_bound_push": 1e-9,
                      "warm_start_bound_frac": 1e-9, "warm_start_slack_bound_push": 1e-9,
                      "warm_start_slack_bound_frac": 1e-9, "warm_start_mult_bound_push": 1e-9,
                      "mu_init": 1e-6}
# A warm start whose problem has rows the previous one had not (refinement points: violated rows
# with zero multipliers) starts from a larger barrier parameter. Measured (docs/performance.md,
# "Solve", variants pipeline / pipeline-mu6): the first refinement round takes 79 instead of 108
# iterations on the throw, 60 instead of 93 on the lift (whose total is higher: two more rounds).
NEW_ROWS_MU_INIT = 1e-4


def solve(problem: MotionProblem, s_con: np.ndarray, *, x0: np.ndarray | None = None,
          c_r: float | None = None, options: dict | None = None, cache: dict | None = None,
          progress=None, time_limit: float | None = None, label: str = "",
          warm: SolveOutcome | None = None, extra_points: dict | None = None) -> SolveOutcome:
    """One IPOPT solve on the given constraint points. `options` is the study's `solver` section
    (plus, for programmatic callers, `threads`: per-point evaluation threads, default
    `default_threads()`).

    `warm`: a previous outcome of the same problem (e.g. before constraint points were added or
    c_r changed): IPOPT starts from its x and multipliers (`WARM_START_OPTIONS`, overridable in
    `options["options"]`); `x0` defaults to its x.

    `extra_points`: refinement points per constraint term (term name -> s values), where that term
    only holds in addition to `s_con` (`Transcription`)."""
    opts = {"hessian": "gauss-newton", "tol": 1e-6, "max_iter": 500, "linear_solver": "mumps",
            "print_level": 0, "compile": False, "options": {}, "threads": None}
    opts.update(options or {})
    t0 = time.perf_counter()
    threads = int(opts["threads"] or default_threads())
    tr = Transcription(problem, s_con, hessian=opts["hessian"], compile=bool(opts["compile"]), cache=cache,
                       threads=threads, extra_points=extra_points, progress=progress)
    keys = tr.row_keys()  # one per row of g: carries multipliers between transcriptions
    ipopt = ipopt_settings(opts, time_limit, warm, keys)
    solver, callback = _nlpsol(tr, ipopt, progress, label)  # noqa: F841 (callback: kept alive)
    build = time.perf_counter() - t0
    args = start_point(problem, tr, keys, x0=x0, c_r=c_r, warm=warm)
    if progress is not None:
        start = ("warm from the previous solve" if warm is not None
                 else "from the default guess" if x0 is None else "from the given start")
        announce(progress, "solve" + (f" {label.strip()}" if label.strip() else ""),
                 f"IPOPT on {tr.n_x} variables and {tr.g.numel()} constraints, {start}")
    t1 = time.perf_counter()
    res = solver(**args)
    elapsed = time.perf_counter() - t1
    return _outcome(problem, tr, solver.stats(), res, ipopt, keys, solve_seconds=elapsed,
                    build_seconds=build, threads=threads)


def ipopt_settings(opts: dict, time_limit: float | None, warm: SolveOutcome | None, keys: list) -> dict:
    """IPOPT's options for one solve: the solver section `opts` (its `options` last, in IPOPT's
    spelling: `ipopt_options.to_ipopt`), the time limit, the warm start's (`WARM_START_OPTIONS`,
    a larger barrier parameter when the problem has rows `warm` had not)."""
    from .ipopt_options import to_ipopt

    ipopt = {"tol": float(opts["tol"]), "max_iter": int(opts["max_iter"]),
             "linear_solver": opts["linear_solver"], "print_level": int(opts["print_level"]),
             "sb": "yes", **IPOPT_DEFAULTS}
    if time_limit:
        ipopt["max_wall_time"] = float(time_limit)
    if opts["hessian"] == "limited-memory":
        ipopt["hessian_approximation"] = "limited-memory"
    if warm is not None:
        ipopt.update(WARM_START_OPTIONS)
        if set(keys) - set(warm.g_keys or []):
            ipopt["mu_init"] = NEW_ROWS_MU_INIT
    ipopt.update({k: to_ipopt(k, v) for k, v in (opts.get("options") or {}).items()})
    return ipopt


def _nlpsol(tr: Transcription, ipopt: dict, progress, label: str):
    """(the IPOPT solver of the transcription, its iteration callback): the callback prints
    progress lines when there is a `progress` stream (else None); the caller holds it while IPOPT
    runs (casadi keeps no reference: a callback collected early fails every iteration). Options
    IPOPT refuses at its start are a UserError."""
    # calc_lam_p: the multipliers of the parameters (c_r, friction) are never used (each would
    # cost a reverse sweep through the NLP graph at the end of the solve)
    nlp_opts = {"ipopt": ipopt, "print_time": False, "error_on_fail": False, "calc_lam_p": False}
    nlp_opts.update(tr.solver_functions(hessian=ipopt.get("hessian_approximation") != "limited-memory"))
    callback = None
    if progress is not None:
        callback = _Progress(tr.n_x, tr.g.numel(), tr.lbg, tr.ubg, progress, label=label)
        nlp_opts["iteration_callback"] = callback
    try:
        return ca.nlpsol("motion", "ipopt", tr.nlp(), nlp_opts), callback
    except RuntimeError as exc:  # IPOPT checks option values against each other when it starts
        if "Invalid options were detected by Ipopt" not in str(exc):
            raise
        from ..core.errors import UserError

        raise UserError("IPOPT refused the solver options (a value inconsistent with another "
                        "option; solver.print_level: 5 prints which, in point.log)") from None


def start_point(problem: MotionProblem, tr: Transcription, keys: list, *, x0=None, c_r=None,
                warm: SolveOutcome | None = None) -> dict:
    """The solver's arguments: the start x (`x0`, else warm's x, else `default_guess`; completed
    with the transcription's own variables and clipped to the bounds), the parameters (c_r,
    friction on / off), the bounds, and warm's multipliers."""
    own_keys = warm.aux_keys if warm is not None else None  # x0's own variables, when warm's
    if x0 is None:
        x0 = default_guess(problem) if warm is None else warm.x
    elif warm is not None and x0 is not warm.x:
        own_keys = None
    x0 = np.clip(tr.full_x(x0, own_keys), tr.lbx, tr.ubx)
    friction = 1.0 if problem.setup.friction else 0.0
    p = [problem.setup.c_r if c_r is None else c_r, friction]
    args = {"x0": x0, "p": p, "lbx": tr.lbx, "ubx": tr.ubx, "lbg": tr.lbg, "ubg": tr.ubg}
    if warm is not None:
        args["lam_x0"], args["lam_g0"] = _warm_multipliers(tr, warm, keys)
    return args


def _outcome(problem: MotionProblem, tr: Transcription, stats: dict, res: dict, ipopt: dict, keys: list,
             *, solve_seconds: float, build_seconds: float, threads: int) -> SolveOutcome:
    """The outcome of one IPOPT run: status, iterations, criterion, x and multipliers, the
    solution, IPOPT's and the transcription's timings."""
    solver_status = stats.get("return_status", "unknown")
    x = np.array(res["x"]).ravel()
    g = np.array(res["g"]).ravel()
    viol = float(np.max(np.concatenate([[0.0], tr.lbg - g, g - tr.ubg]))) if g.size else 0.0
    timing = {k: float(v) for k, v in stats.items() if k.startswith("t_wall_")}
    timing.update({"build_symbolic": tr.timing["symbolic"], "build_compile": tr.timing["compile"],
                   "libraries_built": tr.timing["libraries_built"], "threads": threads,
                   "optimized_queued": tr.timing.get("optimized_queued", 0)})
    # iterations whose step needed a Hessian perturbation (inertia correction: extra factorizations)
    reg = (stats.get("iterations") or {}).get("regularization_size") or []
    timing["regularized_iterations"] = int(sum(1 for r in reg if r > 0))
    return SolveOutcome(
        status=_STATUS.get(solver_status, "failed"), solver_status=solver_status,
        iterations=_iterations(stats, ipopt), solve_seconds=solve_seconds, build_seconds=build_seconds,
        criterion=float(res["f"]), x=x, lam_g=np.array(res["lam_g"]).ravel(),
        solution=solution_from_x(problem, x, tr.s_con), timing=timing, max_violation_points=viol,
        lam_x=np.array(res["lam_x"]).ravel(), g_keys=keys,
        extra_points={k: v.copy() for k, v in tr.extra_points.items()},
        aux_keys=tr.aux_keys(),
        error=failure_message(solver_status, ipopt))
