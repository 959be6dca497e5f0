"""Parallel execution of points through one `concurrent.futures.Executor` interface.

Every point is solved by `execute_point(task)`, which runs the runner in a fresh process of its own
(`python -m motionopt.runs.worker`), kills that process group at the point's time limit, and writes
the point's `summary.json` last. Where `execute_point` itself runs is the executor's business:

* local (default): a `ThreadPoolExecutor` of N supervising threads, each watching one point process;
* Dask: `distributed.Client(address).get_executor()` (a real concurrent.futures Executor), for an
  existing cluster (`--scheduler`) or a `LocalCluster` started here (`--dask-local N`).

A point that raises, exceeds its time limit or kills its process (os._exit, segfault, OOM) is recorded
with its error; the other points go on. A supervising process that dies (driver `kill -9`, Dask
worker lost) takes its point processes with it (watchdog in worker.py), and the point stays
unfinished (no summary.json) to be redone by the next run.
"""

from __future__ import annotations

import logging
import os
import pickle
import signal
import socket
import subprocess
import sys
import threading
import time
from concurrent.futures import Executor, ThreadPoolExecutor
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

from ..core.errors import UserError

KILL_GRACE = 2.0  # s between SIGTERM and SIGKILL of a point process group
SHUTDOWN = threading.Event()  # set by the driver on Ctrl-C: interrupted points stay unfinished
_LIVE: set = set()
_LIVE_LOCK = threading.Lock()


THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass
class Pool:
    """An executor, how many points it runs at once, a description, and the point processes' env."""

    executor: Executor
    capacity: int
    description: str
    env: dict | None = None


def point_env(workers: int) -> dict:
    """Thread settings of N point processes sharing this machine's cores (each unless already set).

    BLAS and OpenMP run one thread in every point process, whatever the number of points: a BLAS
    with another thread count sums in another order (MUMPS's dense kernels inside IPOPT among
    them), and that round-off alone sent the same kick point on another path in a two-point
    study (544 iterations against 399 alone). The per-point evaluations, whose results do not
    depend on their thread count, get cores / N threads (`MOTIONOPT_THREADS`).
    """
    per = str(max(1, default_workers() // max(1, workers)))
    env = blas_env()
    if "MOTIONOPT_THREADS" not in os.environ:
        env["MOTIONOPT_THREADS"] = per
    return env


def blas_env() -> dict:
    """The one-thread BLAS of `point_env` for point processes on Dask workers (which set the same
    variables for their own tasks, but a cluster's workers may run with others)."""
    return {var: "1" for var in THREAD_VARS if var not in os.environ}


def child_env(extra: dict | None, unset=()) -> dict:
    """Environment of a point process: this process's, with `unset` removed and `extra` added.

    Dask workers export MALLOC_TRIM_THRESHOLD_=65536 for themselves; inherited by a solver it makes
    every large numpy/IPOPT allocation an mmap + munmap (measured 2.4x slower on a matrix loop),
    so the driver asks for it to be dropped unless it set the variable itself.
    """
    env = {k: v for k, v in os.environ.items() if k not in set(unset)}
    env.update(extra or {})
    return env


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def check_workers(n: int | None, flag: str = "--workers") -> None:
    """UserError naming `flag` for a count of point processes below 1 or above the workers_per_core
    limit times the cores: each is a solver of its own (memory, a share of a core), so a
    mistyped --workers 1000 would swap the machine to a halt instead of running faster."""
    from ..core.limits import LIMITS

    if n is None:
        return
    if n < 1:
        raise UserError(f"must be >= 1, got {n}", field=flag)
    per, cores = LIMITS["workers_per_core"], default_workers()
    if n > per.value() * cores:
        raise UserError(f"{n} point processes at once is more than the limit of {per.value() * cores} "
                        f"({per.value()} per core, {cores} core{'s' if cores != 1 else ''}; "
                        f"{per.hint()})", field=flag)


@contextmanager
def open_pool(workers: int | None = None, scheduler: str | None = None, dask_local: int | None = None):
    """Yield a `Pool`: local supervising threads, an existing Dask cluster or a Dask LocalCluster."""
    if scheduler and dask_local:
        raise UserError("give either --scheduler or --dask-local, not both")
    if scheduler:
        from distributed import Client

        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise UserError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from None
        try:
            capacity = max(1, sum(client.nthreads().values()))
            yield Pool(client.get_executor(pure=False), capacity, f"Dask scheduler {scheduler}", blas_env())
        finally:
            client.close()
        return
    if dask_local is not None:
        check_workers(dask_local, "--dask-local")
        from distributed import Client, LocalCluster

        cluster = LocalCluster(n_workers=dask_local, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
        client = Client(cluster)
        try:
            yield Pool(client.get_executor(pure=False), dask_local,
                       f"Dask LocalCluster of {dask_local} worker{'s' if dask_local != 1 else ''}", blas_env())
        finally:
            client.close()
            cluster.close()
        return
    workers = default_workers() if workers is None else workers
    check_workers(workers, "--workers")
    executor = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="motionopt-point")
    try:
        yield Pool(executor, workers, f"{workers} local process{'es' if workers != 1 else ''}",
                   point_env(workers))
    finally:
        executor.shutdown(wait=True, cancel_futures=True)


def kill_all() -> None:
    """Kill every point process this process supervises (Ctrl-C of the driver)."""
    SHUTDOWN.set()
    with _LIVE_LOCK:
        procs = list(_LIVE)
    for proc in procs:
        _kill_group(proc, grace=0.0)


def _kill_group(proc: subprocess.Popen, grace: float = KILL_GRACE) -> None:
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 5.0)):
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        if wait:
            try:
                proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
    try:
        os.killpg(proc.pid, signal.SIGKILL)  # leftovers of the group (compilers, helpers)
    except (ProcessLookupError, PermissionError):
        pass


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def execute_point(task: dict) -> dict:
    """Solve one point in its own process and write its summary.json; returns the summary.

    `task` is plain data (see runner.make_task). Returns {"status": "busy"} without touching the
    point when another process holds its lock, and the existing summary when the point is already
    finished (and not to be retried).
    """
    from .store import FAILED_STATUSES, StudyStore

    store = StudyStore(task["study_dir"])
    digest = task["hash"]
    with store.point_lock(digest) as got:
        if not got:
            return {"hash": digest, "status": "busy"}
        state = store.inspect(digest)
        existing = state.summary
        if state.finished and not (task.get("retry") and existing.get("status") in FAILED_STATUSES):
            return {**existing, "skipped": True}
        attempt = int(existing.get("attempt") or 1) + 1 if existing else 1
        folder = store.clean_point(digest)
        _write_config(folder / "config.yaml", task["config"])
        job_path, result_path = folder / ".job.pickle", folder / ".result.json"
        job = {"runner": task["runner"], "config": task["config"], "out_dir": str(folder),
               "warm_start": task.get("warm_start"), "sys_path": task.get("sys_path") or [],
               "parent_pid": os.getpid(), "result_path": str(result_path)}
        job_path.write_bytes(pickle.dumps(job))

        started, t0 = _now(), time.monotonic()
        timed_out, returncode = False, None
        env = child_env(task.get("env"), task.get("unset_env") or ())
        with open(folder / "point.log", "wb") as log:
            proc = subprocess.Popen([sys.executable, "-m", "motionopt.runs.worker", str(job_path)],
                                    stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                    cwd=folder, env=env, start_new_session=True)
            with _LIVE_LOCK:
                _LIVE.add(proc)
            try:
                returncode = proc.wait(timeout=float(task["time_limit"]))
            except subprocess.TimeoutExpired:
                timed_out = True
                _kill_group(proc)
                returncode = proc.returncode
            finally:
                with _LIVE_LOCK:
                    _LIVE.discard(proc)
                if proc.poll() is None:
                    _kill_group(proc, grace=0.0)
        wall = time.monotonic() - t0
        result = _read_result(result_path)
        if SHUTDOWN.is_set() and (result is None or result.get("interrupted")):
            return {"hash": digest, "status": "interrupted"}  # stays unfinished, redone next run
        from ..core.errors import StorageError
        from .worker import STORAGE_EXIT

        if result is not None and result.get("storage"):  # the runner's writes hit a full disk
            raise StorageError(str(result.get("error")).removeprefix("StorageError: "))
        if result is None and returncode == STORAGE_EXIT:
            raise StorageError(f"the point process could not write its result (disk full; "
                               "nothing finished is lost; free space and run again)", source=str(folder))

        record = compose_summary(task, result, timed_out=timed_out, returncode=returncode)
        record.update(attempt=attempt, wall_seconds=round(wall, 4), started=started, finished=_now(),
                      host=socket.gethostname())
        for leftover in (job_path, result_path):
            try:
                leftover.unlink()
            except FileNotFoundError:
                pass
        from ..core.checksums import folder_checksums

        record["files"] = folder_checksums(folder)  # what this summary vouches for
        store.write_summary(digest, record)
        return record


def _write_config(path: Path, config: dict) -> None:
    import yaml

    from ..core.atomic import write_text_atomic

    write_text_atomic(path, yaml.safe_dump(config, sort_keys=False, default_flow_style=None, width=100))


def _read_result(path: Path) -> dict | None:
    import json

    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def _signal_name(code: int) -> str:
    try:
        return signal.Signals(-code).name
    except ValueError:
        return f"signal {-code}"


def compose_summary(task: dict, result: dict | None, *, timed_out: bool = False,
                    returncode: int | None = 0) -> dict:
    """The point's summary: store fields first, then the runner's own summary fields."""
    from ..core.jsonsafe import json_safe
    from .store import RUNNER_STATUSES

    runner_summary: dict = {}
    error, error_path = None, None
    if timed_out:
        status = "timeout"
        error = f"exceeded the time limit of {float(task['time_limit']):g} s (solver.time_limit)"
    elif result is None:
        status = "failed"
        how = (f"was killed by {_signal_name(returncode)}" if returncode is not None and returncode < 0
               else f"exited with code {returncode}")
        error = f"the point process {how} without a result (see point.log)"
    elif not result.get("ok"):
        status = "failed"
        error = result.get("error") or "runner failed"
        error_path = result.get("error_path")
    else:
        summary = result.get("summary")
        if not isinstance(summary, dict):
            status, error = "failed", f"runner returned {type(summary).__name__}, expected a summary dict"
        else:
            runner_summary = json_safe(summary)
            status = runner_summary.get("status")
            if status not in RUNNER_STATUSES:
                error = (f"runner returned status {status!r} (expected one of: "
                         f"{', '.join(RUNNER_STATUSES)})")
                status = "failed"
            else:
                error = runner_summary.get("error")
                if status == "failed" and not error:  # every failed point says why
                    why = runner_summary.get("solver_status")
                    error = f"the runner reported 'failed' without a reason{f' ({why})' if why else ''}"
    record = {
        "hash": task["hash"], "status": status, "error": error,
        "study": task.get("study"), "index": task.get("index"),
        "overrides": json_safe(task.get("overrides") or {}),
        "warm_start": task.get("warm_start_hash") or task.get("warm_start"),
        # the point it would start from by the study's rule (sweep order), used only if converged
        "warm_start_source": task.get("warm_start_source"),
        "runner": task.get("runner_name"),
    }
    if error_path is not None:
        record["error_path"] = error_path
    if result is not None and not result.get("ok") and result.get("traceback"):
        record["traceback"] = result["traceback"]
    for key, value in runner_summary.items():
        if key in record:  # e.g. the runner's own 'warm_start' (what it could use): kept, renamed
            if key not in ("status", "error", "hash"):
                record[f"runner_{key}"] = value
        else:
            record[key] = value
    return record
