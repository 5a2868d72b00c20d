"""sphkit: a pluggable research framework for Smoothed Particle Hydrodynamics.

The stable public API is re-exported here; everything else is internal.
"""

from __future__ import annotations

from sphkit.contract.components import (
    CATEGORIES,
    Component,
    EquationOfState,
    Kernel,
    NoParams,
    ParamsModel,
)
from sphkit.contract.errors import (
    ConfigError,
    DuplicateComponentError,
    ExitCode,
    NumericalError,
    Problem,
    RegistryError,
    SphkitError,
    UnknownComponentError,
)
from sphkit.contract.hookspecs import hookimpl
from sphkit.contract.registry import Registry, build_registry

__version__ = "0.1.0"

#: The modules a plugin may import: their names and signatures are kept stable (the plugin
#: guide documents them); everything else is internal and may move.
PUBLIC_MODULES: tuple[str, ...] = (
    "sphkit",
    "sphkit.contract.components",
    "sphkit.contract.context",
    "sphkit.contract.errors",
    "sphkit.contract.integrate",
    "sphkit.contract.jit",
    "sphkit.numerics.pairloop",
    "sphkit.contract.scene",
    "sphkit.run.executors",
    "sphkit.testing",
)

#: The Python API for notebooks (:mod:`sphkit.results.api`), imported on first use so that
#: ``import sphkit`` stays fast.
_API = ("CaseResults", "Snapshot", "StudyResults", "load_study", "open_results", "run_case", "run_study")


#: The component instances of one variant (:class:`sphkit.engine.assembly.SchemeParts`), for plugin
#: tests that assemble a scheme (``RateProbe(SchemeParts(...), ...)``); imported on first use
#: too (the assembly pulls in the compiled stages).
_ENGINE = ("SchemeParts",)


def __getattr__(name: str) -> object:
    if name in _API:
        from sphkit.results import api

        return getattr(api, name)
    if name in _ENGINE:
        from sphkit.engine import assembly

        return getattr(assembly, name)
    raise AttributeError(f"module 'sphkit' has no attribute {name!r}")

__all__ = [
    "CATEGORIES",
    "PUBLIC_MODULES",
    "CaseResults",
    "Component",
    "ConfigError",
    "DuplicateComponentError",
    "EquationOfState",
    "ExitCode",
    "Kernel",
    "NoParams",
    "NumericalError",
    "ParamsModel",
    "Problem",
    "Registry",
    "RegistryError",
    "SchemeParts",
    "Snapshot",
    "SphkitError",
    "StudyResults",
    "UnknownComponentError",
    "build_registry",
    "hookimpl",
    "load_study",
    "open_results",
    "run_case",
    "run_study",
]
