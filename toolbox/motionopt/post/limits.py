"""Dense check of a sampled reference against the robot's limits, from the arrays alone.

No dynamics are evaluated here: the torques (friction included), the velocities and the contact
wrenches are the reference's own, so this check is the same whatever produced the reference
(optimizer, retiming, transition). Every limit is reported as a *ratio*, 1 meaning exactly at the
limit:

==================  ======================================================================
joint_position      |q - c| / h with c, h the centre and half-width of [lower, upper]
joint_speed         |qd| / qd_max
torque              |tau| / u_max (tau includes friction)
voltage             |tau + (u_max / qd_max) qd| / u_max (paper: -u_max <= u + u_max/qd_max qd <= u_max)
friction_cone       sqrt(fx^2 + fy^2) / (mu fz)
cop_x, cop_y        centre of pressure in the contact frame against the sole rectangle
                    [-x_neg, x_pos] x [-y_neg, y_pos]: px / x_pos when px >= 0, else -px / x_neg
unilateral          fz >= 0, reported as the smallest fz [N]
==================  ======================================================================

The contact frame's z axis is the surface normal and z_surf the height of its origin above the
sole, so the centre of pressure is px = -(my + z_surf fx) / fz, py = (mx - z_surf fy) / fz, the
same formula as `numeric.center_of_pressure`. Samples where a contact carries no force at all
(|f| < `unloaded` N) count as "not touching" and are skipped for the cone and the CoP. With
contact phases (reference.meta["contact_phases"]) a contact is checked only on the ground, its
wrench must be zero in the air, and near its switches, where its normal force ramps to zero and
the CoP is undefined, the ratios are taken against a small force (`contact_ratios`).

A limit passes when its worst ratio is <= 1 + tol (default tol 1e-3: the optimizer enforces its
constraints at its own collocation points, a dense sampling may see tiny excursions between them;
the ratio is always reported so one can judge).
"""

from __future__ import annotations

import numpy as np

DEFAULT_TOL = 1e-3


def worst(ratios: np.ndarray, names, t: np.ndarray, tol: float) -> dict:
    """Summary of a (N, m) ratio array: worst value, where, and per-column worst (NaN counts as inf)."""
    r = np.asarray(ratios, dtype=float)
    if r.ndim == 1:
        r = r[:, None]
    r = np.where(np.isnan(r), np.inf, r)
    if r.size == 0:
        return {"ok": True, "worst_ratio": 0.0, "at": None, "time": None, "index": None, "per": {}}
    k, j = np.unravel_index(int(np.argmax(r)), r.shape)
    value = float(r[k, j])
    return {
        "ok": bool(value <= 1.0 + tol),
        "worst_ratio": value,
        "at": str(names[j]),
        "time": float(t[k]),
        "index": int(k),
        "per": {str(n): float(v) for n, v in zip(names, r.max(axis=0))},
    }


def joint_ratios(reference, robot) -> dict[str, np.ndarray]:
    """(N, n) ratio arrays of the joint limits: position, speed, torque, voltage."""
    act = robot.actuators
    centre = 0.5 * (robot.upper + robot.lower)
    half = 0.5 * (robot.upper - robot.lower)
    with np.errstate(divide="ignore", invalid="ignore"):
        position = np.where(half > 0, np.abs(reference.q - centre) / half, np.inf)
    return {
        "joint_position": position,
        "joint_speed": np.abs(reference.qd) / act.qd_max,
        "torque": np.abs(reference.tau) / act.u_max,
        "voltage": np.abs(reference.tau + act.u_max / act.qd_max * reference.qd) / act.u_max,
    }


def local_cop(wrench: np.ndarray, z_surf: float) -> np.ndarray:
    """(N, 2) centre of pressure in the contact frame; NaN where fz <= 0."""
    f, m = wrench[:, :3], wrench[:, 3:]
    fz = f[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        px = np.where(fz > 0, -(m[:, 1] + z_surf * f[:, 0]) / fz, np.nan)
        py = np.where(fz > 0, (m[:, 0] - z_surf * f[:, 1]) / fz, np.nan)
    return np.stack([px, py], axis=1)


def contact_ratios(wrench: np.ndarray, contact, unloaded: float = 1e-6, on_ground=None,
                   light: float = 0.0) -> dict[str, np.ndarray]:
    """(N,) ratio arrays of one contact (0 where unloaded) plus its normal force.

    on_ground: (N,) bool, the contact's state from its phases (None: on the ground throughout);
    it is checked only where it is down. light > 0 [N]: below that normal force the CoP is
    undefined (a phased foot unloading to lift-off or loading after touch-down, fz -> 0), so its
    CoP and friction ratios are taken against `light` instead of fz: the moments and tangential
    force must then be what a foot carrying `light` may have, never a NaN or an infinity; a row on
    the ground with no force at all (a switch instant) is checked that way too, so a moment
    without a force there fails."""
    wrench = np.asarray(wrench, dtype=float)
    f = wrench[:, :3]
    fz = f[:, 2]
    loaded = np.linalg.norm(f, axis=1) >= unloaded
    if light > 0:  # every row on the ground is checked, a zero force too (against `light`)
        loaded = np.ones(len(fz), dtype=bool)
    if on_ground is not None:
        loaded &= np.asarray(on_ground, bool)
    if light > 0:
        cone, rx, ry = _light_ratios(wrench, contact, light)
    else:
        cone, rx, ry = _ratios(wrench, contact)
    return {
        "friction_cone": np.where(loaded, cone, 0.0),
        "cop_x": np.where(loaded, rx, 0.0),
        "cop_y": np.where(loaded, ry, 0.0),
        "fz": fz,
        "loaded": loaded,
        "light": loaded & (fz < light),
    }


def _ratios(wrench, contact):
    """Cone and CoP ratios against fz (inf where fz <= 0)."""
    f, fz, sole = wrench[:, :3], wrench[:, 2], contact.sole
    tangential = np.hypot(f[:, 0], f[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        cone = np.where(fz > 0, tangential / (contact.mu * fz), np.inf)
    cop = local_cop(wrench, sole.z_surf)
    px, py = cop[:, 0], cop[:, 1]
    with np.errstate(invalid="ignore"):
        rx = np.where(px >= 0, px / sole.x_pos, -px / sole.x_neg)
        ry = np.where(py >= 0, py / sole.y_pos, -py / sole.y_neg)
    return cone, np.where(np.isnan(rx), np.inf, rx), np.where(np.isnan(ry), np.inf, ry)


def _light_ratios(wrench, contact, light: float):
    """The ratios of `_ratios` with fz replaced by max(fz, light) (> 0): equal to them where the
    contact carries at least `light`, the moment form of the same rows below."""
    f, m, sole = wrench[:, :3], wrench[:, 3:], contact.sole
    fz = np.maximum(f[:, 2], light)
    z = sole.z_surf
    nx, ny = -(m[:, 1] + z * f[:, 0]), m[:, 0] - z * f[:, 1]  # px fz, py fz
    cone = np.hypot(f[:, 0], f[:, 1]) / (contact.mu * fz)
    rx = np.maximum(nx / sole.x_pos, -nx / sole.x_neg) / fz
    ry = np.maximum(ny / sole.y_pos, -ny / sole.y_neg) / fz
    return cone, rx, ry


def check_contacts(reference, robot, tol: float = DEFAULT_TOL, unloaded: float = 1e-6) -> dict:
    """Contact stability of every wrench of the reference (friction cone, fz >= 0, CoP in the sole).

    With contact phases (`post.phases.ground_states`) a contact is checked only where it is on
    the ground; in the air its wrench must be zero (`air_wrench`, within `unloaded`), and a phased
    contact's CoP below `phases.LIGHT_LOAD` of the weight is handled as `contact_ratios` says."""
    from .phases import LIGHT_LOAD, ground_states

    states = ground_states(reference) or {}
    light = LIGHT_LOAD * robot.total_mass * float(np.linalg.norm(robot.model.gravity.linear))
    out = {}
    t = reference.t
    for name, wrench in reference.wrenches.items():
        contact = robot.contacts[name]
        down = states.get(name)
        phased = down is not None and not down.all()
        r = contact_ratios(wrench, contact, unloaded, on_ground=down if phased else None,
                           light=light if phased else 0.0)
        k = int(np.argmin(r["fz"]))
        entry = {
            "friction_cone": worst(r["friction_cone"], ["mu"], t, tol),
            "cop_x": worst(r["cop_x"], ["x"], t, tol),
            "cop_y": worst(r["cop_y"], ["y"], t, tol),
            "unilateral": {"ok": bool(r["fz"][k] >= -unloaded), "min_fz": float(r["fz"][k]),
                           "time": float(t[k]), "index": k},
            "loaded_fraction": float(np.mean(r["loaded"])),
            "mu": contact.mu,
            "sole": {"x_neg": contact.sole.x_neg, "x_pos": contact.sole.x_pos,
                     "y_neg": contact.sole.y_neg, "y_pos": contact.sole.y_pos},
        }
        for key in ("friction_cone", "cop_x", "cop_y"):
            entry[key].pop("per", None)
        checks = ["friction_cone", "cop_x", "cop_y", "unilateral"]
        if phased:
            entry.update(_phase_entry(wrench, down, r, light, unloaded))
            checks.append("air")
        entry["ok"] = all(entry[k]["ok"] for k in checks)
        out[name] = entry
    return out


def _phase_entry(wrench, down, r, light: float, unloaded: float) -> dict:
    """A phased contact's extra fields: its share of rows on the ground, the largest wrench
    component in the air (must be zero), and how many rows on the ground were below `light`."""
    air = np.abs(np.asarray(wrench, float)[~down])
    worst_air = float(air.max()) if air.size else 0.0
    return {"ground_fraction": float(np.mean(down)),
            "air": {"ok": bool(worst_air <= unloaded), "wrench_max": worst_air},
            "light": {"force": light, "samples": int(np.sum(r["light"]))}}


def check_limits(reference, robot, *, tol: float = DEFAULT_TOL, unloaded: float = 1e-6) -> dict:
    """Dense check of a sampled reference: joint, speed, torque, voltage and contact limits.

    Parameters
    ----------
    reference : Reference
        N samples of n joints; tau includes friction; wrenches in contact frames.
    robot : RobotModel
        Limits: lower/upper, actuators.qd_max, actuators.u_max; contacts' mu and sole.
    tol : float
        Relative tolerance on every ratio (pass when ratio <= 1 + tol).
    unloaded : float
        Force [N] below which a contact counts as not touching at a sample.

    Returns
    -------
    dict
        JSON-safe once passed through `jsonsafe.json_safe`: {"ok", "tol", "samples", "duration",
        "joint_position", "joint_speed", "torque", "voltage", "contacts": {name: {...}}}; each
        joint entry has worst_ratio, at (joint), time, index and per (joint -> worst ratio).
    """
    names = list(reference.joint_names)
    if tuple(names) != tuple(robot.joint_names):
        from ..core.errors import UserError

        raise UserError(f"reference joints do not match robot '{robot.name}' joints")
    t = reference.t
    out = {"tol": tol, "samples": int(len(t)), "duration": reference.duration}
    for key, ratios in joint_ratios(reference, robot).items():
        out[key] = worst(ratios, names, t, tol)
    q = reference.q
    dist = np.minimum(q - robot.lower, robot.upper - q)
    k, j = np.unravel_index(int(np.argmin(dist)), dist.shape)
    out["joint_position"]["min_distance"] = float(dist[k, j])
    out["contacts"] = check_contacts(reference, robot, tol, unloaded)
    out["ok"] = bool(all(out[k]["ok"] for k in ("joint_position", "joint_speed", "torque", "voltage"))
                     and all(c["ok"] for c in out["contacts"].values()))
    return out


def summary(check: dict) -> dict:
    """Compact {limit: worst ratio} of a `check_limits` result (contacts as contact.limit), and
    where: worst_at {limit: {ok, at (joint or contact), time}}."""
    out, where = {}, {}
    for k in ("joint_position", "joint_speed", "torque", "voltage"):
        out[k] = check[k]["worst_ratio"]
        where[k] = {"ok": check[k]["ok"], "at": check[k]["at"], "time": check[k]["time"]}
    for name, c in check.get("contacts", {}).items():
        for key in ("friction_cone", "cop_x", "cop_y"):
            out[f"{name}.{key}"] = c[key]["worst_ratio"]
            where[f"{name}.{key}"] = {"ok": c[key]["ok"], "at": name, "time": c[key]["time"]}
        out[f"{name}.min_fz"] = c["unilateral"]["min_fz"]
        where[f"{name}.min_fz"] = {"ok": c["unilateral"]["ok"], "at": name, "time": c["unilateral"]["time"]}
    return {"ok": check["ok"], "worst": out, "worst_at": where}
