"""The conformance kit: the checks a component of each category must pass.

Run it on one component::

    from sphkit.testing.conformance import check
    report = check(MyKernel)          # a class, an instance or a registry entry
    print(report)                     # one line per check: PASS / FAIL, dimension, example
    assert report.ok

or on every registered component of a category, one pytest test each::

    from sphkit.testing.conformance import assert_conforms, conformance_entries

    @pytest.mark.parametrize("entry", conformance_entries("kernel"))
    def test_kernel(entry):
        assert_conforms(entry)

(``conformance_entries("kernel", provider="my-distribution")`` keeps only your
own plugin's components.)

What is checked
---------------
*Structure*, for every category: the class derives from one of its category's
base classes (:mod:`sphkit.contract.components`; the base class is the component's kind);
``name`` is snake_case; ``description``, ``reference`` and a docstring are
there; ``Params`` is a frozen pydantic model that rejects unknown keys; every
parameter set in ``examples`` is valid; the methods the base class asks for
are provided; ``fields(dim)`` is a well-formed declaration; the declarations
below are well formed.

*Behaviour*, for each example parameter set (one module each):

- ``kernel`` (:mod:`.kernel`), in each dimension in ``dimensions``: unit mass
  (less the declared ``truncation_mass``) and ``int x (x) grad W = -I`` by radial
  quadrature; first moment and second-moment tensor by lattice sums; zero at and
  beyond the support radius, non-negative inside it; ``W`` even and ``grad W``
  odd and radial; ``dw/dq`` and the gradient against finite differences;
  scaling with ``h``. Measurements and tolerances: :mod:`sphkit.testing.kernels`.
- ``eos`` (:mod:`.eos`): pressure increasing with density over ``[rho0/2, 2 rho0]``,
  ``p(rho0)`` = ``background_pressure``, ``c^2 = dp/drho``, ``c(rho0)`` =
  ``reference_sound_speed``, the functions compile to the same numbers, a
  non-positive or non-finite ``rho0`` is a :class:`~sphkit.contract.errors.ConfigError`;
  the internal energy is zero at ``rho0``, equals ``int p/rho^2 drho`` by
  Gauss-Legendre quadrature and has ``de/drho = p/rho^2``.
- ``correction`` (:mod:`.correction`), kernel corrections: on random clouds
  (hypothesis, :func:`sphkit.testing.strategies.cloud_specs`) in 1, 2 and 3
  dimensions, the chain ``requires_before + (name,)`` gives finite values and,
  where no particle fell back, the consistency it declares with
  ``consistency_order`` (0: constants, ``sum_j V_j K*_ij = 1``,
  ``sum_j V_j grad K*_ij = 0``; 1: also linear fields). Velocity filters: a
  uniform velocity is kept, momentum is kept and the velocity variance does not
  grow. Density terms: at rest, on a density bump, the term's part of
  ``drho/dt`` lowers the density variance (``sum V (rho - mean) drho/dt < 0``).
- ``viscosity`` (:mod:`.viscosity`), pair (with ``symmetric``) or stress
  (``stress_divergence`` with the corrected kernel) models, in 2 and 3
  dimensions: the viscous power ``sum m v.a <= 0`` on random velocities, on a
  uniform compression (every pair approaching) and on an expansion (every pair
  receding), strictly where the model acts, and a model that acts on the
  expansion acts on the compression too (a switch reversed to receding pairs
  fails); ``a = 0`` for the rigid motions in ``vanishes_for``.
- ``formulation`` (:mod:`.formulation`, :mod:`.physics`), with the plain,
  renormalised and gradient-corrected kernel in 2 and 3 dimensions: the loop
  touches exactly its declared fields; momentum and the energy balance are
  conserved to round-off where declared (the measured residual is reported where
  not); Galilean invariance; a uniform fluid at rest stays at rest. The direction
  of the physics: a linear pressure accelerates the fluid towards low pressure by
  ``|grad p|/rho`` within a factor 2; a formulation whose ``dissipates()`` is true
  has an energy rate ``<= 0`` on compressing, expanding and random clouds and
  ``< 0`` on the compression; at rest, a density bump is never sharpened
  (``sum m p/rho^2 drho/dt <= 0``); the scheme's pair viscosity, ``xsph`` and
  ``density_diffusion`` change ``dv/dt``, ``dx/dt`` and ``drho/dt`` exactly by
  their own pair sums with the declared gradients (in the first dimension);
  still water on ``dynamic_boundary`` and ``generalised_wall`` walls under
  ``gravity`` stays at rest (2D).
- ``integrator`` (:mod:`.integrator`): the observed order on
  :mod:`sphkit.testing.ode` is ``order`` within 0.3, on the separable problem of
  :mod:`sphkit.testing.integrators` ``separable_order``; a step costs
  ``evaluations_per_step`` evaluations.
- ``scene`` (:mod:`.scene`): ``build()`` returns a valid
  :class:`~sphkit.contract.scene.SceneSetup` (finite arrays of matching shapes, positive
  masses, densities and spacing, walls and bounds consistent) that the
  watchdog accepts, with ``estimate_particles()`` close to the count.
- ``metric`` (:mod:`.metric`): on a scene that lists it among its default
  metrics (else the elliptical drop), ``compute`` returns finite numbers by
  name, the same twice, and ``summarise`` a dict of numbers.
- ``boundary`` (:mod:`.boundary`): force walls push away, within their range,
  with ``accel = -grad phi`` of their potential; particle walls (2D, a fluid strip
  on a flat wall, one rate evaluation) compress fluid that moves towards them
  (``drho/dt > 0`` next to the wall), hold still water up (the first row does not
  fall faster than ``g/2``), and brake a plug flow along them when ``slip()`` is
  ``"no_slip"`` or leave it undragged when it is ``"free_slip"``.
- ``body_force``, ``executor``: structure only.

Declarations the kit reads (class attributes with defaults on the base classes)
-------------------------------------------------------------------------------
``examples: tuple[dict, ...]``
    Parameter sets to check the component with; needed when ``Params`` has
    required fields (e.g. ``tait`` needs ``B`` or ``c0``). Default ``({},)``.
``consistency_order: int | None`` (kernel corrections)
    0 or 1, as above. Without it only finiteness is checked.
``requires_before: tuple[str, ...]`` (corrections)
    Names of the corrections that must precede this one in a chain for its
    promise to hold (``gradient_correction`` declares
    ``("kernel_renormalisation",)``); a scheme that breaks the order is refused.
``vanishes_for: tuple[str, ...]`` (viscosity)
    Which rigid motions give no viscous force: ``"translation"``,
    ``"rotation"``. Default both.
``separable_order: int | None`` (integrators)
    The order on rates that depend on positions only, when it is higher than
    ``order``.
``conserves_momentum(order)``, ``conserves_energy(order)`` (formulations)
    Methods: what the formulation conserves with a kernel chain of the given
    consistency order.
``dissipates()`` (formulations)
    Method: whether the formulation's own rates remove energy (the sign of its
    energy rate is then checked).

The checks of one category run on reference components of the installed
registry (the ``cubic_spline`` kernel, the ``tait`` EOS, the ``symmetric`` and
``stress_divergence`` formulations, ...), so the kit needs sphkit's built-ins.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any

from sphkit.contract.components import Component
from sphkit.contract.registry import Entry, Registry, build_registry
from sphkit.testing.conformance._framework import (
    DECLARATIONS,
    DEFAULT_EXAMPLES,
    CheckResult,
    Context,
    Recorder,
    Report,
)
from sphkit.testing.conformance.boundary import boundary_behaviour
from sphkit.testing.conformance.correction import correction_behaviour
from sphkit.testing.conformance.eos import eos_behaviour
from sphkit.testing.conformance.formulation import formulation_behaviour
from sphkit.testing.conformance.integrator import integrator_behaviour
from sphkit.testing.conformance.kernel import kernel_behaviour
from sphkit.testing.conformance.metric import metric_behaviour
from sphkit.testing.conformance.pairs import pair_terms_behaviour
from sphkit.testing.conformance.scene import scene_behaviour
from sphkit.testing.conformance.structure import structure
from sphkit.testing.conformance.viscosity import viscosity_behaviour

__all__ = [
    "DECLARATIONS",
    "CheckResult",
    "Report",
    "assert_conforms",
    "check",
    "checked_categories",
    "conformance_entries",
    "examples_of",
    "parametrize",
]

def _in_turn(*checks: Callable[[Context, Any, int | None], None]) -> Callable[[Context, Any, int | None], None]:
    def run(ctx: Context, component: Any, example: int | None) -> None:
        for check_ in checks:
            check_(ctx, component, example)

    return run


_BEHAVIOUR: dict[str, Callable[[Context, Any, int | None], None]] = {
    "kernel": kernel_behaviour,
    "eos": eos_behaviour,
    "correction": _in_turn(correction_behaviour, pair_terms_behaviour),
    "viscosity": _in_turn(viscosity_behaviour, pair_terms_behaviour),
    "formulation": formulation_behaviour,
    "integrator": integrator_behaviour,
    "scene": scene_behaviour,
    "metric": metric_behaviour,
    "boundary": boundary_behaviour,
}


def checked_categories() -> tuple[str, ...]:
    """The categories with behavioural checks (the others get the structure checks only)."""
    return tuple(_BEHAVIOUR)



def examples_of(component: type[Component]) -> tuple[dict[str, Any], ...]:
    """The parameter sets the kit checks ``component`` with: its ``examples`` or ``({},)``."""
    return tuple(getattr(component, "examples", ({},)))


def check(
    component: type[Component] | Component | Entry,
    *,
    dims: Sequence[int] | None = None,
    structure_only: bool = False,
    max_examples: int | None = None,
    registry: Registry | None = None,
) -> Report:
    """Run the conformance checks on one component.

    Parameters
    ----------
    component
        A component class, an instance (checked with its own parameters
        instead of ``examples``) or a registry :class:`~sphkit.contract.registry.Entry`.
    dims
        Only these dimensions (default: every dimension the category's checks use
        that the component supports).
    structure_only
        Only the structure checks (fast; no compilation).
    max_examples
        Hypothesis examples per cloud-based check (default :data:`DEFAULT_EXAMPLES`).
    registry
        Where the reference components come from (default: a fresh
        :func:`~sphkit.contract.registry.build_registry`).

    Returns
    -------
    Report
        Every check that ran, passed or not; ``report.ok`` says whether all passed.
    """
    if isinstance(component, Entry):
        component = component.component
    instance = None
    if isinstance(component, Component):
        instance, cls = component, type(component)
    else:
        cls = component
    report = Report(cls)
    rec = Recorder(report)
    instances = structure(rec, cls, instance)
    if structure_only or not report.ok:
        return report  # behaviour is meaningless for a malformed component
    ctx = Context(
        rec=rec,
        dims=tuple(dims) if dims is not None else None,
        max_examples=max_examples or DEFAULT_EXAMPLES,
        registry=registry,
    )
    behaviour = _BEHAVIOUR.get(cls.category)
    if behaviour is not None:
        for index, obj in enumerate(instances):
            behaviour(ctx, obj, None if instance is not None else index)
    return report


def assert_conforms(component: type[Component] | Component | Entry, **options: Any) -> Report:
    """:func:`check`, raising ``AssertionError`` with the report when a check failed."""
    report = check(component, **options)
    if not report.ok:
        raise AssertionError(str(report))
    return report


def conformance_entries(
    category: str | None = None,
    *,
    registry: Registry | None = None,
    provider: str | None = None,
) -> list[Any]:
    """Registered components as pytest parameters, one per component, with readable ids.

    Parameters
    ----------
    category
        Only this category (default: all).
    registry
        The registry to read (default: :func:`~sphkit.contract.registry.build_registry`).
    provider
        Only components from this plugin: a distribution name (``sphkit-extras``),
        an entry-point label (``sphkit-extras:kernels``) or a module name.
    """
    import pytest

    registry = registry or build_registry()
    entries = [e for e in registry.entries(category) if provider is None or _provided_by(e, provider)]
    return [pytest.param(e, id=e.name if category else f"{e.category}-{e.name}") for e in entries]


def parametrize(
    category: str | None = None,
    *,
    registry: Registry | None = None,
    provider: str | None = None,
    argname: str = "entry",
) -> Any:
    """``pytest.mark.parametrize(argname, conformance_entries(...))``, as a decorator."""
    import pytest

    return pytest.mark.parametrize(argname, conformance_entries(category, registry=registry, provider=provider))


def _canonical(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _provided_by(entry: Entry, provider: str) -> bool:
    label = entry.provider
    dist = label.split(":", 1)[0]
    module = entry.component.__module__
    return (
        label == provider
        or _canonical(dist) == _canonical(provider)
        or module == provider
        or module.startswith(provider + ".")
    )
