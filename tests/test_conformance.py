"""Every registered component through the conformance kit, one test per category,
and the kit itself: it must fail components that break each contract.

The parametrisation is the one-liner the plugin guide gives to plugin authors.
"""

from __future__ import annotations

import math

import pytest
from pydantic import ConfigDict, Field

from sphkit import CATEGORIES, EquationOfState, Kernel, ParamsModel, build_registry
from sphkit.contract.components import Integrator, KernelCorrection, PairViscosity
from sphkit.contract.integrate import Splitting, SplittingStepper
from sphkit.testing.conformance import (
    Report,
    assert_conforms,
    check,
    checked_categories,
    conformance_entries,
    examples_of,
    parametrize,
)

STRUCTURE_ONLY = [c for c in CATEGORIES if c not in checked_categories()]


@parametrize("kernel")
def test_kernel(entry):
    assert_conforms(entry)


@parametrize("eos")
def test_eos(entry):
    assert_conforms(entry)


@parametrize("correction")
def test_correction(entry):
    assert_conforms(entry)


@parametrize("viscosity")
def test_viscosity(entry):
    assert_conforms(entry)


@parametrize("integrator")
def test_integrator(entry):
    assert_conforms(entry)


@parametrize("formulation")
def test_formulation(entry):
    assert_conforms(entry)


@parametrize("scene")
def test_scene(entry):
    assert_conforms(entry)


@parametrize("metric")
def test_metric(entry):
    assert_conforms(entry)


@parametrize("boundary")
def test_boundary(entry):
    assert_conforms(entry)


@pytest.mark.parametrize("entry", [p for c in STRUCTURE_ONLY for p in conformance_entries(c)])
def test_structure_of_the_other_categories(entry):
    assert_conforms(entry)


def test_every_builtin_is_parametrised():
    registry = build_registry()
    ids = {p.id for p in conformance_entries(registry=registry)}
    assert ids == {f"{e.category}-{e.name}" for e in registry.entries()}
    assert {p.values[0].name for p in conformance_entries("kernel", provider="sphkit")} >= {"cubic_spline", "gaussian"}
    assert conformance_entries("kernel", provider="no-such-distribution") == []


def test_the_kit_checks_what_each_category_promises():
    registry = build_registry()
    names = {e.name: check(e, registry=registry, dims=(2,), max_examples=2).names() for e in registry.entries()
             if e.name in ("wendland_c2", "tait", "gradient_correction", "xsph", "newtonian", "rk4")}
    assert {"kernel.mass", "kernel.second_moment_lattice", "kernel.support", "kernel.symmetry",
            "kernel.gradient_finite_difference"} <= set(names["wendland_c2"])
    assert {"eos.monotone", "eos.sound_speed_is_dp_drho", "eos.background_pressure",
            "eos.reference_sound_speed"} <= set(names["tait"])
    assert "correction.consistency_order_1" in names["gradient_correction"]
    assert "correction.velocity_filter_smooths" in names["xsph"]
    assert {"viscosity.dissipates", "viscosity.zero_for_translation", "viscosity.zero_for_rotation"} <= set(names["newtonian"])
    assert {"integrator.order", "integrator.evaluations_per_step"} <= set(names["rk4"])
    assert examples_of(registry.get("eos", "tait"))[0] == {"B": 285.714e6, "gamma": 7.0}


# -- the kit fails what breaks a contract -------------------------------------------------------


def _failed(report: Report) -> set[str]:
    return {r.check for r in report.failures}


def _w(q: float) -> float:
    return (1.0 + 3.0 * q) * (1.0 - q) ** 3 if q < 1.0 else 0.0


def _dwdq(q: float) -> float:
    return -12.0 * q * (1.0 - q) ** 2 if q < 1.0 else 0.0


def _dwdq_wrong(q: float) -> float:
    return -10.0 * q * (1.0 - q) ** 2 if q < 1.0 else 0.0


class _Lucy(Kernel):
    """Lucy's quartic, support h: a correct kernel to break."""

    name = "test_lucy"
    description = "Lucy quartic"
    reference = "Lucy (1977), Astron. J. 82, 1013"
    dimensions = (2,)

    @property
    def support(self) -> float:
        return 1.0

    def shape_functions(self, dim):
        return _w, _dwdq

    def normalisation(self, dim):
        return 5.0 / math.pi


def test_a_correct_kernel_passes():
    assert check(_Lucy).ok


def test_a_badly_normalised_kernel_fails_its_moments():
    class Heavy(_Lucy):
        """Twice too heavy."""

        def normalisation(self, dim):
            return 10.0 / math.pi

    assert {"kernel.mass", "kernel.second_moment"} <= _failed(check(Heavy))


def test_a_wrong_derivative_fails_the_finite_differences():
    class Steep(_Lucy):
        """dw/dq off by a factor."""

        def shape_functions(self, dim):
            return _w, _dwdq_wrong

    failed = _failed(check(Steep))
    assert {"kernel.dwdq_finite_difference", "kernel.gradient_finite_difference", "kernel.second_moment"} <= failed
    assert "kernel.mass" not in failed


class _BadEOSParams(ParamsModel):
    c0: float = Field(10.0, gt=0.0)


class _BadEOS(EquationOfState):
    """p = c0^2 (rho - rho0) with the sound speed off by 10 %."""

    name = "test_bad_eos"
    description = "wrong sound speed"
    reference = "none"
    Params = _BadEOSParams

    def reference_sound_speed(self, rho0):
        return self.params.c0

    def functions(self, rho0):
        if not (math.isfinite(rho0) and rho0 > 0):
            from sphkit import ConfigError, Problem

            raise ConfigError([Problem("bad rho0")])
        c2 = self.params.c0**2

        def pressure(rho):
            return c2 * (rho - rho0)

        def sound_speed(rho):
            return 1.1 * math.sqrt(c2)

        return pressure, sound_speed

    def internal_energy(self, rho0):
        c2 = self.params.c0**2

        def energy(rho):
            return c2 * (math.log(rho / rho0) + rho0 / rho - 1.0)

        return energy


def test_an_eos_whose_sound_speed_is_not_dp_drho_fails():
    failed = _failed(check(_BadEOS))
    assert {"eos.sound_speed_is_dp_drho", "eos.reference_sound_speed"} <= failed
    assert "eos.monotone" not in failed and "eos.background_pressure" not in failed


def test_required_parameters_need_examples():
    class NeedsC0Params(ParamsModel):
        c0: float = Field(gt=0.0)

    class NeedsC0(_BadEOS):
        """Requires c0."""

        name = "test_needs_c0"
        Params = NeedsC0Params

    report = check(NeedsC0)
    assert _failed(report) == {"structure.examples"}
    assert "examples = (" in report.failures[0].message


def test_an_open_or_mutable_parameter_model_fails_the_structure_checks():
    class Open(ParamsModel):
        model_config = ConfigDict(extra="allow")

    class Mutable(ParamsModel):
        model_config = ConfigDict(frozen=False)

    class OpenKernel(_Lucy):
        """Accepts anything."""

        Params = Open

    class MutableKernel(_Lucy):
        """Parameters can change."""

        Params = Mutable

    assert "structure.params_model" in _failed(check(OpenKernel))
    report = check(MutableKernel)
    assert "structure.params_model" in _failed(report) and "frozen" in str(report)


def test_a_missing_method_or_name_fails_the_structure_checks():
    class NoShape(Kernel):
        """Has no shape functions."""

        name = "No Shape"
        description = ""
        reference = "x"

        @property
        def support(self):
            return 2.0

        def normalisation(self, dim):
            return 1.0

    failed = _failed(check(NoShape))
    assert {"structure.name", "structure.description", "structure.methods"} <= failed


def test_a_correction_that_breaks_its_promise_fails():
    """The plain kernel (an identity correction) does not reproduce constants on a cloud."""

    class Identity(KernelCorrection):
        """Changes nothing, but claims zeroth-order consistency."""

        name = "test_identity"
        description = "identity"
        reference = "none"
        consistency_order = 0

        def data_width(self, dim):
            return 0

        def compile(self, dim, offset):
            def accumulate(acc, w, gx, gy, gz, dx, dy, dz, vj):
                pass

            def finalize(acc, kd, i):
                return 0

            def apply(kd, i, w, gx, gy, gz):
                return w, gx, gy, gz

            return accumulate, finalize, apply

    report = check(Identity, dims=(2,), max_examples=3)
    assert _failed(report) == {"correction.consistency_order_0"}


class _AntiParams(ParamsModel):
    nu: float = 1.0


class _AntiViscosity(PairViscosity):
    """A viscosity with the wrong sign: it feeds kinetic energy."""

    name = "test_anti_viscosity"
    description = "anti-dissipative"
    reference = "none"
    Params = _AntiParams
    vanishes_for = ("translation",)

    def compile_pair(self, ctx):
        nu = float(self.params.nu)
        dim = ctx.dim
        ov, om, orho = ctx.off("v"), ctx.off("m"), ctx.off("rho")

        def accel(i, j, P, rx, ry, rz, r, h, w, gx, gy, gz):
            rg = rx * gx + ry * gy + rz * gz
            f = -nu * P[j, om] / (P[i, orho] * P[j, orho]) * rg / (r * r + 0.01 * h * h)
            ax = f * (P[i, ov] - P[j, ov])
            ay = f * (P[i, ov + 1] - P[j, ov + 1]) if dim > 1 else 0.0
            az = f * (P[i, ov + 2] - P[j, ov + 2]) if dim > 2 else 0.0
            return ax, ay, az

        return accel


def test_an_anti_dissipative_viscosity_fails():
    report = check(_AntiViscosity, dims=(2,), max_examples=3)
    assert _failed(report) == {"viscosity.dissipates"}


def test_a_viscosity_that_claims_rotation_invariance_is_held_to_it():
    class Claims(_AntiViscosity):
        """The same pair term with the dissipative sign, claiming both rigid motions."""

        name = "test_claims_rotation"
        vanishes_for = ("translation", "rotation")
        examples = ({"nu": -1.0},)

    assert _failed(check(Claims, dims=(2,), max_examples=3)) == {"viscosity.zero_for_rotation"}


def test_an_integrator_is_held_to_its_order_and_its_cost():
    class Overclaimed(Integrator):
        """Leap-frog declared fourth order, at two evaluations a step."""

        name = "test_overclaimed"
        description = "leap-frog"
        reference = "none"
        order = 4
        evaluations_per_step = 2

        def make_stepper(self, system):
            return SplittingStepper(system, Splitting((("kick", 0.5), ("drift", 1.0), ("kick", 0.5))))

    failed = _failed(check(Overclaimed))
    assert failed == {"integrator.order", "integrator.separable_order", "integrator.evaluations_per_step"}


def test_an_instance_is_checked_with_its_own_parameters():
    tait = build_registry().create("eos", "tait", {"c0": 5.0, "gamma": 2.0})
    report = check(tait)
    assert report.ok
    assert {r.example for r in report.results if r.check.startswith("eos.")} == {None}


def test_a_report_reads_well():
    text = str(check(_BadEOS))
    assert text.startswith("eos 'test_bad_eos'")
    assert "FAIL  eos.sound_speed_is_dp_drho example 0" in text
    with pytest.raises(AssertionError, match="sound_speed_is_dp_drho"):
        assert_conforms(_BadEOS)
