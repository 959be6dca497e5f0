"""`motionopt dashboard` and `motionopt report` from run folders; user errors in one line."""

import json
import subprocess
import sys

import pytest

from motionopt.cli import main
from motionopt.dashboard.examples import friction_comparison

LONG_WAIT = 300.0  # s: a loaded 2-core machine starts rerun's server in tens of seconds


def wait_for_line(proc, pattern, timeout):
    """The first group of the first stdout line of `proc` matching `pattern`, skipping any other
    line (a first `rerun --serve-web` prints an analytics banner); fails after `timeout` s or
    when the process ends without one."""
    import queue
    import re
    import threading

    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(x) for x in iter(proc.stdout.readline, "")] + [lines.put(None)],
                     daemon=True).start()
    seen = []
    while True:
        line = lines.get(timeout=timeout)
        assert line is not None, f"ended ({proc.poll()}) without the line; stdout: {seen}"
        found = re.search(pattern, line)
        if found:
            return found.group(1)
        seen.append(line)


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
    (["dashboard", "{run}", "--serve", "--web-port", "9091"], "--web-port only goes with --web"),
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
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=LONG_WAIT)
    assert out.stdout.strip() == "[]", out.stderr


@pytest.mark.parametrize("sigint", ["default", "ignored"])
def test_dashboard_web_prints_a_url_and_stays_up_until_ctrl_c(runs, tmp_path, sigint):
    """`motionopt dashboard --web` as a user runs it: the URL on stdout opens the viewer; SIGINT
    (Ctrl-C) ends the command with 130 and takes the server down with it, also when the command
    inherited SIGINT ignored (started in the background of a script: it served forever before)."""
    import os
    import signal
    import socket
    import time
    from urllib.request import urlopen

    def ignore_sigint():
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    def free_port():
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            return s.getsockname()[1]

    grpc_port, web_port = free_port(), free_port()
    proc = subprocess.Popen([sys.executable, "-m", "motionopt", "dashboard", str(runs[0]), "--web", "--bind",
                             f"127.0.0.1:{grpc_port}", "--web-port", str(web_port), "--no-robot-3d"],
                            stdout=subprocess.PIPE, stderr=(tmp_path / "stderr").open("w"), text=True,
                            preexec_fn=ignore_sigint if sigint == "ignored" else None)
    try:
        url = wait_for_line(proc, r"open in a browser: (\S+)", LONG_WAIT)
        assert url.startswith(f"http://127.0.0.1:{web_port}/?url=")
        with urlopen(url, timeout=LONG_WAIT) as page:
            assert page.status == 200
        time.sleep(0.5)
        assert proc.poll() is None  # still serving
        proc.send_signal(signal.SIGINT)
        assert proc.wait(timeout=LONG_WAIT) == 130
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait()
    with socket.socket() as s:  # the rerun server went down with the command
        assert s.connect_ex(("127.0.0.1", web_port)) != 0
