"""`load_study(path)`: a study file (and the files it extends) -> a validated, expanded `Study`.

Steps: load each YAML safely with line numbers (yamlio); follow `extends` (relative to the file that
names it; mappings merge, lists and scalars replace); validate the merged data as a `StudyConfig`;
expand the sweep and validate every point again; resolve the paths a study names (robot, warm
start, compare_with, extends) explicitly against the file that wrote them, and record the ones that
lie outside the study's folder tree and `models/`. Nothing is executed or imported from a study.

Every problem is a one-line `UserError` located at the file and line that hold the bad value.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from difflib import get_close_matches
from functools import lru_cache
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..core.errors import FieldError, UserError, dotted_path
from ..core.yamlio import Located, load_yaml
from .diagnostics import SourceMap, StudyError, located_error, locate_field_error, validation_problems
from .schema import FrozenDict, StudyConfig, point_hash, with_default_constraints
from .sweep import expand, point_label

MAX_EXTENDS_DEPTH = 16


@lru_cache(maxsize=None)
def models_dir() -> Path:
    from ..model.loader import MODELS_DIR

    return Path(MODELS_DIR).resolve()


@dataclass(frozen=True)
class ExternalPath:
    """A path named by a study that resolves outside its folder tree and models/ (reported)."""

    field: str
    value: str
    resolved: Path
    where: str

    def describe(self) -> str:
        return f"{self.where}: {self.field}: '{self.value}' resolves outside the study folder: {self.resolved}"


@dataclass(frozen=True)
class Point:
    """One point of a study: its swept values, validated config and identity."""

    index: int
    overrides: FrozenDict  # swept key as written -> value
    config: StudyConfig
    hash: str
    sources: SourceMap = field(compare=False, repr=False)

    def resolved(self) -> dict:
        """Plain resolved config of this point (what the runner receives and config.yaml holds)."""
        return self.config.resolved_dict()

    @property
    def label(self) -> str:
        return point_label(self.overrides) or "(single point)"


@dataclass(frozen=True)
class Study:
    """A loaded study: the config, where each value came from, and its expanded points."""

    path: Path
    config: StudyConfig
    files: tuple[Located, ...]  # the study file first, then each file it extends
    sources: SourceMap = field(compare=False, repr=False)
    points: tuple[Point, ...] = ()
    swept: tuple[str, ...] = ()
    external_paths: tuple[ExternalPath, ...] = ()

    @property
    def name(self) -> str:
        return self.config.name

    @property
    def folder(self) -> Path:
        return self.path.parent

    def where(self, path: tuple, point: Point | None = None) -> str:
        return (point.sources if point else self.sources).where(tuple(path))

    def error(self, path: tuple, message: str, point: Point | None = None) -> UserError:
        """A located one-line UserError about the field at `path` (of a point, if given)."""
        return located_error(point.sources if point else self.sources, path, message)

    def locate(self, exc: FieldError, point: Point | None = None) -> UserError:
        """A FieldError from a later stage, as `file:line: path: message`."""
        err = locate_field_error(point.sources if point else self.sources, exc)
        if point is not None and point.overrides:
            return UserError(f"{err} (sweep point {point.index + 1}: {point.label})")
        return err

    def point(self, selector: str) -> Point:
        """The point whose hash starts with `selector` (UserError if none or ambiguous)."""
        hits = [p for p in self.points if p.hash.startswith(selector)]
        if len(hits) == 1:
            return hits[0]
        if hits:
            raise UserError(f"point '{selector}' is ambiguous: {', '.join(p.hash for p in hits)}")
        hint = get_close_matches(selector, [p.hash for p in self.points], n=1)
        extra = f" (did you mean '{hint[0]}'?)" if hint else ""
        raise UserError(f"study '{self.name}' has no point '{selector}'{extra}")


# ---- files and extends ----------------------------------------------------------------------


def _load_chain(path: Path) -> list[Located]:
    """The study file and the files it extends, child first; UserError on cycles or bad files."""
    chain: list[Located] = []
    seen: dict[Path, Located] = {}
    current = Path(path)
    referrer: Located | None = None
    while True:
        real = current.resolve()
        if real in seen:
            raise located_error(referrer, ("extends",),
                                f"'{referrer.data['extends']}' extends a file already in the chain "
                                f"({real}); expected no cycle")
        if referrer is not None and not current.is_file():
            raise located_error(referrer, ("extends",), f"file '{referrer.data['extends']}' not found "
                                f"(resolved to {real}; expected a path relative to this file)")
        doc = load_yaml(current, what="study file")
        if doc.data is None:
            raise UserError("empty study file (expected a mapping with name, robot, motion, criteria)",
                            source=str(current))
        if not isinstance(doc.data, dict):
            raise located_error(doc, (), f"got {type(doc.data).__name__} at the top level (expected a "
                                "mapping with name, robot, motion, criteria)")
        chain.append(doc)
        seen[real] = doc
        parent = doc.data.get("extends")
        if parent is None:
            return chain
        if not isinstance(parent, str) or not parent.strip():
            raise located_error(doc, ("extends",), "expected a path to a study file (a string)")
        if len(chain) > MAX_EXTENDS_DEPTH:
            raise located_error(doc, ("extends",), f"more than {MAX_EXTENDS_DEPTH} levels of extends")
        referrer = doc
        current = current.parent / parent


def _merge_into(target: dict, child: dict, path: tuple, smap: SourceMap, doc: Located) -> None:
    """Deep merge: mappings merge key by key, everything else (lists, scalars) replaces."""
    for key, value in child.items():
        p = path + (key,)
        if key in target and isinstance(target[key], dict) and isinstance(value, dict):
            target[key] = dict(target[key])
            _merge_into(target[key], value, p, smap, doc)
        else:
            target[key] = copy.deepcopy(value)
            smap.replace(p, doc)


def merge_chain(chain: list[Located]) -> tuple[dict, SourceMap]:
    """Merged data (without `extends`) and where each part came from."""
    smap = SourceMap(root=chain[0])
    merged: dict = {}
    for doc in reversed(chain):
        _merge_into(merged, {k: v for k, v in doc.data.items() if k != "extends"}, (), smap, doc)
    return merged, smap


# ---- paths named by a study -----------------------------------------------------------------


def _inside(path: Path, roots) -> bool:
    for root in roots:
        try:
            path.relative_to(root)
            return True
        except ValueError:
            continue
    return False


def _resolve_paths(raw: dict, smap: SourceMap, study_dir: Path, external: dict, *,
                   in_place: bool = False) -> dict:
    """`raw` (a copy unless in_place) with robot / warm_start / compare_with made absolute (names kept)."""
    roots = (study_dir.resolve(), models_dir())
    out = raw if in_place else copy.deepcopy(raw)

    def origin_dir(path):
        doc, _ = smap.origin(path)
        return Path(doc.source).resolve().parent

    def note(path, value, resolved):
        if not _inside(resolved, roots):
            key = (dotted_path(path), str(resolved))
            external.setdefault(key, ExternalPath(dotted_path(path), str(value), resolved, smap.where(path)))

    robot = out.get("robot")
    if isinstance(robot, str) and robot:
        out["robot"] = _resolve_robot(robot, origin_dir(("robot",)), smap, note)
    solver = out.get("solver")
    if isinstance(solver, dict) and isinstance(solver.get("warm_start"), str):
        ws = solver["warm_start"]
        if ws not in ("nearest", "none") and ws:
            path = ("solver", "warm_start")
            target = (origin_dir(path) / ws).resolve()
            if not (target / "summary.json").is_file():
                raise located_error(smap, path, f"'{ws}' is not a finished run folder (no summary.json "
                                    f"in {target}; expected 'nearest', 'none' or a point folder)")
            note(path, ws, target)
            solver["warm_start"] = str(target)
    dashboard = out.get("dashboard")
    if isinstance(dashboard, dict) and isinstance(dashboard.get("compare_with"), list):
        items = dashboard["compare_with"]
        for i, item in enumerate(items):
            if isinstance(item, str) and item and "=" not in item:
                path = ("dashboard", "compare_with", i)
                target = (origin_dir(path) / item).resolve()
                note(path, item, target)
                items[i] = str(target)
    return out


def _resolve_robot(value: str, base: Path, smap: SourceMap, note) -> str:
    """A bare name under models/ stays a name; a path becomes the absolute robot folder."""
    models = models_dir()
    looks_like_path = "/" in value or value.endswith((".yaml", ".yml")) or value.startswith(".")
    local = base / value
    if local.is_file() and local.name.endswith((".yaml", ".yml")):
        resolved = local.resolve().parent
        note(("robot",), value, resolved)
        return str(resolved)
    if (local / "robot.yaml").is_file() and (looks_like_path or not (models / value / "robot.yaml").is_file()):
        resolved = local.resolve()
        note(("robot",), value, resolved)
        return str(resolved)
    if not looks_like_path and (models / value / "robot.yaml").is_file():
        return value
    known = sorted(d.name for d in models.iterdir() if (d / "robot.yaml").is_file()) if models.is_dir() else []
    hint = get_close_matches(value, known, n=1)
    extra = f" (did you mean '{hint[0]}'?)" if hint else f" (expected a name under models/: {', '.join(known)}, or a path)"
    raise located_error(smap, ("robot",), f"unknown robot '{value}': no robot.yaml found{extra}")


# ---- the loader -----------------------------------------------------------------------------


def _validate(raw: dict, smap: SourceMap, note: str = "") -> StudyConfig:
    try:
        return StudyConfig.model_validate(raw)
    except ValidationError as exc:
        problems = validation_problems(exc, StudyConfig, raw, smap, top_keys_extra=("extends",), note=note)
        raise StudyError(problems) from None


def _check_sizes(config: StudyConfig, smap: SourceMap, note: str, joints: dict) -> None:
    """Time grids, coefficients and samples within `motionopt.core.limits` (study/sizes.py)."""
    from .sizes import robot_joints, size_problems

    if config.robot not in joints:
        joints[config.robot] = robot_joints(config.robot)
    problems = size_problems(config, joints[config.robot])
    if problems:
        raise StudyError([located_error(smap, path, message + note) for path, message in problems])


def load_study(path: str | Path, *, max_points: int | None = None) -> Study:
    """Load, merge, validate and expand a study file; UserError (one line) on any problem.

    `max_points`: the most sweep points accepted (default: the sweep_points limit,
    MOTIONOPT_MAX_SWEEP_POINTS; `motionopt run/validate --max-points`)."""
    path = Path(path)
    chain = _load_chain(path)
    merged, smap = merge_chain(chain)
    external: dict = {}
    for doc in chain[1:]:
        ref = chain[chain.index(doc) - 1]
        resolved = Path(doc.source).resolve()
        if not _inside(resolved, (path.resolve().parent, models_dir())):
            external[("extends", str(resolved))] = ExternalPath(
                "extends", str(ref.data["extends"]), resolved, ref.where(("extends",)))

    study_dir = path.resolve().parent
    base_config = _validate(merged, smap)
    base_raw = with_default_constraints(_resolve_paths(merged, smap, study_dir, external))
    base_config = _validate(base_raw, smap)

    points = []
    by_hash: dict[str, int] = {}
    joints: dict = {}
    for ex in expand(base_raw, smap, StudyConfig, max_points=max_points):
        label = point_label(ex.overrides)
        note = f" (sweep point {ex.index + 1}: {label})" if ex.overrides else ""
        raw = _resolve_paths(ex.raw, ex.sources, study_dir, external, in_place=True) if ex.overrides else ex.raw
        config = _validate(raw, ex.sources, note)
        _check_sizes(config, ex.sources, note, joints)
        digest = point_hash(config.resolved_dict())
        if digest in by_hash:
            first = by_hash[digest]
            earlier = points[first].overrides
            differing = [k for k in ex.overrides if _canon(ex.overrides[k]) != _canon(earlier.get(k))]
            key = (differing or list(ex.overrides))[0]
            raise located_error(smap, ex.origins[key], f"sweep point {ex.index + 1} ({label}) is the "
                                f"same study as point {first + 1} ({points[first].label}); expected "
                                "distinct values")
        by_hash[digest] = len(points)
        points.append(Point(ex.index, FrozenDict(ex.overrides), config, digest, ex.sources))

    swept = tuple(points[0].overrides) if points else ()
    _check_selectors(base_config, smap, points, swept)
    return Study(path=path, config=base_config, files=tuple(chain), sources=smap, points=tuple(points),
                 swept=swept, external_paths=tuple(external.values()))


def parse_selector(text: str) -> dict:
    """'friction.enabled=false, friction.c_r=10' -> {'friction.enabled': False, 'friction.c_r': 10}."""
    import yaml

    out = {}
    for part in text.split(","):
        key, sep, value = part.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"cannot parse '{part.strip()}' (expected path=value)")
        try:
            out[key.strip()] = yaml.safe_load(value.strip())
        except yaml.YAMLError:
            out[key.strip()] = value.strip()
    return out


def _check_selectors(config: StudyConfig, smap: SourceMap, points, swept) -> None:
    """dashboard.compare_with entries with '=' must select at least one point of the sweep."""
    for i, item in enumerate(config.dashboard.compare_with):
        if "=" not in item:
            continue
        path = ("dashboard", "compare_with", i)
        try:
            selector = parse_selector(item)
        except ValueError as exc:
            raise located_error(smap, path, str(exc)) from None
        for key in selector:
            if key not in swept:
                hint = get_close_matches(key, list(swept), n=1)
                extra = (f" (did you mean '{hint[0]}'?)" if hint else
                         f" (expected one of: {', '.join(swept)})" if swept else " (the study has no sweep)")
                raise located_error(smap, path, f"'{key}' is not a swept parameter{extra}")
        if not any(all(_canon(p.overrides[k]) == _canon(v) for k, v in selector.items()) for p in points):
            raise located_error(smap, path, f"no sweep point has {item} (expected a selector "
                                "matching at least one point)")


def _canon(value) -> str:
    import json

    return json.dumps(value, sort_keys=True, default=str)


def dump_study(config: StudyConfig) -> str:
    """YAML text of a resolved config (plain data; loads back to an equal config)."""
    import yaml

    return yaml.safe_dump(config.resolved_dict(), sort_keys=False, default_flow_style=None, width=100)


def plain_copy(value: Any) -> Any:
    """Deep copy as plain dicts and lists (FrozenDict/tuples turned into dict/list)."""
    if isinstance(value, dict):
        return {k: plain_copy(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain_copy(v) for v in value]
    return value
