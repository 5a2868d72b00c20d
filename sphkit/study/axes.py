"""What each swept key of a case is: a seed, or an axis with a unit.

A study's sweep changes keys of the scene, the scheme and the run. The report and the
Datasets need to know, per swept value, whether it is a *seed* (the cases that differ
only in it are repetitions of one experiment) or an *axis* (a coordinate: each value is
its own experiment), and in what unit it is given. Both come from the parameter model
that validates the key: a field made with :func:`sphkit.contract.components.seed_field`
is a seed, and a trailing ``[unit]`` in a field's description is its unit.

:func:`sweep_axes` gives this for every leaf of a case's sweep (a swept mapping such as
``scene.layout: {kind: random, n: 1308, seed: 3}`` has the leaves ``scene.layout.kind``,
``scene.layout.n`` and ``scene.layout.seed``); the runner stores it in the case's
``status.json`` so that results are read without the registry.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel

from sphkit.contract.components import is_seed_field
from sphkit.contract.registry import Registry
from sphkit.study.model import ComponentSpec, component_slots

if TYPE_CHECKING:
    from sphkit.study.cases import Case

__all__ = ["sweep_axes", "sweep_leaves", "unit_of"]

_UNIT = re.compile(r"\[([^\[\]]+)\]\s*$")


def unit_of(description: str | None) -> str | None:
    """The unit a description ends with in brackets (``"lattice spacing [m]"`` -> ``"m"``)."""
    found = _UNIT.search(description or "")
    return found.group(1).strip() if found else None


def sweep_leaves(sweep: Mapping[str, Any]) -> dict[str, Any]:
    """The swept values by dotted path, a swept mapping split into its keys."""
    out: dict[str, Any] = {}

    def walk(path: str, value: Any) -> None:
        if isinstance(value, Mapping) and value:
            for k, v in value.items():
                walk(f"{path}.{k}", v)
        else:
            out[path] = value

    for key, value in sweep.items():
        walk(str(key), value)
    return out


def sweep_axes(case: Case, registry: Registry) -> dict[str, dict[str, Any]]:
    """Per leaf of ``case.sweep``: ``{"seed": bool, "unit": str | None, "description": str}``.

    The field is looked up in the validated parameters of the case (so the branch of a
    union, e.g. a random or a lattice layout, is the one the case uses). A key whose field
    cannot be found (a component's ``name``, a whole list) is an axis without a unit.
    """
    roots: dict[str, tuple[Any, str | None]] = {"scene": (case.scene, "scene"), "scheme": (case.scheme, None), "run": (case.run, None)}
    out: dict[str, dict[str, Any]] = {}
    for path in sweep_leaves(case.sweep):
        head, *rest = path.split(".")
        root = roots.get(head)
        info = _field_at(registry, *root, rest) if root is not None else None
        description = str(getattr(info, "description", None) or "")
        if info is None and rest and rest[-1] == "name":
            description = "the component's name"
        out[path] = {"seed": is_seed_field(info), "unit": unit_of(description), "description": description}
    return out


def _field_at(registry: Registry, obj: Any, category: str | None, parts: list[str]) -> Any:
    """The pydantic ``FieldInfo`` at ``parts`` below ``obj`` (a component spec of
    ``category``, or a model instance), or ``None``."""
    info = None
    for part in parts:
        if isinstance(obj, ComponentSpec):
            if category is None or part == "name":
                return None
            try:
                obj = registry.get(category, obj.name).Params.model_validate(dict(obj.params))
            except Exception:  # noqa: BLE001 - an unknown component or bad params: no field info
                return None
        if not isinstance(obj, BaseModel):
            return None
        model = type(obj)
        info = model.model_fields.get(part)
        if info is None:
            return None
        category = next((cat for name, cat, _ in component_slots(model) if name == part), None)
        obj = getattr(obj, part)
        if isinstance(obj, list | tuple):
            return None if part != parts[-1] else info
    return info
