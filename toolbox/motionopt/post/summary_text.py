"""A post report as plain text (`python -m motionopt.post post.json`): verdicts, failures, advisory.

Reads only the report's own fields, so it prints a post.json written by any run.
"""

from __future__ import annotations


def _fmt(x, spec=".3g"):
    return "-" if x is None else format(x, spec)


def format_post_summary(report: dict) -> str:
    """Plain-text summary of a post report (post.json content): verdicts, failures, advisory."""
    ref = report.get("reference", {})
    lines = [f"post-processing ({report.get('format')}): robot {report.get('robot')}, "
             f"{_fmt(ref.get('duration'))} s, {ref.get('samples')} samples: "
             f"{'ok' if report.get('ok') else 'NOT ok'}"]
    verdicts = report.get("verdict", {})
    lines.append("verdicts: " + ", ".join(f"{k} {'ok' if v else 'FAIL'}" for k, v in verdicts.items()))
    to = report.get("toppra", {}).get("time_optimal") or {}
    if to.get("ratio") is not None:
        lines.append(f"time-optimal: {_fmt(to['duration'], '.4g')} s, optimized / time-optimal "
                     f"{_fmt(to['ratio'], '.4g')}")
    failures = report.get("failures") or []
    if failures:
        lines.append(f"failures ({len(failures)}):")
        for f in failures:
            who = f["joint"] or f["contact"] or ""
            at = f" at {_fmt(f['time'], '.4g')} s" if f["time"] is not None else ""
            ratio = f" ratio {_fmt(f['worst_ratio'], '.4g')}" if f["worst_ratio"] is not None else ""
            note = f" ({f['note']})" if f.get("note") else ""
            lines.append(f"  {f['verdict']:<20} {f['quantity']:<30} {who:<22}{ratio}{at}{note}")
    advisory = report.get("advisory") or []
    if advisory:
        lines.append("advisory (derived limits, not judged):")
        for a in advisory:
            flag = "within" if a["within"] else "exceeds"
            lines.append(f"  {a['check']:<20} {a['quantity']:<32} {a['joint'] or '':<22} ratio "
                         f"{_fmt(a['worst_ratio'], '.4g')} at {_fmt(a['time'], '.4g')} s ({flag})")
    return "\n".join(lines)
