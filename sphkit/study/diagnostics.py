"""Turning validation failures into plain-word problems with YAML key paths.

Pydantic reports errors by its own locations (which can include union branch
names) and in its own words. :func:`issues_from_validation` maps each error to
the key path as written in the YAML document and to a sentence a user can act
on: "unknown key 'alpah'; did you mean 'alpha'?", "expected a number > 0, found
-1.3", "missing required key 'kernel'".

Validators inside sphkit's own models raise :func:`custom_error`, which carries
the message, the key path below the model (``at``) and what would be valid.
"""

from __future__ import annotations

import difflib
import math
import re
import types
import typing
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ValidationError
from pydantic_core import PydanticCustomError

from sphkit.contract.errors import Problem, printable

KeyPath = tuple[str | int, ...]

#: The pydantic error type of the errors raised by :func:`custom_error`.
CUSTOM_ERROR_TYPE = "sphkit"


@dataclass(frozen=True)
class Issue:
    """A problem before it is placed in a file: a key path and the words.

    ``kind`` lets the resolver tell apart an unknown key (``"unknown_key"``), an
    unknown component (``"unknown_component"``), a missing key (``"missing"``)
    and a wrong value (``"value"``).
    """

    path: KeyPath
    message: str
    expected: str | None = None
    found: str | None = None
    kind: str = "value"

    def moved(self, path: KeyPath) -> Issue:
        return Issue(path, self.message, self.expected, self.found, self.kind)

    def under(self, prefix: KeyPath) -> Issue:
        return self.moved(tuple(prefix) + self.path)

    @property
    def key(self) -> tuple[KeyPath, str]:
        return (self.path, self.message)

    def problem(self, file: str | None, line: int | None) -> Problem:
        return Problem(
            message=self.message,
            path=self.path,
            file=file,
            line=line,
            expected=self.expected,
            found=self.found,
        )


def custom_error(
    message: str,
    *,
    at: KeyPath = (),
    expected: str | None = None,
    found: str | None = None,
    kind: str = "value",
) -> PydanticCustomError:
    """An error for a pydantic validator to raise, with its own words and path.

    ``at`` is the key path below the model or field being validated, e.g.
    ``("dt",)`` from a model validator of the time-step settings.
    """
    ctx = {"message": message, "at": tuple(at), "expected": expected, "found": found, "kind": kind}
    return PydanticCustomError(CUSTOM_ERROR_TYPE, "{message}", ctx)


# -- words ---------------------------------------------------------------------


def did_you_mean(word: str, choices: Sequence[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest choice, or ``""``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in choices], n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""


def one_of(choices: Sequence[str]) -> str:
    return "one of: " + ", ".join(str(c) for c in choices) if choices else "nothing (no keys are allowed here)"


def show(value: Any, limit: int = 60) -> str:
    """A value as a user would write it in YAML, shortened if long."""
    text = _show(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _show(value: Any) -> str:
    if isinstance(value, BaseModel):
        value = value.model_dump(mode="json")
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        if not value.isprintable():  # a double-quoted YAML string, its control characters escaped
            return '"' + printable(value, quoted=True) + '"'
        return "''" if value == "" else "'" + value.replace("'", "''") + "'"
    if isinstance(value, Mapping):
        return "{" + ", ".join(f"{k}: {_show(v)}" for k, v in value.items()) + "}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    return repr(value)


def _number(value: Any) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return str(value)


_COMPARISONS = {
    "greater_than": ("gt", ">"),
    "greater_than_equal": ("ge", ">="),
    "less_than": ("lt", "<"),
    "less_than_equal": ("le", "<="),
}
#: Errors of a value that should have been a number.
_NUMBER_TYPES = frozenset({"int_type", "int_parsing", "int_from_float", "float_type", "float_parsing", "finite_number"})
_TYPE_WORDS = {
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "float_type": "a number",
    "float_parsing": "a number",
    "finite_number": "a finite number",
    "string_type": "a string",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
    "list_type": "a list",
    "tuple_type": "a list",
    "set_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "model_attributes_type": "a mapping",
    "dataclass_type": "a mapping",
    "none_required": "null",
}


def describe(error: Mapping[str, Any], path: KeyPath, model: type[BaseModel] | None) -> Issue:
    """The :class:`Issue` for one pydantic error at YAML key path ``path``.

    ``model`` is the model validated at the root of ``path`` (so that an unknown
    key can list the allowed ones).
    """
    kind = error["type"]
    ctx = error.get("ctx") or {}
    value = error.get("input")
    if kind == CUSTOM_ERROR_TYPE:
        return Issue(
            path + tuple(ctx.get("at") or ()),
            str(ctx["message"]),
            ctx.get("expected"),
            ctx.get("found"),
            ctx.get("kind") or "value",
        )
    if kind == "missing":
        return Issue(path, f"missing required key '{path[-1]}'" if path else "missing value", kind="missing")
    if kind == "extra_forbidden":
        key = path[-1] if path else "?"
        allowed = allowed_keys(model, path[:-1]) if model is not None else None
        message = f"unknown key '{key}'"
        if allowed is not None:
            message += did_you_mean(str(key), allowed)
        return Issue(path, message, one_of(allowed) if allowed is not None else None, kind="unknown_key")
    if isinstance(value, bool) and (kind in _COMPARISONS or kind in _NUMBER_TYPES):
        limit = f" {_COMPARISONS[kind][1]} {_number(ctx.get(_COMPARISONS[kind][0]))}" if kind in _COMPARISONS else ""
        return Issue(path, f"expected a number{limit}, found the boolean {show(value)}: true and false are not numbers")
    if kind in _COMPARISONS:
        short, op = _COMPARISONS[kind]
        return Issue(path, f"expected a number {op} {_number(ctx.get(short))}, found {show(value)}")
    if kind in _TYPE_WORDS:
        return Issue(path, f"expected {_TYPE_WORDS[kind]}, found {show(value)}")
    if kind in ("literal_error", "enum"):
        expected = str(ctx.get("expected", ""))
        choices = re.findall(r"'([^']*)'", expected)
        hint = did_you_mean(str(value), choices) if isinstance(value, str) else ""
        return Issue(path, f"expected {expected}, found {show(value)}{hint}")
    if kind in ("too_short", "too_long"):
        bound = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        words = "at least" if kind == "too_short" else "at most"
        noun = "item" if bound == 1 else "items"
        actual = ctx.get("actual_length")
        found = "none" if actual == 0 else str(actual)
        return Issue(path, f"expected {words} {bound} {noun}, found {found}")
    if kind == "string_pattern_mismatch":
        return Issue(path, f"expected a string matching {ctx.get('pattern')}, found {show(value)}")
    message = str(error.get("msg", "invalid value"))
    for prefix in ("Value error, ", "Assertion failed, "):
        message = message.removeprefix(prefix)
    message = message[:1].lower() + message[1:]
    if isinstance(value, (Mapping, list, tuple)):
        return Issue(path, message)  # a check of a whole mapping: the message says what is wrong
    return Issue(path, f"{message}, found {show(value)}")


def issues_from_validation(
    exc: ValidationError,
    data: Any,
    *,
    model: type[BaseModel] | None = None,
    prefix: KeyPath = (),
) -> list[Issue]:
    """Every error of ``exc`` as an :class:`Issue` at its YAML key path.

    ``data`` is the input that was validated (to map pydantic locations to key
    paths); ``prefix`` is where that input sits in the document.
    """
    out = []
    for error in exc.errors(include_url=False):
        path = yaml_path(tuple(error["loc"]), data, missing=error["type"] == "missing")
        out.append(describe(error, path, model).under(prefix))
    return out


def yaml_path(loc: tuple[Any, ...], data: Any, *, missing: bool = False) -> KeyPath:
    """Keep the parts of a pydantic location that index into ``data``.

    Union branch names and other internal parts are dropped; the last part of a
    missing key's location is kept (it names the missing key).
    """
    out: list[str | int] = []
    current = data
    for index, part in enumerate(loc):
        if isinstance(current, Mapping) and part in current:
            out.append(part)
            current = current[part]
        elif isinstance(current, list) and isinstance(part, int) and 0 <= part < len(current):
            out.append(part)
            current = current[part]
        elif index == len(loc) - 1 and missing and isinstance(part, str):
            out.append(part)
    return tuple(out)


# -- reading the models ----------------------------------------------------------


def _unwrap(tp: Any) -> Any:
    while True:
        origin = typing.get_origin(tp)
        if origin is typing.Annotated:
            tp = typing.get_args(tp)[0]
        elif origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(tp) if a is not type(None)]
            models = [a for a in args if isinstance(a, type) and issubclass(a, BaseModel)]
            if len(args) == 1:
                tp = args[0]
            elif len(models) == 1:
                tp = models[0]
            else:
                return tp
        else:
            return tp


def model_at(model: type[BaseModel] | None, path: KeyPath) -> type[BaseModel] | None:
    """The pydantic model that validates the mapping at ``path`` below ``model``."""
    tp: Any = model
    for part in path:
        tp = _unwrap(tp)
        origin = typing.get_origin(tp)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            info = tp.model_fields.get(str(part))
            if info is None:
                return None
            tp = info.annotation
        elif origin in (list, tuple, Sequence) and isinstance(part, int):
            args = typing.get_args(tp)
            tp = args[0] if args else Any
        elif origin in (dict, Mapping):
            args = typing.get_args(tp)
            tp = args[1] if len(args) == 2 else Any
        else:
            return None
    tp = _unwrap(tp)
    return tp if isinstance(tp, type) and issubclass(tp, BaseModel) else None


def allowed_keys(model: type[BaseModel] | None, path: KeyPath) -> list[str] | None:
    """The keys allowed in the mapping at ``path`` below ``model``, if known."""
    found = model_at(model, path)
    return list(found.model_fields) if found is not None else None


def unique_issues(issues: Iterable[Issue]) -> list[Issue]:
    """``issues`` without repeats (same key path and message), in order."""
    seen: set[tuple[KeyPath, str]] = set()
    out = []
    for issue in issues:
        if issue.key not in seen:
            seen.add(issue.key)
            out.append(issue)
    return out
