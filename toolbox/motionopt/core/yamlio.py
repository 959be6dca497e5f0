"""Safe YAML loading that remembers where every value came from, for errors that name file and line.

Only plain data is built (yaml.SafeLoader, and only the tags of plain mappings, lists and scalars:
no sets, dates, binary or custom tags), within the size limits of `motionopt.core.limits` (a regular file
of bounded size, bounded nesting and alias expansion), all checked before anything is constructed.
`Located.where(path)` turns a dotted field path into "file:line" so any stage can say exactly which
line is wrong.
"""

from __future__ import annotations

import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import UserError, dotted_path
from .limits import LIMITS


@dataclass
class Located:
    """Plain data loaded from a YAML file, plus the line of every mapping key and sequence item."""

    data: Any
    source: Path
    lines: dict[tuple, int] = field(default_factory=dict)

    def line(self, path: tuple) -> int | None:
        """Line of the deepest known prefix of `path` (1-based), or None."""
        path = tuple(path)
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get((), None)

    def where(self, path: tuple = ()) -> str:
        line = self.line(path)
        return f"{self.source}:{line}" if line else str(self.source)

    def error(self, path: tuple, message: str) -> UserError:
        """A UserError for the field at `path`, formatted `file:line: field: message`."""
        dotted = dotted_path(path)
        return UserError(message, source=self.where(path), field=dotted or None)


class Section(Mapping):
    """A read-only part of a loaded YAML file that still knows its lines: kept on a loaded value
    (e.g. RobotModel.controller) so that the code interpreting it later reports
    `file:line: field: message` without reading the file again. Mappings inside are Sections,
    lists tuples; plain attributes, so it pickles and copies."""

    def __init__(self, data: dict | None = None, source: Path | None = None, path: tuple = (),
                 lines: dict[tuple, int] | None = None):
        self._source, self._path = source, tuple(path)
        self._lines = {k: v for k, v in (lines or {}).items() if k[:len(self._path)] == self._path}
        self._data = {k: self._frozen(v, self._path + (k,)) for k, v in (data or {}).items()}

    def _frozen(self, value, path: tuple):
        if isinstance(value, dict):
            return Section(value, self._source, path, self._lines)
        if isinstance(value, list):
            return tuple(self._frozen(v, path + (i,)) for i, v in enumerate(value))
        return value

    def __getitem__(self, key):
        return self._data[key]

    def __iter__(self):
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"Section({dict(self._data)!r})"

    def error(self, sub: tuple, message: str) -> UserError:
        """A UserError for the field `sub` below this section, as `Located.error` words it."""
        path = self._path + tuple(sub)
        if self._source is None:
            return UserError(message, field=dotted_path(path) or None)
        return Located(data=None, source=self._source, lines=self._lines).error(path, message)


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses duplicate keys and nesting deeper than the yaml_depth limit.

    The depth is counted while composing (PyYAML's composer recurses once per level, so 20,000
    nested lists would end in a RecursionError instead of a message)."""

    max_depth = 64
    source = ""
    _depth = 0

    def compose_node(self, parent, index):
        self._depth += 1
        try:
            if self._depth > self.max_depth:
                line = self.peek_event().start_mark.line + 1
                raise UserError(f"nested more than {self.max_depth} levels deep "
                                f"({LIMITS['yaml_depth'].hint()})", source=f"{self.source}:{line}")
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _construct_mapping(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue  # merged keys (<<: *base) are overridden by the mapping's own keys
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key '{key}'", key_node.start_mark
            )
        seen[key] = True
    return loader.construct_mapping_plain(node, deep=deep)


_UniqueKeyLoader.construct_mapping_plain = yaml.SafeLoader.construct_mapping
_UniqueKeyLoader.add_constructor(
    yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG,
    lambda loader, node: _construct_mapping(loader, node, deep=True),
)

# Plain data only: the tags YAML gives untagged scalars, lists and mappings (and merge keys).
# Anything else (!!set, !!binary, !!omap, dates, custom tags) is refused: a set's order changes
# with PYTHONHASHSEED (and with it the point hash), a date is not JSON.
_PLAIN_TAGS = {f"tag:yaml.org,2002:{t}" for t in ("str", "int", "float", "bool", "null", "seq", "map",
                                                  "merge")}


def _short_tag(tag: str) -> str:
    return "!!" + tag[len("tag:yaml.org,2002:"):] if tag.startswith("tag:yaml.org,2002:") else tag


def _check_graph(root, source: Path) -> None:
    """Refuse what plain data cannot hold, before anything is constructed: non-plain tags, complex
    keys, recursive aliases, and more values (each alias expansion counted) or levels than the
    limits allow. One pass over distinct nodes: an alias bomb is measured, never expanded."""
    max_nodes, max_depth = LIMITS["yaml_nodes"].value(), LIMITS["yaml_depth"].value()
    size: dict[int, int] = {}
    depth: dict[int, int] = {}
    active: set[int] = set()
    stack = [(root, False)]

    def refuse(node, message):
        raise UserError(message, source=f"{source}:{node.start_mark.line + 1}")

    while stack:
        node, done = stack.pop()
        key = id(node)
        if done:
            active.discard(key)
            kids = _children(node)
            size[key] = 1 + sum(size[id(k)] for k in kids)
            depth[key] = 1 + max((depth[id(k)] for k in kids), default=0)
            if size[key] > max_nodes:
                refuse(node, f"more than {max_nodes} values once aliases are expanded "
                       f"({LIMITS['yaml_nodes'].hint()})")
            if depth[key] > max_depth:
                refuse(node, f"nested more than {max_depth} levels deep once aliases are expanded "
                       f"({LIMITS['yaml_depth'].hint()})")
            continue
        if key in size:
            continue
        if key in active:
            refuse(node, "an alias refers to a value that contains it (expected no recursive aliases)")
        if node.tag not in _PLAIN_TAGS:
            what = "a date or time" if node.tag.endswith(":timestamp") else f"tag '{_short_tag(node.tag)}'"
            refuse(node, f"{what} is not plain data (expected mappings, lists, strings, numbers, "
                   "true/false or null; quote a value to make it a string)")
        if isinstance(node, yaml.MappingNode):
            for key_node, _ in node.value:
                if not isinstance(key_node, yaml.ScalarNode):
                    refuse(key_node, "a list or mapping used as a mapping key (expected a name)")
        active.add(key)
        stack.append((node, True))
        stack.extend((kid, False) for kid in _children(node))


def _children(node) -> list:
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    return []


def _record_lines(node, path: tuple, lines: dict) -> None:
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            key = key_node.value
            lines[path + (key,)] = key_node.start_mark.line + 1
            _record_lines(value_node, path + (key,), lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[path + (i,)] = item.start_mark.line + 1
            _record_lines(item, path + (i,), lines)


def read_text_limited(path: Path, *, what: str = "file") -> str:
    """The text of a regular file of at most the yaml_bytes limit; UserError otherwise (a FIFO,
    /dev/zero or a huge file is refused before it is read)."""
    max_bytes = LIMITS["yaml_bytes"].value()
    try:
        info = path.stat()
    except FileNotFoundError:
        raise UserError(f"{what} not found", source=str(path)) from None
    except OSError as exc:
        raise UserError(f"cannot read {what}: {exc.strerror or exc}", source=str(path)) from None
    if stat.S_ISDIR(info.st_mode):
        raise UserError(f"{what} is a directory, expected a YAML file", source=str(path))
    if not stat.S_ISREG(info.st_mode):
        raise UserError(f"{what} is not a regular file (a device, pipe or socket), expected a YAML "
                        "file", source=str(path))
    if info.st_size > max_bytes:
        raise UserError(f"{what} is {info.st_size} bytes, more than the limit of {max_bytes} "
                        f"({LIMITS['yaml_bytes'].hint()})", source=str(path))
    try:
        with open(path, "rb") as fh:
            data = fh.read(max_bytes + 1)
    except OSError as exc:
        raise UserError(f"cannot read {what}: {exc.strerror or exc}", source=str(path)) from None
    if len(data) > max_bytes:  # grew since stat
        raise UserError(f"{what} is more than {max_bytes} bytes ({LIMITS['yaml_bytes'].hint()})",
                        source=str(path))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserError(f"cannot read {what}: not UTF-8 text (byte {exc.start})", source=str(path)) from None


def load_yaml(path: str | os.PathLike, *, what: str = "file") -> Located:
    """Load one YAML file as plain data with line numbers; UserError on anything malformed, on
    anything but plain data, and past the size limits (`motionopt.core.limits`)."""
    path = Path(path)
    text = read_text_limited(path, what=what)
    loader = None
    try:
        loader = _UniqueKeyLoader(text)  # the reader refuses control characters here
        loader.max_depth = LIMITS["yaml_depth"].value()
        loader.source = str(path)
        node = loader.get_single_node()
        if node is not None:
            _check_graph(node, path)
        data = loader.construct_document(node) if node is not None else None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = f":{mark.line + 1}" if mark is not None else ""
        problem = ", ".join(p for p in (exc.context, exc.problem) if p) or "malformed YAML"
        raise UserError(f"malformed YAML: {problem}", source=f"{path}{line}") from None
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        raise UserError(f"malformed YAML: character #x{exc.character:04x} is not allowed (a control "
                        "character; expected text)", source=f"{path}:{line}") from None
    except yaml.YAMLError as exc:
        raise UserError(f"malformed YAML: {exc}", source=str(path)) from None
    except (TypeError, ValueError) as exc:  # e.g. a mapping key the constructor cannot hash
        raise UserError(f"malformed YAML: {exc}", source=str(path)) from None
    finally:
        if loader is not None:
            loader.dispose()
    lines: dict[tuple, int] = {}
    if node is not None:
        _record_lines(node, (), lines)
    return Located(data=data, source=path, lines=lines)
