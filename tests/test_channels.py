"""Channel flows: the exact start-up series of plane Poiseuille and Couette flow, the two
scenes, the ``channel_profile`` metric, and one short run of a tiny channel."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from sphkit import ConfigError
from sphkit.contract.scene import StateView
from sphkit_builtins.channels import (
    ChannelProfile,
    Couette,
    Poiseuille,
    channel_velocity,
    couette_velocity,
    poiseuille_velocity,
)

#: Morris, Fox & Zhu's channel: width [m], kinematic viscosity [m^2/s], body force [m/s^2], wall speed [m/s].
L, NU, F, U = 1.0e-3, 1.0e-6, 1.0e-4, 1.25e-5
U_MAX = F * L**2 / (8.0 * NU)
VISCOUS_TIME = L**2 / NU


def _poiseuille(y, t, **kw):
    return poiseuille_velocity(y, t, F, NU, L, **kw)


def _couette(y, t, **kw):
    return couette_velocity(y, t, U, NU, L, **kw)


FLOWS = {"poiseuille": (_poiseuille, U_MAX), "couette": (_couette, U)}


# -- the series --------------------------------------------------------------------------------


def test_the_series_settle_to_the_parabola_and_the_line():
    y = np.linspace(0.0, L, 41)
    t = 20.0 * VISCOUS_TIME
    np.testing.assert_allclose(_poiseuille(y, t), F / (2.0 * NU) * y * (L - y), rtol=0, atol=1e-14 * U_MAX)
    assert float(_poiseuille(0.5 * L, t)) == pytest.approx(U_MAX, rel=1e-14)
    assert U_MAX == pytest.approx(1.25e-5)  # Morris et al.'s u_max, Re = u_max L / nu = 0.0125
    np.testing.assert_allclose(_couette(y, t), U * y / L, rtol=0, atol=1e-14 * U)


@pytest.mark.parametrize("flow", FLOWS)
def test_the_series_start_from_rest_exactly(flow):
    velocity, _ = FLOWS[flow]
    y = np.linspace(0.0, L, 11).reshape(11, 1)
    for t in (0.0, -1.0):
        u = velocity(y, t)
        assert u.shape == (11, 1) and not np.any(u)
    assert velocity(0.5 * L, 0.0).shape == ()


def test_early_on_the_series_are_the_boundary_layers_of_an_impulsive_start():
    """At ``nu t = 1e-4 L^2`` the walls are felt within a few ``sqrt(nu t) = 0.01 L``: the
    middle of the Poiseuille channel accelerates freely (``u = F t``) and the Couette wall
    drags a Stokes layer ``U erfc(d / 2 sqrt(nu t))``, ``d`` the distance from it."""
    t = 1.0e-4 * VISCOUS_TIME
    middle = np.linspace(0.3 * L, 0.7 * L, 9)
    np.testing.assert_allclose(_poiseuille(middle, t), F * t, rtol=1e-12)
    d = np.linspace(0.0, 0.1 * L, 21)
    layer = U * np.array([math.erfc(di / (2.0 * math.sqrt(NU * t))) for di in d])
    np.testing.assert_allclose(_couette(L - d, t), layer, rtol=0, atol=1e-12 * U)


@pytest.mark.parametrize("tau", [0.003, 0.05, 0.3, 2.0])
@pytest.mark.parametrize("flow", FLOWS)
def test_the_series_solve_the_diffusion_equation(flow, tau):
    """``u_t = nu u_yy + F`` (``F = 0`` for Couette flow) by central differences in the
    inside of the channel, relative to the largest term."""
    velocity, _ = FLOWS[flow]
    force = F if flow == "poiseuille" else 0.0
    t = tau * VISCOUS_TIME
    y = np.linspace(0.02 * L, 0.98 * L, 49)
    dt, dy = 1.0e-4 * t, 2.0e-4 * L
    u_t = (velocity(y, t + dt) - velocity(y, t - dt)) / (2.0 * dt)
    u_yy = (velocity(y + dy, t) - 2.0 * velocity(y, t) + velocity(y - dy, t)) / dy**2
    # the largest term, and at least the velocity scale per viscous time (a steady flow's
    # u_t is zero, its u_yy round-off)
    scale = max(np.abs(u_t).max(), np.abs(NU * u_yy).max(), force, FLOWS[flow][1] / VISCOUS_TIME)
    assert np.abs(u_t - NU * u_yy - force).max() < 1e-5 * scale


@pytest.mark.parametrize("tau", [1e-4, 0.01, 1.0])
@pytest.mark.parametrize("flow", FLOWS)
def test_the_series_meet_the_walls_and_lose_nothing_to_the_cut(flow, tau):
    velocity, scale = FLOWS[flow]
    t = tau * VISCOUS_TIME
    top = U if flow == "couette" else 0.0
    assert abs(float(velocity(0.0, t))) < 1e-12 * scale
    assert abs(float(velocity(L, t)) - top) < 1e-12 * scale
    # the default cut against a series four times as long
    y = np.linspace(0.0, L, 101)
    needed = math.ceil(math.sqrt(math.log(1e14) / (math.pi**2 * tau)))
    np.testing.assert_allclose(velocity(y, t), velocity(y, t, terms=4 * needed + 1), rtol=0, atol=1e-13 * scale)


def test_both_drives_add_up_and_a_series_too_early_says_so():
    y = np.linspace(0.0, L, 17)
    t = 0.07 * VISCOUS_TIME
    both = channel_velocity(y, t, force=F, wall_speed=U, nu=NU, width=L)
    np.testing.assert_allclose(both, _poiseuille(y, t) + _couette(y, t), rtol=1e-15)
    with pytest.raises(ValueError, match="terms="):
        _couette(y, 1e-14 * VISCOUS_TIME)


# -- the scenes --------------------------------------------------------------------------------


def test_the_poiseuille_scene_is_a_periodic_lattice_between_wall_rows():
    scene = Poiseuille(n_across=10, wall_layers=3)
    setup = scene.build()
    dx = L / 10
    assert setup.spacing == pytest.approx(dx)
    spacings = 8  # 0.4 width is 4 spacings: raised to the fewest the neighbour search allows
    length = spacings * dx
    assert setup.n == 10 * spacings == scene.estimate_particles()
    assert setup.periods == pytest.approx((length, 0.0, 0.0))
    x, y = setup.x[:, 0], setup.x[:, 1]
    np.testing.assert_allclose(np.unique(np.round(y / dx - 0.5, 9)), np.arange(10))
    np.testing.assert_allclose(np.unique(np.round(x / dx - 0.5, 9)), np.arange(spacings))
    assert not np.any(setup.v) and np.all(setup.rho == 1000.0) and np.allclose(setup.m, 1000.0 * dx * dx)
    walls = setup.walls
    assert walls.n == 2 * 3 * spacings and walls.v is None and walls.spacing == pytest.approx(dx)
    rows = np.unique(np.round(walls.x[:, 1] / dx, 9))
    np.testing.assert_allclose(rows, [-2.5, -1.5, -0.5, 10.5, 11.5, 12.5])
    np.testing.assert_allclose(np.unique(np.round(walls.x[:, 0], 12)), np.unique(np.round(x, 12)))
    lower, upper = setup.bounds
    assert lower[1] == pytest.approx(-0.5 * dx) and upper[1] == pytest.approx(L + 0.5 * dx)
    assert lower[0] < -1e3 * L and upper[0] > 1e3 * L
    assert "{name: gravity, g: [0.0001, 0.0]}" in setup.summary
    ref = setup.reference(0.0)
    assert ref["u_ref"] == pytest.approx(U_MAX) and ref["force"] == F and ref["wall_speed"] == 0.0
    assert ref["u_centre_exact"] == 0.0
    assert setup.reference(30.0 * VISCOUS_TIME)["u_centre_exact"] == pytest.approx(1.0, rel=1e-12)
    assert setup.default_metrics == ("channel_profile", "particle_noise")
    assert setup.hints.primary_error == "u_error_linf"


def test_the_default_channel_is_four_tenths_of_its_width_long():
    setup = Poiseuille().build()
    assert setup.spacing == pytest.approx(L / 40) and setup.periods[0] == pytest.approx(0.4 * L)
    assert setup.n == 40 * 16 and setup.walls.n == 2 * 4 * 16


def test_the_couette_scene_moves_its_top_wall():
    setup = Couette(n_across=8).build()
    walls = setup.walls
    top = walls.x[:, 1] > L
    assert top.sum() == walls.n // 2
    np.testing.assert_array_equal(walls.v[top], np.tile([U, 0.0], (top.sum(), 1)))
    assert not np.any(walls.v[~top])
    ref = setup.reference(0.0)
    assert ref["u_ref"] == U and ref["wall_speed"] == U and ref["force"] == 0.0
    assert setup.reference(30.0 * VISCOUS_TIME)["u_centre_exact"] == pytest.approx(0.5, rel=1e-12)
    assert "gravity" not in setup.summary


def test_the_periodic_length_is_whole_spacings_and_long_enough():
    dx = L / 40
    assert Poiseuille(length=20.4 * dx).build().periods[0] == pytest.approx(20 * dx)
    with pytest.raises(ConfigError) as err:
        Couette(length=6 * dx).build()
    problem = err.value.problems[0]
    assert problem.path == ("scene", "length") and "8 dx" in problem.expected


@pytest.mark.parametrize(
    "scene, values",
    [
        (Poiseuille, {"n_across": 3}),
        (Poiseuille, {"wall_layers": 0}),
        (Couette, {"wall_layers": 9}),
        (Poiseuille, {"width": -1.0}),
        (Couette, {"nu": 0.0}),
        (Poiseuille, {"force": math.inf}),
        (Couette, {"wall_speed": 0.0}),
        (Couette, {"force": 1e-4}),  # Poiseuille's drive
        (Poiseuille, {"length": 0.0}),
    ],
)
def test_bad_parameters_are_refused(scene, values):
    with pytest.raises(ValidationError):
        scene(**values)


# -- the metric --------------------------------------------------------------------------------


def _view(setup, u, v=None, t=0.0):
    vel = np.column_stack((u, np.zeros(setup.n) if v is None else v))
    return StateView(t, setup.x, vel, setup.rho, setup.m, np.zeros(setup.n))


@pytest.mark.parametrize("scene", [Poiseuille, Couette])
def test_the_metric_is_exact_on_the_exact_profile(scene):
    setup = scene(n_across=8).build()
    ref = setup.reference(0.0)
    t = 0.2 * VISCOUS_TIME
    y = setup.x[:, 1]
    exact = channel_velocity(y, t, force=ref["force"], wall_speed=ref["wall_speed"], nu=NU, width=L)
    out = ChannelProfile().compute(_view(setup, exact, t=t), setup, t)
    assert out["u_error_linf"] < 1e-14 and out["u_error_rms"] < 1e-14 and out["v_cross_max"] == 0.0
    middle = np.abs(y - 0.5 * L) < setup.spacing
    assert out["u_centre"] == pytest.approx(exact[middle].mean() / ref["u_ref"], rel=1e-14)
    assert out["u_centre_exact"] == pytest.approx(setup.reference(t)["u_centre_exact"])
    assert out["u_bulk"] == pytest.approx(exact.mean() / ref["u_ref"], rel=1e-14)


def test_the_metric_measures_a_known_perturbation():
    setup = Couette(n_across=9).build()
    t = 0.3 * VISCOUS_TIME
    y = setup.x[:, 1]
    exact = couette_velocity(y, t, U, NU, L)
    a, b, c = 0.2, 0.01, 0.03
    du = np.full(setup.n, b)
    du[5] = -a
    v = np.zeros(setup.n)
    v[7] = -c * U
    out = ChannelProfile().compute(_view(setup, exact + du * U, v, t), setup, t)
    assert out["u_error_linf"] == pytest.approx(a, rel=1e-9)
    assert out["u_error_rms"] == pytest.approx(math.sqrt((a * a + (setup.n - 1) * b * b) / setup.n), rel=1e-9)
    assert out["v_cross_max"] == pytest.approx(c, rel=1e-12)
    # an odd n_across has one middle row, on the centre line; the rows a spacing off are not in
    middle = np.isclose(y, 0.5 * L)
    assert middle.sum() == setup.n // 9
    u = np.where(middle, 0.7 * U, 5.0 * U)
    assert ChannelProfile().compute(_view(setup, u, t=t), setup, t)["u_centre"] == pytest.approx(0.7)


def test_the_summary_judges_the_settled_rows_and_the_last_change():
    setup = Poiseuille(n_across=8).build()
    rows = [
        {"t": 0.0, "u_error_linf": 0.0, "u_error_rms": 0.0, "u_centre": 0.0, "u_bulk": 0.0},
        {"t": 0.05, "u_error_linf": 0.9, "u_error_rms": 0.5, "u_centre": 0.4, "u_bulk": 0.3},
        {"t": 0.2, "u_error_linf": 0.1, "u_error_rms": 0.05, "u_centre": 0.8, "u_bulk": 0.5},
        {"t": 0.4, "u_error_linf": 0.04, "u_error_rms": 0.02, "u_centre": 0.95, "u_bulk": 0.62},
    ]
    out = ChannelProfile().summarise(rows, setup)  # settle_time 0.1 L^2/nu = 0.1 s: the start-up is left out
    assert out["u_error_linf_end"] == 0.04 and out["u_error_rms_end"] == 0.02
    assert out["u_error_linf_max"] == 0.1 and out["u_error_rms_max"] == 0.05
    assert out["steady_change"] == pytest.approx(0.15 / 0.2 * VISCOUS_TIME)
    assert ChannelProfile(settle_time=0.0).summarise(rows, setup)["u_error_linf_max"] == 0.9
    same_time = ChannelProfile().summarise(rows[:1] * 2, setup)
    assert math.isnan(same_time["steady_change"]) and math.isnan(same_time["u_error_linf_max"])
    assert ChannelProfile().summarise([], setup) == {}


# -- a short run ------------------------------------------------------------------------------

CHANNEL_STUDY = """
study: channel
scene: {{name: poiseuille, n_across: 8}}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {{name: linear, c0: 0.01}}
  formulation: symmetric
  viscosity: {{name: morris_laminar, mu: 1.0e-3}}
  integrator: predictor_corrector
  timestep: {{mode: adaptive, cfl: 0.25}}
  boundaries: [dynamic_boundary]
  body_forces: [{{name: gravity, g: [1.0e-4, 0.0]}}]
variants:
  standard: {{}}
run:
  t_end: {t_end}
  output_times: [{t_end}]
  series_interval: 0.025
  watchdog: {{energy_growth: null}}
outputs: {{snapshots: none}}
"""


def test_a_tiny_poiseuille_channel_starts_up_like_the_series(tmp_path):
    """Eight particles across, a quarter of a viscous time (about 80 steps, at the viscous
    step limit; c0 = 800 u_max). The dynamic boundary particles carry the walls' zero
    velocity, which puts the no-slip at the first wall rows, half a spacing beyond the wall
    faces: the flow follows the series of a channel one spacing wider, within 3 % at the
    centre line from 0.1 viscous times on, and so runs ahead of the true series (by 7 % at
    0.1 viscous times, on the way to (1 + 1/8)^2 = 1.27). The flow stays parallel."""
    import sphkit

    t_end = 0.25 * VISCOUS_TIME
    path = tmp_path / "study.yaml"
    path.write_text(CHANNEL_STUDY.format(t_end=t_end))
    case = sphkit.run_case(sphkit.load_study(path), "standard", tmp_path / "out")
    assert case.status == "completed", case.reason
    series = case.series
    assert series["t"].iloc[-1] == pytest.approx(t_end)
    dx = L / 8
    settled = series[series["t"] >= 0.1 * VISCOUS_TIME - 1e-9]
    assert len(settled) >= 6
    for t, u_centre, u_exact in zip(settled["t"], settled["u_centre"], settled["u_centre_exact"]):
        wider = poiseuille_velocity(np.array([0.5 * L, 0.5 * L + dx]), t, F, NU, L + dx).mean() / U_MAX
        assert u_centre == pytest.approx(wider, rel=0.03), t
        assert u_centre == pytest.approx(u_exact, rel=0.2), t
    first = settled.iloc[0]
    assert first["u_centre"] == pytest.approx(first["u_centre_exact"], rel=0.1)
    assert series["v_cross_max"].max() < 1e-3
    summary = case.run_summary
    assert summary["u_error_linf_end"] == pytest.approx(series["u_error_linf"].iloc[-1])
    last, prev = series.iloc[-1], series.iloc[-2]
    rise = max(last["u_centre"] - prev["u_centre"], last["u_bulk"] - prev["u_bulk"])
    assert rise > 0.0  # still starting up
    assert summary["steady_change"] == pytest.approx(rise / (last["t"] - prev["t"]) * VISCOUS_TIME)
