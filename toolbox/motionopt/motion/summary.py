"""The fields of a point's summary.json and the types its readers rely on: one contract for the
store that writes and checks it (runs/store.py) and the dashboard that reads one beside a loose
reference (dashboard/series.py).

Its own module, below both, so the dashboard does not import the study store (a later stage).
Light: json only.
"""

from __future__ import annotations

import json
from typing import Any

STATUSES = ("converged", "infeasible", "max_iterations", "failed", "timeout")
RUNNER_STATUSES = ("converged", "infeasible", "max_iterations", "failed")
FAILED_STATUSES = ("failed", "timeout")


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# The fields the store and its readers (status, compare, tables, warm starts) rely on, with the
# type each must have; a summary.json that breaks one is corrupt, not a crash of every later run.
_FIELD_TYPES = {
    "status": (lambda v: v in STATUSES, f"one of: {', '.join(STATUSES)}"),
    "error": (lambda v: v is None or isinstance(v, str), "a string or null"),
    "study": (lambda v: v is None or isinstance(v, str), "a string or null"),
    "index": (lambda v: v is None or (_is_int(v) and v >= 0), "an integer >= 0 or null"),
    "overrides": (lambda v: isinstance(v, dict), "a mapping"),
    "warm_start": (lambda v: v is None or isinstance(v, str), "a string or null"),
    "attempt": (lambda v: v is None or (_is_int(v) and v >= 1), "an integer >= 1"),
    "files": (lambda v: isinstance(v, dict) and all(isinstance(k, str) and isinstance(d, str)
                                                    for k, d in v.items()), "a mapping file -> sha256"),
    "criteria": (lambda v: v is None or (isinstance(v, dict) and all(x is None or _is_number(x)
                                                                   for x in v.values())),
                 "a mapping name -> number"),
}
for _name in ("objective", "criterion", "final_time", "iterations", "solve_seconds",
              "max_constraint_violation_dense", "wall_seconds"):
    _FIELD_TYPES.setdefault(_name, (lambda v: v is None or _is_number(v), "a number or null"))
_FIELD_TYPES.setdefault("post_ok", (lambda v: v is None or isinstance(v, bool), "true, false or null"))


def summary_problem(data: Any, digest: str | None = None, *, in_store: bool = True) -> str | None:
    """Why a parsed summary.json cannot be trusted (one line), or None. `in_store`: it must also
    name its point (`hash`, `digest` if given) and have a status; a summary.json beside a loose
    reference (dashboards) need only have fields of the right types."""
    if not isinstance(data, dict):
        return f"summary.json holds {type(data).__name__}, expected a JSON object"
    if in_store and (not isinstance(data.get("hash"), str) or (digest is not None and data["hash"] != digest)):
        return f"summary.json: field 'hash' is {data.get('hash')!r} (expected {digest or 'the point hash'})"
    if in_store and "status" not in data:
        return "summary.json: field 'status' is missing"
    for key, (ok, expected) in _FIELD_TYPES.items():
        if key in data and not ok(data[key]):
            shown = json.dumps(data[key])
            shown = shown if len(shown) <= 40 else shown[:37] + "..."
            return f"summary.json: field '{key}' is {shown} (expected {expected})"
    return None
