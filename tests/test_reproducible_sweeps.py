"""A point's result does not depend on scheduling: its warm-start source is fixed by the study (the
nearest earlier point in sweep order, waited for), recorded in summary.json, and 1 worker, 2
workers and a Dask LocalCluster give identical per-point results of real mini_biped solves.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from motionopt.study.loader import load_study
from motionopt.runs.runner import run_study, warm_sources
from motionopt.runs.store import StudyStore
from test_study_fakes import fake_runner

# Three real solves (mini_biped lifts its left foot at mid-motion; about 10 iterations each):
# point 1 (a higher lift) and point 2 (a longer motion) both start from point 0.
SOLVED = """\
name: repro
robot: mini_biped
motion:
  duration: 0.8
  contacts: [right_foot]
  initial_posture: crouch
  free_initial: true   # the crouch is a two-foot posture: on one foot the start is optimized
  final_posture: initial
discretization: {coefficients: 7, integration_points: 21, constraint_points: 7, refinement: {enabled: false}}
friction: {enabled: false}
criteria: [{type: energy}]
constraints:
  - {type: joint_limits}
  - {type: body_position, name: lift, frame: left_sole, at: 0.5, position: [0, 0, 0.03], axes: z}
solver: {max_iter: 100, compile: true, time_limit: 300}
post: {enabled: false}
exports: {formats: []}
sweep:
  zip:
    constraints.lift.position: [[0, 0, 0.02], [0, 0, 0.04], [0, 0, 0.02]]
    motion.duration: [0.8, 0.8, 1.0]
"""

# fields that say when, where and how fast, not what was computed
VOLATILE = {"wall_seconds", "started", "finished", "host", "checksum", "files", "total_seconds",
            "solve_seconds", "build_seconds", "runner_warm_start", "timing", "phases"}


def _results(out):
    store = StudyStore(out)
    return {h: {k: v for k, v in s.items() if k not in VOLATILE}
            for h, s in ((h, store.read_summary(h)) for h in store.point_hashes()) if s is not None}


def test_warm_sources_are_the_nearest_earlier_points(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(SOLVED)
    study = load_study(path)
    assert warm_sources(study) == {0: None, 1: 0, 2: 0}
    grid = SOLVED.split("sweep:")[0] + "sweep: {grid: {friction.c_r: [10, 1000, 100]}}\n"
    path.write_text(grid)
    assert warm_sources(load_study(path)) == {0: None, 1: 0, 2: 0}  # 100 is nearer to 10 than to 1000
    path.write_text(grid.replace("time_limit: 300}", "time_limit: 300, warm_start: none}"))
    assert set(warm_sources(load_study(path)).values()) == {None}


def test_the_schedule_never_changes_which_point_a_point_starts_from(tmp_path):
    """Fake points, 1 and 3 workers: the same sources, each waited for (with 3 workers the old
    rule started points 1 and 2 with point 0, cold)."""
    text = SOLVED.split("sweep:")[0] + "sweep: {grid: {friction.c_r: [1, 2, 3, 4, 5, 6]}}\n"
    path = tmp_path / "s.yaml"
    path.write_text(text)
    study = load_study(path)
    expected = {p.hash: (study.points[s].hash if s is not None else None) for p, s in
                zip(study.points, warm_sources(study).values())}
    got = []
    for workers in (1, 3):
        out = tmp_path / f"w{workers}"
        report = run_study(study, out, runner=fake_runner, workers=workers, progress=False)
        assert report.exit_code == 0
        got.append({h: (s["warm_start"], s["warm_start_source"]) for h, s in report.records.items()})
        for digest, source in expected.items():
            rec = report.records[digest]
            assert rec["warm_start"] == source == rec["warm_start_source"]
            if source is not None:  # the source had finished when the point started
                assert rec["received_warm_start"] == str((out / source).resolve())
                assert json.loads((out / source / "summary.json").read_text())["finished"] <= rec["started"]
    assert got[0] == got[1]


def test_one_worker_two_workers_and_dask_give_identical_point_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    assert distributed
    path = tmp_path / "repro.yaml"
    path.write_text(SOLVED)
    study = load_study(path)
    runs = {"1 worker": dict(workers=1), "2 workers": dict(workers=2), "dask": dict(dask_local=2)}
    results = {}
    for name, how in runs.items():
        out = tmp_path / name.replace(" ", "_")
        report = run_study(study, out, progress=False, **how)
        assert report.exit_code == 0, {h: r.get("error") for h, r in report.records.items()}
        results[name] = (out, _results(out))
    (out1, first) = results["1 worker"]
    assert sorted(first) == sorted(p.hash for p in study.points)
    statuses = [first[p.hash]["status"] for p in study.points]
    assert statuses == ["converged"] * 3, statuses
    p0, p1, p2 = (p.hash for p in study.points)
    assert first[p1]["warm_start"] == first[p2]["warm_start"] == p0 and first[p0]["warm_start"] is None
    for name, (out, other) in results.items():
        for digest in first:
            differ = sorted(k for k in set(first[digest]) | set(other[digest])
                            if first[digest].get(k) != other[digest].get(k))
            assert not differ, (name, digest, {k: (first[digest].get(k), other[digest].get(k)) for k in differ})
        for digest in first:  # the optimized coefficients bit for bit
            a = np.load(out1 / digest / "solution.npz")["x"]
            b = np.load(out / digest / "solution.npz")["x"]
            assert np.array_equal(a, b), (name, digest)
