"""The result store of a study: one folder per point, named by the point's hash.

```
runs/<study>/
  study.json                 the points of the last run (hash, index, overrides), written atomically
  summary.csv                one row per finished point folder, rebuilt from the folders
  summary.parquet            the same table (pyarrow)
  .lock                      held (flock) by the driver while it runs
  .locks/<hash>.lock         held by whoever is solving that point
  <hash>/config.yaml         the point's resolved config (what the runner received)
  <hash>/point.log           the point process's stdout and stderr
  <hash>/...                 the runner's own files
  <hash>/summary.json        written last, atomically: its presence means "finished"
```

A point folder without `summary.json` is unfinished (its solve was interrupted) and is cleaned and
redone. summary.json records the sha256 of every file the point wrote (`files`, see
`motionopt.core.checksums`); a summary that is not valid JSON or has fields of the wrong type, or an
essential file that no longer matches its checksum, makes the point corrupt: reported by status,
cleaned and redone by the next run. Status values: converged | infeasible | max_iterations |
failed | timeout.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable

from ..core.atomic import atomic_path, write_text_atomic
from ..core.errors import UserError
from ..core.jsonsafe import json_safe
# the summary.json contract, re-exported: the runner, executor and report import it from here
from ..motion.summary import FAILED_STATUSES, RUNNER_STATUSES, STATUSES, summary_problem  # noqa: F401

HASH_RE = re.compile(r"^[0-9a-f]{12}$")

# Summary table: fixed leading and trailing columns around the swept parameters and criteria.
LEAD_COLUMNS = ("hash", "status")
RESULT_COLUMNS = ("objective", "final_time", "iterations", "solve_seconds",
                  "max_constraint_violation_dense", "post_ok")
TRAIL_COLUMNS = ("wall_seconds", "warm_start", "attempt", "error", "post_failure")


def dump_json(data: Any) -> str:
    return json.dumps(json_safe(data), indent=2, allow_nan=False) + "\n"


def summary_checksum(record: dict) -> str:
    """sha256 of a summary's canonical JSON without its `checksum` field."""
    import hashlib

    body = {k: v for k, v in record.items() if k != "checksum"}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class PointState:
    """What a point folder holds: 'finished' (a trusted summary), 'unfinished' (no summary.json:
    interrupted) or 'corrupt' (a summary or an essential file that cannot be trusted)."""

    def __init__(self, kind: str, summary: dict | None = None, problem: str | None = None,
                 derived: tuple = ()):
        self.kind, self.summary, self.problem, self.derived = kind, summary, problem, tuple(derived)

    @property
    def finished(self) -> bool:
        return self.kind == "finished"

    def __repr__(self):
        return f"PointState({self.kind!r}, problem={self.problem!r})"


class StudyStore:
    """Reads and writes one study directory (see the module docstring for its layout)."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)

    # ---- points -------------------------------------------------------------------------
    def point_dir(self, digest: str) -> Path:
        return self.root / digest

    def _load_summary(self, digest: str) -> tuple[dict | None, str | None]:
        """(summary, None), (None, None) without a summary.json, or (None, why it is corrupt)."""
        path = self.point_dir(digest) / "summary.json"
        try:
            text = path.read_text(encoding="utf-8")
        except (FileNotFoundError, NotADirectoryError):
            return None, None
        except (OSError, UnicodeDecodeError) as exc:
            return None, f"summary.json unreadable ({getattr(exc, 'strerror', None) or exc})"
        try:
            data = json.loads(text)
        except ValueError as exc:
            return None, f"summary.json is not JSON ({exc})"
        problem = summary_problem(data, digest)
        if problem is None and "checksum" in data and data["checksum"] != summary_checksum(data):
            problem = "summary.json: content differs from its own checksum (modified or damaged)"
        return (None, problem) if problem else (data, None)

    def read_summary(self, digest: str) -> dict | None:
        """The point's summary, or None if the point is not finished or its summary.json cannot
        be trusted (cheap: the files it vouches for are checked by `inspect`)."""
        return self._load_summary(digest)[0]

    def inspect(self, digest: str) -> PointState:
        """The point's state, its essential files checked against the checksums its summary
        recorded (summaries written before checksums existed are trusted as they are)."""
        from ..core.checksums import verify_files

        summary, problem = self._load_summary(digest)
        if problem:
            return PointState("corrupt", problem=problem)
        if summary is None:
            return PointState("unfinished")
        essential, derived = verify_files(self.point_dir(digest), summary.get("files") or {})
        if essential:
            return PointState("corrupt", summary=summary, problem="; ".join(essential[:3])
                              + (f" and {len(essential) - 3} more" if len(essential) > 3 else ""))
        return PointState("finished", summary=summary, derived=derived)

    def point_hashes(self) -> list[str]:
        """Every point folder (finished or not), sorted."""
        if not self.root.is_dir():
            return []
        return sorted(p.name for p in self.root.iterdir() if p.is_dir() and HASH_RE.match(p.name))

    def scan(self) -> dict[str, dict | None]:
        """hash -> summary (None for an unfinished folder) for every point folder."""
        return {h: self.read_summary(h) for h in self.point_hashes()}

    def write_summary(self, digest: str, record: dict) -> Path:
        """Write summary.json atomically (the last file of a point), with the checksum of its own
        content (`checksum`), so that a bit flip inside it is found too."""
        record = json_safe({k: v for k, v in record.items() if k != "checksum"})
        record["checksum"] = summary_checksum(record)
        return write_text_atomic(self.point_dir(digest) / "summary.json", dump_json(record))

    def clean_point(self, digest: str) -> Path:
        """Empty (or create) the point folder before solving it."""
        import shutil

        folder = self.point_dir(digest)
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        return folder

    # ---- study index --------------------------------------------------------------------
    def write_index(self, study, points=None) -> Path:
        from .. import __version__

        points = study.points if points is None else points
        index = {
            "format": "motionopt.study/1",
            "study": study.name,
            "source": str(Path(study.path).resolve()),
            "files": [str(Path(d.source).resolve()) for d in study.files],
            "swept": list(study.swept),
            "motionopt": __version__,
            "points": [{"hash": p.hash, "index": p.index, "overrides": dict(p.overrides)} for p in points],
        }
        return write_text_atomic(self.root / "study.json", dump_json(index))

    def read_index(self) -> dict | None:
        """study.json, or None when missing or malformed (readers then fall back to the folders)."""
        try:
            data = json.loads((self.root / "study.json").read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(data, dict) or not isinstance(data.get("points", []), list):
            return None
        for p in data.get("points", []):
            if not (isinstance(p, dict) and isinstance(p.get("hash"), str)
                    and isinstance(p.get("overrides", {}), dict)):
                return None
        if not isinstance(data.get("study"), (str, type(None))):
            return None
        return data

    # ---- locks --------------------------------------------------------------------------
    @contextmanager
    def driver_lock(self):
        """Hold `<root>/.lock` while a driver runs (released by the OS even on kill -9)."""
        self.root.mkdir(parents=True, exist_ok=True)
        with _flock(self.root / ".lock") as got:
            if not got:
                pid = self.lock_holder()
                who = f" (pid {pid})" if pid else ""
                raise UserError(f"{self.root} is being run by another motionopt process{who}; "
                                "wait for it or stop it first")
            yield

    def lock_holder(self) -> int | None:
        """Pid of the running driver, or None when no driver holds the lock."""
        path = self.root / ".lock"
        if not path.exists():
            return None
        with _flock(path, write_pid=False) as got:
            if got:
                return None
        try:
            return int(path.read_text().strip() or 0) or None
        except (OSError, ValueError):
            return None

    @contextmanager
    def point_lock(self, digest: str):
        """Yield True while holding the lock of one point, False if someone else holds it."""
        folder = self.root / ".locks"
        folder.mkdir(parents=True, exist_ok=True)
        with _flock(folder / f"{digest}.lock") as got:
            yield got

    # ---- summary table ------------------------------------------------------------------
    def summaries(self) -> list[dict]:
        return [s for s in self.scan().values() if s is not None]

    def write_tables(self, summaries: Iterable[dict] | None = None) -> tuple[Path, Path]:
        """summary.csv and summary.parquet from the given (default: all finished) summaries."""
        rows = sorted(self.summaries() if summaries is None else summaries,
                      key=lambda s: (s.get("study") or "", s.get("index", 0), s.get("hash", "")))
        columns, table = table_rows(rows)
        csv_path = write_text_atomic(self.root / "summary.csv", _csv_text(columns, table))
        parquet_path = self.root / "summary.parquet"
        _write_parquet(parquet_path, columns, table)
        return csv_path, parquet_path


@contextmanager
def _flock(path: Path, write_pid: bool = True):
    import fcntl

    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        if write_pid:
            try:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
            except OSError:  # a full disk: the lock holds without its pid (status shows none)
                pass
        try:
            yield True
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def table_rows(summaries: list[dict]) -> tuple[list[str], list[dict]]:
    """Columns and rows of the summary table (swept parameters and criterion terms as columns)."""
    swept, criteria = [], []
    for s in summaries:
        for key in (s.get("overrides") or {}):
            if key not in swept:
                swept.append(key)
        for key in (s.get("criteria") or {}) if isinstance(s.get("criteria"), dict) else ():
            if key not in criteria:
                criteria.append(key)
    columns = (list(LEAD_COLUMNS) + swept + ["objective"] + [f"criterion.{c}" for c in criteria]
               + list(RESULT_COLUMNS[1:]) + list(TRAIL_COLUMNS))
    rows = []
    for s in summaries:
        row = {c: s.get(c) for c in LEAD_COLUMNS + RESULT_COLUMNS + TRAIL_COLUMNS}
        if row["objective"] is None and isinstance(s.get("criterion"), (int, float)):
            row["objective"] = s["criterion"]  # the optimizer's name for the criterion's value
        for key in swept:
            row[key] = (s.get("overrides") or {}).get(key)
        crit = s.get("criteria") if isinstance(s.get("criteria"), dict) else {}
        for key in criteria:
            row[f"criterion.{key}"] = crit.get(key)
        rows.append(row)
    return columns, rows


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (int, str)):
        return str(value)
    return json.dumps(value, sort_keys=True)


def _csv_text(columns, rows) -> str:
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row.get(c)) for c in columns])
    return buf.getvalue()


def _write_parquet(path: Path, columns, rows) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    arrays = {}
    for c in columns:
        values = [row.get(c) for row in rows]
        try:
            arr = pa.array(values)
            if pa.types.is_null(arr.type):
                arr = pa.array(values, type=pa.string())
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, ValueError, OverflowError):
            arr = pa.array([None if v is None else _cell(v) for v in values], type=pa.string())
        arrays[c] = arr
    table = pa.table(arrays) if arrays else pa.table({})
    with atomic_path(path) as tmp:
        pq.write_table(table, str(tmp))
