"""Verdict and metrics of one co-simulation, against the reference it played.

* stays up / falls: the base height more than `fall_height` below the reference's, or its z axis
  tilted more than `fall_tilt` from the reference's, is a fall (first time recorded);
* joint tracking error q_ref - q over the motion (max with joint and time, RMS, per joint), and
  its largest value while settling and holding; the servo's error q_cmd - q apart, and the
  largest offset q_cmd - q_ref a stabilizer commanded;
* task errors: frames of the study's body targets (body_position, body_orientation,
  body_velocity constraints and solved-posture targets) at their instants, plant vs reference;
* supports: slip (horizontal drift of the sole frame), rotation about the normal, lift (rise of
  the sole frame), loss of contact while the reference loads it, and the CoP distance to the sole
  edge from the plant's contact forces (with the reference's own for comparison);
* unplanned contacts: a sole the reference holds above the ground (> `clearance`) pressing on
  it (a swinging foot through the floor), and ground contacts of other bodies;
* saturation: fraction of the motion's control instants each joint spent on its torque box or
  voltage line (settle and hold excluded).

`passed` is stays up, and within the study's tolerances for tracking, slip, lift and unplanned
contacts; `failures` says which one failed, in words.
"""

from __future__ import annotations

import numpy as np

from .soles import edge_margin, sole_clearance, sole_cop  # noqa: F401 (dashboard, tests)

TOLERANCE_DEFAULTS = {"fall_height": 0.1, "fall_tilt": 0.5, "tracking": 0.1, "slip": 0.01,
                      "lift": 0.005, "contact_force": 0.05, "clearance": 0.005}


def _zaxis(pose: np.ndarray) -> np.ndarray:
    """(N, 3) world z axis of base poses (N, 7) (x, y, z, qx, qy, qz, qw)."""
    x, y, z, w = pose[:, 3], pose[:, 4], pose[:, 5], pose[:, 6]
    return np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


class FallMonitor:
    """Stop callback of the master: compares the plant base with the reference base."""

    def __init__(self, reference, fall_height: float, fall_tilt: float):
        self.t = reference.t
        self._grid = list(map(float, reference.t))
        # rows: base height, base z axis (x, y, z), interpolated linearly, held outside the motion
        self._table = np.column_stack([reference.base_pose[:, 2], _zaxis(reference.base_pose)])
        self.fall_height, self.fall_tilt = float(fall_height), float(fall_tilt)

    def reference_at(self, t: float):
        from .sources import linear_row

        row = linear_row(self._grid, self._table, t)
        a = row[1:]
        return float(row[0]), a / np.sqrt(a @ a)

    def deviation(self, t: float, pose: np.ndarray) -> tuple[float, float]:
        """(height drop below the reference [m], tilt from the reference's base z axis [rad])."""
        z, axis = self.reference_at(t)
        mine = _zaxis(pose[None, :])[0]
        return z - float(pose[2]), float(np.arccos(np.clip(axis @ mine, -1.0, 1.0)))

    def deviations(self, t: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """(N, 2) height drops and tilts of base poses (N, 7) at times t (N,), vectorised."""
        row = np.column_stack([np.interp(t, self.t, self._table[:, i]) for i in range(4)])
        axis = row[:, 1:] / np.linalg.norm(row[:, 1:], axis=1, keepdims=True)
        tilt = np.arccos(np.clip(np.sum(axis * _zaxis(poses), axis=1), -1.0, 1.0))
        return np.column_stack([row[:, 0] - poses[:, 2], tilt])

    def __call__(self, sample, setpoint=None) -> str | None:
        drop, tilt = self.deviation(sample.t, sample.base_pose)
        if drop > self.fall_height:
            return f"base {drop:.3f} m below the reference at t = {sample.t:.3f} s"
        if tilt > self.fall_tilt:
            return f"base tilted {tilt:.3f} rad from the reference at t = {sample.t:.3f} s"
        return None


def evaluate(trace, reference, robot, *, tolerances: dict, targets=(), supports=(), t_end: float,
             weight: float, schedule=None) -> dict:
    """simulate.json's metrics of one run (see the module docstring). schedule: the contact
    phases (`simulate.phases.Schedule`, None for one set of supports): a phased contact's support
    metrics cover its stance, its unplanned contacts its swing, and `phases` is added."""
    tol = {**TOLERANCE_DEFAULTS, **(tolerances or {})}
    t = trace.t
    q, q_ref = trace.stack("q"), trace.reference("q")
    names = list(robot.joint_names)
    monitor = FallMonitor(reference, tol["fall_height"], tol["fall_tilt"])
    dev = monitor.deviations(t, trace.stack("base_pose"))
    fall = None
    for k in range(len(t)):
        if dev[k, 0] > tol["fall_height"] or dev[k, 1] > tol["fall_tilt"]:
            fall = {"time": float(t[k]), "reason": trace.stopped or monitor(trace.samples[k])}
            break
    out = {
        "verdict": "falls" if fall else "stays up",
        "fall": fall,
        "base": {"height_drop_max": float(dev[:, 0].max()), "tilt_max": float(dev[:, 1].max())},
        "simulated_until": float(t[-1]),
        "tracking": _tracking(t, q_ref - q, names, float(reference.t[0]), t_end),
        "servo": _servo(t, np.array([c.q for c in trace.commands]), q, q_ref, names,
                        float(reference.t[0]), t_end),
        "tasks": _tasks(trace, reference, robot, targets, monitor),
        "supports": {},
        "unplanned_contacts": {},
        "saturation": _saturation(trace, names, float(reference.t[0]), t_end),
        "energy": _energy(trace, robot, t_end),
    }
    threshold = tol["contact_force"] * weight
    _contacts(out, trace, reference, robot, supports, threshold, tol["clearance"], schedule)
    if schedule is not None:
        from .phase_metrics import phase_metrics

        out["phases"] = phase_metrics(trace, reference, robot, schedule, threshold, fall)
    other = np.array([s.other_force for s in trace.samples])
    if np.any(other > threshold):
        first = int(np.argmax(other > threshold))
        out["unplanned_contacts"]["other_bodies"] = {"time": float(t[first]),
                                                     "force_max": float(other.max())}
    failures = []
    if fall:
        failures.append(f"falls: {fall['reason']}")
    if out["tracking"]["max"] > tol["tracking"]:
        tr = out["tracking"]
        failures.append(f"tracking error {tr['max']:.3g} > {tol['tracking']:g} "
                        f"({tr['joint']} at t = {tr['time']:.3f} s)")
    elif out["tracking"]["outside_motion_max"] > tol["tracking"]:
        failures.append(f"tracking error {out['tracking']['outside_motion_max']:.3g} > "
                        f"{tol['tracking']:g} while settling or holding")
    for c, hit in out["unplanned_contacts"].items():
        if "time" in hit:
            failures.append(f"unplanned ground contact of {c} at t = {hit['time']:.3f} s "
                            f"(up to {hit['force_max']:.0f} N)")
        if "reference_through_floor" in hit:
            deep = hit["reference_through_floor"]
            failures.append(f"the reference puts {c} {1e3 * deep['depth']:.1f} mm through the floor "
                            f"at t = {deep['time']:.3f} s")
    for c, sup in out["supports"].items():
        if sup["slip"] > tol["slip"]:
            failures.append(f"{c} slips {sup['slip']:.3g} m > {tol['slip']:g}")
        if sup["lift"] > tol["lift"]:
            failures.append(f"{c} lifts {sup['lift']:.3g} m > {tol['lift']:g}")
    out["passed"] = not failures
    out["failures"] = failures
    out["tolerances"] = tol
    return out


def _contacts(out, trace, reference, robot, supports, threshold, clearance, schedule) -> None:
    """out["supports"] and out["unplanned_contacts"] of the soles: a support over the whole run, a
    contact the phases name on the rows where they have it down (support metrics) and up
    (unplanned contacts), any other sole as unplanned contacts."""
    t = trace.t
    for c in robot.contacts:
        w = np.array([s.wrenches[c] for s in trace.samples])
        T = np.array([s.sole_poses[c] for s in trace.samples])
        down = np.zeros(len(t), dtype=bool)
        if schedule is not None and c in schedule.contacts:
            down = schedule.down_mask(c, t)
        elif c in supports:
            down[:] = True
        if down.any():
            out["supports"][c] = _support(c, t[down], w[down], T[down], reference, robot.contacts[c], threshold)
        if not down.all():
            hit = _unplanned(c, t[~down], w[~down, 2], reference, robot, threshold, clearance)
            if hit:
                out["unplanned_contacts"][c] = hit


def _tracking(t, err, names, t0: float, t_end: float) -> dict:
    """q_ref - q over the motion (t0 <= t <= t_end; the whole run if the plant fell before t0),
    and the largest error outside it (settle, hold)."""
    inside = (t >= t0 - 1e-9) & (t <= t_end + 1e-9)
    if not inside.any():
        inside = np.ones(len(t), dtype=bool)
    a_all = np.abs(err)
    a, e, tt = a_all[inside], err[inside], t[inside]
    k, j = np.unravel_index(int(np.argmax(a)), a.shape)
    return {"max": float(a[k, j]), "joint": names[j], "time": float(tt[k]),
            "rms": float(np.sqrt(np.mean(e ** 2))),
            "outside_motion_max": float(a_all[~inside].max()) if (~inside).any() else 0.0,
            "per_joint": {n: {"max": float(a[:, i].max()), "rms": float(np.sqrt(np.mean(e[:, i] ** 2)))}
                          for i, n in enumerate(names)}}


def _servo(t, q_cmd, q, q_ref, names, t0: float, t_end: float) -> dict:
    """The servo's own error q_cmd - q over the motion, beside the tracking error q_ref - q: they
    differ by what a stabilizer adds to the setpoints (`offset_max`: the largest |q_cmd - q_ref|;
    with a control delay q_cmd is the applied, late command, so it also holds the delay's lag)."""
    inside = (t >= t0 - 1e-9) & (t <= t_end + 1e-9)
    if not inside.any():
        inside = np.ones(len(t), dtype=bool)
    err = (q_cmd - q)[inside]
    a = np.abs(err)
    k, j = np.unravel_index(int(np.argmax(a)), a.shape)
    return {"max": float(a[k, j]), "joint": names[j], "time": float(t[inside][k]),
            "rms": float(np.sqrt(np.mean(err ** 2))),
            "offset_max": float(np.abs(q_cmd - q_ref)[inside].max())}


def _saturation(trace, names, t0: float, t_end: float) -> dict:
    """Fractions of the motion's control instants (t0 <= t <= t_end) spent saturated."""
    t = trace.t
    codes = trace.stack("saturation")[(t >= t0 - 1e-9) & (t <= t_end + 1e-9)]
    if not len(codes):
        return {"fraction_any": 0.0, "joints": {}}
    out = {}
    for i, n in enumerate(names):
        torque = float(np.mean(codes[:, i] == 1))
        voltage = float(np.mean(codes[:, i] == 2))
        if torque or voltage:
            out[n] = {"fraction": torque + voltage, "torque": torque, "voltage": voltage,
                      "limit": "voltage" if voltage >= torque else "torque"}
    return {"fraction_any": float(np.mean(np.any(codes > 0, axis=1))), "joints": out}


def _energy(trace, robot, t_end) -> dict:
    """Electrical energy of the plant's motors (eq. 5: Joule losses + mechanical work u qd) over
    the motion (t <= t_end) and over the whole run, trapezoid rule."""
    t = trace.t
    u, qd = trace.stack("u"), trace.stack("qd")
    act = robot.actuators
    p = np.sum(np.asarray(act.R) * u ** 2 / np.asarray(act.K_em) ** 2 + u * qd, axis=1)
    inside = t <= t_end + 1e-9
    return {"motion": float(np.trapezoid(p[inside], t[inside])) if inside.sum() > 1 else 0.0,
            "total": float(np.trapezoid(p, t)) if len(t) > 1 else 0.0}


def _support(c, t, w, T, reference, contact, threshold) -> dict:
    p0, R0 = T[0, :3, 3], T[0, :3, :3]
    drift = T[:, :2, 3] - p0[:2]
    rel = np.einsum("ji,kjl->kil", R0, T[:, :3, :3])  # R0^T R_t
    yaw = np.abs(np.arctan2(rel[:, 1, 0], rel[:, 0, 0]))
    tilt = np.arccos(np.clip(T[:, 2, 2], -1, 1))
    margins = [(edge_margin(contact, cop), k) for k in range(len(t))
               if w[k, 2] > threshold and (cop := sole_cop(contact, w[k])) is not None]
    ref_w = reference.wrenches.get(c)
    ref_margin = None
    lost = 0.0
    if ref_w is not None:
        rm = [edge_margin(contact, cop) for wk in ref_w if (cop := sole_cop(contact, wk)) is not None]
        ref_margin = float(min(rm)) if rm else None
        fz_ref = np.interp(t, reference.t, ref_w[:, 2])
        loaded = fz_ref > 2 * threshold
        dt = np.diff(t, append=t[-1])
        lost = float(np.sum(dt[loaded & (w[:, 2] < threshold)]))
    out = {"slip": float(np.linalg.norm(drift, axis=1).max()), "rotation": float(yaw.max()),
           "lift": float(max(0.0, (T[:, 2, 3] - p0[2]).max())), "tilt": float(tilt.max()),
           "contact_lost_seconds": lost, "fz_min": float(w[:, 2].min()), "fz_max": float(w[:, 2].max()),
           "cop_margin_min": None, "cop_margin_time": None, "cop_margin_reference": ref_margin}
    if margins:
        m, k = min(margins)
        out["cop_margin_min"], out["cop_margin_time"] = float(m), float(t[k])
    return out


def _unplanned(c, t, fz, reference, robot, threshold, clearance) -> dict | None:
    """Ground force on a sole the reference does not load, while the reference holds it clear of
    the ground (lowest corner above `clearance`) or through it (below -clearance); a sole the
    reference rests on the ground (start and end of a kick) may touch."""
    low_ref = sole_clearance(reference, robot, robot.contacts[c])
    low = np.interp(t, reference.t, low_ref)
    bad = (np.abs(low) > clearance) & (fz > threshold)
    entry = {}
    if low_ref.min() < -clearance:
        k = int(np.argmin(low_ref))
        entry["reference_through_floor"] = {"depth": float(-low_ref[k]), "time": float(reference.t[k])}
    if not bad.any():
        return entry or None
    first = int(np.argmax(bad))
    dt = np.diff(t, append=t[-1])
    return {"time": float(t[first]), "force_max": float(fz[bad].max()), "seconds": float(dt[bad].sum()),
            "reference_clearance_at_first": float(low[first]), **entry}


def _tasks(trace, reference, robot, targets, monitor) -> list:
    """Frames of the targets at their instants: plant against reference (nearest control instant)."""
    import pinocchio as pin

    if not targets:
        return []
    t = trace.t
    model, data_r, data_p = robot.model, robot.new_data(), robot.new_data()
    out = []
    for target in targets:
        time = float(target["time"])
        if time > t[-1] + 1e-9:
            out.append({**target, "reached": False})
            continue
        k = int(np.argmin(np.abs(t - time)))
        sample, sp = trace.samples[k], trace.setpoints[k]
        base_ref = np.array([np.interp(t[k], reference.t, reference.base_pose[:, i]) for i in range(7)])
        base_ref[3:] /= np.linalg.norm(base_ref[3:])
        q_ref = robot.configuration(sp.q, base_ref)
        q_sim = robot.configuration(sample.q, sample.base_pose)
        fid = robot.frame_id(target["frame"])
        pin.framesForwardKinematics(model, data_r, q_ref)
        pin.framesForwardKinematics(model, data_p, q_sim)
        A, B = data_r.oMf[fid], data_p.oMf[fid]
        axes = ["xyz".index(a) for a in target.get("axes", "xyz")]
        entry = {**target, "sample_time": float(t[k]),
                 "position_error": float(np.linalg.norm((B.translation - A.translation)[axes])),
                 "orientation_error": float(np.linalg.norm(pin.log3(A.rotation.T @ B.rotation)))}
        if target.get("type") == "body_velocity":
            v_ref = _frame_velocity(robot, q_ref, sp.qd, reference, t[k], fid, base=True)
            v_sim = _frame_velocity(robot, q_sim, sample.qd, None, t[k], fid, twist=sample.base_twist)
            d = np.asarray(target["direction"], float)
            d = d / np.linalg.norm(d)
            entry["velocity_reference"] = float(d @ v_ref)
            entry["velocity"] = float(d @ v_sim)
        out.append(entry)
    return out


def _frame_velocity(robot, q, qd_joints, reference, t, fid, base=False, twist=None):
    import pinocchio as pin

    model, data = robot.model, robot.new_data()
    v = np.zeros(model.nv)
    v[robot.v_index] = qd_joints
    if robot.floating_base:
        if twist is not None:
            v[:6] = twist
        elif reference is not None:
            v[:6] = [np.interp(t, reference.t, reference.base_twist[:, i]) for i in range(6)]
    pin.forwardKinematics(model, data, q, v)
    pin.updateFramePlacements(model, data)
    return np.array(pin.getFrameVelocity(model, data, fid, pin.LOCAL_WORLD_ALIGNED).linear)
