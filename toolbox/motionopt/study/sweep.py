"""Sweeps: the `sweep` section, parameter paths, their expansion into points, and the nearest
finished neighbour.

A swept key is a path into the study such as `friction.c_r`, `criteria[0].weight` or
`criteria.energy.weight` (a criterion or constraint by its name, or by its type when unnamed).
`grid` keys form a cartesian product; `zip` keys advance together; the two combine as a product
(grid outermost, in file order). Each point is the merged study with its overrides applied, then
validated again as a whole, so a bad swept value is reported at the line of that value.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
import re
import typing
from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import Field, model_validator

from .diagnostics import (SourceMap, _is_model, _is_union, _split, field_name, field_type, located_error,
                          model_keys, suggest)
from .values import FrozenDict, Map, Model, field_error

# ---- the sweep section of a study ---------------------------------------------------------


class Sweep(Model):
    """The `sweep` section of a study (validated with it; `expand` below makes its points)."""

    grid: Map(Annotated[tuple[Any, ...], Field(min_length=1)]) = Field(default_factory=lambda: FrozenDict())
    zip: Map(Annotated[tuple[Any, ...], Field(min_length=1)]) = Field(default_factory=lambda: FrozenDict())

    @model_validator(mode="after")
    def _check(self):
        if not self.grid and not self.zip:
            raise field_error((), "no swept parameters (expected grid and/or zip with at least one path)")
        lengths = {k: len(v) for k, v in self.zip.items()}
        if lengths:
            first = next(iter(lengths))
            for key, n in lengths.items():
                if n != lengths[first]:
                    raise field_error(("zip", key), f"{n} values but zip '{first}' has "
                                      f"{lengths[first]} (expected zip lists of equal lengths)")
        for key in self.grid:
            if key in self.zip:
                raise field_error(("zip", key), f"'{key}' is swept in both grid and zip")
        return self


# ---- paths and expansion --------------------------------------------------------------------

_TOKEN = re.compile(r"([^\[\]]*)((?:\[-?\d+\])*)")
_NAMED_LISTS = ("criteria", "constraints")


def parse_key(key: str) -> tuple:
    """'criteria[0].weight' -> ('criteria', 0, 'weight'); ValueError on bad syntax."""
    parts = []
    for token in str(key).split("."):
        m = _TOKEN.fullmatch(token)
        if not m or not (m.group(1) or m.group(2)) or (not m.group(1) and not parts):
            raise ValueError(f"cannot parse path '{key}' (expected dotted names with optional [index], "
                             "e.g. friction.c_r or criteria[0].weight)")
        if m.group(1):
            parts.append(m.group(1))
        parts.extend(int(i) for i in re.findall(r"\[(-?\d+)\]", m.group(2)))
    return tuple(parts)


def resolve_key(key: str, raw: dict, root_type) -> tuple:
    """The data path of a swept key in `raw` (merged study), or ValueError with a did-you-mean."""
    parts = parse_key(key)
    if parts[0] in ("sweep", "extends"):
        raise ValueError(f"'{parts[0]}' cannot be swept")
    tp, node, path = root_type, raw, []
    for part in parts:
        bare, meta = _split(tp)
        if _is_union(bare):
            members = [a for a in typing.get_args(bare) if a is not type(None)]
            models = [m for m in members if _is_model(_split(m)[0])]
            if isinstance(node, dict) and len(models) == 1:
                tp = models[0]
            elif len(members) == 1:
                tp = members[0]
            elif models and node is None:
                tp = models[0]
            else:
                raise ValueError(f"'{_dotted(path)}' is {_kind(node)}: it has no field '{part}'")
            bare, meta = _split(tp)
        if _is_model(bare):
            if not isinstance(part, str) or not field_name(bare, part):
                where = f"'{_dotted(path)}'" if path else "the study"
                raise ValueError(f"{where} has no field {_show(part)}" + suggest(part, model_keys(bare)))
            tp = field_type(bare, part)
            node = node.get(part) if isinstance(node, dict) else None
            path.append(part)
            continue
        origin, args = typing.get_origin(bare), typing.get_args(bare)
        if origin in (tuple, list):
            items = node if isinstance(node, list) else []
            fixed = origin is tuple and args and args[-1] is not Ellipsis
            if isinstance(part, str) and part.lstrip("-").isdigit():
                part = int(part)
            if isinstance(part, int):
                size = len(args) if fixed else len(items)
                if not -size <= part < size:
                    raise ValueError(f"index [{part}] is out of range: '{_dotted(path)}' has {size} "
                                     f"item{'s' if size != 1 else ''} in the study")
                index = part % size
            elif path and path[-1] in _NAMED_LISTS and len(path) == 1:
                index = _named_index(items, part, path[-1])
            else:
                raise ValueError(f"'{_dotted(path)}' is a list (expected an [index] after it, not '{part}')")
            item_tp = args[index] if fixed else (args[0] if args else Any)
            node = items[index] if index < len(items) else None
            item_bare, item_meta = _split(item_tp)
            if _is_union(item_bare) and isinstance(node, dict) and "type" in node:
                from .diagnostics import _member_for_tag

                member = _member_for_tag(item_bare, node["type"])
                item_tp = member if member is not None else item_tp
            tp = item_tp
            path.append(index)
            continue
        if origin is dict:
            tp = args[1] if len(args) > 1 else Any
            node = node.get(part) if isinstance(node, dict) else None
            path.append(part)
            continue
        if bare is Any:
            node = None
            path.append(part)
            continue
        raise ValueError(f"'{_dotted(path)}' is {_kind(node)}: it has no field {_show(part)}")
    return tuple(path)


def _show(part):
    return f"[{part}]" if isinstance(part, int) else f"'{part}'"


def _kind(node) -> str:
    if isinstance(node, str):
        return "a name"
    if isinstance(node, (int, float)) and not isinstance(node, bool):
        return "a number"
    if isinstance(node, bool):
        return "true/false"
    return "a value"


def _named_index(items: list, name: str, listing: str) -> int:
    named = [i for i, it in enumerate(items) if isinstance(it, dict) and it.get("name") == name]
    if not named:
        named = [i for i, it in enumerate(items)
                 if isinstance(it, dict) and it.get("name") is None and it.get("type") == name]
    if len(named) == 1:
        return named[0]
    if len(named) > 1:
        raise ValueError(f"{len(named)} {listing} have type '{name}' (expected a name: add name: "
                         f"... to each, or use {listing}[index])")
    names = [it.get("name") or it.get("type") for it in items if isinstance(it, dict)]
    raise ValueError(f"no {listing} named '{name}'" + suggest(name, [n for n in names if n]))


def _dotted(path) -> str:
    from ..core.errors import dotted_path

    return dotted_path(tuple(path))


def set_value(raw: dict, path: tuple, value) -> None:
    """Set `raw[path] = value` in place, creating missing mappings on the way."""
    node = raw
    for part in path[:-1]:
        if isinstance(node, dict):
            if not isinstance(node.get(part), (dict, list)):
                node[part] = {}
            node = node[part]
        else:
            node = node[part]
    node[path[-1]] = copy.deepcopy(value)


@dataclass(frozen=True)
class Expanded:
    """One point before validation: its overrides, its data and where each value came from."""

    index: int
    overrides: dict  # swept key (as written) -> value
    raw: dict
    sources: SourceMap
    origins: dict  # swept key -> path of its value in the study ('sweep', 'grid', key, i)


def expand(raw: dict, sources: SourceMap, root_type, *, max_points: int | None = None) -> list[Expanded]:
    """All points of the merged study `raw` (its `sweep` already validated); one if no sweep.

    More points than `max_points` (default: the sweep_points limit) is a located error, raised
    before any point is built (a 1000 x 1000 grid would copy the study a million times)."""
    sweep = raw.get("sweep")
    base = {k: v for k, v in raw.items() if k != "sweep"}
    if not sweep:
        return [Expanded(0, {}, copy.deepcopy(base), sources.copy(), {})]
    groups = []  # (kind, [key...]) for grid keys one group each, zip keys one group together
    resolved = {}
    for kind in ("grid", "zip"):
        for key in (sweep.get(kind) or {}):
            try:
                path = resolve_key(key, base, root_type)
            except ValueError as exc:
                raise located_error(sources, ("sweep", kind, key), str(exc)) from None
            for other, (okind, opath) in resolved.items():
                n = min(len(path), len(opath))
                if path[:n] == opath[:n]:
                    raise located_error(sources, ("sweep", kind, key),
                                        f"overlaps the swept '{other}' (expected each parameter swept once)")
            resolved[key] = (kind, path)
    grid_keys = [k for k, (kind, _) in resolved.items() if kind == "grid"]
    zip_keys = [k for k, (kind, _) in resolved.items() if kind == "zip"]
    grid_axes = [list(enumerate(sweep["grid"][k])) for k in grid_keys]
    n_zip = len(sweep["zip"][zip_keys[0]]) if zip_keys else 1
    total = math.prod(len(axis) for axis in grid_axes) * n_zip
    from ..core.limits import LIMITS

    cap = LIMITS["sweep_points"].value() if max_points is None else max_points
    if total > cap:
        factors = [str(len(a)) for a in grid_axes] + ([str(n_zip)] if zip_keys else [])
        sizes = f"{' x '.join(factors)} = " if len(factors) > 1 else ""
        raise located_error(sources, ("sweep",), f"{sizes}{total} points is more than the limit "
                            f"of {cap} (raise it with --max-points N or "
                            f"{LIMITS['sweep_points'].env}=N)")
    points = []
    for combo in itertools.product(*grid_axes, range(n_zip)):
        grid_part, z = combo[:-1], combo[-1]
        data = copy.deepcopy(base)
        smap = sources.copy()
        overrides, origins = {}, {}
        for key, (i, value) in zip(grid_keys, grid_part):
            origins[key] = ("sweep", "grid", key, i)
            overrides[key] = value
        for key in zip_keys:
            origins[key] = ("sweep", "zip", key, z)
            overrides[key] = sweep["zip"][key][z]
        for key in overrides:
            _apply(data, smap, resolved[key][1], overrides[key], sources, origins[key])
        points.append(Expanded(len(points), overrides, data, smap, origins))
    return points


def _apply(data, smap: SourceMap, path, value, sources: SourceMap, sweep_path) -> None:
    set_value(data, path, value)
    doc, src = sources.origin(sweep_path)
    smap.replace(path, doc, src)


def point_label(overrides: dict) -> str:
    """'friction.c_r=10, friction.enabled=false' (YAML-ish values)."""
    from .diagnostics import render

    return ", ".join(f"{k}={render(v, 24)}" for k, v in overrides.items())


# ---- nearest finished neighbour -------------------------------------------------------------


def _canon(v) -> str:
    return json.dumps(v, sort_keys=True, default=str)


def coordinates(all_overrides: list[dict]) -> list[list[float | str]]:
    """Per point, per swept key: a number normalised to [0, 1], or a category label."""
    if not all_overrides:
        return []
    keys = list(all_overrides[0])
    cols = []
    for key in keys:
        values = [o.get(key) for o in all_overrides]
        numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
        if numeric:
            lo, hi = min(values), max(values)
            span = (hi - lo) or 1.0
            cols.append([(v - lo) / span for v in values])
        else:
            cols.append([_canon(v) for v in values])
    return [list(row) for row in zip(*cols)] if cols else [[] for _ in all_overrides]


def distance(a: list, b: list) -> float:
    total = 0.0
    for x, y in zip(a, b):
        if isinstance(x, str) or isinstance(y, str):
            total += 0.0 if x == y else 1.0
        else:
            total += (x - y) ** 2
    return math.sqrt(total)


def nearest(index: int, candidates: list[int], coords: list[list]) -> int | None:
    """Index among `candidates` nearest to point `index` (ties: the earliest in sweep order)."""
    best, best_d = None, math.inf
    for c in sorted(candidates):
        if c == index:
            continue
        d = distance(coords[index], coords[c])
        if d < best_d - 1e-12:
            best, best_d = c, d
    return best
