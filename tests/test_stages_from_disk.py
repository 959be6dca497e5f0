"""Each stage after the optimizer reruns from disk alone (issue 20 item 4): `motionopt post`,
`export`, `simulate` and `dashboard` on a finished point, run in this process with the problem
builder, the posture solver and IPOPT (casadi.nlpsol) made to raise, write their outputs."""

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def solved_point(tmp_path_factory):
    """A finished point of the mini kick (`motionopt run`, its point solved in a point process)."""
    from motionopt.cli import main
    from motionopt.runs.executor import THREAD_VARS

    out = tmp_path_factory.mktemp("runs") / "mini_kick"
    with pytest.MonkeyPatch.context() as mp:
        for var in THREAD_VARS:  # main() sets the one-thread BLAS in os.environ: undone afterwards
            mp.setenv(var, "1")
        assert main(["run", str(ROOT / "studies" / "mini_kick.yaml"), "--out", str(out)]) == 0
    (point,) = [p for p in out.iterdir() if (p / "summary.json").is_file()]
    return point


def test_post_export_simulate_dashboard_never_build_the_problem_or_call_ipopt(solved_point, tmp_path,
                                                                               monkeypatch):
    import casadi

    import motionopt.optimize.posture
    import motionopt.optimize.solve
    import motionopt.problem.build
    from motionopt.cli import main
    from motionopt.runs.executor import THREAD_VARS

    def forbidden(*args, **kwargs):
        raise AssertionError("a stage after the optimizer built the problem or called IPOPT")

    for module, name in ((motionopt.problem.build, "build_problem"), (casadi, "nlpsol"),
                         (motionopt.optimize.posture, "resolve_postures"),
                         (motionopt.optimize.posture, "solve_posture"), (motionopt.optimize.solve, "solve")):
        monkeypatch.setattr(module, name, forbidden)
    for var in THREAD_VARS:
        monkeypatch.setenv(var, "1")
    point = solved_point
    post_before = (point / "post.json").stat().st_ino
    result_before = json.loads((point / "result.json").read_text())

    assert main(["post", str(point)]) in (0, 1)  # 1: a check fails (the verdict, not an error)
    assert (point / "post.json").stat().st_ino != post_before  # written again (atomically)
    assert json.loads((point / "result.json").read_text())["post_ok"] == result_before["post_ok"]

    assert main(["export", str(point), "--format", "csv", "--out", str(tmp_path / "export")]) == 0
    assert (tmp_path / "export" / "reference.csv").is_file()
    assert (tmp_path / "export" / "reference.csv.json").is_file()

    code = main(["simulate", str(point), "--no-robustness", "--hold", "0.5", "--out", str(tmp_path / "sim")])
    report = json.loads((tmp_path / "sim" / "simulate.json").read_text())
    assert code == (0 if report["passed"] else 1)
    assert (tmp_path / "sim" / "simulated.npz").is_file()

    assert main(["dashboard", str(point), "--save", str(tmp_path / "kick.rrd"), "--no-robot-3d"]) == 0
    assert (tmp_path / "kick.rrd").stat().st_size > 0


OPTIMIZE_FROM_DISK = """
import json, sys
from pathlib import Path
from motionopt.optimize.stage import optimize_stage
from motionopt.problem.build import build_problem
from motionopt.study.point import saved_point_config
study = saved_point_config(Path(sys.argv[1]))
out = optimize_stage(build_problem(study.resolved_dict()), study.solver, Path(sys.argv[2])).outcome
print(json.dumps([out.status, out.iterations, out.criterion]))
"""


def test_optimize_verify_dashboard_stages_run_from_a_point_folder(solved_point, tmp_path):
    """The optimize, verify and dashboard stage entry points from what a point folder holds: its
    config.yaml read into the schema once (study.point), the problem built from it, the optimize
    stage from it in a process with the point process's one-thread BLAS (the point's iterations
    and criterion again, a new solution.npz written), the verify stage on the saved solution (the
    summary's violation again), the dashboard stage on the folder (.rrd)."""
    import os
    import subprocess
    import sys

    import numpy as np

    from motionopt.core.phases import Phases
    from motionopt.dashboard.stage import dashboard_stage
    from motionopt.model import load_robot
    from motionopt.motion.solution import Solution
    from motionopt.problem.build import build_problem
    from motionopt.runs.executor import THREAD_VARS
    from motionopt.study.point import saved_point_config
    from motionopt.study.schema import Dashboard
    from motionopt.verify.options import DenseCheck
    from motionopt.verify.stage import verify_stage

    point = solved_point
    study = saved_point_config(point)
    summary = json.loads((point / "summary.json").read_text())
    env = {**os.environ, **{var: "1" for var in THREAD_VARS}}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "toolbox"), *filter(None, [env.get("PYTHONPATH")])])
    proc = subprocess.run([sys.executable, "-c", OPTIMIZE_FROM_DISK, str(point), str(tmp_path)], env=env,
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    status, iterations, criterion = json.loads(proc.stdout.splitlines()[-1])
    assert status == "converged" and (tmp_path / "solution.npz").is_file()
    assert iterations == summary["iterations"]
    assert criterion == pytest.approx(summary["criterion"], rel=1e-9)
    problem = build_problem(study.resolved_dict())

    class Saved:  # what the verify stage reads of a solve: its solution and refinement points
        solution = Solution.load(point / "solution.npz")
        extra_points = None

    disc = study.discretization
    s_con = np.linspace(0.0, 1.0, disc.constraint_points)
    ver = verify_stage(problem, Saved, s_con, DenseCheck(disc.dense_factor, disc.refinement.tolerance),
                       phases=Phases(None))
    assert ver.n_dense == summary["dense_points"]
    assert ver.max_violation == pytest.approx(summary["max_constraint_violation_dense"], rel=1e-6, abs=1e-9)

    rrd = dashboard_stage(tmp_path, [({}, point)], load_robot(study.robot), Dashboard(enabled=True))
    assert rrd == tmp_path / "comparison.rrd" and rrd.stat().st_size > 0
    assert dashboard_stage(tmp_path, [({}, point)], None, study.dashboard) is None  # off in the study
