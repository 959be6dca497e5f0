"""Controller tables: one CSV (header naming every column, SI units) plus a JSON sidecar.

Values are written with Python's shortest round-trip repr, so reading the CSV back gives the same
float64 numbers bit for bit. The sidecar (`<file>.csv.json`) records the robot, joint order, the
unit of every column, the sample rate and how the rows' times were made ("grid": t_k = k / rate
exactly, and whether the last row, the motion's end, is off that grid), the source study hash and check results found in
`reference.meta`, the contact phases (`contact_phases`: each phase's name, contacts, start and end,
each contact's lift-off and touch-down instants [s], and the contact-state columns), and the whole
meta so `read_csv` rebuilds the Reference exactly.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from ..core.atomic import write_text_atomic
from ..core.errors import UserError
from .columns import parse_header, resolve_joint_units, table_columns, to_matrix
from ..motion.contacts import contact_states, phases_of

TABLE_FORMAT = "motionopt.table/1"
CONVENTIONS = {
    "time": "s, strictly increasing",
    "base": "world position and quaternion (x, y, z, w) of the floating base",
    "base_twist": "base spatial velocity in the base frame (linear, angular)",
    "base_acc": "base spatial acceleration in the base frame (linear, angular)",
    "f": "wrench the ground applies to the robot, in the contact frame (force, moment)",
    "cop": "centre of pressure, world",
    "com": "centre of mass, world",
    "zmp": "zero-moment point on the ground, world",
    "tau": "feed-forward joint torque including friction",
    "contact": "1 when the contact is on the ground (switch instants included), 0 in the air",
    "grasp": "wrench a carried object applies to a second holding hand, in the hand's frame (force, "
             "moment); the first hand, which carries the object, receives its opposite",
}


def sidecar_path(csv_path: str | os.PathLike) -> Path:
    csv_path = Path(csv_path)
    return csv_path.with_name(csv_path.name + ".json")


def sample_rate(t: np.ndarray, meta: dict | None = None) -> float | None:
    """Rate [Hz] of a controller grid: the one meta records ("grid", else "export_rate_hz"), else
    that of a uniform grid (to 1e-9 of a step; the last interval may be shorter, the motion's end
    off the grid, `reference.controller_times`), else None."""
    grid = (meta or {}).get("grid")
    if isinstance(grid, dict) and grid.get("rate_hz"):
        return float(grid["rate_hz"])
    if meta and meta.get("export_rate_hz"):
        return float(meta["export_rate_hz"])
    if len(t) < 2:
        return None
    dt = np.diff(t)
    body = dt[:-1] if len(dt) > 1 and dt[-1] < dt[0] else dt
    step = float(np.mean(body))
    if np.ptp(body) <= 1e-9 * step:
        return float(1.0 / step)
    return None


def grid_of(reference) -> dict | None:
    """How the rows' times were made (`reference.grid_description`): from meta["grid"], else
    worked out from the times when they are a controller grid, else None."""
    from ..motion.reference import grid_description

    grid = reference.meta.get("grid")
    if isinstance(grid, dict):
        return grid
    rate = sample_rate(reference.t, reference.meta)
    return grid_description(reference.t, float(reference.t[-1]), rate) if rate else None


def provenance(meta: dict) -> dict:
    """Study hash and check results found in a reference's meta (None / {} when absent).

    Checks are every entry whose key starts with "check" ("checks", "check_limits", ...) at any
    depth, keyed by its dotted path (e.g. "retime.check" from the post-processing stage)."""
    study_hash = meta.get("study_hash")
    if study_hash is None and isinstance(meta.get("study"), dict):
        study_hash = meta["study"].get("hash")
    return {"study_hash": study_hash, "checks": _find_checks(meta)}


def _find_checks(obj, prefix: str = "") -> dict:
    found = {}
    if isinstance(obj, dict):
        for key, value in obj.items():
            path = f"{prefix}.{key}" if prefix else str(key)
            if str(key).startswith("check"):
                found[path] = value
            else:
                found.update(_find_checks(value, path))
    return found


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not JSON-serialisable")


def sidecar(reference, file_name: str, columns, fmt: str = TABLE_FORMAT, **extra) -> dict:
    prov = provenance(reference.meta)
    return {
        "format": fmt,
        "file": file_name,
        "robot": reference.robot,
        "joint_names": list(reference.joint_names),
        "contacts": {"wrenches": list(reference.wrenches), "cop": list(reference.cop)},
        "grasps": list(reference.grasp),
        "samples": len(reference.t),
        "t_start": float(reference.t[0]),
        "t_end": float(reference.t[-1]),
        "rate_hz": sample_rate(reference.t, reference.meta),
        "grid": grid_sidecar(reference),
        "columns": [{"name": c.name, "unit": c.unit} for c in columns],
        "source": {"study_hash": prov["study_hash"], "reference_format": "motionopt.reference/1"},
        "checks": prov["checks"],
        "conventions": CONVENTIONS,
        "plant": reference.meta.get("plant"),  # what `motionopt simulate` builds its plant from
        "contact_phases": {**phases_of(reference),
                           "columns": [{"name": c.name, "unit": c.unit, "contact": c.key}
                                       for c in columns if c.field == "contact"]},
        **extra,
        "meta": reference.meta,
    }


def grid_sidecar(reference) -> dict | None:
    """The sidecar's "grid" field: `grid_of` plus its sentence ("text")."""
    from ..motion.reference import grid_sentence

    grid = grid_of(reference)
    return None if grid is None else {**grid, "text": grid_sentence(grid)}


def write_json(path: Path, payload: dict) -> Path:
    return write_text_atomic(path, json.dumps(payload, indent=2, default=_json_default, allow_nan=True) + "\n")


def write_csv(reference, path: str | os.PathLike, *, joint_units: dict[str, str] | None = None) -> list[Path]:
    """Write `<path>` (CSV) and `<path>.json` (sidecar) atomically; return both paths."""
    path = Path(path)
    units = resolve_joint_units(reference, joint_units)
    columns = table_columns(reference, units)
    data = to_matrix(reference, columns)
    lines = [",".join(c.name for c in columns)]
    lines += [",".join(map(repr, row)) for row in data.tolist()]
    write_text_atomic(path, "\n".join(lines) + "\n")
    side = write_json(sidecar_path(path), sidecar(reference, path.name, columns))
    return [path, side]


def read_csv(path: str | os.PathLike):
    """Read a CSV written by `write_csv` (and its sidecar when present) back into a Reference."""
    from ..motion.reference import Reference

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError("table file not found", source=str(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"cannot read table ({exc})", source=str(path)) from None
    lines = text.splitlines()
    if not lines:
        raise UserError("empty table file", source=str(path))
    names = lines[0].split(",")
    columns, joints, wrench_contacts, cop_contacts = parse_header(names, str(path))
    rows = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(names):
            raise UserError(f"{len(cells)} values, header has {len(names)}", source=f"{path}:{number}")
        try:
            rows.append([float(c) for c in cells])
        except ValueError as exc:
            raise UserError(f"not a number ({exc})", source=f"{path}:{number}") from None
    if not rows:
        raise UserError("table has no rows", source=str(path))
    data = np.array(rows, dtype=float)
    n = len(data)
    arrays = {"t": data[:, 0]}
    sizes = {"q": len(joints), "qd": len(joints), "qdd": len(joints), "tau": len(joints),
             "tau_friction": len(joints), "base_pose": 7, "base_twist": 6, "base_acc": 6, "com": 3, "zmp": 3}
    filled = {k: np.zeros((n, w), dtype=bool) for k, w in sizes.items()}
    for k, w in sizes.items():
        arrays[k] = np.zeros((n, w))
    wrenches = {c: np.zeros((n, 6)) for c in wrench_contacts}
    cop = {c: np.zeros((n, 3)) for c in cop_contacts}
    grasps = list(dict.fromkeys(c.key for c in columns if c.field == "grasp"))
    grasp = {g: np.zeros((n, 6)) for g in grasps}
    seen_keyed = {(c.field, c.key, c.index) for c in columns if c.key is not None and c.field != "contact"}
    for i, col in enumerate(columns[1:], start=1):
        if col.field == "contact":
            continue
        if col.key is not None:
            {"wrenches": wrenches, "cop": cop, "grasp": grasp}[col.field][col.key][:, col.index] = data[:, i]
        else:
            arrays[col.field][:, col.index] = data[:, i]
            filled[col.field][:, col.index] = True
    missing = [k for k, f in filled.items() if not f.all()]
    missing += [f"f:{c}" for c in wrench_contacts if any(("wrenches", c, i) not in seen_keyed for i in range(6))]
    missing += [f"cop:{c}" for c in cop_contacts if any(("cop", c, i) not in seen_keyed for i in range(3))]
    missing += [g for g in grasps if any(("grasp", g, i) not in seen_keyed for i in range(6))]
    if missing:
        raise UserError(f"missing columns for {', '.join(missing)}", source=str(path), field="header")
    robot, meta = _read_sidecar(sidecar_path(path))
    try:
        ref = Reference(robot=robot, joint_names=joints, wrenches=wrenches, cop=cop, meta=meta,
                        grasp=grasp, **arrays)
    except ValueError as exc:
        raise UserError(str(exc), source=str(path)) from None
    _check_states(ref, {c.key: data[:, i] for i, c in enumerate(columns) if c.field == "contact"}, path)
    return ref


def _read_sidecar(side_path: Path) -> tuple[str, dict]:
    """(robot, meta) from a table's sidecar; ("", {}) when there is none."""
    if not side_path.exists():
        return "", {}
    try:
        side = json.loads(side_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise UserError(f"unreadable sidecar ({exc})", source=str(side_path)) from None
    if not isinstance(side, dict) or side.get("format") != TABLE_FORMAT:
        raise UserError(f"not a {TABLE_FORMAT} sidecar", source=str(side_path), field="format")
    return side.get("robot", ""), side.get("meta", {})


def _check_states(reference, read: dict, path: Path) -> None:
    """The contact-state columns are derived from the phases in meta: a table whose columns
    disagree with them (edited, or another sequence's sidecar) is refused rather than trusted."""
    expected = contact_states(reference)
    for c, values in read.items():
        if c not in expected:
            raise UserError(f"column contact:{c} names no wrench contact", source=str(path), field="header")
        if not np.array_equal(values, expected[c]):
            row = int(np.flatnonzero(values != expected[c])[0])
            raise UserError(f"contact:{c} at t = {reference.t[row]:.6g} s disagrees with the "
                            "sidecar's contact phases", source=f"{path}:{row + 2}", field="contact")
