"""Sweeps: every combination of the sweep values applied to the document and resolved like the
base; a problem a combination introduces is placed at the sweep entry's value."""

from __future__ import annotations

import copy
import itertools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel

from sphkit.contract.errors import format_path
from sphkit.contract.registry import Registry
from sphkit.study.cases import case_config, signature
from sphkit.study.diagnostics import Issue, KeyPath, did_you_mean, show, unique_issues
from sphkit.study.model import ComponentSpec, SchemeConfig, SweepConfig, unknown_variant_message
from sphkit.study.specs import SpecChecks, slot_default
from sphkit.study.variants import Resolved, resolve_document
from sphkit.study.yamlio import canonical

__all__ = ["SWEEP_ROOTS", "SweepEntry", "apply_sweep", "effective_keys", "expand_sweep", "related"]

#: The parts of a study a sweep key may start with.
SWEEP_ROOTS = ("scene", "scheme", "run", "variants")


@dataclass(frozen=True)
class SweepEntry:
    """One value of one sweep key."""

    group: str
    key: str
    index: int
    value: Any

    @property
    def path(self) -> KeyPath:
        return ("sweep", self.group, self.key, self.index)


def _sweep_parts(key: str) -> KeyPath:
    return tuple(int(p) if p.isdigit() else p for p in key.split("."))


def _check_sweep_keys(raw: Mapping[str, Any], sweep: SweepConfig) -> list[Issue]:
    issues = []
    variants_raw = raw.get("variants", {"base": {}})
    variant_names = list(variants_raw) if isinstance(variants_raw, Mapping) else []
    for group, table in (("product", sweep.product), ("zip", sweep.zip)):
        for key, values in table.items():
            parts = key.split(".")
            where = ("sweep", group, key)
            if parts[0] not in SWEEP_ROOTS:
                issues.append(
                    Issue(
                        where,
                        f"unknown sweep path '{key}': a sweep key starts with scene., scheme., run. "
                        f"or variants.<name>.{did_you_mean(parts[0], SWEEP_ROOTS)}",
                        "a path such as scene.layout.n, scheme.h_factor, run.t_end or variants.<name>.h_factor",
                        kind="unknown_key",
                    )
                )
            elif parts[0] == "variants":
                if len(parts) < 2 or parts[1] not in variant_names:
                    message, expected = unknown_variant_message(parts[1] if len(parts) > 1 else "", variant_names)
                    issues.append(Issue(where, f"unknown sweep path '{key}': {message}", expected, kind="unknown_key"))
            seen: dict[str, int] = {}
            for index, value in enumerate(values):
                canon = canonical(value)
                if canon in seen and group == "product":
                    issues.append(
                        Issue(where + (index,), f"the value {show(value)} is listed twice (also at position {seen[canon]})")
                    )
                seen.setdefault(canon, index)
    if sweep.zip:
        first = next(iter(sweep.zip))
        rows: dict[str, int] = {}
        for index, row in enumerate(zip(*sweep.zip.values(), strict=False)):
            canon = canonical(row)
            if canon in rows:
                issues.append(
                    Issue(
                        ("sweep", "zip", first, index),
                        f"the zipped values at positions {rows[canon]} and {index} are the same",
                    )
                )
            rows.setdefault(canon, index)
    return issues


def _combinations(sweep: SweepConfig) -> list[tuple[SweepEntry, ...]]:
    product = [
        [SweepEntry("product", key, i, v) for i, v in enumerate(values)] for key, values in sweep.product.items()
    ]
    zipped: list[tuple[SweepEntry, ...]] = [()]
    if sweep.zip:
        length = len(next(iter(sweep.zip.values())))
        zipped = [tuple(SweepEntry("zip", key, i, values[i]) for key, values in sweep.zip.items()) for i in range(length)]
    return [tuple(p) + z for p in itertools.product(*product) for z in zipped]


class _BadPath(Exception):
    pass


def apply_sweep(raw: Mapping[str, Any], entries: Iterable[SweepEntry]) -> dict[str, Any]:
    """The document with the sweep values set at their paths, and without its sweep.

    Copy on write: the mappings and lists along each swept path are copied, the rest is
    shared with ``raw`` (nothing that reads a document changes it), so a combination costs
    the length of its paths, not the size of the document (which holds the sweep itself).
    """
    out = {key: value for key, value in raw.items() if key != "sweep"}  # validated once, by itself
    for entry in entries:
        _set(out, entry.key, entry.value)
    return out


def _set(doc: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    if parts[0] == "variants" and "variants" not in doc:
        doc["variants"] = {"base": {}}
    current: Any = doc
    for depth, part in enumerate(parts):
        at: str | int
        if isinstance(current, list):
            if not part.isdigit() or int(part) >= len(current):
                raise _BadPath(f"'{'.'.join(parts[:depth])}' has no item {part}")
            at = int(part)
        elif isinstance(current, dict):
            at = part
        else:
            raise _BadPath(f"'{'.'.join(parts[:depth])}' is a value, not a mapping")
        if depth == len(parts) - 1:
            current[at] = copy.deepcopy(value)
            return
        nxt = current[at] if isinstance(current, list) else current.get(at)
        if nxt is None and depth == 1 and parts[0] == "scheme":
            nxt = _default_yaml(SchemeConfig, part)  # e.g. the default viscosity
        if nxt is None:
            nxt = {}
        elif isinstance(nxt, str):
            nxt = {"name": nxt}  # a bare-name component spec gains parameters
        elif isinstance(nxt, Mapping):
            nxt = dict(nxt)  # copied before it is written: the rest of the document is shared
        elif isinstance(nxt, list):
            nxt = list(nxt)
        current[at] = nxt
        current = nxt


def _default_yaml(model: type[BaseModel], name: str) -> Any:
    default = slot_default(model, name)
    return default.to_yaml() if isinstance(default, ComponentSpec) else None  # a new value each time


def related(a: KeyPath, b: KeyPath) -> bool:
    n = min(len(a), len(b))
    return [str(p) for p in a[:n]] == [str(p) for p in b[:n]]


def _attribute(issue: Issue, combo: tuple[SweepEntry, ...]) -> Issue:
    """Place a problem that a sweep combination introduced at the sweep entry."""
    for entry in combo:
        swept = _sweep_parts(entry.key)
        if related(swept, issue.path):
            if issue.kind == "unknown_key" and len(issue.path) <= len(swept):
                return Issue(
                    ("sweep", entry.group, entry.key),
                    f"unknown sweep path '{entry.key}': {issue.message}",
                    issue.expected,
                    kind="unknown_key",
                )
            inner = issue.message
            if [str(p) for p in issue.path] != [str(p) for p in swept]:
                inner = f"{format_path(issue.path)}: {inner}"
            return Issue(
                entry.path,
                f"value {show(entry.value)} of sweep '{entry.key}' is invalid: {inner}",
                issue.expected,
                issue.found,
            )
    if len(combo) == 1:
        (entry,) = combo
        return Issue(
            entry.path,
            f"value {show(entry.value)} of sweep '{entry.key}' is invalid: {format_path(issue.path)}: {issue.message}",
            issue.expected,
            issue.found,
        )
    values = ", ".join(f"{e.key} = {show(e.value)}" for e in combo)
    return Issue(
        ("sweep",),
        f"the sweep case {values} is invalid: {format_path(issue.path)}: {issue.message}",
        issue.expected,
        issue.found,
    )


def expand_sweep(
    raw: Mapping[str, Any],
    sweep: SweepConfig,
    base_keys: set[tuple[KeyPath, str]],
    registry: Registry | SpecChecks,
) -> tuple[list[tuple[tuple[SweepEntry, ...], Resolved]], list[Issue]]:
    """Resolve every sweep combination; the issues they introduce, placed at the sweep."""
    checks = SpecChecks.of(registry)
    issues = _check_sweep_keys(raw, sweep)
    bad_keys = {i.path[2] for i in issues if i.kind == "unknown_key"}
    combos = _combinations(sweep)
    for entry in combos[0] if combos else ():
        if entry.key in bad_keys:
            continue
        try:
            apply_sweep(raw, [entry])
        except _BadPath as exc:
            bad_keys.add(entry.key)
            issues.append(
                Issue(("sweep", entry.group, entry.key), f"unknown sweep path '{entry.key}': {exc}", kind="unknown_key")
            )
    resolved: list[tuple[tuple[SweepEntry, ...], Resolved]] = []
    for combo in combos:
        if any(e.key in bad_keys for e in combo):
            continue
        try:
            doc = apply_sweep(raw, combo)
        except _BadPath as exc:  # one sweep key turned another's parent into a value
            values = ", ".join(f"{e.key} = {show(e.value)}" for e in combo)
            issues.append(Issue(("sweep",), f"the sweep case {values} cannot be applied: {exc}"))
            continue
        result, found = resolve_document(doc, checks)
        for issue in found:
            if issue.key in base_keys:
                continue
            placed = _attribute(issue, combo)
            if placed.kind == "unknown_key":
                bad_keys.add(str(placed.path[2]))
            issues.append(placed)
        if result is not None:
            resolved.append((combo, result))
    return resolved, unique_issues(issues)


def effective_keys(
    raw: Mapping[str, Any], sweep: SweepConfig, base: Resolved, registry: Registry | SpecChecks
) -> dict[str, set[str]]:
    """For each variant, the sweep keys that change its configuration.

    A key changes a variant if one of its values, applied alone to the base,
    changes that variant's configuration. It does not when it sits under another
    variant, or sets a parameter of a component the variant replaces; such a key
    is left out of the variant's case ids, and the repeated cases are dropped.
    """
    checks = SpecChecks.of(registry)
    name = base.doc.study
    variants = list(base.variants)
    reference = {v: signature(case_config(name, v, base)) for v in variants}
    effective: dict[str, set[str]] = {v: set() for v in variants}
    for group, table in (("product", sweep.product), ("zip", sweep.zip)):
        for key, values in table.items():
            for index, value in enumerate(values):
                result, _ = resolve_document(apply_sweep(raw, [SweepEntry(group, key, index, value)]), checks)
                for v in variants:
                    if result is None or signature(case_config(name, v, result)) != reference[v]:
                        effective[v].add(key)
    return effective
