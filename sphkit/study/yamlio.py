"""Safe YAML reading with line numbers for every key path.

Study files are plain data. They are read with :class:`StudyLoader`, a
:class:`yaml.SafeLoader` whose implicit types follow the YAML 1.2 core schema:

* ``2e-3``, ``285.714e6`` and ``1.0e3`` are floats (YAML 1.1, PyYAML's default,
  reads them as strings);
* only ``true``/``false`` are booleans (``yes``, ``no``, ``on``, ``off`` stay strings);
* ``010`` is the integer ten, not an octal eight;
* dates stay strings.

No tag outside the core schema is accepted: ``!!python/object/apply:...`` is
reported as a problem before anything is constructed. Duplicate keys in a
mapping are problems too (PyYAML would silently keep the last one).

The document is composed once into nodes; the nodes give a :class:`SourceMap`
from key paths (``("scheme", "eos", "B")``, list indices as ints) to 1-based line
numbers, and are then constructed into plain Python data by the same loader.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from yaml.constructor import ConstructorError
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from sphkit.contract.errors import ConfigError, Problem

__all__ = [
    "SourceMap",
    "StudyDumper",
    "StudyLoader",
    "YamlDocument",
    "canonical",
    "dump_yaml",
    "load_yaml_document",
    "parse_yaml",
    "plain",
    "read_yaml",
]

_TAG = "tag:yaml.org,2002:"
_MERGE_TAG = _TAG + "merge"
#: Tags a study file may contain (explicitly or implicitly).
_ALLOWED_TAGS = frozenset(_TAG + t for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge"))
#: More nodes than this, as written or with the aliases expanded (a "billion laughs"), is refused.
_MAX_NODES = 50_000
#: Collections nested deeper than this are refused (a study needs a handful of levels).
_MAX_DEPTH = 64
#: A study file larger than this is refused before it is parsed.
MAX_STUDY_BYTES = 1 << 20

_INT = re.compile(r"^(?:[-+]?[0-9][0-9_]*|0o[0-7_]+|0x[0-9a-fA-F_]+)$")
_FLOAT = re.compile(
    r"""^(?:[-+]?[0-9][0-9_]*(?:\.[0-9_]*)?(?:[eE][-+]?[0-9]+)?
        |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
_NULL = re.compile(r"^(?:~|null|Null|NULL|)$")
_MERGE = re.compile(r"^<<$")


class StudyLoader(yaml.SafeLoader):
    """A :class:`yaml.SafeLoader` with the YAML 1.2 core schema's implicit types.

    It constructs nothing but mappings, lists, strings, numbers, booleans and
    null; it stays a SafeLoader (no Python object is ever built from a tag).
    It stops composing after :data:`_MAX_NODES` nodes, so an enormous list is
    refused in a fraction of a second.
    """

    composed = 0
    depth = 0

    def compose_node(self, parent: Node | None, index: object) -> Node | None:
        self.composed += 1
        if self.composed > _MAX_NODES:
            raise _TooManyNodes(self.peek_event().start_mark.line + 1, f"more than {_MAX_NODES:,} nodes (values, keys, list items)")
        if self.depth >= _MAX_DEPTH:
            raise _TooManyNodes(self.peek_event().start_mark.line + 1, f"collections nested more than {_MAX_DEPTH} deep")
        self.depth += 1
        try:
            return super().compose_node(parent, index)  # type: ignore[no-any-return]
        finally:
            self.depth -= 1

    yaml_implicit_resolvers: dict[str, list[tuple[str, re.Pattern[str]]]] = {}


def _construct_int(loader: StudyLoader, node: ScalarNode) -> int:
    text = str(loader.construct_scalar(node)).replace("_", "")
    sign = -1 if text.startswith("-") else 1
    digits = text.lstrip("+-")
    try:
        if digits.startswith("0x"):
            return sign * int(digits[2:], 16)
        if digits.startswith("0o"):
            return sign * int(digits[2:], 8)
        return sign * int(digits, 10)
    except ValueError:
        raise ConstructorError(None, None, f"invalid integer {text!r}", node.start_mark) from None


# A class attribute set above replaces SafeLoader's table, so PyYAML's YAML 1.1
# resolvers (yes/no booleans, sexagesimal numbers, timestamps, '=') are gone.
for _tag, _regexp, _first in (
    ("bool", _BOOL, "tTfF"),
    ("int", _INT, "-+0123456789"),
    ("float", _FLOAT, "-+0123456789."),
    ("null", _NULL, ["~", "n", "N", ""]),
    ("merge", _MERGE, "<"),
):
    StudyLoader.add_implicit_resolver(_TAG + _tag, _regexp, list(_first))
StudyLoader.add_constructor(_TAG + "int", _construct_int)


class StudyDumper(yaml.SafeDumper):
    """Writes YAML that both :class:`StudyLoader` and YAML 1.1 readers read back
    unchanged: a string that either would take for a number, boolean or null
    (``1e3``, ``yes``) is quoted."""


for _tag, _regexp, _first in (("int", _INT, "-+0123456789"), ("float", _FLOAT, "-+0123456789.")):
    StudyDumper.add_implicit_resolver(_TAG + _tag, _regexp, list(_first))


@dataclass
class SourceMap:
    """Where each key path of a document is written.

    ``line(path)`` gives the 1-based line of ``path``; for a path that is not in
    the document (a missing key, a default) it gives the line of the nearest
    enclosing key that is, e.g. the parent mapping of a missing key.
    """

    file: str | None = None
    lines: dict[tuple[str | int, ...], int] = field(default_factory=dict)

    def line(self, path: tuple[str | int, ...]) -> int | None:
        path = tuple(path)
        for end in range(len(path), -1, -1):
            found = self.lines.get(path[:end])
            if found is not None:
                return found
        return None

    def has(self, path: tuple[str | int, ...]) -> bool:
        return tuple(path) in self.lines


@dataclass
class YamlDocument:
    """A parsed YAML document: its data, where each key is, and non-fatal problems
    (duplicate keys; the data keeps the last value)."""

    data: Any
    source: SourceMap
    problems: list[Problem] = field(default_factory=list)

    @property
    def file(self) -> str | None:
        return self.source.file


def _syntax_problem(exc: yaml.MarkedYAMLError, file: str | None, text: str) -> Problem:
    mark = exc.problem_mark or exc.context_mark
    what = exc.problem or exc.context or "invalid YAML"
    message = f"YAML syntax error: {what}"
    line = None
    found = None
    if mark is not None:
        line = mark.line + 1
        message += f" (line {line}, column {mark.column + 1})"
        lines = text.splitlines()
        if 0 <= mark.line < len(lines) and lines[mark.line].strip():
            found = lines[mark.line].strip()
    if exc.context and exc.problem and exc.context_mark is not None and exc.context_mark is not mark:
        message += f"; {exc.context} at line {exc.context_mark.line + 1}"
    return Problem(message=message, file=file, line=line, found=found)


def _reader_problem(exc: yaml.YAMLError, file: str | None, text: str) -> Problem:
    """A problem for an error of PyYAML's reader (a character YAML does not allow), at its line."""
    position = getattr(exc, "position", None)
    character = getattr(exc, "character", None)
    if isinstance(position, int) and isinstance(character, int):
        line = text.count("\n", 0, position) + 1
        column = position - (text.rfind("\n", 0, position) + 1) + 1
        return Problem(
            message=f"YAML syntax error: the character U+{character:04X} is not allowed in YAML "
            f"(line {line}, column {column})",
            file=file,
            line=line,
            expected="printable text (UTF-8)",
            found=repr(chr(character)),
        )
    return Problem(message=f"invalid YAML: {exc}", file=file, line=1)


class _Mapper:
    """Walks the composed nodes: records lines, checks tags and duplicate keys."""

    def __init__(self, loader: StudyLoader, file: str | None) -> None:
        self.loader = loader
        self.file = file
        self.lines: dict[tuple[str | int, ...], int] = {}
        self.problems: list[Problem] = []
        self.fatal: list[Problem] = []
        self.count = 0
        self._active: set[int] = set()

    def problem(self, node: Node, path: tuple[str | int, ...], message: str, *, fatal: bool, found: str | None = None) -> None:
        p = Problem(message=message, path=path, file=self.file, line=node.start_mark.line + 1, found=found)
        (self.fatal if fatal else self.problems).append(p)

    def check_tag(self, node: Node, path: tuple[str | int, ...]) -> bool:
        if node.tag in _ALLOWED_TAGS:
            return True
        shown = node.tag.replace(_TAG, "!!")
        self.problem(
            node,
            path,
            f"the tag '{shown}' is not allowed: a study file holds plain data only "
            "(mappings, lists, strings, numbers, true/false, null)",
            fatal=True,
        )
        return False

    def walk(self, node: Node, path: tuple[str | int, ...]) -> None:
        self.count += 1
        if self.count > _MAX_NODES:
            self.problem(node, path, f"the document has more than {_MAX_NODES:,} nodes with its aliases expanded", fatal=True)
            raise _TooLarge
        if not self.check_tag(node, path):
            return
        if id(node) in self._active:
            self.problem(node, path, "a recursive alias: a node cannot contain itself", fatal=True)
            return
        self._active.add(id(node))
        try:
            if isinstance(node, MappingNode):
                self._walk_mapping(node, path, explicit={})
            elif isinstance(node, SequenceNode):
                for index, item in enumerate(node.value):
                    self.lines.setdefault(path + (index,), item.start_mark.line + 1)
                    self.walk(item, path + (index,))
        finally:
            self._active.discard(id(node))

    def _walk_mapping(self, node: MappingNode, path: tuple[str | int, ...], explicit: dict[Any, int]) -> None:
        merged: list[Node] = []
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG:
                merged.append(value_node)
                continue
            if not isinstance(key_node, ScalarNode):
                self.problem(key_node, path, "a mapping key must be a plain string", fatal=True)
                continue
            if not self.check_tag(key_node, path):
                continue
            key = self.loader.construct_object(key_node)
            line = key_node.start_mark.line + 1
            if key in explicit:
                self.problem(
                    key_node,
                    path + (key,),
                    f"duplicate key '{key}' (first written at line {explicit[key]}); "
                    "the last value would silently win, so remove one",
                    fatal=False,
                )
            else:
                explicit[key] = line
            self.lines[path + (key,)] = line
            self.walk(value_node, path + (key,))
        # '<<: *defaults' supplies keys not written explicitly; they are found at
        # the anchor's lines.
        for source in merged:
            sources = source.value if isinstance(source, SequenceNode) else [source]
            for src in sources:
                if isinstance(src, MappingNode) and self.check_tag(src, path):
                    self._walk_merged(src, path, explicit)

    def _walk_merged(self, node: MappingNode, path: tuple[str | int, ...], explicit: dict[Any, int]) -> None:
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE_TAG or not isinstance(key_node, ScalarNode) or not self.check_tag(key_node, path):
                continue
            key = self.loader.construct_object(key_node)
            if key in explicit or path + (key,) in self.lines:
                continue
            self.lines[path + (key,)] = key_node.start_mark.line + 1
            self.walk(value_node, path + (key,))


class _TooLarge(Exception):
    pass


class _TooManyNodes(Exception):
    def __init__(self, line: int, what: str) -> None:
        super().__init__(line, what)
        self.line = line
        self.what = what


def parse_yaml(text: str, file: str | None = None) -> YamlDocument:
    """Parse one YAML document from ``text``.

    Raises
    ------
    ConfigError
        On a syntax error, a disallowed tag, a recursive alias or an oversized
        document. Duplicate keys do not raise: they are returned in
        :attr:`YamlDocument.problems` so a caller can report them with others.
    """
    if len(text) > MAX_STUDY_BYTES:
        raise ConfigError([_size_problem(file, f"{len(text):,} characters")])
    try:
        loader = StudyLoader(text)  # the reader checks the characters at once
    except yaml.YAMLError as exc:
        raise ConfigError([_reader_problem(exc, file, text)]) from None
    try:
        try:
            node = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            raise ConfigError([_syntax_problem(exc, file, text)]) from None
        except yaml.YAMLError as exc:  # e.g. a reader error on control characters
            raise ConfigError([_reader_problem(exc, file, text)]) from None
        except _TooManyNodes as exc:
            message = f"the document has {exc.what}; a study is far smaller"
            raise ConfigError([Problem(message=message, file=file, line=exc.line)]) from None
        source = SourceMap(file=file)
        if node is None:
            return YamlDocument(data=None, source=source)
        mapper = _Mapper(loader, file)
        source.lines[()] = node.start_mark.line + 1
        try:
            mapper.walk(node, ())
        except _TooLarge:
            pass
        if mapper.fatal:
            raise ConfigError(mapper.fatal + mapper.problems)
        source.lines.update(mapper.lines)
        try:
            data = loader.construct_document(node)
        except yaml.MarkedYAMLError as exc:
            raise ConfigError(mapper.problems + [_syntax_problem(exc, file, text)]) from None
        return YamlDocument(data=data, source=source, problems=mapper.problems)
    finally:
        loader.dispose()


def _size_problem(file: str | None, found: str) -> Problem:
    return Problem(
        message=f"the file is larger than {MAX_STUDY_BYTES >> 20} MiB, too large for a study",
        file=file,
        expected=f"a study file of at most {MAX_STUDY_BYTES:,} bytes",
        found=found,
    )


def _read_text(path: Path) -> str:
    try:
        if path.exists() and not path.is_file() and not path.is_dir():
            raise ConfigError([Problem(message="cannot read the file: it is a device or a pipe, not a file", file=str(path))])
        with open(path, "rb") as fh:
            raw = fh.read(MAX_STUDY_BYTES + 1)
        if len(raw) > MAX_STUDY_BYTES:
            raise ConfigError([_size_problem(str(path), f"{path.stat().st_size:,} bytes")])
    except FileNotFoundError:
        reason = "no such file"
    except IsADirectoryError:
        reason = "it is a directory, not a file"
    except PermissionError:
        reason = "permission denied"
    except OSError as exc:
        reason = exc.strerror or str(exc)
    else:
        try:
            return raw.decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            reason = f"not UTF-8 text (byte {exc.start})"
    raise ConfigError([Problem(message=f"cannot read the file: {reason}", file=str(path))])


def load_yaml_document(path: str | Path) -> YamlDocument:
    """Read and parse a YAML file (see :func:`parse_yaml`)."""
    path = Path(path)
    return parse_yaml(_read_text(path), file=str(path))


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file strictly: any problem, duplicate keys included, raises
    :class:`ConfigError`. Returns the plain data."""
    doc = load_yaml_document(path)
    if doc.problems:
        raise ConfigError(doc.problems)
    return doc.data


def dump_yaml(data: Any) -> str:
    """Plain data as block-style YAML that :func:`parse_yaml` reads back unchanged."""
    return yaml.dump(
        data, Dumper=StudyDumper, sort_keys=False, default_flow_style=False, allow_unicode=True, width=100
    )


def canonical(value: Any) -> str:
    """Plain data as compact JSON with sorted keys: equal data, equal text (for identities and hashes)."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), default=str)


def plain(value: Any) -> Any:
    """Mappings and tuples as dicts and lists, so the value is YAML-able."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value
