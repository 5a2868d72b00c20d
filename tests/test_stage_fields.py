"""`study explain` is correct by construction: every stage of the shipped schemes reads and
writes exactly the fields the assembly lists for it (measured by perturbing each field)."""

from __future__ import annotations

import numpy as np
import pytest

from sphkit.engine.assembly import SchemeParts
from sphkit.contract.registry import build_registry
from sphkit.engine.stages import Buffers
from sphkit.testing.probe import RateProbe
from sphkit.testing.stagecheck import stage_discrepancies
from sphkit.testing.strategies import CloudSpec

REG = build_registry()

SCHEMES = {
    "standard (eq. 8 + XSPH pass)": ("symmetric", {}, ("monaghan_artificial", {"alpha": 0.1}), ("xsph",)),
    "standard, raw continuity (XSPH fused)": (
        "symmetric", {"continuity_velocity": "raw"}, ("monaghan_artificial", {"alpha": 0.1}), ("xsph",)
    ),
    "corrected (eq. 15)": (
        "stress_divergence", {}, ("newtonian", {"mu": 1.0}), ("kernel_renormalisation", "gradient_correction")
    ),
    "standard-corrected with density diffusion": (
        "symmetric", {}, ("monaghan_artificial", {"alpha": 0.1}),
        ("kernel_renormalisation", "gradient_correction", "density_diffusion"),
    ),
    "symmetric with a viscous stress and XSPH": ("symmetric", {}, ("newtonian", {"mu": 1.0}), ("xsph",)),
    "transport velocity with the Morris viscosity": ("transport_velocity", {}, ("morris_laminar", {"mu": 1.0}), ()),
    "transport velocity, all-pairs viscosity, hydrostatic diffusion, XSPH": (
        "transport_velocity", {"extra_stress": False}, ("monaghan_artificial", {"pairs": "all", "nu": 1.0}),
        ("xsph", "hydrostatic_density_diffusion"),
    ),
}


def _probe(name: str, dim: int = 2):
    formulation, fparams, (visc, vparams), corrections = SCHEMES[name]
    parts = SchemeParts(
        REG.create("kernel", "cubic_spline"),
        REG.create("eos", "tait", {"c0": 10.0}),
        REG.create("formulation", formulation, fparams),
        REG.create("viscosity", visc, vparams),
        [REG.create("correction", c) for c in corrections],
    )
    cloud = CloudSpec(dim, "jittered", 150, 1.5, 3).build()
    v = np.random.default_rng(3).normal(size=cloud.x.shape)
    return RateProbe(parts, cloud.x, v, cloud.rho, cloud.m, cloud.h, rho0=1000.0)


@pytest.mark.parametrize("name", list(SCHEMES))
def test_every_stage_touches_exactly_its_declared_fields(name):
    pr = _probe(name)
    problems = [p for stage in pr.pipeline.stages for p in stage_discrepancies(stage, pr.layout, pr.buffers)]
    assert not problems, "\n".join(problems)


def test_the_post_steps_touch_exactly_their_declared_fields():
    parts = SchemeParts(
        REG.create("kernel", "cubic_spline"),
        REG.create("eos", "tait", {"c0": 10.0}),
        REG.create("formulation", "symmetric"),
        REG.create("viscosity", "none"),
        [REG.create("correction", "shepard_reinit"), REG.create("correction", "particle_shifting", {"mach": 0.1})],
    )
    cloud = CloudSpec(2, "jittered", 150, 1.5, 4).build()
    v = np.random.default_rng(4).normal(size=cloud.x.shape)
    pr = RateProbe(parts, cloud.x, v, cloud.rho, cloud.m, cloud.h, rho0=1000.0)
    assert [p.name for p in pr.pipeline.post_steps] == ["shepard_reinit", "particle_shifting"]
    problems = [p for step in pr.pipeline.post_steps for p in stage_discrepancies(step, pr.layout, pr.buffers)]
    assert not problems, "\n".join(problems)


def test_the_transport_velocity_post_step_resets_only_its_own_field():
    """The formulation's after-step fix writes ``dv_transport`` (to zero) and nothing else, and
    the summation density writes the density. (The assembly lists a formulation's post-step
    with the formulation's whole declaration, which the contract has no way to narrow: so
    the check is on what it touches, not on the listing.)"""
    from sphkit.testing.stagecheck import measure_stage

    parts = SchemeParts(
        REG.create("kernel", "quintic_spline"),
        REG.create("eos", "linear", {"c0": 10.0}),
        REG.create("formulation", "transport_velocity"),
        REG.create("viscosity", "morris_laminar", {"mu": 1.0}),
        [REG.create("correction", "summation_density")],
    )
    cloud = CloudSpec(2, "jittered", 150, 1.5, 5).build()
    v = np.random.default_rng(5).normal(size=cloud.x.shape)
    pr = RateProbe(parts, cloud.x, v, cloud.rho, cloud.m, cloud.h, rho0=1000.0)
    steps = {p.name: p for p in pr.pipeline.post_steps}
    reset = steps["transport_velocity: after the step"]
    assert set(measure_stage(reset, pr.layout, pr.buffers).writes) == {"dv_transport"}
    summation = steps["summation_density"]
    assert not stage_discrepancies(summation, pr.layout, pr.buffers)
    pr.P[:, pr.layout["dv_transport"].slice] = 1.0
    reset.run(pr.buffers)
    assert not np.any(pr.P[:, pr.layout["dv_transport"].slice])


def test_the_measurement_sees_an_undeclared_read():
    """The check can fail: a stage that reads more than it lists is caught."""
    pr = _probe("corrected (eq. 15)")
    stage = next(s for s in pr.pipeline.stages if s.provider == "stress_divergence")
    lying = type(stage)(stage.name, stage.provider, stage.loop, tuple(r for r in stage.reads if r != "tau"), stage.writes, stage.run)
    problems = stage_discrepancies(lying, pr.layout, pr.buffers)
    assert any("reads ['tau'] but does not declare it" in p for p in problems), problems


def test_explain_lists_what_the_stress_divergence_loop_reads():
    pr = _probe("corrected (eq. 15)")
    stage = next(s for s in pr.pipeline.stages if s.provider == "stress_divergence")
    assert "c" not in stage.reads and set(stage.reads) == {"x", "v", "rho", "m", "p", "gradv", "tau", "kd"}
    assert isinstance(pr.buffers, Buffers)
