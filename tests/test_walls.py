"""Solid walls: fluid thrown at a wall stays inside the tank, and water at rest stays at rest.

Each boundary treatment is checked on coarse, short runs (a few hundred steps).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphkit.run.case import build_simulation
from sphkit.contract.scene import SceneSetup, Walls
from sphkit.engine.simulation import Simulation
from sphkit.study import load_study_text
from sphkit_builtins.tanks import lattice_block, tank_walls

#: A tank study with one variant per boundary treatment; {scene} is filled in per test.
TANK_STUDY = """
study: walls
scene: {scene}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {{name: tait, c0: 40.0}}
  formulation: symmetric
  viscosity: {{name: monaghan_artificial, alpha: 0.1}}
  corrections: [density_diffusion]
  integrator: predictor_corrector
  timestep: {{mode: adaptive, cfl: 0.3}}
  boundaries: [dynamic_boundary]
  body_forces: [gravity]
variants:
  dynamic_boundary: {{}}
  repulsive_wall:
    boundaries: [{{name: repulsive_wall, strength: {strength}}}]
run: {{t_end: {t_end}}}
"""

BOUNDARIES = ("dynamic_boundary", "repulsive_wall")
#: Rows of wall particles per boundary treatment: three cover the kernel support of the
#: dynamic boundary's SPH sums; a repulsive wall needs one row of markers.
LAYERS = {"dynamic_boundary": 3, "repulsive_wall": 1}


def _case(registry, variant: str, scene: str, t_end: float, strength: float):
    study = load_study_text(TANK_STUDY.format(scene=scene, t_end=t_end, strength=strength), registry)
    return next(c for c in study.cases() if c.variant == variant)


def _thrown_block(velocity: tuple[float, float], layers: int, dx: float = 0.05) -> SceneSetup:
    """A 3 x 3 block of water in the middle of an empty 0.6 m x 0.6 m tank, thrown with ``velocity``."""
    x = lattice_block(0.225, 0.225, 3 * dx, 3 * dx, dx)
    w = tank_walls(0.6, 0.6, dx, layers)
    rho0 = 1000.0
    return SceneSetup(
        dim=2,
        x=x,
        v=np.tile(np.asarray(velocity, float), (len(x), 1)),
        rho=np.full(len(x), rho0),
        m=np.full(len(x), rho0 * dx * dx),
        spacing=dx,
        rho0=rho0,
        bounds=(np.array([0.0, 0.0]), np.array([0.6, math.inf])),
        walls=Walls(w, np.full(len(w), rho0 * dx * dx), np.full(len(w), rho0), dx),
    )


@pytest.mark.parametrize("boundary", BOUNDARIES)
@pytest.mark.parametrize("velocity", [(0.0, -4.0), (4.0, 0.0), (-4.0, -4.0)], ids=["down", "right", "corner"])
def test_fluid_thrown_at_a_wall_does_not_pass_it(registry, boundary, velocity):
    """A block thrown at 4 m/s (a tenth of c0, the fastest flow weakly compressible SPH
    allows; the speed of a 0.8 m fall) bounces off the floor, a side wall or the corner:
    the run completes, so the watchdog never found a fluid particle past a wall face.

    The repulsive wall has its default strength, K = 0.05 c0^2 = 80 m^2/s^2: it must be
    several times v^2 (at K = 0.01 c0^2 the block crosses the wall face, at 0.02 c0^2 a
    particle thrown at the corner escapes between the markers)."""
    template = build_simulation(_case(registry, boundary, "hydrostatic_tank", 0.15, 0.05), registry)
    setup = _thrown_block(velocity, LAYERS[boundary])
    sim = Simulation(setup, template.parts, template.integrator, 1.3, template.timestep, [])
    outcome = sim.run(0.15, [0.05, 0.1, 0.15])
    assert outcome.status == "completed", outcome.reason
    assert outcome.t == pytest.approx(0.15)
    for _, view in outcome.snapshots:
        assert view.x[:, 1].min() > 0.0 and view.x[:, 0].min() > 0.0 and view.x[:, 0].max() < 0.6
    # it did reach the wall: the block was turned back
    final = outcome.snapshots[-1][1]
    v0 = np.asarray(velocity)
    assert float(np.mean(final.v @ v0)) < 0.5 * float(v0 @ v0)


#: Tolerances of water at rest after 20 sound-crossing times (H / c0 = 25 ms) on a 10 x 10
#: lattice, per boundary: (largest speed over the second half of the run, in sqrt(g H);
#: bottom pressure error against rho0 g H; settling of the centre of mass, in dx).
#: Dynamic boundary particles give the fluid a full support and the column stays still.
#: Repulsive walls leave the support truncated: the symmetric pressure term pushes the bottom
#: row down by about 2 p / (rho dx), which the marker force balances only at some distance
#: from the wall; the column settles onto it and, this coarse, keeps sloshing at about
#: 0.3 sqrt(g H) (K = 0.01 c0^2 here; 0.0075-0.02 behave alike, 0.005 lets particles through).
REST_TOLERANCE = {"dynamic_boundary": (0.02, 0.05, 0.1), "repulsive_wall": (0.5, 0.25, 1.0)}


@pytest.mark.parametrize("boundary", BOUNDARIES)
def test_a_column_at_rest_stays_at_rest(registry, boundary):
    speed, pressure, drift = REST_TOLERANCE[boundary]
    scene = f"{{name: hydrostatic_tank, dx: 0.1, wall_layers: {LAYERS[boundary]}}}"
    sim = build_simulation(_case(registry, boundary, scene, 0.5, 0.01), registry)
    outcome = sim.run(0.5, [0.25, 0.5])
    assert outcome.status == "completed", outcome.reason
    last = outcome.series[-1]
    assert last["lost"] == 0
    assert max(r["v_max"] for r in outcome.series[len(outcome.series) // 2 :]) < speed
    assert abs(last["p_bottom_error"]) < pressure
    assert abs(last["drift"]) < drift


@pytest.mark.parametrize("continuity_velocity", ["filtered", "raw"], ids=["filter pass", "filter in the loop"])
def test_xsph_leaves_the_wall_particles_out(registry, continuity_velocity):
    """Water at rest beside walls that carry a (made-up) velocity: were the walls in the XSPH
    sum, the fluid next to them would be dragged along. The fluid's advection velocity stays
    exactly zero, and the walls keep v* = v_wall (the continuity equation reads it)."""
    text = TANK_STUDY.format(scene="{name: hydrostatic_tank, dx: 0.1, wall_layers: 3}", t_end=0.01, strength=0.01)
    text = text.replace("corrections: [density_diffusion]", "corrections: [xsph]")
    text = text.replace("formulation: symmetric", f"formulation: {{name: symmetric, continuity_velocity: {continuity_velocity}}}")
    case = next(c for c in load_study_text(text, registry).cases() if c.variant == "dynamic_boundary")
    sim = build_simulation(case, registry)
    lay = sim.layout
    walls = sim.P[:, lay.offset("kind")] != 0.0
    assert walls.any() and (~walls).any()
    sim.P[walls, lay["v"].slice] = (3.0, -2.0)
    sim.P[~walls, lay["v"].slice] = 0.0
    R = np.zeros_like(sim.system.R)
    sim._evaluate(R, 0.0)
    assert not np.any(R[~walls, lay["x"].slice]), "XSPH moved fluid at rest towards the walls' velocity"
    if continuity_velocity == "filtered":
        assert "vstar" in lay and lay.resolve("vstar") == "vstar"  # a pass of its own
        np.testing.assert_array_equal(sim.P[walls, lay["vstar"].slice], sim.P[walls, lay["v"].slice])
    # and the same walls do enter XSPH's partner, the continuity equation: the fluid next to
    # the moving walls sees them
    assert np.any(R[~walls, lay.offset("rho")] != 0.0)


def _rest_run(registry, boundary: str, corrections: str, wall: str = "") -> list[dict]:
    scene = f"{{name: hydrostatic_tank, dx: 0.1, wall_layers: {LAYERS[boundary]}}}"
    text = TANK_STUDY.format(scene=scene, t_end=0.5, strength=f"0.01{wall}")
    text = text.replace("corrections: [density_diffusion]", f"corrections: [{corrections}]")
    case = next(c for c in load_study_text(text, registry).cases() if c.variant == boundary)
    outcome = build_simulation(case, registry).run(0.5, [0.25, 0.5])
    assert outcome.status == "completed", outcome.reason
    return outcome.series


def test_the_hydrostatic_density_diffusion_keeps_the_pressure_profile(registry):
    """Molteni-Colagrossi diffusion flattens the hydrostatic density gradient: the column sinks
    and the bottom pressure falls by 3 % in 0.5 s on a 10 x 10 lattice. Diffusing the dynamic
    density only (Fourtakas et al. 2019), between fluid and wall particles too, keeps it
    within 1.5 % with no settling."""
    plain = _rest_run(registry, "dynamic_boundary", "density_diffusion")
    hydro = _rest_run(registry, "dynamic_boundary", "hydrostatic_density_diffusion")
    late = slice(len(hydro) // 2, None)
    assert plain[-1]["p_bottom_error"] < -0.02 and plain[-1]["drift"] < -0.005
    assert max(abs(r["p_bottom_error"]) for r in hydro[late]) < 0.015
    assert abs(hydro[-1]["drift"]) < 0.002
    assert max(r["v_max"] for r in hydro[late]) < 0.005


def test_the_dashpot_calms_the_repulsive_wall_but_it_still_does_not_hold_still_water(registry):
    """The repulsive wall's deficit next to the wall (see RepulsiveWall) makes the column
    rearrange at the start; undamped it sloshes at 0.3 sqrt(g H), with the dashpot at less
    than half of that. Neither holds the bottom pressure within 10 %."""
    undamped = _rest_run(registry, "repulsive_wall", "density_diffusion")
    damped = _rest_run(registry, "repulsive_wall", "hydrostatic_density_diffusion", ", damping: 2.0")
    late = slice(len(damped) // 2, None)
    v_undamped = max(r["v_max"] for r in undamped[late])
    v_damped = max(r["v_max"] for r in damped[late])
    assert v_undamped > 0.25 and v_damped < 0.4 * v_undamped
    assert max(abs(r["p_bottom_error"]) for r in damped[late]) > 0.1
