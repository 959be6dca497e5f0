"""Reading result stores for `motionopt status` and `motionopt compare` (read-only)."""

from __future__ import annotations

from difflib import get_close_matches
from pathlib import Path

from ..errors import UserError
from .store import FAILED_STATUSES, STATUSES, StudyStore, _cell, table_rows
from .sweep import point_label

DEFAULT_COMPARE = ("dir", "hash", "status", "objective", "final_time", "iterations", "solve_seconds",
                   "max_constraint_violation_dense")


def _store(path: str | Path) -> StudyStore:
    root = Path(path)
    if not root.is_dir():
        raise UserError("no such result store (expected a folder written by motionopt run)", source=str(root))
    return StudyStore(root)


def store_status(path: str | Path) -> dict:
    """Counts by status of the study's points, failures, unfinished folders, the running driver."""
    store = _store(path)
    index = store.read_index()
    scan = store.scan()
    if index is None and not scan:
        raise UserError("not a motionopt result store (no study.json and no point folders)",
                        source=str(store.root))
    points = index.get("points", []) if index else [{"hash": h, "overrides": (s or {}).get("overrides", {})}
                                                     for h, s in scan.items()]
    labels = {p["hash"]: point_label(p.get("overrides") or {}) for p in points}
    counts = {s: 0 for s in STATUSES}
    counts.update(unfinished=0, not_started=0)
    failed, unfinished = [], []
    for p in points:
        digest = p["hash"]
        if digest not in scan:
            counts["not_started"] += 1
            continue
        summary = scan[digest]
        if summary is None:
            counts["unfinished"] += 1
            unfinished.append(digest)
            continue
        counts[summary["status"]] += 1
        if summary["status"] in FAILED_STATUSES:
            failed.append({"hash": digest, "label": labels.get(digest, ""), "status": summary["status"],
                           "error": summary.get("error")})
    expected = {p["hash"] for p in points}
    return {
        "dir": str(store.root), "study": index.get("study") if index else None, "total": len(points),
        "counts": counts, "failed": failed, "unfinished": unfinished,
        "other": sorted(h for h in scan if h not in expected),
        "running_pid": store.lock_holder(),
    }


def compare_rows(paths, columns=None) -> tuple[list[str], list[dict]]:
    """Rows of finished points from several stores (or point folders), with a 'dir' column."""
    all_rows, all_cols = [], ["dir"]
    for path in paths:
        p = Path(path)
        if (p / "summary.json").is_file() and not (p / "study.json").is_file():
            store, digests = StudyStore(p.parent), [p.name]
            summaries = [s for s in (store.read_summary(d) for d in digests) if s is not None]
            label = str(p)
        else:
            store = _store(p)
            summaries = store.summaries()
            label = str(p)
        summaries.sort(key=lambda s: (s.get("index") or 0, s.get("hash") or ""))
        cols, rows = table_rows(summaries)
        for c in cols:
            if c not in all_cols:
                all_cols.append(c)
        all_rows.extend({"dir": label, **row} for row in rows)
    if columns:
        for c in columns:
            if c not in all_cols:
                hint = get_close_matches(c, all_cols, n=1)
                extra = f" (did you mean '{hint[0]}'?)" if hint else f" (expected one of: {', '.join(all_cols)})"
                raise UserError(f"unknown column '{c}'{extra}", field="--columns")
        chosen = list(columns)
    else:
        swept = [c for c in all_cols if c not in DEFAULT_COMPARE and not c.startswith("criterion.")
                 and c not in ("wall_seconds", "warm_start", "attempt", "error")]
        crit = [c for c in all_cols if c.startswith("criterion.")]
        chosen = ["dir", "hash"] + swept + ["status", "objective"] + crit + list(DEFAULT_COMPARE[4:])
    return chosen, [{c: row.get(c) for c in chosen} for row in all_rows]


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return _cell(value)


def format_table(columns, rows) -> str:
    cells = [[str(c) for c in columns]] + [[_fmt(r.get(c)) for c in columns] for r in rows]
    widths = [max(len(row[i]) for row in cells) for i in range(len(columns))]
    lines = ["  ".join(v.ljust(w) for v, w in zip(row, widths)).rstrip() for row in cells]
    if not rows:
        lines.append("(no finished points)")
    return "\n".join(lines)
