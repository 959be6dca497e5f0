"""Turning every study problem into one line: `file:line: field.path: message (expected ...)`.

A merged study comes from several files (the study, the files it `extends`, its sweep entries); a
`SourceMap` remembers, for each part of the merged data, which file and which path in that file it
came from. `located_error` is the one function that formats a problem at a data path; it serves the
loader's own checks, pydantic validation errors (`validation_problems`) and the optimizer's
`FieldError`s (`locate_field_error`).
"""

from __future__ import annotations

import types
import typing
from dataclasses import dataclass, field
from difflib import get_close_matches
from typing import Any, Literal, Union

from ..core.errors import FieldError, UserError, dotted_path
from ..core.yamlio import Located


# ---- where things came from -----------------------------------------------------------------


@dataclass
class SourceMap:
    """Data path of a merged document -> (Located file, path inside that file)."""

    root: Located
    entries: dict[tuple, tuple[Located, tuple]] = field(default_factory=dict)

    def copy(self) -> "SourceMap":
        return SourceMap(self.root, dict(self.entries))

    def replace(self, path: tuple, doc: Located, src: tuple | None = None) -> None:
        """The value at `path` (and everything below it) now comes from `doc` at `src`."""
        path = tuple(path)
        for key in [k for k in self.entries if len(k) > len(path) and k[:len(path)] == path]:
            del self.entries[key]
        self.entries[path] = (doc, tuple(path if src is None else src))

    def origin(self, path: tuple) -> tuple[Located, tuple]:
        """(file, path in that file) of the deepest known prefix of `path`."""
        path = tuple(path)
        for n in range(len(path), -1, -1):
            hit = self.entries.get(path[:n])
            if hit is not None:
                doc, src = hit
                return doc, src + path[n:]
        return self.root, path

    def where(self, path: tuple) -> str:
        doc, src = self.origin(path)
        return doc.where(src)

    def line(self, path: tuple) -> int:
        doc, src = self.origin(path)
        return doc.line(src) or 0


def located_error(where: SourceMap | Located, path: tuple, message: str) -> UserError:
    """The one formatter of study problems: `file:line: field.path: message`."""
    return UserError(message, source=where.where(tuple(path)), field=dotted_path(tuple(path)) or None)


def locate_field_error(where: SourceMap | Located, exc: FieldError) -> UserError:
    """A FieldError raised by a later stage (e.g. the optimizer), located in the study files."""
    return located_error(where, exc.path, exc.message)


class StudyError(UserError):
    """One or more problems in a study; the message is the first (by file order), one line."""

    def __init__(self, problems: list[UserError]):
        self.problems = list(problems)
        first = self.problems[0]
        super().__init__(str(first))


def suggest(name: Any, choices, *, listing: bool = True) -> str:
    """' (did you mean 'x'?)' or ' (expected one of: a, b)' or ''."""
    choices = [str(c) for c in choices]
    hint = get_close_matches(str(name), choices, n=1, cutoff=0.6)
    if hint:
        return f" (did you mean '{hint[0]}'?)"
    if listing and choices:
        return f" (expected one of: {', '.join(choices)})"
    return ""


def render(value: Any, limit: int = 40) -> str:
    """A short YAML-ish rendering of a user value for messages."""
    if isinstance(value, str):
        text = f"'{value}'" if value.isprintable() else repr(value)  # no control characters
    elif value is None:
        text = "null"
    elif isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, dict):
        text = "{" + ", ".join(f"{k}: {render(v, limit)}" for k, v in value.items()) + "}"
    elif isinstance(value, (list, tuple)):
        text = "[" + ", ".join(render(v, limit) for v in value) + "]"
    elif isinstance(value, float):
        text = repr(value)
    else:
        text = str(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


# ---- walking the schema's annotations -------------------------------------------------------


def _split(tp):
    """(bare type, metadata list) of an Annotated type (nested Annotated flattened)."""
    meta = []
    while typing.get_origin(tp) is typing.Annotated:
        args = typing.get_args(tp)
        tp, meta = args[0], list(args[1:]) + meta
    return tp, meta


def _constraints(meta) -> dict:
    """gt/ge/lt/le/min_length/... found in metadata (annotated_types objects or FieldInfo)."""
    out = {}
    for m in meta:
        inner = getattr(m, "metadata", None)
        if isinstance(inner, list):
            out.update(_constraints(inner))
        for attr in ("gt", "ge", "lt", "le", "min_length", "max_length"):
            v = getattr(m, attr, None)
            if v is not None and not callable(v):
                out[attr] = v
    return out


def _discriminator(meta):
    from pydantic import Discriminator

    for m in meta:
        if isinstance(m, Discriminator):
            return m
        d = getattr(m, "discriminator", None)
        if d is not None:
            return d
    return None


def _is_union(tp) -> bool:
    return typing.get_origin(tp) in (Union, types.UnionType)


def _is_model(tp) -> bool:
    from pydantic import BaseModel

    return isinstance(tp, type) and issubclass(tp, BaseModel)


def model_keys(model) -> list[str]:
    """The keys a model accepts in a file (aliases where the field has one)."""
    return [info.alias or name for name, info in model.model_fields.items()]


def field_name(model, key) -> str | None:
    """Field name for a file key (alias or name), or None."""
    for name, info in model.model_fields.items():
        if key == (info.alias or name):
            return name
    return None


def field_type(model, name: str):
    """Annotation of a model field (by name or alias) with its metadata re-attached (Annotated[...])."""
    name = field_name(model, name) or name
    info = model.model_fields[name]
    meta = list(info.metadata)
    if info.discriminator is not None:
        from pydantic import Discriminator

        d = info.discriminator
        meta.append(d if isinstance(d, Discriminator) else Discriminator(d))
    return typing.Annotated[(info.annotation, *meta)] if meta else info.annotation


def _member_for_tag(tp, tag):
    from pydantic import Tag

    for member in typing.get_args(tp):
        bare, meta = _split(member)
        if any(isinstance(m, Tag) and m.tag == tag for m in meta):
            return member
        if _is_model(bare) and "type" in bare.model_fields:
            lit = bare.model_fields["type"].annotation
            if typing.get_origin(lit) is Literal and tag in typing.get_args(lit):
                return member
    return None


def step(tp, part):
    """(next annotation, consumed as data?) after one loc `part`; tags of unions are not data."""
    bare, meta = _split(tp)
    if _is_union(bare):
        args = [a for a in typing.get_args(bare) if a is not type(None)]
        if _discriminator(meta) is not None or (len(args) > 1 and _member_for_tag(bare, part)):
            member = _member_for_tag(bare, part)
            if member is not None:
                return member, False
        if len(args) == 1:
            return step(args[0], part)
        return Any, True
    if _is_model(bare):
        if isinstance(part, str) and field_name(bare, part):
            return field_type(bare, part), True
        return Any, True
    origin = typing.get_origin(bare)
    args = typing.get_args(bare)
    if origin in (tuple, list):
        if origin is tuple and args and args[-1] is not Ellipsis:
            return (args[part] if isinstance(part, int) and part < len(args) else Any), True
        return (args[0] if args else Any), True
    if origin is dict:
        if part == "[key]":
            return (args[0] if args else Any), False
        return (args[1] if len(args) > 1 else Any), True
    return Any, True


def walk(tp, path) -> Any:
    """Annotation at a data path (list indices, mapping keys, model fields; no union tags)."""
    for part in path:
        tp = _enter(tp, part)
    return tp


def _enter(tp, part):
    bare, meta = _split(tp)
    if _is_union(bare):
        args = [a for a in typing.get_args(bare) if a is not type(None)]
        if len(args) == 1:
            return _enter(args[0], part)
        for a in args:  # first member that has this field
            nxt = _enter(a, part)
            if nxt is not None:
                return nxt
        return None
    if _is_model(bare):
        return field_type(bare, part) if isinstance(part, str) and field_name(bare, part) else None
    origin, args = typing.get_origin(bare), typing.get_args(bare)
    if origin in (tuple, list):
        if not isinstance(part, int):
            return None
        if origin is tuple and args and args[-1] is not Ellipsis:
            return args[part] if 0 <= part < len(args) else None
        return args[0] if args else Any
    if origin is dict:
        return args[1] if len(args) > 1 else Any
    if bare is Any:
        return Any
    return None


def _bound(value) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def describe(tp) -> str:
    """What a value of this annotation looks like, for '(expected ...)'."""
    bare, meta = _split(tp)
    c = _constraints(meta)
    disc = _discriminator(meta)
    if disc is not None and getattr(disc, "custom_error_message", None):
        return disc.custom_error_message.removeprefix("expected ")
    if _is_union(bare):
        args = [a for a in typing.get_args(bare) if a is not type(None)]
        if len(args) == 1:
            return describe(args[0]) + " or null"
        if all(_is_model(_split(a)[0]) for a in args):
            return "a mapping with a 'type'"
        return " or ".join(describe(a) for a in args)
    if bare is bool:
        return "true or false"
    if bare is int or bare is float:
        noun = "an integer" if bare is int else "a number"
        bounds = []
        for key, sym in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if key in c:
                bounds.append(f"{sym} {_bound(c[key])}")
        if "ge" in c and "le" in c:
            return f"{noun} in [{_bound(c['ge'])}, {_bound(c['le'])}]"
        return f"{noun} {' and '.join(bounds)}" if bounds else noun
    if bare is str:
        return "a non-empty string" if c.get("min_length") else "a string"
    if typing.get_origin(bare) is Literal:
        return "one of: " + ", ".join(f"'{v}'" for v in typing.get_args(bare))
    if _is_model(bare):
        return "a mapping"
    origin, args = typing.get_origin(bare), typing.get_args(bare)
    if origin in (tuple, list):
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(args) == 3 and all(_split(a)[0] is float for a in args):
                return "[x, y, z] (3 numbers)"
            return f"a list of {len(args)} values ({', '.join(describe(a) for a in args)})"
        item = describe(args[0]) if args and args[0] is not Any else "values"
        return f"a list of {item}" if not c.get("min_length") else f"a non-empty list of {item}"
    if origin is dict:
        return "a mapping"
    return "a value"


# ---- pydantic errors -> located problems ----------------------------------------------------

_TYPE_ERRORS = {"float_type", "float_parsing", "int_type", "int_parsing", "int_from_float",
                "bool_type", "bool_parsing", "string_type", "list_type", "tuple_type", "dict_type",
                "model_type", "model_attributes_type", "finite_number", "is_instance_of"}
_BOUNDS = {"greater_than": ("gt", ">"), "greater_than_equal": ("ge", ">="),
           "less_than": ("lt", "<"), "less_than_equal": ("le", "<=")}
_KIND = {"criteria": "criterion", "constraints": "constraint"}


def _walk_loc(root_type, data, loc, err_type):
    """(data path, annotation at it, parent annotation, data at it, present?) for a pydantic loc."""
    tp, parent, node, present, path = root_type, None, data, True, []
    parts = list(loc)
    for i, part in enumerate(parts):
        nxt, consumed = step(tp, part)
        if not consumed:
            tp = nxt
            continue
        parent, tp = tp, nxt
        path.append(part)
        if present and isinstance(node, dict) and part in node:
            node = node[part]
        elif present and isinstance(node, (list, tuple)) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        else:
            present = False
            node = None
    return tuple(path), tp, parent, node, present


def problem_from_error(err: dict, root_type, data, *, top_keys_extra=()) -> tuple[tuple, str]:
    """(data path, message) for one pydantic error dict."""
    etype, ctx = err["type"], err.get("ctx") or {}
    path, tp, parent, node, present = _walk_loc(root_type, data, err["loc"], etype)
    value = err.get("input")

    if err["loc"] and err["loc"][-1] == "[key]":  # a mapping key that is not a string
        path = path[:-1] if path and path[-1] == "[key]" else path
        key = path[-1] if path else value
        return path[:-1], f"got the key {render(key)} (expected a name: quote it to make it a string)"
    if etype == "motionopt":
        message = str(ctx.get("message", err["msg"]))
        if message.startswith("expected "):  # a union that matched no member
            message = f"got {render(value)} ({message})"
        return path + tuple(ctx.get("subpath", ())), message
    if etype == "extra_forbidden":
        bare = _optional(_split(parent)[0]) if parent is not None else None  # an optional section too
        allowed = model_keys(bare) if _is_model(bare) else []
        if not path[:-1]:
            allowed += list(top_keys_extra)
        return path, f"unknown key '{path[-1]}'" + suggest(path[-1], allowed)
    if etype == "missing":
        pbare = _optional(_split(parent)[0]) if parent is not None else None
        if isinstance(path[-1], int) and typing.get_origin(pbare) is tuple:
            items = len(_node_at(data, path[:-1]) or [])
            return path[:-1], f"got {items} item{'s' if items != 1 else ''} (expected {describe(pbare)})"
        return path, f"required field is missing (expected {describe(tp)})"
    if etype in ("union_tag_invalid", "union_tag_not_found"):
        kind = _KIND.get(path[0] if path else "", "item")
        bare = _split(tp)[0]
        tags = [t for m in typing.get_args(bare) for t in _tags_of(m)]
        if etype == "union_tag_not_found":
            return path + ("type",), f"missing 'type' (expected one of: {', '.join(tags)})"
        tag = ctx.get("tag", "")
        return path + ("type",), f"unknown {kind} type '{tag}'" + suggest(tag, tags)
    if etype == "literal_error":
        bare = _split(tp)[0]
        choices = list(typing.get_args(bare)) if typing.get_origin(bare) is Literal else []
        listing = ", ".join(f"'{c}'" for c in choices)
        hint = get_close_matches(str(value), [str(c) for c in choices], n=1) if isinstance(value, str) else []
        if hint:
            return path, f"unknown value {render(value)} (did you mean '{hint[0]}'?; expected one of: {listing})"
        return path, f"got {render(value)} (expected one of: {listing})"
    if etype in _BOUNDS:
        return path, f"got {render(value)} (expected {describe(tp)})"
    if etype in ("too_short", "too_long"):
        n = ctx.get("actual_length")
        if etype == "too_short" and n == 0:
            return path, f"empty list (expected {describe(tp)})"
        return path, f"got {n} items (expected {describe(tp)})"
    if etype == "string_too_short":
        return path, f"empty string (expected {describe(tp)})"
    if etype in _TYPE_ERRORS:
        return path, f"got {render(value)} (expected {describe(tp)})"
    return path, f"{err['msg']} (got {render(value)})"


def _optional(tp):
    """X for Optional[X] (Union[X, None]); else tp."""
    if _is_union(tp):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return _split(args[0])[0]
    return tp


def _tags_of(member) -> list[str]:
    from pydantic import Tag

    bare, meta = _split(member)
    tags = [m.tag for m in meta if isinstance(m, Tag)]
    if not tags and _is_model(bare) and "type" in bare.model_fields:
        lit = bare.model_fields["type"].annotation
        tags = [str(a) for a in typing.get_args(lit)]
    return tags


def _node_at(data, path):
    for part in path:
        if isinstance(data, dict) and part in data:
            data = data[part]
        elif isinstance(data, (list, tuple)) and isinstance(part, int) and 0 <= part < len(data):
            data = data[part]
        else:
            return None
    return data


def validation_problems(exc, root_type, data, where: SourceMap, *, prefix: tuple = (),
                        top_keys_extra=(), note: str = "") -> list[UserError]:
    """All errors of a pydantic ValidationError as located one-line UserErrors, in file order.

    Problems in the study file itself come before those in files it extends; a list's
    "too short after validation" is dropped when one of its items has its own error.
    """
    errors = exc.errors(include_url=False)
    raw_paths = [tuple(e["loc"]) for e in errors]
    found, seen = [], set()
    for n, err in enumerate(errors):
        if err["type"] in ("too_short", "too_long") and any(
                len(p) > len(raw_paths[n]) and p[:len(raw_paths[n])] == raw_paths[n] for p in raw_paths):
            continue
        path, message = problem_from_error(err, root_type, data, top_keys_extra=top_keys_extra)
        full = tuple(prefix) + tuple(path)
        if (full, message) in seen:
            continue
        seen.add((full, message))
        src_doc, _ = where.origin(full)
        found.append(((str(src_doc.source) != str(where.root.source), where.line(full), n),
                      located_error(where, full, message + note)))
    found.sort(key=lambda item: item[0])
    return [e for _, e in found]
