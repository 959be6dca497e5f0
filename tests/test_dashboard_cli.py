"""`motionopt dashboard` and `motionopt report` from run folders; user errors in one line."""

import json
import subprocess
import sys

import pytest

from motionopt.cli import main
from motionopt.dashboard.examples import friction_comparison


@pytest.fixture(scope="module")
def runs(mini_biped, tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    out = []
    for name, case in zip(("swing_fr", "swing_nofr"),
                          friction_comparison(mini_biped, support="left_foot", samples=21,
                                              posture="crouch")):
        folder = root / name
        folder.mkdir()
        case.reference.save(folder / "reference.npz")
        (folder / "summary.json").write_text(json.dumps({"status": "converged"}))
        out.append(folder)
    return out


def test_dashboard_save(runs, tmp_path, capsys):
    out = tmp_path / "cmp.rrd"
    code = main(["dashboard", str(runs[0]), str(runs[1] / "reference.npz"), "--labels",
                 "friction on", "friction off", "--save", str(out), "--no-robot-3d"])
    assert code == 0 and out.stat().st_size > 0
    assert capsys.readouterr().out.startswith(f"wrote {out} (2 cases)")
    from motionopt.dashboard.rerun_dashboard import read_rrd

    content = read_rrd(out)
    assert "/cases/friction_on/q/left_knee" in content
    assert "/cases/friction_off/q/left_knee" in content


def test_report_command(runs, tmp_path):
    code = main(["report", *map(str, runs), "--out", str(tmp_path / "rep")])
    assert code == 0
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "swing_fr" in md and "swing_nofr" in md and "converged" in md


@pytest.mark.parametrize("argv, message", [
    (["dashboard", "{missing}", "--save", "x.rrd"], "no such run folder"),
    (["dashboard", "{run}", "--labels", "a", "b", "--save", "x.rrd"], "2 labels for 1 results"),
    (["dashboard", "{run}", "--robot", "rotor", "--save", "x.rrd"], "not 'rotor'"),
    (["dashboard", "{run}", "--save", "x.rrd", "--bind", "0.0.0.0"], "--bind only goes with"),
    (["report", "{empty}", "--out", "rep"], "no reference.npz"),
    (["dashboard", "{run}", "--robot", "no_such_robot", "--save", "x.rrd"], "unknown robot"),
])
def test_user_errors_are_one_line(runs, tmp_path, capsys, argv, message):
    (tmp_path / "empty").mkdir()
    values = {"missing": str(tmp_path / "missing"), "run": str(runs[0]),
              "empty": str(tmp_path / "empty")}
    argv = [a.format(**values) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_help_does_not_import_rerun_or_matplotlib():
    code = ("import sys; from motionopt.cli import build_parser; build_parser(); "
            "print(sorted(m for m in ('rerun', 'matplotlib', 'pinocchio') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "[]", out.stderr
