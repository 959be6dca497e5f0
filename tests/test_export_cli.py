"""`motionopt export RESULT --format ...`: thin CLI over export_reference, one-line user errors."""

from __future__ import annotations

import subprocess
import sys
import zipfile

import pytest

from motionopt.cli import main
from motionopt.export.tables import read_csv
from test_export_data import make_reference


@pytest.fixture
def run_dir(tmp_path):
    run = tmp_path / "run"
    make_reference(n=21, duration=1.0).save(run / "reference.npz")
    return run


def test_help_is_instant_and_lists_the_options():
    code = ("import sys, motionopt.cli as c; c.main(['export', '--help'])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert "--format" in out.stdout and "--source-only" in out.stdout and "--interpolation" in out.stdout
    heavy = ("fmpy", "motionopt.export.tables", "motionopt.export.openhrp", "motionopt.export.resample",
             "motionopt.export.fmu.build", "motionopt.export.fmu.description")
    probe = f"import sys, motionopt.export.commands; print(sorted(m for m in {heavy!r} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "[]"  # argparse only at import


def test_run_folder_default_out_and_csv(run_dir, capsys):
    assert main(["export", str(run_dir), "--format", "csv"]) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(run_dir / "export" / "reference.csv"), str(run_dir / "export" / "reference.csv.json")]
    assert read_csv(run_dir / "export" / "reference.csv").equals(make_reference(n=21, duration=1.0))


def test_npz_path_several_formats_and_options(run_dir, tmp_path, monkeypatch):
    monkeypatch.setenv("MOTIONOPT_CACHE_DIR", str(tmp_path / "cache"))
    out = tmp_path / "out"
    assert main(["export", str(run_dir / "reference.npz"), "--format", "openhrp", "--format", "fmu3",
                 "--out", str(out), "--rate", "40", "--interpolation", "linear", "--end", "loop",
                 "--source-only", "--name", "kick"]) == 0
    assert (out / "kick.pos").is_file() and (out / "kick.openhrp.json").is_file()
    with zipfile.ZipFile(out / "kick_fmi3.fmu") as zf:
        xml = zf.read("modelDescription.xml").decode()
        assert not any(n.startswith("binaries/") for n in zf.namelist())
    assert 'name="end_behaviour"' in xml and 'start="2"' in xml  # loop is the default start value
    assert len((out / "kick.pos").read_text().splitlines()) == 41  # 1 s at 40 Hz


@pytest.mark.parametrize("argv, message", [
    (["export", "{tmp}/nothing"], "no such run folder"),
    (["export", "{tmp}"], "no reference.npz"),
    (["export", "{tmp}/bad.npz"], "not a motionopt reference file"),
    (["export", "{run}", "--rate", "-1"], "rate"),
])
def test_user_errors_are_one_line_exit_2(run_dir, tmp_path, capsys, argv, message):
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    argv = [a.format(tmp=tmp_path, run=run_dir) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("motionopt export: error:") and message in err and "\n" not in err


def test_unknown_format_is_an_argparse_error(run_dir):
    with pytest.raises(SystemExit) as exc:
        main(["export", str(run_dir), "--format", "xls"])
    assert exc.value.code == 2
