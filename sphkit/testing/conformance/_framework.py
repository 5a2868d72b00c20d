"""The machinery of the conformance kit: results, the recorder and the context a check runs in."""

from __future__ import annotations

import inspect
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

from sphkit.contract.components import Component
from sphkit.contract.registry import Registry, build_registry
from sphkit.testing import kernels as km

#: Hypothesis examples per cloud-based check, unless ``check(max_examples=...)`` says otherwise.
DEFAULT_EXAMPLES = 15
#: Allowed deviation of an observed integrator order from the declared one.
ORDER_TOL = 0.3
#: Largest viscous acceleration of a rigid motion, relative to that of a random velocity
#: field of the same speed (round-off grows with the conditioning of corrected gradients).
RIGID_TOL = 1e-7

#: The optional class attributes the kit reads (documented in the module docstring).
DECLARATIONS = ("examples", "consistency_order", "requires_before", "vanishes_for", "separable_order")

#: Reference components the behavioural checks are assembled with (category, name, params).
BENCH_KERNEL = ("kernel", "cubic_spline", {})
BENCH_EOS = ("eos", "tait", {"c0": 10.0})

# -- results -------------------------------------------------------------------------


@dataclass(frozen=True)
class CheckResult:
    """The outcome of one check.

    Attributes
    ----------
    check
        Dotted name, e.g. ``"kernel.mass"`` or ``"structure.params_forbid_unknown_keys"``.
    passed
        Whether it passed.
    message
        Why it failed (empty when it passed).
    dim
        The dimension it ran in, if it depends on one.
    example
        Index into the component's ``examples``, if it depends on the parameters.
    """

    check: str
    passed: bool
    message: str = ""
    dim: int | None = None
    example: int | None = None

    @property
    def label(self) -> str:
        parts = [self.check]
        if self.dim is not None:
            parts.append(f"{self.dim}d")
        if self.example is not None:
            parts.append(f"example {self.example}")
        return " ".join(parts)


@dataclass
class Report:
    """Every check run on one component."""

    component: type[Component]
    results: list[CheckResult] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return all(r.passed for r in self.results)

    @property
    def failures(self) -> list[CheckResult]:
        return [r for r in self.results if not r.passed]

    def names(self) -> list[str]:
        """The distinct check names that ran."""
        return sorted({r.check for r in self.results})

    def __str__(self) -> str:
        cls = self.component
        title = f"{getattr(cls, 'category', '?')} {getattr(cls, 'name', cls.__name__)!r} ({cls.__module__}.{cls.__qualname__})"
        n_fail = len(self.failures)
        lines = [f"{title}: {len(self.results) - n_fail} passed, {n_fail} failed"]
        for r in self.results:
            lines.append(f"  {'PASS' if r.passed else 'FAIL'}  {r.label}")
            if r.message:
                lines.extend(f"        {line}" for line in r.message.splitlines())
        return "\n".join(lines)


class Recorder:
    def __init__(self, report: Report):
        self.report = report

    def run(self, name: str, func: Callable[[], str | None], *, dim: int | None = None, example: int | None = None) -> bool:
        """Run one check; a check that passes may return a note (e.g. a measured residual)."""
        try:
            note = func()
        except AssertionError as exc:
            self.report.results.append(CheckResult(name, False, _message(exc), dim, example))
            return False
        except Exception as exc:  # noqa: BLE001 - a crashing check is a failed check, with its traceback
            tb = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__, limit=-3))
            text = f"raised {type(exc).__name__}: {exc}\n{tb.rstrip()}"
            self.report.results.append(CheckResult(name, False, text, dim, example))
            return False
        self.report.results.append(CheckResult(name, True, note if isinstance(note, str) else "", dim, example))
        return True


def _message(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    notes = [n for n in getattr(exc, "__notes__", []) if n.strip()]
    return "\n".join([text, *notes])


def require(condition: bool, message: str) -> None:
    if not condition:
        raise AssertionError(message)


@dataclass
class Context:
    rec: Recorder
    dims: tuple[int, ...] | None
    max_examples: int
    registry: Registry | None

    def dims_for(self, supported: Iterable[int]) -> list[int]:
        supported = list(supported)
        return [d for d in supported if self.dims is None or d in self.dims]

    def reg(self) -> Registry:
        if self.registry is None:
            self.registry = build_registry()
        return self.registry

    def create(self, spec: tuple[str, str, dict[str, Any]]) -> Component:
        category, name, params = spec
        return self.reg().create(category, name, params)

    def hypothesis(self, strategy: Any, body: Callable[[Any], None], at_most: int | None = None) -> None:
        """Run ``body`` on ``max_examples`` draws of ``strategy`` (one numba thread);
        ``at_most`` caps the draws (checks whose cases differ little between draws, e.g. a
        lattice in a random direction)."""
        from hypothesis import HealthCheck, given, settings

        examples = self.max_examples if at_most is None else max(1, min(self.max_examples, at_most))
        run = settings(
            settings.default,
            max_examples=examples,
            deadline=None,
            suppress_health_check=list(HealthCheck),
        )(given(strategy)(body))
        with km.numba_threads(1):
            run()



def overrides(cls: type, base: type, attr: str) -> bool:
    """Whether ``cls`` defines ``attr`` itself rather than inheriting ``base``'s."""
    mine = inspect.getattr_static(cls, attr, None)
    theirs = inspect.getattr_static(base, attr, None)
    return mine is not None and mine is not theirs
