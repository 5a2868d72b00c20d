"""The conformance kit's physics checks: the direction of a formulation's pressure, the
sign of its dissipation and of its density diffusion, the scheme's terms as the framework
adds them, still water on walls. A correct Riemann-type formulation passes them; each of
three broken variants fails, with a message that names the physics.

Also: ``RateProbe`` with wall particles and gravity, the viscosity kit on approaching and
receding pairs, the density-term kit on an anti-diffusive term, and a formulation whose
``compile`` returns a loop (the old protocol) refused at assembly.

The registered components (the built-in formulations, ``edac`` of sphkit-extras, the
density terms, the viscosities) go through the whole kit, these checks included, in
``tests/test_conformance.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from sphkit import build_registry
from sphkit.engine.assembly import SchemeParts, assemble
from sphkit.contract.components import DensityTerm, Equations, Fields, Formulation, PairViscosity, Physics
from sphkit.contract.errors import ConfigError
from sphkit.contract.jit import njit
from sphkit.testing.conformance import Report, check
from sphkit.testing.probe import RateProbe

#: The new formulation checks (the names before any ``[chain]`` label).
PHYSICS = {
    "formulation.pressure_direction",
    "formulation.dissipation_sign",
    "formulation.density_smooths",
    "formulation.scheme_terms",
    "formulation.walls_rest",
}


@pytest.fixture(scope="module")
def registry():
    return build_registry()


def _base(name: str) -> str:
    return name.split(" [", 1)[0]


def _physics(report: Report) -> dict[str, list[str]]:
    """The failed physics checks, by name, with their messages."""
    out: dict[str, list[str]] = {}
    for r in report.failures:
        if _base(r.check) in PHYSICS:
            out.setdefault(_base(r.check), []).append(r.message)
    return out


def _ran(report: Report) -> set[str]:
    return {_base(r.check) for r in report.results}


# -- a Riemann-type formulation, and three ways to break it ---------------------------------------


class ZhaRiemann(Formulation):
    """Zhang, Hu & Adams (2017): the pair's interface pressure and velocity from a
    linearised Riemann problem along ``e = (x_j - x_i)/r`` with the low-dissipation limiter.

    ``u_L = v_i.e``, ``u_R = v_j.e``; ``P* = (rho_L p_R + rho_R p_L)/(rho_L + rho_R) + beta
    rho_bar (u_L - u_R)/2`` with ``beta = min(3 max(u_L - u_R, 0), c_bar)``; ``U* = (u_L +
    u_R)/2 + (p_L - p_R)/(2 rho_bar c_bar)``; ``dv_i/dt = -sum_j 2 m_j P*/(rho_i rho_j)
    gamma_ij`` and ``drho_i/dt = 2 rho_i sum_j (m_j/rho_j)(v_i - v*_ij).gamma_ij`` with
    ``v*_ij = U* e + ((v_i + v_j)/2 - (u_L + u_R)/2 e)``, ``gamma_ij`` the antisymmetric
    pair gradient."""

    name = "test_zha_riemann"
    description = "linearised Riemann solver with the low-dissipation limiter"
    reference = "Zhang, Hu & Adams (2017), J. Comput. Phys. 335, 605, doi:10.1016/j.jcp.2017.01.027"
    #: The sign of the pressure term (+1: -sum 2 m_j P* gamma / (rho_i rho_j)).
    pressure_sign = 1.0
    #: The sign of the pressure jump in U* (+1: (p_L - p_R)/(2 rho_bar c_bar), diffusive).
    jump_sign = 1.0
    #: The limiter on approaching pairs (max(u_L - u_R, 0)) or, broken, on receding ones.
    receding = False

    def fields(self, dim):
        return Fields(reads=("x", "v", "rho", "m", "p", "c"))

    def equations(self, dim):
        return Equations(momentum="antisymmetric", continuity="antisymmetric")

    def conserves_momentum(self, consistency_order):
        return True

    def dissipates(self):
        return True

    def compile(self, ctx):
        dim, gamma = ctx.dim, ctx.momentum_gradient
        ov, orho, om, op, oc = ctx.off("v"), ctx.off("rho"), ctx.off("m"), ctx.off("p"), ctx.off("c")
        sign_p, sign_jump = float(self.pressure_sign), float(self.jump_sign)
        receding = bool(self.receding)

        @njit(inline="always")
        def pair(P, i, j, q):
            cx, cy, cz, _ex, _ey, _ez = gamma(q)
            if q.r == 0.0:  # the particle with itself: gamma = 0
                z = (0.0, 0.0, 0.0, 0.0)
                return z + z
            rho_l, rho_r = P[i, orho], P[j, orho]
            p_l, p_r = P[i, op], P[j, op]
            m_i, m_j = P[i, om], P[j, om]
            rho_bar = 0.5 * (rho_l + rho_r)
            c_bar = 0.5 * (P[i, oc] + P[j, oc])
            # e = (x_j - x_i)/r = -(rx, ry, rz)/r
            ex, ey, ez = -q.rx / q.r, -q.ry / q.r, -q.rz / q.r
            vix, viy, viz = P[i, ov], P[i, ov + 1] if dim > 1 else 0.0, P[i, ov + 2] if dim > 2 else 0.0
            vjx, vjy, vjz = P[j, ov], P[j, ov + 1] if dim > 1 else 0.0, P[j, ov + 2] if dim > 2 else 0.0
            u_l = vix * ex + viy * ey + viz * ez
            u_r = vjx * ex + vjy * ey + vjz * ez
            jump = u_r - u_l if receding else u_l - u_r
            beta = min(3.0 * max(jump, 0.0), c_bar)
            p_star = (rho_l * p_r + rho_r * p_l) / (rho_l + rho_r) + beta * rho_bar * (u_l - u_r) / 2.0
            u_star = (u_l + u_r) / 2.0 + sign_jump * (p_l - p_r) / (2.0 * rho_bar * c_bar)
            # v* = U* e + (v_bar - u_bar e), the same for both ends
            shift = u_star - (u_l + u_r) / 2.0
            sx = 0.5 * (vix + vjx) + shift * ex
            sy = 0.5 * (viy + vjy) + shift * ey
            sz = 0.5 * (viz + vjz) + shift * ez
            f = -sign_p * 2.0 * p_star / (rho_l * rho_r)
            di = 2.0 * rho_l * m_j / rho_r * ((vix - sx) * cx + (viy - sy) * cy + (viz - sz) * cz)
            # seen from j: gamma_ji = -gamma_ij
            dj = -2.0 * rho_r * m_i / rho_l * ((vjx - sx) * cx + (vjy - sy) * cy + (vjz - sz) * cz)
            to_i = (m_j * f * cx, m_j * f * cy, m_j * f * cz, di)
            to_j = (-m_i * f * cx, -m_i * f * cy, -m_i * f * cz, dj)
            return to_i + to_j

        return Physics(pair=pair)


class PullingRiemann(ZhaRiemann):
    """The pressure term's sign flipped: the pressure pulls towards high pressure."""

    name = "test_pulling_riemann"
    pressure_sign = -1.0


class AntiDiffusiveRiemann(ZhaRiemann):
    """The pressure jump of U* with the wrong sign: the continuity equation sharpens density."""

    name = "test_anti_diffusive_riemann"
    jump_sign = -1.0


class RecedingRiemann(ZhaRiemann):
    """The limiter's dissipation on receding pairs instead of approaching ones."""

    name = "test_receding_riemann"
    receding = True


@pytest.fixture(scope="module")
def zha(registry):
    return check(ZhaRiemann, registry=registry, max_examples=3)


def test_a_correct_riemann_formulation_passes_the_physics_checks(zha):
    assert {"formulation.pressure_direction", "formulation.dissipation_sign", "formulation.density_smooths",
            "formulation.scheme_terms", "formulation.walls_rest"} <= _ran(zha)
    assert _physics(zha) == {}, str(zha)
    assert zha.ok, str(zha)  # and the rest of the kit
    # the checks of a chain carry its label, those of walls the boundary's
    names = set(zha.names())
    assert {"formulation.pressure_direction [renormalisation + gradient correction]",
            "formulation.scheme_terms [kernel renormalisation]", "formulation.walls_rest [generalised_wall]"} <= names


def test_a_pressure_that_pulls_fails(registry):
    report = check(PullingRiemann, registry=registry, dims=(2,), max_examples=2)
    failed = _physics(report)
    assert "formulation.pressure_direction" in failed
    message = failed["formulation.pressure_direction"][0]
    assert "towards high pressure" in message and "sign of the pressure term" in message
    # pulling pressure turns the limiter's dissipation around too
    assert "adds energy" in failed["formulation.dissipation_sign"][0]


def test_an_anti_diffusive_continuity_fails(registry):
    report = check(AntiDiffusiveRiemann, registry=registry, dims=(2,), max_examples=2)
    failed = _physics(report)
    assert "formulation.density_smooths" in failed
    message = failed["formulation.density_smooths"][0]
    assert "towards high pressure" in message and "anti-diffusive" in message
    assert "formulation.pressure_direction" not in failed


def test_dissipation_on_receding_pairs_fails(registry):
    report = check(RecedingRiemann, registry=registry, dims=(2,), max_examples=2)
    failed = _physics(report)
    assert set(failed) == {"formulation.dissipation_sign"}, str(report)
    message = failed["formulation.dissipation_sign"][0]
    assert "pairs all approach it removes no energy" in message and "receding pairs" in message


def _run(check, *args):
    """One physics check on its own (the kit's recorder and context, two hypothesis draws)."""
    from sphkit.testing.conformance._framework import Context, Recorder

    report = Report(Formulation)
    ctx = Context(Recorder(report), None, 2, build_registry())
    ctx.rec.run("check", lambda: check(ctx, *args))
    return report


def test_the_scheme_terms_check_fails_a_framework_that_drops_the_viscosity(registry, monkeypatch):
    """The check compares the rates with the scheme's terms against the terms' own sums:
    a framework that no longer adds the pair viscosity to dv/dt fails it."""
    import dataclasses

    from sphkit.engine import assembly
    from sphkit.testing.conformance import physics

    real = assembly._scheme_terms

    def without_viscosity(*args, **kwargs):
        return dataclasses.replace(real(*args, **kwargs), momentum=None, momentum_pair=None)

    monkeypatch.setattr(assembly, "_scheme_terms", without_viscosity)
    monkeypatch.setattr(assembly, "_CACHE", {})
    report = _run(physics.scheme_terms, registry.create("formulation", "symmetric"), 2, [], None)
    assert not report.ok
    message = report.failures[0].message
    assert "pair viscosity monaghan_artificial" in message and "does not add it" in message


# -- RateProbe with walls and gravity ---------------------------------------------------------------


def _strip(registry, boundary="dynamic_boundary", g=1.0):
    dx = 0.1
    X, Y = np.meshgrid((np.arange(6) + 0.5) * dx, (np.arange(6) + 0.5) * dx, indexing="ij")
    Xw, Yw = np.meshgrid((np.arange(6) + 0.5) * dx, -(np.arange(4) + 0.5) * dx, indexing="ij")
    x = np.vstack((np.column_stack((X.ravel(), Y.ravel())), np.column_stack((Xw.ravel(), Yw.ravel()))))
    wall = np.arange(len(x)) >= X.size
    rho = np.full(len(x), 1000.0)
    parts = SchemeParts(
        registry.create("kernel", "cubic_spline"), registry.create("eos", "tait", {"c0": 10.0}),
        registry.create("formulation", "symmetric"), registry.create("viscosity", "none"), [],
        [registry.create("boundary", boundary)], [registry.create("body_force", "gravity", {"g": [0.0, -g]})],
    )
    return parts, x, wall, rho, dx


def test_rate_probe_places_wall_particles_and_gravity(registry):
    parts, x, wall, rho, dx = _strip(registry)
    v = np.zeros_like(x)
    v[wall, 0] = 0.3  # a wall sliding along itself
    pr = RateProbe(parts, x, v, rho, rho * dx * dx, 1.3 * dx, rho0=1000.0, periods=(0.6, 0.0, 0.0), wall=wall)
    assert np.array_equal(pr.field("kind"), wall.astype(float))
    assert np.array_equal(pr.fluid, ~wall)
    # uniform density, p = 0: the fluid falls freely, the walls stay
    a = pr.rate("v")
    assert np.allclose(a[~wall], [0.0, -1.0], atol=1e-9)
    assert np.all(a[wall] == 0.0) and np.all(pr.rate("x")[wall] == 0.0)
    # the energy rate is the fluid's: gravity's work on the resting fluid is zero
    rate, gross = pr.energy_rate()
    assert rate == 0.0


def test_rate_probe_fills_what_a_generalised_wall_reads(registry):
    parts, x, wall, rho, dx = _strip(registry, "generalised_wall")
    v = np.zeros_like(x)
    v[wall, 0] = 0.3
    pr = RateProbe(parts, x, v, rho, rho * dx * dx, 1.3 * dx, rho0=1000.0, periods=(0.6, 0.0, 0.0), wall=wall)
    assert np.allclose(pr.field("vwall")[wall], [0.3, 0.0])
    assert np.array_equal(pr.field("xwall")[wall], x[wall])
    # the wall state from a fluid at rest: 2 v_wall - 0 where the fluid reaches, v_wall deeper
    top = wall & (x[:, 1] > -dx)
    assert np.allclose(pr.field("v")[top], [0.6, 0.0])
    assert np.allclose(pr.field("v")[wall & (x[:, 1] < -3 * dx)], [0.3, 0.0])
    with pytest.raises(ValueError, match="wall_surface"):
        fit = SchemeParts(**{**parts.__dict__, "boundaries": [registry.create("boundary", "generalised_wall",
                                                                               {"velocity": "no_slip_fit"})]})
        RateProbe(fit, x, v, rho, rho * dx * dx, 1.3 * dx, rho0=1000.0, periods=(0.6, 0.0, 0.0), wall=wall)


def test_rate_probe_refuses_walls_without_a_particle_boundary(registry):
    parts, x, wall, rho, dx = _strip(registry, "repulsive_wall")
    with pytest.raises(ValueError, match="ParticleBoundary"):
        RateProbe(parts, x, np.zeros_like(x), rho, rho * dx * dx, 1.3 * dx, periods=(0.6, 0.0, 0.0), wall=wall)


# -- viscosities and density terms --------------------------------------------------------------


class _Monaghan(PairViscosity):
    """Monaghan's linear term, alpha = 1, on approaching pairs."""

    name = "test_monaghan"
    description = "Monaghan's linear artificial viscosity"
    reference = "Monaghan (1992), ARA&A 30, 543"
    receding = False

    def compile_pair(self, ctx):
        dim = ctx.dim
        ov, om, orho, oc = ctx.off("v"), ctx.off("m"), ctx.off("rho"), ctx.off("c")
        receding = self.receding

        def accel(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz):
            vr = (P[i, ov] - P[j, ov]) * rx
            if dim > 1:
                vr += (P[i, ov + 1] - P[j, ov + 1]) * ry
            if dim > 2:
                vr += (P[i, ov + 2] - P[j, ov + 2]) * rz
            if (vr <= 0.0) if receding else (vr >= 0.0):
                return 0.0, 0.0, 0.0
            mu = h * vr / (r * r + 0.01 * h * h)
            c = 0.5 * (P[i, oc] + P[j, oc])
            rho = 0.5 * (P[i, orho] + P[j, orho])
            # Pi = -c mu / rho_bar, a bulk viscosity along r_ij: it removes energy from any pair
            # it acts on, so the reversed switch passes a power check on random velocities
            f = -P[j, om] * (-c * mu) / rho
            return f * gx, f * gy, f * gz

        return accel


def test_a_monaghan_term_passes_the_viscosity_checks(registry):
    report = check(_Monaghan, registry=registry, dims=(2,), max_examples=3)
    assert report.ok, str(report)


def test_a_monaghan_term_on_receding_pairs_fails(registry):
    class Receding(_Monaghan):
        """The switch reversed: Pi_ij acts where v_ij . r_ij > 0 (and removes energy there)."""

        name = "test_monaghan_receding"
        receding = True

    report = check(Receding, registry=registry, dims=(2,), max_examples=3)
    failed = {r.check: r.message for r in report.failures}
    assert set(failed) == {"viscosity.dissipates"}, str(report)
    assert "receding" in failed["viscosity.dissipates"] and "approach" in failed["viscosity.dissipates"]


class _AntiDiffusion(DensityTerm):
    """Molteni-Colagrossi's term with its sign flipped: it sharpens density differences."""

    name = "test_anti_diffusion"
    description = "anti-diffusive density term"
    reference = "none"

    def fields(self, dim):
        return Fields(reads=("x", "rho", "m"))

    def compile(self, ctx):
        coef = -0.2 * float(ctx.c0)
        orho, om = ctx.off("rho"), ctx.off("m")

        def term(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz):
            rg = -(rx * gx + ry * gy + rz * gz)
            return coef * h * (P[j, orho] - P[i, orho]) * rg / (r * r + 0.01 * h * h) * P[j, om] / P[j, orho]

        return term


def test_an_anti_diffusive_density_term_fails(registry):
    report = check(_AntiDiffusion, registry=registry, dims=(2,), max_examples=3)
    failed = {r.check: r.message for r in report.failures}
    assert set(failed) == {"correction.density_smooths"}, str(report)
    assert "anti-diffusive" in failed["correction.density_smooths"]
    assert "test_anti_diffusion" in failed["correction.density_smooths"]


# -- the old protocol -----------------------------------------------------------------------------


def test_a_formulation_that_returns_a_loop_is_refused_at_assembly(registry):
    class Legacy(Formulation):
        """Compiles its own loop over the particles (the protocol before pair physics)."""

        name = "test_legacy_loop"
        description = "a loop of its own"
        reference = "none"

        def compile(self, ctx):
            def rates(P, R, offsets, indices, kd, h):
                R[:] = 0.0

            return rates

    parts = SchemeParts(
        registry.create("kernel", "cubic_spline"), registry.create("eos", "tait", {"c0": 10.0}), Legacy(),
        registry.create("viscosity", "none"),
    )
    with pytest.raises(ConfigError) as info:
        assemble(parts, 2, 1000.0)
    message = str(info.value)
    assert "test_legacy_loop" in message and "compile(ctx) returned function" in message
    assert "sphkit.contract.components.Physics" in message
