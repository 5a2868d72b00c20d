"""The component model: what every registered piece of a scheme is.

A component is a class with four class attributes, ``name``, ``description``,
``reference`` and ``Params`` (a frozen pydantic model that forbids unknown keys),
and, per category, the methods of the category's base class below. An instance
holds validated parameters and nothing else; compiled functions are built from
it on demand, so a component has no hidden state.

The kind of a component (a pair or a stress viscosity, a particle or a force
wall, a kernel correction or a velocity filter) is its base class; the assembly
dispatches on the class, never on a string.

Fields. Every component declares the particle fields it reads, writes and adds
(:meth:`Component.fields`). The assembly allocates every added field once, in
the packed particle array, and derives what each stage of a rate evaluation
reads and writes from these declarations (``sphkit study explain`` prints them).

Compiled functions. The functions a component compiles are plain Python that
numba compiles (``sphkit.contract.jit.njit`` is applied for you when you return a plain
function). Every *pair function* takes the same leading arguments, in one order::

    term(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz)

``P`` is the packed particle array (a field's columns from ``ctx.off(name)``),
``(rx, ry, rz) = x_i - x_j`` (minimum image in periodic boxes), ``r`` its
length, ``h`` the smoothing length, ``w`` the (corrected) kernel value seen
from ``i`` and ``(gx, gy, gz)`` the pair gradient of the equation the term
enters (the formulation says which). Vectors always have three components;
the unused ones are zero.

Every compiled signature is a :class:`typing.Protocol` below (:class:`VectorPairTerm`,
:class:`ShapeFunction`, ...), and the base classes' methods are annotated with them: a
component whose functions are annotated is checked against the contract by mypy
(docs/plugin-guide.md, "Type checking").
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal, Protocol

from pydantic import BaseModel, ConfigDict, Field

if TYPE_CHECKING:
    import numpy as np

    from sphkit.contract.context import CompileContext, FormulationContext, Pair
    from sphkit.contract.integrate import System
    from sphkit.contract.scene import SceneSetup, StateView

#: The categories a component can belong to, in the order ``sphkit plugins list`` shows them.
CATEGORIES: tuple[str, ...] = (
    "kernel",
    "eos",
    "correction",
    "viscosity",
    "formulation",
    "integrator",
    "boundary",
    "body_force",
    "scene",
    "metric",
    "executor",
)

NAME_PATTERN = re.compile(r"^[a-z][a-z0-9]*(_[a-z0-9]+)*$")

# -- compiled signatures ---------------------------------------------------------------
#
# What the functions a component compiles take and return, as Protocols (a type checker
# holds a plain function to them; the arguments are positional, so their names are
# yours). ``P`` is the packed particle array ``[n, ncols]``, ``kd`` the kernel-correction
# data ``[n, width]``, ``offsets``/``indices`` a neighbour list in CSR form (particle
# ``i``'s neighbours are ``indices[offsets[i]:offsets[i + 1]]``), ``h`` the smoothing
# length; ``i``, ``j`` are rows of ``P``, every other scalar a float.


class ShapeFunction(Protocol):
    """``w(q) -> float``: a kernel's dimensionless shape, or its derivative ``dw/dq``, at ``q = r/h >= 0``."""

    def __call__(self, q: float, /) -> float: ...


class KernelFunction(Protocol):
    """``value(r, h) -> W`` or ``gradient_factor(r, h) -> F`` of a compiled kernel
    (:class:`sphkit.numerics.kernel_eval.CompiledKernel`), with ``grad_i W_ij = F (x_i - x_j)``."""

    def __call__(self, r: float, h: float, /) -> float: ...


class KernelValueAndGradient(Protocol):
    """``value_and_gradient(r, h) -> (W, F)``: a compiled kernel's value and gradient factor at once."""

    def __call__(self, r: float, h: float, /) -> tuple[float, float]: ...


class DensityFunction(Protocol):
    """``f(rho) -> float``: an equation of state's pressure, sound speed or specific internal energy."""

    def __call__(self, rho: float, /) -> float: ...


class EosState(Protocol):
    """``state(rho) -> (p, c)``: an equation of state's pressure and sound speed at once."""

    def __call__(self, rho: float, /) -> tuple[float, float]: ...


class CorrectionAccumulate(Protocol):
    """``accumulate(acc, w, gx, gy, gz, dx, dy, dz, vj) -> None``: add neighbour ``j``'s share
    to a kernel correction's sums ``acc`` (``float64[data_width]``), given the kernel value and
    gradient seen from ``i``, ``(dx, dy, dz) = r_j - r_i`` and ``vj = m_j / rho_j``."""

    def __call__(
        self, acc: np.ndarray, w: float, gx: float, gy: float, gz: float, dx: float, dy: float, dz: float, vj: float, /
    ) -> None: ...


class CorrectionFinalize(Protocol):
    """``finalize(acc, kd, i) -> fallbacks``: turn particle ``i``'s sums into its data in
    ``kd[i]``; 1 if it fell back (e.g. a singular matrix), else 0."""

    def __call__(self, acc: np.ndarray, kd: np.ndarray, i: int, /) -> int: ...


class CorrectionApply(Protocol):
    """``apply(kd, i, w, gx, gy, gz) -> (w, gx, gy, gz)``: a kernel value and gradient seen
    from ``i``, corrected."""

    def __call__(
        self, kd: np.ndarray, i: int, w: float, gx: float, gy: float, gz: float, /
    ) -> tuple[float, float, float, float]: ...


class CorrectionFromMoments(Protocol):
    """``from_moments(acc, mom) -> None``: a :class:`sphkit.numerics.chain.MomentCorrection`'s sums
    from the 16 moments of the kernel it sees (see ``compile_moments``)."""

    def __call__(self, acc: np.ndarray, mom: np.ndarray, /) -> None: ...


class VectorPairTerm(Protocol):
    """``term(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) -> (ax, ay, az)``: neighbour ``j``'s
    contribution to a vector rate of ``i`` (a pair viscosity's ``dv_i/dt``, a velocity
    filter's ``delta``), with ``(rx, ry, rz) = x_i - x_j``, its length ``r``, the (corrected)
    kernel value ``w`` and the pair gradient ``(gx, gy, gz)``, both seen from ``i``."""

    def __call__(
        self, i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        w: float, gx: float, gy: float, gz: float, /,
    ) -> tuple[float, float, float]: ...


class ScalarPairTerm(Protocol):
    """``term(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) -> float``: neighbour ``j``'s
    contribution to a scalar rate of ``i`` (a density term's ``drho_i/dt``); arguments as
    :class:`VectorPairTerm`'s."""

    def __call__(
        self, i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        w: float, gx: float, gy: float, gz: float, /,
    ) -> float: ...


class VectorPairTermBoth(Protocol):
    """``term(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz) -> (ax, ay, az, bx, by, bz)``:
    a vector pair term seen from both ends: ``i``'s value (kernel ``wi``, gradient ``g``),
    then ``j``'s (``wj``, ``(hx, hy, hz)``), equal to the one-sided term called from ``i``
    and from ``j`` (with the separation reversed)."""

    def __call__(
        self, i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float, /,
    ) -> tuple[float, float, float, float, float, float]: ...


class ScalarPairTermBoth(Protocol):
    """``term(i, j, P, rx, ry, rz, r, h, wi, gx, gy, gz, wj, hx, hy, hz) -> (a, b)``: a scalar
    pair term seen from both ends (as :class:`VectorPairTermBoth`)."""

    def __call__(
        self, i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float,
        wi: float, gx: float, gy: float, gz: float, wj: float, hx: float, hy: float, hz: float, /,
    ) -> tuple[float, float]: ...


class StressFunction(Protocol):
    """``stress(gradv, rho, tau) -> None``: fill one particle's viscous stress ``tau``
    (``float64[dim*dim]``, row-major) from its velocity gradient ``gradv[a*dim + b] = dv_a/dx_b``
    and its density."""

    def __call__(self, gradv: np.ndarray, rho: float, tau: np.ndarray, /) -> None: ...


class StateFunction(Protocol):
    """``apply(P, offsets, indices, kd, h) -> None``: an operation on the state with a fresh
    neighbour list (a state correction)."""

    def __call__(self, P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, kd: np.ndarray, h: float, /) -> None: ...


class PostStepFunction(Protocol):
    """``fix(P) -> None``: an operation on the state after every step, or once on the initial state."""

    def __call__(self, P: np.ndarray, /) -> None: ...


class WallStateFunction(Protocol):
    """``update(P, offsets, indices, h) -> None``: set the wall particles' state from their
    fluid neighbours (called from Python at the start of every rate evaluation)."""

    def __call__(self, P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float, /) -> None: ...


class MarkerForce(Protocol):
    """``accel(i, k, P, rx, ry, rz, r, h, W) -> (ax, ay, az)``: the acceleration of fluid
    particle ``i`` from wall marker ``k`` of the marker array ``W``, ``(rx, ry, rz) = x_i - x_k``."""

    def __call__(
        self, i: int, k: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float, W: np.ndarray, /
    ) -> tuple[float, float, float]: ...


class MarkerPotential(Protocol):
    """``phi(i, k, P, r, h, W) -> float``: the potential of a :class:`MarkerForce` per unit fluid mass [J/kg]."""

    def __call__(self, i: int, k: int, P: np.ndarray, r: float, h: float, W: np.ndarray, /) -> float: ...


class Separation(Protocol):
    """``separation(P, i, j) -> (rx, ry, rz, r)``: ``x_i - x_j`` (minimum image in periodic
    boxes) and its length."""

    def __call__(self, P: np.ndarray, i: int, j: int, /) -> tuple[float, float, float, float]: ...


class IsWall(Protocol):
    """``is_wall(P, i) -> bool``: whether particle ``i`` is a wall particle."""

    def __call__(self, P: np.ndarray, i: int, /) -> bool: ...


class KernelSum(Protocol):
    """``kernel_sum(P, offsets, indices, h, i) -> float``: ``sum_j m_j W_ij`` over particle ``i``'s neighbours."""

    def __call__(self, P: np.ndarray, offsets: np.ndarray, indices: np.ndarray, h: float, i: int, /) -> float: ...


class PairBody(Protocol):
    """``pair(P, i, j, q) -> to_i + to_j``: a formulation's contributions of one pair."""

    def __call__(self, P: np.ndarray, i: int, j: int, q: Pair, /) -> tuple[float, ...]: ...


class ParticleFunction(Protocol):
    """``prepare(P, i) -> None``: a per-particle step before the pairs."""

    def __call__(self, P: np.ndarray, i: int, /) -> None: ...


class FinishFunction(Protocol):
    """``finish(P, i, s) -> None``: turn a particle's sums ``s`` into rates, in place."""

    def __call__(self, P: np.ndarray, i: int, s: np.ndarray, /) -> None: ...


class AdvectionFunction(Protocol):
    """``advection(P, i) -> (ux, uy, uz)``: the velocity a particle moves with."""

    def __call__(self, P: np.ndarray, i: int, /) -> tuple[float, float, float]: ...


class StressWeights(Protocol):
    """``stress_weights(P, i, j) -> (ci, cj)``: the weights of the viscous stress in ``dv_i/dt``."""

    def __call__(self, P: np.ndarray, i: int, j: int, /) -> tuple[float, float]: ...


class PairGradientFunction(Protocol):
    """``gradient(q) -> (cx, cy, cz, ex, ey, ez)``: a declared pair gradient seen from ``i`` and from ``j``."""

    def __call__(self, q: Pair, /) -> tuple[float, float, float, float, float, float]: ...


class ParamsModel(BaseModel):
    """Base of every component parameter model: frozen, unknown keys rejected."""

    model_config = ConfigDict(extra="forbid", frozen=True)


class NoParams(ParamsModel):
    """The parameter model of a component that takes no parameters."""


#: The mark :func:`seed_field` puts in a field's ``json_schema_extra``.
SEED_MARK = "sphkit_seed"


def seed_field(default: int = 0, *, description: str = "random seed") -> Any:
    """A parameter that is a random seed: cases of a study that differ only in it are
    repetitions of one experiment (the report gives their mean and spread and decides
    claims over them). Any other swept parameter is an axis of the study: a coordinate in
    its tables, legends and Datasets. Declare a scene's seeds with it::

        seed: int = seed_field(0, description="random seed of the layout")
    """
    return Field(default, ge=0, description=description, json_schema_extra={SEED_MARK: True})


def is_seed_field(info: Any) -> bool:
    """Whether a pydantic ``FieldInfo`` was declared with :func:`seed_field`."""
    extra = getattr(info, "json_schema_extra", None)
    return isinstance(extra, Mapping) and bool(extra.get(SEED_MARK))


# -- fields -----------------------------------------------------------------------------


#: The fields every scheme has: ``x``, ``v`` and ``rho`` evolved; ``m``, ``p`` and ``c`` auxiliary.
STANDARD_FIELDS: tuple[str, ...] = ("x", "v", "rho", "m", "p", "c")


@dataclass(frozen=True)
class FieldSpec:
    """A particle field a component adds to the packed array.

    Attributes
    ----------
    name
        The field's name (``ctx.off(name)`` gives its first column).
    shape
        ``"scalar"`` (one column), ``"vector"`` (``dim``), ``"tensor"``
        (``dim * dim``, row-major) or a fixed number of columns.
    evolved
        Whether the integrator advances it (its rate sits in the same columns of ``R``).
    description
        What it holds, with its unit.
    """

    name: str
    shape: Literal["scalar", "vector", "tensor"] | int = "scalar"
    evolved: bool = False
    description: str = ""

    def width(self, dim: int) -> int:
        if isinstance(self.shape, int):
            return self.shape
        return {"scalar": 1, "vector": dim, "tensor": dim * dim}[self.shape]


def rate(name: str) -> str:
    """The name of an evolved field's rate in declarations: ``rate("v") == "dv/dt"``."""
    return f"d{name}/dt"


@dataclass(frozen=True)
class Fields:
    """What a component does with particle fields.

    Attributes
    ----------
    reads
        Fields it reads (of any particle); ``"kd"`` is the kernel-correction data.
    writes
        Fields it writes, and rates it writes (``rate("v")``).
    adds
        Fields it adds to the packed array (allocated once by the assembly).
    """

    reads: tuple[str, ...] = ()
    writes: tuple[str, ...] = ()
    adds: tuple[FieldSpec, ...] = ()

    def __or__(self, other: Fields) -> Fields:
        def union(a: Sequence[str], b: Sequence[str]) -> tuple[str, ...]:
            return tuple(dict.fromkeys([*a, *b]))

        adds = {f.name: f for f in (*self.adds, *other.adds)}
        return Fields(union(self.reads, other.reads), union(self.writes, other.writes), tuple(adds.values()))


# -- the component base --------------------------------------------------------------------


class Component:
    """Base of every registered component.

    Subclasses set the class attributes below. ``category`` is set by the
    category base class (:class:`Kernel`, :class:`EquationOfState`, ...).
    """

    category: ClassVar[str]
    name: ClassVar[str]
    description: ClassVar[str]
    reference: ClassVar[str]
    Params: ClassVar[type[ParamsModel]] = NoParams
    #: Parameter sets the conformance kit checks the component with (needed when
    #: ``Params`` has required fields).
    examples: ClassVar[tuple[Mapping[str, Any], ...]] = ({},)

    def __init__(self, params: ParamsModel | None = None, **values: Any) -> None:
        if params is not None and values:
            raise TypeError("pass either a Params instance or keyword values, not both")
        if params is None:
            params = self.Params(**values)
        elif not isinstance(params, self.Params):
            raise TypeError(f"{self.name}: expected {self.Params.__name__}, got {type(params).__name__}")
        self.params = params

    def fields(self, dim: int) -> Fields:
        """The particle fields this component reads, writes and adds in ``dim`` dimensions."""
        return Fields()

    def __repr__(self) -> str:
        values = ", ".join(f"{k}={v!r}" for k, v in self.params.model_dump().items())
        return f"{type(self).__name__}({values})"


# -- kernels ------------------------------------------------------------------


class Kernel(Component):
    """A radial smoothing kernel ``W(r, h) = sigma_d / h**d * w(r / h)``.

    Subclasses provide the dimensionless shape ``w(q)`` and its derivative
    ``dw/dq`` as scalar functions that numba can compile (plain Python
    arithmetic and ``math``), the support radius in units of ``h`` and the
    normalisation ``sigma_d`` that makes ``W`` integrate to one in ``d``
    dimensions.
    """

    category: ClassVar[str] = "kernel"
    #: The dimensions the kernel is defined (and normalised) for.
    dimensions: ClassVar[tuple[int, ...]] = (1, 2, 3)

    @property
    def support(self) -> float:
        """Radius of the support, in units of ``h``: ``w(q) = 0`` for ``q >= support``."""
        raise NotImplementedError

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        """Return ``(w, dwdq)`` for ``dim`` dimensions: scalar functions of ``q = r/h``,
        compilable by numba. Most kernels return the same pair for every dimension;
        Wendland functions differ by dimension."""
        raise NotImplementedError

    def normalisation(self, dim: int) -> float:
        """Return ``sigma_d`` such that the integral of ``sigma_d w(|x|)`` over R^d is one."""
        raise NotImplementedError

    def truncation_mass(self, dim: int) -> float:
        """Mass missing from the integral of ``W`` because the kernel is cut at its
        support (zero for compactly supported kernels; a truncated Gaussian's tail)."""
        return 0.0


# -- equations of state -------------------------------------------------------


class EquationOfState(Component):
    """A barotropic equation of state: pressure and sound speed from density.

    ``functions(rho0)`` returns ``(pressure, sound_speed)``, scalar functions of
    the density compilable by numba, for a fluid of reference density ``rho0``
    (which comes from the scene, so that it is stated once).
    ``internal_energy(rho0)`` returns the specific internal energy
    ``e(rho) = int_{rho0}^{rho} p(s)/s^2 ds`` [J/kg], so that
    ``de/dt = (p/rho^2) drho/dt`` and the total energy of a scheme is
    ``sum_i m_i (|v_i|^2/2 + e(rho_i))``.
    """

    category: ClassVar[str] = "eos"

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("rho",), writes=("p", "c"))

    def functions(self, rho0: float) -> tuple[DensityFunction, DensityFunction]:
        raise NotImplementedError

    def state_function(self, rho0: float) -> EosState | None:
        """Optionally, ``state(rho) -> (p, c)`` in one function (sharing the work of the
        two, e.g. a logarithm), equal to ``functions``' pair; ``None``: sphkit calls both
        (the conformance kit checks a given one against them)."""
        return None

    def internal_energy(self, rho0: float) -> DensityFunction:
        """``e(rho)``, the specific internal energy, zero at ``rho0``, with ``de/drho = p/rho^2``
        (background pressure included). A closed form where there is one."""
        raise NotImplementedError

    def reference_sound_speed(self, rho0: float) -> float:
        """Sound speed at the reference density, ``c0`` (used by time-step control)."""
        raise NotImplementedError

    def background_pressure(self, rho0: float) -> float:
        """Pressure at ``rho = rho0``; zero unless the EOS adds a background pressure."""
        return 0.0

    def density(self, p: np.ndarray, rho0: float) -> np.ndarray:
        """The density at pressure ``p`` (array), the inverse of the EOS; used to start a
        scene from a pressure field (e.g. hydrostatic). Optional."""
        raise NotImplementedError(f"the EOS {self.name!r} has no inverse (density from pressure)")


# -- corrections ------------------------------------------------------------------


class Correction(Component):
    """Base of the ``correction`` category. A correction derives from one of the
    classes below; the class decides where the assembly places it."""

    category: ClassVar[str] = "correction"
    #: A short label of the correction's class, for listings (the class decides, not this).
    kind: ClassVar[str] = ""
    #: Names of the corrections that must come before this one in a scheme's list
    #: (checked when a scheme is assembled).
    requires_before: ClassVar[tuple[str, ...]] = ()


class KernelCorrection(Correction):
    """Modifies the kernel value and gradient seen from each particle.

    Corrections of this kind form a chain, in the order the scheme lists them.
    Before the rates are evaluated, one pre-pass per correction visits every
    particle ``i`` and its neighbours ``j`` (self included), giving
    ``accumulate`` the kernel value and gradient *as corrected by the earlier
    corrections of the chain*; ``finalize`` turns the sums into
    ``data_width(dim)`` numbers per particle stored in ``kd[i, offset:]``.
    ``apply`` then maps an (already partly corrected) kernel value and gradient
    seen from particle ``i`` to the corrected ones.

    ``compile(dim, offset)`` returns the three compiled functions
    (:class:`CorrectionAccumulate`, :class:`CorrectionFinalize`, :class:`CorrectionApply`)::

        accumulate(acc, w, gx, gy, gz, dx, dy, dz, vj) -> None
            # acc: float64[data_width] scratch, zeroed per particle;
            # (dx, dy, dz) = r_j - r_i; vj = m_j / rho_j
        finalize(acc, kd, i) -> int
            # write kd[i, offset:offset+width]; return 1 if particle i fell
            # back (e.g. a singular matrix), else 0
        apply(kd, i, w, gx, gy, gz) -> (w, gx, gy, gz)
    """

    kind: ClassVar[str] = "kernel"
    #: What the chain ending in this correction reproduces (checked by the conformance
    #: kit): 0 = constants (``sum_j V_j K*_ij = 1``, ``sum_j V_j grad K*_ij = 0``),
    #: 1 = also linear fields; ``None``: no promise.
    consistency_order: ClassVar[int | None] = None

    def data_width(self, dim: int) -> int:
        raise NotImplementedError

    def compile(self, dim: int, offset: int) -> tuple[CorrectionAccumulate, CorrectionFinalize, CorrectionApply]:
        raise NotImplementedError

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("x", "m", "rho"), writes=("kd",))


class VelocityFilter(Correction):
    """Adds a smoothing correction to the velocity that moves the particles
    (XSPH-like): ``v*_i = v_i + sum_j delta_ij``.

    ``compile(ctx)`` returns a vector pair term ``delta(i, j, P, rx, ry, rz, r,
    h, w, gx, gy, gz) -> (dx, dy, dz)`` with ``w`` the (corrected) kernel value
    seen from ``i``. Wall particles are never in the filter's sum and keep
    ``v* = v_wall``. The assembly sums the term inside the formulation's loop
    (into ``dx/dt``), or, when a component reads neighbours' ``vstar``, in a
    pass of its own that writes ``vstar``.
    """

    kind: ClassVar[str] = "velocity_filter"

    def compile(self, ctx: CompileContext) -> VectorPairTerm:
        raise NotImplementedError

    def compile_both(self, ctx: CompileContext) -> VectorPairTermBoth | None:
        """Optionally, the term seen from both ends of a pair in one function (see
        :class:`sphkit.contract.context.FormulationContext`, ``advection_pair``), sharing the
        arithmetic of the two ends; ``None`` (the default): sphkit calls the one-sided
        term from both ends."""
        return None

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("x", "v", "rho", "m"))


class DensityTerm(Correction):
    """Adds a scalar pair term to the continuity equation (density diffusion).

    ``compile(ctx)`` returns ``term(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz) -> float``,
    the contribution of neighbour ``j`` to ``drho_i/dt``, with ``(gx, gy, gz)``
    the kernel gradient the formulation's continuity equation uses. With walls,
    ``ctx.is_wall(P, i)`` tells wall particles from fluid particles.
    """

    kind: ClassVar[str] = "density_term"

    def compile(self, ctx: CompileContext) -> ScalarPairTerm:
        raise NotImplementedError

    def compile_both(self, ctx: CompileContext) -> ScalarPairTermBoth | None:
        """Optionally, the term seen from both ends of a pair in one function
        (``continuity_pair``); ``None``: sphkit calls the one-sided term twice."""
        return None

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("x", "rho", "m"))


class StateCorrection(Correction):
    """Corrects the particle state every ``every`` steps (Shepard density
    re-initialisation, particle shifting). ``compile(ctx)`` returns
    ``apply(P, offsets, indices, kd, h) -> None`` working on the fluid
    particles of ``P`` with a fresh neighbour list; scratch space it needs is a
    field it adds (:meth:`fields`), allocated once. ``every`` is read from the
    component's parameter ``every``."""

    kind: ClassVar[str] = "state"

    @property
    def every(self) -> int:
        return int(getattr(self.params, "every", 1))

    def compile(self, ctx: CompileContext) -> StateFunction:
        raise NotImplementedError


# -- viscosity -----------------------------------------------------------------------


#: The rigid motions a viscosity model can promise to leave untouched.
RIGID_MOTIONS: tuple[str, ...] = ("translation", "rotation")


class Viscosity(Component):
    """Base of the ``viscosity`` category; a model derives from :class:`Inviscid`,
    :class:`PairViscosity` or :class:`StressViscosity`."""

    category: ClassVar[str] = "viscosity"
    #: The rigid motions that give no viscous force (the conformance kit checks them).
    vanishes_for: ClassVar[tuple[str, ...]] = RIGID_MOTIONS

    def kinematic_viscosity(self, rho0: float) -> float | None:
        """The kinematic viscosity the model represents [m^2/s], if it has one."""
        return None

    def stability_viscosity(self, rho0: float) -> float | None:
        """The viscosity of the model's fastest-decaying mode, which the viscous time-step
        criterion ``dt <= C h^2 / nu`` must use (default: :meth:`kinematic_viscosity`; a
        term that also damps compression, ``nu (lap v + k grad div v)``, gives ``(1 + k) nu``)."""
        return self.kinematic_viscosity(rho0)


class Inviscid(Viscosity):
    """No viscous term: nothing is assembled."""


class PairViscosity(Viscosity):
    """A viscous pair term in the momentum equation.

    ``compile_pair(ctx)`` returns a vector pair term ``accel(i, j, P, rx, ry,
    rz, r, h, w, gx, gy, gz) -> (ax, ay, az)``, the contribution of neighbour
    ``j`` to ``dv_i/dt``, given the pair gradient ``(gx, gy, gz)`` the
    formulation uses for its pressure term.
    """

    def compile_pair(self, ctx: CompileContext) -> VectorPairTerm:
        raise NotImplementedError

    def compile_pair_both(self, ctx: CompileContext) -> VectorPairTermBoth | None:
        """Optionally, the term seen from both ends of a pair in one function
        (``momentum_pair``); ``None``: sphkit calls the one-sided term twice."""
        return None

    def fields(self, dim: int) -> Fields:
        return Fields(reads=("x", "v", "rho", "m", "c"))


class StressViscosity(Viscosity):
    """A viscous stress ``tau`` from the velocity gradient.

    ``compile_stress(ctx)`` returns ``stress(gradv, rho, tau) -> None`` filling
    the viscous stress ``tau`` (``float64[dim*dim]``, row-major) of one particle
    from its velocity gradient ``gradv[a*dim + b] = d v_a / d x_b``. The
    assembly adds the velocity gradient and the stress fields, and the formulation's
    loop adds the divergence of ``tau`` to the rate of ``v`` with the formulation's
    declared stress gradient and weights.
    """

    def compile_stress(self, ctx: CompileContext) -> StressFunction:
        raise NotImplementedError

    def fields(self, dim: int) -> Fields:
        return Fields(
            reads=("gradv", "rho"),
            writes=("tau",),
            adds=(FieldSpec("tau", "tensor", description="viscous stress, row-major [Pa]"),),
        )


# -- formulations -----------------------------------------------------------------------

#: The pair gradient an equation uses, from the corrected kernel gradients of a pair,
#: ``G_ij`` seen from ``i`` and ``G_ji`` seen from ``j``: ``"evaluation_point"`` gives ``i``
#: the gradient ``G_ij`` (and ``j`` its own ``G_ji``); ``"as_written"`` gives ``i`` the
#: paper's ``-G_ji`` (and ``j`` ``-G_ij``); ``"antisymmetric"`` gives ``i``
#: ``(G_ij - G_ji)/2`` and ``j`` its negative. Uncorrected, all three are ``grad_i W_ij``.
PairGradient = Literal["evaluation_point", "as_written", "antisymmetric"]


@dataclass(frozen=True)
class Sum:
    """A per-particle sum over the pairs that a formulation's pair body adds to.

    Attributes
    ----------
    name
        What it is, e.g. ``"dv"``; :meth:`sphkit.contract.context.FormulationContext.slot`
        gives its first element in a particle's sums.
    kind
        ``"scalar"`` (one element) or ``"vector"`` (three in the pair body's tuples,
        x, y, z, of which those beyond the scene's dimension are never read; ``dim``
        in a particle's sums).
    rate_of
        The evolved field whose rate the sum is (after the formulation's
        ``finish``), or ``None`` for a sum the formulation only reads in ``finish``.
    pairs
        Whether the pair body adds to it (``False``: a per-particle quantity that
        ``finish`` sets, e.g. ``drho/dt = -rho div v`` from the velocity gradient; the
        pair body's tuples then leave it out).
    """

    name: str
    kind: Literal["scalar", "vector"] = "scalar"
    rate_of: str | None = None
    pairs: bool = True

    @property
    def width(self) -> int:
        return 3 if self.kind == "vector" else 1


@dataclass(frozen=True)
class Equations:
    """What a formulation's pair body computes, and how the scheme's other terms join it.

    The framework builds the loop over the pairs. For every pair it calls the
    formulation's pair body and adds to the same sums the scheme's other pair terms:
    the pair viscosity and the viscous stress to the rate of ``v`` (with the
    ``momentum`` and ``stress`` pair gradients), the density terms to the rate of
    ``rho`` (with the ``continuity`` gradient), the velocity filters to the rate of
    ``x``. A formulation states which gradients its own equations use, so that the
    scheme's terms use the same ones (the energy balance of a formulation depends on it).

    Attributes
    ----------
    sums
        The formulation's sums, in the order its pair body returns them. There must be
        one that is the rate of ``v`` and one of ``rho``, and one for every evolved
        field the formulation adds.
    momentum
        The pair gradient the scheme's pair viscosity uses in ``dv/dt``.
    stress
        The pair gradient of the viscous stress ``(c_i tau_i + c_j tau_j) . gamma``
        (``None``: the ``momentum`` one); its weights are ``Physics.stress_weights``.
    stress_of
        ``"both"``: the stress of both ends enters, as above; ``"neighbour"``: only
        ``c_j tau_j . gamma`` (a stress-divergence form; ``c_i`` is not read).
    continuity
        The pair gradient the scheme's density terms use in ``drho/dt``.
    density_terms
        Where the scheme's density terms act: on every particle (``"all"``) or on
        wall particles only (``"walls"``: a formulation that does not evolve the
        fluid's density, e.g. EDAC).
    summation_density
        A field (added by the formulation) into which the framework writes the kernel
        sum of the masses, ``sum_j m_j W_ij`` (plain kernel, the particle itself
        included), before the pairs: the density of summation-density schemes.
    """

    sums: tuple[Sum, ...] = (Sum("dv", "vector", "v"), Sum("drho", "scalar", "rho"))
    momentum: PairGradient = "antisymmetric"
    stress: PairGradient | None = None
    stress_of: Literal["both", "neighbour"] = "both"
    continuity: PairGradient = "antisymmetric"
    density_terms: Literal["all", "walls"] = "all"
    summation_density: str | None = None

    def width(self, dim: int) -> int:
        """The number of elements of a particle's sums of the formulation in ``dim``
        dimensions (a vector sum has ``dim`` of them)."""
        return sum(s.width if s.kind == "scalar" else dim for s in self.sums)

    @property
    def pair_width(self) -> int:
        """The number of floats the pair body returns for each end of a pair (three per
        vector sum, whatever the dimension)."""
        return sum(s.width for s in self.sums if s.pairs)

    def slot(self, name: str, dim: int) -> int:
        """The first element of sum ``name`` in a particle's sums (``dim`` elements per vector)."""
        k = 0
        for s in self.sums:
            if s.name == name:
                return k
            k += 1 if s.kind == "scalar" else dim
        raise KeyError(f"no sum named {name!r}; the sums are {', '.join(s.name for s in self.sums)}")

    def rate_sum(self, field: str) -> Sum | None:
        """The sum that is the rate of ``field``, if any."""
        return next((s for s in self.sums if s.rate_of == field), None)


@dataclass(frozen=True)
class Physics:
    """A formulation's compiled physics: what it does per pair and per particle.

    Attributes
    ----------
    pair
        ``pair(P, i, j, q) -> to_i + to_j``: the pair's contributions to the sums of
        ``i`` and then of ``j``, one flat tuple of floats: ``to_i`` in the order and
        widths of :attr:`Equations.sums` (a vector sum is three floats; sums declared
        with ``pairs=False`` left out), then ``to_j``
        likewise (build the two and return ``to_i + to_j``; a tuple of two tuples
        trips numba's parallel analysis). ``q`` is the pair
        (:class:`sphkit.contract.context.Pair`: separation ``x_i - x_j``, distance, ``h``,
        kernel values and corrected gradients seen from both ends). Called once per
        pair (``i <= j``, the particle with itself included) or, in a gather loop,
        once per ordered pair with ``to_j`` discarded: it must not write to ``P``.
    prepare
        Optional ``prepare(P, i) -> None``, run for every particle before the pairs
        (per-particle quantities the pairs read, e.g. ``p / rho^2`` into a field the
        formulation adds).
    finish
        Optional ``finish(P, i, s) -> None``, run for every particle after the pairs:
        ``s`` is the particle's sums (a float array; :meth:`FormulationContext.slot`),
        which it may turn into rates in place (e.g. multiply a volume-weighted sum by
        ``rho_i``). The scheme's pair viscosity and stress are already in the rate of
        ``v``; the density terms and velocity filters are added after ``finish``.
    advection
        Optional ``advection(P, i) -> (ux, uy, uz)``: the velocity a particle moves
        with, before the velocity filters summed in the loop (default: the filtered
        velocity ``vstar``, ``v`` itself without a filter pass).
    stress_weights
        Optional ``stress_weights(P, i, j) -> (ci, cj)``: the weights of the viscous
        stress in ``dv_i/dt``, ``(ci tau_i + cj tau_j) . gamma_ij`` (default
        ``m_j / rho_i^2`` and ``m_j / rho_j^2``, the symmetric form); ``j``'s are
        ``stress_weights(P, j, i)``.
    """

    pair: PairBody
    prepare: ParticleFunction | None = None
    finish: FinishFunction | None = None
    advection: AdvectionFunction | None = None
    stress_weights: StressWeights | None = None


class Formulation(Component):
    """The momentum and continuity equations of a scheme, as pair physics.

    A formulation says what one pair of particles contributes to the sums of its two
    ends (:meth:`compile` returns :class:`Physics`), which sums those are and which
    pair gradients its equations use (:meth:`equations`). The framework builds the
    loop over the pairs (each pair once, or a gather loop; serial or parallel), adds
    the scheme's other terms to the matching sums (pair viscosity and viscous stress
    to ``dv/dt``, density terms to ``drho/dt``, velocity filters to ``dx/dt``) and
    writes the rates, so a formulation cannot leave a term of the scheme out, and
    ``sphkit study explain`` says what the loop contains.

    A formulation declares its fields (:meth:`fields`: what it reads, and the fields
    it adds; add an evolved field to evolve a quantity of your own, with a sum that is
    its rate), what it conserves (linear momentum, :meth:`conserves_momentum`; energy,
    :meth:`conserves_energy`) and whether it dissipates (:meth:`dissipates`). The
    conformance kit checks what is declared, and the direction of the physics: a
    pressure gradient pushes towards low pressure, a dissipative formulation removes
    energy.
    """

    category: ClassVar[str] = "formulation"

    def fields(self, dim: int) -> Fields:
        """What the pair body, ``prepare`` and ``finish`` read, and the fields the formulation
        adds. The rates it writes follow from :meth:`equations`; list ``vstar`` only if the
        pairs read neighbours' filtered velocities (a velocity filter then runs in a pass
        of its own before the loop)."""
        return Fields(reads=("x", "v", "rho", "m", "p"))

    def equations(self, dim: int) -> Equations:
        """The sums the pair body adds to and the pair gradients of its equations."""
        return Equations()

    def compile(self, ctx: FormulationContext) -> Physics:
        """The compiled pair physics (:class:`Physics`)."""
        raise NotImplementedError

    def conserves_momentum(self, consistency_order: int | None) -> bool:
        """Whether ``sum_i m_i dv_i/dt = 0`` exactly (the pair forces cancel), when the kernel
        chain reproduces fields to ``consistency_order`` (``None``: the plain kernel)."""
        return False

    def conserves_energy(self, consistency_order: int | None) -> bool:
        """Whether the inviscid rates satisfy ``sum_i m_i v_i . dv_i/dt + sum_i m_i
        (p_i/rho_i^2) drho_i/dt = 0`` exactly, when the kernel chain reproduces
        fields to ``consistency_order`` (``None``: the plain kernel)."""
        return False

    def dissipates(self) -> bool:
        """Whether the formulation's own rates remove energy (a Riemann solver's
        dissipation, a pressure damping): the conformance kit then checks the sign of
        its energy rate, ``<= 0`` on every cloud and ``< 0`` on a compression."""
        return False

    def post_step(self, ctx: CompileContext) -> PostStepFunction | None:
        """An optional ``fix(P) -> None`` run after every step (e.g. to reset an
        auxiliary velocity of the formulation's own); :meth:`post_step_fields` says what
        it touches."""
        return None

    def post_step_fields(self, dim: int) -> Fields:
        """The fields :meth:`post_step`'s function reads and writes."""
        return Fields()

    def initialise(self, ctx: CompileContext) -> PostStepFunction | None:
        """An optional ``init(P) -> None`` run once on the initial state, before the first
        rate evaluation and after the scene's fields and the EOS's ``p`` and ``c`` are set:
        the place to give an added field its initial value (added fields start at zero).
        Not run again when a case resumes from a checkpoint."""
        return None


# -- integrators ------------------------------------------------------------------------


class Stepper(Protocol):
    """What an integrator's ``make_stepper`` returns: ``step(dt)`` advances the system (any
    object with that method; :class:`sphkit.contract.integrate.RungeKuttaStepper` and
    :class:`sphkit.contract.integrate.SplittingStepper` are two)."""

    def step(self, dt: float, /) -> None: ...


class Integrator(Component):
    """A time integrator. ``make_stepper(system)`` returns a :class:`Stepper`
    advancing ``system`` (a :class:`sphkit.contract.integrate.System`) by ``dt`` per
    ``step(dt)``. ``order`` is the order of accuracy it promises (tested)."""

    category: ClassVar[str] = "integrator"
    order: ClassVar[int]
    #: Rate evaluations per step (after the first step).
    evaluations_per_step: ClassVar[int] = 1
    #: The order on rates that depend on positions only, when it is higher than ``order``.
    separable_order: ClassVar[int | None] = None

    def make_stepper(self, system: System) -> Stepper:
        raise NotImplementedError


# -- scenes and metrics ----------------------------------------------------------------------


class Scene(Component):
    """A physical set-up: ``build()`` returns a :class:`sphkit.contract.scene.SceneSetup`."""

    category: ClassVar[str] = "scene"
    #: The number of space dimensions, when the scene has one fixed (checked against the
    #: kernel before building).
    dimension: ClassVar[int | None] = None

    def build(self) -> SceneSetup:
        raise NotImplementedError

    def estimate_particles(self) -> int | None:
        """The particle count without placing them (for memory checks), if cheap to know."""
        return None


class Metric(Component):
    """A diagnostic: ``compute(view, setup, t) -> dict[str, float]``.

    ``view`` is a :class:`sphkit.contract.scene.StateView` (named numpy arrays in the
    original particle order); ``setup`` the scene's
    :class:`sphkit.contract.scene.SceneSetup`, whose ``reference(t)`` gives the analytic
    or experimental values when the scene has them.
    """

    category: ClassVar[str] = "metric"

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        raise NotImplementedError

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        """Whole-run numbers from the recorded time series (every row holds this
        metric's columns), e.g. an error averaged over experimental data points.
        They go into ``metrics.json`` (``summary``), ``summary.csv`` and the report.
        Optional: the default is none."""
        return {}


# -- boundaries and body forces ----------------------------------------------------------


class Boundary(Component):
    """A solid-wall treatment for the wall particles a scene declares; derive from
    :class:`ParticleBoundary` or :class:`ForceBoundary`."""

    category: ClassVar[str] = "boundary"

    def post_step(self, ctx: CompileContext) -> PostStepFunction | None:
        """An optional ``fix(P) -> None`` run after every step (e.g. a density floor)."""
        return None

    def post_step_fields(self, dim: int) -> Fields:
        """The fields :meth:`post_step`'s function reads and writes (default: :meth:`fields`)."""
        return self.fields(dim)


class ParticleBoundary(Boundary):
    """Wall particles that join the fluid particles in every SPH sum (so kernel sums
    near a wall see a full support) with fixed positions and velocities; their
    density evolves by the continuity equation and their pressure pushes the fluid
    (dynamic boundary particles). The assembly adds the field ``kind`` (0 fluid,
    1 wall); ``ctx.is_wall(P, i)`` reads it, and, when a component reads it, the
    field ``vwall``: the velocity the scene prescribes for each wall particle (a
    lid, a sliding plate), constant in time.

    A boundary may instead *set* the wall particles' state from the fluid next to
    them at the start of every rate evaluation (:meth:`compile_wall_state`): the
    assembly runs that function right after the equation of state, before every
    other stage, so that kernel corrections, velocity gradients, stresses and the
    formulation's pair terms all see the walls' new pressure, density and velocity."""

    def slip(self) -> Literal["no_slip", "free_slip"]:
        """Whether fluid flowing along the wall is braked (``no_slip``: the wall particles'
        velocity is the wall's, or the fluid's reflected about it) or slides
        (``free_slip``); the conformance kit checks it by the viscous force on a plug flow."""
        return "no_slip"

    def compile_wall_state(
        self, ctx: CompileContext, gravity: tuple[float, float, float], eos_state: EosState
    ) -> WallStateFunction | None:
        """An optional ``update(P, offsets, indices, h) -> None``, called from Python
        (its loops compiled, e.g. with :func:`sphkit.contract.jit.njit_parallel`), that writes the wall
        particles' fields (those :meth:`fields` declares as written) from their fluid
        neighbours; ``gravity`` is the scheme's summed body force ``(gx, gy, gz)`` and
        ``eos_state(rho) -> (p, c)`` the compiled equation of state. ``None`` (the
        default): the walls keep their own state (dynamic boundary particles)."""
        return None


class ForceBoundary(Boundary):
    """Wall markers outside the SPH sums that push fluid particles away.

    ``compile_force(ctx)`` returns ``accel(i, k, P, rx, ry, rz, r, h, W) ->
    (ax, ay, az)``: the acceleration of fluid particle ``i`` from marker ``k``
    of the marker array ``W`` (columns: position, mass, spacing ratio), with
    ``(rx, ry, rz) = x_i - x_k``. ``potential(ctx)`` returns the matching
    ``phi(i, k, P, r, h, W) -> float`` [J/kg], the potential energy per unit
    fluid mass, with ``accel = -grad phi``; it enters the total energy.
    """

    def compile_force(self, ctx: CompileContext) -> MarkerForce:
        raise NotImplementedError

    def potential(self, ctx: CompileContext) -> MarkerPotential | None:
        """``phi(i, k, P, r, h, W)``, the potential of the force; ``None`` if it has none."""
        return None

    def marker_range(self, h: float) -> float:
        """Interaction range of a marker, in metres."""
        return 2.0 * h


class BodyForce(Component):
    """A body force per unit mass on the fluid particles: ``acceleration(dim)``
    returns a constant vector (e.g. gravity); its potential energy per unit mass
    is ``-g . x``. The assembly adds no stage when it is zero."""

    category: ClassVar[str] = "body_force"

    def acceleration(self, dim: int) -> tuple[float, ...]:
        raise NotImplementedError
