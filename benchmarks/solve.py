"""Optimizer speed on the Talos studies: one IPOPT solve per variant, side by side in one run.

For each study (first point, its own constraint points, from the default guess; no friction
continuation, no refinement rounds) and each variant, prints: status, iterations, how many of
them needed a Hessian perturbation (inertia correction: extra factorizations), criterion, solve
time, the wall time spent in each NLP Function (casadi's t_wall_nlp_*) and in IPOPT itself (the
rest), the system CPU time of the solve, the build time split into symbolic construction and
compilation, and ratios to the finite-difference baseline and to the first variant.

Variants (names for --variants):
  exact        exact Hessian, compiled Functions (built before timing: the cached case), solve()'s
               default IPOPT options; the study's friction continuation first (`friction.
               continuation`, each stage warm from the previous one, as `motionopt run` does):
               the row sums every stage (iterations, times); *stages* lists their iterations
  direct       the same without the continuation: one solve at the study's c_r
  adaptive     exact Hessian, IPOPT mu_strategy adaptive
  cold         the same, compiled in a fresh temporary cache (build time = cold compile)
  quick        the same with the quick (-O0) libraries a tiered cold start uses first
               (MOTIONOPT_COMPILE=quick; every other variant: optimized, built before timing)
  monotone     exact Hessian, IPOPT mu_strategy monotone (solve()'s default, said explicitly)
  mumps1000    exact Hessian, IPOPT's own default mumps_mem_percent 1000 (solve() uses 10)
  perturb      exact Hessian, perturb_dec_fact 0.9 (keep Hessian perturbations longer)
  spral        exact Hessian, linear solver SPRAL instead of MUMPS
  closure-eq   exact Hessian, double support held by closure equalities (motion.closure:
               equality) instead of the closed-form leg
  warm         after an exact solve, the warm re-solve (x and multipliers) with the points the
               pipeline's first refinement round adds for the violated terms (dense check,
               violations > 1%; 3 fixed points of the first per-point term if none): the row
               shows the re-solve
  exact-con    exact curvature at constraint points only, Gauss-Newton elsewhere
  gn           Gauss-Newton Hessian (no dynamics curvature)
  lbfgs        IPOPT's limited-memory Hessian, exact first derivatives
  sx           exact Hessian, interpreted SX (casadi's virtual machine, no compiler)
  pipeline     the study as `motionopt run` optimizes it (optimize.strategy.optimize: continuation, then
               refinement rounds until the dense check passes); *stages* lists every solve's
               iterations; function and IPOPT columns are the last solve's
  pipeline-mu6 the same with refinement rounds started at mu 1e-6 (solve.NEW_ROWS_MU_INIT 1e-4)
  pipeline-nocollision, pipeline-nogeometry, exact-nogeometry
               pipeline / exact without the self_collision family, or without all three
               geometry families of issue 11 (self_collision, ground_clearance, rest_contacts)
  negcurv, objscale, noscale, mu0.01, pivot-amd, pivot-qamd, mumps-noscale
               IPOPT settings on the direct solve: neg_curv_test_tol 1e-4, obj_scaling_factor
               0.1, nlp_scaling_method none, mu_init 0.01, mumps_pivot_order 0 / 6, MUMPS scaling
               off
  <variant>@a+b  the variant with the friction continuation [a, b] instead of the study's
               (e.g. exact@10+30; exact@none is direct)
  <variant>#key=n  the variant with discretization.<key> = n (e.g. exact#coefficients=25,
               exact#constraint_points=25)
  --scaling    on the first study: exact with coefficients 9, 15, 25, 40, then with constraint
               points 7, 13, 21, 31, 61; prints solve time and iterations against the size and
               the fitted exponent of time ~ size^k (least squares in log-log)
  fd           baseline: IPOPT's finite-difference Jacobian and gradient (of the compiled f, g)
               with the limited-memory Hessian

    python benchmarks/solve.py                       # kick, throw, lift: exact lbfgs fd
    python benchmarks/solve.py --studies kick --variants exact,cold,exact-con,gn,lbfgs,sx,fd
    python benchmarks/solve.py --quick               # mini_kick and kick, exact and lbfgs only

Every variant runs in a fresh process (an IPOPT run cannot be killed from inside Python, and
compiled libraries stay loaded). A variant that exceeds --time-limit is reported as such. The
machine may be shared: the load average is printed before every variant.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import machine_facts

ROOT = Path(__file__).resolve().parents[1]
STUDIES = ROOT / "studies"
DEFAULT_STUDIES = ("kick", "throw", "lift")
DEFAULT_VARIANTS = ("exact", "lbfgs", "fd")
VARIANTS = {
    "exact": {"hessian": "exact", "compile": True},
    "direct": {"hessian": "exact", "compile": True, "direct": True},
    "cold": {"hessian": "exact", "compile": True, "cold": True},
    "quick": {"hessian": "exact", "compile": True, "env": {"MOTIONOPT_COMPILE": "quick"}},
    "monotone": {"hessian": "exact", "compile": True, "ipopt": {"mu_strategy": "monotone"}},
    "adaptive": {"hessian": "exact", "compile": True, "ipopt": {"mu_strategy": "adaptive"}},
    "mumps1000": {"hessian": "exact", "compile": True, "ipopt": {"mumps_mem_percent": 1000}},
    "perturb": {"hessian": "exact", "compile": True, "ipopt": {"perturb_dec_fact": 0.9}},
    "spral": {"hessian": "exact", "compile": True, "ipopt": {"linear_solver": "spral"},
              "env": {"OMP_CANCELLATION": "TRUE", "OMP_PROC_BIND": "TRUE"}},  # SPRAL requires them
    "closure-eq": {"hessian": "exact", "compile": True, "motion": {"closure": "equality"}},
    "warm": {"hessian": "exact", "compile": True, "warm": True},
    "exact-con": {"hessian": "exact-constraints", "compile": True},
    "gn": {"hessian": "gauss-newton", "compile": True},
    "lbfgs": {"hessian": "limited-memory", "compile": True},
    "sx": {"hessian": "exact", "compile": False},
    # the study as `motionopt run` optimizes it: continuation, then refinement rounds
    "pipeline": {"hessian": "exact", "compile": True, "pipeline": True},
    "pipeline-mu6": {"hessian": "exact", "compile": True, "pipeline": True, "new_rows_mu": 1e-6},
    # the geometry families of issue 11 (on by default) switched off: the cost of executability
    "pipeline-nocollision": {"hessian": "exact", "compile": True, "pipeline": True,
                             "disable": ("self_collision",)},
    "pipeline-nogeometry": {"hessian": "exact", "compile": True, "pipeline": True,
                            "disable": ("self_collision", "ground_clearance", "rest_contacts")},
    "exact-nogeometry": {"hessian": "exact", "compile": True,
                         "disable": ("self_collision", "ground_clearance", "rest_contacts")},
    # IPOPT settings tried on the direct solve (docs/performance.md)
    "negcurv": {"hessian": "exact", "compile": True, "direct": True,
                "ipopt": {"neg_curv_test_tol": 1e-4}},
    "objscale": {"hessian": "exact", "compile": True, "direct": True,
                 "ipopt": {"obj_scaling_factor": 0.1}},
    "noscale": {"hessian": "exact", "compile": True, "direct": True,
                "ipopt": {"nlp_scaling_method": "none"}},
    "mu0.01": {"hessian": "exact", "compile": True, "direct": True, "ipopt": {"mu_init": 0.01}},
    "pivot-amd": {"hessian": "exact", "compile": True, "direct": True,
                  "ipopt": {"mumps_pivot_order": 0}},
    "pivot-qamd": {"hessian": "exact", "compile": True, "direct": True,
                   "ipopt": {"mumps_pivot_order": 6}},
    "mumps-noscale": {"hessian": "exact", "compile": True, "direct": True,
                      "ipopt": {"mumps_scaling": 0, "mumps_permuting_scaling": 0}},
    "fd": {"hessian": "limited-memory", "compile": True,
           "ipopt": {"jacobian_approximation": "finite-difference-values",
                     "gradient_approximation": "finite-difference-values"}},
}
# issue 14's warm targets for the `exact` variant (compiled Functions cached), seconds
WARM_TARGETS = {"kick": 2.0, "lift": 5.0, "throw": 8.0}
FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


def study_config(name: str) -> dict:
    """Resolved plain config of the first point of studies/<name>.yaml."""
    from motionopt.study.loader import load_study

    return load_study(STUDIES / f"{name}.yaml").points[0].resolved()


def run_variant(study: str, variant: str, threads: int, linear_solver: str, max_iter: int,
                time_limit: float) -> dict:
    """One solve (in this process): build, then solve; the record printed as JSON."""
    import numpy as np

    from motionopt.problem.build import build_problem
    from motionopt.optimize.solve import solve

    from motionopt.optimize.posture import resolve_postures

    spec = variant_spec(variant)
    config = study_config(study)
    config["motion"].update(spec.get("motion", {}))
    config["discretization"].update(spec.get("discretization", {}))
    for c in config["constraints"]:
        if c["type"] in spec.get("disable", ()):
            c["enabled"] = False
    if "continuation" in spec:
        config["friction"]["continuation"] = spec["continuation"]
    config, _ = resolve_postures(config)  # postures the study solves (lift)
    problem = build_problem(config)
    s_con = np.linspace(0.0, 1.0, int(config["discretization"]["constraint_points"]))
    ipopt = dict(spec.get("ipopt", {}))
    options = {"hessian": spec["hessian"], "compile": spec["compile"], "threads": threads,
               "tol": float(config["solver"].get("tol", 1e-6)), "max_iter": max_iter,
               "linear_solver": linear_solver, "options": ipopt}
    cache: dict = {}
    t0 = time.perf_counter()
    out = solve(problem, s_con, options={**options, "max_iter": 0}, cache=cache)  # build only
    build = time.perf_counter() - t0
    first, extra = None, None
    if spec.get("warm"):
        from motionopt.optimize.strategy import refinement_points
        from motionopt.verify.verify import verify

        first = solve(problem, s_con, options=options, cache=cache, time_limit=time_limit)
        # the points the pipeline's first refinement round adds (dense check, tolerance 1%)
        ver = verify(problem, first.solution, dense_factor=10, tol=0.01)
        extra = refinement_points(problem, ver, s_con, {}, 0.01) or {
            next(b.name for b in problem.terms.blocks if b.at is None): [0.21, 0.46, 0.79]}
        solve(problem, s_con, options={**options, "max_iter": 0}, cache=cache,
              extra_points=extra)  # build the new groups
    sys0 = resource.getrusage(resource.RUSAGE_SELF).ru_stime
    t0 = time.perf_counter()
    stages = []
    if spec.get("pipeline"):
        import motionopt.optimize.solve as solve_module
        from motionopt.optimize.strategy import optimize

        if "new_rows_mu" in spec:
            solve_module.NEW_ROWS_MU_INIT = spec["new_rows_mu"]
        result = optimize(problem, solver={**options, "time_limit": time_limit}, cache=cache)
        out2, ver, rounds = result.outcome, result.verification, result.rounds
        per_solve = out2.timing["solve_iterations"]
        rec = _record(study, variant, problem, out, out2, [out2], build, threads, first,
                      time.perf_counter() - t0,
                      resource.getrusage(resource.RUSAGE_SELF).ru_stime - sys0)
        rec.update({"stages": per_solve, "rounds": rounds, "dense": ver.max_violation})
        return rec
    if first is None and not spec.get("direct"):
        # the study's friction continuation, as `motionopt run` solves it (optimize.continuation)
        from motionopt.optimize.continuation import continuation

        # the study's c_r below is solved on the problem as built, as this variant always did
        stages, _ = continuation(problem, s_con, solver=options, cache=cache, time_limit=time_limit)
        warm = stages[-1] if stages and stages[-1].converged else None
    else:
        warm = first
    left = max(time_limit - (time.perf_counter() - t0), 1.0)  # one time budget for all stages
    out2 = solve(problem, s_con, options=options, cache=cache, warm=warm, extra_points=extra,
                 x0=stages[-1].x if stages else None, time_limit=left)
    wall = time.perf_counter() - t0
    system = resource.getrusage(resource.RUSAGE_SELF).ru_stime - sys0
    runs = stages + [out2]  # every timed solve: the continuation stages, then the study's c_r
    return _record(study, variant, problem, out, out2, runs, build, threads, first, wall, system)


def _record(study, variant, problem, out, out2, runs, build, threads, first, wall, system) -> dict:
    """The printed record: sums over `runs` (the timed solves; for `pipeline` the outcome
    already holds the sums of iterations and solve time, its function times are the last
    solve's)."""
    funcs = {k: sum(o.timing.get(f"t_wall_{k}", 0.0) for o in runs) for k in FUNCTIONS}
    solve_s = sum(o.solve_seconds for o in runs)
    return {"study": study, "variant": variant, "status": out2.status, "solver_status": out2.solver_status,
            "iterations": sum(o.iterations for o in runs), "criterion": out2.criterion,
            "T": out2.solution.T, "stages": [o.iterations for o in runs],
            "solve": solve_s, "wall": wall, "functions": funcs,
            "ipopt": solve_s - sum(funcs.values()),
            "build": build, "build_symbolic": out.timing["build_symbolic"],
            "build_compile": out.timing["build_compile"], "libraries": out.timing["libraries_built"],
            "setup": out2.build_seconds, "n_x": problem.layout.n_x, "n_g": int(out2.lam_g.size),
            "threads": threads, "max_violation": out2.max_violation_points,
            "first_iterations": None if first is None else first.iterations,
            "regularized": sum(o.timing.get("regularized_iterations", 0) for o in runs),
            "system": system}


def variant_spec(name: str) -> dict:
    """VARIANTS[name], or for 'base@a+b' (e.g. exact@10+30, exact@none) the base variant with the
    friction continuation schedule [a, b] (none: []) instead of the study's."""
    name, _, size = name.partition("#")
    base, _, schedule = name.partition("@")
    if base not in VARIANTS:
        raise KeyError(base)
    spec = dict(VARIANTS[base])
    if size:
        key, _, value = size.partition("=")
        if key not in ("coefficients", "constraint_points", "integration_points"):
            raise ValueError(key)
        spec["discretization"] = {key: int(value)}
    if schedule:
        spec["continuation"] = ([] if schedule == "none"
                                else [float(v) for v in schedule.split("+")])
    return spec


def _child(args) -> int:
    rec = run_variant(args.study, args.variant, args.threads, args.linear_solver, args.max_iter,
                      args.time_limit)
    print("RECORD " + json.dumps(rec))
    return 0


def _spawn(study, variant, args) -> dict:
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")        # MUMPS / OpenBLAS: no spinning threads
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    # the optimized libraries, built before timing (not the quick ones a tiered cold start uses
    # first); the `quick` variant times those
    env.setdefault("MOTIONOPT_COMPILE", "optimized")
    env.setdefault("MOTIONOPT_BACKGROUND_BUILD", "0")
    env.update(variant_spec(variant).get("env", {}))
    tmp = None
    if variant_spec(variant).get("cold"):
        tmp = tempfile.TemporaryDirectory(prefix="motionopt-bench-")
        env["MOTIONOPT_CACHE_DIR"] = tmp.name
    cmd = [sys.executable, __file__, "--child", "--study", study, "--variant", variant,
           "--threads", str(args.threads), "--linear-solver", args.linear_solver,
           "--max-iter", str(args.max_iter), "--time-limit", str(args.time_limit)]
    try:
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True,
                              timeout=args.time_limit * 2 + 3600)
    except subprocess.TimeoutExpired:
        return {"study": study, "variant": variant, "status": "killed"}
    finally:
        if tmp is not None:
            tmp.cleanup()
    for line in proc.stdout.splitlines():
        if line.startswith("RECORD "):
            return json.loads(line[7:])
    tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
    return {"study": study, "variant": variant, "status": "error: " + " | ".join(tail)}


def _row(rec: dict, base: dict | None, fd: dict | None) -> str:
    if "iterations" not in rec:
        return f"  {rec['variant']:<10} {rec['status']}"
    f = rec["functions"]
    ratio_fd = (f"{fd['solve'] / rec['solve']:6.1f}x" if fd and "solve" in fd and rec["solve"] > 0
                else "      ")
    ratio_base = (f"{rec['solve'] / base['solve']:6.2f}x" if base and "solve" in base and base["solve"] > 0
                  else "      ")
    return (f"  {rec['variant']:<10} {rec['status']:<15} {rec['iterations']:5d} {rec['regularized']:5d} "
            f"{rec['criterion']:11.5g} "
            f"{rec['solve']:8.2f} {f['nlp_f'] + f['nlp_g']:7.2f} {f['nlp_grad_f']:7.2f} "
            f"{f['nlp_jac_g']:7.2f} {f['nlp_hess_l']:7.2f} {rec['ipopt']:7.2f} {rec['system']:6.2f} "
            f"{rec['solve'] / max(rec['iterations'], 1) * 1e3:7.1f} "
            f"{rec['build_symbolic']:6.1f} {rec['build_compile']:7.1f} {ratio_fd} {ratio_base}")


HEADER = ("  variant    status          iters   reg   criterion  solve[s]  f,g[s] grad[s]  jac[s] hess[s] "
          "ipopt[s] sys[s] ms/iter sym[s] comp[s]  fd/this this/1st")


SCALING = {"coefficients": (9, 15, 25, 40), "constraint_points": (7, 13, 21, 31, 61)}


def scaling(study: str, args) -> int:
    """How the exact solve's cost grows with the problem: one run per size (the others at the
    study's values), the fitted exponent k of time ~ n^k and iterations ~ n^k."""
    import numpy as np

    print(machine_facts("casadi", compiler=True))
    print(f"{study}: exact Hessian, compiled, the study's friction continuation; one size changed at a time")
    for key, sizes in SCALING.items():
        print(f"\n  {key:>17} | variables | rows | status | iterations | solve [s] | per iteration [ms] | load")
        rows = []
        for n in sizes:
            load = os.getloadavg()[0]
            rec = _spawn(study, f"exact#{key}={n}", args)
            if "solve" not in rec:
                print(f"  {n:>17} | failed: {rec.get('error', rec)}")
                continue
            rows.append((n, rec["solve"], rec["iterations"]))
            print(f"  {n:>17} | {rec['n_x']:>9} | {rec['n_g']:>4} | {rec['status']} | "
                  f"{rec['iterations']:>10} | {rec['solve']:>9.2f} | "
                  f"{1000 * rec['solve'] / max(rec['iterations'], 1):>18.1f} | {load:.1f}", flush=True)
        if len(rows) >= 2:
            n, t, it = (np.log(np.array(v, float)) for v in zip(*rows))
            kt, ki = np.polyfit(n, t, 1)[0], np.polyfit(n, it, 1)[0]
            kp = np.polyfit(n, t - it, 1)[0]
            print(f"  fitted: solve time ~ {key}^{kt:.2f}, iterations ~ {key}^{ki:.2f}, "
                  f"time per iteration ~ {key}^{kp:.2f}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--studies", default=",".join(DEFAULT_STUDIES),
                        help="comma-separated study names in studies/ (default kick,throw,lift)")
    parser.add_argument("--variants", default=",".join(DEFAULT_VARIANTS),
                        help=f"comma-separated, from {', '.join(VARIANTS)} (default exact,lbfgs,fd)")
    parser.add_argument("--quick", action="store_true", help="mini_kick and kick, exact and lbfgs")
    parser.add_argument("--threads", type=int, default=os.cpu_count() or 1,
                        help="per-point evaluation threads (default: cores)")
    parser.add_argument("--linear-solver", default="mumps", help="IPOPT linear_solver (default mumps)")
    parser.add_argument("--max-iter", type=int, default=3000)
    parser.add_argument("--time-limit", type=float, default=600.0,
                        help="IPOPT max_wall_time per variant [s] (default 600)")
    parser.add_argument("--json", help="also write the records to this file")
    parser.add_argument("--scaling", action="store_true",
                        help="solve time and iterations vs coefficients and constraint points "
                             "(first study), with the fitted exponent")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--study", help=argparse.SUPPRESS)
    parser.add_argument("--variant", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        return _child(args)
    studies = ["mini_kick", "kick"] if args.quick else [s for s in args.studies.split(",") if s]
    variants = ["exact", "lbfgs"] if args.quick else [v for v in args.variants.split(",") if v]
    if args.scaling:
        return scaling(studies[0], args)
    unknown = []
    for v in variants:
        try:
            variant_spec(v)
        except (KeyError, ValueError):
            unknown.append(v)
    if unknown:
        parser.error(f"unknown variant(s) {', '.join(unknown)}; known: {', '.join(VARIANTS)}")
    print(machine_facts("casadi", compiler=True))
    print(f"threads {args.threads}, linear solver {args.linear_solver}, OMP/OpenBLAS threads "
          f"{os.environ.get('OMP_NUM_THREADS', '1')}, time limit {args.time_limit:g} s per variant")
    records = []
    for study in studies:
        if not (STUDIES / f"{study}.yaml").is_file():
            print(f"{study}: skipped (studies/{study}.yaml does not exist)")
            continue
        print(f"\n{study}:")
        recs = {}
        for v in variants:
            load = os.getloadavg()[0]
            recs[v] = rec = _spawn(study, v, args)
            rec["load_before"] = load
            records.append(rec)
            if "n_x" in rec and len(recs) == 1:
                print(f"  {rec['n_x']} variables, {rec['n_g']} constraint rows")
                print(HEADER)
            stages = rec.get("stages") or []
            split = f"   stages {'+'.join(map(str, stages))}" if len(stages) > 1 else ""
            print(_row(rec, recs[variants[0]], recs.get("fd")) + f"   (load {load:.1f}){split}",
                  flush=True)
        target = WARM_TARGETS.get(study)
        if target and "solve" in recs.get("exact", {}):
            rec = recs["exact"]
            print(f"  warm target (issue 14): the exact solve <= {target:g} s: {rec['solve']:.2f} s "
                  f"({rec['solve'] / target:.1f}x the target; {rec['status']}, {rec['iterations']} "
                  f"iterations, {1000 * rec['solve'] / max(rec['iterations'], 1):.0f} ms each)"
                  + ("" if rec["solve"] <= target else ": not met"))
        if "fd" in recs and "solve" in recs["fd"]:
            print("  fd/this: the finite-difference baseline's solve time over this variant's (same run)")
            fd = recs["fd"]
            for v, rec in recs.items():
                if v == "fd" or "solve" not in rec:
                    continue
                note = "" if fd["status"] == "converged" else (
                    f" (fd did not converge: {fd['status']} after {fd['iterations']} iterations, "
                    f"criterion {fd['criterion']:.5g}; the ratio is a lower bound)")
                print(f"  {v}: {fd['solve'] / rec['solve']:.1f}x faster than fd, "
                      f"{rec['status']} in {rec['iterations']} iterations{note}")
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=2))
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "toolbox"))
    sys.exit(main())
