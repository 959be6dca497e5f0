"""Load and validate `models/<robot>/robot.yaml` into an immutable `RobotModel`.

Every mistake (unknown joint or frame, missing parameter, negative resistance, non-positive limit)
is reported as one UserError naming the file, line and field.
"""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from difflib import get_close_matches
from pathlib import Path

import numpy as np

from ..core.errors import UserError, did_you_mean
from ..core.yamlio import Located, Section, load_yaml
from .packaged import package_root_for, packaged_file
from .robot import Actuators, Contact, RobotModel, Sole

_TOP_KEYS = {"name", "description", "urdf", "srdf", "base", "locked_joints", "contacts",
             "actuator_types", "joints", "postures",
             "controller"}  # PD gains of `motionopt simulate`: RobotModel.controller, for simulate.controller
_SOURCE_KEYS = {"distribution", "file", "package"}
_CONTACT_KEYS = {"frame", "mu", "sole"}
_SOLE_KEYS = {"x_neg", "x_pos", "y_neg", "y_pos", "z_surf"}
_ACTUATOR_KEYS = set(Actuators.FIELDS)
_JOINT_KEYS = {"type"} | _ACTUATOR_KEYS

# Sign rules of every actuator parameter: (strictly positive?, description).
_POSITIVE = {"u_v": False, "u_d": False, "R": False, "K_em": True, "u_max": True, "qd_max": True}

MODELS_DIR = Path(__file__).resolve().parents[3] / "models"


def resolve_robot_dir(name_or_path: str | Path, base: Path | None = None) -> Path:
    """A robot folder from a path (file or folder) or a bare name under the repo's `models/`."""
    candidates = []
    p = Path(name_or_path)
    if base is not None and not p.is_absolute():
        candidates.append(base / p)
    candidates.append(p)
    candidates.append(MODELS_DIR / str(name_or_path))
    for c in candidates:
        if c.is_file() and c.name.endswith((".yaml", ".yml")):
            return c.parent
        if (c / "robot.yaml").is_file():
            return c
    known = sorted(d.name for d in MODELS_DIR.iterdir() if (d / "robot.yaml").is_file()) \
        if MODELS_DIR.is_dir() else []
    hint = get_close_matches(str(name_or_path), known, n=1)
    extra = f" (did you mean '{hint[0]}'?)" if hint else (f"; known: {', '.join(known)}" if known else "")
    raise UserError(f"unknown robot '{name_or_path}': no robot.yaml found{extra}")


@contextmanager
def native_stderr():
    """Capture what C++ code (urdfdom, Pinocchio) prints on file descriptor 2 during the block, so
    a malformed URDF gives our one line instead of theirs first. Yields a list that receives the
    captured lines once the block ends."""
    lines: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no stderr at all: nothing to hide
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read(64 * 1024).decode("utf-8", "replace").splitlines())


def _native_detail(lines: list[str], exc: Exception) -> str:
    """The most telling line of a native parser's failure: its first 'Error:' text, else the
    exception's first line."""
    for line in lines:
        text = line.strip()
        if text.startswith("Error:"):
            return text[len("Error:"):].strip()
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0]


def _text(doc: Located, path: tuple, value, what: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise doc.error(path, f"{what} must be a non-empty string, got {_shape(value)}")
    return value


def _shape(value) -> str:
    if isinstance(value, (dict, list)):
        return f"a {'mapping' if isinstance(value, dict) else 'list'}"
    return repr(value)


def _check_keys(doc: Located, path: tuple, value, allowed: set, what: str) -> dict:
    if not isinstance(value, dict):
        raise doc.error(path, f"{what} must be a mapping, got {type(value).__name__}")
    for key in value:
        if not isinstance(key, str) or key not in allowed:
            hint = get_close_matches(str(key), sorted(allowed), n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else f"; allowed: {', '.join(sorted(allowed))}"
            raise doc.error(path + (key,), f"unknown key '{key}'{extra}")
    return value


def _number(doc: Located, path: tuple, value, *, positive=False, nonnegative=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise doc.error(path, f"expected a number, got {value!r}")
    value = float(value)
    if not np.isfinite(value):
        raise doc.error(path, f"expected a finite number, got {value}")
    if positive and value <= 0:
        raise doc.error(path, f"must be > 0, got {value:g}")
    if nonnegative and value < 0:
        raise doc.error(path, f"must be >= 0, got {value:g}")
    return value


def _resolve_source(doc: Located, path: tuple, spec, robot_dir: Path) -> Path:
    """A file given as a path next to robot.yaml, or as {distribution, file} found via metadata."""
    if isinstance(spec, str):
        spec = {"file": spec}
    spec = _check_keys(doc, path, spec, _SOURCE_KEYS, "file reference")
    if "file" not in spec:
        raise doc.error(path, "missing 'file'")
    _text(doc, path + ("file",), spec["file"], "file")
    for key in ("distribution", "package"):
        if key in spec:
            _text(doc, path + (key,), spec[key], key)
    if "distribution" in spec:
        try:
            return packaged_file(spec["distribution"], spec["file"])
        except UserError as exc:
            raise doc.error(path, str(exc)) from None
    local = (robot_dir / spec["file"]).resolve()
    if not local.is_file():
        raise doc.error(path + ("file",), f"file '{spec['file']}' not found next to robot.yaml")
    return local


def _check_model_file(doc: Located, path: tuple, file: Path, what: str) -> Path:
    """A URDF / SRDF that Pinocchio may read: a regular file within the model_bytes limit."""
    from ..core.limits import LIMITS

    cap = LIMITS["model_bytes"].value()
    size = file.stat().st_size
    if size > cap:
        raise doc.error(path, f"{what} {file.name} is {size} bytes, more than the limit of {cap} "
                        f"({LIMITS['model_bytes'].hint()})")
    return file


def load_robot(name_or_path: str | Path) -> RobotModel:
    """Load a robot folder (or its robot.yaml, or a name under models/) and validate it."""
    robot_dir = resolve_robot_dir(name_or_path)
    doc = load_yaml(robot_dir / "robot.yaml", what="robot file")
    spec = _check_keys(doc, (), doc.data if doc.data is not None else {}, _TOP_KEYS, "robot file")
    for required in ("name", "urdf", "joints"):
        if required not in spec:
            raise doc.error((), f"missing required field '{required}'")
    _text(doc, ("name",), spec["name"], "name")

    urdf, package_dirs, base, full = _load_urdf(doc, spec, robot_dir)
    srdf, srdf_postures = _load_srdf(doc, spec, robot_dir, full)
    model, locked = _lock_joints(doc, spec.get("locked_joints") or {}, full)
    model.name = str(spec["name"])
    joint_names, q_index, v_index = _actuated_joints(doc, model)

    actuators = _load_actuators(doc, spec, model, joint_names, v_index)
    contacts = _load_contacts(doc, spec.get("contacts") or {}, model)
    postures = _load_postures(doc, spec.get("postures") or {}, model, full, srdf_postures,
                              joint_names, q_index)

    return RobotModel(
        name=str(spec["name"]), source=robot_dir, urdf=urdf, package_dirs=tuple(package_dirs),
        model=model, floating_base=(base == "free-flyer"), joint_names=tuple(joint_names),
        q_index=q_index, v_index=v_index,
        lower=np.array(model.lowerPositionLimit[q_index]),
        upper=np.array(model.upperPositionLimit[q_index]),
        actuators=actuators, contacts=contacts, locked_joints={k: float(v) for k, v in locked.items()},
        postures=postures, srdf=srdf,
        joint_types=tuple((spec["joints"][j] or {}).get("type") for j in joint_names),
        controller=_load_controller(doc, spec),
    )


def _load_urdf(doc, spec, robot_dir: Path):
    """(URDF path, package dirs, base kind, full Pinocchio model): the URDF parsed with the base
    the file asks for; Pinocchio's own complaint (printed on stderr) becomes the message."""
    import pinocchio as pin

    urdf = _check_model_file(doc, ("urdf",), _resolve_source(doc, ("urdf",), spec["urdf"], robot_dir), "URDF")
    package_dirs = []
    if isinstance(spec["urdf"], dict) and "package" in spec["urdf"]:
        root = package_root_for(urdf, spec["urdf"]["package"])
        if root:
            package_dirs.append(root)
    package_dirs.append(str(urdf.parent))

    base = spec.get("base", "fixed")
    if not isinstance(base, str) or base not in ("free-flyer", "fixed"):
        raise doc.error(("base",), f"must be 'free-flyer' or 'fixed', got {_shape(base)}")
    with native_stderr() as printed:
        try:
            if base == "free-flyer":
                full = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
            else:
                full = pin.buildModelFromUrdf(str(urdf))
            error = None
        except Exception as exc:  # pinocchio raises ValueError/RuntimeError with its own text
            error = exc
    if error is not None:
        raise doc.error(("urdf",), f"cannot parse URDF {urdf.name}: {_native_detail(printed, error)}")
    return urdf, package_dirs, base, full


def _load_srdf(doc, spec, robot_dir: Path, full) -> tuple[Path | None, dict]:
    """(SRDF path or None, its postures): read in the full model, before any joint is locked."""
    import pinocchio as pin

    if "srdf" not in spec:
        return None, {}
    srdf = _check_model_file(doc, ("srdf",), _resolve_source(doc, ("srdf",), spec["srdf"], robot_dir), "SRDF")
    with native_stderr() as printed:
        try:
            pin.loadReferenceConfigurations(full, str(srdf), False)
            error = None
        except Exception as exc:  # malformed XML, unknown joints: RuntimeError with its text
            error = exc
    if error is not None:
        raise doc.error(("srdf",), f"cannot read SRDF {srdf.name}: {_native_detail(printed, error)}")
    return srdf, {e.key(): np.array(e.data()) for e in full.referenceConfigurations}


def _lock_joints(doc, locked, full) -> tuple:
    """(reduced model, the `locked_joints` mapping): each 1-dof joint fixed at its value, within
    its limits; the full model itself when nothing is locked."""
    import pinocchio as pin

    if not isinstance(locked, dict):
        raise doc.error(("locked_joints",), "must be a mapping joint -> value [rad or m]")
    q_lock = pin.neutral(full)
    lock_ids = []
    for jname, value in locked.items():
        path = ("locked_joints", jname)
        if not isinstance(jname, str) or not full.existJointName(jname):
            extra = did_you_mean(jname, list(full.names))
            raise doc.error(path, f"unknown joint '{jname}'{extra}")
        jid = full.getJointId(jname)
        if full.joints[jid].nq != 1:
            raise doc.error(path, f"joint '{jname}' is not a 1-dof joint and cannot be locked here")
        value = _number(doc, path, value)
        idx = full.joints[jid].idx_q
        lo, hi = full.lowerPositionLimit[idx], full.upperPositionLimit[idx]
        if not (lo - 1e-12 <= value <= hi + 1e-12):
            raise doc.error(path, f"value {value:g} outside the joint limits [{lo:g}, {hi:g}]")
        q_lock[idx] = value
        lock_ids.append(jid)
    model = pin.buildReducedModel(full, lock_ids, q_lock) if lock_ids else full
    return model, locked


def _actuated_joints(doc, model) -> tuple[list[str], np.ndarray, np.ndarray]:
    """(names, q indices, v indices) of the actuated joints: every 1-dof joint of the reduced
    model (base excluded); any other joint kind is refused."""
    joint_names, q_index, v_index = [], [], []
    for jid in range(1, model.njoints):
        joint = model.joints[jid]
        if joint.shortname() == "JointModelFreeFlyer":
            continue
        if joint.nq != 1 or joint.nv != 1:
            raise doc.error(("urdf",), f"joint '{model.names[jid]}' ({joint.shortname()}) is not "
                            "supported: only revolute, prismatic and fixed joints")
        joint_names.append(model.names[jid])
        q_index.append(joint.idx_q)
        v_index.append(joint.idx_v)
    return joint_names, np.array(q_index, dtype=int), np.array(v_index, dtype=int)


def _load_controller(doc, spec) -> Section:
    """The `controller:` section, only checked to be a mapping: simulate.controller and
    simulate.stabilizer interpret its gains (and name its lines) when a simulation asks."""
    section = spec.get("controller") or {}
    if not isinstance(section, dict):
        raise doc.error(("controller",), "must be a mapping actuator-type or joint -> {kp, kd}")
    return Section(section, doc.source, ("controller",), doc.lines)


def _load_actuators(doc, spec, model, joint_names, v_index) -> Actuators:
    types = spec.get("actuator_types") or {}
    if not isinstance(types, dict):
        raise doc.error(("actuator_types",), "must be a mapping type-name -> parameters")
    for tname, params in types.items():
        _check_keys(doc, ("actuator_types", tname), params, _ACTUATOR_KEYS, "actuator type")
    joints = spec["joints"]
    if not isinstance(joints, dict):
        raise doc.error(("joints",), "must be a mapping joint-name -> parameters")
    for jname in joints:
        if jname not in joint_names:
            extra = did_you_mean(str(jname), joint_names)
            locked = jname in (spec.get("locked_joints") or {})
            why = "is locked" if locked else f"is not an actuated joint of the model{extra}"
            raise doc.error(("joints", jname), f"joint '{jname}' {why}")
    values = {f: np.zeros(len(joint_names)) for f in Actuators.FIELDS}
    for j, jname in enumerate(joint_names):
        path = ("joints", jname)
        if jname not in joints:
            raise doc.error(("joints",), f"missing actuator parameters for joint '{jname}'")
        entry = _check_keys(doc, path, joints[jname] or {}, _JOINT_KEYS, "joint entry")
        merged = {}
        if "type" in entry:
            if not isinstance(entry["type"], str) or entry["type"] not in types:
                extra = did_you_mean(str(entry["type"]), list(types))
                raise doc.error(path + ("type",), f"unknown actuator type '{entry['type']}'{extra}")
            merged.update({k: (("actuator_types", entry["type"], k), v)
                           for k, v in types[entry["type"]].items()})
        merged.update({k: (path + (k,), v) for k, v in entry.items() if k != "type"})
        urdf_defaults = {"u_max": model.effortLimit[v_index[j]], "qd_max": model.velocityLimit[v_index[j]]}
        for f in Actuators.FIELDS:
            if f in merged:
                fpath, raw = merged[f]
                val = _number(doc, fpath, raw, positive=_POSITIVE[f], nonnegative=not _POSITIVE[f])
            elif f in urdf_defaults and np.isfinite(urdf_defaults[f]) and urdf_defaults[f] > 0:
                val = float(urdf_defaults[f])
            else:
                raise doc.error(path, f"missing parameter '{f}' for joint '{jname}'"
                                + (" (the URDF gives no positive limit)" if f in urdf_defaults else ""))
            values[f][j] = val
    return Actuators(**values)


def _load_contacts(doc, contacts, model) -> dict[str, Contact]:
    if not isinstance(contacts, dict):
        raise doc.error(("contacts",), "must be a mapping contact-name -> {frame, mu, sole}")
    out = {}
    for cname, entry in contacts.items():
        path = ("contacts", cname)
        entry = _check_keys(doc, path, entry, _CONTACT_KEYS, "contact")
        for req in ("frame", "mu", "sole"):
            if req not in entry:
                raise doc.error(path, f"missing '{req}'")
        frame = _text(doc, path + ("frame",), entry["frame"], "frame")
        if not model.existFrame(frame):
            names = [f.name for f in model.frames]
            extra = did_you_mean(str(frame), names)
            raise doc.error(path + ("frame",), f"unknown frame '{frame}'{extra}")
        mu = _number(doc, path + ("mu",), entry["mu"], positive=True)
        sole_spec = _check_keys(doc, path + ("sole",), entry["sole"], _SOLE_KEYS, "sole")
        dims = {}
        for k in _SOLE_KEYS:
            if k not in sole_spec:
                if k == "z_surf":
                    dims[k] = 0.0
                    continue
                raise doc.error(path + ("sole",), f"missing '{k}'")
            dims[k] = _number(doc, path + ("sole", k), sole_spec[k], nonnegative=(k != "z_surf"))
        if dims["x_neg"] + dims["x_pos"] <= 0 or dims["y_neg"] + dims["y_pos"] <= 0:
            raise doc.error(path + ("sole",), "sole rectangle has zero area")
        out[cname] = Contact(name=cname, frame=str(frame), frame_id=int(model.getFrameId(str(frame))),
                             sole=Sole(**dims), mu=mu)
    return out


def _load_postures(doc, postures, model, full, srdf_postures, joint_names, q_index):
    import pinocchio as pin

    if not isinstance(postures, dict):
        raise doc.error(("postures",), "must be a mapping posture-name -> {srdf: NAME} or {joints: ...}")
    out = {}
    for pname, entry in postures.items():
        path = ("postures", pname)
        entry = _check_keys(doc, path, entry, {"srdf", "joints"}, "posture")
        q = pin.neutral(model)
        if "srdf" in entry:
            _text(doc, path + ("srdf",), entry["srdf"], "srdf posture name")
            if entry["srdf"] not in srdf_postures:
                raise doc.error(path + ("srdf",), f"SRDF has no posture '{entry['srdf']}'")
            q_full = srdf_postures[entry["srdf"]]
            for jid in range(1, model.njoints):
                jname = model.names[jid]
                fj = full.getJointId(jname)
                jm, fm = model.joints[jid], full.joints[fj]
                q[jm.idx_q:jm.idx_q + jm.nq] = q_full[fm.idx_q:fm.idx_q + fm.nq]
        joints = entry.get("joints") or {}
        if not isinstance(joints, dict):
            raise doc.error(path + ("joints",), f"must be a mapping joint -> value [rad or m], got {_shape(joints)}")
        for jname, value in joints.items():
            if jname not in joint_names:
                extra = did_you_mean(str(jname), joint_names)
                raise doc.error(path + ("joints", jname), f"unknown joint '{jname}'{extra}")
            q[q_index[joint_names.index(jname)]] = _number(doc, path + ("joints", jname), value)
        out[pname] = q
    return out
