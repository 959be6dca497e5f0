"""The process that solves one point: `python -m motionopt.runs.worker JOB_FILE`.

Started by `executor.execute_point` in its own session (so the whole process group can be killed at
the time limit). It loads the job (plain data plus the pickled runner), calls
`runner(config_dict, out_dir, warm_start)`, and writes the runner's summary, or the exception it
raised, to the job's result file atomically. A watchdog thread kills the process group if the
supervising process dies (a driver killed with `kill -9` leaves no solver running).
"""

from __future__ import annotations

import os
import pickle
import signal
import sys
import threading
import time
import traceback
from pathlib import Path

STORAGE_EXIT = 75  # EX_TEMPFAIL: the point's result could not be written (a full disk)


def _watchdog(parent: int, period: float = 0.5) -> None:
    while True:
        time.sleep(period)
        if os.getppid() != parent:
            try:
                os.killpg(os.getpgrp(), signal.SIGKILL)
            finally:
                os._exit(70)


def load_runner(spec):
    """A callable from 'module:function' (imported here) or from cloudpickle bytes."""
    if isinstance(spec, (bytes, bytearray)):
        return pickle.loads(spec)
    module_name, _, attr = str(spec).partition(":")
    import importlib

    module = importlib.import_module(module_name)
    obj = module
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def run_job(job: dict) -> dict:
    """Call the runner of a job; a result record (never raises for the runner's exceptions)."""
    from ..core.errors import FieldError, storage_error

    started = time.time()
    try:
        runner = load_runner(job["runner"])
        warm = Path(job["warm_start"]) if job.get("warm_start") else None
        summary = runner(job["config"], Path(job["out_dir"]), warm)
        return {"ok": True, "summary": summary, "seconds": time.time() - started}
    except BaseException as exc:  # the point failed: record it, the sweep goes on
        record = {"ok": False, "error": f"{type(exc).__name__}: {exc}".strip(),
                  "traceback": traceback.format_exc(), "seconds": time.time() - started}
        if isinstance(exc, FieldError):
            record["error_path"] = list(exc.path)
            record["error"] = str(exc)
        storage = storage_error(exc)
        if storage is not None:  # the disk is full: the point stays unfinished, the sweep stops
            record["storage"] = True
            record["error"] = str(storage)
        if isinstance(exc, KeyboardInterrupt):
            record["interrupted"] = True
        return record


def main(argv: list[str]) -> int:
    job_path = Path(argv[1])
    job = pickle.loads(job_path.read_bytes())  # plain data; the runner is unpickled after sys.path
    for entry in reversed(job.get("sys_path") or []):
        if entry not in sys.path:
            sys.path.insert(0, entry)
    threading.Thread(target=_watchdog, args=(job["parent_pid"],), daemon=True).start()
    result = run_job(job)

    from ..core.atomic import write_text_atomic
    from .store import dump_json

    try:
        text = dump_json(result)
    except (TypeError, ValueError) as exc:
        text = dump_json({"ok": False, "error": f"runner summary is not JSON data: {exc}",
                          "seconds": result.get("seconds")})
    from ..core.errors import UserError

    try:
        write_text_atomic(job["result_path"], text)
    except UserError as exc:  # the disk is full (StorageError): say so, exit with EX_TEMPFAIL
        print(f"motionopt worker: {exc}", file=sys.stderr, flush=True)
        os._exit(STORAGE_EXIT)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)  # do not wait for threads the runner may have left behind


if __name__ == "__main__":
    sys.exit(main(sys.argv))
