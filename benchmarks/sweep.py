"""Sweep execution benchmark: the overhead of the result store + executor, and parallel speed-up.

A sweep of N points (default 8) whose fake runner does about S seconds (default 1) of real,
single-threaded numpy work is solved four ways in one run:

  direct     the runner called N times in this process (the baseline: no store, no processes)
  local x1   run_study with 1 local point process at a time
  local x2   run_study with 2 local point processes
  dask x2    run_study on a 2-worker Dask LocalCluster (cluster start-up timed separately)

and the figures printed: wall time, speed-up against local x1, and three per-point overheads:
  total    (wall x workers - direct) / N: everything the store and executor add per point
  process  wall_seconds - solve_seconds of each point: process start, imports, job/result files
  driver   wall x workers / N - mean wall_seconds: submission, config/summary writes, tables
and the work per point as the runner itself timed it (it grows when the cores are busy).
Each configuration runs --repeat times (fresh store each time); the fastest run is reported, as the
machine may be shared. Everything is written under a temporary folder.

Usage: python benchmarks/sweep.py [--points 8] [--seconds 1.0] [--repeat 1] [--no-dask]
"""

from __future__ import annotations

import os

# One BLAS thread per point process, so that "2 workers" means 2 busy cores and no oversubscription.
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import functools
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

STUDY = """\
name: sweep_bench
robot: mini_biped
motion: {duration: 0.8, contacts: [right_foot], initial_posture: crouch}
criteria: [{type: energy}]
solver: {time_limit: 600, warm_start: none}
sweep:
  grid: {friction.c_r: [%s]}
"""


def cpu_work(reps: int, seed: int) -> float:
    """reps products of 160x160 matrices (single-threaded numpy); returns a checksum."""
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((160, 160)) / 16.0
    b = np.eye(160)
    for _ in range(reps):
        b = a @ b
        b /= np.abs(b).max()
    return float(b.sum())


def cpu_runner(config, out_dir, warm_start, *, reps: int):
    t0 = time.process_time()
    w0 = time.perf_counter()
    checksum = cpu_work(reps, int(config["friction"]["c_r"]))
    return {"status": "converged", "objective": checksum, "iterations": reps,
            "solve_seconds": time.perf_counter() - w0, "cpu_seconds": time.process_time() - t0,
            "final_time": config["motion"]["duration"], "max_constraint_violation_dense": 0.0}


def calibrate(seconds: float) -> int:
    reps = 20
    while True:
        t0 = time.perf_counter()
        cpu_work(reps, 0)
        dt = time.perf_counter() - t0
        if dt > 0.2:
            return max(1, int(reps * seconds / dt))
        reps *= 2


def timed_run(study, out, runner, repeat=1, **kw):
    """(wall, mean process overhead, mean point wall, mean work) of the fastest of `repeat` runs."""
    from motionopt.runs.runner import run_study

    best = None
    for r in range(repeat):
        t0 = time.perf_counter()
        report = run_study(study, Path(f"{out}-{r}"), runner=runner, progress=False, **kw)
        wall = time.perf_counter() - t0
        assert report.exit_code == 0 and len(report.ran) == len(study.points), report.to_json()
        recs = list(report.records.values())
        row = (wall, statistics.mean(x["wall_seconds"] - x["solve_seconds"] for x in recs),
               statistics.mean(x["wall_seconds"] for x in recs),
               statistics.mean(x["solve_seconds"] for x in recs))
        best = row if best is None or row[0] < best[0] else best
    return best


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     epilog="Example: python benchmarks/sweep.py --points 8 --seconds 1")
    parser.add_argument("--points", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=1.0, help="CPU work per point [s]")
    parser.add_argument("--repeat", type=int, default=1, help="runs per configuration (fastest kept)")
    parser.add_argument("--no-dask", action="store_true")
    args = parser.parse_args(argv)

    from motionopt.study.loader import load_study

    reps = calibrate(args.seconds)
    runner = functools.partial(cpu_runner, reps=reps)
    rows = []
    with tempfile.TemporaryDirectory(prefix="motionopt-sweep-bench-") as tmp:
        tmp = Path(tmp)
        path = tmp / "study.yaml"
        path.write_text(STUDY % ", ".join(str(10 * (i + 1)) for i in range(args.points)))
        study = load_study(path)

        direct = None
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            for p in study.points:
                runner(p.resolved(), tmp, None)
            direct = min(direct or 1e30, time.perf_counter() - t0)
        rows.append(("direct (in process, sequential)", direct, None, None, direct / len(study.points), 1))

        wall1, proc1, point1, work1 = timed_run(study, tmp / "local1", runner, args.repeat, workers=1)
        rows.append(("local, 1 worker", wall1, proc1, point1, work1, 1))
        rows.append(("local, 2 workers", *timed_run(study, tmp / "local2", runner, args.repeat, workers=2), 2))
        start = None
        if not args.no_dask:
            import logging

            from distributed import LocalCluster

            t0 = time.perf_counter()
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None,
                                   silence_logs=logging.ERROR)
            start = time.perf_counter() - t0
            try:
                rows.append(("Dask LocalCluster, 2 workers",
                             *timed_run(study, tmp / "dask2", runner, args.repeat,
                                        scheduler=cluster.scheduler_address), 2))
            finally:
                cluster.close()

    n = args.points
    print(f"sweep of {n} points, {reps} matrix products each ({direct / n:.2f} s of numpy work per point "
          f"in process); cores available: {len(os.sched_getaffinity(0))}; fastest of {args.repeat}")
    print(f"{'executor':32} {'wall [s]':>8} {'speed-up':>8} {'work/point [s]':>14} "
          f"{'overhead per point [s]: total':>30} {'process':>8} {'driver':>7}")
    for name, wall, proc, point, work, workers in rows:
        speed = f"{wall1 / wall:.2f}"
        if proc is None:
            print(f"{name:32} {wall:8.2f} {speed:>8} {work:14.3f} {'-':>30} {'-':>8} {'-':>7}")
            continue
        total = (wall * workers - direct) / n
        driver = wall * workers / n - point
        print(f"{name:32} {wall:8.2f} {speed:>8} {work:14.3f} {total:30.3f} {proc:8.3f} {driver:7.3f}")
    if start is not None:
        print(f"Dask LocalCluster start-up (not included above): {start:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
