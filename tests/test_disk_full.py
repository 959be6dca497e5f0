"""A full disk: a sweep whose result store fills a small tmpfs ends with one line naming a path and
exit 1, loses no finished point, and the next run (with space again) finishes the rest without
solving a finished point twice.

Needs `mount -t tmpfs` (root in the test machine's container); skipped with the reason otherwise.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from motionopt.runs.store import StudyStore

FAKES = "test_study_fakes"

STUDY = """\
name: disk
robot: mini_biped
motion: {duration: 0.8, contacts: [right_foot], initial_posture: crouch}
criteria: [{type: energy}]
description: '%d'
solver: {time_limit: 60}
sweep: {grid: {friction.c_r: [1, 2, 3, 4, 5, 6, 7, 8]}}
"""


@pytest.fixture
def disk(tmp_path):
    """A 1 MiB tmpfs at tmp_path/disk (unmounted afterwards)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    if os.geteuid() != 0:
        pytest.skip("needs root to mount a tmpfs (a small full disk)")
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip() or proc.returncode}")
    try:
        yield mount
    finally:
        subprocess.run(["umount", "-l", str(mount)], capture_output=True)


def _resize(mount: Path, size: str) -> None:
    subprocess.run(["mount", "-o", f"remount,size={size}", str(mount)], check=True, capture_output=True)


def _run(study: Path, out: Path, calls: Path, *extra):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p),
               MOTIONOPT_TEST_CALLS=str(calls))
    return subprocess.run([sys.executable, "-m", "motionopt", "run", str(study), "--out", str(out),
                           "--runner", f"{FAKES}:disk_runner", "--quiet", *extra],
                          env=env, capture_output=True, text=True, timeout=300)


def _finished(out: Path) -> dict:
    store = StudyStore(out)
    states = {h: store.inspect(h) for h in store.point_hashes()}
    assert not [h for h, st in states.items() if st.kind == "corrupt"], states
    return {h: (out / h / "summary.json").read_text() for h, st in states.items() if st.finished}


def _one_line_errors(stderr: str) -> list[str]:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert "Traceback" not in stderr, stderr
    assert lines and all(ln.startswith("motionopt run: ") for ln in lines), stderr
    return lines


def test_a_sweep_that_fills_the_disk_stops_with_one_line_and_loses_nothing(disk, tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text(STUDY % 200)  # 8 points x 200 kB: about 4 fit in 1 MiB
    out, calls = disk / "store", tmp_path / "calls.log"
    proc = _run(study, out, calls, "--workers", "1")
    assert proc.returncode == 1, proc.stderr
    lines = _one_line_errors(proc.stderr)
    assert lines[-1].startswith(f"motionopt run: error: {out}/") and "No space left on device" in lines[-1]
    finished = _finished(out)
    assert 1 <= len(finished) < 8

    status = subprocess.run([sys.executable, "-m", "motionopt", "status", str(out), "--json"],
                            capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    assert status.returncode == 0 and json.loads(status.stdout)["counts"]["converged"] == len(finished)

    _resize(disk, "8m")  # space again: the next run finishes the sweep
    again = _run(study, out, calls, "--workers", "2")
    assert again.returncode == 0, again.stderr
    after = _finished(out)
    assert len(after) == 8
    for digest, text in finished.items():
        assert after[digest] == text  # not solved again
    solved = calls.read_text().split()
    assert all(solved.count(d) == 1 for d in finished)


def test_a_disk_full_before_the_run_starts_is_one_line(disk, tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text(STUDY % 1)
    filler = disk / "filler"
    with open(filler, "wb") as fh:  # fill the disk to the last byte
        try:
            while True:
                fh.write(b"\0" * 65536)
        except OSError:
            pass
    proc = _run(study, disk / "store", tmp_path / "calls.log")
    assert proc.returncode == 1, proc.stderr
    (line,) = _one_line_errors(proc.stderr)
    assert line.startswith(f"motionopt run: error: {disk}/store") and "No space left on device" in line
    filler.unlink()
    assert _run(study, disk / "store", tmp_path / "calls.log").returncode == 0
    assert len(_finished(disk / "store")) == 8


def test_an_export_to_a_full_disk_is_one_line(disk, tmp_path):
    from test_export_data import make_reference

    ref = make_reference(n=2001)
    ref.save(tmp_path / "reference.npz")
    filler = disk / "filler"
    with open(filler, "wb") as fh:
        try:
            while True:
                fh.write(b"\0" * 65536)
        except OSError:
            pass
    proc = subprocess.run([sys.executable, "-m", "motionopt", "export", str(tmp_path / "reference.npz"),
                           "--out", str(disk / "export")], capture_output=True, text=True,
                          env=dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p)))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"motionopt export: error: {disk}/export") and "No space left on device" in line
    assert not [p for p in (disk / "export").rglob("*") if p.is_file()] if (disk / "export").exists() else True
