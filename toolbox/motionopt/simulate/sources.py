"""Reference sources of the co-simulation: what produces (q, qd, tau) at the controller rate.

Two sources with the same three calls (`start`, `step`, `close`):

* `FmuSource`: the exported trajectory FMU (FMI 2 or 3) through fmpy's low-level API, stepped at
  the controller rate with its outputs read after every step, as any FMI master would;
* `TableSource`: `reference.npz` played with the FMU's own interpolation rules
  (`export.resample.interpolate`, the numpy twin of the C code), so both sources give the same
  setpoints (the tests compare the two loops to 1e-9).

Each source keeps its own clock: `step(h)` advances it by h (accumulated as t + h, the way the
FMU does) and returns the outputs there; after the last sample both hold it.
"""

from __future__ import annotations

import shutil
from bisect import bisect_right
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import UserError



def linear_row(grid: list, table: np.ndarray, t: float) -> np.ndarray:
    """Row of `table` (one per grid time) linearly interpolated at t, held at the first and last
    rows outside the grid: the reference tracks the stabilizer and the fall monitor follow."""
    if len(grid) == 1 or t <= grid[0]:
        return table[0]
    if t >= grid[-1]:
        return table[-1]
    k = bisect_right(grid, t) - 1
    s = (t - grid[k]) / (grid[k + 1] - grid[k])
    return table[k] + s * (table[k + 1] - table[k])

@dataclass(frozen=True)
class Setpoint:
    """Reference joint position, velocity and feed-forward torque at time t, joint order."""

    t: float
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray


class TableSource:
    """A Reference played like the FMU: cubic Hermite (slopes qd for q, qdd for qd, finite
    differences for tau) or linear, held after the last sample."""

    def __init__(self, reference, interpolation: str = "hermite"):
        from ..export.resample import hermite_slopes

        if interpolation not in ("hermite", "linear"):
            raise UserError(f"interpolation must be hermite or linear, not {interpolation!r}",
                            field="interpolation")
        self.reference = reference
        self.joint_names = tuple(reference.joint_names)
        self.kind = interpolation
        t = reference.t
        # q, qd and tau side by side, so one evaluation interpolates the three
        self._values = np.hstack([reference.q, reference.qd, reference.tau])
        self._slopes = np.hstack([hermite_slopes(t, reference.q, reference.qd),
                                  hermite_slopes(t, reference.qd, reference.qdd),
                                  hermite_slopes(t, reference.tau)])
        self._n = len(self.joint_names)
        self._grid = list(map(float, t))
        self.time = float(t[0])

    def _at(self, t: float) -> Setpoint:
        """The FMU's interpolation at one time (the arithmetic of `export.resample.interpolate`,
        for a single instant)."""
        grid, y, n = self._grid, self._values, self._n
        if len(grid) == 1:
            row = y[0].copy()
        else:
            tq = min(max(t, grid[0]), grid[-1])
            k = min(max(bisect_right(grid, tq) - 1, 0), len(grid) - 2)
            h = grid[k + 1] - grid[k]
            s = (tq - grid[k]) / h
            if self.kind == "linear":
                row = y[k] + s * (y[k + 1] - y[k])
            else:
                m = self._slopes
                s2, s3 = s * s, s * s * s
                row = ((2 * s3 - 3 * s2 + 1) * y[k] + (s3 - 2 * s2 + s) * h * m[k]
                       + (-2 * s3 + 3 * s2) * y[k + 1] + (s3 - s2) * h * m[k + 1])
        return Setpoint(t=t, q=row[:n], qd=row[n:2 * n], tau=row[2 * n:])

    def start(self, t0: float | None = None) -> Setpoint:
        self.time = float(self.reference.t[0] if t0 is None else t0)
        return self._at(self.time)

    def step(self, h: float) -> Setpoint:
        self.time = self.time + h
        return self._at(self.time)

    def close(self) -> None:
        pass


class FmuSource:
    """An exported trajectory FMU (FMI 2.0 or 3.0 co-simulation) read through fmpy."""

    def __init__(self, path: str | Path, joint_names, *, instance: str = "reference"):
        import fmpy

        from ..export.fmu.description import fmi_name

        self.path = Path(path)
        if not self.path.is_file():
            raise UserError("FMU not found", source=str(self.path))
        try:
            self.md = fmpy.read_model_description(str(self.path))
        except Exception as exc:  # fmpy raises several types for a bad archive
            raise UserError(f"not a readable FMU ({exc})", source=str(self.path)) from None
        self.joint_names = tuple(joint_names)
        by_name = {v.name: v.valueReference for v in self.md.modelVariables}
        vrs = []
        for fld in ("q", "qd", "tau"):
            for j in self.joint_names:
                name = fmi_name(fld, j)
                if name not in by_name:
                    raise UserError(f"the FMU has no output '{name}'", source=str(self.path))
                vrs.append(by_name[name])
        self._vrs = vrs
        self._n = len(self.joint_names)
        self._unzip = fmpy.extract(str(self.path))
        self.v2 = self.md.fmiVersion.startswith("2")
        try:
            self.fmu = fmpy.instantiate_fmu(self._unzip, self.md, fmi_type="CoSimulation")
        except Exception as exc:
            shutil.rmtree(self._unzip, ignore_errors=True)
            raise UserError(f"cannot instantiate the FMU ({exc})", source=str(self.path)) from None
        self._get = self.fmu.getReal if self.v2 else self.fmu.getFloat64
        self.time = 0.0

    def _read(self) -> Setpoint:
        values = np.array(self._get(self._vrs), dtype=float)
        n = self._n
        return Setpoint(t=self.time, q=values[:n], qd=values[n:2 * n], tau=values[2 * n:])

    def start(self, t0: float | None = None) -> Setpoint:
        start = float(self.md.defaultExperiment.startTime) if t0 is None and self.md.defaultExperiment \
            else float(t0 or 0.0)
        if self.v2:
            self.fmu.setupExperiment(startTime=start)
            self.fmu.enterInitializationMode()
        else:
            self.fmu.enterInitializationMode(startTime=start)
        self.fmu.exitInitializationMode()
        self.time = start
        return self._read()

    def step(self, h: float) -> Setpoint:
        self.fmu.doStep(self.time, h)
        self.time = self.time + h
        return self._read()

    def close(self) -> None:
        fmu, self.fmu = getattr(self, "fmu", None), None
        if fmu is not None:
            try:
                fmu.terminate()
            finally:
                fmu.freeInstance()
        shutil.rmtree(getattr(self, "_unzip", ""), ignore_errors=True)
