"""Component specs against the registry: each names an installed component, its parameters
valid by the component's own ``Params`` model (so a plugin's are checked like a built-in's)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from functools import lru_cache
from typing import TYPE_CHECKING, Any

from pydantic import BaseModel, ValidationError
from pydantic_core import PydanticCustomError, PydanticUndefined

from sphkit.contract.components import Component
from sphkit.contract.errors import ConfigError, Problem, UnknownComponentError
from sphkit.contract.registry import Registry
from sphkit.study.diagnostics import Issue, KeyPath, did_you_mean, issues_from_validation, show
from sphkit.study.model import ComponentSpec, component_slots
from sphkit.study.yamlio import plain

if TYPE_CHECKING:
    from sphkit.engine.assembly import SchemeParts
    from sphkit.study.model import SchemeConfig

__all__ = ["SpecChecks", "booleans_mixed_with_numbers", "check_slots", "instantiate", "param_issues", "slot_default"]


def instantiate(
    registry: Registry,
    category: str,
    spec: ComponentSpec | str | Mapping[str, Any],
    *,
    path: KeyPath = (),
) -> Component:
    """Create the component a spec names, its parameters validated by its ``Params``.

    Parameters
    ----------
    registry
        Where to look the component up.
    category
        Its category, e.g. ``"kernel"``.
    spec
        A :class:`ComponentSpec` or its YAML form.
    path
        Where the spec sits in a document, for messages.

    Raises
    ------
    UnknownComponentError
        If no installed plugin provides it.
    ConfigError
        If its parameters are invalid.
    """
    try:
        spec = ComponentSpec.from_yaml(spec)
    except PydanticCustomError as exc:
        ctx = exc.context or {}
        raise ConfigError([Problem(message=str(ctx.get("message", exc)), path=tuple(path))]) from None
    cls = registry.get(category, spec.name)
    try:
        params = cls.Params.model_validate(dict(spec.params))
    except ValidationError as exc:
        issues = param_issues(exc, spec, category, cls.Params, tuple(path))
        raise ConfigError([i.problem(None, None) for i in issues]) from None
    taken = list(booleans_mixed_with_numbers(spec.params, params.model_dump(mode="python")))
    if taken:
        raise ConfigError([Problem(message, path=tuple(path) + where) for where, message in taken])
    return cls(params)


def scheme_parts(
    registry: Registry,
    scheme: SchemeConfig,
    create: Callable[[Registry, str, Any], Component] = instantiate,
) -> SchemeParts:
    """The component instances of a study's scheme, each made by ``create`` (default
    :func:`instantiate`; validation passes one that remembers what it made)."""
    from sphkit.engine.assembly import SchemeParts  # the engine: imported when a scheme is built

    return SchemeParts(
        kernel=create(registry, "kernel", scheme.kernel),
        eos=create(registry, "eos", scheme.eos),
        formulation=create(registry, "formulation", scheme.formulation),
        viscosity=create(registry, "viscosity", scheme.viscosity),
        corrections=[create(registry, "correction", c) for c in scheme.corrections],
        boundaries=[create(registry, "boundary", b) for b in scheme.boundaries],
        body_forces=[create(registry, "body_force", f) for f in scheme.body_forces],
    )


class SpecChecks:
    """The component specs of one study checked against the registry, each distinct spec once.

    A sweep resolves its document once per combination, and most specs are the same in
    every combination; a spec's check (its entry, its parameters validated, its issues)
    is remembered by the spec as written (``repr``: ``1`` and ``'1'``, ``1`` and ``true``
    stay apart), so a study of ``n`` cases costs ``n`` lookups and a check per distinct spec.
    """

    def __init__(self, registry: Registry) -> None:
        self.registry = registry
        self._done: dict[tuple[str, str, str | None], tuple[ComponentSpec | None, list[Issue]]] = {}

    @classmethod
    def of(cls, source: Registry | SpecChecks) -> SpecChecks:
        return source if isinstance(source, SpecChecks) else cls(source)

    def check(
        self, category: str, value: Any, path: KeyPath, *, defaulted: bool = False
    ) -> tuple[ComponentSpec | None, list[Issue]]:
        """:func:`_check_spec` of ``value`` at ``path``, from memory when seen before."""
        slot = str(path[-1]) if defaulted and path else None
        key = (category, repr(value), slot)
        done = self._done.get(key)
        if done is None:
            done = self._done[key] = _check_spec(self.registry, category, value, (), defaulted=defaulted, slot=slot)
        spec, issues = done
        return spec, [issue.under(path) for issue in issues]


@lru_cache(maxsize=None)
def slot_default(model: type[BaseModel], name: str) -> Any:
    """The default of a field of ``model`` (``None`` if it has none), not to be mutated
    (asking pydantic costs a signature inspection every time)."""
    info = model.model_fields.get(name)
    if info is None or info.is_required():
        return None
    default = info.get_default(call_default_factory=True)
    return None if default is PydanticUndefined else default


def check_slots(
    registry: Registry | SpecChecks, model: type[BaseModel], raw: Mapping[str, Any], prefix: KeyPath
) -> tuple[dict[str, Any], list[Issue]]:
    """Check every component spec of ``model`` found in ``raw`` (or defaulted).

    Returns the resolved specs by field (parameters completed with their
    defaults) and the issues. Give a :class:`SpecChecks` to check each distinct
    spec once over many calls.
    """
    checks = SpecChecks.of(registry)
    resolved: dict[str, Any] = {}
    issues: list[Issue] = []
    for name, category, is_list in component_slots(model):
        defaulted = name not in raw
        if defaulted:
            value = slot_default(model, name)
            if value is None:
                continue
        else:
            value = raw[name]
        if is_list:
            if not isinstance(value, list):
                continue
            specs = []
            for index, item in enumerate(value):
                spec, found = checks.check(category, item, prefix + (name, index))
                issues += found
                specs.append(spec)
            resolved[name] = specs
        else:
            spec, found = checks.check(category, value, prefix + (name,), defaulted=defaulted)
            issues += found
            resolved[name] = spec
    return resolved, issues


def _check_spec(
    registry: Registry, category: str, value: Any, path: KeyPath, *, defaulted: bool = False, slot: str | None = None
) -> tuple[ComponentSpec | None, list[Issue]]:
    try:
        spec = ComponentSpec.from_yaml(value)
    except PydanticCustomError:
        return None, []  # malformed: the structural check reports it
    try:
        entry = registry.entry(category, spec.name)
    except UnknownComponentError as exc:
        where = path if isinstance(value, str) or defaulted else path + ("name",)
        message = f"unknown {category} '{spec.name}'"
        if defaulted:
            message += f" (the default when '{slot or path[-1]}' is not given)"
        if exc.suggestion:
            message += f"; did you mean '{exc.suggestion}'?"
        if exc.available:
            expected = f"an installed {category}: {', '.join(exc.available)} (see `sphkit plugins list`)"
        else:
            article = "an" if category[0] in "aeiou" else "a"
            expected = f"{article} {category} component, but none is installed (see `sphkit plugins list`)"
        return None, [Issue(where, message, expected, kind="unknown_component")]
    params_model = entry.component.Params
    not_finite = [
        Issue(path + where, f"expected a finite number, found {show(value)}") for where, value in _non_finite(spec.params)
    ]
    if not_finite:  # whatever the component's own model allows
        return None, not_finite
    try:
        params = params_model.model_validate(dict(spec.params))
    except ValidationError as exc:
        return None, param_issues(exc, spec, category, params_model, path)
    dumped = params.model_dump(mode="python")
    taken = [Issue(path + where, message) for where, message in booleans_mixed_with_numbers(spec.params, dumped)]
    if taken:  # whatever the component's own model allows (a lax pydantic model reads true as 1)
        return None, taken
    return ComponentSpec(spec.name, plain(params.model_dump(mode="json"))), []


def booleans_mixed_with_numbers(given: Any, validated: Any, where: KeyPath = ()) -> Iterator[tuple[KeyPath, str]]:
    """Where validation read a boolean as a number or a number or string as a boolean
    (``gamma: true`` as ``gamma = 1``, ``stop: 1`` as ``stop = true``: a component's lax
    pydantic model does), with the message. ``given`` is the parameters as written,
    ``validated`` the model's dump in Python mode."""
    if isinstance(given, bool):
        if not isinstance(validated, bool) and isinstance(validated, int | float):
            yield where, f"expected a number, found the boolean {show(given)}: true and false are not numbers"
    elif isinstance(validated, bool):
        if isinstance(given, int | float | str):
            yield where, f"expected true or false, found {show(given)}"
    elif isinstance(given, Mapping) and isinstance(validated, Mapping):
        for key, item in given.items():
            if key in validated:
                yield from booleans_mixed_with_numbers(item, validated[key], where + (key,))
    elif isinstance(given, list) and isinstance(validated, list | tuple) and len(given) == len(validated):
        for index, (item, value) in enumerate(zip(given, validated)):
            yield from booleans_mixed_with_numbers(item, value, where + (index,))


def _non_finite(value: Any, where: KeyPath = ()) -> Iterator[tuple[KeyPath, float]]:
    if isinstance(value, float) and not math.isfinite(value):
        yield where, value
    elif isinstance(value, Mapping):
        for key, item in value.items():
            yield from _non_finite(item, where + (key,))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _non_finite(item, where + (index,))


def param_issues(
    exc: ValidationError, spec: ComponentSpec, category: str, model: type[BaseModel], path: KeyPath
) -> list[Issue]:
    issues = issues_from_validation(exc, spec.params, model=model, prefix=path)
    out = []
    allowed = list(model.model_fields)
    for issue in issues:
        if issue.kind == "unknown_key" and len(issue.path) == len(path) + 1:
            key = str(issue.path[-1])
            message = f"unknown parameter '{key}' of {category} '{spec.name}'{did_you_mean(key, allowed)}"
            expected = (
                f"parameters of {spec.name}: {', '.join(allowed)}"
                if allowed
                else f"no parameters: {category} '{spec.name}' takes none"
            )
            issue = Issue(issue.path, message, expected, issue.found, issue.kind)
        out.append(issue)
    return out
