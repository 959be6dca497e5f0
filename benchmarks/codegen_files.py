"""The generated C files of a study, one by one: compile time, compiler memory and run time per file
and per build variant (opt level, casadi code-generation options).

What a cold start compiles (`problem.compiled.LibraryBuilder`): the study's first transcription
(first point, its constraint points, exact Hessian unless --hessian) is built in a fresh temporary
cache, so every library is to be compiled. For each file and variant the source is generated again
with the variant's casadi `CodeGenerator` options, compiled alone (sequentially, so the figures do
not share the cores) under `/usr/bin/time` (compiler CPU time and peak RSS), loaded with
`casadi.external`; then each Function of every variant is evaluated `--calls` times on random
inputs through the copy-free buffer interface (what IPOPT's callbacks see), the variants in turn
for 5 rounds (best round kept), so a change of the machine's load hits them alike: the run time per
call. The first variant is the baseline of the ratios.

Variants: `-O0`, `-O1`, `-O2` (opt levels, casadi's default code: one local variable per work
value), the same with `+stack` appended (`-O1+stack`: casadi's `avoid_stack` option, the work
values in the work array instead of local variables), and with `/k` appended (`-O1/4`): every
Function of more than 50k instructions split into k Functions of about equal numbers of output
non-zeros (column blocks), each in a file of its own; the figures are then the sum of the parts'
compile CPU, the largest part's compiler memory and the sum of the parts' run times.

    python benchmarks/codegen_files.py                               # kick: -O1 -O0 -O1+stack
    python benchmarks/codegen_files.py --variants=-O1,-O0 --study mini_kick
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from machine import machine_facts

ROOT = Path(__file__).resolve().parents[1]


class _Stop(Exception):
    pass


def study_functions(study: str, hessian: str) -> list:
    """[(stem, [casadi Functions])] of the study's first transcription, cold (largest first)."""
    import motionopt.optimize.nlp as nlp
    import motionopt.optimize.nlp.functions as nlp_functions
    from motionopt.optimize.posture import resolve_postures
    from motionopt.problem.build import build_problem
    from motionopt.study.loader import load_study

    config = load_study(ROOT / "studies" / f"{study}.yaml").points[0].resolved()
    config, _ = resolve_postures(config)
    problem = build_problem(config)
    sources: dict = {}
    real_generate, real_builder = nlp_functions.generate, nlp_functions.LibraryBuilder

    def generate(funs, stack=False):
        source = real_generate(funs, stack)
        sources[source] = list(funs)
        return source

    class Capture(list):  # collects what the transcription would compile, compiles nothing
        def __init__(self, **kwargs):
            super().__init__()

        def wait(self):
            raise _Stop(list(self))

        def cancel(self):
            pass

    import motionopt.optimize.compiled as compiled

    nlp_functions.generate, nlp_functions.LibraryBuilder = generate, Capture
    compiled.generate = generate
    try:
        nlp.Transcription(problem, np.linspace(0, 1, int(config["discretization"]["constraint_points"])),
                          hessian=hessian, compile=True, cache={})
        todo = []
    except _Stop as stop:
        todo = stop.args[0]
    finally:
        nlp_functions.generate, nlp_functions.LibraryBuilder = real_generate, real_builder
        compiled.generate = real_generate
    out = [(Path(item[0]).stem, sources[item[1]]) for item in todo]
    return sorted(out, key=lambda item: -sum(f.n_instructions() for f in item[1]))


SPLIT_ABOVE = 50000  # instructions


def split(f, k: int) -> list:
    """`f` (one output) as k Functions of column blocks of its output with about equal non-zeros."""
    import casadi as ca

    if k <= 1 or f.n_instructions() <= SPLIT_ABOVE or f.n_out() != 1:
        return [f]
    ins = f.sx_in()
    out = f(*ins)
    out = out[0] if isinstance(out, (list, tuple)) else out
    colind = np.array(out.sparsity().colind())
    targets = np.linspace(0, colind[-1], k + 1)
    cuts = sorted({int(np.searchsorted(colind, t)) for t in targets[1:-1]} | {0, out.size2()})
    return [ca.Function(f"{f.name()}_part{i}", ins, [out[:, a:b]], {"cse": True})
            for i, (a, b) in enumerate(zip(cuts[:-1], cuts[1:])) if b > a]


def generate(funs, stack: bool) -> str:
    import casadi as ca

    gen = ca.CodeGenerator("f.c", {"with_header": False, "avoid_stack": bool(stack)})
    for f in funs:
        gen.add(f)
    return gen.dump()


def compile_one(source: str, opt: str, workdir: Path) -> tuple[dict, Path]:
    """Compile one source as LibraryBuilder does: CPU time and peak RSS of the compiler."""
    from motionopt.dynamics.codegen import compiler_command

    src = workdir / "f.c"
    src.write_text(source)
    out = workdir / f"f{time.monotonic_ns()}.so"
    cmd = compiler_command() + [*shlex.split(opt), "-fPIC", "-shared", "-o", str(out), str(src), "-lm"]
    timefile = workdir / "time.txt"
    proc = subprocess.run(["/usr/bin/time", "-f", "%e %U %S %M", "-o", str(timefile), *cmd],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"compile failed: {proc.stderr[-500:]}")
    e, u, s, m = timefile.read_text().split()[-4:]
    return {"cpu": float(u) + float(s), "rss_gib": int(m) / 1024 ** 2}, out


def callers(lib: Path, funs, seed: int = 0) -> dict:
    """{function: run()} of the library's Functions on random inputs (copy-free buffers)."""
    import casadi as ca

    rng = np.random.default_rng(seed)
    out = {}
    for f in funs:
        ext = ca.external(f.name(), str(lib))
        buf, run = ext.buffer()
        ins = [rng.uniform(0.1, 0.5, ext.nnz_in(i)) for i in range(ext.n_in())]
        outs = [np.zeros(ext.nnz_out(i)) for i in range(ext.n_out())]
        for i, a in enumerate(ins):
            buf.set_arg(i, memoryview(a))
        for i, a in enumerate(outs):
            buf.set_res(i, memoryview(a))
        run()
        out[f.name()] = (run, buf, ins, outs, ext)  # keep the buffers alive
    return out


def time_interleaved(runs: dict, calls: int, rounds: int = 5) -> dict:
    """{key: best microseconds per call}: every caller timed in turn, `rounds` times, so a change
    of the machine's load hits all variants alike."""
    best = {k: np.inf for k in runs}
    for _ in range(rounds):
        for k, (run, *_keep) in runs.items():
            t0 = time.perf_counter()
            for _ in range(calls):
                run()
            best[k] = min(best[k], (time.perf_counter() - t0) / calls)
    return {k: v * 1e6 for k, v in best.items()}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="kick")
    ap.add_argument("--hessian", default="exact")
    ap.add_argument("--variants", default="-O1,-O0,-O1+stack",
                    help="comma-separated variants: -O0, -O1, -O2, with +stack (default -O1,-O0,-O1+stack)")
    ap.add_argument("--calls", type=int, default=200, help="evaluations per timing round")
    ap.add_argument("--only", help="comma-separated library names (e.g. mo_dyn_curv,mo_hess_local)")
    args = ap.parse_args()
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    with tempfile.TemporaryDirectory(prefix="motionopt-files-") as tmp:
        os.environ["MOTIONOPT_CACHE_DIR"] = str(Path(tmp) / "cache")
        os.environ["MOTIONOPT_COMPILE"] = "optimized"  # collect every library once (no quick tier)
        print(machine_facts("casadi", compiler=True))
        t0 = time.perf_counter()
        files = study_functions(args.study, args.hessian)
        print(f"study {args.study}, {args.hessian} Hessian: {len(files)} files, symbolic build "
              f"{time.perf_counter() - t0:.1f} s; load average {os.getloadavg()[0]:.2f}")
        if args.only:
            keep = {n.strip() for n in args.only.split(",")}
            files = [(stem, funs) for stem, funs in files if re.sub(r"_[0-9a-f]{16}$", "", stem) in keep]
        work = Path(tmp) / "work"
        work.mkdir()
        totals = {v: {"cpu": 0.0, "rss_gib": 0.0} for v in variants}
        base_us: dict = {}
        for stem, funs in files:
            name = re.sub(r"_[0-9a-f]{16}$", "", stem)
            n_instr = sum(f.n_instructions() for f in funs)
            print(f"\n{name}: {', '.join(f'{f.name()} {f.n_instructions()}' for f in funs)} "
                  f"instructions ({n_instr} in all)")
            runs: dict = {}
            for v in variants:
                rest, _, parts = v.partition("/")
                opt, _, flag = rest.partition("+")
                if parts:  # the large Functions split, one file per part; the others together
                    split_up = [split(f, int(parts)) for f in funs]
                    whole = [ps[0] for ps in split_up if len(ps) == 1]
                    pieces = ([whole] if whole else []) + [[p] for ps in split_up if len(ps) > 1 for p in ps]
                else:
                    pieces = [list(funs)]
                comp = {"cpu": 0.0, "rss_gib": 0.0}
                size = 0
                for piece in pieces:
                    source = generate(piece, stack=flag == "stack")
                    size += len(source)
                    c, lib = compile_one(source, opt, work)
                    comp["cpu"] += c["cpu"]
                    comp["rss_gib"] = max(comp["rss_gib"], c["rss_gib"])
                    for name, caller in callers(lib, piece).items():
                        runs[(v, name)] = caller
                totals[v]["cpu"] += comp["cpu"]
                totals[v]["rss_gib"] = max(totals[v]["rss_gib"], comp["rss_gib"])
                print(f"  {v:<10} source {size / 1e6:5.2f} MB in {len(pieces)} file(s)  compile CPU "
                      f"{comp['cpu']:6.1f} s, {comp['rss_gib']:.2f} GiB", flush=True)
            times = time_interleaved(runs, args.calls)
            for v in variants:
                us: dict = {}
                for (variant, name), t in times.items():
                    if variant == v:
                        whole = name.rsplit("_part", 1)[0]
                        us[whole] = us.get(whole, 0.0) + t
                if v == variants[0]:
                    base_us.update({(stem, k): t for k, t in us.items()})
                calls = ", ".join(f"{k} {t:.1f} us ({t / base_us[(stem, k)]:.2f}x)" for k, t in us.items())
                print(f"  {v:<10} per call (interleaved rounds): {calls}", flush=True)
        print()
        for v in variants:
            print(f"total {v:<10}: compile CPU {totals[v]['cpu']:6.1f} s (sequential), largest compiler "
                  f"{totals[v]['rss_gib']:.2f} GiB")
        print(f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
