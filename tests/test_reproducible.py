"""One point, one result, whatever runs it (issue 19, item 5, on the small robot): the mini kick
solved by the real pipeline as a one-point study (one point process, the evaluation threads of
both cores), as the first point of a two-point sweep beside another point (two point processes,
one thread each), on a Dask cluster, and again into a fresh store, gives the same iterations and
the same criterion to 1e-9. The first point of a sweep never warm-starts (runs/runner.py), so
its path is the one-point study's; what could still move it is round-off that depends on the
context (BLAS or evaluation thread counts, the order of the sums), which is what this checks."""

from __future__ import annotations

from pathlib import Path

import pytest

from motionopt.runs.runner import run_study
from motionopt.runs.store import StudyStore
from motionopt.study.loader import load_study

STUDIES = Path(__file__).resolve().parents[1] / "studies"

# the mini kick on a coarser grid, the stages after the dense check off: the optimizer's result
# is the question, in seconds
BASE = f"""\
extends: {STUDIES / 'mini_kick.yaml'}
name: {{name}}
discretization: {{{{integration_points: 31, constraint_points: 9}}}}
post: {{{{enabled: false}}}}
exports: {{{{formats: []}}}}
"""
SWEEP = "sweep:\n  grid: {friction.c_r: [100.0, 60.0]}\n"


def _study(tmp_path: Path, name: str, sweep: str = "") -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(BASE.format(name=name) + sweep, encoding="utf-8")
    return path


def _first_point(out: Path, study) -> dict:
    """iterations and criterion of the study's first point (c_r = 100), from its summary.json."""
    summaries = StudyStore(out).scan()
    summary = summaries[study.points[0].hash]
    assert summary["status"] == "converged", summary.get("status")
    return {"iterations": summary["iterations"], "criterion": summary["criterion"]}


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("reproducible")
    one = load_study(_study(tmp, "alone"))
    two = load_study(_study(tmp, "beside", SWEEP))
    out = {}
    run_study(one, tmp / "alone", workers=1, progress=False)
    out["alone"] = _first_point(tmp / "alone", one)
    run_study(one, tmp / "again", workers=1, progress=False)
    out["again"] = _first_point(tmp / "again", one)
    run_study(two, tmp / "beside", workers=2, progress=False)
    out["beside"] = _first_point(tmp / "beside", two)
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster:
        run_study(two, tmp / "dask", scheduler=cluster.scheduler_address, progress=False)
    out["dask"] = _first_point(tmp / "dask", two)
    return out


@pytest.mark.parametrize("how", ["again", "beside", "dask"])
def test_the_first_point_gives_the_one_point_studys_result(results, how):
    alone, other = results["alone"], results[how]
    assert other["iterations"] == alone["iterations"]
    assert abs(other["criterion"] - alone["criterion"]) <= 1e-9 * max(1.0, abs(alone["criterion"]))
