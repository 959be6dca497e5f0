"""Contact states of a reference and of its exported table: which contacts hold the robot at each row.

A controller switching its force distribution or its stabilizer's support needs the contact
sequence row by row, not only the wrenches (a zero wrench may be a touch-down instant or a foot
in the air). The states come from `reference.meta["contact_phases"]` (`ContactPhases.describe`,
written when the reference is sampled): a contact is on the ground (1) on the closed time
intervals of the phases that name it, in the air (0) elsewhere; at a switch instant it counts as
on the ground (its wrench is zero there). A single-phase motion has the same columns, all 1, so
controllers read one format. Contacts that carry a wrench but no phase names stay 1.
"""

from __future__ import annotations

import numpy as np

from ..core.errors import UserError

# s: a row this close to a switch instant is at it. Rows are milliseconds apart, and a table's
# time grid may end up to 1e-9 of its duration past the motion's end (post.resample.uniform_grid
# keeps a whole number of periods): at 1e-9 s the Talos kick from standing, T = 1 - 1.03e-9 s,
# had its last row (t = 1.0) in the air on both feet
TOLERANCE = 1e-6


def phases_of(reference) -> dict:
    """The motion's phases as the sidecar names them: every phase (a name, its contacts, start
    and end [s]) and each phased contact's lift-off and touch-down instants [s]; one phase of
    every wrench contact over the whole table when the motion has a single set of supports."""
    given = reference.meta.get("contact_phases")
    if not given:
        t0, t1 = float(reference.t[0]), float(reference.t[-1])
        phases = [{"contacts": list(reference.wrenches), "start": t0, "end": t1}]
        given = {"support": reference.meta.get("support"), "phases": phases, "switches": {}}
    phases = [{"name": _name(k, p["contacts"]), "contacts": list(p["contacts"]),
               "start": float(p["start"]), "end": float(p["end"])} for k, p in enumerate(given["phases"])]
    _check_span(reference, phases)
    return {"support": given.get("support"), "phases": phases,
            "switches": {c: {"lift_off": [float(s) for s in sw.get("lift_off", [])],
                             "touch_down": [float(s) for s in sw.get("touch_down", [])]}
                         for c, sw in (given.get("switches") or {}).items()}}


def _name(k: int, contacts) -> str:
    return f"{k}: " + ("+".join(contacts) if contacts else "flight")


def _check_span(reference, phases) -> None:
    """The phases must cover the table's times: a retimed or shifted reference (post) no longer
    matches the optimized phase times, and a wrong contact state is worse than none."""
    t0, t1 = float(reference.t[0]), float(reference.t[-1])
    start, end = phases[0]["start"], phases[-1]["end"]
    slack = 1e-6 * max(1.0, abs(t1))
    if abs(start - t0) > slack or abs(end - t1) > slack:
        raise UserError(f"the contact phases span {start:.6g}..{end:.6g} s but the table "
                        f"{t0:.6g}..{t1:.6g} s (retimed or shifted after the optimization): "
                        "the contact-state columns cannot be placed", field="contact_phases")


def down_at(phases, t):
    """Which phases' contacts are on the ground at t (s, scalar or array): each contact a bool (or
    bool array) over the closed intervals of the phases that name it, a switch instant on the
    ground for both phases. The one rule the table's columns, post and simulate read."""
    t = np.asarray(t, dtype=float)
    out: dict = {}
    for p in phases:
        inside = (t >= p["start"] - TOLERANCE) & (t <= p["end"] + TOLERANCE)
        for c in p["contacts"]:
            out[c] = out[c] | inside if c in out else inside
    return out


def contact_states(reference) -> dict[str, np.ndarray]:
    """contact -> (N,) 1.0 on the ground, 0.0 in the air, for every wrench contact of the table
    (one no phase names: 1 throughout)."""
    down = down_at(phases_of(reference)["phases"], reference.t)
    n = len(reference.t)
    return {c: down[c].astype(float) if c in down else np.ones(n) for c in reference.wrenches}
