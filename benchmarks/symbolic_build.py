"""The symbolic build of a study's first transcription: its wall time and the casadi Function
constructions that take longest, with the project's options and with `cse` on every Function
(what the code did before `optimize.nlp.functions.SX_OPTIONS`), each in a fresh process.

Interpreted SX (no compile), the study's first point, its constraint points, exact Hessian.

    python benchmarks/symbolic_build.py                  # kick, both variants
    python benchmarks/symbolic_build.py --study throw --top 5
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import machine_facts

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = ("project", "cse-everywhere")


def child(study: str, variant: str) -> dict:
    """Build the transcription once, timing every Function construction."""
    import casadi as ca
    import numpy as np

    constructions = []
    real = ca.Function

    class Timed(real):
        def __init__(self, *args):
            args = list(args)
            if variant == "cse-everywhere" and len(args) > 3 and args[-1] == {}:  # the SX_OPTIONS sites
                args[-1] = {**args[-1], "cse": True}
            t0 = time.perf_counter()
            super().__init__(*args)
            constructions.append((time.perf_counter() - t0, str(args[0]), int(self.n_instructions())
                                  if self.is_a("SXFunction") else -1))

    ca.Function = Timed
    from motionopt.optimize.nlp import Transcription
    from motionopt.optimize.posture import resolve_postures
    from motionopt.problem.build import build_problem
    from motionopt.study.loader import load_study

    config = load_study(ROOT / "studies" / f"{study}.yaml").points[0].resolved()
    config, _ = resolve_postures(config)
    problem = build_problem(config)
    s_con = np.linspace(0.0, 1.0, int(config["discretization"]["constraint_points"]))
    t0 = time.perf_counter()
    Transcription(problem, s_con, hessian="exact", compile=False).solver_functions(hessian=True)
    wall = time.perf_counter() - t0
    return {"wall": wall, "constructions": sorted(constructions, reverse=True)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="kick")
    ap.add_argument("--top", type=int, default=8, help="slowest constructions listed per variant")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(args.study, args.child)))
        return
    print(machine_facts("casadi"))
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    results = {}
    for variant in VARIANTS:
        with tempfile.TemporaryDirectory() as cache:
            env["MOTIONOPT_CACHE_DIR"] = cache
            print(f"{args.study} {variant}: building (load {os.getloadavg()[0]:.1f}) ...", flush=True)
            out = subprocess.run([sys.executable, __file__, "--study", args.study, "--child", variant],
                                 env=env, capture_output=True, text=True, check=True)
        rec = json.loads(out.stdout.strip().splitlines()[-1])
        results[variant] = rec
        total = sum(c[0] for c in rec["constructions"])
        print(f"  transcription build {rec['wall']:.1f} s, of which Function constructions {total:.1f} s")
        for seconds, name, n in rec["constructions"][:args.top]:
            print(f"    {seconds:7.2f} s  {name:40s} {n:8d} instructions")
    base = results["cse-everywhere"]["wall"]
    print(f"ratio project / cse-everywhere: {results['project']['wall'] / base:.2f}x")


if __name__ == "__main__":
    main()
