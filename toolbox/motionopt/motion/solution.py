"""An optimized motion as data: spline coefficients, knots, final time, wrench splines.

Saved as `solution.npz` in the run folder; any later stage (verification, post-processing, exports,
dashboards) rebuilds trajectories from it without the optimizer.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.atomic import atomic_path
from .spline import BSpline


@dataclass(frozen=True)
class Solution:
    """Joint splines C (n_coef, n_joints) of `degree` on s in [0, 1], final time T [s], and the
    B-spline wrenches of extra contacts (contact -> (n_coef, 6), contact frame). x is the raw NLP
    vector (warm starts); s_con the constraint points the solve used. closed_joints: joints of legs
    closing a contact (closed-form IK from the others): their coefficients are placeholders and
    `motionopt.physics.numeric.close_legs` (or reference.npz, which has them) gives their motion."""

    joint_names: tuple[str, ...]
    degree: int
    coefficients: np.ndarray
    T: float
    wrench_coefficients: dict[str, np.ndarray] = field(default_factory=dict)
    x: np.ndarray | None = None
    s_con: np.ndarray | None = None
    closed_joints: tuple[str, ...] = ()

    @property
    def spline(self) -> BSpline:
        return BSpline(self.degree, self.coefficients.shape[0])

    def joints(self, t: np.ndarray):
        """(q, qd, qdd) each (len(t), n_joints) at times t in [0, T]."""
        s = np.clip(np.asarray(t, float) / self.T, 0.0, 1.0)
        sp = self.spline
        return (sp.basis(s) @ self.coefficients, sp.basis(s, 1) @ self.coefficients / self.T,
                sp.basis(s, 2) @ self.coefficients / self.T ** 2)

    def wrenches(self, t: np.ndarray) -> dict[str, np.ndarray]:
        s = np.clip(np.asarray(t, float) / self.T, 0.0, 1.0)
        out = {}
        for c, W in self.wrench_coefficients.items():
            out[c] = BSpline(self.degree, W.shape[0]).basis(s) @ W
        return out

    def save(self, path: str | Path) -> Path:
        payload = {"coefficients": self.coefficients, "T": np.array(self.T),
                   "degree": np.array(self.degree),
                   "knots": self.spline.knots,
                   "names": np.frombuffer(json.dumps(list(self.joint_names)).encode(), np.uint8)}
        for c, W in self.wrench_coefficients.items():
            payload[f"wrench::{c}"] = W
        if self.x is not None:
            payload["x"] = self.x
        if self.s_con is not None:
            payload["s_con"] = self.s_con
        if self.closed_joints:
            payload["closed"] = np.frombuffer(json.dumps(list(self.closed_joints)).encode(), np.uint8)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **payload)
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> "Solution":
        from ..core.errors import UserError

        from ..core.checksums import verify_beside
        from ..core.npzfile import read_npz

        verify_beside(path)  # a point's solution.npz: its content as the point recorded it
        d = read_npz(path, "solution")
        missing = [k for k in ("names", "degree", "coefficients", "T") if k not in d]
        if missing:
            raise UserError(f"not a motionopt solution file (no {', '.join(missing)})", source=str(path))
        try:
            names = tuple(json.loads(bytes(d["names"]).decode()))
            wrenches = {k.split("::", 1)[1]: d[k] for k in d if k.startswith("wrench::")}
            return cls(joint_names=names, degree=int(d["degree"]), coefficients=d["coefficients"],
                       T=float(d["T"]), wrench_coefficients=wrenches,
                       x=d.get("x"), s_con=d.get("s_con"),
                       closed_joints=tuple(json.loads(bytes(d["closed"]).decode())) if "closed" in d
                       else ())
        except (ValueError, TypeError, UnicodeDecodeError) as exc:  # damaged names or shapes
            raise UserError(f"not a motionopt solution file ({exc})", source=str(path)) from None
