"""Corrupt result stores: a truncated or bit-flipped file of each kind, a summary.json of the wrong
shape. Each is reported by `status` as corrupt (naming the file), never crashes `compare`, a
later run, a warm start, `export`, `report` or `dashboard`, and the next run solves that point
again and only that point.

The points are written by `test_study_fakes.files_runner`: real solution.npz / reference.npz files
(a fitted Solution, a Pinocchio reference of mini_biped) without solving.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from motionopt.cli import main
from motionopt.study.loader import load_study
from motionopt.runs.runner import run_study
from motionopt.runs.store import StudyStore
from test_study_fakes import files_runner

STUDY = """\
name: faults
robot: mini_biped
motion: {duration: 0.8, contacts: [right_foot], initial_posture: crouch}
criteria: [{type: energy}]
solver: {time_limit: 60}
sweep: {grid: {friction.c_r: [10, 100]}}
"""


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    root = tmp_path_factory.mktemp("faults")
    (root / "study.yaml").write_text(STUDY)
    study = load_study(root / "study.yaml")
    report = run_study(study, root / "store", runner=files_runner, workers=2, progress=False)
    assert report.exit_code == 0
    return root, study


@pytest.fixture
def store(pristine, tmp_path):
    root, study = pristine
    shutil.copytree(root / "store", tmp_path / "store")
    return tmp_path / "store", study


def _cli(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def _calls(store: Path) -> list[str]:
    path = store / "calls.log"
    return path.read_text().split() if path.exists() else []


def truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])


def bitflip(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x10
    path.write_bytes(bytes(data))


def wrong_index(path: Path) -> None:
    data = json.loads(path.read_text())
    data["index"] = "0"
    path.write_text(json.dumps(data))


def not_an_object(path: Path) -> None:
    path.write_text("[1, 2]")


FILES = ["solution.npz", "reference.npz", "post.json", "config.yaml", "motion.json"]
FAULTS = [(f, damage) for f in FILES for damage in (truncate, bitflip)] + [
    ("summary.json", truncate), ("summary.json", bitflip), ("summary.json", wrong_index),
    ("summary.json", not_an_object)]


@pytest.mark.parametrize("name,damage", FAULTS, ids=[f"{n}-{d.__name__}" for n, d in FAULTS])
def test_a_damaged_file_is_reported_then_solved_again(store, name, damage, capsys):
    out, study = store
    victim, other = study.points[0].hash, study.points[1].hash
    before_other = (out / other / "summary.json").read_text()
    damage(out / victim / name)

    code, text, _ = _cli(capsys, "status", out, "--json")
    info = json.loads(text)
    assert code == 0 and info["counts"]["corrupt"] == 1 and info["counts"]["converged"] == 1
    (item,) = info["corrupt"]
    assert item["hash"] == victim and name in item["problem"], item
    code, text, _ = _cli(capsys, "status", out)
    assert f"{victim}: corrupt (" in text and "solved again by the next run" in text

    code, text, _ = _cli(capsys, "compare", out, "--json")
    assert code == 0 and [row["hash"] for row in json.loads(text)] == [other]

    calls = len(_calls(out))
    report = run_study(study, out, runner=files_runner, workers=1, progress=False)
    assert report.exit_code == 0 and list(report.corrupt) == [victim] and report.ran == [victim]
    assert len(_calls(out)) == calls + 1
    assert (out / other / "summary.json").read_text() == before_other  # never solved again
    code, text, _ = _cli(capsys, "status", out, "--json")
    assert json.loads(text)["counts"]["converged"] == 2


def test_the_run_line_names_the_corrupt_point(store, capsys):
    out, study = store
    truncate(out / study.points[0].hash / "reference.npz")
    code, _, err = _cli(capsys, "run", Path(study.path), "--out", out, "--runner",
                        "test_study_fakes:files_runner", "--quiet", "--workers", "1")
    assert code == 0
    assert err.splitlines()[0].startswith(f"motionopt run: point {study.points[0].hash}: was corrupt "
                                          "(reference.npz: content differs from its checksum")


@pytest.mark.parametrize("damage", [truncate, bitflip])
def test_export_report_and_dashboard_of_a_corrupt_reference_are_one_line(store, damage, capsys, tmp_path):
    out, study = store
    folder = out / study.points[0].hash
    damage(folder / "reference.npz")
    for argv in (["export", folder, "--out", tmp_path / "x"],
                 ["report", folder, "--out", tmp_path / "r"],
                 ["dashboard", folder, "--save", tmp_path / "d.rrd"]):
        code, _, err = _cli(capsys, *argv)
        assert code == 2 and len(err.splitlines()) == 1, err
        assert f"{folder / 'reference.npz'}: corrupt: its content differs from the checksum" in err
    # the same file outside a store (no summary.json beside it): zip and numpy find the damage
    loose = tmp_path / "loose.npz"
    shutil.copy(folder / "reference.npz", loose)
    code, _, err = _cli(capsys, "export", loose, "--out", tmp_path / "y")
    if damage is truncate:
        assert code == 2 and "not a motionopt reference file (" in err


def test_a_corrupt_summary_in_the_store_never_crashes_a_run_of_another_study(store, capsys):
    out, study = store
    foreign = out / "0123456789ab"
    foreign.mkdir()
    (foreign / "summary.json").write_text(json.dumps({"hash": "0123456789ab", "status": "converged",
                                                      "index": "0", "overrides": []}))
    truncate(out / study.points[1].hash / "summary.json")
    report = run_study(study, out, runner=files_runner, workers=1, progress=False)
    assert report.exit_code == 0 and report.ran == [study.points[1].hash]
    rows = (out / "summary.csv").read_text().splitlines()
    assert len(rows) == 3  # header + the two points; the foreign corrupt one left out
    code, text, _ = _cli(capsys, "status", out, "--json")
    assert code == 0 and json.loads(text)["other"] == ["0123456789ab"]


def test_changed_exports_are_reported_but_the_point_is_kept(store, capsys):
    out, study = store
    victim = study.points[0].hash
    (out / victim / "export" / "motion.csv").write_text("rewritten\n")
    code, text, _ = _cli(capsys, "status", out, "--json")
    info = json.loads(text)
    assert info["counts"]["converged"] == 2 and info["counts"]["corrupt"] == 0
    assert info["exports_changed"] == [{"hash": victim, "problem": "export/motion.csv: content differs from "
                                                                  "its checksum (truncated or modified)"}]
    report = run_study(study, out, runner=files_runner, workers=1, progress=False)
    assert report.ran == []


@pytest.mark.parametrize("damage", [truncate, bitflip])
def test_a_corrupt_warm_start_source_means_a_cold_start(store, damage):
    """optimize.warm.warm_start_x: a damaged or unfitting solution.npz is a cold start with a reason."""
    from motionopt.optimize.warm import warm_start_x
    from motionopt.problem.build import build_problem

    from optim_cases import study_config

    out, study = store
    problem = build_problem(study_config("mini_kick"))
    good = out / study.points[1].hash
    x, error = warm_start_x(problem, good)
    assert error is None and x.shape == (problem.layout.n_x,)
    damage(out / study.points[0].hash / "solution.npz")
    x, error = warm_start_x(problem, out / study.points[0].hash)
    assert x is None and "solution.npz: corrupt" in error
    x, error = warm_start_x(problem, out / "no_such_point")
    assert x is None and "solution file not found" in error


H = "0123456789ab"
ODD_STORES = {
    "study.json a list": {"study.json": "[1, 2]"},
    "study.json points of strings": {"study.json": '{"study": "x", "points": ["a", "b"]}'},
    "study.json study a number": {"study.json": '{"study": 3, "points": []}', f"{H}/x": ""},
    "study.json not JSON": {"study.json": "{", f"{H}/x": ""},
    "summary.json a directory": {f"{H}/summary.json/x": ""},
    "summary.json binary": {f"{H}/summary.json": b"\xff\xfe\x00"},
    "summary.json status unknown": {f"{H}/summary.json": '{"hash": "%s", "status": "great"}' % H},
    "summary.json hash of another point": {f"{H}/summary.json": '{"hash": "ffffffffffff", "status": "converged"}'},
    "summary.json criteria a list": {f"{H}/summary.json": '{"hash": "%s", "status": "converged", '
                                                           '"criteria": [1]}' % H},
    "summary.json files a list": {f"{H}/summary.json": '{"hash": "%s", "status": "converged", "files": []}' % H},
    "summary.json iterations a string": {f"{H}/summary.json": '{"hash": "%s", "status": "converged", '
                                                                '"iterations": "12"}' % H},
    "summary.json a file it vouches for is gone": {
        f"{H}/summary.json": '{"hash": "%s", "status": "converged", "files": {"solution.npz": "00"}}' % H},
    "a point folder that is a file": {H: "x", "study.json": '{"study": "x", "points": [{"hash": "%s"}]}' % H},
    "a lock with garbage": {".lock": "not a pid", f"{H}/x": ""},
}


@pytest.mark.parametrize("name", sorted(ODD_STORES))
def test_odd_stores_never_crash_status_or_compare(name, tmp_path, capsys):
    root = tmp_path / "store"
    for rel, content in ODD_STORES[name].items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
    for command in ("status", "compare"):
        code, out, err = _cli(capsys, command, root, "--json")
        assert code in (0, 2), (command, code, err)
        if code == 2:
            assert len(err.splitlines()) == 1 and err.startswith(f"motionopt {command}: error: "), err
        else:
            data = json.loads(out)
            if command == "status" and (root / H).is_dir():
                assert H in [c["hash"] for c in data["corrupt"]] + data["unfinished"] + data["other"]
