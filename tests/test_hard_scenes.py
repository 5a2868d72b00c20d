"""The hard cases: the dam break against Martin & Moyce, the hydrostatic metric, and the
study files of docs/hard_cases.md (coarse, short runs only)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from sphkit.cli import main
from sphkit.contract.errors import ConfigError
from sphkit.run.case import build_simulation
from sphkit.contract.scene import StateView
from sphkit.study import load_study_text
from sphkit_builtins.tanks import MARTIN_MOYCE_CSV, DamBreak, HydrostaticMetric, HydrostaticTank, SurgeFront, read_front_data

ROOT = Path(__file__).resolve().parents[1]
HARD_STUDIES = (
    "dam_break",
    "hydrostatic_tank",
    "taylor_green",
    "elliptical_drop_hard",
    "particle_shifting",
    "taylor_green_shifting",
    "dam_break_shifting",
    "dam_break_alpha",
    "stability_dam_break_cfl",
    "stability_dam_break_alpha",
    "stability_taylor_green_cfl",
    "stability_taylor_green_alpha",
    "stability_taylor_green_viscosity",
)


def test_the_shipped_martin_moyce_data_is_the_shared_one():
    T, Z = read_front_data(str(MARTIN_MOYCE_CSV))
    assert len(T) == 15 and np.all(np.diff(T) > 0)
    assert (T[0], Z[0]) == (0.832, 1.217) and (T[-1], Z[-1]) == (9.237, 13.970)
    assert "doi:10.1098/rsta.1952.0007" in MARTIN_MOYCE_CSV.read_text()  # the source stays with the numbers


def test_a_bad_data_file_is_a_config_error_naming_it(tmp_path):
    missing = tmp_path / "missing.csv"
    with pytest.raises(ConfigError, match="missing.csv"):
        DamBreak(data=str(missing)).build()
    bad = tmp_path / "bad.csv"
    bad.write_text("# a comment\nT,Z\n1.0,2.0\n0.5,3.0\n")
    with pytest.raises(ConfigError, match="increasing T"):
        DamBreak(data=str(bad)).build()
    with pytest.raises(ConfigError, match="lower than the water column"):
        DamBreak(wall_height=1.5).build()


def test_the_dam_break_scene(tmp_path):
    data = tmp_path / "front.csv"
    data.write_text("# made up\nT,Z\n1.0,2.0\n3.0,4.0\n")
    scene = DamBreak(width=0.1, resolution=10, tank_length=5.0, wall_height=2.5, data=str(data))
    setup = scene.build()
    dx = 0.01
    assert setup.n == 200 == scene.estimate_particles() and setup.spacing == pytest.approx(dx)
    assert setup.x[:, 0].max() < 0.1 and setup.x[:, 1].max() < 0.2 and setup.x.min() > 0.0
    # hydrostatic start: fluid and the walls under the column
    np.testing.assert_allclose(setup.p_init, 1000.0 * 9.81 * (0.2 - setup.x[:, 1]))
    w = setup.walls.x
    assert w[:, 0].min() < 0.0 and w[:, 0].max() > 0.5 and w[:, 1].min() < 0.0 and w[:, 1].max() < 0.25
    under = (w[:, 0] < 0.1) & (w[:, 1] < 0.0)
    np.testing.assert_allclose(setup.walls_p[under], 1000.0 * 9.81 * (0.2 - w[under, 1]))
    assert np.all(setup.walls_p[w[:, 0] > 0.1] == 0.0)
    lower, upper = setup.bounds
    assert tuple(lower) == (0.0, 0.0) and upper[0] == pytest.approx(0.5)
    # the reference in Martin & Moyce's variables, NaN outside the data
    scale = math.sqrt(2 * 9.81 / 0.1)
    ref = setup.reference(2.0 / scale)
    assert ref["T"] == pytest.approx(2.0) and ref["Z_exp"] == pytest.approx(3.0)
    assert math.isnan(setup.reference(0.5 / scale)["Z_exp"]) and math.isnan(setup.reference(3.5 / scale)["Z_exp"])


def test_the_surge_front_leaves_out_isolated_droplets():
    setup = DamBreak(width=0.1, resolution=10).build()
    x = setup.x.copy()
    x[:, 0] += 0.05  # the column has moved half a width to the right...
    x[0] = (0.4, 0.005)  # ... and one droplet has flown ahead
    view = StateView(0.0, x, np.zeros_like(x), setup.rho, setup.m, np.zeros(setup.n))
    out = SurgeFront().compute(view, setup, 0.0)
    assert out["Z_front"] == pytest.approx(4.05)  # the droplet's centre + dx/2
    assert out["Z_front_bulk"] == pytest.approx(1.5)  # the last lattice column: 0.095 + 0.05 + 0.005
    assert math.isnan(out["front_error"])  # t = 0 is before the first data point
    t = 2.0 / math.sqrt(2 * 9.81 / 0.1)
    out = SurgeFront().compute(view, setup, t)
    assert out["Z_exp"] == pytest.approx(np.interp(2.0, *read_front_data(str(MARTIN_MOYCE_CSV))))
    assert out["front_error"] == pytest.approx(4.05 - out["Z_exp"])


@pytest.mark.parametrize("resolution", [7, 20, 40, 80])
def test_the_front_starts_at_the_water_edge_at_every_resolution(resolution):
    """The front is the leading particle plus half a spacing: Z(0) = 1 exactly, with no
    bias of -dx/(2L) that would shrink with the resolution."""
    setup = DamBreak(resolution=resolution).build()
    view = StateView(0.0, setup.x, setup.v, setup.rho, setup.m, np.zeros(setup.n))
    out = SurgeFront().compute(view, setup, 0.0)
    assert out["Z_front"] == pytest.approx(1.0, abs=1e-12)
    assert out["Z_front_bulk"] == pytest.approx(1.0, abs=1e-12)


def test_the_front_summary_splits_early_and_late_points():
    setup = DamBreak(resolution=10).build()
    T_data, Z_data = read_front_data(str(MARTIN_MOYCE_CSV))
    T = np.union1d(np.linspace(0.0, 6.0, 61), T_data[T_data <= 6.0])  # output times at the data points
    ahead = 1.1 * np.interp(T, T_data, Z_data)  # 10 % ahead of the data everywhere
    series = [{"T": a, "Z_front": b} for a, b in zip(T, ahead, strict=True)]
    out = SurgeFront().summarise(series, setup)
    early = int(np.sum(T_data <= 3.0))
    assert out["front_points"] == early == 4
    assert out["front_points_late"] == int(np.sum((T_data > 3.0) & (T_data <= 6.0)))
    assert out["front_rel_error_mean"] == pytest.approx(0.1, rel=1e-9)
    assert out["front_bias"] == pytest.approx(0.1, rel=1e-9)
    assert out["front_rel_error_mean_late"] == pytest.approx(0.1, rel=1e-9)
    assert out["front_error_mean"] == pytest.approx(0.1 * float(np.mean(Z_data[:4])), rel=1e-9)
    behind = SurgeFront(early_until=2.0).summarise([{"T": a, "Z_front": 0.5 * b} for a, b in zip(T, ahead / 1.1, strict=True)], setup)
    assert behind["front_points"] == 3 and behind["front_bias"] == pytest.approx(-0.5, rel=1e-9)


def test_the_hydrostatic_metric_is_zero_on_the_exact_state():
    setup = HydrostaticTank(dx=0.05).build()
    p = 1000.0 * 9.81 * (1.0 - setup.x[:, 1])
    view = StateView(0.0, setup.x, setup.v, setup.rho, setup.m, p)
    out = HydrostaticMetric().compute(view, setup, 0.0)
    for key in ("p_bottom_error", "p_slope_error", "p_profile_rms", "v_max", "drift", "lost"):
        assert out[key] == pytest.approx(0.0, abs=1e-12), key
    x = setup.x.copy()
    x[:3, 0] = -0.01  # three particles through the left wall
    assert HydrostaticMetric().compute(StateView(0.0, x, setup.v, setup.rho, setup.m, p), setup, 0.0)["lost"] == 3


DAM_BREAK_SHORT = """
study: dam_break_short
scene: {name: dam_break, resolution: 8}
scheme:
  kernel: cubic_spline
  h_factor: 1.3
  eos: {name: tait, c0: 20.0}
  formulation: symmetric
  viscosity: {name: monaghan_artificial, alpha: 0.02}
  corrections: [xsph, density_diffusion]
  integrator: predictor_corrector
  boundaries: [dynamic_boundary]
  body_forces: [gravity]
run: {t_end: 0.10778}
"""


def test_a_coarse_dam_break_follows_martin_and_moyce(registry):
    """L/dx = 8 up to the third data point (T = 2.0, Z = 2.29): the front is within half a
    column width of the measurement (L/dx = 20 gives 0.2, docs/hard_cases.md)."""
    case = next(iter(load_study_text(DAM_BREAK_SHORT, registry).cases()))
    outcome = build_simulation(case, registry).run(0.10778, [0.06579, 0.10778])
    assert outcome.status == "completed", outcome.reason
    last = outcome.series[-1]
    assert last["T"] == pytest.approx(1.997, abs=1e-3) and last["Z_exp"] == pytest.approx(2.292, abs=1e-4)
    assert abs(last["front_error"]) < 0.5
    assert last["Z_front"] > 1.5  # the column did collapse


@pytest.mark.parametrize("name", HARD_STUDIES)
def test_the_hard_studies_validate_and_explain(name, capsys):
    study = ROOT / "studies" / f"{name}.yaml"
    assert main(["study", "validate", str(study)]) == 0
    assert main(["study", "explain", str(study)]) == 0
    assert "Traceback" not in capsys.readouterr().err
