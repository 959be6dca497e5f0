"""Reading result stores for `motionopt status` and `motionopt compare` (read-only)."""

from __future__ import annotations

from difflib import get_close_matches
from pathlib import Path

from ..core.errors import UserError
from ..core.paths import reports_dir, shown_path
from .store import FAILED_STATUSES, STATUSES, StudyStore, _cell, table_rows
from ..study.sweep import point_label

DEFAULT_COMPARE = ("dir", "hash", "status", "objective", "final_time", "iterations", "solve_seconds",
                   "max_constraint_violation_dense", "post_ok")


def _store(path: str | Path) -> StudyStore:
    root = Path(path)
    if not root.is_dir():
        raise UserError("no such result store (expected a folder written by motionopt run)", source=str(root))
    return StudyStore(root)


def store_status(path: str | Path) -> dict:
    """Counts by status of the study's points, failures, unfinished folders, the running driver."""
    store = _store(path)
    index = store.read_index()
    states = {h: store.inspect(h) for h in store.point_hashes()}
    scan = {h: st.summary if st.finished else None for h, st in states.items()}
    if index is None and not scan:
        raise UserError("not a motionopt result store (no study.json and no point folders)",
                        source=str(store.root))
    points = index.get("points", []) if index else [{"hash": h, "overrides": (s or {}).get("overrides", {})}
                                                     for h, s in scan.items()]
    labels = {p["hash"]: point_label(p.get("overrides") or {}) for p in points}
    counts = {s: 0 for s in STATUSES}
    counts.update(corrupt=0, unfinished=0, not_started=0)
    failed, unfinished, post_failed, corrupt, exports = [], [], [], [], []
    post = {"ok": 0, "failed": 0, "error": 0, "not run": 0}
    for p in points:
        digest = p["hash"]
        if digest not in scan:
            counts["not_started"] += 1
            continue
        summary = scan[digest]
        if states[digest].kind == "corrupt":
            counts["corrupt"] += 1
            corrupt.append({"hash": digest, "label": labels.get(digest, ""),
                            "problem": states[digest].problem})
            continue
        if summary is None:
            counts["unfinished"] += 1
            unfinished.append(digest)
            continue
        if states[digest].derived:
            exports.append({"hash": digest, "problem": "; ".join(states[digest].derived)})
        counts[summary["status"]] += 1
        verdict = post_verdict(summary)
        kind = ("ok" if verdict == "ok" else "not run" if verdict == "-"
                else "error" if verdict.startswith("error") else "failed")
        post[kind] += 1
        if kind in ("failed", "error"):
            post_failed.append({"hash": digest, "label": labels.get(digest, ""), "post": verdict})
        if summary["status"] in FAILED_STATUSES:
            failed.append({"hash": digest, "label": labels.get(digest, ""), "status": summary["status"],
                           "error": summary.get("error")})
    expected = {p["hash"] for p in points}
    return {
        "dir": str(store.root), "study": index.get("study") if index else None, "total": len(points),
        "counts": counts, "failed": failed, "unfinished": unfinished, "corrupt": corrupt,
        "exports_changed": exports, "post": post, "post_failed": post_failed,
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
        else:
            store = _store(p)
            digests = store.point_hashes()
        label = str(p)
        # trusted points only: a corrupt one (status names it) has no row
        summaries = [st.summary for st in (store.inspect(d) for d in digests) if st.finished]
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
                 and c not in ("wall_seconds", "warm_start", "attempt", "error", "post_failure")]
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


# ---- verdicts and the lines that end a run -------------------------------------------------------


def post_verdict(summary: dict) -> str:
    """The post-processing verdict of a point in a few words: 'ok', 'FAILED: <first failure>',
    'error: <why>', or '-' when post-processing did not run (disabled, or the solve failed)."""
    if summary.get("post_error"):
        return f"error: {summary['post_error']}"
    ok = summary.get("post_ok")
    if ok is None:
        return "-"
    if ok:
        return "ok"
    return f"FAILED: {summary.get('post_failure') or 'see post.json'}"


def final_lines(study_name: str, out: Path, selected: list, records: dict, *, ran: list,
                skipped: list, max_points: int = 20) -> list[str]:
    """The lines that end `motionopt run`: per point its folder, status, criterion, duration and
    post verdict; the summary table; the next commands with real paths."""
    from .progress import _duration

    counts: dict = {}
    for p in selected:
        status = (records.get(p.hash) or {}).get("status")
        if status:
            counts[status] = counts.get(status, 0) + 1
    n = len(selected)
    lines = [f"{study_name}: {n} point{'s' if n != 1 else ''}: "
             + (", ".join(f"{k} {s}" for s, k in counts.items()) or "none finished")
             + f" ({len(ran)} solved now, {len(skipped)} already finished)"]
    rows = []
    for p in selected:
        rec = records.get(p.hash)
        if rec is None:
            continue
        crit = rec.get("criterion")
        wall = rec.get("wall_seconds")
        rows.append([shown_path(out / p.hash) + (f" ({p.label})" if p.overrides else ""),
                     str(rec.get("status")),
                     f"criterion {crit:.6g}" if isinstance(crit, (int, float)) else "criterion -",
                     _duration(wall) if isinstance(wall, (int, float)) else "-",
                     f"post {post_verdict(rec)}"])
    widths = [max(len(r[i]) for r in rows) for i in range(4)] if rows else []
    for row in rows[:max_points]:
        lines.append("  " + "  ".join(c.ljust(w) for c, w in zip(row[:4], widths)) + "  " + row[4])
    if len(rows) > max_points:
        lines.append(f"  ... {len(rows) - max_points} more: motionopt compare {shown_path(out)}")
    store = shown_path(out)
    lines.append(f"table: {shown_path(out / 'summary.csv')}")
    with_reference = [p for p in selected if (out / p.hash / "reference.npz").is_file()]
    lines.append("next:")
    lines.append(f"  motionopt status {store}")
    lines.append(f"  motionopt compare {store} --columns hash,status,objective,final_time,post_ok")
    if with_reference:
        reports = shown_path(reports_dir(study_name))
        lines.append(f"  motionopt report {store}/*/ --out {reports}")
        lines.append(f"  motionopt dashboard {store}/*/ --save {reports}.rrd")
        first = shown_path(out / with_reference[0].hash)
        lines.append(f"  motionopt export {first} --format openhrp --format fmu3   # into {first}/export/")
    return lines
