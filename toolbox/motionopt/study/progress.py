"""Progress of a sweep on stderr: points done / running / failed and an ETA.

On a terminal one line is redrawn in place; otherwise (logs, CI) one line is printed per finished
point. `Progress(enabled=False)` prints nothing (`--quiet`).
"""

from __future__ import annotations

import sys
import time


def _duration(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    if seconds < 60:
        return f"{seconds}s"
    if seconds < 3600:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds // 3600}h{(seconds % 3600) // 60:02d}m"


class Progress:
    """Counts of a running sweep, rendered to a stream."""

    def __init__(self, name: str, total: int, skipped: int = 0, *, stream=None, enabled: bool = True,
                 clock=time.monotonic):
        self.name, self.total, self.skipped = name, total, skipped
        self.stream = sys.stderr if stream is None else stream
        self.enabled = enabled
        self.clock = clock
        self.t0 = clock()
        self.done = self.failed = self.running = 0
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_len = 0

    def eta(self) -> float | None:
        if not self.done:
            return None
        rate = self.done / max(self.clock() - self.t0, 1e-9)
        return (self.total - self.done) / rate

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

    def _emit(self, text: str, final: bool = False) -> None:
        if not self.enabled:
            return
        if self.tty:
            pad = " " * max(0, self._last_len - len(text))
            self.stream.write("\r" + text + pad + ("\n" if final else ""))
            self._last_len = 0 if final else len(text)
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def start(self) -> None:
        if self.tty or self.total == 0:
            self._emit(self.line())
        else:
            self._emit(f"[{self.name}] {self.total} point{'s' if self.total != 1 else ''} to run"
                       + (f", {self.skipped} already finished" if self.skipped else ""))

    def started(self, point) -> None:
        self.running += 1
        if self.tty:
            self._emit(self.line())

    def finished(self, point, record: dict) -> None:
        """A point has finished (the caller has already lowered `running` when it collected it)."""
        self.running = max(0, self.running)
        self.done += 1
        status = record.get("status", "?")
        if status in ("failed", "timeout"):
            self.failed += 1
        if self.tty:
            self._emit(self.line())
        else:
            wall = record.get("wall_seconds")
            took = f" in {_duration(wall)}" if isinstance(wall, (int, float)) else ""
            label = f" ({point.label})" if point.overrides else ""
            self._emit(f"  {point.hash} {status}{took}{label} | {self.line()}")

    def solver(self, text: str, every: float = 10.0) -> None:
        """The latest IPOPT iteration of a single running point: on a terminal in the status
        line, elsewhere one line every `every` seconds."""
        if not text:
            return
        if self.tty:
            self._emit(f"{self.line()} | {text}")
            return
        now = self.clock()
        if now - getattr(self, "_last_solver", -every) >= every:
            self._last_solver = now
            self._emit(f"  {text}")

    def close(self) -> None:
        if self.tty:
            self._emit(self.line(), final=True)
