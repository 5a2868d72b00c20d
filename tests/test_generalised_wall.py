"""The generalised wall (Adami, Hu & Adams 2012): wall particles take pressure, density
and a no-slip velocity from the fluid next to them, and stay where they are."""

from __future__ import annotations

import numpy as np
import pytest

from sphkit.engine.assembly import SchemeParts
from sphkit.contract.errors import ConfigError
from sphkit.contract.registry import build_registry
from sphkit.contract.scene import SceneSetup, Walls
from sphkit.engine.simulation import Simulation
from sphkit.numerics.timestep import TimestepControl

REG = build_registry()
DX = 0.1
COLUMNS, ROWS, LAYERS = 20, 10, 4
SHEAR, LID = 2.0, 0.3  # u = LID + SHEAR y in the fluid; the wall slides at LID
G = 1.0


def _channel(velocity: str, surface: bool = True, visc: str = "morris_laminar") -> Simulation:
    X, Y = np.meshgrid((np.arange(COLUMNS) + 0.5) * DX, (np.arange(ROWS) + 0.5) * DX, indexing="ij")
    x = np.column_stack((X.ravel(), Y.ravel()))
    Xw, Yw = np.meshgrid((np.arange(COLUMNS) + 0.5) * DX, -(np.arange(LAYERS) + 0.5) * DX, indexing="ij")
    xw = np.column_stack((Xw.ravel(), Yw.ravel()))
    faces = xw.copy()
    faces[:, 1] = 0.0
    walls = Walls(
        xw, np.full(len(xw), DX * DX), np.ones(len(xw)), DX,
        v=np.tile([LID, 0.0], (len(xw), 1)), surface=faces if surface else None,
    )
    v = np.column_stack((LID + SHEAR * x[:, 1], np.zeros(len(x))))
    setup = SceneSetup(
        dim=2, x=x, v=v, rho=np.ones(len(x)), m=np.full(len(x), DX * DX), spacing=DX, rho0=1.0,
        periods=(COLUMNS * DX, 0.0, 0.0), walls=walls,
    )
    params = {"mu": 0.01} if visc == "morris_laminar" else {"pairs": "all", "nu": 0.01}
    parts = SchemeParts(
        REG.create("kernel", "cubic_spline"),
        REG.create("eos", "linear", {"c0": 10.0}),
        REG.create("formulation", "symmetric"),
        REG.create("viscosity", visc, params),
        [],
        [REG.create("boundary", "generalised_wall", {"velocity": velocity})],
        [REG.create("body_force", "gravity", {"g": [0.0, -G]})],
    )
    return Simulation(setup, parts, REG.create("integrator", "predictor_corrector"), 1.3, TimestepControl())


def _evaluate(sim: Simulation) -> tuple[np.ndarray, np.ndarray]:
    R = np.zeros_like(sim.P)
    sim._evaluate(R, 0.0)
    return sim.P.copy(), R


def _rows(sim: Simulation, P: np.ndarray, wall: bool) -> dict[float, np.ndarray]:
    kind = P[:, sim.layout.offset("kind")] == (1.0 if wall else 0.0)
    y = np.round(P[kind, 1] / DX, 6)
    return {float(r): np.flatnonzero(kind)[y == r] for r in np.unique(y)}


def test_fitted_no_slip_continues_a_linear_profile_through_the_wall_velocity() -> None:
    sim = _channel("no_slip_fit")
    P, R = _evaluate(sim)
    u = P[:, sim.layout.offset("v")]
    for row, members in _rows(sim, P, wall=True).items():
        # every wall row, also those beyond the fluid's reach, on the line u = LID + SHEAR y
        assert np.allclose(u[members], LID + SHEAR * row * DX, atol=1e-9), row
    # so the viscous term next to the wall sees the linear profile: no shear force there (the
    # rows within the kernel's reach of the wall; the top rows are a free surface), against
    # the force scale nu SHEAR / dx that a wrong wall velocity gives (the regulariser's 2e-4)
    accel = R[:, sim.layout.offset("v")]
    near = np.concatenate([m for row, m in _rows(sim, P, wall=False).items() if row < 3.0])
    assert np.abs(accel[near]).max() < 2e-3 * 0.01 * SHEAR / DX
    shepard = _channel("no_slip")
    P2, R2 = _evaluate(shepard)
    assert np.abs(R2[near, shepard.layout.offset("v")]).max() > 5.0 * np.abs(accel[near]).max()


def test_shepard_no_slip_reflects_the_fluid_about_the_wall_velocity() -> None:
    sim = _channel("no_slip")
    P, _ = _evaluate(sim)
    u = P[:, sim.layout.offset("v")]
    first = _rows(sim, P, wall=True)[-0.5]
    # the fluid above moves faster than the wall: the wall particles carry less than the wall
    assert np.all(u[first] < LID)
    # Adami et al.'s v_w = 2 v_wall - v~ with v~ the fluid's Shepard mean, 1-2 spacings up
    assert np.all((u[first] > LID - SHEAR * 2.0 * DX) & (u[first] < LID - SHEAR * 0.5 * DX))


def test_free_slip_gives_the_wall_the_fluid_velocity() -> None:
    sim = _channel("free_slip")
    P, _ = _evaluate(sim)
    u = P[:, sim.layout.offset("v")]
    first = _rows(sim, P, wall=True)[-0.5]
    assert np.all(u[first] > LID)


def test_wall_pressure_is_the_fluid_pressure_extrapolated_hydrostatically() -> None:
    sim = _channel("no_slip_fit")
    lay = sim.layout
    kind = sim.P[:, lay.offset("kind")] == 1.0
    # the fluid in hydrostatic equilibrium: p = rho0 g (H - y); densities from the linear EOS
    H = ROWS * DX
    sim.P[~kind, lay.offset("rho")] = 1.0 + G * (H - sim.P[~kind, 1]) / 100.0
    P, R = _evaluate(sim)
    p = P[:, lay.offset("p")]
    first = _rows(sim, P, wall=True)[-0.5]
    # p_w = sum (p_f + rho_f g (y_f - y_w)) W / sum W: the hydrostatic value at the wall row, to the
    # density variation (1 %) that the extrapolation's rho_f carries
    assert np.allclose(p[first], G * (H + 0.5 * DX), rtol=0.02)
    # the densities are the EOS's inverse at that pressure
    assert np.allclose(P[first, lay.offset("rho")], 1.0 + p[first] / 100.0, rtol=1e-12)
    # and the wall holds the water up: the first fluid row is not pulled down through it
    bottom = _rows(sim, P, wall=False)[0.5]
    assert np.all(R[bottom, lay.offset("v") + 1] > -0.2 * G)


def test_wall_particles_stay_put_and_their_density_is_not_evolved() -> None:
    sim = _channel("no_slip_fit")
    lay = sim.layout
    kind = sim.P[:, lay.offset("kind")] == 1.0
    x0 = sim.P[kind, :2].copy()
    out = sim.run(0.02)
    assert out.status == "completed"
    assert np.array_equal(sim.P[kind, :2], x0)
    R = np.zeros_like(sim.P)
    sim._evaluate(R, sim.system.t)
    assert not np.any(R[kind, lay.offset("rho")])


def test_the_fitted_wall_needs_the_scenes_surface() -> None:
    with pytest.raises(ConfigError, match="surface"):
        _channel("no_slip_fit", surface=False)


def test_explain_shows_the_wall_state_before_every_other_stage() -> None:
    sim = _channel("no_slip_fit")
    names = [s.name for s in sim.pipeline.stages]
    assert names[0].startswith("equation of state") and names[1] == "wall state generalised_wall"
    assert "vwall" in sim.layout and "xwall" in sim.layout and "wall_offset" in sim.layout


def test_artificial_viscosity_on_all_pairs_limits_the_step_by_three_times_nu() -> None:
    morris = _channel("no_slip_fit")
    artificial = _channel("no_slip_fit", visc="monaghan_artificial")
    assert morris.nu == pytest.approx(0.01) and artificial.nu == pytest.approx(0.03)
