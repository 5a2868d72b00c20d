"""The component registry and the plugin manager that fills it.

Built-in components and third-party ones arrive the same way: a module
published as an entry point in the ``sphkit`` group implements the
``sphkit_register`` hook and calls :meth:`Registry.add` for each component.
:func:`build_registry` is a factory, so every caller (and every test) gets its
own registry; nothing is loaded at import time.
"""

from __future__ import annotations

import difflib
import importlib
import inspect
import os
import types
import typing
import warnings
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Any, TypeVar

import pluggy
from pydantic import BaseModel, ValidationError

from sphkit.contract import hookspecs
from sphkit.contract.components import CATEGORIES, NAME_PATTERN, Component, ParamsModel
from sphkit.contract.errors import DuplicateComponentError, RegistryError, SphkitError, UnknownComponentError, printable

ENTRY_POINT_GROUP = "sphkit"
#: Comma-separated entry-point names (or distribution names) not to load.
DISABLE_ENV = "SPHKIT_DISABLE_PLUGINS"

C = TypeVar("C", bound=Component)


class PluginLoadWarning(UserWarning):
    """A plugin could not be imported or registered; the others were loaded."""


@dataclass(frozen=True)
class Entry:
    """A registered component and the plugin that provided it."""

    component: type[Component]
    provider: str

    @property
    def name(self) -> str:
        return self.component.name

    @property
    def category(self) -> str:
        return self.component.category


class Registry:
    """Components by category and name."""

    def __init__(self, *, strict: bool = True) -> None:
        self._entries: dict[str, dict[str, Entry]] = {c: {} for c in CATEGORIES}
        self._provider = "<direct>"
        #: A duplicate name raises :class:`DuplicateComponentError` when ``strict``;
        #: otherwise the first provider keeps the name and the clash is listed here.
        self.strict = strict
        self.conflicts: list[str] = []

    # -- filling ---------------------------------------------------------------

    def add(self, component: type[Component]) -> type[Component]:
        """Register a component class; returns it, so it can be used as a decorator."""
        self._check_component(component)
        table = self._entries[component.category]
        if component.name in table:
            other = table[component.name]
            message = (
                f"{component.category} {component.name!r} is provided twice: "
                f"by {other.provider} ({_qualname(other.component)}) and by "
                f"{self._provider} ({_qualname(component)}). Uninstall one of them, or "
                f"disable one with {DISABLE_ENV}."
            )
            if self.strict:
                raise DuplicateComponentError(message)
            self.conflicts.append(message)
            return component
        table[component.name] = Entry(component, self._provider)
        return component

    def _check_component(self, component: Any) -> None:
        where = f"{self._provider}: {_qualname(component)}"
        if not (isinstance(component, type) and issubclass(component, Component)):
            raise RegistryError(f"{where} is not a sphkit Component class")
        category = getattr(component, "category", None)
        if category not in CATEGORIES:
            raise RegistryError(
                f"{where} has category {category!r}; expected one of {', '.join(CATEGORIES)}"
            )
        name = getattr(component, "name", None)
        if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
            raise RegistryError(f"{where} has name {printable(repr(name))}; a component name is snake_case, e.g. 'cubic_spline'")
        for attr in ("description", "reference"):
            value = getattr(component, attr, None)
            if not isinstance(value, str) or not value.strip():
                raise RegistryError(f"{where} ({name}) needs a non-empty {attr!r} string")
        params = getattr(component, "Params", None)
        if not (isinstance(params, type) and issubclass(params, BaseModel)):
            raise RegistryError(f"{where} ({name}): Params must be a pydantic model class")
        if params.model_config.get("extra") != "forbid":
            raise RegistryError(
                f"{where} ({name}): its Params model must forbid unknown keys "
                "(derive it from sphkit.ParamsModel or set extra='forbid')"
            )
        try:
            params()
        except ValidationError:
            pass  # required parameters are allowed
        except Exception as exc:  # a model that cannot even be validated
            raise RegistryError(f"{where} ({name}): its Params model is broken: {exc}") from exc
        mismatches = mismatched_methods(component)
        if mismatches:
            raise RegistryError(f"{where} ({name}) does not fit its base class: " + "; ".join(mismatches))

    # -- reading ---------------------------------------------------------------

    def get(self, category: str, name: str) -> type[Component]:
        """The component class registered as ``name`` in ``category``."""
        return self.entry(category, name).component

    def entry(self, category: str, name: str) -> Entry:
        table = self._table(category)
        try:
            return table[name]
        except KeyError:
            available = sorted(table)
            close = difflib.get_close_matches(name, available, n=1, cutoff=0.5)
            raise UnknownComponentError(category, name, available, close[0] if close else None) from None

    def create(self, category: str, name: str, params: dict[str, Any] | None = None) -> Component:
        """Instantiate a component from a name and a parameter mapping."""
        cls = self.get(category, name)
        return cls(cls.Params(**(params or {})))

    def names(self, category: str) -> list[str]:
        return sorted(self._table(category))

    def entries(self, category: str | None = None) -> Iterator[Entry]:
        for cat in [category] if category else CATEGORIES:
            table = self._table(cat)
            for name in sorted(table):
                yield table[name]

    def find(self, name: str) -> list[Entry]:
        """Every entry called ``name``, in any category."""
        return [t[name] for t in self._entries.values() if name in t]

    def all_names(self) -> list[str]:
        return sorted({n for t in self._entries.values() for n in t})

    def _table(self, category: str) -> dict[str, Entry]:
        try:
            return self._entries[category]
        except KeyError:
            close = difflib.get_close_matches(category, CATEGORIES, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise RegistryError(
                f"unknown category {category!r}{hint} Categories: {', '.join(CATEGORIES)}"
            ) from None

    def __len__(self) -> int:
        return sum(len(t) for t in self._entries.values())


def mismatched_methods(component: type[Component]) -> list[str]:
    """How the methods a component defines differ from those of sphkit's base classes it
    overrides, in words: a method that takes fewer (or other required) arguments than sphkit
    passes it, a method where sphkit reads a property or a value, a value where it calls a
    method. Checked when the component is registered, so that a plugin's mistake is a
    refusal naming it, not a ``TypeError`` in the middle of a run."""
    found = []
    for klass in component.__mro__:
        if _is_sphkit_class(klass) or klass is object:
            continue
        for attr, mine in vars(klass).items():
            if attr.startswith("_"):
                continue
            base = next((c for c in component.__mro__ if _is_sphkit_class(c) and attr in vars(c)), None)
            if base is None:
                continue  # the component's own addition
            problem = _mismatch(vars(base)[attr], mine)
            if problem:
                found.append(f"{attr}: {problem} ({base.__name__}.{attr}{_signature_text(vars(base)[attr])})")
    return found


def _is_sphkit_class(klass: type) -> bool:
    return klass.__module__ == "sphkit" or klass.__module__.startswith("sphkit.")


def _plain_function(attr: Any) -> Any:
    return attr.__func__ if isinstance(attr, staticmethod | classmethod) else attr


def _mismatch(base: Any, mine: Any) -> str | None:
    if isinstance(base, property):
        if isinstance(mine, property) or not callable(_plain_function(mine)):
            return None  # a property, or a plain value in its place
        return "sphkit reads it as a property, and this class makes it a method"
    base_function = _plain_function(base)
    if not inspect.isfunction(base_function):
        return None  # a class attribute: any value of the plugin's
    mine_function = _plain_function(mine)
    if isinstance(mine, property):
        return "sphkit calls it as a method, and this class makes it a property"
    if not callable(mine_function):
        return f"sphkit calls it as a method, and this class sets it to {printable(repr(mine))[:40]}"
    try:
        wanted = inspect.signature(base_function)
        given = inspect.signature(mine_function)
    except (TypeError, ValueError):
        return None  # a signature Python cannot read (a builtin): not checkable
    positional = [
        p for p in wanted.parameters.values() if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)
    ]
    if any(p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD) for p in wanted.parameters.values()):
        return None
    drop_self = not isinstance(base, staticmethod) and not isinstance(mine, staticmethod)
    args = [object()] * (len(positional) - (0 if not drop_self else 1))
    bound_self = [object()] if drop_self else []
    try:
        given.bind(*bound_self, *args)
    except TypeError:
        return f"takes {mine_function.__name__}{given}, which cannot be called as sphkit calls it"
    return None


def _signature_text(attr: Any) -> str:
    if isinstance(attr, property):
        return " is a property"
    try:
        return str(inspect.signature(_plain_function(attr)))
    except (TypeError, ValueError):
        return ""


def _qualname(obj: Any) -> str:
    module = getattr(obj, "__module__", "?")
    return f"{module}.{getattr(obj, '__qualname__', repr(obj))}"


# -- the plugin manager --------------------------------------------------------


def make_plugin_manager() -> pluggy.PluginManager:
    """A fresh plugin manager that knows sphkit's hook specifications."""
    pm = pluggy.PluginManager(hookspecs.PROJECT_NAME)
    pm.add_hookspecs(hookspecs)
    return pm


def _disabled_names() -> set[str]:
    raw = os.environ.get(DISABLE_ENV, "")
    return {part.strip() for part in raw.split(",") if part.strip()}


def _entry_point_label(ep: EntryPoint) -> str:
    dist = getattr(ep, "dist", None)
    dist_name = dist.metadata["Name"] if dist is not None else "?"
    return f"{dist_name}:{ep.name}"


def import_plugin_modules(names: Iterable[str], where: str = "") -> list[Any]:
    """Import the modules ``names`` to load as plugins (``sphkit -p MODULE``, a worker's
    plugins); a module that fails to import is a :class:`~sphkit.contract.errors.SphkitError` naming
    it (``where`` says who was importing, e.g. "the worker")."""
    modules = []
    for name in names:
        try:
            modules.append(importlib.import_module(name))
        except (Exception, SystemExit) as exc:  # noqa: BLE001 - any failure to import is the user's to fix
            who = f"{where} cannot" if where else "cannot"
            raise SphkitError(f"{who} import the plugin module {name!r}: {_failure(exc)}") from None
    return modules


def _failure(exc: BaseException) -> str:
    """A plugin's exception in words (a ``SystemExit`` says that the plugin tried to exit)."""
    if isinstance(exc, SystemExit):
        return f"it called sys.exit({printable(repr(exc.code))})"
    return printable(f"{type(exc).__name__}: {exc}")


def build_registry(
    *,
    use_entry_points: bool = True,
    plugins: Iterable[Any] = (),
    strict: bool = True,
) -> Registry:
    """Build a registry from the installed plugins (and any given explicitly).

    Parameters
    ----------
    use_entry_points
        Load every entry point of the ``sphkit`` group (built-ins included),
        except those named in ``SPHKIT_DISABLE_PLUGINS``.
    plugins
        Extra plugin objects (modules or instances with hook implementations),
        registered after the entry points; handy in tests.
    strict
        Raise :class:`DuplicateComponentError` when two plugins provide one name;
        with ``strict=False`` the clashes are collected in :attr:`Registry.conflicts`
        (``sphkit plugins list`` shows them).

    A plugin that fails to import or to register is skipped with a
    :class:`PluginLoadWarning` naming it and the error; the rest are loaded.
    """
    pm = make_plugin_manager()
    labels: dict[int, str] = {}
    if use_entry_points:
        disabled = _disabled_names()
        known: set[str] = set()
        for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
            label = _entry_point_label(ep)
            dist = label.split(":", 1)[0]
            known |= {ep.name, dist, label}
            if ep.name in disabled or dist in disabled or label in disabled:
                continue
            try:
                module = ep.load()
            except (Exception, SystemExit) as exc:  # noqa: BLE001 - a broken plugin must not stop the others
                warnings.warn(
                    f"sphkit plugin {label} ({ep.value}) failed to import and was skipped: {_failure(exc)}",
                    PluginLoadWarning,
                    stacklevel=2,
                )
                continue
            if pm.is_registered(module):
                continue
            if _register(pm, module, label):
                labels[id(module)] = label
        for name in sorted(disabled - known):
            warnings.warn(
                f"{DISABLE_ENV} names {name!r}, which is no installed plugin, so it disables nothing; "
                f"the installed ones: {', '.join(sorted(known)) or '(none)'}",
                PluginLoadWarning,
                stacklevel=2,
            )
    for plugin in plugins:
        label = getattr(plugin, "__name__", None) or type(plugin).__name__
        if _register(pm, plugin, label):
            labels[id(plugin)] = label

    registry = Registry(strict=strict)
    # Call each plugin's hook separately so the registry knows who provides what.
    for impl in reversed(pm.hook.sphkit_register.get_hookimpls()):
        registry._provider = labels.get(id(impl.plugin), impl.plugin_name)
        try:
            impl.function(registry=registry)
        except DuplicateComponentError:
            raise
        except RegistryError as exc:
            warnings.warn(
                f"sphkit plugin {registry._provider} was rejected: {exc}",
                PluginLoadWarning,
                stacklevel=2,
            )
        except (Exception, SystemExit) as exc:  # noqa: BLE001
            warnings.warn(
                f"sphkit plugin {registry._provider} failed while registering and was skipped: {_failure(exc)}",
                PluginLoadWarning,
                stacklevel=2,
            )
    registry._provider = "<direct>"
    return registry


def _register(pm: pluggy.PluginManager, plugin: Any, label: str) -> bool:
    """Register ``plugin``'s hooks; a hook that does not match its specification (e.g.
    ``sphkit_register(registry, extra)``) is a :class:`PluginLoadWarning` and the plugin
    is skipped."""
    try:
        pm.register(plugin, name=label)
    except pluggy.PluginValidationError as exc:
        lines = [printable(line) for line in str(exc).splitlines()[1:] if line.strip()]
        specs = ", ".join(
            f"{name}({', '.join(inspect.signature(getattr(hookspecs, name)).parameters)})"
            for name in dir(hookspecs)
            if name.startswith("sphkit_")
        )
        warnings.warn(
            f"sphkit plugin {label} was skipped: its hook does not match sphkit's ({'; '.join(lines)}); "
            f"sphkit calls {specs}",
            PluginLoadWarning,
            stacklevel=3,
        )
        return False
    except ValueError as exc:  # the same object under two names, or a name taken
        warnings.warn(f"sphkit plugin {label} was skipped: {printable(str(exc)).splitlines()[0]}", PluginLoadWarning, stacklevel=3)
        return False
    return True


def params_schema(component: type[Component]) -> list[dict[str, Any]]:
    """The parameters of a component: name, type, default, description."""
    return model_rows(component.Params)


def nested_models(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models a parameter's type is made of (``RandomLayout | LatticeLayout``
    gives both), in the order written; none for a plain type."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    found: list[type[BaseModel]] = []
    for arg in typing.get_args(annotation):
        found += [m for m in nested_models(arg) if m not in found]
    return found


def model_rows(model: type[BaseModel]) -> list[dict[str, Any]]:
    """The fields of a parameter model: name, type, default, description."""
    rows = []
    for fname, info in model.model_fields.items():
        rows.append(
            {
                "name": fname,
                "type": type_text(info.annotation),
                "required": info.is_required(),
                "default": None if info.is_required() else info.get_default(call_default_factory=True),
                "description": info.description or "",
            }
        )
    return rows


def type_text(annotation: Any) -> str:
    """A parameter's type as one writes it: ``float | None``, ``tuple[float, ...]``, the
    values of a ``Literal`` (``'volume' | 'mass'``), classes by their name without their
    module (``RandomLayout | LatticeLayout``)."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        return type_text(args[0])
    if origin is typing.Literal:
        return " | ".join(repr(a) for a in args)
    if origin is typing.Union or origin is types.UnionType:
        return " | ".join(type_text(a) for a in args)
    if annotation is None or annotation is type(None):
        return "None"
    if annotation is Ellipsis:
        return "..."
    if annotation is typing.Any:
        return "Any"
    if origin is not None:
        name = getattr(origin, "__name__", None) or str(origin).replace("typing.", "")
        return f"{name}[{', '.join(type_text(a) for a in args)}]" if args else name
    if isinstance(annotation, type):
        return annotation.__qualname__
    if isinstance(annotation, typing.ForwardRef):
        return annotation.__forward_arg__
    return str(annotation).replace("typing.", "")
