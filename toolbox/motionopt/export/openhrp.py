"""OpenHRP / hrpsys SequencePlayer pattern files, as `SequencePlayerService.loadPattern(basename, tm)`
reads them for HRP-2 class robots.

What we followed (hrpsys-base, rtc/SequencePlayer/seqplay.cpp `seqplay::loadPattern` and
interpolator.cpp `interpolator::load`): each file is a whitespace-separated stream read record by
record as `time v_1 .. v_dim`, with no header and no comments; the first record is reached in `tm`
seconds and every later one `time_k - time_(k-1)` after the previous, so only time differences
matter. The files loadPattern reads, and their dimension:

    <base>.pos       time + joint angles [rad] (robot joint order)
    <base>.zmp       time + ZMP (x, y, z) [m] in the waist (base link) frame
    <base>.waist     time + waist position (x, y, z) [m] + roll, pitch, yaw [rad]
    <base>.torque    time + joint torques [N.m]
    <base>.wrenches  time + 6 values (fx fy fz mx my mz) per force sensor, in sensor order

We also write `<base>.vel` (joint velocities) and `<base>.acc` (joint accelerations) in the same
layout; the upstream loadPattern does not read those two (its `.gsens` is a 3-D body
acceleration, which we do not write), other players do. `<base>.contacts` (issue 21) is the same
record layout, `time s_1 .. s_k`, one contact state per contact of `.wrenches` in the same order
(1 on the ground, 0 in the air, `contacts.contact_states`): an extra file rather than more
columns in `.wrenches`, so the force-sensor file keeps its 6-per-sensor width; the upstream
loadPattern does not read it either. The sidecar carries the phases and switch instants.
`<base>.grasps`, when the robot carries an object in two hands, holds the wrench the object applies
to each second hand (`time` + 6 per hand, hand frame, the sidecar's `grasps` order; the first hand
receives its opposite): with it a controller or a check can split the arms' torques. One line per sample, values printed with
Python's shortest round-trip repr (exact when read back as float64). roll-pitch-yaw follow
OpenHRP's `rotFromRpy`: R = Rz(yaw) Ry(pitch) Rx(roll). Wrenches are the ones the ground applies on
the robot in each contact frame, in the contact order of the sidecar `<base>.openhrp.json`, which
also records the joint order and units; the controller's force-sensor order must match it.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core.atomic import write_text_atomic
from ..core.errors import UserError
from .columns import check_name, grasp_hand, resolve_joint_units
from ..motion.contacts import contact_states, phases_of
from .tables import grid_sidecar, provenance, sample_rate, write_json

OPENHRP_FORMAT = "motionopt.openhrp/1"
EXTENSIONS = ("pos", "vel", "acc", "torque", "zmp", "waist", "wrenches", "contacts", "grasps")


# ---- rotations ----------------------------------------------------------------------------------
def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions (x, y, z, w), any norm > 0 -> (N, 3, 3) rotation matrices."""
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def matrix_to_rpy(rot: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> (N, 3) roll, pitch, yaw with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll = np.arctan2(rot[:, 2, 1], rot[:, 2, 2])
    pitch = np.arctan2(-rot[:, 2, 0], np.hypot(rot[:, 2, 1], rot[:, 2, 2]))
    yaw = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
    return np.column_stack([roll, pitch, yaw])


def rpy_to_matrix(rpy: np.ndarray) -> np.ndarray:
    """(N, 3) roll, pitch, yaw -> (N, 3, 3) = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = np.asarray(rpy, dtype=float).T
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([
        np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], axis=-1),
        np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], axis=-1),
        np.stack([-sp, cp * sr, cp * cr], axis=-1),
    ], axis=-2)


def matrix_to_quat(rot: np.ndarray) -> np.ndarray:
    """(N, 3, 3) -> (N, 4) unit quaternions (x, y, z, w) with w >= 0."""
    out = np.empty((len(rot), 4))
    for i, m in enumerate(rot):
        tr = m[0, 0] + m[1, 1] + m[2, 2]
        if tr > 0:
            s = 2.0 * np.sqrt(tr + 1.0)
            q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
        elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
            s = 2.0 * np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
            q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
        elif m[1, 1] > m[2, 2]:
            s = 2.0 * np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
            q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
        else:
            s = 2.0 * np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
            q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
        q = np.asarray(q)
        out[i] = q / np.linalg.norm(q) * (1.0 if q[3] >= 0 else -1.0)
    return out


# ---- writing ------------------------------------------------------------------------------------
def _lines(t: np.ndarray, values: np.ndarray) -> str:
    data = np.column_stack([t, values])
    return "".join(" ".join(map(repr, row)) + "\n" for row in data.tolist())


def waist_and_zmp(reference) -> tuple[np.ndarray, np.ndarray]:
    """(N, 6) waist x y z roll pitch yaw and (N, 3) ZMP in the waist frame."""
    pos = reference.base_pose[:, :3]
    rot = quat_to_matrix(reference.base_pose[:, 3:])
    waist = np.column_stack([pos, matrix_to_rpy(rot)])
    zmp_base = np.einsum("nji,nj->ni", rot, reference.zmp - pos)  # R^T (zmp - p)
    return waist, zmp_base


def write_openhrp(reference, base: str | os.PathLike, *, joint_units: dict[str, str] | None = None) -> list[Path]:
    """Write `<base>.pos .vel .acc .torque .zmp .waist [.wrenches .contacts]` and `<base>.openhrp.json`."""
    base = Path(base)
    units = resolve_joint_units(reference, joint_units)
    for j in reference.joint_names:
        check_name(j, "joint name")
    for c in reference.wrenches:
        check_name(c, "contact name")
    t = reference.t
    waist, zmp_base = waist_and_zmp(reference)
    contents = {
        "pos": reference.q, "vel": reference.qd, "acc": reference.qdd, "torque": reference.tau,
        "zmp": zmp_base, "waist": waist,
    }
    if reference.wrenches:
        contents["wrenches"] = np.column_stack(list(reference.wrenches.values()))
        contents["contacts"] = np.column_stack(list(contact_states(reference).values()))
    hands = [grasp_hand(g) for g in reference.grasp]
    if hands:  # a file of its own: .wrenches keeps one record width per contact of .contacts
        contents["grasps"] = np.column_stack(list(reference.grasp.values()))
    written = []
    for ext, values in contents.items():
        path = base.with_name(f"{base.name}.{ext}")
        write_text_atomic(path, _lines(t, values))
        written.append(path)
    prismatic = any(u == "m" for u in units.values())
    prov = provenance(reference.meta)
    side = {
        "format": OPENHRP_FORMAT,
        "robot": reference.robot,
        "files": {ext: f"{base.name}.{ext}" for ext in contents},
        "joint_names": list(reference.joint_names),
        "joint_units": units,
        "contacts": list(reference.wrenches),
        "grasps": hands,
        "samples": len(t),
        "rate_hz": sample_rate(t, reference.meta),
        "grid": grid_sidecar(reference),
        "layout": {
            "pos": "time q[joint] (rad, or m for prismatic joints)" if prismatic else "time q[joint] (rad)",
            "vel": "time qd[joint] (rad/s)", "acc": "time qdd[joint] (rad/s2)",
            "torque": "time tau[joint] (N.m), feed-forward incl. friction",
            "zmp": "time x y z (m), ZMP in the waist (base link) frame",
            "waist": "time x y z (m, world) roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)",
            "wrenches": "time then fx fy fz mx my mz (N, N.m) per contact, ground on robot, contact frame",
            "contacts": "time then one state per contact (1 on the ground, 0 in the air), contact order",
            "grasps": "time then fx fy fz mx my mz (N, N.m) per grasp hand, the carried object on the "
                      "hand, hand frame (the first hand receives the opposite)",
        },
        "contact_phases": phases_of(reference),
        "source": {"study_hash": prov["study_hash"]},
        "checks": prov["checks"],
        "meta": reference.meta,
    }
    written.append(write_json(base.with_name(f"{base.name}.openhrp.json"), side))
    return written


# ---- reading ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class OpenHRPPattern:
    """What a set of pattern files holds. t: (N,) s; q, qd, qdd, tau: (N, n) or None when the file
    is absent; zmp: (N, 3) in the waist frame; waist: (N, 6) x y z roll pitch yaw;
    wrenches: contact -> (N, 6); contacts: contact -> (N,) state (1 ground, 0 air); grasps: hand
    frame -> (N, 6) wrench of a carried object on that second hand."""

    t: np.ndarray
    q: np.ndarray | None
    qd: np.ndarray | None
    qdd: np.ndarray | None
    tau: np.ndarray | None
    zmp: np.ndarray | None
    waist: np.ndarray | None
    wrenches: dict[str, np.ndarray] = field(default_factory=dict)
    contacts: dict[str, np.ndarray] = field(default_factory=dict)
    grasps: dict[str, np.ndarray] = field(default_factory=dict)
    joint_names: tuple[str, ...] = ()
    robot: str = ""
    meta: dict = field(default_factory=dict)

    def base_pose(self) -> np.ndarray:
        """(N, 7) base position and quaternion (x, y, z, w), w >= 0, from the waist file."""
        return np.column_stack([self.waist[:, :3], matrix_to_quat(rpy_to_matrix(self.waist[:, 3:]))])

    def zmp_world(self) -> np.ndarray:
        """(N, 3) ZMP in the world: R zmp + p."""
        rot = rpy_to_matrix(self.waist[:, 3:])
        return np.einsum("nij,nj->ni", rot, self.zmp) + self.waist[:, :3]


def read_pattern_file(path: str | os.PathLike, dim: int | None = None) -> np.ndarray:
    """(N, 1 + dim) records of one pattern file; every line must have the same width."""
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii")
    except FileNotFoundError:
        raise UserError("pattern file not found", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"cannot read pattern file ({exc})", source=str(path)) from None
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            row = [float(v) for v in line.split()]
        except ValueError as exc:
            raise UserError(f"not a number ({exc})", source=f"{path}:{number}") from None
        width = 1 + dim if dim is not None else (len(rows[0]) if rows else len(row))
        if len(row) != width:
            raise UserError(f"{len(row)} values, expected {width} (time + {width - 1})", source=f"{path}:{number}")
        rows.append(row)
    if not rows:
        raise UserError("pattern file has no records", source=str(path))
    return np.array(rows, dtype=float)


def read_openhrp(base: str | os.PathLike, joint_names: tuple[str, ...] | None = None,
                 contacts: list[str] | None = None) -> OpenHRPPattern:
    """Read the pattern files `<base>.*` back. Joint and contact names come from the sidecar
    `<base>.openhrp.json` when present, else from the arguments (else generic)."""
    base = Path(base)
    side_path = base.with_name(f"{base.name}.openhrp.json")
    side: dict = {}
    if side_path.exists():
        try:
            side = json.loads(side_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise UserError(f"unreadable sidecar ({exc})", source=str(side_path)) from None
        if side.get("format") != OPENHRP_FORMAT:
            raise UserError(f"not a {OPENHRP_FORMAT} sidecar", source=str(side_path), field="format")
    joint_names = tuple(side.get("joint_names", joint_names or ()))
    contacts = list(side.get("contacts", contacts or []))
    hands = list(side.get("grasps", []))
    n = len(joint_names) if joint_names else None
    dims = {"pos": n, "vel": n, "acc": n, "torque": n, "zmp": 3, "waist": 6,
            "wrenches": 6 * len(contacts) if contacts else None, "contacts": len(contacts) or None,
            "grasps": 6 * len(hands) if hands else None}
    records: dict[str, np.ndarray] = {}
    for ext, dim in dims.items():
        path = base.with_name(f"{base.name}.{ext}")
        if path.exists():
            records[ext] = read_pattern_file(path, dim)
    if not records:
        raise UserError("no pattern files found", source=f"{base}.*")
    first = next(iter(records))
    t = records[first][:, 0]
    for ext, rec in records.items():
        if rec.shape[0] != len(t) or not np.array_equal(rec[:, 0], t):
            raise UserError(f"times differ from {base.name}.{first}", source=f"{base}.{ext}")
    if not joint_names:
        width = next((records[e].shape[1] - 1 for e in ("pos", "vel", "acc", "torque") if e in records), 0)
        joint_names = tuple(f"joint{i}" for i in range(width))
    wrenches = {}
    if "wrenches" in records:
        values = records["wrenches"][:, 1:]
        if not contacts:
            contacts = [f"sensor{i}" for i in range(values.shape[1] // 6)]
        if values.shape[1] != 6 * len(contacts):
            raise UserError(f"{values.shape[1]} wrench values per record, not 6 per contact",
                            source=f"{base}.wrenches")
        wrenches = {c: values[:, 6 * i:6 * i + 6] for i, c in enumerate(contacts)}
    states = _states(records, contacts or list(wrenches), base)
    if "grasps" in records and not hands:
        raise UserError("no sidecar names the grasp hands", source=f"{base}.grasps")
    grasps = {h: records["grasps"][:, 1 + 6 * i:7 + 6 * i] for i, h in enumerate(hands)} \
        if "grasps" in records else {}

    def get(ext):
        return records[ext][:, 1:] if ext in records else None

    return OpenHRPPattern(t=t, q=get("pos"), qd=get("vel"), qdd=get("acc"), tau=get("torque"),
                          zmp=get("zmp"), waist=get("waist"), wrenches=wrenches, contacts=states,
                          grasps=grasps,
                          joint_names=joint_names,
                          robot=side.get("robot", ""), meta=side.get("meta", {}))


def _states(records: dict, contacts: list, base: Path) -> dict[str, np.ndarray]:
    """contact -> (N,) states from `<base>.contacts` ({} without it)."""
    if "contacts" not in records:
        return {}
    values = records["contacts"][:, 1:]
    if values.shape[1] != len(contacts):
        raise UserError(f"{values.shape[1]} contact states per record, not one per contact",
                        source=f"{base}.contacts")
    return {c: values[:, i] for i, c in enumerate(contacts)}
