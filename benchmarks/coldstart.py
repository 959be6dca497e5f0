"""Cold start: the README's main command on an empty compiled-code cache, timed as a new user sees it.

Runs `motionopt run <study>` (default `studies/kick.yaml`, the README's main command) in a fresh
temporary folder with a fresh `MOTIONOPT_CACHE_DIR`, so every per-point library and the FMU are
compiled, and prints:

* wall time, CPU time (user + system of the whole process tree: driver, point process, compilers)
  and their ratio (how parallel the run was);
* peak RSS of the largest single process (`getrusage(RUSAGE_CHILDREN)`) and peak RSS of the whole
  process tree at once (sampled every 0.1 s with psutil: concurrent compilers add up);
* the longest silence: the longest gap between two lines the user sees on the terminal (the
  command runs in a pseudo-terminal, as typed by a user);
* the split into phases, from the point's `summary.json` (`phases`, seconds per phase as the point
  process timed them) when the code records it; otherwise (older code) from what the benchmark
  saw: start -> first compiler folder in the cache (imports, postures, symbolic build), the
  compile span (first `.build-*` folder -> last library renamed into place), compile end -> first
  IPOPT iteration in solve.log (loading, NLP build), first iteration -> last dense check (solve),
  last dense check -> end (reference, post, export, exit);
* the load average before and after (the machine is shared: quote it with every figure).

    python benchmarks/coldstart.py                          # the README's main command
    python benchmarks/coldstart.py --study studies/mini_kick.yaml
    python benchmarks/coldstart.py --cache ~/.cache/motionopt   # warm: an existing cache
    python benchmarks/coldstart.py --keep /tmp/cold         # keep the run folder and cache there
"""

from __future__ import annotations

import argparse
import json
import os
import pty
import re
import resource
import select
import shutil
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from machine import machine_facts

ROOT = Path(__file__).resolve().parents[1]


class Watcher(threading.Thread):
    """Samples the process tree's RSS, the cache's compiler folders and the point's solve.log."""

    def __init__(self, pid: int, cache: Path, store: Path, t0: float):
        super().__init__(daemon=True)
        import psutil

        self.proc = psutil.Process(pid)
        self.cache, self.store, self.t0 = cache, store, t0
        self.peak_tree = 0
        self.first_build = None          # first .build-* folder seen in codegen/
        self.libraries: dict = {}        # library name -> first seen [s]
        self.log_lines: list = []        # (t, line) of the point's solve.log as they appeared
        self._log_pos = 0
        self.stop = threading.Event()

    def _rss(self) -> int:
        import psutil

        total = 0
        try:
            procs = [self.proc] + self.proc.children(recursive=True)
        except psutil.Error:
            return 0
        for p in procs:
            try:
                total += p.memory_info().rss
            except psutil.Error:
                pass
        return total

    def _scan(self, now: float) -> None:
        codegen = self.cache / "codegen"
        if codegen.is_dir():
            for entry in codegen.iterdir():
                if entry.name.startswith(".build-") and self.first_build is None:
                    self.first_build = now
                elif entry.suffix == ".so" and entry.name not in self.libraries:
                    self.libraries[entry.name] = now
        logs = sorted(self.store.glob("*/solve.log")) if self.store.is_dir() else []
        if logs:
            with open(logs[0], "rb") as fh:
                fh.seek(self._log_pos)
                chunk = fh.read()
            cut = chunk.rfind(b"\n") + 1
            self._log_pos += cut
            for line in chunk[:cut].decode("utf-8", "replace").splitlines():
                self.log_lines.append((now, line))

    def run(self) -> None:
        while not self.stop.is_set():
            now = time.perf_counter() - self.t0
            self.peak_tree = max(self.peak_tree, self._rss())
            try:
                self._scan(now)
            except OSError:
                pass
            self.stop.wait(0.1)


def run_in_pty(cmd: list, env: dict, cwd: Path, cache: Path, store: Path):
    """Run `cmd` in a pseudo-terminal; returns (wall, output lines with their times, watcher, rc)."""
    master, slave = pty.openpty()
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=slave, stderr=slave, env=env, cwd=cwd,
                            close_fds=True)
    os.close(slave)
    watcher = Watcher(proc.pid, cache, store, t0)
    watcher.start()
    # each line is timed when its first byte arrived (a status line redrawn with \r and no
    # newline is on screen from then on)
    lines, buf, buf_t = [], b"", None
    while True:
        ready, _, _ = select.select([master], [], [], 0.2)
        if ready:
            try:
                data = os.read(master, 65536)
            except OSError:  # EIO: the child closed the terminal
                data = b""
            if not data:
                break
            now = time.perf_counter() - t0
            parts = re.split(rb"[\r\n]", buf + data)
            times = [buf_t if buf and buf_t is not None else now] + [now] * (len(parts) - 1)
            buf, buf_t = parts.pop(), times.pop()
            lines.extend((t, p.decode("utf-8", "replace")) for t, p in zip(times, parts) if p.strip())
        elif proc.poll() is not None:
            break
    rc = proc.wait()
    wall = time.perf_counter() - t0
    if buf.strip():
        lines.append((buf_t if buf_t is not None else wall, buf.decode("utf-8", "replace")))
    os.close(master)
    watcher.stop.set()
    watcher.join()
    return wall, lines, watcher, rc


def split_from_watcher(w: Watcher, wall: float) -> list:
    """Phases as seen from outside (older code without summary.json 'phases')."""
    iters = [t for t, ln in w.log_lines if re.search(r"\biter\s+\d+", ln)]
    dense = [t for t, ln in w.log_lines if "dense check" in ln]
    rows = []
    c0 = w.first_build
    c1 = max(w.libraries.values()) if w.libraries else None
    s0 = iters[0] if iters else None
    s1 = dense[-1] if dense else None
    if c0 is not None:
        rows.append(("imports, postures, symbolic build (to the first compile)", c0))
        rows.append((f"compile ({len(w.libraries)} libraries)", (c1 or c0) - c0))
    if s0 is not None:
        rows.append(("load libraries, build the NLP (to the first iteration)", s0 - (c1 or c0 or 0.0)))
    if s0 is not None and s1 is not None:
        rows.append(("solve, dense checks, refinement", s1 - s0))
        rows.append(("reference, post, export, exit", wall - s1))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="studies/kick.yaml", help="study file (default: the README's)")
    ap.add_argument("--cache", help="use this cache folder instead of a fresh one (warm start)")
    ap.add_argument("--keep", help="folder for the run and the cache (default: a temporary one, removed)")
    ap.add_argument("--json", help="also write the figures to this JSON file")
    args = ap.parse_args()

    study = (ROOT / args.study).resolve() if not Path(args.study).is_absolute() else Path(args.study)
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="motionopt-cold-"))
    work.mkdir(parents=True, exist_ok=True)
    cache = Path(args.cache).expanduser() if args.cache else work / "cache"
    if not args.cache and cache.exists():
        shutil.rmtree(cache)
    store = work / "runs" / study.stem
    if store.exists():
        shutil.rmtree(store)
    env = {**os.environ, "MOTIONOPT_CACHE_DIR": str(cache)}
    exe = shutil.which("motionopt")
    cmd = [exe] if exe else [sys.executable, "-m", "motionopt"]
    cmd += ["run", str(study)]
    print(machine_facts("casadi", compiler=True))
    load0 = os.getloadavg()
    print(f"command: {' '.join(cmd)}  (cwd {work}, MOTIONOPT_CACHE_DIR={cache}"
          f"{'' if args.cache else ', empty'})")
    print(f"load average before: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f}")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall, lines, watcher, rc = run_in_pty(cmd, env, work, cache, store)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    load1 = os.getloadavg()
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    peak_one = after.ru_maxrss / 1024 ** 2  # KiB -> GiB
    gaps = [b[0] - a[0] for a, b in zip([(0.0, "")] + lines, lines + [(wall, "")])]
    worst = max(range(len(gaps)), key=gaps.__getitem__) if gaps else 0
    print("\n--- what the terminal showed (time [s], line) ---")
    for t, ln in lines:
        print(f"{t:7.1f}  {ln.rstrip()[:150]}")
    print("\n--- figures ---")
    print(f"exit code: {rc}")
    print(f"wall: {wall:.1f} s   CPU (user+sys, whole tree): {cpu:.1f} s   CPU/wall: {cpu / wall:.2f}")
    print(f"peak RSS: largest process {peak_one:.2f} GiB, whole tree at once {watcher.peak_tree / 1024 ** 3:.2f} GiB")
    if gaps:
        after_line = lines[worst - 1][1].strip()[:80] if worst > 0 else "(start)"
        print(f"longest silence on the terminal: {gaps[worst]:.1f} s (after: {after_line})")
    print(f"load average after: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    summaries = sorted(store.glob("*/summary.json"))
    summary = json.loads(summaries[0].read_text()) if summaries else {}
    phases = summary.get("phases") if isinstance(summary.get("phases"), dict) else None
    print("\n--- split ---")
    if phases:
        accounted = sum(float(v) for v in phases.values())
        for name, sec in phases.items():
            print(f"  {name:<40s} {float(sec):7.1f} s")
        print(f"  {'start-up, driver, exit (the rest)':<40s} {wall - accounted:7.1f} s")
    else:
        for name, sec in split_from_watcher(watcher, wall):
            print(f"  {name:<58s} {sec:7.1f} s")
    for key in ("status", "iterations", "solve_seconds", "build_seconds", "total_seconds", "post_ok"):
        if key in summary:
            print(f"  summary.json {key}: {summary[key]}")
    if watcher.libraries:
        print(f"  libraries compiled: {len(watcher.libraries)}")
    if args.json:
        Path(args.json).write_text(json.dumps({
            "wall": wall, "cpu": cpu, "peak_rss_process_gib": peak_one,
            "peak_rss_tree_gib": watcher.peak_tree / 1024 ** 3, "load_before": load0, "load_after": load1,
            "longest_silence": gaps[worst] if gaps else None, "phases": phases, "summary": summary,
            "lines": lines}, indent=2, default=str))
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    return rc


if __name__ == "__main__":
    sys.exit(main())
