"""The column layout of an exported table: one named, united column per scalar of a `Reference`.

Names (CSV header, JSON sidecar, and -- with '.' for ':' -- the FMU variables):

    t                                   time [s]
    q:<joint>  qd:<joint>  qdd:<joint>  joint position [rad|m], velocity, acceleration
    tau:<joint>                         feed-forward torque incl. friction [N.m|N]
    tau_friction:<joint>                its friction part
    base:x y z qx qy qz qw              floating-base position [m], quaternion (world)
    base_twist:vx vy vz wx wy wz        base velocity in the base frame [m/s, rad/s]
    base_acc:ax ay az dwx dwy dwz       base acceleration in the base frame [m/s2, rad/s2]
    f:<contact>:fx fy fz mx my mz       wrench on the robot, contact frame [N, N.m]
    cop:<contact>:x y z                 centre of pressure, world [m]
    com:x y z   zmp:x y z               centre of mass, zero-moment point, world [m]
    contact:<contact>                   1 on the ground, 0 in the air (`contacts.contact_states`) [1]
    grasp:<hand>:fx fy fz mx my mz      wrench a carried object applies to a second holding hand,
                                        in that hand's frame [N, N.m] (the first hand, which
                                        carries the object's body, receives its opposite)

The contact-state columns, then the grasp wrenches, come last, so older readers that index
columns by position keep theirs.

Joint units are "rad" (revolute) unless `joint_units` or `reference.meta["joint_units"]` say "m".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import UserError

BASE_POSE = ("x", "y", "z", "qx", "qy", "qz", "qw")
BASE_TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")
BASE_ACC = ("ax", "ay", "az", "dwx", "dwy", "dwz")
WRENCH = ("fx", "fy", "fz", "mx", "my", "mz")
XYZ = ("x", "y", "z")
JOINT_FIELDS = ("q", "qd", "qdd", "tau", "tau_friction")

_JOINT_UNITS = {  # field -> unit for revolute, prismatic
    "q": ("rad", "m"), "qd": ("rad/s", "m/s"), "qdd": ("rad/s2", "m/s2"),
    "tau": ("N.m", "N"), "tau_friction": ("N.m", "N"),
}
_FORBIDDEN = set(',"\r\n\t')


@dataclass(frozen=True)
class Column:
    """One scalar column: `name` (e.g. "q:knee"), `unit`, and where it lives in a Reference:
    `field` (attribute name), `key` (contact name for wrenches/cop, else None), `index` (column
    of that array)."""

    name: str
    unit: str
    field: str
    key: str | None
    index: int


def check_name(name: str, what: str = "name") -> None:
    """Names that go into headers and file names: non-empty, no comma, quote, tab or newline."""
    if not isinstance(name, str) or not name or name.strip() != name or set(name) & _FORBIDDEN:
        raise UserError(f"{what} {name!r} cannot be exported: it must be non-empty, without "
                        "surrounding spaces, commas, quotes, tabs or newlines", field=what)


def resolve_joint_units(reference, joint_units: dict[str, str] | None = None) -> dict[str, str]:
    """joint name -> "rad" | "m" for every joint (explicit mapping, then meta, then "rad")."""
    merged = dict(reference.meta.get("joint_units") or {})
    merged.update(joint_units or {})
    unknown = sorted(set(merged) - set(reference.joint_names))
    if unknown:
        raise UserError(f"joint_units names joints the reference does not have: {', '.join(unknown)}",
                        field="joint_units")
    out = {}
    for j in reference.joint_names:
        unit = merged.get(j, "rad")
        if unit not in ("rad", "m"):
            raise UserError(f"unit of joint {j!r} must be 'rad' or 'm', not {unit!r}", field="joint_units")
        out[j] = unit
    return out


def joint_unit(field: str, joint_base_unit: str) -> str:
    revolute, prismatic = _JOINT_UNITS[field]
    return revolute if joint_base_unit == "rad" else prismatic


def table_columns(reference, joint_units: dict[str, str]) -> list[Column]:
    """Every column of the CSV table, in file order (time first)."""
    for j in reference.joint_names:
        check_name(j, "joint name")
    for c in list(reference.wrenches) + list(reference.cop):
        check_name(c, "contact name")
    cols = [Column("t", "s", "t", None, 0)]
    for fld in ("q", "qd", "qdd", "tau", "tau_friction"):
        for i, j in enumerate(reference.joint_names):
            cols.append(Column(f"{fld}:{j}", joint_unit(fld, joint_units[j]), fld, None, i))
    for i, s in enumerate(BASE_POSE):
        cols.append(Column(f"base:{s}", "m" if i < 3 else "1", "base_pose", None, i))
    for i, s in enumerate(BASE_TWIST):
        cols.append(Column(f"base_twist:{s}", "m/s" if i < 3 else "rad/s", "base_twist", None, i))
    for i, s in enumerate(BASE_ACC):
        cols.append(Column(f"base_acc:{s}", "m/s2" if i < 3 else "rad/s2", "base_acc", None, i))
    for c in reference.wrenches:
        for i, s in enumerate(WRENCH):
            cols.append(Column(f"f:{c}:{s}", "N" if i < 3 else "N.m", "wrenches", c, i))
    for c in reference.cop:
        for i, s in enumerate(XYZ):
            cols.append(Column(f"cop:{c}:{s}", "m", "cop", c, i))
    for fld in ("com", "zmp"):
        for i, s in enumerate(XYZ):
            cols.append(Column(f"{fld}:{s}", "m", fld, None, i))
    cols += [Column(f"contact:{c}", "1", "contact", c, 0) for c in reference.wrenches]
    for g in reference.grasp:
        hand = grasp_hand(g)
        cols += [Column(f"grasp:{hand}:{s}", "N" if i < 3 else "N.m", "grasp", g, i)
                 for i, s in enumerate(WRENCH)]
    names = [c.name for c in cols]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise UserError(f"duplicate column names: {', '.join(dup)}", field="joint_names")
    return cols


def grasp_hand(name: str) -> str:
    """The hand frame of a grasp wrench's name ('grasp:<hand>', `physics.numeric`'s names)."""
    prefix, sep, hand = name.partition(":")
    if prefix != "grasp" or not sep:
        raise UserError(f"grasp wrench {name!r} cannot be exported: expected a name 'grasp:<hand>'",
                        field="grasp")
    check_name(hand, "grasp hand")
    return hand


def column_values(reference, column: Column) -> np.ndarray:
    """(N,) values of one column."""
    if column.field == "contact":
        from ..motion.contacts import contact_states

        return contact_states(reference)[column.key]
    arr = getattr(reference, column.field)
    if column.key is not None:
        arr = arr[column.key]
    return np.asarray(arr if column.field == "t" else arr[:, column.index], dtype=float)


def to_matrix(reference, columns: list[Column]) -> np.ndarray:
    """(N, len(columns)) table (the contact states worked out once, not per column)."""
    from ..motion.contacts import contact_states

    states = contact_states(reference) if any(c.field == "contact" for c in columns) else {}
    return np.column_stack([states[c.key] if c.field == "contact" else column_values(reference, c)
                            for c in columns])


def parse_header(names: list[str], source: str) -> tuple[list[Column], tuple[str, ...], list[str], list[str]]:
    """Columns of a CSV header written by `table_columns` -> (columns, joints, wrench contacts,
    cop contacts). Units are left empty (the sidecar has them); contact-state columns come back
    with field "contact" (derived data: `read_csv` checks them against the phases)."""
    if not names or names[0] != "t":
        raise UserError("the first column must be 't'", source=source, field="header")
    joints: dict[str, list[str]] = {f: [] for f in JOINT_FIELDS}
    wrench_contacts: list[str] = []
    cop_contacts: list[str] = []
    cols = [Column("t", "", "t", None, 0)]
    single = {"base": ("base_pose", BASE_POSE), "base_twist": ("base_twist", BASE_TWIST),
              "base_acc": ("base_acc", BASE_ACC), "com": ("com", XYZ), "zmp": ("zmp", XYZ)}
    for name in names[1:]:
        prefix, sep, rest = name.partition(":")
        if not sep or not rest:
            raise UserError(f"column {name!r} is not 'kind:name'", source=source, field="header")
        if prefix in JOINT_FIELDS:
            cols.append(Column(name, "", prefix, None, len(joints[prefix])))
            joints[prefix].append(rest)
        elif prefix in single:
            fld, subs = single[prefix]
            if rest not in subs:
                raise UserError(f"unknown column {name!r}", source=source, field="header")
            cols.append(Column(name, "", fld, None, subs.index(rest)))
        elif prefix in ("f", "cop"):
            contact, sep2, comp = rest.rpartition(":")
            subs = WRENCH if prefix == "f" else XYZ
            if not sep2 or comp not in subs:
                raise UserError(f"unknown column {name!r}", source=source, field="header")
            (wrench_contacts if prefix == "f" else cop_contacts).append(contact)
            cols.append(Column(name, "", "wrenches" if prefix == "f" else "cop", contact, subs.index(comp)))
        elif prefix == "contact":
            cols.append(Column(name, "", "contact", rest, 0))
        elif prefix == "grasp":
            hand, sep2, comp = rest.rpartition(":")
            if not sep2 or not hand or comp not in WRENCH:
                raise UserError(f"unknown column {name!r}", source=source, field="header")
            cols.append(Column(name, "", "grasp", f"grasp:{hand}", WRENCH.index(comp)))
        else:
            raise UserError(f"unknown column {name!r}", source=source, field="header")
    order = tuple(joints["q"])
    for fld in JOINT_FIELDS:
        if tuple(joints[fld]) != order:
            raise UserError(f"the {fld}: columns do not name the same joints in the same order as q:",
                            source=source, field="header")
    return cols, order, list(dict.fromkeys(wrench_contacts)), list(dict.fromkeys(cop_contacts))
