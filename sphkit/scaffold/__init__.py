"""The plugin package that ``sphkit plugins new NAME --category C`` writes.

The package has one real, working component of the category (it passes the
conformance kit as written), its entry point in the ``sphkit`` group, a test
that runs the kit on it and a README::

    NAME/
      pyproject.toml          [project.entry-points.sphkit] PACKAGE = "PACKAGE.MODULE"
      README.md
      PACKAGE/__init__.py
      PACKAGE/MODULE.py       the component and its sphkit_register hook
      tests/test_PACKAGE.py   the conformance kit on the component

The templates are the files of ``sphkit/scaffold/templates`` (``{{name}}`` marks
what is filled in); the test suite writes every one, installs it and runs the
whole conformance kit on it, so a template cannot drift from the base classes.
The components: a Lucy (1977) quartic kernel, the isothermal ideal-gas equation
of state, a Shepard kernel renormalisation, the Lo & Shao (2002) laminar
viscosity, a symmetric formulation with mass-weighted continuity (Monaghan
1992), the position-Verlet integrator, a standing sound wave (scene), the
amplitude of a density mode (metric), the Lennard-Jones wall force of Monaghan
(1994), a uniform driving acceleration (body force) and an in-process executor.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from sphkit.contract.components import NAME_PATTERN
from sphkit.contract.errors import SphkitError

__all__ = ["SKELETON_CATEGORIES", "Skeleton", "package_name", "write_skeleton"]

#: Distribution names: letters, digits, '-', '_' and '.', starting with a letter.
DIST_PATTERN = re.compile(r"^[A-Za-z][A-Za-z0-9._-]*$")


@dataclass(frozen=True)
class _Template:
    module: str
    description: str
    #: Where a component of the category goes in a study file (YAML).
    usage: str


@dataclass(frozen=True)
class Skeleton:
    """What :func:`write_skeleton` wrote."""

    root: Path
    package: str
    module: str
    component: str
    class_name: str
    files: tuple[Path, ...]


def package_name(dist: str) -> str:
    """The import name of a distribution: lower case, ``-`` and ``.`` as ``_``."""
    return re.sub(r"[-.]+", "_", dist).lower()


#: Names the skeleton modules import: a component class must not shadow them.
_IMPORTED = {
    "BodyForce", "ConfigError", "Emit", "EquationOfState", "Executor", "ExecutorSession", "Field", "Fields",
    "ForceBoundary", "Formulation", "InProcessSession", "Integrator", "Kernel", "KernelCorrection", "Metric",
    "PairViscosity", "ParamsModel", "Problem", "Registry", "ReportHints", "Scene", "SceneSetup", "Splitting",
    "SplittingStepper",
}


def class_name(component: str) -> str:
    """The class name of a component: its name in CamelCase (``tait_literal`` -> ``TaitLiteral``)."""
    name = "".join(part[:1].upper() + part[1:] for part in component.split("_"))
    return name + "Component" if name in _IMPORTED else name


def write_skeleton(name: str, category: str, directory: Path, component: str | None = None) -> Skeleton:
    """Write the skeleton package ``directory/name``.

    Raises :class:`~sphkit.contract.errors.SphkitError` (a usage error) for an invalid
    name, an unknown category or an existing target directory.
    """
    if not DIST_PATTERN.match(name):
        raise SphkitError(
            f"{name!r} is not a valid distribution name: use letters, digits, '-', '_' and '.', "
            "starting with a letter, e.g. my-kernels"
        )
    if category not in _TEMPLATES:
        raise SphkitError(f"no skeleton for the category {category!r}; choose one of {', '.join(SKELETON_CATEGORIES)}")
    package = package_name(name)
    component = component or package
    if not NAME_PATTERN.match(component):
        raise SphkitError(
            f"{component!r} is not a valid component name (snake_case, starting with a letter, e.g. "
            f"'lucy_quartic'); choose one with --component"
        )
    root = Path(directory) / name
    if root.exists():
        raise SphkitError(f"{root} already exists; choose another NAME or --directory (nothing was written)")
    template = _TEMPLATES[category]
    values = {
        "dist": name,
        "package": package,
        "module": template.module,
        "component": component,
        "Class": class_name(component),
        "category": category,
        "description": template.description,
        "usage": _fill(template.usage, {"component": component}).rstrip("\n"),
    }
    files = {
        root / "pyproject.toml": _text("pyproject.toml"),
        root / "README.md": _text("README.md"),
        root / package / "__init__.py": _text("__init__.py"),
        root / package / f"{template.module}.py": _text(f"{category}.py"),
        root / "tests" / f"test_{package}.py": _text("test.py"),
    }
    written = []
    for path, text in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(_fill(text, values))
        written.append(path)
    return Skeleton(root, package, template.module, component, values["Class"], tuple(written))


def _text(name: str) -> str:
    return (resources.files("sphkit.scaffold") / "templates" / f"{name}.tmpl").read_text()


def _fill(text: str, values: dict[str, str]) -> str:
    for key, value in values.items():
        text = text.replace("{{" + key + "}}", value)
    return text


_TEMPLATES: dict[str, _Template] = {
    "kernel": _Template("kernels", "Lucy's quartic kernel", "scheme:\n  kernel: {{component}}\n  h_factor: 2.6  # support h, not 2h"),
    "eos": _Template("eos", "the isothermal ideal gas p = c0^2 rho", "scheme:\n  eos: {name: {{component}}, c0: 20.0}"),
    "correction": _Template(
        "corrections", "a Shepard kernel renormalisation", "scheme:\n  corrections: [{{component}}]  # in the order they apply"
    ),
    "viscosity": _Template(
        "viscosity", "the Lo & Shao (2002) laminar viscosity", "scheme:\n  viscosity: {name: {{component}}, nu: 1.0e-6}"
    ),
    "formulation": _Template(
        "formulations", "symmetric SPH with mass-weighted continuity (Monaghan 1992)", "scheme:\n  formulation: {{component}}"
    ),
    "integrator": _Template("integrators", "the position-Verlet integrator", "scheme:\n  integrator: {{component}}"),
    "scene": _Template(
        "scenes",
        "a standing sound wave in a periodic box",
        "scene: {name: {{component}}, n: 32, c0: 10.0}\nscheme:\n  eos: {name: tait, c0: 10.0}",
    ),
    "metric": _Template("metrics", "the amplitude of the first density mode", "metrics: [{{component}}]"),
    "boundary": _Template(
        "boundaries", "the Lennard-Jones wall force of Monaghan (1994)", "scheme:\n  boundaries: [{{component}}]"
    ),
    "body_force": _Template(
        "body_forces", "a uniform driving acceleration", "scheme:\n  body_forces: [{name: {{component}}, G: 1.0e-3}]"
    ),
    "executor": _Template("executors", "an in-process executor", "sphkit study run STUDY.yaml --executor {{component}}"),
}

#: The categories ``sphkit plugins new`` writes a skeleton for: every category.
SKELETON_CATEGORIES: tuple[str, ...] = tuple(_TEMPLATES)
