"""`run_study`: solve the points of a study into its result store, in parallel, resumably.

The driver holds the study directory's lock, skips finished points (the same point is never solved
twice) and redoes corrupt ones, submits at most `capacity` points at a time, each once its
warm-start source (the nearest earlier point, `warm_sources`) has finished, so a point's result
never depends on the schedule; it records every outcome (a point that raises, times out or kills
its process is `failed`/`timeout` and the others go on; a full disk stops the sweep), and rebuilds
summary.csv / summary.parquet from the point folders.

The runner is `motionopt.pipeline:run_point` by default: a plain function
`run_point(config_dict, out_dir, warm_start) -> summary dict`, named by 'module:function' or passed
as any picklable callable (tests and benchmarks pass their own).
"""

from __future__ import annotations

import concurrent.futures as cf
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from ..core.errors import UserError, storage_error
from .executor import SHUTDOWN, check_workers, default_workers, execute_point, kill_all, open_pool
from ..study.loader import Point, Study
from .progress import Progress
from .store import FAILED_STATUSES, STATUSES, StudyStore
from ..study.sweep import coordinates, nearest

DEFAULT_RUNNER = "motionopt.pipeline:run_point"
# The user's environment, before an in-process Dask LocalCluster adds its worker settings to it.
_USER_ENV = frozenset(os.environ)
TABLE_PERIOD = 2.0  # s: the summary table is rewritten at most this often during a sweep


@dataclass
class RunReport:
    """What a run did: per point of the selection, its summary (or why it has none)."""

    study: str
    out: Path
    executor: str
    selected: list[Point]
    records: dict[str, dict] = field(default_factory=dict)
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    busy: list[str] = field(default_factory=list)
    corrupt: dict[str, str] = field(default_factory=dict)  # hash -> why, found at the start: redone
    seconds: float = 0.0

    def counts(self) -> dict[str, int]:
        out = {s: 0 for s in STATUSES}
        for p in self.selected:
            status = self.records.get(p.hash, {}).get("status")
            if status in out:
                out[status] += 1
        return out

    @property
    def failed(self) -> list[Point]:
        return [p for p in self.selected if self.records.get(p.hash, {}).get("status") in FAILED_STATUSES]

    @property
    def exit_code(self) -> int:
        return 1 if self.failed or self.busy else 0

    def to_json(self) -> dict:
        return {
            "study": self.study, "out": str(self.out), "executor": self.executor,
            "seconds": round(self.seconds, 3), "counts": self.counts(),
            "ran": len(self.ran), "skipped": len(self.skipped), "busy": self.busy,
            "corrupt": self.corrupt,
            "points": [{"hash": p.hash, "index": p.index, "overrides": dict(p.overrides),
                        "status": self.records.get(p.hash, {}).get("status"),
                        "error": self.records.get(p.hash, {}).get("error")} for p in self.selected],
        }


def runner_spec(runner: str | Callable) -> tuple[str | bytes, str]:
    """(what the point process loads, display name); UserError if the runner cannot be found."""
    if isinstance(runner, str):
        module_name, sep, attr = runner.partition(":")
        if not sep or not module_name or not attr:
            raise UserError(f"runner '{runner}' must be given as 'module:function'")
        import importlib

        try:
            obj = importlib.import_module(module_name)
            for part in attr.split("."):
                obj = getattr(obj, part)
        except ModuleNotFoundError as exc:
            raise UserError(f"runner '{runner}' is not available: {exc}") from None
        except AttributeError:
            raise UserError(f"runner '{runner}' is not available: module '{module_name}' has no "
                            f"attribute '{attr}'") from None
        if not callable(obj):
            raise UserError(f"runner '{runner}' is not callable")
        return runner, runner
    if not callable(runner):
        raise TypeError(f"runner must be 'module:function' or a callable, got {runner!r}")
    import cloudpickle

    name = f"{getattr(runner, '__module__', '?')}:{getattr(runner, '__qualname__', repr(runner))}"
    return cloudpickle.dumps(runner), name


def make_task(study: Study, point: Point, out: Path, runner: str | bytes, runner_name: str, *,
              warm_start: str | None, warm_start_hash: str | None, retry: bool,
              warm_source: str | None = None) -> dict:
    """Plain data handed to `execute_point` (crosses processes and Dask workers)."""
    return {
        "study": study.name, "study_dir": str(out), "hash": point.hash, "index": point.index,
        "overrides": dict(point.overrides), "config": point.resolved(),
        "time_limit": point.config.solver.time_limit, "runner": runner, "runner_name": runner_name,
        "warm_start": warm_start, "warm_start_hash": warm_start_hash, "retry": retry,
        "warm_start_source": warm_source,
        "sys_path": [p for p in sys.path if p], "env": {},
        "unset_env": [v for v in ("MALLOC_TRIM_THRESHOLD_",) if v not in _USER_ENV],
    }


def warm_sources(study: Study) -> dict[int, int | None]:
    """Point index -> the index of the point it warm starts from (solver.warm_start 'nearest'):
    the nearest point earlier in sweep order (swept values normalised; ties: the earliest), fixed
    by the study alone. Why earlier and fixed: a point's result must not depend on which neighbour
    happened to finish first (the same point ended infeasible or converged with the schedule);
    the driver waits for the source, so 1 worker, N workers and Dask give the same results."""
    coords = coordinates([dict(p.overrides) for p in study.points])
    out = {}
    for p in study.points:
        if p.config.solver.warm_start != "nearest" or not p.overrides or p.index == 0:
            out[p.index] = None
        else:
            out[p.index] = nearest(p.index, list(range(p.index)), coords)
    return out


def choose_warm_start(point: Point, study: Study, records: dict, sources: dict,
                      out: Path) -> tuple[str | None, str | None]:
    """(folder, hash) the point starts from: solver.warm_start 'none' -> cold; a folder -> it;
    'nearest' -> its source point (`warm_sources`) when that one converged, else cold."""
    mode = point.config.solver.warm_start
    if mode == "none":
        return None, None
    if mode != "nearest":
        return mode, None  # a folder, resolved to an absolute path by the loader
    src = sources.get(point.index)
    if src is None:
        return None, None
    source = study.points[src]
    if records.get(source.hash, {}).get("status") != "converged":
        return None, None
    return str(out / source.hash), source.hash


def _ready(point: Point, study: Study, sources: dict, waiting: set) -> bool:
    """A point may start once its warm-start source is no longer pending or running here."""
    src = sources.get(point.index)
    return src is None or study.points[src].hash not in waiting


def run_study(study: Study, out: str | Path | None = None, *, runner: str | Callable = DEFAULT_RUNNER,
              workers: int | None = None, scheduler: str | None = None, dask_local: int | None = None,
              retry_failed: bool = False, only: str | None = None, progress: bool | Progress = True,
              stream=None) -> RunReport:
    """Solve the study's points (finished ones skipped) into `out` (default runs/<name>)."""
    check_workers(workers, "--workers")  # a huge count is refused even with few points to run
    check_workers(dask_local, "--dask-local")
    out = (Path(out) if out is not None else Path.cwd() / "runs" / study.name).resolve()
    spec, runner_name = runner_spec(runner)
    selected = [study.point(only)] if only else list(study.points)
    store = StudyStore(out)
    t0 = time.monotonic()
    with store.driver_lock():
        report, todo = _plan(study, store, out, selected, retry_failed)
        store.write_index(study)
        if isinstance(progress, Progress):
            prog = progress
        else:
            prog = Progress(study.name, len(todo), len(report.skipped), stream=stream, enabled=bool(progress))
        sources = warm_sources(study)
        if not todo:
            store.write_tables()
            _comparison_dashboard(study, out, stream)
            report.executor = "none (nothing to run)"
            report.seconds = time.monotonic() - t0
            return report
        SHUTDOWN.clear()
        workers, dask_local = _pool_size(workers, scheduler, dask_local, len(todo))
        with open_pool(workers, scheduler, dask_local) as pool:
            report.executor = pool.description
            prog.capacity = pool.capacity
            prog.start()
            drive = _Drive(pool, study, store, out, spec, runner_name, retry_failed, sources, report, prog,
                           pending=list(todo))
            try:
                drive.run()
            except BaseException:
                drive.abort()
                raise
            finally:
                prog.close()
        store.write_tables()
        _comparison_dashboard(study, out, stream)
    report.seconds = time.monotonic() - t0
    return report


def _plan(study: Study, store: StudyStore, out: Path, selected: list[Point],
          retry_failed: bool) -> tuple[RunReport, list[Point]]:
    """(the report so far, the points to solve): what the store already holds decides, finished
    points are skipped (failed ones redone with `retry_failed`), corrupt ones are noted and redone."""
    states = {p.hash: store.inspect(p.hash) for p in study.points}
    records = {h: st.summary for h, st in states.items() if st.finished}
    todo = [p for p in selected if p.hash not in records
            or (retry_failed and records[p.hash].get("status") in FAILED_STATUSES)]
    report = RunReport(study.name, out, "", selected, records=dict(records),
                       skipped=[p.hash for p in selected if p not in todo],
                       corrupt={h: st.problem for h, st in states.items() if st.kind == "corrupt"
                                and h in {p.hash for p in selected}})
    return report, todo


def _pool_size(workers: int | None, scheduler: str | None, dask_local: int | None,
               points: int) -> tuple[int | None, int | None]:
    """(workers, dask_local) for `points` points to solve: never more processes than points."""
    if not (scheduler or dask_local):
        # no more point processes than points: a single point gets every core (threads of its
        # per-point evaluations, parallel compiles; `executor.point_env`)
        workers = min(default_workers() if workers is None else workers, points)
    elif dask_local:
        dask_local = min(dask_local, points)
    return workers, dask_local


@dataclass
class _Drive:
    """The driver loop of one run: keeps the pool full with points whose warm-start source is done,
    shows what every running point does, and records each outcome as it arrives. Its own object so
    that `run_study` reads as its steps; the order of the loop's steps is the progress display's."""

    pool: object
    study: Study
    store: StudyStore
    out: Path
    spec: str | bytes
    runner_name: str
    retry_failed: bool
    sources: dict
    report: RunReport
    prog: Progress
    pending: list = field(default_factory=list)
    in_flight: dict = field(default_factory=dict)
    tails: dict = field(default_factory=dict)  # point hash -> LogTail of its solve.log

    def run(self) -> None:
        last_table = 0.0
        finished: list = []
        while self.pending or self.in_flight:
            self.fill()
            for point, record in finished:  # after refilling: the running count is current
                self.prog.finished(point, record)
            done, _ = cf.wait(list(self.in_flight), timeout=1.0, return_when=cf.FIRST_COMPLETED)
            for point in self.in_flight.values():  # what every running point is doing
                self.prog.point_lines(point, self.tails[point.hash].new_lines())
            self.prog.tick()
            finished = [self.collect(fut) for fut in done]
            if done and time.monotonic() - last_table > TABLE_PERIOD:
                self.store.write_tables()
                last_table = time.monotonic()
        for point, record in finished:
            self.prog.finished(point, record)

    def fill(self) -> None:
        """Submit pending points while the pool has room, each once its warm-start source is done."""
        study = self.study
        waiting = {p.hash for p in self.pending} | {p.hash for p in self.in_flight.values()}
        while self.pending and len(self.in_flight) < self.pool.capacity:
            # the first pending point whose warm-start source has finished
            point = next((p for p in self.pending if _ready(p, study, self.sources, waiting)), None)
            if point is None:
                break
            self.pending.remove(point)
            warm, warm_hash = choose_warm_start(point, study, self.report.records, self.sources, self.out)
            src = self.sources.get(point.index)
            task = make_task(study, point, self.out, self.spec, self.runner_name, warm_start=warm,
                             warm_start_hash=warm_hash, retry=self.retry_failed,
                             warm_source=study.points[src].hash if src is not None else None)
            task["env"] = dict(self.pool.env or {})
            self.in_flight[self.pool.executor.submit(execute_point, task)] = point
            self.tails[point.hash] = LogTail(self.out / point.hash / "solve.log")
            self.prog.started(point)

    def collect(self, fut) -> tuple[Point, dict]:
        """(point, record) of a finished future, recorded in the report."""
        point = self.in_flight.pop(fut)
        self.tails.pop(point.hash, None)
        record = _outcome(fut, point, self.store, self.study)
        status = record.get("status")
        if status == "busy":
            self.report.busy.append(point.hash)
        elif status in STATUSES:
            self.report.records[point.hash] = record
            if not record.get("skipped"):
                self.report.ran.append(point.hash)
        self.prog.running -= 1
        return point, record

    def abort(self) -> None:
        """Interrupted or failed: stop the point processes and cancel what was not started."""
        kill_all()
        for fut in self.in_flight:
            fut.cancel()


class LogTail:
    """The complete lines appended to a point's solve.log since the last call (the point process
    writes its phases and iterations there; the folder may not exist yet)."""

    def __init__(self, path: Path):
        self.path, self.pos = Path(path), 0

    def new_lines(self) -> list[str]:
        try:
            with open(self.path, "rb") as fh:
                if os.fstat(fh.fileno()).st_size < self.pos:  # the folder was cleaned and redone
                    self.pos = 0
                fh.seek(self.pos)
                chunk = fh.read(1 << 20)
        except OSError:
            return []
        cut = chunk.rfind(b"\n") + 1
        self.pos += cut
        return [ln for ln in chunk[:cut].decode("utf-8", "replace").splitlines() if ln.strip()]


def _comparison_dashboard(study: Study, out: Path, stream) -> None:
    """With `dashboard.enabled`, the .rrd comparing the finished points, next to the results.
    A dashboard that cannot be written is a warning: it never loses the solved points."""
    if not study.config.dashboard.enabled:
        return
    stream = stream or sys.stderr
    try:
        from ..dashboard.stage import dashboard_stage
        from ..model import load_robot

        points = [(dict(p.overrides), out / p.hash) for p in study.points]
        path = dashboard_stage(out, points, load_robot(study.config.robot), study.config.dashboard)
        if path is not None:
            from ..core.paths import shown_path

            print(f"[{study.name}] comparison dashboard: {shown_path(path)}", file=stream)
    except (UserError, OSError, ValueError) as exc:
        print(f"[{study.name}] comparison dashboard not written: {exc}", file=stream)


def _outcome(fut, point: Point, store: StudyStore, study: Study) -> dict:
    """The point's summary, or a failure record written by the driver when the executor failed."""
    try:
        return fut.result()
    except cf.CancelledError:
        return {"hash": point.hash, "status": "interrupted"}
    except Exception as exc:  # the executor lost the task (e.g. Dask KilledWorker)
        storage = storage_error(exc)
        if storage is not None:  # a full disk: stop the sweep; the point stays unfinished
            raise storage from None
        record = {"hash": point.hash, "status": "failed",
                  "error": f"executor: {type(exc).__name__}: {exc}", "study": study.name,
                  "index": point.index, "overrides": dict(point.overrides)}
        if store.read_summary(point.hash) is None:
            store.point_dir(point.hash).mkdir(parents=True, exist_ok=True)
            store.write_summary(point.hash, record)
        return record
