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

from motionopt.errors import FieldError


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
        time.sleep(120)
    if mode == "exit":
        os._exit(3)
    if mode == "sigkill":
        os.kill(os.getpid(), signal.SIGKILL)
    if mode == "infeasible":
        return {"status": "infeasible", "iterations": 12}
    if mode == "bad_status":
        return {"status": "great"}
    return fake_runner(config, out_dir, warm_start)


def slow_runner(config, out_dir, warm_start):
    (out_dir / "pid").write_text(str(os.getpid()))
    time.sleep(0.7)
    return fake_runner(config, out_dir, warm_start)
