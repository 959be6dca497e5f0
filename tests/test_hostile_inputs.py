"""The hostile-input corpus (hostile_corpus.py): every malformed study or robot file gives its
expected first stderr line and exit code, never a traceback, a hang (> TIME_BUDGET) or > 500 MB.

In-process cases call `motionopt.cli.main` with file descriptor 2 captured (so C++ lines printed by
Pinocchio or urdfdom count too); `isolated` cases run `python -m motionopt` in a subprocess with a
TIME_BUDGET timeout and an address-space cap, and their peak memory is read from the kernel (wait4).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

from hostile_corpus import CASES, Case, Copy, Special

TIME_BUDGET = 120.0  # s per case: a hang, not a loaded machine (in-process cases take well under 1 s)
MEMORY_BUDGET = 500e6  # bytes of peak resident memory per isolated case
ADDRESS_CAP = 4 << 30  # bytes of address space: a missing limit fails fast instead of swapping


def _materialize(case: Case, root: Path) -> None:
    for name, content in case.files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, Copy):
            path.write_bytes(content.source.read_bytes())
        elif isinstance(content, Special):
            if content.kind == "fifo":
                os.mkfifo(path)
            elif content.kind == "reference":  # a small valid reference.npz
                from test_export_data import make_reference

                make_reference(n=21).save(path)
            elif content.kind == "mini_reference":  # a mini_biped motion (Pinocchio, no solve)
                from motionopt.dashboard.examples import friction_comparison
                from motionopt.model import load_robot

                case = friction_comparison(load_robot("mini_biped"), support="right_foot", samples=21,
                                           posture="crouch")[0]
                case.reference.save(path)
            elif content.kind == "dir":
                path.mkdir()
            else:
                path.symlink_to(content.kind)
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")


def _expected(case: Case, root: Path) -> str:
    return case.first.replace("{d}", str(root))


def _check(case: Case, root: Path, code: int, err: str, seconds: float) -> None:
    assert "Traceback" not in err, err
    lines = err.splitlines()
    first = lines[0] if lines else ""
    assert first.startswith(_expected(case, root)), f"first stderr line:\n{first}\nexpected:\n{_expected(case, root)}"
    assert code == case.code, (code, err)
    if case.code == 2:
        assert len(lines) >= 1 and all(line.startswith("motionopt ") for line in lines), err
    assert seconds < TIME_BUDGET, f"took {seconds:.1f} s"


def test_the_corpus_is_large_and_every_invalid_case_fails():
    assert len(CASES) >= 120
    assert len({c.id for c in CASES}) == len(CASES), "case ids must be unique"
    assert all(c.code != 0 for c in CASES if c.first), "a case with an error line must exit non-zero"


def test_every_post_option_a_study_may_set_has_a_value_check():
    import dataclasses

    from motionopt.post.options import CHECKED
    from motionopt.post.options import PostOptions

    settable = {f.name for f in dataclasses.fields(PostOptions)} - {"retime_factors"}
    assert settable == CHECKED, f"post options without a load-time value check: {sorted(settable - CHECKED)}"


IN_PROCESS = [c for c in CASES if not c.isolated]
ISOLATED = [c for c in CASES if c.isolated]


@pytest.mark.parametrize("case", IN_PROCESS, ids=[c.id for c in IN_PROCESS])
def test_in_process(case, tmp_path, monkeypatch, capfd):
    from motionopt.cli import main

    _materialize(case, tmp_path)
    monkeypatch.chdir(tmp_path)
    for key, value in case.env.items():
        monkeypatch.setenv(key, value)
    t0 = time.monotonic()
    code = main(list(case.argv))
    seconds = time.monotonic() - t0
    err = capfd.readouterr().err
    _check(case, tmp_path, code, err, seconds)


# A small launcher between the test and the case: it forks the case (which execs `python -m
# motionopt` under the address-space cap) and writes the case's own peak memory (wait4) to a file.
# Forked straight from pytest, a child's ru_maxrss starts at pytest's resident size (Linux copies
# the high-water mark on fork and keeps it across exec): every isolated case read 552 MB on a
# clean-clone CI run whose pytest process had grown to that, whatever the case did.
LAUNCHER = """
import os, resource, sys
cap, out, argv = int(sys.argv[1]), sys.argv[2], sys.argv[3:]
pid = os.fork()
if pid == 0:
    resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    os.execv(sys.executable, [sys.executable, "-m", "motionopt", *argv])
_, status, usage = os.wait4(pid, 0)
with open(out, "w") as fh:
    fh.write(str(usage.ru_maxrss * 1024))
sys.exit(os.waitstatus_to_exitcode(status))
"""


def run_limited(argv, cwd, env, timeout=TIME_BUDGET) -> tuple[int | None, str, float, int]:
    """(exit code or None on timeout, stderr, seconds, peak resident bytes) of `python -m
    motionopt argv` under the address-space cap; the case's own peak (`LAUNCHER`)."""
    fd, name = tempfile.mkstemp(suffix=".peak")  # outside the case's folder
    os.close(fd)
    peak_file = Path(name)
    proc = subprocess.Popen([sys.executable, "-c", LAUNCHER, str(ADDRESS_CAP), str(peak_file), *argv],
                            cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    chunks: list[bytes] = []
    reader = threading.Thread(target=lambda: chunks.append(proc.stderr.read()), daemon=True)
    reader.start()
    t0 = time.monotonic()
    try:
        code = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        reader.join(5)
        peak_file.unlink()
        return None, b"".join(chunks).decode("utf-8", "replace"), timeout, 0
    seconds = time.monotonic() - t0
    reader.join(5)
    text = peak_file.read_text()
    peak_file.unlink()
    return code, b"".join(chunks).decode("utf-8", "replace"), seconds, int(text) if text else 0


@pytest.mark.parametrize("case", ISOLATED, ids=[c.id for c in ISOLATED])
def test_isolated(case, tmp_path):
    _materialize(case, tmp_path)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p), **case.env)
    code, err, seconds, peak = run_limited(case.argv, tmp_path, env)
    assert code is not None, f"{case.id}: no answer within {TIME_BUDGET} s; stderr: {err[-500:]}"
    _check(case, tmp_path, code, err, seconds)
    assert peak < MEMORY_BUDGET, f"peak memory {peak / 1e6:.0f} MB"
