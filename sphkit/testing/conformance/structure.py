"""Structure checks, for every category: the class, its name, texts, parameter model,
examples, methods and declarations."""

from __future__ import annotations

import inspect
from typing import Any

from pydantic import BaseModel, ValidationError

from sphkit.contract.components import (
    CATEGORIES,
    NAME_PATTERN,
    RIGID_MOTIONS,
    BodyForce,
    Component,
    DensityTerm,
    EquationOfState,
    Fields,
    FieldSpec,
    ForceBoundary,
    Formulation,
    Integrator,
    Inviscid,
    Kernel,
    KernelCorrection,
    Metric,
    PairViscosity,
    ParticleBoundary,
    Scene,
    StateCorrection,
    StressViscosity,
    VelocityFilter,
)
from sphkit.testing.conformance._framework import Recorder, overrides, require

#: Per category, the classes a component derives from and the methods (or properties) it
#: must provide itself; a category split into kinds lists one entry per kind's base class.
KINDS: dict[str, tuple[tuple[type[Component], tuple[str, ...]], ...]] = {
    "kernel": ((Kernel, ("support", "shape_functions", "normalisation")),),
    "eos": ((EquationOfState, ("functions", "reference_sound_speed", "internal_energy")),),
    "correction": (
        (KernelCorrection, ("data_width", "compile")),
        (VelocityFilter, ("compile",)),
        (DensityTerm, ("compile",)),
        (StateCorrection, ("compile",)),
    ),
    "viscosity": ((Inviscid, ()), (PairViscosity, ("compile_pair",)), (StressViscosity, ("compile_stress",))),
    "formulation": ((Formulation, ("compile",)),),
    "integrator": ((Integrator, ("make_stepper",)),),
    "boundary": ((ParticleBoundary, ()), (ForceBoundary, ("compile_force",))),
    "body_force": ((BodyForce, ("acceleration",)),),
    "scene": ((Scene, ("build",)),),
    "metric": ((Metric, ("compute",)),),
}


def kind_of(cls: type[Component]) -> tuple[type[Component], tuple[str, ...]] | None:
    """The base class of ``cls``'s kind and the methods it requires, or ``None``."""
    for base, methods in KINDS.get(cls.category, ()):
        if issubclass(cls, base):
            return base, methods
    return None


def structure(rec: Recorder, cls: Any, instance: Component | None) -> list[Component]:
    """Structure checks; returns the instances to check the behaviour of."""
    is_component = isinstance(cls, type) and issubclass(cls, Component)
    rec.run(
        "structure.category",
        lambda: require(
            is_component and getattr(cls, "category", None) in CATEGORIES,
            f"{cls!r} must derive from a category base class of sphkit.contract.components "
            f"(Kernel, EquationOfState, ...); category is {getattr(cls, 'category', None)!r}",
        ),
    )
    if not is_component:
        return []
    rec.run("structure.name", lambda: _check_name(cls))
    rec.run("structure.description", lambda: _check_text(cls, "description"))
    rec.run("structure.reference", lambda: _check_text(cls, "reference"))
    rec.run("structure.docstring", lambda: _check_docstring(cls))
    rec.run("structure.params_model", lambda: _check_params_model(cls))
    instances: list[Component] = []
    if instance is not None:
        instances.append(instance)
    else:
        rec.run("structure.examples", lambda: instances.extend(_instantiate_examples(cls)))
    rec.run("structure.methods", lambda: _check_methods(cls))
    rec.run("structure.declarations", lambda: _check_declarations(cls))
    if instances:
        rec.run("structure.params_forbid_unknown_keys", lambda: _check_forbids_extra(cls, instances[0]))
        rec.run("structure.fields", lambda: [_check_fields(i) for i in instances])
    return instances


def _check_name(cls: type[Component]) -> None:
    name = getattr(cls, "name", None)
    require(
        isinstance(name, str) and bool(NAME_PATTERN.match(name)),
        f"name is {name!r}; a component name is snake_case, e.g. 'cubic_spline'",
    )


def _check_text(cls: type[Component], attr: str) -> None:
    value = getattr(cls, attr, None)
    hint = {
        "description": "a one-line description, e.g. 'M4 cubic B-spline, support 2h'",
        "reference": "the literature reference, with its DOI where there is one",
    }[attr]
    require(isinstance(value, str) and bool(value.strip()), f"{attr} is {value!r}; give {hint}")


def _check_docstring(cls: type[Component]) -> None:
    doc = cls.__dict__.get("__doc__")
    require(
        isinstance(doc, str) and bool(doc.strip()),
        "the class has no docstring of its own; state the formula and the reference there",
    )


def _check_params_model(cls: type[Component]) -> None:
    params = getattr(cls, "Params", None)
    require(
        isinstance(params, type) and issubclass(params, BaseModel),
        f"Params is {params!r}; it must be a pydantic model (derive it from sphkit.ParamsModel)",
    )
    config = params.model_config
    require(
        config.get("extra") == "forbid",
        f"{params.__name__} must reject unknown keys: derive it from sphkit.ParamsModel or set extra='forbid'",
    )
    require(
        bool(config.get("frozen")),
        f"{params.__name__} must be frozen (parameters never change after validation): derive it from "
        "sphkit.ParamsModel or set frozen=True",
    )


def _instantiate_examples(cls: type[Component]) -> list[Component]:
    examples = getattr(cls, "examples", ({},))
    require(
        isinstance(examples, tuple | list) and len(examples) > 0 and all(isinstance(e, dict) for e in examples),
        f"examples must be a non-empty tuple of parameter dicts, found {examples!r}",
    )
    out = []
    for index, example in enumerate(examples):
        try:
            out.append(cls(**example))
        except ValidationError as exc:
            where = "the default parameters" if not example else f"examples[{index}] = {example!r}"
            hint = (
                " Its Params model has required fields: declare valid parameter sets as a class "
                "attribute, e.g. examples = ({'c0': 20.0},)."
                if not example
                else ""
            )
            raise AssertionError(f"{where} are not valid: {exc}.{hint}") from None
    return out


def _check_forbids_extra(cls: type[Component], instance: Component) -> None:
    values = instance.params.model_dump()
    values["__not_a_parameter__"] = 1
    try:
        cls.Params(**values)
    except ValidationError:
        return
    raise AssertionError(f"{cls.Params.__name__} accepted the unknown key '__not_a_parameter__'")


def _check_methods(cls: type[Component]) -> None:
    category = cls.category
    if category not in KINDS:
        return  # e.g. executors: checked by their own base class
    found = kind_of(cls)
    choices = " or ".join(f"sphkit.contract.components.{b.__name__}" for b, _ in KINDS[category])
    require(found is not None, f"a {category} component must derive from {choices}")
    assert found is not None
    base, methods = found
    missing: list[str] = []
    for attr in methods:
        if not overrides(cls, base, attr):
            missing.append(attr)
        elif not isinstance(inspect.getattr_static(cls, attr), property) and not callable(getattr(cls, attr)):
            missing.append(f"{attr} (not callable)")
    require(not missing, f"{cls.__name__} does not provide {', '.join(missing)} (see sphkit.contract.components.{base.__name__})")
    if category == "kernel":
        dims = getattr(cls, "dimensions", ())
        require(
            isinstance(dims, tuple) and len(dims) > 0 and set(dims) <= {1, 2, 3},
            f"dimensions is {dims!r}; expected a non-empty tuple drawn from (1, 2, 3)",
        )
    if category == "integrator":
        for attr in ("order", "evaluations_per_step"):
            value = getattr(cls, attr, None)
            require(
                isinstance(value, int) and not isinstance(value, bool) and value >= 1,
                f"{attr} is {value!r}; expected an integer >= 1",
            )


def _check_fields(instance: Component) -> None:
    """``fields(dim)`` returns a :class:`Fields` of names and :class:`FieldSpec` for every dimension."""
    for dim in (1, 2, 3):
        f = instance.fields(dim)
        require(isinstance(f, Fields), f"fields({dim}) returned {f!r}; expected sphkit.contract.components.Fields")
        for attr in ("reads", "writes"):
            names = getattr(f, attr)
            require(
                isinstance(names, tuple) and all(isinstance(n, str) and n for n in names),
                f"fields({dim}).{attr} is {names!r}; expected a tuple of field names",
            )
        for spec in f.adds:
            require(isinstance(spec, FieldSpec), f"fields({dim}).adds holds {spec!r}; expected FieldSpec entries")
            width = spec.width(dim)
            require(isinstance(width, int) and width >= 1, f"field {spec.name!r} has width {width!r} in {dim}D")


def _check_declarations(cls: type[Component]) -> None:
    order = getattr(cls, "consistency_order", None)
    require(order in (None, 0, 1), f"consistency_order is {order!r}; expected 0 or 1")
    before = getattr(cls, "requires_before", ())
    require(
        isinstance(before, tuple) and all(isinstance(b, str) for b in before),
        f"requires_before is {before!r}; expected a tuple of correction names",
    )
    vanishes = getattr(cls, "vanishes_for", RIGID_MOTIONS)
    require(
        isinstance(vanishes, tuple) and set(vanishes) <= set(RIGID_MOTIONS),
        f"vanishes_for is {vanishes!r}; expected a tuple drawn from {RIGID_MOTIONS}",
    )
    if cls.category == "integrator":
        sep = getattr(cls, "separable_order", None) or getattr(cls, "order", 1)
        require(
            isinstance(sep, int) and sep >= getattr(cls, "order", 1),
            f"separable_order is {sep!r}; expected an integer >= order",
        )
    examples = getattr(cls, "examples", ({},))
    require(isinstance(examples, tuple | list), f"examples is {examples!r}; expected a tuple of dicts")
