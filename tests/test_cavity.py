"""The lid-driven cavity: Ghia et al.'s tables, the scene's particles, the local quadratic
fit the profiles are read with, the metric's errors, and one short run through the API."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from pydantic import ValidationError
from scipy.interpolate import CubicSpline
from tiny_study import one_thread  # noqa: F401 - a fixture

import sphkit
from sphkit.contract.scene import StateView
from sphkit_builtins.cavity import (
    GHIA_REYNOLDS,
    GHIA_U_CSV,
    GHIA_V_CSV,
    centreline_probes,
    ghia_profiles,
    interpolate_quadratic,
    local_polynomial_fit,
)
from sphkit_builtins.tanks import lattice_block


def _scene(registry, **params):
    return registry.create("scene", "lid_driven_cavity", params).build()


def _view(setup, v: np.ndarray, t: float = 0.0) -> StateView:
    return StateView(t=t, x=setup.x, v=v, rho=setup.rho, m=setup.m, p=np.zeros(setup.n))


def _quadratic(p: np.ndarray) -> np.ndarray:
    x, y = p[:, 0], p[:, 1]
    return 0.3 - 1.7 * x + 2.2 * y + 4.1 * x * x - 3.3 * x * y + 2.9 * y * y


# -- Ghia et al.'s tables ------------------------------------------------------------------


def _read_csv(path) -> tuple[list[str], np.ndarray]:
    with open(path, newline="") as fh:
        lines = [ln for ln in fh if not ln.startswith("#")]
    rows = list(csv.reader(lines))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.mark.parametrize("re", GHIA_REYNOLDS)
def test_the_ghia_tables_load_with_the_csv_numbers(re):
    with open(GHIA_U_CSV) as fh:
        assert "Ghia, Ghia & Shin (1982)" in fh.readline()  # the citation travels with the data
    profiles = ghia_profiles(re)
    for path, coordinate, component in ((GHIA_U_CSV, "y", "u"), (GHIA_V_CSV, "x", "v")):
        header, table = _read_csv(path)
        assert header == [coordinate, "Re100", "Re400", "Re1000"] and table.shape == (17, 4)
        np.testing.assert_array_equal(profiles[coordinate], table[:, 0])
        np.testing.assert_array_equal(profiles[component], table[:, header.index(f"Re{re}")])
    # the tables run from the lid (u = U) and from the right wall down to 0, walls included
    assert profiles["y"][0] == 1.0 and profiles["u"][0] == 1.0 and profiles["y"][-1] == 0.0 and profiles["u"][-1] == 0.0
    assert profiles["x"][0] == 1.0 and profiles["v"][0] == 0.0 and profiles["x"][-1] == 0.0
    assert ghia_profiles(100)["u"][8] == -0.20581  # Table I, Re = 100, y = 0.5


def test_the_scene_gives_the_profiles_in_metres_and_metres_per_second(registry):
    setup = _scene(registry, nx=8, re=400, size=2.0, lid_speed=3.0, rho0=1000.0)
    ghia = ghia_profiles(400)
    for key, scale in (("y", 2.0), ("x", 2.0), ("u", 3.0), ("v", 3.0)):
        np.testing.assert_allclose(setup.reference_data[key], scale * ghia[key], rtol=1e-15)
    assert setup.reference(1.0) == {"U": 3.0, "size": 2.0, "nu": pytest.approx(3.0 * 2.0 / 400), "re": 400.0}


@pytest.mark.parametrize("re", [200.0, 1.0e4])
def test_a_reynolds_number_without_a_table_is_refused_naming_the_tabulated_ones(registry, re):
    scene = registry.create("scene", "lid_driven_cavity", {"re": re})  # a valid parameter ...
    with pytest.raises(sphkit.ConfigError) as err:  # ... the scene cannot compare
        scene.build()
    (problem,) = err.value.problems
    assert problem.path == ("scene", "re") and problem.expected == "re: one of 100, 400, 1000"
    assert problem.found == f"{re:g}" and "Ghia" in problem.message
    with pytest.raises(ValidationError):
        registry.create("scene", "lid_driven_cavity", {"re": -100.0})


# -- the scene -----------------------------------------------------------------------------


def test_the_fluid_fills_the_cavity_and_the_walls_close_it(registry):
    nx, layers, L, U = 12, 3, 2.0, 1.5
    setup = _scene(registry, nx=nx, wall_layers=layers, size=L, lid_speed=U, rho0=2.0)
    dx = L / nx
    assert setup.n == nx * nx and setup.spacing == dx
    np.testing.assert_allclose(np.sort(setup.x[:, 0] / dx - 0.5), np.repeat(np.arange(nx), nx), atol=1e-12)
    assert np.all(setup.x > 0.0) and np.all(setup.x < L)
    np.testing.assert_array_equal(setup.m, 2.0 * dx * dx)
    np.testing.assert_array_equal(setup.rho, 2.0)
    assert not np.any(setup.v)
    lower, upper = setup.bounds
    # a particle has passed a wall beyond the wall's first row of particles, half a spacing out
    np.testing.assert_allclose(lower, [-0.5 * dx, -0.5 * dx])
    np.testing.assert_allclose(upper, [L + 0.5 * dx, L + 0.5 * dx])

    walls = setup.walls
    side = nx + 2 * layers
    assert walls.n == side * side - nx * nx  # a closed frame, corners filled
    cells = {(round(a), round(b)) for a, b in walls.x / dx - 0.5}
    assert len(cells) == walls.n
    expected = {(i, j) for i in range(-layers, nx + layers) for j in range(-layers, nx + layers)}
    assert cells == expected - {(i, j) for i in range(nx) for j in range(nx)}
    np.testing.assert_array_equal(walls.m, 2.0 * dx * dx)
    np.testing.assert_array_equal(walls.rho, 2.0)

    lid = walls.x[:, 1] > L
    assert lid.sum() == layers * side  # the rows above the lid, above the side walls too
    assert walls.x[lid, 0].min() < 0.0 and walls.x[lid, 0].max() > L
    v = walls.velocity(2)
    np.testing.assert_array_equal(v[lid], np.tile([U, 0.0], (int(lid.sum()), 1)))
    np.testing.assert_array_equal(v[~lid], 0.0)
    assert setup.default_metrics == ("cavity_profiles", "particle_noise")
    assert setup.hints.primary_error == "profile_error_avg" and setup.hints.error_series == "profile_error"


# -- the local quadratic fit ------------------------------------------------------------------


def _lattice(n: int) -> tuple[np.ndarray, float]:
    dx = 1.0 / n
    return lattice_block(0.0, 0.0, 1.0, 1.0, dx), dx


def test_the_fit_is_exact_for_a_quadratic_on_a_lattice_a_jittered_cloud_and_at_a_wall():
    x, dx = _lattice(40)
    jittered = x + np.random.default_rng(3).uniform(-0.4, 0.4, x.shape) * dx
    half = 0.5 * dx
    probes = np.vstack(
        (
            np.random.default_rng(4).uniform(0.1, 0.9, (50, 2)),
            [[0.5, half], [0.5, 1.0 - half], [half, 0.5], [1.0 - half, 0.37]],  # half a spacing from a wall
            [[half, half], [1.0 - half, 1.0 - half]],  # and from a corner
            [[0.5, 0.0], [0.0, 0.3]],  # on the wall: one-sided fits
        )
    )
    exact = _quadratic(probes)
    for cloud in (x, jittered):
        fitted = interpolate_quadratic(cloud, _quadratic(cloud), probes, dx)
        assert fitted.shape == (len(probes),)
        np.testing.assert_allclose(fitted, exact, rtol=0.0, atol=1e-10)
        # several components at once, each exact
        both = interpolate_quadratic(cloud, np.column_stack((_quadratic(cloud), cloud[:, 0] ** 2)), probes, dx)
        assert both.shape == (len(probes), 2)
        np.testing.assert_allclose(both, np.column_stack((exact, probes[:, 0] ** 2)), rtol=0.0, atol=1e-10)
        _, degree = local_polynomial_fit(cloud, _quadratic(cloud)[:, None], probes, 3.0 * dx)
        assert np.all(degree == 2)
    # a probe on the wall of the lattice within 2.5 spacings sees two rows of particles (the
    # third lies on the edge of the support, with weight 0): no curvature across them, a linear fit
    _, degree = local_polynomial_fit(x, _quadratic(x)[:, None], probes, 2.5 * dx)
    assert list(degree[-2:]) == [1, 1] and np.all(degree[:-2] == 2)


def test_a_shepard_average_is_biased_where_the_fit_is_exact():
    """What the quadratic fit is for: a kernel-weighted mean of a linear field is off by
    O(r) next to a wall (the support is one-sided) and of a quadratic in the bulk."""
    x, dx = _lattice(40)
    probe = np.array([[0.5, 0.5 * dx]])
    f = x[:, 1]
    r = 3.0 * dx
    q = np.linalg.norm(x - probe, axis=1) / r
    w = np.where(q < 1.0, (1.0 - np.minimum(q, 1.0)) ** 4 * (1.0 + 4.0 * q), 0.0)
    shepard = float(np.sum(w * f) / np.sum(w))
    assert shepard - probe[0, 1] > 0.3 * dx
    assert interpolate_quadratic(x, f, probe, dx)[0] == pytest.approx(probe[0, 1], abs=1e-12)


def test_the_fit_falls_back_where_the_quadratic_is_undetermined():
    """Two rows of particles cannot fix a curvature across them: the fit is linear there
    (exact for a linear field); one particle gives its value; none gives NaN."""
    dx = 0.1
    rows = np.array([[i * dx, j * dx] for i in range(20) for j in range(2)])
    linear = 1.0 + 2.0 * rows[:, 0] - 3.0 * rows[:, 1]
    lone = np.array([[5.0, 5.0]])
    x = np.vstack((rows, lone))
    values = np.append(linear, 7.0)[:, None]
    probes = np.array([[1.0, 0.05], [5.0 + 0.5 * dx, 5.0], [9.0, 9.0]])
    fitted, degree = local_polynomial_fit(x, values, probes, 3.0 * dx)
    assert list(degree) == [1, 0, -1]
    assert fitted[0, 0] == pytest.approx(1.0 + 2.0 - 0.15, abs=1e-12)
    assert fitted[1, 0] == 7.0 and math.isnan(fitted[2, 0])


# -- the metric --------------------------------------------------------------------------------


def _ghia_field(setup, offset: float = 0.0) -> np.ndarray:
    """``u = f(y) + offset``, ``v = g(x)`` with ``f``, ``g`` the cubic splines through Ghia's
    points: equal to Ghia's values on the centrelines, smooth in between."""
    d = setup.reference_data
    f = CubicSpline(d["y"][::-1], d["u"][::-1])
    g = CubicSpline(d["x"][::-1], d["v"][::-1])
    return np.column_stack((f(setup.x[:, 1]) + offset, g(setup.x[:, 0])))


def test_a_field_through_ghias_points_has_no_profile_error(registry):
    """The fit reproduces a quadratic exactly; a spline through Ghia's points is not one,
    so the fit leaves a residual of its own that falls with the resolution (about like
    dx^2: the spline's third derivative jumps at Ghia's points, which crowd near the lid
    and the walls, 1.2 spacings away at nx = 50). Measured at Re = 100: profile_error
    3.4e-4 at nx = 50, 8.4e-5 at nx = 100, 1.4e-5 at nx = 200 (largest point: 7.8e-4,
    1.9e-4, 3.3e-5). An SPH run's deviation from Ghia's profiles is of order 1e-2."""
    metric = registry.create("metric", "cavity_profiles")
    errors = {}
    for nx in (50, 100):
        setup = _scene(registry, nx=nx, lid_speed=2.0)
        out = metric.compute(_view(setup, _ghia_field(setup)), setup, 0.0)
        errors[nx] = out["profile_error"]
        assert out["fit_fallbacks"] == 0
        assert out["profile_error"] == max(out["u_rms_error"], out["v_rms_error"])
        assert out["profile_max_error"] == max(out["u_max_error"], out["v_max_error"])
    assert errors[100] < 2.0e-4 and errors[50] < 1.0e-3
    assert errors[50] > 3.0 * errors[100]  # the fit's residual, not a mismatch of the probes


def test_an_offset_gives_its_size_over_U_and_the_columns_hold_the_fitted_values(registry):
    U, delta = 2.0, 0.1
    setup = _scene(registry, nx=60, lid_speed=U)
    metric = registry.create("metric", "cavity_profiles")
    base = metric.compute(_view(setup, _ghia_field(setup)), setup, 0.0)
    shifted = metric.compute(_view(setup, _ghia_field(setup, delta)), setup, 0.0)
    # the fit reproduces a constant: every fitted u moves by delta exactly, v not at all
    probes = centreline_probes(setup)
    assert len(probes["u_index"]) == len(probes["v_index"]) == 15  # the wall points left out
    for k in probes["u_index"]:
        assert shifted[f"u_k{k:02d}"] == pytest.approx(base[f"u_k{k:02d}"] + delta, abs=1e-12)
    assert shifted["v_rms_error"] == base["v_rms_error"]
    # |RMS(e + delta) - delta| <= RMS(e): the RMS error is delta / U to within the base residual
    assert abs(shifted["u_rms_error"] - delta / U) <= base["u_rms_error"] + 1e-12
    assert shifted["u_rms_error"] == pytest.approx(delta / U, rel=0.01)
    # and the columns are the fitted velocities at Ghia's points, in Ghia's numbering
    u_ghia = setup.reference_data["u"][probes["u_index"]]
    u_fit = np.array([shifted[f"u_k{k:02d}"] for k in probes["u_index"]])
    assert math.sqrt(np.mean(((u_fit - u_ghia) / U) ** 2)) == pytest.approx(shifted["u_rms_error"], rel=1e-12)
    assert "u_k00" not in shifted and "u_k16" not in shifted and "v_k00" not in shifted


def test_the_kinetic_energy_is_in_units_of_rho0_U2_L2(registry):
    setup = _scene(registry, nx=20, size=2.0, lid_speed=3.0, rho0=5.0)
    out = registry.create("metric", "cavity_profiles").compute(_view(setup, np.full((setup.n, 2), [3.0, 0.0])), setup, 0.0)
    # the whole cavity moving with the lid: kinetic energy rho0 L^2 U^2 / 2
    assert out["ke"] == pytest.approx(1.0, rel=1e-12)


def test_the_summary_gives_the_end_and_the_steadiness(registry):
    setup = _scene(registry, nx=10)
    metric = registry.create("metric", "cavity_profiles")
    t = np.linspace(0.0, 10.0, 101)
    series = [
        {"t": float(s), "ke": 1.0 - math.exp(-s), "profile_error": 1.0 / (1.0 + s), "u_rms_error": 0.5 / (1.0 + s),
         "v_rms_error": 0.25, "profile_max_error": 2.0 / (1.0 + s)}
        for s in t
    ]
    # the profiles: Ghia's values with a noise of +-0.02 U that alternates from output to output
    ref = setup.reference_data
    for k, row in enumerate(series):
        noise = 0.02 if k % 2 else -0.02
        row.update({f"u_k{i:02d}": float(ref["u"][i]) + noise for i in range(1, 16)})
        row.update({f"v_k{i:02d}": float(ref["v"][i]) - noise for i in range(1, 16)})
    out = metric.summarise(series, setup)
    # averaged over the last L/U (t = 9 ... 10: 11 outputs), the noise nearly cancels: 0.02 / 11
    assert out["average_rows"] == 11
    assert out["u_rms_error_avg"] == pytest.approx(0.02 / 11.0) and out["v_rms_error_avg"] == pytest.approx(0.02 / 11.0)
    assert out["profile_max_error_avg"] == pytest.approx(0.02 / 11.0)
    assert out["profile_error_end"] == pytest.approx(1.0 / 11.0) and out["v_rms_error_end"] == 0.25
    assert out["u_rms_error_end"] == pytest.approx(0.5 / 11.0) and out["profile_max_error_end"] == pytest.approx(2.0 / 11.0)
    # over the last 10 % of the run: from t = 9 to t = 10
    assert out["ke_change"] == pytest.approx((math.exp(-9.0) - math.exp(-10.0)) / (1.0 - math.exp(-10.0)), rel=1e-9)


def test_the_metric_refuses_a_scene_without_ghias_profiles(registry):
    setup = registry.create("scene", "hydrostatic_tank", {"dx": 0.25}).build()
    with pytest.raises(sphkit.ConfigError, match="lid_driven_cavity"):
        registry.create("metric", "cavity_profiles").compute(_view(setup, np.zeros((setup.n, 2))), setup, 0.0)


# -- a short run --------------------------------------------------------------------------------

#: A 10 x 10 cavity at Re = 100 (nu = 0.01, mu = rho0 nu) for 0.5 L/U (170 steps) with the
#: transport-velocity scheme of PySPH's example (c0 = 10 U, p_b = rho0 c0^2, summation density).
CAVITY_STUDY = """
study: cavity_tiny
scene: {name: lid_driven_cavity, nx: 10, re: 100}
scheme:
  kernel: wendland_c2
  h_factor: 1.3
  eos: {name: linear, c0: 10.0}
  formulation: {name: transport_velocity, background_pressure: 1.0}
  viscosity: {name: morris_laminar, mu: 0.01}
  corrections: [summation_density]
  integrator: predictor_corrector
  timestep: {mode: adaptive, cfl: 0.25}
  boundaries: [dynamic_boundary]
variants:
  tvf: {}
run: {t_end: 0.5, output_times: [0.25, 0.5], watchdog: {energy_growth: null}}
"""


def test_the_lid_drives_the_fluid_in_a_short_run(tmp_path, one_thread):  # noqa: F811 - the fixture
    path = tmp_path / "study.yaml"
    path.write_text(CAVITY_STUDY)
    study = sphkit.load_study(path)
    case = sphkit.run_case(study, "tvf", tmp_path / "out")
    assert case.status == "completed", case.reason
    series = case.series
    # spinning up from rest (through the sound waves of the lid's sudden start, which make
    # the kinetic energy dip now and then in the first 0.2 L/U)
    ke = np.interp([0.1, 0.2, 0.3, 0.4, 0.5], series["t"], series["ke"])
    assert series["ke"].iloc[0] == 0.0 and np.all(np.diff(ke) > 0.0) and ke[0] > 0.0
    assert series["fit_fallbacks"].max() == 0
    # under the lid the fluid moves with it; the profile approaches Ghia's (from rest: the RMS of their values)
    last = series.iloc[-1]
    assert last["u_k01"] > 0.2 and last["u_k01"] > last["u_k02"] > 0.0
    assert last["profile_error"] < 0.9 * series["profile_error"].iloc[0]
    snap = case.snapshots()[-1]
    top = snap.x[:, 1] > 0.9
    assert snap.n == 100 and float(np.mean(snap.v[top, 0])) > 0.1
    assert np.all(snap.x > 0.0) and np.all(snap.x < 1.0)  # no particle left the cavity
    summary = case.run_summary
    assert 0.0 < summary["ke_change"] < 1.0 and summary["profile_error_end"] == pytest.approx(last["profile_error"])
