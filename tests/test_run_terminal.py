"""`motionopt run` as a user sees it in a terminal (a pseudo-terminal here): every phase says what
it does as it starts, and the last lines say where the result is, how it went and what to run
next. The events are tested, not the time between them (CI machines are loaded)."""

import os
import pty
import re
import select
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
STUDY = f"""\
name: mini_kick_terminal
extends: {REPO / 'studies' / 'mini_kick.yaml'}
solver: {{compile: true}}
"""


def run_in_pty(args, cwd, timeout=900) -> tuple[int, str]:
    """(exit code, everything the terminal received) of `motionopt args` in a pseudo-terminal."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "motionopt", *args], cwd=cwd, stdin=slave,
                            stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    out = b""
    while True:
        ready, _, _ = select.select([master], [], [], timeout)
        if not ready:
            proc.kill()
            raise AssertionError(f"no output for {timeout} s:\n{out.decode(errors='replace')}")
        try:
            chunk = os.read(master, 65536)
        except OSError:  # EIO: the child side closed
            chunk = b""
        if not chunk:
            break
        out += chunk
    os.close(master)
    return proc.wait(), out.decode("utf-8", "replace")


def screen_lines(text: str) -> list[str]:
    """Every line or redrawn status line the terminal showed, stripped."""
    return [ln.strip() for ln in re.split(r"[\r\n]", text) if ln.strip()]


@pytest.fixture(scope="module")
def terminal_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("terminal")
    (work / "study.yaml").write_text(STUDY, encoding="utf-8")
    code, text = run_in_pty(["run", "study.yaml"], cwd=work)
    return code, screen_lines(text), work


def _first(lines, pattern) -> int:
    for i, line in enumerate(lines):
        if re.search(pattern, line):
            return i
    raise AssertionError(f"no line matching {pattern!r} in:\n" + "\n".join(lines))


def test_every_phase_announces_itself_as_it_starts(terminal_run):
    code, lines, _ = terminal_run
    assert code == 0, "\n".join(lines)
    order = [r"^build: the optimization problem of robot mini_biped",
             r"^solve: one IPOPT solve",
             r"^compile(: | \d+/\d+: )",
             r"^solve: IPOPT on \d+ variables and \d+ constraints, from the default guess",
             r"\| iter \d+ obj \S+ viol",                     # live iterations, in the status line
             r"^dense check: \d+ points .* with Pinocchio",
             r"^dense check: worst violation",
             r"^reference: the motion at 200 Hz",
             r"^post: checks against the robot's limits",
             r"^post: (ok|FAILED)",
             r"^export: csv into export/"]
    where = [_first(lines, p) for p in order]
    assert where == sorted(where), list(zip(order, where))
    # the compile says it happens once per machine, then counts the files k/n
    compile_lines = [ln for ln in lines if ln.startswith("compile")]
    assert "once per machine" in compile_lines[0]
    counted = [re.match(r"compile (\d+)/(\d+): ", ln) for ln in compile_lines[1:]]
    if compile_lines[0].startswith("compile: none needed"):
        assert not any(counted)
    else:  # a cold cache on this machine: every file is counted up to n/n
        done = [(int(m.group(1)), int(m.group(2))) for m in counted if m]
        assert done and len({n for _, n in done}) == 1 and max(k for k, _ in done) == done[0][1]


def test_the_status_line_says_what_the_point_does(terminal_run):
    _, lines, _ = terminal_run
    status = [ln for ln in lines if ln.startswith("[mini_kick_terminal] 0/1 done, 1 running")]
    assert any(re.search(r"\| .*iter\s+\d+", ln) for ln in status)  # the running point's iteration
    # and the phase it is in: which phases a once-a-second status line catches depends on the
    # machine's load (a warm build, compile and solve announcement can each last under a second,
    # and a CI run on a loaded machine caught none of those three), so any named phase counts
    phase = r"\| (postures|build|compile|solve|dense check|reference|post|export|simulate)\b"
    assert any(re.search(phase, ln) for ln in status)


def test_final_lines_name_the_folder_status_criterion_and_post_verdict(terminal_run):
    code, lines, work = terminal_run
    i = _first(lines, r"^mini_kick_terminal: 1 point: 1 converged \(1 solved now, 0 already finished\)")
    point = re.match(r"(runs/mini_kick_terminal/[0-9a-f]{12})\s+converged\s+criterion (\S+)\s+(\S+)\s+post (.*)$",
                     lines[i + 1])
    assert point, lines[i + 1]
    folder = work / point.group(1)
    assert (folder / "summary.json").is_file()
    import json

    summary = json.loads((folder / "summary.json").read_text())
    assert float(point.group(2)) == pytest.approx(summary["criterion"], rel=1e-5)
    verdict = point.group(4)
    assert verdict == ("ok" if summary["post_ok"] else f"FAILED: {summary['post_failure']}")
    assert summary["phases"].keys() >= {"build", "solve", "dense_check", "reference", "post", "export"}
    assert lines[i + 2] == "table: runs/mini_kick_terminal/summary.csv"
    nxt = lines[lines.index("next:") + 1:]
    assert "motionopt status runs/mini_kick_terminal" in nxt
    assert "motionopt report runs/mini_kick_terminal/*/ --out reports/mini_kick_terminal" in nxt
    assert "motionopt dashboard runs/mini_kick_terminal/*/ --save reports/mini_kick_terminal.rrd" in nxt
    # the next commands work as printed (the cheap ones)
    status = subprocess.run([sys.executable, "-m", "motionopt", "status", "runs/mini_kick_terminal"],
                            cwd=work, capture_output=True, text=True, timeout=600)
    assert status.returncode == 0 and "1 converged" in status.stdout
    assert "post-processing: 1 " + ("ok" if summary["post_ok"] else "failed") in status.stdout
    compare = next(ln for ln in nxt if ln.startswith("motionopt compare"))
    proc = subprocess.run([sys.executable, "-m", *compare.split()], cwd=work, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    header, row = proc.stdout.splitlines()[:2]
    assert header.split()[-1] == "post_ok" and row.split()[-1] == str(summary["post_ok"]).lower()


# ---- the same events, unit by unit -------------------------------------------------------------


class _Terminal:
    """A stream that says it is a terminal (the status line is redrawn with \\r)."""

    def __init__(self):
        import io

        self.buf = io.StringIO()

    def isatty(self):
        return True

    def write(self, text):
        self.buf.write(text)

    def flush(self):
        pass

    def lines(self):
        return screen_lines(self.buf.getvalue())


class _Point:
    def __init__(self, digest, overrides=None):
        self.hash, self.overrides = digest, overrides or {}
        self.label = ", ".join(f"{k}={v}" for k, v in self.overrides.items())


class _Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_running_points_show_their_phase_and_iterations_side_by_side():
    from motionopt.runs.progress import Progress

    term, clock = _Terminal(), _Clock()
    prog = Progress("sweep", 2, stream=term, clock=clock, capacity=2)
    a, b = _Point("aaaaaaaaaaaa", {"friction.enabled": True}), _Point("bbbbbbbbbbbb", {"friction.enabled": False})
    prog.start()
    prog.started(a)
    prog.started(b)
    prog.point_lines(a, ["build: the problem", "solve [c_r=30]: IPOPT on 121 variables",
                         "[c_r=30] iter    3  objective  5.2e+01  max violation 1.0e-02    0.4 s"])
    prog.point_lines(b, ["compile: 8 files of generated C, once per machine",
                         "compile 2/8: still compiling mo_hess_local 40 s"])
    clock.now = 3.0
    prog.tick()
    lines = term.lines()
    # phase announcements stay on screen, labelled by point; heartbeats and iterations do not
    assert "aaaaaaaaaaaa: build: the problem" in lines
    assert "bbbbbbbbbbbb: compile: 8 files of generated C, once per machine" in lines
    assert not any(ln.startswith("aaaaaaaaaaaa: [c_r=30] iter") for ln in lines)
    last = lines[-1]
    assert last.startswith("[sweep] 0/2 done, 2 running, 0 failed, elapsed 3s")
    assert "aaaaaa: [c_r=30] iter 3 obj 5.2e+01 viol 1.0e-02" in last
    assert "bbbbbb: compile 2/8: still compiling mo_hess_local 40 s" in last


def test_logs_get_phase_lines_at_once_and_iterations_every_10_s():
    import io

    from motionopt.runs.progress import Progress

    stream, clock = io.StringIO(), _Clock()
    prog = Progress("one", 1, stream=stream, clock=clock)
    p = _Point("cccccccccccc")
    prog.start()
    prog.started(p)
    prog.point_lines(p, ["dense check: 121 points", "iter 1  objective 1", "iter 2  objective 2"])
    clock.now = 5.0
    prog.point_lines(p, ["iter 3  objective 3"])          # < 10 s after the last one shown: not shown
    clock.now = 11.0
    prog.point_lines(p, ["iter 4  objective 4"])
    text = stream.getvalue().splitlines()
    assert text == ["[one] 1 point to run", "  dense check: 121 points", "  iter 2 objective 2",
                    "  iter 4 objective 4"]
    prog.point_lines(p, ["iter   12  objective  5.2e+01  max violation 1.0e-02    0.4 s"])
    clock.now = 30.0
    prog.point_lines(p, ["[round 1] iter   12  objective  5.2e+01  max violation 1.0e-02    0.4 s"])
    assert stream.getvalue().splitlines()[-1] == "  [round 1] iter 12 obj 5.2e+01 viol 1.0e-02"


def test_eta_counts_parallel_points_and_what_running_ones_have_left():
    import io

    from motionopt.runs.progress import Progress, estimate_eta

    clock = _Clock()
    prog = Progress("four", 4, stream=io.StringIO(), clock=clock, capacity=2)
    pts = [_Point(c * 12) for c in "abcd"]
    prog.started(pts[0])
    prog.started(pts[1])
    assert prog.eta() is None                  # nothing finished: no estimate
    clock.now = 10.0
    prog.running -= 1
    prog.finished(pts[0], {"status": "converged", "wall_seconds": 10.0})
    prog.started(pts[2])
    clock.now = 12.0
    # b (12 s in) is due, c has 8 s left, d queues on the first free slot: 0 + 10 s
    assert prog.eta() == pytest.approx(10.0)
    assert "ETA 10s" in prog.line()
    # the previous estimate (remaining points / rate since the start) said 3 / (1 / 12 s) = 36 s
    assert estimate_eta([10.0], [], 0, 2) == 0.0
    assert estimate_eta([10.0], [11.0, 12.0], 0, 2) is None  # overdue points: no estimate, not "0s"
    # mean 15 s: the running point has 10 s left, the idle slot takes one (15 s), then the other
    # queues behind the running one (10 + 15 s)
    assert estimate_eta([10.0, 20.0], [5.0], 2, 2) == pytest.approx(25.0)


def test_compile_counts_files_and_says_once_per_machine(tmp_path, monkeypatch):
    import io
    import time

    import casadi as ca

    from motionopt.optimize import compiled

    monkeypatch.setenv("MOTIONOPT_CACHE_DIR", str(tmp_path / "cache"))
    real = compiled._build

    def slow_build(path, source, opt, verbose=False):  # long enough for a heartbeat line
        time.sleep(0.3)
        real(path, source, opt, verbose=verbose)

    monkeypatch.setattr(compiled, "_build", slow_build)
    x = ca.SX.sym("x", 2)
    todo = []
    for name, expr in (("mo_test_sin", ca.sin(x)), ("mo_test_sq", x * x), ("mo_test_exp", ca.exp(x))):
        source = compiled.generate([ca.Function(name, [x], [expr])])
        todo.append((compiled.library_path(name, source), source))
    stream = io.StringIO()
    built = compiled.build_libraries(todo, workers=2, progress=stream, heartbeat=0.1)
    lines = stream.getvalue().splitlines()
    assert re.match(r"compile: generated C of the per-point functions, 2 files at a time while the "
                    r"rest is built; once per machine \(cached in .*cache/codegen\)$", lines[0])
    done = [ln for ln in lines if re.match(r"compile \d/3: mo_test_\w+ \(\d+\.\d s\)$", ln)]
    assert [ln.split(":")[0] for ln in done] == ["compile 1/3", "compile 2/3", "compile 3/3"]
    assert any(re.match(r"compile [0-2]/3: still compiling mo_test_\w+ \d+ s", ln) for ln in lines)
    assert sorted(built) == sorted(p.stem for p, _ in todo)
    assert all(p.is_file() for p, _ in todo)
