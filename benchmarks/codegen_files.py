"""The generated C files of a study, one by one: size, compile time and peak RSS per file and opt level.

What a cold start compiles (`problem.compiled.build_libraries`): the study's first transcription
(first point, its constraint points, exact Hessian unless --hessian) is built in a fresh temporary
cache, so every library is to be compiled; each source is then compiled alone, sequentially (so the
figures do not share the cores), with `/usr/bin/time` for the compiler's wall time, CPU time and
peak RSS. Lines: per file and opt level, then the sums.

    python benchmarks/codegen_files.py                          # the kick, -O1 (the default)
    python benchmarks/codegen_files.py --opts=-O0,-O1           # both levels
    python benchmarks/codegen_files.py --study mini_kick --opts=-O1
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

from machine import machine_facts

ROOT = Path(__file__).resolve().parents[1]


def study_sources(study: str, hessian: str) -> list:
    """[(stem, source)] of the study's first transcription, cold (largest first)."""
    import numpy as np

    import motionopt.problem.nlp as nlp
    from motionopt.posture import resolve_postures
    from motionopt.problem.build import build_problem
    from motionopt.study.loader import load_study

    config = load_study(ROOT / "studies" / f"{study}.yaml").points[0].resolved()
    config, _ = resolve_postures(config)
    problem = build_problem(config)
    captured = []

    def capture(todo, **kwargs):
        captured.extend(todo)
        raise _Stop

    nlp.build_libraries, real = capture, nlp.build_libraries
    try:
        nlp.Transcription(problem, np.linspace(0, 1, int(config["discretization"]["constraint_points"])),
                          hessian=hessian, compile=True, cache={})
    except _Stop:
        pass
    finally:
        nlp.build_libraries = real
    return sorted(((Path(path).stem, source) for path, source in captured), key=lambda i: -len(i[1]))


class _Stop(Exception):
    pass


def compile_one(source: str, opt: str, workdir: Path) -> dict:
    """Compile one source as build_libraries does; wall, CPU and peak RSS of the compiler."""
    from motionopt.dynamics.codegen import compiler_command

    src = workdir / "f.c"
    src.write_text(source)
    out = workdir / "f.so"
    cmd = compiler_command() + [*shlex.split(opt), "-fPIC", "-shared", "-o", str(out), str(src), "-lm"]
    timefile = workdir / "time.txt"
    t0 = time.perf_counter()
    proc = subprocess.run(["/usr/bin/time", "-f", "%e %U %S %M", "-o", str(timefile), *cmd],
                          capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"compile failed: {proc.stderr[-500:]}")
    e, u, s, m = timefile.read_text().split()[-4:]
    return {"wall": wall, "cpu": float(u) + float(s), "rss_gib": int(m) / 1024 ** 2,
            "so_kb": out.stat().st_size / 1024}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="kick")
    ap.add_argument("--hessian", default="exact")
    ap.add_argument("--opts", default="-O1", help="comma-separated opt levels, e.g. -O0,-O1")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="motionopt-files-") as tmp:
        os.environ["MOTIONOPT_CACHE_DIR"] = str(Path(tmp) / "cache")
        print(machine_facts("casadi", compiler=True))
        t0 = time.perf_counter()
        files = study_sources(args.study, args.hessian)
        print(f"study {args.study}, {args.hessian} Hessian: {len(files)} files, symbolic build "
              f"{time.perf_counter() - t0:.1f} s; load average {os.getloadavg()[0]:.2f}")
        opts = [o.strip() for o in args.opts.split(",") if o.strip()]
        totals = {o: {"wall": 0.0, "cpu": 0.0, "rss_gib": 0.0} for o in opts}
        print(f"{'file':<28} {'source MB':>9}  " + "  ".join(
            f"{o + ' cpu s':>9} {o + ' GiB':>8}" for o in opts))
        work = Path(tmp) / "work"
        work.mkdir()
        for stem, source in files:
            cells = []
            for o in opts:
                r = compile_one(source, o, work)
                totals[o]["wall"] += r["wall"]
                totals[o]["cpu"] += r["cpu"]
                totals[o]["rss_gib"] = max(totals[o]["rss_gib"], r["rss_gib"])
                cells.append(f"{r['cpu']:9.1f} {r['rss_gib']:8.2f}")
            name = re.sub(r"_[0-9a-f]{16}$", "", stem)
            print(f"{name:<28} {len(source) / 1e6:9.2f}  " + "  ".join(cells), flush=True)
        for o in opts:
            print(f"total {o}: CPU {totals[o]['cpu']:.1f} s (sequential wall {totals[o]['wall']:.1f} s), "
                  f"largest compiler {totals[o]['rss_gib']:.2f} GiB; load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
