"""The README's main job on the small kick: `motionopt run` writes a complete, readable run folder."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from motionopt.motion.reference import Reference
from motionopt.motion.solution import Solution

ROOT = Path(__file__).resolve().parents[1]


def _run(args, cwd, env=None):
    return subprocess.run([sys.executable, "-m", "motionopt", *args], cwd=cwd, capture_output=True,
                          text=True, env={**os.environ, **(env or {})}, timeout=900)


@pytest.fixture(scope="module")
def mini_kick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "mini_kick"
    proc = _run(["run", str(ROOT / "studies" / "mini_kick.yaml"), "--out", str(out)], cwd=out.parent)
    return proc, out


def test_run_converges_and_writes_every_stage(mini_kick_run):
    proc, out = mini_kick_run
    assert proc.returncode == 0, proc.stderr
    assert "iter " in proc.stderr and "objective" in proc.stderr  # IPOPT progress of a single run
    (point,) = [p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")]
    summary = json.loads((point / "summary.json").read_text())
    assert summary["status"] == "converged"
    for key in ("solver_status", "iterations", "solve_seconds", "criterion", "final_time",
                "max_constraint_violation_dense", "joule_losses", "friction_losses", "mechanical_work",
                "violations_dense", "contact_drift", "dynamics_residual"):
        assert key in summary, key
    assert summary["max_constraint_violation_dense"] <= 0.01
    for name in ("solution.npz", "reference.npz", "post.json", "config.yaml", "export/mini_kick.csv"):
        assert (point / name).is_file(), name
    sol = Solution.load(point / "solution.npz")
    assert sol.T == pytest.approx(summary["final_time"])
    ref = Reference.load(point / "reference.npz")
    assert ref.t[-1] == pytest.approx(sol.T, abs=1 / 200.0)
    # default 200 Hz: rows at k / 200 s; the end T is the last row (tests/test_controller_grid.py)
    n = ref.meta["grid"]["rows_on_grid"]
    assert np.max(np.abs(ref.t[:n] - np.arange(n) / 200.0)) <= 1e-12
    assert ref.meta["grid"]["t_end"] == sol.T
    q, _, _ = sol.joints(ref.t)
    assert np.allclose(ref.q, q, atol=1e-12)
    post = json.loads((point / "post.json").read_text())
    assert "toppra" in post and "limits" in post
    assert (out / "summary.csv").is_file()


def test_simulate_the_kick(mini_kick_run):
    """`motionopt simulate` on the mini kick's run folder: a verdict in seconds, exit code 0 when
    it passes, 1 when it does not (issue 12); the report then adds the simulation plots."""
    _, out = mini_kick_run
    (point,) = [p for p in out.iterdir() if (p / "reference.npz").is_file()]
    proc = _run(["simulate", str(point), "--no-robustness", "--hold", "0.5"], cwd=out.parent)
    report = json.loads((point / "simulate.json").read_text())
    assert report["verdict"] in ("stays up", "falls")
    assert proc.returncode == (0 if report["passed"] else 1), proc.stderr
    assert proc.stdout.startswith(report["verdict"])
    rep = _run(["report", str(point), "--out", str(out.parent / "report")], cwd=out.parent)
    assert rep.returncode == 0, rep.stderr
    assert (out.parent / "report" / "tracking_error.png").is_file()
    assert (out.parent / "report" / "cop_margin.png").is_file()


def test_rerun_resumes_without_solving(mini_kick_run):
    proc, out = mini_kick_run
    again = _run(["run", str(ROOT / "studies" / "mini_kick.yaml"), "--out", str(out)], cwd=out.parent)
    assert again.returncode == 0
    assert "0 solved now" in again.stderr + again.stdout or "already finished" in again.stderr + again.stdout


def test_infeasible_study_is_recorded_and_exits_0(tmp_path):
    """An infeasible study is data: its status is recorded and `run` exits 0 (docs/studies.md).
    (This test expected exit 1 while a fixed-time study crashed in build_problem: duration_bounds
    null.)"""
    study = tmp_path / "tight.yaml"
    study.write_text(f"""
name: tight
robot: rotor
motion:
  duration: 0.5
  contacts: []
  initial_posture: {{joints: {{spin: 0.0}}}}
  final_posture: {{joints: {{spin: 5.0}}}}
  rest_order: 1
discretization: {{coefficients: 7, integration_points: 21, constraint_points: 5}}
friction: {{enabled: false}}
criteria: [{{type: energy}}]
constraints:
  - {{type: joint_limits}}
  - {{type: torque_limits, scale: 0.01}}
solver: {{max_iter: 100}}
exports: {{formats: []}}
""")
    proc = _run(["run", str(study), "--out", str(tmp_path / "out")], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    (point,) = [p for p in (tmp_path / "out").iterdir() if p.is_dir() and not p.name.startswith(".")]
    summary = json.loads((point / "summary.json").read_text())
    assert summary["status"] in ("infeasible", "max_iterations") and summary["error"] is None
    assert "1 infeasible" in proc.stderr or "1 max_iterations" in proc.stderr


def test_friction_comparison_writes_a_readable_dashboard(tmp_path):
    """mini_kick_friction: both points converge and comparison.rrd holds both cases' energies,
    equal to the points' own dense Pinocchio figures."""
    from motionopt.dashboard.rerun_dashboard import read_rrd

    out = tmp_path / "mkf"
    proc = _run(["run", str(ROOT / "studies" / "mini_kick_friction.yaml"), "--out", str(out),
                 "--workers", "2"], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    rrd = out / "comparison.rrd"
    assert rrd.is_file()
    verify = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify", str(rrd)],
                            capture_output=True, text=True, timeout=600)
    assert verify.returncode == 0, verify.stderr
    data = read_rrd(rrd)
    summaries = {}
    for point in out.iterdir():
        if (point / "summary.json").is_file():
            s = json.loads((point / "summary.json").read_text())
            summaries["true" if s["overrides"]["friction.enabled"] else "false"] = s
    assert {s["status"] for s in summaries.values()} == {"converged"}
    for flag, s in summaries.items():
        times, values = data[f"/cases/friction_enabled_{flag}/energy/joule"]["Scalars:scalars"]
        assert len(times) > 10
        final = float(np.ravel(values[-1])[0])
        # the dashboard integrates the 200 Hz reference, the summary the dense check: same motion
        assert final == pytest.approx(s["joule_losses"], rel=0.02)
    assert summaries["false"]["friction_losses"] == pytest.approx(0.0, abs=1e-9)
    assert summaries["true"]["friction_losses"] > 0.1


def test_post_checks_of_the_study_reach_the_post_stage(tmp_path):
    """post.checks is handed to the post stage: a real acceleration limit far below the motion's
    accelerations counts in the verdicts (toppra fails), where the derived one is only advisory."""
    study = tmp_path / "tight.yaml"
    study.write_text(f"name: tight\nextends: {ROOT / 'studies' / 'mini_kick.yaml'}\n"
                     "post:\n  checks: {accel_limits: 0.01, transition_payload: false}\n"
                     "exports: {formats: []}\n")
    out = tmp_path / "runs"
    proc = _run(["run", str(study), "--out", str(out)], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    (point,) = [p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")]
    post = json.loads((point / "post.json").read_text())
    assert set(post["options"]["accel_limits"]) == {0.01}  # one value per joint
    assert post["verdict"]["toppra"] is False
    assert any(f["verdict"] == "toppra" for f in post["failures"])


def test_unknown_post_check_is_a_one_line_error(tmp_path):
    study = tmp_path / "typo.yaml"
    study.write_text(f"name: typo\nextends: {ROOT / 'studies' / 'mini_kick.yaml'}\n"
                     "post:\n  checks: {accel_limit: 5}\n")
    proc = _run(["validate", str(study)], cwd=tmp_path)
    assert proc.returncode != 0
    assert "post.checks.accel_limit: unknown post option (did you mean 'accel_limits'?)" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_post_stage_runs_again_alone(mini_kick_run, tmp_path, monkeypatch):
    """`motionopt post POINT` re-checks a finished point from its saved files: post.json
    rewritten, result.json / summary.json / summary.csv carry the new verdict, and the point stays
    trusted (its checksums re-recorded); a folder that is not a finished point is a one-line error."""
    import shutil

    from motionopt.post import stage
    from motionopt.post.commands import repost
    from motionopt.runs.store import StudyStore

    _, out = mini_kick_run
    store_dir = tmp_path / "store"
    shutil.copytree(out, store_dir)
    (point,) = [p for p in store_dir.iterdir() if (p / "reference.npz").is_file()]
    before = json.loads((point / "post.json").read_text())
    proc = _run(["post", str(point)], cwd=tmp_path)
    assert proc.returncode == (0 if before["ok"] else 1), proc.stderr
    assert proc.stdout.startswith(f"{point}: post {'ok' if before['ok'] else 'FAILED'}")
    after = json.loads((point / "post.json").read_text())
    assert after["verdict"] == before["verdict"] and after["ok"] == before["ok"]
    assert StudyStore(store_dir).inspect(point.name).finished
    assert _run(["status", str(store_dir)], cwd=tmp_path).returncode == 0

    def failing(robot, post, ref, out_dir, summary, **sections):  # a check that now fails
        real(robot, post, ref, out_dir, summary, **sections)
        summary.update(post_ok=False, post_failure="toppra: planted")

    real = stage.post_stage
    monkeypatch.setattr(stage, "post_stage", failing)
    fields = repost(point)
    assert fields == {"post_ok": False, "post_failure": "toppra: planted", "post_error": None}
    state = StudyStore(store_dir).inspect(point.name)
    assert state.finished and state.summary["post_ok"] is False
    assert json.loads((point / "result.json").read_text())["post_failure"] == "toppra: planted"
    import csv

    (row,) = [r for r in csv.DictReader((store_dir / "summary.csv").open()) if r["hash"] == point.name]
    assert (row["post_ok"], row["post_failure"]) == ("false", "toppra: planted")

    bad = _run(["post", str(tmp_path)], cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert "not a finished point" in bad.stderr and "Traceback" not in bad.stderr


# `motionopt ARGS...` in a child where building a problem, solving a posture or calling IPOPT raises
NO_OPTIMIZER = """
import sys, casadi, motionopt.optimize.posture, motionopt.problem.build, motionopt.optimize.solve
def forbidden(*args, **kwargs):
    raise AssertionError("a stage after the optimizer built the problem or called IPOPT")
for module, name in ((motionopt.problem.build, "build_problem"), (motionopt.optimize.posture, "resolve_postures"),
                     (motionopt.optimize.posture, "solve_posture"), (motionopt.optimize.solve, "solve"), (casadi, "nlpsol")):
    setattr(module, name, forbidden)
from motionopt.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _run_without_optimizer(args, cwd):
    """`motionopt ARGS` with the optimizer's entry points replaced by failures, on the one-thread
    BLAS of a point process (study.executor.point_env): another thread count sums in another order,
    and measured on the mini kick that moves a transition's worst CoP ratio by 1e-4 and its time."""
    from motionopt.runs.executor import THREAD_VARS

    proc = subprocess.run([sys.executable, "-c", NO_OPTIMIZER, *args], cwd=cwd, capture_output=True,
                          text=True, env={**os.environ, **{v: "1" for v in THREAD_VARS}}, timeout=900)
    assert "AssertionError" not in proc.stderr, proc.stderr
    return proc


def _repost_unchanged(point) -> None:
    """`motionopt post` on a point writes the post.json and result fields the pipeline wrote."""
    from motionopt.post.commands import POST_FIELDS

    result, post = (json.loads((point / name).read_text()) for name in ("result.json", "post.json"))
    proc = _run_without_optimizer(["post", str(point)], cwd=point.parent)
    assert proc.returncode == (0 if post["ok"] else 1), proc.stderr
    assert json.loads((point / "post.json").read_text()) == post
    # the post fields, all three written (the pipeline leaves out a post_error it did not have)
    assert json.loads((point / "result.json").read_text()) == {**result, **{k: result.get(k) for k in POST_FIELDS}}


def test_stages_after_the_optimizer_run_from_the_point_folder_alone(mini_kick_run, tmp_path):
    """post, export, simulate, report and dashboard on a solved point: none builds the problem,
    solves a posture or calls IPOPT, and post finds what the pipeline found."""
    import shutil

    _, out = mini_kick_run
    shutil.copytree(out, tmp_path / "store")
    (point,) = [p for p in (tmp_path / "store").iterdir() if (p / "reference.npz").is_file()]
    _repost_unchanged(point)
    for args, codes in ((["export", str(point), "--format", "csv", "--out", str(tmp_path / "export")], (0,)),
                        (["simulate", str(point), "--no-robustness", "--hold", "0.5",
                          "--out", str(tmp_path / "sim")], (0, 1)),
                        (["report", str(point), "--out", str(tmp_path / "report")], (0,)),
                        (["dashboard", str(point), "--save", str(tmp_path / "kick.rrd"), "--no-robot-3d"], (0,))):
        proc = _run_without_optimizer(args, cwd=tmp_path)
        assert proc.returncode in codes, (args[0], proc.stderr)
    assert (tmp_path / "export" / "reference.csv").is_file() and (tmp_path / "sim" / "simulate.json").is_file()
    assert (tmp_path / "report" / "report.md").is_file() and (tmp_path / "kick.rrd").stat().st_size > 0


def test_post_rerun_from_a_shell_with_threaded_blas_finds_what_the_pipeline_found(mini_kick_run, tmp_path):
    """`python -m motionopt post` with no thread variable set (a user's shell: BLAS on every core)
    writes the pipeline's post.json: the CLI sets the point processes' one-thread BLAS itself."""
    import shutil

    from motionopt.runs.executor import THREAD_VARS

    _, out = mini_kick_run
    shutil.copytree(out, tmp_path / "store")
    (point,) = [p for p in (tmp_path / "store").iterdir() if (p / "reference.npz").is_file()]
    post = json.loads((point / "post.json").read_text())
    env = {k: v for k, v in os.environ.items() if k not in THREAD_VARS}
    proc = subprocess.run([sys.executable, "-m", "motionopt", "post", str(point)], cwd=tmp_path,
                          capture_output=True, text=True, env=env, timeout=900)
    assert proc.returncode == (0 if post["ok"] else 1), proc.stderr
    assert json.loads((point / "post.json").read_text()) == post


def test_post_of_a_carried_object_runs_from_the_point_folder_alone(tmp_path):
    """A mini kick holding an object in its hand (no mini study carries one): `motionopt post`
    rebuilds the robot carrying it from reference.npz's meta.object, without the problem, and
    finds what the pipeline found."""
    import yaml

    from motionopt.model import load_robot
    from motionopt.problem.robot import saved_robot

    study = tmp_path / "held.yaml"
    study.write_text(f"name: held\nextends: {ROOT / 'studies' / 'mini_kick.yaml'}\n"
                     "motion:\n  object: {mass: 0.3, hands: [hand], size: [0.08, 0.08, 0.08]}\n"
                     "exports: {formats: []}\n")
    proc = _run(["run", str(study), "--out", str(tmp_path / "runs")], cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    (point,) = [p for p in (tmp_path / "runs").iterdir() if (p / "reference.npz").is_file()]
    config = yaml.safe_load((point / "config.yaml").read_text())
    carried = saved_robot(config, Reference.load(point / "reference.npz").meta["object"])
    assert carried.total_mass == pytest.approx(load_robot("mini_biped").total_mass + 0.3)
    _repost_unchanged(point)


def test_report_of_the_solved_mini_kick_writes_a_filmstrip_that_moves(mini_kick_run, tmp_path):
    """`motionopt report` on the real mini kick's point (solved, posted, simulated above): its
    filmstrip has no blank frame and the robot changes between consecutive frames."""
    from test_filmstrip import _frames, _gl_problem, _moves, _ref, _report

    problem = _gl_problem()
    if problem:
        pytest.skip(f"no filmstrip on this machine: {problem}")
    proc, out = mini_kick_run
    assert proc.returncode == 0, proc.stderr
    (point,) = [p for p in out.iterdir() if p.is_dir() and not p.name.startswith(".")]
    run = _report([point], tmp_path / "rep")
    assert run.returncode == 0, run.stderr
    from motionopt.dashboard.filmstrip import FRAMES, instants

    cols = len(instants(_ref(point), FRAMES))
    (frames,) = _frames(tmp_path / "rep" / "filmstrip.png", 1, cols)
    assert all(f.std() > 0.02 for f in frames)
    assert max(_moves(frames)) > 0.002
