"""What a motion's geometry really is, on a fine time grid: the truth the optimizer's
constraints approximate. Reported in summary.json and post.json.

- self distance: coal's signed distance between the hulls of every candidate pair's collision
  shapes (not adjacent, not disabled by the SRDF, not touching at rest); the minimum, its pair
  and time;
- ground clearance: the height of every sole corner of the contacts that swing (robot contacts
  that are not contacts of the motion), strictly between the first and last instants they are
  placed; the minimum, its contact, corner and time.
"""

from __future__ import annotations

import numpy as np

from .collision_model import collision_model
from .distance import trajectory_self_distance

RATE = 1000.0  # Hz: the check's grid (t_k = k / RATE, and T)


def time_grid(T: float, rate: float = RATE) -> np.ndarray:
    """t_k = k / rate up to T, plus T itself."""
    n = int(np.floor(T * rate + 1e-9))
    t = np.arange(n + 1) / rate
    return t if abs(t[-1] - T) < 1e-12 else np.append(t, T)


def configurations(robot, setup, q_joints: np.ndarray) -> np.ndarray:
    """(N, nq) full configurations of joint trajectories (N, n): base from the support."""
    from .trajectory import support_configuration

    return np.array([support_configuration(robot, setup, q) for q in q_joints])


def self_distance_report(robot, Q: np.ndarray, t: np.ndarray) -> dict | None:
    """min_self_distance [m] with pair and time over full configurations Q at times t (None for
    robots without collision shapes)."""
    cm = collision_model(robot)
    if cm is None or not cm.pairs:
        return None
    out = trajectory_self_distance(cm, robot, Q, t).as_dict()
    out["pairs_checked"] = len(cm.pairs)
    out["excluded_pairs"] = {k: len(v) for k, v in cm.excluded.items()}
    out["touching_at_rest"] = [f"{a}|{b}" for a, b in cm.excluded["touching at rest"]]
    return out


def ground_clearance_report(robot, Q: np.ndarray, t: np.ndarray, swinging: dict) -> dict | None:
    """min_ground_clearance [m] over the swinging contacts' sole corners, strictly between their
    first and last placement times. `swinging`: contact -> (t_first, t_last) placement times
    (None: the whole motion)."""
    import pinocchio as pin

    if not swinging:
        return None
    data = robot.model.createData()
    worst = (np.inf, None, None, None)
    for q, tk in zip(Q, t):
        pin.framesForwardKinematics(robot.model, data, q)
        for cname, span in swinging.items():
            if span is not None and not span[0] < tk < span[1]:
                continue
            contact = robot.contacts[cname]
            M = data.oMf[contact.frame_id]
            z = (contact.sole.corners() @ M.rotation.T + M.translation)[:, 2]
            k = int(np.argmin(z))
            if z[k] < worst[0]:
                worst = (float(z[k]), cname, contact.sole.CORNERS[k], float(tk))
    if worst[1] is None:
        return None
    return {"min_ground_clearance": worst[0], "contact": worst[1], "corner": worst[2], "time": worst[3]}


def swinging_contacts(problem) -> dict:
    """contact -> (t_first, t_last) placement times [s] for the robot contacts the motion does
    not stand on (placements from the study's body_position constraints and the ground at start
    and end, as the ground_clearance family defines them)."""
    from ..motion.rows import placement_instants

    robot, setup = problem.robot, problem.setup
    if not robot.floating_base:
        return {}
    import pinocchio as pin

    data = robot.model.createData()
    out = {}
    for cname, contact in robot.contacts.items():
        if cname in setup.contacts:
            continue
        heights = []
        for q in (problem.initial_q, problem.final_q):
            pin.framesForwardKinematics(robot.model, data, q)
            M = data.oMf[contact.frame_id]
            heights.append(float(np.min((contact.sole.corners() @ M.rotation.T + M.translation)[:, 2])))
        placed = placement_instants(problem.config, contact.frame, heights[0] < 1e-3, heights[1] < 1e-3)
        out[cname] = (min(placed), max(placed)) if placed else None
    return out


def motion_geometry(problem, sol, rate: float = RATE) -> dict:
    """Self distance and ground clearance of a solution at `rate` (times in s), as summary
    fields: min_self_distance, self_distance {pair, time, ...}, min_ground_clearance,
    ground_clearance {contact, corner, time}. Absent fields: nothing to check."""
    robot, setup = problem.robot, problem.setup
    t = time_grid(sol.T, rate)
    q, _, _ = sol.joints(t)
    Q = configurations(robot, setup, q)
    out = {}
    self_d = self_distance_report(robot, Q, t)
    if self_d is not None:
        out["min_self_distance"] = self_d["min_self_distance"]
        out["self_distance"] = {**self_d, "rate": rate}
    spans = {c: (None if s is None else (s[0] * sol.T, s[1] * sol.T))
             for c, s in swinging_contacts(problem).items()}
    clear = ground_clearance_report(robot, Q, t, spans)
    if clear is not None:
        out["min_ground_clearance"] = clear["min_ground_clearance"]
        out["ground_clearance"] = {**clear, "rate": rate}
    return out
