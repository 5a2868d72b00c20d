"""Conformance checks of viscosity models: dissipation (on random velocities, on a
uniform compression whose pairs all approach and on an expansion whose pairs all recede),
and no force for the rigid motions a model declares."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sphkit.contract.components import Inviscid, PairViscosity, Viscosity
from sphkit.testing.conformance._bench import probe
from sphkit.testing.conformance._framework import RIGID_TOL, Context, require


def viscosity_behaviour(ctx: Context, visc: Viscosity, example: int | None) -> None:
    def kinematic() -> None:
        nu = visc.kinematic_viscosity(1000.0)
        require(
            nu is None or (isinstance(nu, int | float) and math.isfinite(nu) and nu >= 0.0),
            f"kinematic_viscosity(1000) = {nu!r}; expected None or a finite number >= 0",
        )

    ctx.rec.run("viscosity.kinematic_viscosity", kinematic, example=example)
    if isinstance(visc, Inviscid):
        return
    vanishes = tuple(visc.vanishes_for)
    for dim in ctx.dims_for((2, 3)):
        ctx.rec.run(
            "viscosity.dissipates",
            lambda dim=dim: _viscosity_check(ctx, visc, dim, "dissipation"),
            dim=dim,
            example=example,
        )
        for motion in vanishes:
            ctx.rec.run(
                f"viscosity.zero_for_{motion}",
                lambda dim=dim, motion=motion: _viscosity_check(ctx, visc, dim, motion),
                dim=dim,
                example=example,
            )


def _viscous_acceleration(ctx: Context, visc: Viscosity, cloud: Any, v: np.ndarray) -> tuple[np.ndarray, Any]:
    """The viscous part of ``dv/dt``: the rates with ``visc`` less those without it (the
    pressure of a uniform density is zero only up to round-off in compiled loops)."""
    none = ctx.reg().create("viscosity", "none")
    if isinstance(visc, PairViscosity):
        probes = [probe(ctx, cloud, v, "symmetric", m, []) for m in (visc, none)]
    else:
        chain = [ctx.reg().create("correction", n) for n in ("kernel_renormalisation", "gradient_correction")]
        probes = [probe(ctx, cloud, v, "stress_divergence", m, chain) for m in (visc, none)]
    return probes[0].rate("v") - probes[1].rate("v"), probes[0]


def _viscosity_check(ctx: Context, visc: Viscosity, dim: int, what: str) -> None:
    from hypothesis import strategies as st

    from sphkit.testing.strategies import (
        cloud_specs,
        rigid_velocity,
        with_uniform_density,
    )

    def body(args: Any) -> None:
        spec, seed = args
        cloud = with_uniform_density(spec.build())
        rng = np.random.default_rng(seed)
        v = rng.normal(scale=2.0, size=cloud.x.shape)
        a, _ = _viscous_acceleration(ctx, visc, cloud, v)
        require(bool(np.all(np.isfinite(a))), "the viscous acceleration is not finite")
        if what == "dissipation":
            _dissipation(ctx, visc, cloud, v, a)
            return
        u = rng.normal(size=dim)
        omega = rng.normal(size=3) if what == "rotation" else np.zeros(3)
        if what == "translation":
            u_rigid = rigid_velocity(cloud, u, 0.0 if dim == 2 else np.zeros(3))
        else:
            u_rigid = rigid_velocity(cloud, 0.0 * u, omega[2] if dim == 2 else omega)
        # the size of a viscous acceleration for a random field of the same speed
        speed = float(np.sqrt(np.mean(np.sum(u_rigid**2, axis=1))))
        scale = float(np.abs(a).max()) * speed / float(np.sqrt(np.mean(np.sum(v**2, axis=1))))
        ar, rigid = _viscous_acceleration(ctx, visc, cloud, u_rigid)
        # a particle whose correction fell back has an inexact velocity gradient: judge those clear of one
        i, j = rigid.neighbours.to_pairs()
        tainted = np.zeros(cloud.n, dtype=bool)
        np.logical_or.at(tainted, i, rigid.fallbacks[j] > 0)
        err = float(np.abs(ar[~tainted]).max(initial=0.0))
        require(
            err <= RIGID_TOL * scale + 1e-300,
            f"rigid {what} gives a viscous acceleration {err:.3g} (a random field of the same speed: {scale:.3g})",
        )

    kinds = ("jittered", "uniform")
    strategy = st.tuples(cloud_specs(dims=(dim,), kinds=kinds, rho_noise=0.0), st.integers(0, 10_000))
    ctx.hypothesis(strategy, body)


#: A viscous acceleration below this fraction of that of a random field of the same speed
#: is none (the model does not act on the flow).
ACTS_TOL = 1e-9


def _dissipation(ctx: Context, visc: Viscosity, cloud: Any, v: np.ndarray, a: np.ndarray) -> None:
    """The viscous power ``sum m v.a <= 0`` on a random velocity field (``v``, ``a``), on a
    uniform compression (``v = -s (x - x_c)``: every pair approaching) and on a uniform
    expansion (every pair receding); where the model acts on the compression it removes
    energy there strictly, and a model that acts on the receding pairs of the expansion
    must act on the approaching pairs of the compression (Monaghan's switch reversed
    removes energy from expansions only)."""

    def power(v: np.ndarray, a: np.ndarray) -> tuple[float, float]:
        p = float(np.sum(cloud.m * np.einsum("ij,ij->i", v, a)))
        return p, float(np.sum(cloud.m * np.linalg.norm(v, axis=1) * np.linalg.norm(a, axis=1)))

    p, scale = power(v, a)
    require(p <= 1e-12 * scale, f"the viscous power sum m v.a = {p:.6g} > 0 on a random velocity field (scale {scale:.3g})")
    speed = float(np.sqrt(np.mean(np.sum(v**2, axis=1))))
    # an acceleration this small for a field of the random field's speed is no acceleration
    floor = ACTS_TOL * float(np.abs(a).max())
    centre = 0.5 * (cloud.x.min(axis=0) + cloud.x.max(axis=0))
    radial = cloud.x - centre
    radial *= speed / float(np.sqrt(np.mean(np.sum(radial**2, axis=1))))
    out = {}
    for what, u in (("compression (every pair approaching)", -radial), ("expansion (every pair receding)", radial)):
        au, _ = _viscous_acceleration(ctx, visc, cloud, u)
        require(bool(np.all(np.isfinite(au))), f"the viscous acceleration of a uniform {what} is not finite")
        pu, su = power(u, au)
        acts = float(np.abs(au).max()) > floor  # (a Newtonian stress has none on a 3D compression)
        if acts:
            require(pu <= 1e-12 * su, f"the viscous power sum m v.a = {pu:.6g} > 0 on a uniform {what} (scale {su:.3g})")
            require(
                pu < -1e-12 * su,
                f"the viscosity acts on a uniform {what} (max |a| = {np.abs(au).max():.3g}) but removes no energy "
                f"(sum m v.a = {pu:.3g}, scale {su:.3g})",
            )
        out[what] = (acts, pu)
    (c_acts, c_power), (e_acts, e_power) = out.values()
    require(
        c_acts or not e_acts,
        f"the viscosity acts on the receding pairs of a uniform expansion (sum m v.a = {e_power:.3g}) but not on the "
        f"approaching pairs of a compression (sum m v.a = {c_power:.3g}): is it applied to receding pairs instead "
        "of approaching ones? (Monaghan's Pi_ij acts where v_ij . r_ij < 0)",
    )
