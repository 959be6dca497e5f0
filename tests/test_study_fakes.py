"""Fake point runners for the study tests; no tests here.

The point processes import this module by reference (`--runner test_study_fakes:fake_runner`), so
it stays light: no pytest, no pydantic. Each runner follows the contract of
`motionopt.pipeline:run_point(config_dict, out_dir, warm_start) -> summary dict`.
"""

import json
import os
import signal
import time
from pathlib import Path

from motionopt.core.errors import FieldError


def _log_call(out_dir: Path) -> None:
    with open(out_dir.parent / "calls.log", "a", encoding="utf-8") as fh:
        fh.write(out_dir.name + "\n")


def fake_runner(config, out_dir, warm_start):
    """Deterministic summary from the config; writes a file of its own."""
    _log_call(out_dir)
    c_r = config["friction"]["c_r"]
    (out_dir / "motion.json").write_text(json.dumps({"c_r": c_r}))
    energy = 1.0 + 0.001 * c_r + (0.5 if config["friction"]["enabled"] else 0.0)
    return {"status": "converged", "objective": energy + 0.01, "criteria": {"energy": energy, "regularization": 0.01},
            "final_time": config["motion"]["duration"], "iterations": int(c_r) % 17 + 3,
            "solve_seconds": 0.001, "max_constraint_violation_dense": 1e-9,
            "received_warm_start": str(warm_start) if warm_start else None}


def misbehaving_runner(config, out_dir, warm_start):
    """Behaviour chosen by the (swept) description of the point."""
    mode = config["description"]
    if mode == "raise":
        raise RuntimeError("solver exploded")
    if mode == "field":
        raise FieldError(("constraints", 0, "margin"), "too large for this robot")
    if mode == "sleep":
        time.sleep(900)  # far past any loaded machine's sweep: only the time limit ends it
    if mode == "exit":
        os._exit(3)
    if mode == "sigkill":
        os.kill(os.getpid(), signal.SIGKILL)
    if mode == "infeasible":
        return {"status": "infeasible", "iterations": 12}
    if mode == "bad_status":
        return {"status": "great"}
    if mode == "silent":
        return {"status": "failed", "solver_status": "Restoration_Failed"}
    return fake_runner(config, out_dir, warm_start)


def slow_runner(config, out_dir, warm_start):
    (out_dir / "ppid").write_text(str(os.getppid()))  # the supervisor: the driver or a Dask worker
    (out_dir / "pid").write_text(str(os.getpid()))
    time.sleep(0.7)
    return fake_runner(config, out_dir, warm_start)


def files_runner(config, out_dir, warm_start):
    """Writes result files of every kind the pipeline writes, from real values (a fitted Solution,
    a Pinocchio Reference of a swing motion of the study's robot), without solving."""
    import numpy as np

    from motionopt.dashboard.examples import swing_motion
    from motionopt.model import load_robot
    from motionopt.physics.numeric import reference_from_joint_motion
    from motionopt.motion.solution import Solution

    robot = load_robot(config["robot"])
    t, q, qd, qdd = swing_motion(robot, duration=0.8, samples=41)
    sol = Solution(joint_names=robot.joint_names, degree=3, T=0.8,
                   coefficients=np.tile(q[0], (9, 1)) + 0.001 * config["friction"]["c_r"])
    sol.save(out_dir / "solution.npz")
    ref = reference_from_joint_motion(robot, t, q, qd, qdd, support=next(iter(robot.contacts)),
                                      friction=True, c_r=config["friction"]["c_r"], meta={"study": config["name"]})
    ref.save(out_dir / "reference.npz")
    (out_dir / "post.json").write_text(json.dumps({"ok": True, "failures": []}))
    (out_dir / "export").mkdir()
    (out_dir / "export" / "motion.csv").write_text("t,q\n0,0\n")
    summary = fake_runner(config, out_dir, warm_start)
    summary["warm_start_loaded"] = _loads(warm_start)
    return summary


def _loads(folder):
    """What a warm start from `folder` would get: 'ok', or the error (optimize.warm.warm_start_x's rule)."""
    if not folder:
        return None
    from motionopt.core.errors import UserError
    from motionopt.motion.solution import Solution

    try:
        Solution.load(Path(folder) / "solution.npz")
        return "ok"
    except UserError as exc:
        return str(exc)


def disk_runner(config, out_dir, warm_start):
    """Writes a payload of `description` kB (a sweep fills a small disk), logs its calls to
    $MOTIONOPT_TEST_CALLS (a file off that disk)."""
    with open(os.environ["MOTIONOPT_TEST_CALLS"], "a", encoding="utf-8") as fh:
        fh.write(out_dir.name + "\n")
    kb = int(config["description"] or 0)
    from motionopt.core.atomic import write_bytes_atomic

    write_bytes_atomic(out_dir / "payload.bin", b"\x5a" * (kb * 1024))
    return {"status": "converged", "objective": 1.0, "iterations": 3, "final_time": 0.8}
