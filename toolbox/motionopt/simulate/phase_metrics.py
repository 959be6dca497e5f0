"""The simulation's figures of a contact sequence, phase by phase (`simulate.phases.Schedule`).

Per phase of the reference's clock (settle and hold stay in the whole-run metrics):

* `stays_up`: the plant did not fall before the phase ended;
* `tracking`: q_ref - q in the phase (max, joint, time, RMS);
* `ground`: each contact the phase has on the ground: slip (horizontal drift of its sole frame
  from where the plant had it when its stance began), lift (rise), its smallest and largest
  normal force, and the smallest CoP distance to the sole edge while it carries more than the
  loaded threshold (`soles.edge_margin`);
* `air`: each contact the phase has in the air: the lowest corner of its sole above the floor on
  the plant and in the reference, and the largest ground force it met;
* `touch_down` (a contact landing at the phase's start): the plant sole's speed at the instant,
  when the plant's foot took the loaded threshold for good (`delay` < 0: before the instant, the
  foot met the floor early), and its largest normal force in the `LANDING_WINDOW` after it
  against the reference's.
"""

from __future__ import annotations

import numpy as np

from .phases import EPS, LANDING_WINDOW


def phase_metrics(trace, reference, robot, schedule, threshold: float, fall) -> list[dict]:
    """[one entry per phase] (module docstring). threshold: the loaded normal force [N]; fall:
    metrics' fall entry or None."""
    from .soles import sole_clearance

    t = trace.t
    q_err = trace.reference("q") - trace.stack("q")
    wrench = {c: np.array([s.wrenches[c] for s in trace.samples]) for c in schedule.contacts}
    poses = {c: np.array([s.sole_poses[c] for s in trace.samples]) for c in schedule.contacts}
    ref_low = {c: np.interp(t, reference.t, sole_clearance(reference, robot, robot.contacts[c]))
               for c in schedule.contacts}
    out = []
    for k, p in enumerate(schedule.phases):
        rows = (t >= p["start"] - EPS) & (t <= p["end"] + EPS)
        entry = {"name": p["name"], "start": p["start"], "end": p["end"], "contacts": list(p["contacts"]),
                 "stays_up": fall is None or fall["time"] > p["end"],
                 "tracking": _tracking(t, q_err, rows, robot.joint_names), "ground": {}, "air": {}}
        if not rows.any():
            out.append(entry)  # the plant fell before this phase
            continue
        for c in schedule.contacts:
            down = schedule.down_mask(c, t)
            if c in p["contacts"]:
                start = _stance_start(down, int(np.argmax(rows)))
                entry["ground"][c] = _ground(robot.contacts[c], t, wrench[c], poses[c], rows, start, threshold)
                if k > 0 and c not in schedule.phases[k - 1]["contacts"]:
                    entry["touch_down"] = {c: _touch_down(t, wrench[c], poses[c], reference, c, p["start"],
                                                          threshold)}
            else:
                entry["air"][c] = _air(robot.contacts[c], wrench[c], poses[c], ref_low[c], rows & ~down)
        out.append(entry)
    return out


def _tracking(t, err, rows, names) -> dict | None:
    if not rows.any():
        return None
    a = np.abs(err[rows])
    k, j = np.unravel_index(int(np.argmax(a)), a.shape)
    return {"max": float(a[k, j]), "joint": names[j], "time": float(t[rows][k]),
            "rms": float(np.sqrt(np.mean(err[rows] ** 2)))}


def _stance_start(down, k: int) -> int:
    """The first trace row of the stance row k belongs to (settling included)."""
    while k > 0 and down[k - 1]:
        k -= 1
    return k


def _ground(contact, t, w, T, rows, start: int, threshold: float) -> dict:
    from .soles import edge_margin, sole_cop

    p0 = T[start, :3, 3]
    drift = np.linalg.norm(T[rows, :2, 3] - p0[:2], axis=1)
    fz = w[rows, 2]
    margins = [(edge_margin(contact, cop), float(tk)) for wk, tk in zip(w[rows], t[rows])
               if wk[2] > threshold and (cop := sole_cop(contact, wk)) is not None]
    m = min(margins) if margins else (None, None)
    return {"slip": float(drift.max()), "lift": float(max(0.0, (T[rows, 2, 3] - p0[2]).max())),
            "fz_min": float(fz.min()), "fz_max": float(fz.max()),
            "cop_margin_min": m[0], "cop_margin_time": m[1]}


def _air(contact, w, T, ref_low, rows) -> dict:
    """The sole's lowest corner on the plant and in the reference where the contact is in the air."""
    if not rows.any():
        return {"clearance_min": None, "reference_clearance_min": None, "force_max": 0.0}
    corners = np.asarray(contact.sole.corners(), float)
    low = np.min(np.einsum("kj,nj->kn", T[rows, 2, :3], corners), axis=1) + T[rows, 2, 3]
    return {"clearance_min": float(low.min()), "reference_clearance_min": float(ref_low[rows].min()),
            "force_max": float(max(0.0, w[rows, 2].max()))}


def _touch_down(t, w, T, reference, c, at: float, threshold: float) -> dict:
    """The plant sole's speed at the reference's touch-down instant (central difference of its
    positions), when the plant's foot took `threshold` for good (the start of the loaded stretch
    that holds the instant, or the first loaded row after it), and its largest normal force in
    the landing window, beside the reference's."""
    k = int(np.argmin(np.abs(t - at)))
    lo, hi = max(0, k - 1), min(len(t) - 1, k + 1)
    speed = float(np.linalg.norm(T[hi, :3, 3] - T[lo, :3, 3]) / max(t[hi] - t[lo], EPS))
    on = w[:, 2] > threshold
    if on[k]:
        first = k
        while first > 0 and on[first - 1]:
            first -= 1
        loaded = np.array([first])
    else:
        loaded = k + np.flatnonzero(on[k:] & (t[k:] <= at + LANDING_WINDOW))
    window = (t >= at - EPS) & (t <= at + LANDING_WINDOW)
    ref_rows = (reference.t >= at - EPS) & (reference.t <= at + LANDING_WINDOW)
    ref_w = reference.wrenches.get(c)
    return {"time": at, "sole_speed": speed,
            "loaded_at": float(t[loaded[0]]) if loaded.size else None,
            "delay": float(t[loaded[0]] - at) if loaded.size else None,
            "fz_max": float(w[window, 2].max()) if window.any() else None,
            "reference_fz_max": float(ref_w[ref_rows, 2].max()) if ref_w is not None and ref_rows.any() else None}


def phases_summary(phases: list[dict]) -> list[dict]:
    """The few figures per phase summary.json and the robustness lines carry: stays up, tracking
    max, the lowest sole corner of each foot in the air, each landing foot's speed and delay."""
    out = []
    for p in phases:
        entry = {"name": p["name"], "stays_up": p["stays_up"],
                 "tracking_max": (p["tracking"] or {}).get("max")}
        if p["air"]:
            entry["clearance_min"] = {c: a["clearance_min"] for c, a in p["air"].items()}
        if p.get("touch_down"):
            entry["touch_down"] = {c: {"sole_speed": d["sole_speed"], "delay": d["delay"]}
                                   for c, d in p["touch_down"].items()}
        if p["ground"]:
            entry["slip_max"] = max(g["slip"] for g in p["ground"].values())
        out.append(entry)
    return out
