"""A motion sampled on a time grid: the one value post-processing, exports and dashboards consume.

The optimizer stage turns its spline solution into a `Reference` at any rate; downstream stages
receive this value (arrays and names), never the optimizer object. Saved as one `.npz` file so each
stage can be rerun from disk alone.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

from ..core.atomic import atomic_path

_ARRAYS = ("t", "q", "qd", "qdd", "base_pose", "base_twist", "base_acc", "tau", "tau_friction",
           "com", "zmp")


END_SNAP = 1e-3  # of a period: an end this close to a grid time is that grid row


def controller_times(t0: float, t1: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Row times of a controller at `rate` [Hz] over a motion on [t0, t1], and the instant of the
    motion each row carries: (t, at), both (N,).

    t: t0 + k / rate exactly. The end t1 is always the last row, handled explicitly: when t1 is
    within 1e-3 of a period of a grid time (an optimizer's final time at its bound ends up a few ns
    off it), that grid row is the last and carries the state at t1 (at[-1] = t1; the end moves by
    less than 1e-3 of a period); otherwise the grid stops at the last time before t1 and a last row
    at t1 itself follows, after a shorter interval. The grid is never stretched to end at t1 (a
    controller playing one row per period would run such a table fast), the end never dropped."""
    steps = (t1 - t0) * rate
    n = int(np.floor(steps + END_SNAP))
    t = t0 + np.arange(n + 1) / rate
    if steps - n > END_SNAP:
        t = np.append(t, t1)
    at = t.copy()
    at[-1] = t1
    return t, at


def grid_description(t: np.ndarray, t_end: float, rate: float) -> dict:
    """What `controller_times` made of a motion ending at `t_end`, for `meta["grid"]`, sidecars
    and FMU descriptions: the rate, the rule, how many rows are on the grid, and how the end was
    handled (its row on the grid, moved by `end_shift` [s], or a last row off it after
    `last_interval` [s])."""
    t = np.asarray(t, float)
    off = len(t) > 1 and (t[-1] - t[-2]) * rate < 1.0 - END_SNAP  # a short last interval
    return {"rate_hz": float(rate), "rule": "t_k = t_0 + k / rate_hz", "t_0": float(t[0]),
            "rows_on_grid": len(t) - 1 if off else len(t), "t_end": float(t_end),
            "end": "last row at the motion's end, off the grid" if off else
                   "last grid row carries the motion's end",
            "end_shift": 0.0 if off else float(t[-1] - t_end),
            "last_interval": float(t[-1] - t[-2]) if len(t) > 1 else 0.0}


def grid_sentence(grid: dict) -> str:
    """One line a person reads in a sidecar or an FMU description."""
    rate, n = grid["rate_hz"], grid["rows_on_grid"]
    text = f"rows at t = t_0 + k / {rate:g} Hz exactly (k = 0..{n - 1})"
    if grid["end"].startswith("last row"):
        text += (f", then a last row at the motion's end t = {grid['t_end']:.9g} s, "
                 f"{grid['last_interval'] * 1e3:.4g} ms after the previous one (a player at "
                 f"{rate:g} Hz plays it one period after that row, up to one period late)")
    else:
        text += (f"; the last one carries the motion's end t = {grid['t_end']:.9g} s "
                 f"({grid['end_shift']:.2g} s from its grid time)")
    return text


@dataclass(frozen=True)
class Reference:
    """Sampled motion. N samples, n actuated joints, SI units.

    t: (N,) s. q, qd, qdd: (N, n) joint positions [rad or m], velocities, accelerations, in
    `joint_names` order. base_pose: (N, 7) world position and quaternion (x, y, z, w) of the
    floating base (Pinocchio convention; constant identity for a fixed base). base_twist, base_acc:
    (N, 6) base spatial velocity / acceleration in the base frame (linear, angular).
    tau: (N, n) feed-forward joint torque including friction (eq. 3-4); tau_friction: (N, n) its
    friction part. wrenches: contact name -> (N, 6) wrench the ground applies to the robot, in the
    contact frame (fx, fy, fz, mx, my, mz) [N, N m]. cop: contact name -> (N, 3) centre of pressure
    in the world. com: (N, 3) centre of mass; zmp: (N, 3) zero-moment point on the ground, world.
    meta: free-form JSON-able facts (study hash, friction on/off, c_r, criterion terms, ...;
    meta["object"]: a carried rigid object, docs/formulation.md). grasp: grasp name -> (N, 6)
    wrench a carried object applies to a second holding hand, in that hand's frame (internal:
    the first hand receives its opposite).
    """

    robot: str
    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    base_pose: np.ndarray
    base_twist: np.ndarray
    base_acc: np.ndarray
    tau: np.ndarray
    tau_friction: np.ndarray
    com: np.ndarray
    zmp: np.ndarray
    wrenches: dict[str, np.ndarray] = field(default_factory=dict)
    cop: dict[str, np.ndarray] = field(default_factory=dict)
    meta: dict = field(default_factory=dict)
    grasp: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self):
        n_t, n_j = len(self.t), len(self.joint_names)
        for name, width in (("q", n_j), ("qd", n_j), ("qdd", n_j), ("tau", n_j),
                            ("tau_friction", n_j), ("base_pose", 7), ("base_twist", 6),
                            ("base_acc", 6), ("com", 3), ("zmp", 3)):
            arr = getattr(self, name)
            if arr.shape != (n_t, width):
                raise ValueError(f"Reference.{name} has shape {arr.shape}, expected {(n_t, width)}")
        for kind, width in (("wrenches", 6), ("cop", 3), ("grasp", 6)):
            for cname, arr in getattr(self, kind).items():
                if arr.shape != (n_t, width):
                    raise ValueError(f"Reference.{kind}[{cname}] has shape {arr.shape}, "
                                     f"expected {(n_t, width)}")
        if n_t > 1 and not np.all(np.diff(self.t) > 0):
            raise ValueError("Reference.t must be strictly increasing")

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def power(self) -> np.ndarray:
        """(N, n) mechanical power per joint u * qd [W]."""
        return self.tau * self.qd

    def configuration(self, model_q_index: np.ndarray, nq: int) -> np.ndarray:
        """(N, nq) full Pinocchio configurations (base pose first when `nq` exceeds the joints)."""
        out = np.zeros((len(self.t), nq))
        if nq > len(self.joint_names):
            out[:, :7] = self.base_pose
        out[:, model_q_index] = self.q
        return out

    def with_meta(self, **extra) -> "Reference":
        return replace(self, meta={**self.meta, **extra})

    # ---- storage -------------------------------------------------------------------------
    def save(self, path: str | os.PathLike) -> Path:
        """Write one .npz (atomically: a crash never leaves a half-written file)."""
        path = Path(path)
        payload = {name: np.asarray(getattr(self, name)) for name in _ARRAYS}
        for cname, arr in self.wrenches.items():
            payload[f"wrench::{cname}"] = arr
        for cname, arr in self.cop.items():
            payload[f"cop::{cname}"] = arr
        for name, arr in self.grasp.items():
            payload[f"grasp::{name}"] = arr
        header = {"robot": self.robot, "joint_names": list(self.joint_names), "meta": self.meta,
                  "format": "motionopt.reference/1"}
        payload["header"] = np.frombuffer(json.dumps(header).encode(), dtype=np.uint8)
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as fh:
                np.savez(fh, **payload)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Reference":
        from ..core.errors import UserError

        from ..core.checksums import verify_beside
        from ..core.npzfile import read_npz

        path = Path(path)
        verify_beside(path)  # a point's reference.npz: its content as the point recorded it
        data = read_npz(path, "reference")
        missing = [name for name in ("header", *_ARRAYS) if name not in data]
        if missing:
            raise UserError(f"not a motionopt reference file (no {', '.join(missing)})", source=str(path))
        try:
            header = json.loads(bytes(data["header"]).decode())
            arrays = {name: data[name] for name in _ARRAYS}
            wrenches = {k.split("::", 1)[1]: data[k] for k in data if k.startswith("wrench::")}
            cop = {k.split("::", 1)[1]: data[k] for k in data if k.startswith("cop::")}
            grasp = {k.split("::", 1)[1]: data[k] for k in data if k.startswith("grasp::")}
            return cls(robot=header["robot"], joint_names=tuple(header["joint_names"]),
                       wrenches=wrenches, cop=cop, meta=header.get("meta", {}), grasp=grasp, **arrays)
        except (ValueError, TypeError, KeyError, UnicodeDecodeError) as exc:  # damaged header or shapes
            raise UserError(f"not a motionopt reference file (header or arrays: {exc})",
                            source=str(path)) from None

    def equals(self, other: "Reference", atol: float = 0.0) -> bool:
        """Same names and arrays (to `atol`; NaN where the other has NaN: the centre of pressure
        of a contact that carries no force); used by round-trip tests."""
        if (self.robot, self.joint_names) != (other.robot, other.joint_names):
            return False
        for f in fields(self):
            a, b = getattr(self, f.name), getattr(other, f.name)
            if isinstance(a, np.ndarray):
                if a.shape != b.shape or not np.allclose(a, b, atol=atol, rtol=0, equal_nan=True):
                    return False
            elif isinstance(a, dict) and f.name in ("wrenches", "cop", "grasp"):
                if a.keys() != b.keys() or any(not np.allclose(a[k], b[k], atol=atol, rtol=0, equal_nan=True) for k in a):
                    return False
        return True
