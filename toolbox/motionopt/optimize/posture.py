"""Static posture solver: statically stable initial/final configurations, as the paper pre-computes
for the lift.

A posture is solved as a motion held still: a cubic B-spline with four coefficients all tied (rest
at both ends), so one constant configuration; its criterion is the distance to a reference posture,
its constraints the joint limits, static torques within a fraction of u_max, contact stability of
the static wrenches (the extra contacts' wrenches are unknowns), and the study's targets.
"""

from __future__ import annotations

import copy

import numpy as np

from ..core.errors import FieldError
from ..problem.options import option
from .options import POSTURE, POSTURE_TARGET


def posture_study(config: dict, name: str) -> dict:
    """The static sub-study (resolved dict) that finds posture `name` of config['postures']."""
    postures = config.get("postures") or {}
    if name not in postures:
        raise FieldError(("postures",), f"no solved posture '{name}'")
    spec = postures[name]
    motion = config["motion"]
    contacts = list(spec.get("contacts") or motion.get("contacts") or [])
    fixed = {**(motion.get("fixed_joints") or {}), **(spec.get("fixed_joints") or {})}
    constraints = [c for c in config.get("constraints") or [] if c["type"] == "joint_limits"] or \
        [{"type": "joint_limits", "name": "joint_limits"}]
    constraints = copy.deepcopy(constraints)
    constraints.append({"type": "torque_limits", "name": "static_torques",
                        "scale": float(option(spec, POSTURE, "torque_scale"))})
    stability = [c for c in config.get("constraints") or [] if c["type"] == "contact_stability"]
    cs = copy.deepcopy(stability[0]) if stability else {"type": "contact_stability", "name": "contact_stability"}
    cs["contacts"] = None
    constraints.append(cs)
    # a posture the motion starts or ends in is at rest: the study's rest-contact margins and
    # self-collision apply to it too (defaults when the study does not list them)
    for kind in ("rest_contacts", "self_collision"):
        found = [c for c in config.get("constraints") or [] if c["type"] == kind]
        constraints.append(copy.deepcopy(found[0]) if found else {"type": kind, "name": kind})
    for k, target in enumerate(spec.get("targets") or []):
        if target.get("position") is not None:
            constraints.append({"type": "body_position", "name": f"target_{k}_position",
                                "frame": target["frame"], "at": [0.0], "position": list(target["position"]),
                                "axes": option(target, POSTURE_TARGET, "axes")})
        if target.get("orientation") is not None:
            constraints.append({"type": "body_orientation", "name": f"target_{k}_orientation",
                                "frame": target["frame"], "at": [0.0],
                                "orientation": list(target["orientation"])})
    solver = dict(config.get("solver") or {})
    solver["hessian"] = "exact"
    return {
        "name": f"{config['name']}-posture-{name}", "robot": config["robot"],
        "motion": {"duration": 1.0, "free_time": False, "contacts": contacts,
                   "initial_posture": spec["from"], "free_initial": True, "final_posture": "initial",
                   "rest_start": True, "rest_end": True, "rest_order": 2,
                   "extra_masses": copy.deepcopy(motion.get("extra_masses") or []) + _object_masses(motion),
                   "fixed_joints": fixed},
        "discretization": {"degree": 3, "coefficients": 4, "integration_points": 2,
                           "constraint_points": 2, "dense_factor": 1, "convex_hull_limits": True,
                           "refinement": {"enabled": False}},
        "friction": {"enabled": False, "c_r": 100.0},
        "criteria": [{"type": "posture_deviation", "name": "posture_deviation",
                      "posture": spec["from"], "weight": 1.0}],
        "constraints": constraints,
        "solver": solver,
    }


def _object_masses(motion: dict) -> list:
    """A carried object in a static posture: its mass shared equally by the hands, as point
    masses (the static split of a symmetric hold; the motion's grasp closure starts from it).
    The study's posture targets fix the hands' placements, so both postures hold the object the
    same way (build_problem checks the final one against the initial one)."""
    obj = motion.get("object")
    if not obj:
        return []
    share = float(obj["mass"]) / len(obj["hands"])
    return [{"frame": h, "mass": share, "offset": [0.0, 0.0, 0.0]} for h in obj["hands"]]


def solve_posture(config: dict, name: str, progress=None):
    """(posture spec usable as initial/final_posture, summary dict) for posture `name`."""
    from ..problem.build import build_problem

    static = posture_study(config, name)
    try:
        problem = build_problem(static)
    except FieldError as exc:
        raise FieldError(("postures", name) + _inner_path(exc.path), exc.message) from None
    out, ver = _solve_static(problem, static, name, progress)
    robot = problem.robot
    q = out.solution.joints(np.array([0.0]))[0][0]
    if problem.setup.closed_legs or problem.setup.closed_arms:
        from ..physics.numeric import close_chains

        q = close_chains(robot, problem.setup, q, 0 * q, 0 * q)[0]
    q = np.clip(q, robot.lower, robot.upper)  # IPOPT may relax bounds by ~1e-8
    joints = {j: float(v) for j, v in zip(robot.joint_names, q)}
    spec = {"from": config["postures"][name]["from"], "joints": joints}
    if robot.floating_base:  # keep the world of the static solve: where its support foot is
        import pinocchio as pin

        from ..problem.postures import base_from_support

        setup = problem.setup
        q_full = base_from_support(robot, robot.configuration(q), robot.contacts[setup.support].frame_id,
                                    setup.support_placement)
        spec["base"] = {"position": [float(v) for v in q_full[:3]],
                        "orientation": [float(v) for v in pin.rpy.matrixToRpy(
                            pin.Quaternion(q_full[3:7]).toRotationMatrix())]}
    summary = {"status": out.status, "solver_status": out.solver_status, "iterations": out.iterations,
               "deviation": out.criterion, "max_constraint_violation_dense": ver.max_violation,
               "violations_dense": ver.families, "joints": joints,
               "compile_seconds": round(out.timing.get("build_compile", 0.0), 3)}
    return spec, summary


def _solve_static(problem, static: dict, name: str, progress, rounds: int = 4):
    """Solve a posture; its self-collision rows are linearized about the last iterate, so the
    first solve goes without them and each later one about the previous posture, with the pairs
    the check found too close (a posture is usually far from the posture it starts from)."""
    import dataclasses

    from ..geometry.constraint import relinearized
    from .solve import solve
    from ..verify.verify import verify

    s_con = np.linspace(0.0, 1.0, 2)
    blocks = [b for b in problem.terms.blocks if b.family != "self_collision"]
    first = dataclasses.replace(problem, terms=dataclasses.replace(problem.terms, blocks=blocks))
    out = solve(first, s_con, options=static["solver"], progress=progress, label=f"[posture {name}] ")
    ver = verify(problem, out.solution, dense_factor=1)
    forced = list(ver.too_close_pairs)
    for k in range(rounds):
        if not out.converged or not [c for c in static["constraints"] if c["type"] == "self_collision"]:
            break
        if k and not ver.too_close_pairs and not ver.stale_linearization and ver.max_violation <= 0.01:
            break
        current = relinearized(problem, out.solution, forced)
        out = solve(current, s_con, options=static["solver"], progress=progress, warm=out,
                    label=f"[posture {name}, collision round {k + 1}] ")
        ver = verify(current, out.solution, dense_factor=1)
        forced = sorted(set(forced) | set(ver.too_close_pairs))
    return out, ver


def _inner_path(path: tuple) -> tuple:
    # errors in the static sub-study point at its own fields; keep the meaningful tail
    return tuple(path[1:]) if path and path[0] in ("constraints", "criteria") else tuple(path)


def resolve_postures(config: dict, progress=None) -> tuple[dict, dict]:
    """Copy of `config` whose initial/final postures that name solved postures are replaced by
    their solutions; plus {name: summary}. A posture that does not converge is a SolverFailure."""
    from ..core.errors import SolverFailure

    motion = config["motion"]
    names = [n for n in (motion.get("initial_posture"), motion.get("final_posture"))
             if isinstance(n, str) and n in (config.get("postures") or {})]
    if not names:
        return config, {}
    from ..core.phases import announce

    config = copy.deepcopy(config)
    summaries = {}
    unique = list(dict.fromkeys(names))
    announce(progress, "postures", f"solving {len(unique)} statically stable posture"
             f"{'s' if len(unique) != 1 else ''} before the motion ({', '.join(unique)})")
    for name in unique:
        spec, summary = solve_posture(config, name, progress)
        summaries[name] = summary
        if summary["status"] != "converged":
            raise SolverFailure(f"posture '{name}' did not converge ({summary['solver_status']})")
        for key in ("initial_posture", "final_posture"):
            if config["motion"].get(key) == name:
                config["motion"][key] = spec
    return config, summaries
