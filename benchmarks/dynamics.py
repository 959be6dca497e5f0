"""Inverse dynamics and its Jacobian on Talos: Pinocchio against CasADi, interpreted and compiled.

Prints, in one run: Pinocchio's rnea and computeRNEADerivatives per call; the CasADi tau and its
tangent-space Jacobian (dtau/dq, dtau/dv, dtau/da, the same outputs as computeRNEADerivatives) per
point of a 61-point map, in casadi's SX virtual machine and compiled with -O1; the ratio of each to
Pinocchio; the compile times. Every CasADi result is checked against Pinocchio on the 61 points.

    python benchmarks/dynamics.py                # uses (and fills) the per-user codegen cache
    python benchmarks/dynamics.py --fresh        # compiles in a temporary cache: true compile times
    python benchmarks/dynamics.py --variants     # also: no cse, forward-mode AD, casadi's own jit
    python benchmarks/dynamics.py --variants --map-jacobian   # and the Jacobian of the map (slow)

Target: compiled Jacobian per point <= 1.5x Pinocchio's derivatives per call. Pinocchio is timed
through its Python binding (its call overhead, well under 1 us, included); casadi through the
copy-free buffer interface, per point of one mapped call. Both single-threaded. The machine may be
shared: timings run in interleaved rounds and the ratio reported is the median over rounds.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import timeit

import numpy as np

from machine import machine_facts

N_POINTS = 61
TARGET = 1.5


def best_per_call(fn, number, repeat=7) -> float:
    """Best time per call [s] over `repeat` runs of `number` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def _states(robot, n, seed=0):
    from motionopt.dynamics.check import random_states

    Q, V, A, _ = random_states(robot, n, seed)
    return Q, V, A


def _worst_error(robot, outputs, Q, V, A, derivatives):
    import pinocchio as pin

    model, data, nv = robot.model, robot.model.createData(), robot.nv
    worst = 0.0
    outs = [np.asarray(o) for o in outputs]
    for k in range(Q.shape[1]):
        if derivatives:
            refs = pin.computeRNEADerivatives(model, data, Q[:, k], V[:, k], A[:, k])
            mine = [o[:, k * nv:(k + 1) * nv] for o in outs]
        else:
            refs = [pin.rnea(model, data, Q[:, k], V[:, k], A[:, k])]
            mine = [outs[0][:, k]]
        for m, r in zip(mine, refs):
            worst = max(worst, float(np.abs(m - r).max() / max(1.0, np.abs(r).max())))
    return worst


def _time_map(fun, Q, V, A, number, mapped=False):
    """Per-point time [s] of `fun` mapped over the columns, evaluated through casadi's copy-free
    buffer interface (what IPOPT's callbacks see: no numpy <-> DM conversion), and its outputs."""
    N = Q.shape[1]
    fm = fun if mapped else fun.map(N, "serial")
    buf, evaluate = fm.buffer()
    args = [np.asfortranarray(X).ravel(order="F").copy() for X in (Q, V, A)]
    args += [np.zeros(1)] * (fm.n_in() - 3)  # a jacobian's dummy "out_" input has no entries
    res = [np.zeros(fm.nnz_out(i)) for i in range(fm.n_out())]
    for i, x in enumerate(args):
        buf.set_arg(i, memoryview(x))
    for i, x in enumerate(res):
        buf.set_res(i, memoryview(x))
    evaluate()
    per = best_per_call(evaluate, number) / N
    dense = [np.asarray(casadi_dm(fm.sparsity_out(i), r)) for i, r in enumerate(res)]
    return per, dense


def casadi_dm(sparsity, nonzeros):
    import casadi

    return casadi.DM(sparsity, nonzeros)


def _compile(fun, opt):
    from motionopt.dynamics.codegen import compile_function, library_path

    cached = library_path(fun, opt)[0].is_file()
    t0 = time.perf_counter()
    compiled = compile_function(fun, opt)
    return compiled, time.perf_counter() - t0, cached


def _variants(sm, Q, V, A, pin_d, opt, map_jacobian):
    """Other ways to get the same Jacobian, compiled the same way; ratios to Pinocchio."""
    import casadi as ca

    from motionopt.dynamics.tangent import integrate_jacobian

    t = sm.tree
    q, v, a = ca.SX.sym("q", t.nq), ca.SX.sym("v", t.nv), ca.SX.sym("a", t.nv)
    tau = sm.rnea(q, v, a)
    T = integrate_jacobian(t, q)
    x = ca.vertcat(q, v, a)

    def assemble(J, name, opts):
        dq = ca.mtimes(J[:, :t.nq], T)
        return ca.Function(name, [q, v, a], [dq, J[:, t.nq:t.nq + t.nv], J[:, t.nq + t.nv:]],
                           ["q", "v", "a"], ["dtau_dq", "dtau_dv", "dtau_da"], opts)

    fwd = ca.Function("rnea_fwd", [x], [tau], {"ad_weight": 0.0, "ad_weight_sp": 0.0})
    builds = [("no cse", assemble(ca.jacobian(tau, x), "drnea_nocse", {})),
              ("forward-mode AD, cse", assemble(ca.SX(fwd.jacobian()(x, fwd(x))), "drnea_fwd",
                                                {"cse": True}))]
    for label, fun in builds:
        compiled, dt, cached = _compile(fun, opt)
        per, _ = _time_map(compiled, Q, V, A, 20)
        print(f"  {label:<34} {fun.n_instructions():6d} instr  compile {dt:6.1f} s"
              f"{' (cached)' if cached else '         '}  {per * 1e6:7.2f} us/pt  {per / pin_d:5.2f}x")
    f = sm.rnea_derivatives
    t0 = time.perf_counter()
    jit = ca.Function("drnea_jit", f.sx_in(), f(*f.sx_in()), f.name_in(), f.name_out(),
                      {"jit": True, "compiler": "shell", "jit_cleanup": True, "cse": True,
                       "jit_options": {"flags": [opt]}})
    jit(Q[:, 0], V[:, 0], A[:, 0])  # compiled at construction or on first call
    dt = time.perf_counter() - t0
    per, _ = _time_map(jit, Q, V, A, 20)
    print(f"  {'casadi jit (shell compiler)':<34} {f.n_instructions():6d} instr  compile {dt:6.1f} s"
          f"           {per * 1e6:7.2f} us/pt  {per / pin_d:5.2f}x")
    if map_jacobian:
        jm = sm.rnea.map(Q.shape[1], "serial").jacobian()  # block-diagonal, w.r.t. q (not tangent)
        compiled, dt, cached = _compile(jm, opt)
        per, _ = _time_map(compiled, Q, V, A, 5, mapped=True)
        print(f"  {'Jacobian of the 61-point map':<34} {'':6} instr  compile {dt:6.1f} s"
              f"{' (cached)' if cached else '         '}  {per * 1e6:7.2f} us/pt  {per / pin_d:5.2f}x")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="talos")
    parser.add_argument("--opt", default="-O1", help="compiler optimisation flag (default -O1)")
    parser.add_argument("--rounds", type=int, default=5, help="timing rounds (default 5)")
    parser.add_argument("--fresh", action="store_true", help="compile in a temporary cache")
    parser.add_argument("--variants", action="store_true", help="also time other Jacobian builds")
    parser.add_argument("--map-jacobian", action="store_true",
                        help="with --variants, also the Jacobian of the mapped Function (~2 min compile)")
    args = parser.parse_args(argv)
    if args.fresh:
        os.environ["MOTIONOPT_CACHE_DIR"] = tempfile.mkdtemp(prefix="motionopt-bench-")

    import pinocchio as pin

    from motionopt.dynamics.functions import SymbolicModel
    from motionopt.model import load_robot

    print(machine_facts("casadi", "pinocchio"))
    robot = load_robot(args.robot)
    model, data = robot.model, robot.model.createData()
    Q, V, A = _states(robot, N_POINTS)
    q, v, a = Q[:, 0], V[:, 0], A[:, 0]
    print(f"{robot.name}: nq {robot.nq}, nv {robot.nv}; {N_POINTS}-point map; load average "
          f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    t0 = time.perf_counter()
    sm = SymbolicModel.for_robot(robot)
    f_tau, f_jac = sm.rnea, sm.rnea_derivatives
    build = time.perf_counter() - t0
    print(f"SX build (rnea + tangent Jacobian, cse): {build:.2f} s; instructions: tau "
          f"{f_tau.n_instructions()}, Jacobian {f_jac.n_instructions()}")
    c_tau, t_tau, cached_tau = _compile(f_tau, args.opt)
    c_jac, t_jac, cached_jac = _compile(f_jac, args.opt)
    print(f"compile {args.opt}: tau {t_tau:.1f} s{' (cached)' if cached_tau else ''}, "
          f"Jacobian {t_jac:.1f} s{' (cached)' if cached_jac else ''}")

    vm_tau, out = _time_map(f_tau, Q, V, A, 10)
    errors = {"vm_tau": _worst_error(robot, out, Q, V, A, False)}
    vm_jac, out = _time_map(f_jac, Q, V, A, 2)
    errors["vm_jac"] = _worst_error(robot, out, Q, V, A, True)
    _, out = _time_map(c_tau, Q, V, A, 1)
    errors["c_tau"] = _worst_error(robot, out, Q, V, A, False)
    _, out = _time_map(c_jac, Q, V, A, 1)
    errors["c_jac"] = _worst_error(robot, out, Q, V, A, True)

    # Interleaved rounds: the machine is shared, so each round times all four back to back.
    rounds = []
    for _ in range(args.rounds):
        pr = best_per_call(lambda: pin.rnea(model, data, q, v, a), 5000, repeat=3)
        pd = best_per_call(lambda: pin.computeRNEADerivatives(model, data, q, v, a), 1000, repeat=3)
        ct = _time_map(c_tau, Q, V, A, 100)[0]
        cj = _time_map(c_jac, Q, V, A, 20)[0]
        rounds.append((pr, pd, ct, cj))
    pr, pd, ct, cj = (min(r[i] for r in rounds) for i in range(4))
    ratio_tau = float(np.median([r[2] / r[0] for r in rounds]))
    ratio_jac = float(np.median([r[3] / r[1] for r in rounds]))

    print(f"{'per call / per point (best of rounds)':<40} {'us':>8} {'vs Pinocchio':>13} {'max rel err':>12}")
    rows = [("Pinocchio rnea", pr, pr, None), ("Pinocchio computeRNEADerivatives", pd, pd, None),
            ("casadi tau, SX VM", vm_tau, pr, errors["vm_tau"]),
            ("casadi Jacobian, SX VM", vm_jac, pd, errors["vm_jac"]),
            (f"casadi tau, compiled {args.opt}", ct, pr, errors["c_tau"]),
            (f"casadi Jacobian, compiled {args.opt}", cj, pd, errors["c_jac"])]
    for label, t, ref, e in rows:
        err = "" if e is None else f"{e:12.1e}"
        print(f"{label:<40} {t * 1e6:8.2f} {t / ref:12.2f}x {err}")
    print(f"median ratio over {args.rounds} interleaved rounds: tau {ratio_tau:.2f}x, "
          f"Jacobian {ratio_jac:.2f}x")
    print(f"target: compiled Jacobian <= {TARGET}x Pinocchio derivatives: median {ratio_jac:.2f}x, "
          f"best {cj / pd:.2f}x -> {'met' if ratio_jac <= TARGET else 'MISSED'}")
    if args.variants:
        print("variants (compiled " + args.opt + ", per point of the 61-point map):")
        _variants(sm, Q, V, A, pd, args.opt, args.map_jacobian)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "toolbox"))
    sys.exit(main())
