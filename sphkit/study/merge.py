"""Merging a variant's partial scheme onto the base scheme, and telling where a merged value was written."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from sphkit.study.diagnostics import KeyPath
from sphkit.study.model import SchemeConfig, component_slots

__all__ = ["merge_scheme", "origin"]


def merge_scheme(base: Mapping[str, Any], override: Mapping[str, Any]) -> dict[str, Any]:
    """Merge a variant's partial scheme onto the base scheme (both in YAML form).

    * mappings merge key by key;
    * a component spec whose ``name`` differs from the base's replaces the whole
      spec (parameters of a different component are not inherited); with the
      same name (or no name) its parameters merge onto the base's;
    * lists and every other value replace.

    The merged mappings are new; values neither side changes are shared with the
    inputs (nothing that reads a scheme changes it), so a merge costs the size of
    the override, once per variant and sweep combination.
    """
    spec_slots = {name for name, _, is_list in component_slots(SchemeConfig) if not is_list}
    out = dict(base)
    for key, value in override.items():
        if key in out:
            out[key] = _merge(out[key], value, spec=key in spec_slots)
        else:
            out[key] = value
    return out


def _merge(base: Any, over: Any, *, spec: bool) -> Any:
    if spec and isinstance(base, str) and isinstance(over, Mapping):
        base = {"name": base}
    if spec and isinstance(over, str) and isinstance(base, Mapping) and base.get("name") == over:
        return base
    if isinstance(base, Mapping) and isinstance(over, Mapping):
        if "name" in base and "name" in over and base["name"] != over["name"]:
            return dict(over)
        out = dict(base)
        for key, value in over.items():
            out[key] = _merge(out[key], value, spec=False) if key in out else value
        return out
    return over


def origin(path: KeyPath, variant: str, base: Mapping[str, Any], override: Mapping[str, Any]) -> KeyPath:
    """Where a problem of a merged variant scheme is written: in the variant when
    the variant wrote (at least as much of) the path, else in the base."""
    in_variant = _depth(override, path)
    in_base = _depth(base, path)
    if in_variant >= 1 and in_variant >= in_base:
        return ("variants", variant) + path
    return ("scheme",) + path


def _depth(data: Any, path: KeyPath) -> int:
    """How many leading parts of ``path`` exist in ``data``."""
    depth = 0
    for part in path:
        if isinstance(data, str) and part == "name":
            return depth + 1  # a bare-name spec writes its name
        if isinstance(data, Mapping) and part in data:
            data = data[part]
        elif isinstance(data, list) and isinstance(part, int) and 0 <= part < len(data):
            data = data[part]
        else:
            break
        depth += 1
    return depth

