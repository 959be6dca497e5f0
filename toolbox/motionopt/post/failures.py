"""Why a post report's `ok` is false: one flat entry per failing check, and the advisory list.

`collect_failures(report)` reads only the report (post.json content), so it can be recomputed
from a written file; every false verdict gets at least one entry. `collect_advisory(report)`
lists the checks against derived limits, reported and not judged.
"""

from __future__ import annotations

JOINT_LIMITS = ("joint_position", "joint_speed", "torque", "voltage")
CONTACT_LIMITS = ("friction_cone", "cop_x", "cop_y")


def _entry(verdict, where, quantity, *, joint=None, contact=None, ratio=None, time=None, note=None):
    return {"verdict": verdict, "where": where, "quantity": quantity, "joint": joint, "contact": contact,
            "worst_ratio": ratio, "time": time, "note": note}


def _limits_failures(verdict, where, check) -> list:
    """Entries of a full `check_limits` result."""
    out = []
    for key in JOINT_LIMITS:
        e = check[key]
        if not e["ok"]:
            out.append(_entry(verdict, f"{where}.{key}", key, joint=e["at"], ratio=e["worst_ratio"],
                              time=e["time"]))
    for name, c in check.get("contacts", {}).items():
        for key in CONTACT_LIMITS:
            e = c[key]
            if not e["ok"]:
                out.append(_entry(verdict, f"{where}.contacts.{name}.{key}", key, contact=name,
                                  ratio=e["worst_ratio"], time=e["time"]))
        u = c["unilateral"]
        if not u["ok"]:
            out.append(_entry(verdict, f"{where}.contacts.{name}.unilateral", "unilateral", contact=name,
                              time=u["time"], note=f"min fz {u['min_fz']:.4g} N (pulls)"))
        if not c.get("air", {"ok": True})["ok"]:
            out.append(_entry(verdict, f"{where}.contacts.{name}.air", "air wrench", contact=name,
                              note=f"{c['air']['wrench_max']:.4g} N (N m) while in the air"))
    return out


def _phase_failures(phases: dict) -> list:
    """One entry per failing figure of post.json `phases` (post.phases)."""
    out, tol = [], phases.get("tolerances", {})
    for k, p in enumerate(phases.get("phases", [])):
        where = f"phases.phases[{k}]"
        for c, a in p["air"].items():
            if a["swing_wrench"] > tol.get("air_wrench", 0.0):
                out.append(_entry("phases", where, "air wrench", contact=c, time=p["start"],
                                  note=f"{a['swing_wrench']:.4g} N in the air in phase {p['name']}"))
            if a["min_swing_clearance"] is not None and a["min_swing_clearance"] < -1e-4:
                out.append(_entry("phases", where, "swing clearance", contact=c, time=p["start"],
                                  note=f"sole {-1e3 * a['min_swing_clearance']:.2f} mm below the floor"))
        for c, g in p["ground"].items():
            if g["drift"] > tol.get("drift", float("inf")):
                out.append(_entry("phases", where, "drift", contact=c, time=p["start"],
                                  note=f"{1e3 * g['drift']:.2f} mm from where its stance began"))
            if (g.get("touch_down_speed") or 0.0) > tol.get("touch_down_speed", float("inf")):
                out.append(_entry("phases", where, "touch-down speed", contact=c, time=p["start"],
                                  note=f"{g['touch_down_speed']:.3g} m/s"))
    return out


def _summary_failures(verdict, where, summ) -> list:
    """Entries of a `limits.summary` (worst + worst_at)."""
    out = []
    for key, at in (summ.get("worst_at") or {}).items():
        if at["ok"]:
            continue
        value = summ["worst"][key]
        if "." in key:
            contact, quantity = key.rsplit(".", 1)
            if quantity == "min_fz":
                out.append(_entry(verdict, f"{where}.{key}", "unilateral", contact=contact, time=at["time"],
                                  note=f"min fz {value:.4g} N (pulls)"))
            else:
                out.append(_entry(verdict, f"{where}.{key}", quantity, contact=contact, ratio=value,
                                  time=at["time"]))
        else:
            out.append(_entry(verdict, f"{where}.{key}", key, joint=at["at"], ratio=value, time=at["time"]))
    return out


def _kinematic_failures(verdict, where, check) -> list:
    """Entries of a `check_jerk` / transition check (velocity, acceleration, jerk, joint range)."""
    if check.get("status") == "too few samples":
        return [_entry(verdict, where, "samples", note=f"too few samples ({check.get('samples')})")]
    out = []
    for key in ("velocity", "acceleration", "jerk", "joint_position"):
        e = check.get(key)
        if isinstance(e, dict) and not e.get("ok", True):
            out.append(_entry(verdict, f"{where}.{key}", key, joint=e["at"], ratio=e["worst_ratio"],
                              time=e["time"]))
    return out


def _share_failures(verdict, where, entry) -> list:
    """The entry for samples where no contact-feasible wrench share exists (retime, transitions)."""
    dist = entry.get("no_feasible_distribution") or {}
    if not dist.get("infeasible_samples"):
        return []
    times = dist.get("infeasible_times") or [None]
    return [_entry(verdict, f"{where}.no_feasible_distribution", "no feasible wrench share", time=times[0],
                   note=f"{dist['infeasible_samples']} samples where no contact-feasible share exists "
                        "(first time given)")]


def _grasp_failures(verdict, where, closure) -> list:
    """The entry for a transition whose hand cannot stay on the carried object."""
    if not closure or closure.get("held", True):
        return []
    return [_entry(verdict, where, "grasp closure", time=closure.get("lost_at_time"),
                   note="a second hand cannot stay on the object from here (placement error "
                        f"{closure.get('lost_error') or float('nan'):.2g}): the transition would drop it")]


def _toppra_failures(tp) -> list:
    out = []
    for name, fam in tp.get("families", {}).items():
        if not fam["ok"]:
            out.append(_entry("toppra", f"toppra.families.{name}", f"{name} family", joint=fam.get("joint"),
                              ratio=fam["worst_ratio"], time=fam["time"],
                              note=f"optimized path velocity over the largest one of this family alone "
                                   f"({fam['bound']} bound); joint: the most loaded there"))
    for key in ("feasible", "controllable"):
        e = tp.get(key, {})
        if not e.get("ok", True):
            out.append(_entry("toppra", f"toppra.{key}", f"{key} set", ratio=e["worst_ratio"], time=e["time"],
                              note=f"all families together ({e['bound']} bound, "
                                   f"{e['outside_gridpoints']} gridpoints outside)"))
    return out


def _retime_failures(verdict, i, r) -> list:
    """Entries of the i-th retimed reference (limits, jerk, wrench share)."""
    return (_limits_failures(verdict, f"retime[{i}].limits", r["limits"])
            + _kinematic_failures(verdict, f"retime[{i}].jerk", r["jerk"])
            + _share_failures(verdict, f"retime[{i}]", r))


def _transition_failures(verdict, key, tr) -> list:
    """Entries of one transition (`key`: to_start or from_end): no transition, or its checks."""
    where = f"transitions.{key}"
    if tr.get("status") != "ok":
        return [_entry(verdict, f"{where}.status", "status",
                       note=f"{tr.get('status')}: {tr.get('message') or 'no transition'}")]
    return (_kinematic_failures(verdict, f"{where}.check", tr.get("check", {}))
            + _summary_failures(verdict, f"{where}.physics", tr.get("physics", {}))
            + _share_failures(verdict, f"{where}.physics", tr.get("physics", {}))
            + _grasp_failures(verdict, f"{where}.grasp_closure", tr.get("grasp_closure")))


def collect_failures(report: dict) -> list:
    """Flat list, one entry per failing check: {verdict, where (path in the report), quantity,
    joint, contact, worst_ratio, time, note}. Every false verdict has at least one entry."""
    out = []
    retimed = {f"retime_{r['requested_factor']:g}": r for r in report.get("retime", [])}
    transitions = report.get("transitions", {})
    for verdict, ok in report.get("verdict", {}).items():
        if ok:
            continue
        found = []
        if verdict == "limits":
            found = _limits_failures(verdict, "limits", report["limits"])
        elif verdict == "toppra":
            found = _toppra_failures(report["toppra"])
        elif verdict == "jerk":
            found = _kinematic_failures(verdict, "jerk", report["jerk"])
        elif verdict in retimed:
            r = retimed[verdict]
            found = _retime_failures(verdict, report["retime"].index(r), r)
        elif verdict.startswith("transition_"):
            key = verdict[len("transition_"):]
            found = _transition_failures(verdict, key, transitions.get(key, {}))
        elif verdict == "sequence_jerk":
            found = _kinematic_failures(verdict, "transitions.sequence_jerk", transitions["sequence_jerk"])
        elif verdict == "geometry":
            found = _geometry_failures(report["geometry"])
        elif verdict == "phases":
            found = _phase_failures(report["phases"])
        if not found:
            found = [_entry(verdict, verdict, "verdict", note="false, no failing entry identified")]
        out.extend(found)
    return out


def _geometry_failures(geo: dict) -> list:
    out = []
    d = geo.get("self_distance")
    if d and d["min_self_distance"] < 0:
        out.append(_entry("geometry", "geometry.self_distance", "self_distance", time=d["time"],
                          note=f"{d['pair']} penetrate by {-d['min_self_distance'] * 1000:.1f} mm"))
    c = geo.get("ground_clearance")
    if c and c["min_ground_clearance"] < -c.get("tolerance", 0.0):
        out.append(_entry("geometry", "geometry.ground_clearance", "ground_clearance", contact=c["contact"],
                          time=c["time"], note=f"the {c['corner']} corner of {c['contact']} is "
                          f"{-c['min_ground_clearance'] * 1000:.1f} mm below the ground"))
    return out


def collect_advisory(report: dict) -> list:
    """Flat list of the advisory checks (derived limits, not judged): {check, where, quantity,
    joint, worst_ratio, time, within, source}."""
    out = []

    def add(check, where, quantity, e, source):
        out.append({"check": check, "where": where, "quantity": quantity, "joint": e.get("at", e.get("joint")),
                    "worst_ratio": e["worst_ratio"], "time": e["time"], "within": e["within"],
                    "source": source})

    for name, entry in (report.get("toppra", {}).get("advisory") or {}).items():
        add("toppra", f"toppra.advisory.{name}.reference", f"{name} (samples)", entry["reference"],
            entry["source"])
        add("toppra", f"toppra.advisory.{name}.family", f"{name} family (toppra set)", entry["family"],
            entry["source"])
    sources = report.get("jerk", {}).get("limit_sources", {})
    checks = [("jerk", "jerk", report.get("jerk", {}))]
    checks += [(f"retime_{r['requested_factor']:g}", f"retime[{i}].jerk", r["jerk"])
               for i, r in enumerate(report.get("retime", []))]
    seq = report.get("transitions", {}).get("sequence_jerk")
    if seq:
        checks.append(("sequence_jerk", "transitions.sequence_jerk", seq))
    for check, where, jk in checks:
        for key, e in (jk.get("advisory") or {}).items():
            add(check, f"{where}.advisory.{key}", key, e, sources.get(key, {}).get("source"))
    return out
