"""Where IPOPT's own time goes on the Talos studies: factorizing the KKT system of the NLP.

Builds a study's transcription (compiled functions from the cache), evaluates the constraint
Jacobian J and the Lagrangian Hessian W at the default guess, and factorizes the primal-dual
matrix K = [[W + d_x I, J^T], [J, -d_c I]] three ways, side by side in one run:

  splu    general sparse LU (scipy SuperLU, COLAMD ordering): what a general sparse solver
          (IPOPT's MUMPS) faces
  dense   dense LU of K (LAPACK)
  schur   the structure: eliminate the constraint rows, factorize W + J^T J / d_c (n_x x n_x,
          Cholesky), the cost a Schur-complement solver would pay

    python benchmarks/kkt.py                 # kick, throw and lift
    python benchmarks/kkt.py --studies kick --rounds 5
    python benchmarks/kkt.py --studies throw,lift --closure   # closure equalities' spectrum
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _sparse(M):
    import casadi as ca
    import scipy.sparse as sp

    M = ca.DM(M)
    s = M.sparsity()
    return sp.csc_matrix((np.array(M.nonzeros()), np.array(s.row()), np.array(s.colind())),
                         shape=M.shape)


def _transcription(study: str, hessian: str = "exact", **motion):
    """(problem, Transcription on the study's constraint grid, default guess x, parameters p) of
    the first point of studies/<study>.yaml, with `motion` entries overridden."""
    from solve import study_config  # the solve benchmark's study loader (benchmarks/ is on the path)

    from motionopt.optimize.posture import resolve_postures
    from motionopt.problem.build import build_problem
    from motionopt.optimize.nlp import Transcription
    from motionopt.optimize.solve import default_guess

    config, _ = resolve_postures(study_config(study))
    config["motion"].update(motion)
    problem = build_problem(config)
    s_con = np.linspace(0.0, 1.0, int(config["discretization"]["constraint_points"]))
    tr = Transcription(problem, s_con, hessian=hessian, compile=True, threads=os.cpu_count() or 1)
    x = np.clip(default_guess(problem), tr.lbx, tr.ubx)
    return problem, tr, x, [problem.setup.c_r, 1.0]


def kkt(study: str):
    """(W, J) at the default guess of the first point of studies/<study>.yaml."""
    import scipy.sparse as sp

    _, tr, x, p = _transcription(study)
    fns = tr.solver_functions()
    J = _sparse(fns["jac_g"](x, p)[1])
    U = _sparse(fns["hess_lag"](x, p, 1.0, np.full(tr.g.numel(), 0.1)))
    W = U + U.T - sp.diags(U.diagonal())
    return W, J


def closure_spectrum(study: str) -> np.ndarray | None:
    """Singular values of the Jacobian of the closure equalities (`motion.closure: equality`) at
    the default guess: why the closed-form leg closure replaced them (docs/formulation.md, 4)."""
    problem, tr, x, p = _transcription(study, hessian="limited-memory", closure="equality")
    rows = [i for i, key in enumerate(tr.row_keys()) if key[0].startswith("closure")]
    if not rows:
        return None
    J = _sparse(tr.solver_functions(hessian=False)["jac_g"](x, p)[1])
    return np.linalg.svd(J[rows].toarray(), compute_uv=False)


def time_factorizations(W, J, rounds: int, d_c: float = 1e-3) -> dict:
    import scipy.linalg as la
    import scipy.sparse as sp
    import scipy.sparse.linalg as spl

    n, m = J.shape[1], J.shape[0]
    shift = abs(W).sum(axis=1).max() + 1.0  # W + shift I is positive definite
    K = sp.bmat([[W + shift * sp.eye(n), J.T], [J, -d_c * sp.eye(m)]]).tocsc()
    best = {"splu": np.inf, "dense": np.inf, "schur": np.inf}
    fill = 0
    for _ in range(rounds):
        t0 = time.perf_counter()
        lu = spl.splu(K)
        best["splu"] = min(best["splu"], time.perf_counter() - t0)
        fill = lu.L.nnz + lu.U.nnz
        t0 = time.perf_counter()
        la.lu_factor(K.toarray())
        best["dense"] = min(best["dense"], time.perf_counter() - t0)
        t0 = time.perf_counter()
        Jd = J.toarray()
        S = W.toarray() + shift * np.eye(n) + Jd.T @ Jd / d_c
        la.cho_factor(S)
        best["schur"] = min(best["schur"], time.perf_counter() - t0)
    return {"n_x": n, "rows": m, "nnz_J": J.nnz, "nnz_W": W.nnz, "fill_splu": fill, **best}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--studies", default="kick,throw,lift")
    parser.add_argument("--rounds", type=int, default=5, help="best of this many factorizations")
    parser.add_argument("--closure", action="store_true",
                        help="instead: singular values of the closure equalities' Jacobian")
    args = parser.parse_args(argv)
    if args.closure:
        print("  study   rows  sigma_max  sigma_min  rows with sigma < 1e-8 sigma_max")
        for study in [s for s in args.studies.split(",") if s]:
            sv = closure_spectrum(study)
            if sv is None:
                print(f"  {study:<6} no extra contact")
                continue
            print(f"  {study:<6} {sv.size:5d} {sv[0]:10.3g} {sv[-1]:10.3g} "
                  f"{int(np.sum(sv < 1e-8 * sv[0])):6d}", flush=True)
        return 0
    print(f"nproc {os.cpu_count()}, OMP/OpenBLAS threads {os.environ.get('OMP_NUM_THREADS', 'unset')}")
    print("  study   n_x  rows  nnz(J)  nnz(L+U) splu   splu[ms] dense[ms] schur[ms] splu/schur")
    for study in [s for s in args.studies.split(",") if s]:
        W, J = kkt(study)
        r = time_factorizations(W, J, args.rounds)
        print(f"  {study:<6} {r['n_x']:4d} {r['rows']:5d} {r['nnz_J']:7d} {r['fill_splu']:14d} "
              f"{r['splu'] * 1e3:9.1f} {r['dense'] * 1e3:9.1f} {r['schur'] * 1e3:9.2f} "
              f"{r['splu'] / r['schur']:9.1f}x", flush=True)
    return 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "toolbox"))
    sys.path.insert(0, str(ROOT / "benchmarks"))
    sys.exit(main())
