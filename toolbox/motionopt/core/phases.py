"""The phases of a point run, said as each one starts and timed, so that a long run is never silent.

Each phase writes one line `<phase>: <what it does>` to the point's progress stream (solve.log,
which the study driver shows on the terminal) when it starts; long phases add their own lines
(`compile 3/8: ...`, IPOPT iterations). `Phases.seconds` holds each phase's own wall time (a phase
started inside another is counted once, in the inner one), which the pipeline writes into
summary.json as `phases`.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

# The phases of `pipeline.run_point`, in the order they run; keys of summary.json `phases`.
PHASES = ("postures", "build", "compile", "solve", "dense_check", "reference", "post", "export",
          "simulate")


def announce(stream, phase: str, text: str) -> None:
    """Write `<phase>: <text>` (phase with spaces, e.g. 'dense check') as one flushed line."""
    if stream is not None:
        print(f"{phase.replace('_', ' ')}: {text}", file=stream, flush=True)


class Phases:
    """Announces phases on `stream` and sums their own wall times in `seconds` (phase -> s)."""

    def __init__(self, stream=None, clock=time.perf_counter):
        self.stream, self.clock = stream, clock
        self.seconds: dict[str, float] = {}
        self._stack: list = []  # [phase, start, time spent in phases started inside it]

    @contextmanager
    def __call__(self, phase: str, text: str | None = None):
        """Time the block as `phase`; announce `text` first (None: the block announces itself)."""
        if text is not None:
            announce(self.stream, phase, text)
        frame = [phase, self.clock(), 0.0]
        self._stack.append(frame)
        try:
            yield self
        finally:
            self._stack.pop()
            total = self.clock() - frame[1]
            self.add(phase, total - frame[2])
            if self._stack:
                self._stack[-1][2] += total

    def add(self, phase: str, seconds: float) -> None:
        self.seconds[phase] = self.seconds.get(phase, 0.0) + max(0.0, float(seconds))

    def transfer(self, seconds: float, source: str, target: str) -> None:
        """Count `seconds` already timed under `source` as `target` (e.g. the compile that ran
        inside a solve call). `source` may be the phase still running (innermost)."""
        seconds = max(0.0, float(seconds))
        if self._stack and self._stack[-1][0] == source:
            self._stack[-1][2] += seconds  # subtracted when the running phase ends
        else:
            seconds = min(seconds, self.seconds.get(source, 0.0))
            if source in self.seconds:
                self.seconds[source] -= seconds
        if seconds:
            self.add(target, seconds)

    def rounded(self) -> dict:
        """{phase: seconds} in PHASES order, rounded to ms, phases that did not run left out."""
        order = [p for p in PHASES if p in self.seconds] + [p for p in self.seconds if p not in PHASES]
        return {p: round(self.seconds[p], 3) for p in order}
