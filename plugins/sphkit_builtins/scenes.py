"""Scenes: the elliptical water drop of Monaghan (1994) and Mosqueira et al. (2002)."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import Scene, seed_field
from sphkit.contract.scene import ReportHints, SceneSetup


class RandomLayout(ParamsModel):
    kind: Literal["random"] = "random"
    n: int = Field(1308, ge=16, le=50_000_000, description="number of particles")
    seed: int = seed_field(0, description="random seed of the layout")
    min_separation: float = Field(
        0.0,
        ge=0.0,
        lt=0.9,
        allow_inf_nan=False,
        description="reject points closer than this fraction of the mean spacing (0: plain uniform random)",
    )


class LatticeLayout(ParamsModel):
    kind: Literal["lattice"] = "lattice"
    dx: float = Field(0.025, gt=0.0, le=0.5, allow_inf_nan=False, description="lattice spacing [m]")


Layout = Annotated[RandomLayout | LatticeLayout, Field(discriminator="kind")]


class EllipticalDropParams(ParamsModel):
    radius: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="initial radius [m]")
    omega: float = Field(100.0, allow_inf_nan=False, description="initial strain rate: v0 = (-omega x, omega y) [1/s]")
    rho0: float = Field(1000.0, gt=0.0, allow_inf_nan=False, description="density of the fluid [kg/m^3]")
    layout: Layout = Field(
        default_factory=lambda: RandomLayout.model_validate({}), description="particle placement: random or lattice"
    )


class EllipticalDrop(Scene):
    """A 2D circular drop of water stretched by the velocity field ``v0 = (-omega x, omega y)``.

    For an incompressible fluid the drop stays an ellipse with semi-axes ``a``
    (along x) and ``b = R^2/a`` (along y), with (Monaghan 1994)

    .. math::
        \\frac{dA}{dt} = A^2 \\frac{a^4 - R^4}{a^4 + R^4},\\qquad \\frac{da}{dt} = -aA,\\qquad
        A(0) = \\omega,\\ a(0) = R.

    Layouts: ``random`` (``n`` particles uniformly at random in the disk, the
    paper's 1308; optionally with a minimum separation) and ``lattice``
    (square lattice of spacing ``dx`` clipped to the disk, as PySPH's example:
    ``dx = 1/40`` gives 5025 particles). Each particle has mass
    ``rho0 * area / n`` (random) or ``rho0 dx^2`` (lattice).
    """

    name = "elliptical_drop"
    description = "Elliptical water drop: a circle stretched by a linear velocity field (analytic reference)"
    reference = (
        "Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034; Mosqueira et al. (2002), section 5"
    )
    Params = EllipticalDropParams
    params: EllipticalDropParams
    #: The scene is two-dimensional (the study checks its kernel against this before building).
    dimension = 2

    def estimate_particles(self) -> int:
        """The particle count, without placing them (``pi R^2 / dx^2`` for a lattice)."""
        lay = self.params.layout
        if isinstance(lay, LatticeLayout):
            return int(math.pi * (self.params.radius / lay.dx) ** 2) + 1
        return lay.n

    def build(self) -> SceneSetup:
        p = self.params
        R = p.radius
        lay = p.layout
        if isinstance(lay, LatticeLayout):
            x = _lattice_disk(R, lay.dx)
            spacing = lay.dx
            m = np.full(len(x), p.rho0 * lay.dx * lay.dx)
            summary = f"lattice dx = {lay.dx:g} m, {len(x)} particles"
        else:
            x = _random_disk(R, lay.n, lay.seed, lay.min_separation)
            spacing = math.sqrt(math.pi * R * R / lay.n)
            m = np.full(len(x), p.rho0 * math.pi * R * R / len(x))
            summary = f"random, {len(x)} particles, seed {lay.seed}" + (
                f", min separation {lay.min_separation:g} x spacing" if lay.min_separation else ""
            )
        v = np.column_stack((-p.omega * x[:, 0], p.omega * x[:, 1]))
        rho = np.full(len(x), p.rho0)
        omega = p.omega

        def reference(t: float) -> dict[str, float]:
            a, A = _semi_axis(omega, R, t)
            return {"a_exact": a, "b_exact": R * R / a, "A_exact": A}

        def outline(t: float) -> tuple[np.ndarray, np.ndarray]:
            a, _ = _semi_axis(omega, R, t)
            theta = np.linspace(0.0, 2.0 * np.pi, 241)
            return a * np.cos(theta), R * R / a * np.sin(theta)

        hints = ReportHints(
            # the Lagrangian map over all particles: neither the tip particles that set the
            # extents nor the rim's mass deficit that offsets the fit at t = 0 set it
            primary_error="ab_error_map",
            alternative_errors=("ab_error_extent", "ab_error_fit_rel"),
            convergence=(
                "ab_error_map_net",
                "ab_error_map_max",
                "ab_error_map_net_max",
                "ab_error_map_net_rms",
                "aspect_error_map",
                "noise_fraction",
            ),
            series=(
                ("error of ab: map, extents, fit since t = 0", ("ab_error_map", "ab_error_extent", "ab_error_fit_rel"), ()),
                (
                    "map error of ab, the volume change (the compressibility floor) and the map error beyond it",
                    ("ab_error_map", "volume_change", "ab_error_map_net"),
                    (),
                ),
                ("non-affine displacement, RMS [particle spacings]", ("nonaffine_rms",), ()),
                ("semi-axis b (along y) [m]", ("b", "b_map"), ("b_exact",)),
                ("semi-axis a (along x) [m]", ("a", "a_map"), ("a_exact",)),
                ("kinetic energy [J/m]", ("kinetic_energy",), ()),
                ("density range [rho0]", ("rho_min", "rho_max"), ()),
            ),
            outline=outline,
        )
        return SceneSetup(
            dim=2,
            x=x,
            v=v,
            rho=rho,
            m=m,
            spacing=spacing,
            rho0=p.rho0,
            reference=reference,
            default_metrics=("lagrangian_map", "semi_axes", "particle_noise", "kinetic_energy", "momentum", "density_range"),
            hints=hints,
            summary=summary,
        )


def _lattice_disk(R: float, dx: float) -> np.ndarray:
    """Square lattice through the origin, clipped to the closed disk of radius R."""
    k = int(math.floor(1.05 * R / dx + 1e-9))
    ax = dx * np.arange(-k, k + 1)
    X, Y = np.meshgrid(ax, ax, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    keep = np.sqrt(x * x + y * y) - R <= 1e-10
    return np.column_stack((x[keep], y[keep]))


def _random_disk(R: float, n: int, seed: int, min_sep: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    if min_sep <= 0.0:
        radii = R * np.sqrt(rng.random(n))
        angles = 2.0 * np.pi * rng.random(n)
        return np.column_stack((radii * np.cos(angles), radii * np.sin(angles)))
    # dart throwing on a cell grid: accept a point only if no accepted point is closer than d
    d = min_sep * math.sqrt(math.pi * R * R / n)
    cell = d / math.sqrt(2.0)
    ncell = int(math.ceil(2 * R / cell)) + 1
    grid = -np.ones((ncell, ncell), dtype=np.int64)
    pts = np.empty((n, 2))
    count = 0
    attempts = 0
    max_attempts = 2000 * n
    while count < n:
        attempts += 1
        if attempts > max_attempts:
            from sphkit.contract.errors import ConfigError, Problem

            raise ConfigError(
                [
                    Problem(
                        f"could not place {n} particles with min_separation {min_sep}: only {count} fit",
                        expected="a smaller min_separation (below about 0.7)",
                        found=str(min_sep),
                    )
                ]
            )
        r = R * math.sqrt(rng.random())
        th = 2.0 * math.pi * rng.random()
        px, py = r * math.cos(th), r * math.sin(th)
        ci, cj = int((px + R) / cell), int((py + R) / cell)
        ok = True
        for a in range(max(ci - 2, 0), min(ci + 3, ncell)):
            for b in range(max(cj - 2, 0), min(cj + 3, ncell)):
                q = grid[a, b]
                if q >= 0 and (pts[q, 0] - px) ** 2 + (pts[q, 1] - py) ** 2 < d * d:
                    ok = False
                    break
            if not ok:
                break
        if ok:
            pts[count] = (px, py)
            grid[ci, cj] = count
            count += 1
    return pts


@lru_cache(maxsize=16)
def _solution(omega: float, R: float) -> Any:
    def rhs(t: float, y: np.ndarray) -> list[float]:
        A, a = y
        a4, R4 = a**4, R**4
        return [A * A * (a4 - R4) / (a4 + R4), -a * A]

    from scipy.integrate import solve_ivp  # imported here: scipy.integrate costs 0.25 s of every start-up

    t_max = 50.0 / max(abs(omega), 1e-12)
    return solve_ivp(rhs, (0.0, t_max), [omega, R], method="DOP853", rtol=1e-12, atol=1e-14, dense_output=True)


def _semi_axis(omega: float, R: float, t: float) -> tuple[float, float]:
    """``(a, A)`` at time ``t`` from the incompressible ODE."""
    if t == 0.0:
        return R, omega
    sol = _solution(float(omega), float(R))
    A, a = sol.sol(t)
    return float(a), float(A)




class FluidBlockParams(ParamsModel):
    dim: int = Field(2, ge=1, le=3, description="number of space dimensions")
    n_side: int = Field(32, ge=2, le=20000, description="particles per side of the block")
    side: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="side length [m]")
    rho0: float = Field(1000.0, gt=0.0, allow_inf_nan=False, description="density [kg/m^3]")
    velocity: float = Field(1.0, ge=0.0, allow_inf_nan=False, description="amplitude of the random velocity field [m/s]")
    seed: int = seed_field(0, description="random seed of the velocities")


class FluidBlock(Scene):
    """A square (cube) block of fluid on a lattice with smooth random velocities, free
    surfaces all round: a scene of any size and dimension for scaling benchmarks.

    Velocities are a sum of a few random Fourier modes of amplitude ``velocity``
    (divergent and rotational), so every term of the equations is exercised.
    """

    name = "fluid_block"
    description = "A block of fluid with random smooth velocities, 1-3D, any size (benchmarks, tests)"
    reference = "sphkit's own test scene"
    Params = FluidBlockParams
    params: FluidBlockParams

    def build(self) -> SceneSetup:
        p = self.params
        dx = p.side / p.n_side
        axes = [(np.arange(p.n_side) + 0.5) * dx for _ in range(p.dim)]
        x = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, p.dim)
        rng = np.random.default_rng(p.seed)
        v = np.zeros_like(x)
        for _ in range(4):
            k = rng.integers(1, 4, size=p.dim) * 2 * np.pi / p.side
            phase = rng.uniform(0, 2 * np.pi)
            amp = rng.normal(size=p.dim)
            v += np.outer(np.sin(x @ k + phase), amp)
        v *= p.velocity / max(np.abs(v).max(), 1e-300)
        return SceneSetup(
            dim=p.dim,
            x=x,
            v=v,
            rho=np.full(len(x), p.rho0),
            m=np.full(len(x), p.rho0 * dx**p.dim),
            spacing=dx,
            rho0=p.rho0,
            default_metrics=("kinetic_energy", "momentum", "density_range", "particle_noise"),
            summary=f"{p.dim}D block, {len(x)} particles, dx = {dx:g} m",
        )


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(EllipticalDrop)
    registry.add(FluidBlock)
