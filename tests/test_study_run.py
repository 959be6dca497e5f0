"""Running studies: result store, resume, failures, time limits, Dask, kill -9 of the driver, CLI.

The point runners are small fakes (the optimizer's `motionopt.pipeline:run_point` is not needed)
in test_study_fakes.py, a light module the point processes import by reference.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from motionopt.core.errors import UserError
from motionopt.study.loader import load_study
from motionopt.runs.runner import run_study
from motionopt.runs.store import StudyStore
from test_study_fakes import fake_runner, misbehaving_runner

FAKES = fake_runner.__module__

REPO = Path(__file__).resolve().parents[1]
DATA = Path(__file__).parent / "data" / "studies"
VOLATILE = {"wall_seconds", "started", "finished", "host", "checksum"}  # checksum covers the others

STUDY = """\
name: runs_test
robot: mini_biped
motion: {duration: 0.8, contacts: [right_foot], initial_posture: crouch}
criteria: [{type: energy}, {type: regularization, weight: 0.001}]
solver: {time_limit: 20}
"""


# ---- helpers -----------------------------------------------------------------------------------


def _write_study(tmp_path, sweep: str, extra: str = "", name="study.yaml") -> Path:
    path = tmp_path / name
    path.write_text(STUDY + extra + sweep, encoding="utf-8")
    return path


def _summaries(out: Path) -> dict:
    return {h: s for h, s in StudyStore(out).scan().items() if s is not None}


def _stable(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in VOLATILE}


def _calls(out: Path) -> list[str]:
    path = out / "calls.log"
    return path.read_text().split() if path.exists() else []


def _cli(args, cwd, timeout=600, check=None):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    proc = subprocess.run([sys.executable, "-m", "motionopt", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=timeout)
    if check is not None:
        assert proc.returncode == check, proc.stderr + proc.stdout
    return proc


RUNNER = f"{FAKES}:fake_runner"


# ---- the store ---------------------------------------------------------------------------------


def test_run_writes_one_folder_per_point_and_the_tables(tmp_path):
    study = load_study(_write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 100]}\n"))
    out = tmp_path / "out"
    report = run_study(study, out, runner=fake_runner, workers=2, progress=False)
    assert report.exit_code == 0 and report.counts()["converged"] == 2
    for point in study.points:
        folder = out / point.hash
        assert sorted(p.name for p in folder.iterdir()) == ["config.yaml", "motion.json", "point.log", "summary.json"]
        import yaml

        assert yaml.safe_load((folder / "config.yaml").read_text()) == point.resolved()
        summary = json.loads((folder / "summary.json").read_text())
        assert summary["hash"] == point.hash and summary["status"] == "converged"
        assert summary["overrides"] == dict(point.overrides)
        assert summary["criteria"]["energy"] == pytest.approx(1.5 + 0.001 * point.config.friction.c_r)
    index = json.loads((out / "study.json").read_text())
    assert [p["hash"] for p in index["points"]] == [p.hash for p in study.points]

    import csv

    import pyarrow.parquet as pq

    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["hash"] for r in rows] == [p.hash for p in study.points]
    assert list(rows[0])[:3] == ["hash", "status", "friction.c_r"]
    assert {"criterion.energy", "criterion.regularization", "final_time", "iterations", "solve_seconds",
            "max_constraint_violation_dense"} <= set(rows[0])
    table = pq.read_table(out / "summary.parquet").to_pylist()
    assert [r["hash"] for r in table] == [r["hash"] for r in rows]
    assert table[1]["friction.c_r"] == 100 and table[1]["iterations"] == 100 % 17 + 3
    assert not list(out.glob("**/*.tmp"))


def test_failures_timeouts_and_killed_points_do_not_stop_the_sweep(tmp_path):
    modes = ["ok", "raise", "field", "sleep", "exit", "sigkill", "infeasible", "bad_status"]
    sweep = "sweep:\n  grid: {description: [" + ", ".join(modes) + "]}\n"
    path = _write_study(tmp_path, sweep, extra="constraints: [{type: joint_limits}]\n")
    path.write_text(path.read_text().replace("time_limit: 20", "time_limit: 1.5"))
    study = load_study(path)
    t0 = time.monotonic()
    report = run_study(study, tmp_path / "out", runner=misbehaving_runner, workers=2, progress=False)
    assert time.monotonic() - t0 < 450  # the sleeping point (900 s) was stopped at its limit
    by_mode = {p.config.description: report.records[p.hash] for p in study.points}
    assert by_mode["ok"]["status"] == "converged"
    assert by_mode["raise"]["status"] == "failed"
    assert by_mode["raise"]["error"] == "RuntimeError: solver exploded"
    assert "Traceback" in by_mode["raise"]["traceback"]
    assert by_mode["field"]["status"] == "failed" and by_mode["field"]["error_path"] == ["constraints", 0, "margin"]
    assert by_mode["sleep"]["status"] == "timeout" and "time limit of 1.5 s" in by_mode["sleep"]["error"]
    assert by_mode["exit"]["status"] == "failed" and "exited with code 3" in by_mode["exit"]["error"]
    assert by_mode["sigkill"]["status"] == "failed" and "killed by SIGKILL" in by_mode["sigkill"]["error"]
    assert by_mode["infeasible"]["status"] == "infeasible" and by_mode["infeasible"]["iterations"] == 12
    assert by_mode["bad_status"]["status"] == "failed" and "'great'" in by_mode["bad_status"]["error"]
    assert report.exit_code == 1
    assert len(_summaries(tmp_path / "out")) == len(modes)
    # A FieldError from the runner is located in the study file by the CLI's formatter.
    from motionopt.runs.commands import _point_error

    point = next(p for p in study.points if p.config.description == "field")
    assert _point_error(study, point, by_mode["field"]).startswith(
        f"{path}:6: constraints[0].margin: too large for this robot (sweep point 3: description='field')")


def test_processes_and_dask_give_identical_summaries(tmp_path):
    distributed = pytest.importorskip("distributed")
    study = load_study(_write_study(tmp_path, "sweep:\n  grid: {friction.enabled: [true, false]}\n"))
    local = run_study(study, tmp_path / "local", runner=fake_runner, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        dask = run_study(study, tmp_path / "dask", runner=fake_runner, scheduler=cluster.scheduler_address,
                         progress=False)
    assert local.exit_code == dask.exit_code == 0
    assert dask.executor.startswith("Dask scheduler tcp://")
    a, b = _summaries(tmp_path / "local"), _summaries(tmp_path / "dask")
    assert sorted(a) == sorted(b) == sorted(p.hash for p in study.points)
    for digest in a:
        sa, sb = _stable(a[digest]), _stable(b[digest])
        sa.pop("received_warm_start"), sb.pop("received_warm_start")  # absolute folder differs
        assert sa == sb

    def table(out):
        lines = (out / "summary.csv").read_text().splitlines()
        header = lines[0].split(",")
        drop = header.index("wall_seconds")
        return [[c for i, c in enumerate(line.split(",")) if i != drop] for line in lines]

    assert table(tmp_path / "local") == table(tmp_path / "dask")


def test_resume_skips_finished_points_and_retry_failed_reruns_failures(tmp_path):
    sweep = "sweep:\n  grid: {description: [ok, raise, ok2]}\n"
    study = load_study(_write_study(tmp_path, sweep))
    out = tmp_path / "out"
    first = run_study(study, out, runner=misbehaving_runner, workers=2, progress=False)
    assert first.exit_code == 1 and len(first.ran) == 3
    before = {h: (out / h / "summary.json").read_text() for h in _summaries(out)}
    assert sorted(_calls(out)) == sorted(p.hash for p in study.points if p.config.description != "raise")

    again = run_study(study, out, runner=misbehaving_runner, workers=2, progress=False)
    assert again.ran == [] and len(again.skipped) == 3 and again.exit_code == 1
    assert {h: (out / h / "summary.json").read_text() for h in _summaries(out)} == before

    retry = run_study(study, out, runner=misbehaving_runner, workers=2, retry_failed=True, progress=False)
    failed = next(p for p in study.points if p.config.description == "raise")
    assert retry.ran == [failed.hash]
    assert retry.records[failed.hash]["attempt"] == 2
    assert len(_calls(out)) == 2  # the finished points were never solved again


def test_an_unfinished_point_folder_is_cleaned_and_redone(tmp_path):
    study = load_study(_write_study(tmp_path, ""))
    out = tmp_path / "out"
    folder = out / study.points[0].hash
    folder.mkdir(parents=True)
    (folder / "half_written.bin").write_bytes(b"\0" * 10)
    report = run_study(study, out, runner=fake_runner, workers=1, progress=False)
    assert report.ran == [study.points[0].hash]
    assert not (folder / "half_written.bin").exists() and (folder / "summary.json").exists()


def test_warm_start_from_the_nearest_converged_point(tmp_path):
    study = load_study(_write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 1000, 100]}\n"))
    out = tmp_path / "out"
    report = run_study(study, out, runner=fake_runner, workers=1, progress=False)
    h = [p.hash for p in study.points]
    rec = [report.records[x] for x in h]
    assert rec[0]["warm_start"] is None and rec[0]["received_warm_start"] is None
    assert rec[1]["warm_start"] == h[0] and rec[1]["received_warm_start"] == str((out / h[0]).resolve())
    assert rec[2]["warm_start"] == h[0]  # c_r = 100 is nearer to 10 than to 1000


def test_warm_start_none_and_a_folder(tmp_path):
    out = tmp_path / "out"
    study = load_study(_write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 100]}\n"))
    first = run_study(study, out, runner=fake_runner, workers=1, progress=False)
    source = out / study.points[0].hash
    text = STUDY.replace("solver: {time_limit: 20}", f"solver: {{time_limit: 20, warm_start: {source}}}")
    (tmp_path / "from_folder.yaml").write_text(text.replace("runs_test", "from_folder"))
    other = load_study(tmp_path / "from_folder.yaml")
    rec = run_study(other, tmp_path / "out2", runner=fake_runner, workers=1, progress=False).records
    assert rec[other.points[0].hash]["received_warm_start"] == str(source.resolve())
    text = STUDY.replace("solver: {time_limit: 20}", "solver: {time_limit: 20, warm_start: none}")
    (tmp_path / "cold.yaml").write_text(text + "sweep:\n  grid: {friction.c_r: [10, 100]}\n")
    cold = load_study(tmp_path / "cold.yaml")
    rec = run_study(cold, tmp_path / "out3", runner=fake_runner, workers=1, progress=False).records
    assert all(r["received_warm_start"] is None for r in rec.values())
    assert first.exit_code == 0


def test_only_runs_one_point_and_unknown_hash_is_a_user_error(tmp_path):
    study = load_study(_write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 100, 1000]}\n"))
    target = study.points[1]
    report = run_study(study, tmp_path / "out", runner=fake_runner, only=target.hash[:6], progress=False)
    assert list(_summaries(tmp_path / "out")) == [target.hash] and report.ran == [target.hash]
    with pytest.raises(UserError, match="has no point 'zzzz'"):
        run_study(study, tmp_path / "out", runner=fake_runner, only="zzzz", progress=False)


def test_a_second_driver_on_the_same_store_is_refused(tmp_path):
    study = load_study(_write_study(tmp_path, ""))
    store = StudyStore(tmp_path / "out")
    with store.driver_lock():
        with pytest.raises(UserError, match="being run by another motionopt process"):
            run_study(study, tmp_path / "out", runner=fake_runner, progress=False)


def test_workers_beyond_the_points_run_as_many_as_points_and_a_huge_count_is_refused(tmp_path, monkeypatch):
    from motionopt.core.limits import LIMITS
    from motionopt.runs.executor import default_workers

    monkeypatch.delenv("MOTIONOPT_MAX_WORKERS_PER_CORE", raising=False)
    study = load_study(_write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 100]}\n"))
    cap = LIMITS["workers_per_core"].default * default_workers()
    report = run_study(study, tmp_path / "out", runner=fake_runner, workers=cap, progress=False)
    assert report.exit_code == 0 and report.executor == "2 local processes"
    for kwargs in ({"workers": cap + 1}, {"dask_local": cap + 1}, {"workers": 0}):
        with pytest.raises(UserError, match="point processes at once is more than the limit|must be >= 1"):
            run_study(study, tmp_path / "refused", runner=fake_runner, progress=False, **kwargs)
    assert not (tmp_path / "refused").exists()  # refused before the store is made
    monkeypatch.setenv("MOTIONOPT_MAX_WORKERS_PER_CORE", str(LIMITS["workers_per_core"].default + 1))
    report = run_study(study, tmp_path / "raised", runner=fake_runner, workers=cap + 1, progress=False)
    assert report.exit_code == 0 and report.executor == "2 local processes"


def test_missing_runner_is_a_user_error(tmp_path):
    study = load_study(_write_study(tmp_path, ""))
    with pytest.raises(UserError, match="runner 'no_such_module:run' is not available"):
        run_study(study, tmp_path / "out", runner="no_such_module:run", progress=False)


def test_progress_reports_points_and_eta(tmp_path):
    import io

    study = load_study(_write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 100]}\n"))
    stream = io.StringIO()
    run_study(study, tmp_path / "out", runner=fake_runner, workers=1, stream=stream)
    text = stream.getvalue()
    assert "[runs_test] 2 points to run" in text
    assert "1/2 done, 1 running, 0 failed" in text and "ETA" in text
    assert "2/2 done" in text


# ---- the CLI -----------------------------------------------------------------------------------


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


def test_kill_9_of_the_driver_loses_no_finished_point(tmp_path):
    sweep = "sweep:\n  grid: {friction.c_r: [1, 2, 3, 4, 5, 6, 7, 8]}\n"
    path = _write_study(tmp_path, sweep)
    out = tmp_path / "out"
    args = ["run", str(path), "--out", str(out), "--workers", "2", "--runner",
            f"{FAKES}:slow_runner", "--quiet"]
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    driver = subprocess.Popen([sys.executable, "-m", "motionopt", *args], cwd=tmp_path, env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    while len(_summaries(out)) < 2:
        assert time.monotonic() < deadline and driver.poll() is None, "sweep did not start"
        time.sleep(0.05)
    os.kill(driver.pid, signal.SIGKILL)
    driver.wait(timeout=120)
    finished = {h: (out / h / "summary.json").read_text() for h in _summaries(out)}
    assert 2 <= len(finished) < 8
    # The point processes die with their supervisor (watchdog) and write nothing more.
    pids = [int(p.read_text()) for p in out.glob("*/pid")]
    deadline = time.monotonic() + 120
    while any(_alive(pid) for pid in pids):
        assert time.monotonic() < deadline, "point processes survived the driver"
        time.sleep(0.1)
    assert set(_summaries(out)) == set(finished)
    unfinished = [h for h, s in StudyStore(out).scan().items() if s is None]

    status = json.loads(_cli(["status", str(out), "--json"], tmp_path, check=0).stdout)
    assert status["counts"]["converged"] == len(finished) and status["running_pid"] is None
    assert status["counts"]["unfinished"] == len(unfinished)

    _cli(args, tmp_path, check=0)
    after = _summaries(out)
    assert len(after) == 8
    for digest, text in finished.items():
        assert (out / digest / "summary.json").read_text() == text  # never solved again
    calls = _calls(out)
    for digest in finished:
        assert calls.count(digest) == 1


def test_ctrl_c_stops_the_points_and_leaves_them_unfinished(tmp_path):
    path = _write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [1, 2, 3, 4, 5, 6]}\n")
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))
    driver = subprocess.Popen([sys.executable, "-m", "motionopt", "run", str(path), "--out", str(out),
                               "--workers", "2", "--runner", f"{FAKES}:slow_runner", "--quiet"],
                              cwd=tmp_path, env=env, stderr=subprocess.PIPE, text=True,
                              # a terminal's foreground process: SIGINT at its default even when
                              # the test suite itself runs in the background (shells without job
                              # control start background jobs with SIGINT ignored, inherited)
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 300
    while len(list(out.glob("*/pid"))) < 2:
        assert time.monotonic() < deadline and driver.poll() is None
        time.sleep(0.05)
    driver.send_signal(signal.SIGINT)
    _, err = driver.communicate(timeout=300)
    assert driver.returncode == 130 and err.strip() == "motionopt run: interrupted", (driver.returncode, err)
    pids = [int(p.read_text()) for p in out.glob("*/pid")]
    deadline = time.monotonic() + 120
    while any(_alive(pid) for pid in pids):
        assert time.monotonic() < deadline, "point processes survived Ctrl-C"
        time.sleep(0.1)
    scan = StudyStore(out).scan()
    assert any(s is None for s in scan.values())  # interrupted points are unfinished, not failed
    assert all(s["status"] == "converged" for s in scan.values() if s is not None)


def test_cli_run_json_exit_codes_and_one_line_errors(tmp_path):
    path = _write_study(tmp_path, "sweep:\n  grid: {description: [ok, raise]}\n")
    proc = _cli(["run", str(path), "--out", str(tmp_path / "out"), "--runner",
                 f"{FAKES}:misbehaving_runner", "--json", "--workers", "2"], tmp_path, check=1)
    report = json.loads(proc.stdout)
    assert report["counts"]["converged"] == 1 and report["counts"]["failed"] == 1
    assert "Traceback" not in proc.stderr
    assert "failed: RuntimeError: solver exploded" in proc.stderr
    assert "1/2 done" in proc.stderr  # progress on stderr

    quiet = _cli(["run", str(path), "--out", str(tmp_path / "out"), "--runner",
                  f"{FAKES}:misbehaving_runner", "--quiet"], tmp_path, check=1)
    assert "done" not in quiet.stderr  # no progress; the failed point is still reported
    assert quiet.stderr.count("\n") == 1 and "solver exploded" in quiet.stderr

    bad = tmp_path / "bad.yaml"
    bad.write_text(STUDY.replace("duration: 0.8", "duration: -0.8"))
    for command in (["run", str(bad), "--runner", RUNNER], ["validate", str(bad)]):
        proc = _cli(command, tmp_path, check=2)
        assert proc.stderr.strip().count("\n") == 0 and "Traceback" not in proc.stderr
        assert f"{bad}:3: motion.duration: got -0.8 (expected a number > 0)" in proc.stderr


def test_cli_validate(tmp_path):
    ok = _cli(["validate", str(DATA / "full.yaml")], tmp_path, check=0)
    assert "ok: study 'full_kick', robot mini_biped, 12 points" in ok.stdout
    info = json.loads(_cli(["validate", str(DATA / "extended_kick.yaml"), "--json"], tmp_path, check=0).stdout)
    assert info["ok"] and len(info["points"]) == 2 and info["files"][1].endswith("base_kick.yaml")
    bad = json.loads(_cli(["validate", str(DATA / "bad" / "unknown_frame.yaml"), "--json"], tmp_path,
                          check=2).stdout)
    assert bad == {"ok": False, "study": str(DATA / "bad" / "unknown_frame.yaml"), "errors": [
        f"{DATA / 'bad' / 'unknown_frame.yaml'}:10: constraints[0].frame: unknown frame 'left_sol' "
        "for robot 'mini_biped' (did you mean 'left_sole'?)"]}


def test_cli_status_and_compare(tmp_path):
    path = _write_study(tmp_path, "sweep:\n  grid: {friction.c_r: [10, 100]}\n")
    _cli(["run", str(path), "--runner", RUNNER, "--quiet"], tmp_path, check=0)
    out = tmp_path / "runs" / "runs_test"  # the default --out, relative to the current directory
    status = _cli(["status", str(out)], tmp_path, check=0).stdout
    assert "study 'runs_test', 2 points: 2 converged; not running" in status
    table = _cli(["compare", str(out), "--columns", "hash,friction.c_r,status,criterion.energy"],
                 tmp_path, check=0).stdout.splitlines()
    assert table[0].split() == ["hash", "friction.c_r", "status", "criterion.energy"]
    assert table[1].split()[1:] == ["10", "converged", "1.51"]
    rows = json.loads(_cli(["compare", str(out), str(out / json.loads((out / "study.json").read_text())
                                                      ["points"][0]["hash"]), "--json"], tmp_path, check=0).stdout)
    assert len(rows) == 3 and rows[0]["status"] == "converged"
    wrong = _cli(["compare", str(out), "--columns", "objectiv"], tmp_path, check=2)
    assert "unknown column 'objectiv' (did you mean 'objective'?)" in wrong.stderr
    missing = _cli(["status", str(tmp_path / "nothing")], tmp_path, check=2)
    assert "no such result store" in missing.stderr


def test_cli_dask_local_cluster(tmp_path):
    pytest.importorskip("distributed")
    path = _write_study(tmp_path, "")
    proc = _cli(["run", str(path), "--out", str(tmp_path / "out"), "--runner", RUNNER, "--dask-local", "1",
                 "--json"], tmp_path, check=0)
    report = json.loads(proc.stdout)
    assert report["executor"] == "Dask LocalCluster of 1 worker" and report["counts"]["converged"] == 1
    both = _cli(["run", str(path), "--workers", "2", "--dask-local", "1"], tmp_path, check=2)
    assert "not allowed with argument" in both.stderr


def test_every_command_help_has_an_example(tmp_path):
    for command in ("run", "validate", "status", "compare"):
        proc = _cli([command, "--help"], tmp_path, check=0)
        assert f"Example: motionopt {command} " in proc.stdout


def test_nothing_is_written_into_the_source_tree(tmp_path):
    def snapshot():
        return sorted((str(p.relative_to(REPO)), p.stat().st_mtime_ns) for p in (REPO / "tests" / "data" / "studies").rglob("*"))

    before = snapshot()
    had_runs = (REPO / "runs").exists()
    _cli(["run", str(DATA / "extended_kick.yaml"), "--runner", RUNNER, "--quiet"], tmp_path, check=0)
    assert (tmp_path / "runs" / "extended_kick").is_dir()
    assert snapshot() == before
    assert (REPO / "runs").exists() == had_runs


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_point_processes_run_one_blas_thread_whatever_the_worker_count(monkeypatch, workers):
    """The BLAS / OpenMP thread count is 1 for every number of points (another count sums in
    another order: a two-point study sent a kick point on another path); only the per-point
    evaluations, whose results do not depend on it, share the cores."""
    from motionopt.runs import executor

    for var in (*executor.THREAD_VARS, "MOTIONOPT_THREADS"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setattr(executor, "default_workers", lambda: 4)
    env = executor.point_env(workers)
    assert {env[v] for v in executor.THREAD_VARS} == {"1"}
    assert env["MOTIONOPT_THREADS"] == str(4 // workers)
    assert executor.blas_env() == {v: "1" for v in executor.THREAD_VARS}
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "3")  # a user's own setting is kept
    assert "OPENBLAS_NUM_THREADS" not in executor.point_env(workers)
