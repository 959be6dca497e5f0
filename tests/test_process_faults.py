"""Killed processes and concurrent drivers: kill -9 of a point process and of a Dask worker, two
drivers started on one store at once. Nothing finished is lost, every error is one line, and the
next run recovers. (kill -9 of the driver itself: test_study_run.py.)
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from motionopt.runs.store import StudyStore

FAKES = "test_study_fakes"
STUDY = """\
name: procs
robot: mini_biped
motion: {duration: 0.8, contacts: [right_foot], initial_posture: crouch}
criteria: [{type: energy}]
solver: {time_limit: 60, warm_start: none}
sweep: {grid: {friction.c_r: [1, 2, 3, 4, 5, 6]}}
"""


def _env():
    return dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))


def _driver(tmp_path, out, *extra):
    path = tmp_path / "study.yaml"
    path.write_text(STUDY)
    return subprocess.Popen([sys.executable, "-m", "motionopt", "run", str(path), "--out", str(out),
                             "--runner", f"{FAKES}:slow_runner", "--quiet", *extra], cwd=tmp_path,
                            env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finished(out: Path) -> dict:
    store = StudyStore(out)
    return {h: st.summary for h, st in ((h, store.inspect(h)) for h in store.point_hashes()) if st.finished}


def _wait_for(predicate, what: str, timeout: float = 300.0):
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.05)


def _one_line(stderr: str, command: str = "run") -> list[str]:
    assert "Traceback" not in stderr, stderr
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert all(ln.startswith(f"motionopt {command}") for ln in lines), stderr
    return lines


def _calls(out: Path) -> list[str]:
    path = out / "calls.log"
    return path.read_text().split() if path.exists() else []


def test_kill_9_of_a_point_process_is_one_failed_point_and_retry_recovers_it(tmp_path):
    out = tmp_path / "out"
    driver = _driver(tmp_path, out, "--workers", "2")
    _wait_for(lambda: any(out.glob("*/pid")), "a point to start")
    victim_folder = next(out.glob("*/pid")).parent
    os.kill(int((victim_folder / "pid").read_text()), signal.SIGKILL)
    _, err = driver.communicate(timeout=600)
    assert driver.returncode == 1
    lines = _one_line(err)
    victim = victim_folder.name
    (line,) = lines
    assert line.startswith(f"motionopt run: point {victim} (friction.c_r=")
    assert line.endswith("failed: the point process was killed by SIGKILL without a result (see point.log)")
    finished = _finished(out)
    assert len(finished) == 6 and sum(s["status"] == "converged" for s in finished.values()) == 5
    before = {h: (out / h / "summary.json").read_text() for h, s in finished.items() if s["status"] == "converged"}

    again = _driver(tmp_path, out, "--workers", "2", "--retry-failed")
    _, err = again.communicate(timeout=600)
    assert again.returncode == 0 and _one_line(err) == []
    after = _finished(out)
    assert all(s["status"] == "converged" for s in after.values()) and after[victim]["attempt"] == 2
    assert {h: (out / h / "summary.json").read_text() for h in before} == before


def test_kill_9_of_a_dask_worker_loses_no_point(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "out"
    driver = _driver(tmp_path, out, "--dask-local", "2")
    _wait_for(lambda: any(out.glob("*/ppid")), "a point to start on a Dask worker", timeout=300)
    folder = next(out.glob("*/ppid")).parent
    worker_pid = int((folder / "ppid").read_text())
    point_pid = int((folder / "pid").read_text())
    assert worker_pid != driver.pid
    os.kill(worker_pid, signal.SIGKILL)
    _, err = driver.communicate(timeout=240)
    lines = _one_line(err)
    # the point process died with its supervisor (watchdog), and the lost task was solved again
    # by another worker, or is recorded as failed in one line when Dask gave up on it
    _wait_for(lambda: not Path(f"/proc/{point_pid}").exists()
              or Path(f"/proc/{point_pid}/stat").read_text().split(")")[-1].split()[0] in "ZX",
              "the orphaned point process to exit", timeout=120)
    finished = _finished(out)
    assert len(finished) == 6, (lines, sorted(finished))
    failed = [h for h, s in finished.items() if s["status"] != "converged"]
    assert driver.returncode == (1 if failed else 0), err
    assert len(lines) == len(failed)
    again = _driver(tmp_path, out, "--workers", "2", "--retry-failed")
    _, err = again.communicate(timeout=600)
    assert again.returncode == 0 and _one_line(err) == []
    assert all(s["status"] == "converged" for s in _finished(out).values())


def test_two_drivers_on_one_store_one_runs_the_other_is_refused_in_one_line(tmp_path):
    out = tmp_path / "out"
    first = _driver(tmp_path, out, "--workers", "2")
    _wait_for(lambda: any(out.glob("*/pid")), "the first driver to start solving")
    second = _driver(tmp_path, out, "--workers", "2")
    results = {}
    for name, proc in (("first", first), ("second", second)):
        _, err = proc.communicate(timeout=600)
        results[name] = (proc.returncode, err)
    codes = sorted(code for code, _ in results.values())
    assert codes == [0, 2], results
    refused = next(err for code, err in results.values() if code == 2)
    (line,) = _one_line(refused)
    assert line.startswith(f"motionopt run: error: {out} is being run by another motionopt process")
    finished = _finished(out)
    assert len(finished) == 6 and all(s["status"] == "converged" for s in finished.values())
    assert sorted(_calls(out)) == sorted(finished)  # every point solved exactly once
    # and the next run finds everything done
    third = _driver(tmp_path, out, "--workers", "2")
    _, err = third.communicate(timeout=300)
    assert third.returncode == 0 and _one_line(err) == [] and sorted(_calls(out)) == sorted(finished)
