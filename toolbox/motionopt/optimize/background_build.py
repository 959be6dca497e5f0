"""Optimized builds of the compiled libraries, in a background process after a quick build.

A cold run compiles its libraries quick (-O0) and queues their optimized sources in
`<cache>/codegen/pending/` (`compiled.choose`); `start()` then launches, once per cache, this
module as a detached process at the lowest priority (nice 19, its own session, so neither the run's
time limit nor its end stops it): it compiles the queued sources one at a time, the largest first,
renames each library into place (`dynamics.codegen._build`: later runs load it instead of the quick
one) and removes its job; it exits when the queue is empty. A job that fails to compile is dropped
and logged in `pending/failed.log`: the quick library stays in use.

    python -m motionopt.optimize.background_build <cache>/codegen     # what start() runs
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

LOCK = ".background.lock"
DISABLE_ENV = "MOTIONOPT_BACKGROUND_BUILD"  # "0": never start the background process


def jobs(codegen: Path) -> list[tuple[Path, Path, dict]]:
    """(source, meta file, meta) of every queued optimized build, the largest source first."""
    folder = codegen / "pending"
    out = []
    for meta_path in folder.glob("*.json"):
        source = meta_path.with_suffix(".c")
        try:
            meta = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if source.is_file():
            out.append((source, meta_path, meta))
    return sorted(out, key=lambda job: -job[0].stat().st_size)


def running(codegen: Path) -> bool:
    """Is a background build holding the cache's lock?"""
    import fcntl

    path = codegen / LOCK
    if not path.exists():
        return False
    with open(path, "a") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        fcntl.flock(fh, fcntl.LOCK_UN)
    return False


def start(codegen: Path) -> int | None:
    """Launch the background build for the cache folder `codegen` if jobs are queued and none
    runs yet (and $MOTIONOPT_BACKGROUND_BUILD is not 0); returns its pid, or None."""
    if os.environ.get(DISABLE_ENV, "").strip() == "0" or not jobs(codegen) or running(codegen):
        return None
    proc = subprocess.Popen([sys.executable, "-m", "motionopt.optimize.background_build", str(codegen)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True, close_fds=True)
    return proc.pid


def start_after_run(outcome, progress) -> None:
    """When a run used quick (-O0) libraries (`outcome.timing["optimized_queued"]`), start their
    optimized build in the background now that the run is done (during the run it would share
    the cores)."""
    if not outcome.timing.get("optimized_queued"):
        return
    from ..core.cache import cache_dir
    from ..core.phases import announce

    pid = start(cache_dir("codegen"))
    if pid is not None:
        announce(progress, "compile", f"optimized build of the compiled code started in the background "
                 f"(pid {pid}, nice 19, a few CPU minutes once per machine): later runs solve faster")


def run(codegen: Path) -> int:
    """Compile every queued job (the process `start` launches); returns how many were built."""
    import fcntl

    from ..dynamics.codegen import _build
    from ..core.cache import verify_cached
    from ..core.errors import UserError

    built = 0
    try:
        lock = open(codegen / LOCK, "a")
    except OSError:  # the cache folder went away
        return 0
    with lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return 0  # another background build serves this cache
        while True:
            try:
                todo = jobs(codegen)
            except OSError:
                return built
            if not todo:
                return built
            source, meta_path, meta = todo[0]
            library = codegen / meta["library"]
            try:
                if not verify_cached(library):  # a damaged one is removed and built again
                    _build(library, source.read_text(encoding="utf-8"), meta["opt"], verbose=False)
                    built += 1
            except (UserError, OSError) as exc:
                try:
                    with open(codegen / "pending" / "failed.log", "a", encoding="utf-8") as log:
                        log.write(f"{meta['library']}: {exc}\n")
                except OSError:
                    return built
            for path in (source, meta_path):
                try:
                    path.unlink()
                except FileNotFoundError:
                    pass
                except OSError:
                    return built


if __name__ == "__main__":
    # the lowest priority for the detached process only (not in `run`: a caller in-process, e.g.
    # a test, would keep nice 19 for everything it does afterwards)
    try:
        os.nice(19)
    except OSError:
        pass
    run(Path(sys.argv[1]))
