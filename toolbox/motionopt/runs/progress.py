"""Progress of a sweep on stderr: points done / running / failed, what each running point is
doing, and an ETA.

On a terminal one status line is redrawn in place every second (elapsed time ticking), ending
with the latest line of every running point's solve.log (its phase, `compile 3/8`, or IPOPT's
iteration); otherwise (logs, CI) one line is printed per phase announcement of a point, per
finished point, and a running point's latest iteration at most every 10 s.
`Progress(enabled=False)` prints nothing (`--quiet`).
"""

from __future__ import annotations

import os
import re
import sys
import time

_ITER = re.compile(r"\biter\s+\d+")
_SPACES = re.compile(r"\s{2,}")


def _duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f"{seconds}s"
    if seconds < 3600:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds // 3600}h{(seconds % 3600) // 60:02d}m"


def is_iteration(line: str) -> bool:
    """An IPOPT iteration line of solve.log (`[c_r=30] iter   12  objective ...`)."""
    return bool(_ITER.search(line))


def is_transient(line: str) -> bool:
    """A line that only says how far a phase is (an iteration, a compile heartbeat): shown in the
    status line, not kept on the terminal."""
    return is_iteration(line) or "still compiling" in line


_ITER_LINE = re.compile(r"^(?P<label>\[[^\]]*\] )?iter\s+(?P<k>\d+)\s+objective\s+(?P<f>\S+)\s+"
                        r"max violation\s+(?P<v>\S+)")


def compact(line: str) -> str:
    """A solve.log line shortened for the status line: runs of spaces squeezed, an IPOPT line as
    '[c_r=30] iter 12 obj 5.21e+01 viol 1.2e-03'."""
    m = _ITER_LINE.match(line.strip())
    if m:
        return f"{m['label'] or ''}iter {m['k']} obj {m['f']} viol {m['v']}"
    return _SPACES.sub(" ", line.strip())


def estimate_eta(durations: list, running_elapsed: list, pending: int, capacity: int) -> float | None:
    """Seconds until the sweep ends: None before any point finished; else the mean duration of
    the finished points for every point still to run, the running ones counted for what they have
    left (at least 0), the pending ones queued on the first free of `capacity` slots; None again
    when nothing is pending and every running point already took longer than the mean."""
    if not durations:
        return None
    mean = sum(durations) / len(durations)
    if not pending and running_elapsed and min(running_elapsed) >= mean:
        return None  # every running point is overdue: no honest estimate
    slots = sorted(max(0.0, mean - e) for e in running_elapsed)
    slots += [0.0] * max(0, capacity - len(slots))
    slots = sorted(slots) or [0.0]
    for _ in range(pending):
        slots[0] += mean
        slots.sort()
    return max(slots) if (running_elapsed or pending) else 0.0


class Progress:
    """Counts of a running sweep and the latest line of each running point, rendered to a stream."""

    def __init__(self, name: str, total: int, skipped: int = 0, *, stream=None, enabled: bool = True,
                 clock=time.monotonic, capacity: int = 1):
        self.name, self.total, self.skipped = name, total, skipped
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.clock = clock
        self.capacity = max(1, capacity)
        self.t0 = clock()
        self.done = self.failed = self.running = 0
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_len = 0
        self._started: dict = {}   # point hash -> clock when started
        self._latest: dict = {}    # point hash -> latest solve.log line
        self._durations: list = []  # finished points' wall times [s]
        self._last_transient: dict = {}

    def eta(self) -> float | None:
        now = self.clock()
        pending = max(0, self.total - self.done - len(self._started))
        return estimate_eta(self._durations, [now - t for t in self._started.values()], pending,
                            self.capacity)

    def line(self) -> str:
        eta = self.eta()
        parts = [f"[{self.name}] {self.done}/{self.total} done", f"{self.running} running",
                 f"{self.failed} failed"]
        if self.skipped:
            parts.append(f"{self.skipped} already finished")
        parts.append(f"elapsed {_duration(self.clock() - self.t0)}")
        if eta is not None and self.done < self.total:
            parts.append(f"ETA {_duration(eta)}")
        return ", ".join(parts)

    def _status(self) -> str:
        """The status line with what each running point is doing."""
        text = self.line()
        many = len(self._started) > 1
        for digest in self._started:
            latest = self._latest.get(digest)
            if latest:
                text += f" | {digest[:6] + ': ' if many else ''}{compact(latest)}"
        return text

    def _width(self) -> int:
        try:
            columns = os.get_terminal_size(self.stream.fileno()).columns
        except (AttributeError, OSError, ValueError):
            columns = 0
        return columns or 160  # 0: a terminal that does not know its size

    def _emit(self, text: str, final: bool = False) -> None:
        if not self.enabled:
            return
        if self.tty:
            if not final:  # a wrapped status line cannot be redrawn in place
                text = text[: max(20, self._width() - 1)]
            pad = " " * max(0, self._last_len - len(text))
            self.stream.write("\r" + text + pad + ("\n" if final else ""))
            self._last_len = 0 if final else len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def _print_line(self, text: str) -> None:
        """A line above the status line (terminal: it replaces the status line, which the next
        redraw puts back below it) or a plain line (logs)."""
        self._emit(text, final=True)

    def start(self) -> None:
        if self.tty or self.total == 0:
            self._emit(self.line())
        else:
            self._emit(f"[{self.name}] {self.total} point{'s' if self.total != 1 else ''} to run"
                       + (f", {self.skipped} already finished" if self.skipped else ""))

    def started(self, point) -> None:
        self.running += 1
        self._started[point.hash] = self.clock()
        if self.tty:
            self._emit(self._status())

    def point_lines(self, point, lines: list) -> None:
        """New lines of a running point's solve.log. Phase announcements are printed as they come
        (on a terminal above the status line); iterations and compile heartbeats only update the
        status line on a terminal, and elsewhere are printed at most every 10 s."""
        if not lines:
            return
        self._latest[point.hash] = lines[-1]
        label = f"  {point.hash}: " if self.total > 1 else "  "
        for text in lines:
            if not is_transient(text):
                self._print_line(f"{label}{compact(text)}")
        transient = [t for t in lines if is_transient(t)]
        if self.tty:
            self._emit(self._status())
        elif transient:
            now = self.clock()
            if now - self._last_transient.get(point.hash, -1e9) >= 10.0:
                self._last_transient[point.hash] = now
                self._emit(f"{label}{compact(transient[-1])}")

    def tick(self) -> None:
        """Redraw the status line (terminal only): called about once a second."""
        if self.tty:
            self._emit(self._status())

    def finished(self, point, record: dict) -> None:
        """A point has finished (the caller has already lowered `running` when it collected it)."""
        self.running = max(0, self.running)
        self.done += 1
        started = self._started.pop(point.hash, None)
        self._latest.pop(point.hash, None)
        wall = record.get("wall_seconds")
        if not isinstance(wall, (int, float)) and started is not None:
            wall = self.clock() - started
        if isinstance(wall, (int, float)) and not record.get("skipped"):
            self._durations.append(float(wall))
        status = record.get("status", "?")
        if status in ("failed", "timeout"):
            self.failed += 1
        took = f" in {_duration(wall)}" if isinstance(wall, (int, float)) else ""
        label = f" ({point.label})" if point.overrides else ""
        if self.tty:
            self._print_line(f"  {point.hash} {status}{took}{label}")
            self._emit(self._status())
        else:
            self._emit(f"  {point.hash} {status}{took}{label} | {self.line()}")

    def close(self) -> None:
        if self.tty:
            self._emit(self.line(), final=True)
