"""Observed orders of convergence: the orders of known power laws, the verdicts, which cases
form a refinement series, the self-convergence of time series (differences between
successive resolutions, Richardson's estimate), and the report's section "Convergence with
resolution" on synthetic case directories."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from test_report import T, _case

from sphkit.results.convergence import (
    case_spacing,
    fitted_order,
    levels,
    measure_value,
    observed_orders,
    refinement_series,
    richardson,
    rises,
    section,
    seed_mean_series,
    self_convergence,
    self_levels,
    series_difference,
    verdict,
)
from sphkit.contract.errors import SphkitError
from sphkit.contract.output import read_json, write_csv, write_json
from sphkit.results.report import write_report
from sphkit.run.casedir import CaseResult

DX = [0.1, 0.05, 0.025, 0.0125]


# -- the orders ---------------------------------------------------------------------------------


@pytest.mark.parametrize("p", [1.0, 2.0])
def test_the_orders_of_an_exact_power_law_are_its_exponent(p):
    dx = [0.1, 0.03, 0.07, 0.012]  # neither sorted nor a constant refinement ratio
    errors = [3.0 * h**p for h in dx]
    assert observed_orders(dx, errors) == pytest.approx([p, p, p], abs=1e-12)
    order, stderr = fitted_order(dx, errors)
    assert order == pytest.approx(p, abs=1e-12) and stderr is not None and stderr < 1e-10
    assert verdict(dx, errors) == f"converges, order ≈ {p:.2f} ± 0.00"
    assert fitted_order(dx[:2], errors[:2]) == (pytest.approx(p, abs=1e-12), None)  # two points: no spread
    assert verdict(dx[:2], errors[:2]) == f"converges, order ≈ {p:.2f}"


def test_the_fitted_orders_spread_is_one_standard_error_of_the_slope():
    rng = np.random.default_rng(7)
    dx = np.array([0.2, 0.1, 0.07, 0.05, 0.025, 0.0125])
    within_one = within_two = 0
    draws = 2000
    for _ in range(draws):
        errors = 0.5 * dx**1.5 * np.exp(rng.normal(0.0, 0.1, dx.size))
        order, stderr = fitted_order(list(dx), list(errors))
        slope, cov = np.polyfit(np.log(dx), np.log(errors), 1, cov=True)  # an independent fit
        assert order == pytest.approx(slope[0], rel=1e-10) and stderr == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-8)
        within_one += abs(order - 1.5) <= stderr
        within_two += abs(order - 1.5) <= 2 * stderr
    # (p - 1.5) / stderr follows Student's t with n - 2 = 4 degrees of freedom:
    # P(|t| <= 1) = 0.626, P(|t| <= 2) = 0.884 (binomial standard deviation over 2000: 0.011, 0.007)
    assert 0.59 <= within_one / draws <= 0.66
    assert 0.86 <= within_two / draws <= 0.91


def test_an_error_that_rises_with_refinement_does_not_converge():
    errors = [0.01, 0.02, 0.05, 0.2]
    assert all(p < 0 for p in observed_orders(DX, errors))
    assert verdict(DX, errors).startswith("does not converge: the error at the finest dx = 0.0125 is not below the one at the coarsest dx = 0.1")
    assert verdict(DX, [0.03, 0.01, 0.02, 0.03]).startswith("does not converge")  # back where it started


def test_a_fitted_order_that_is_not_positive_does_not_converge_even_if_the_finest_error_is_lower():
    dx, errors = [0.4, 0.2, 0.1, 0.05], [1.0, 0.1, 5.0, 0.9]
    assert fitted_order(dx, errors)[0] <= 0.0
    assert verdict(dx, errors).startswith("does not converge: the fitted order -")


def test_an_error_that_falls_overall_but_rises_once_is_not_monotone_and_says_where():
    errors = [0.1, 0.04, 0.05, 0.01]
    assert rises(DX, errors) == [(0.05, 0.025)]
    text = verdict(DX, errors)
    assert text.startswith("not monotone: falls overall (fitted order ") and text.endswith("rises between dx = 0.05 and 0.025")
    assert observed_orders(DX, errors)[1] < 0 < observed_orders(DX, errors)[2]


def test_fewer_than_two_resolutions_give_no_order():
    assert verdict([0.1], [0.01]) == "fewer than two completed resolutions (1): no order"
    assert verdict([], []) == "fewer than two completed resolutions (0): no order"
    assert observed_orders([0.1], [0.01]) == []
    with pytest.raises(SphkitError, match="at least two resolutions"):
        fitted_order([0.1], [0.01])
    with pytest.raises(SphkitError, match="has no logarithm"):
        observed_orders([0.1, 0.05], [0.01, 0.0])
    with pytest.raises(SphkitError, match="the mean over its seeds"):
        fitted_order([0.1, 0.1, 0.05], [0.01, 0.012, 0.003])


# -- which cases form a series ------------------------------------------------------------------------


def _result(case_id, variant, sweep, error, *, status="completed", n=0, summary=None):
    """A case result with the measure ``e`` at 2 ms and (if it completed) at 8 ms."""
    outputs = {"0.002": {"e": 9.0}} | ({"0.008": {"e": error}} if status == "completed" else {})
    return CaseResult(case_id, variant, status, "", Path("."), n_particles=n, sweep=sweep, outputs=outputs, summary=summary or {})


def _cost_study():
    """Lattices dx = 0.1, 0.05, 0.025 and random clouds of n = 100, 400, 1600 with three seeds
    (the second seed unstable at n = 400), each at two CFL factors: e = dx^2 on the lattice,
    seed-dependent on the random clouds."""
    out = []
    for cfl in (0.1, 0.05):
        for dx in (0.1, 0.05, 0.025):
            sweep = {"scene.layout": {"kind": "lattice", "dx": dx}, "scheme.timestep.cfl": cfl}
            out.append(_result(f"lat{dx}-{cfl}", "standard", sweep, -(dx**2), n=round(3.14 / dx**2)))
        for n in (100, 400, 1600):
            for seed in (1, 2, 3):
                sweep = {"scene.layout": {"kind": "random", "n": n, "seed": seed}, "scheme.timestep.cfl": cfl}
                status = "unstable" if (n, seed) == (400, 2) else "completed"
                out.append(_result(f"rnd{n}-{seed}-{cfl}", "standard", sweep, seed * 10.0 / n, status=status, n=n))
    return out


def test_the_cases_that_differ_only_in_resolution_form_a_series_seeds_averaged():
    series = refinement_series(_cost_study())
    assert [(s.variant, s.setting) for s in series] == [
        ("standard", (("scene.layout.kind", "lattice"), ("scheme.timestep.cfl", 0.1))),
        ("standard", (("scene.layout.kind", "random"), ("scheme.timestep.cfl", 0.1))),
        ("standard", (("scene.layout.kind", "lattice"), ("scheme.timestep.cfl", 0.05))),
        ("standard", (("scene.layout.kind", "random"), ("scheme.timestep.cfl", 0.05))),
    ]
    lattice, random = series[0], series[1]
    assert [dx for dx, _ in lattice.resolutions] == [0.1, 0.05, 0.025] and lattice.sources == ("sweep dx",)
    # the random clouds' spacing from their particle counts: n^(-1/2), coarse to fine
    assert [dx for dx, _ in random.resolutions] == pytest.approx([0.1, 0.05, 0.025]) and random.sources == ("particle count",)
    assert [len(cases) for _, cases in random.resolutions] == [3, 3, 3]
    lv = levels(random, "e")
    # mean |e| over the seeds that completed: (1 + 2 + 3) / 3 * 10/n, and at n = 400 seeds 1 and 3 only
    assert [x.error for x in lv] == pytest.approx([0.2, 2 * 10 / 400, 0.2 / 16])
    assert (lv[1].used, lv[1].cases, lv[1].not_completed, lv[1].times) == (2, 3, (("unstable", 1),), (0.008,))
    assert [x.error for x in levels(lattice, "e")] == pytest.approx([0.01, 0.0025, 0.000625])
    assert fitted_order(*zip(*[(x.spacing, x.error) for x in levels(lattice, "e")]))[0] == pytest.approx(2.0)


def test_a_case_without_a_recorded_spacing_neither_shifts_its_resolution_nor_makes_another_value_one():
    results = []
    for cfl in (0.1, 0.05):
        for n in (100, 400):
            for seed in (1, 2):
                sweep = {"scene.layout": {"kind": "random", "n": n, "seed": seed}, "scheme.timestep.cfl": cfl}
                failed = (cfl, n, seed) == (0.05, 400, 2)  # stopped before the run recorded its spacing
                summary = {} if failed else {"spacing": math.sqrt(math.pi / n)}
                results.append(_result(f"{cfl}-{n}-{seed}", "a", sweep, 1.0 / n, status="failed" if failed else "completed", n=n, summary=summary))
    series = refinement_series(results)
    assert [s.setting for s in series] == [(("scene.layout.kind", "random"), ("scheme.timestep.cfl", cfl)) for cfl in (0.1, 0.05)]
    for s in series:
        assert [dx for dx, _ in s.resolutions] == pytest.approx([math.sqrt(math.pi / 100), math.sqrt(math.pi / 400)])
        assert s.sources == ("summary",)
    assert [lv.not_completed for lv in levels(series[1], "e")] == [(), (("failed", 1),)]


def test_without_a_resolution_sweep_there_is_no_series_and_no_section(tmp_path):
    layout = {"kind": "random", "n": 100}
    results = [
        _result(f"c{cfl}-{seed}", "a", {"scene.layout": {**layout, "seed": seed}, "scheme.timestep.cfl": cfl}, 0.01, n=100)
        for cfl in (0.1, 0.05) for seed in (1, 2)
    ]
    assert not any(s.swept for s in refinement_series(results))
    assert section(results, ["e"], tmp_path) == []
    assert list(tmp_path.iterdir()) == []


def test_the_spacing_of_a_case_is_the_recorded_one_else_the_swept_dx_else_from_the_particle_count():
    lattice = {"scene.layout": {"kind": "lattice", "dx": 0.02}}
    assert case_spacing(_result("a", "v", lattice, 0.1, n=900, summary={"spacing": 0.025, "dim": 2.0})) == (0.025, "summary")
    assert case_spacing(_result("b", "v", lattice, 0.1, n=900)) == (0.02, "sweep dx")
    assert case_spacing(_result("c", "v", {}, 0.1, n=1000, summary={"dim": 3.0})) == (pytest.approx(0.1), "particle count")
    assert case_spacing(_result("d", "v", {}, 0.1, n=0, status="failed")) is None


def test_a_measure_is_a_summary_number_or_its_column_at_the_last_output_reached():
    r = _result("a", "v", {}, -0.03, summary={"e_max": -0.5})
    r.outputs = {"0.008": r.outputs["0.008"], "0.002": r.outputs["0.002"]}  # stored order does not decide
    assert measure_value(r, "e") == (0.03, 0.008)
    assert measure_value(r, "e_max") == (0.5, None)
    assert measure_value(r, "other") is None
    stopped = _result("b", "v", {}, 0.0, status="unstable")
    assert measure_value(stopped, "e") == (9.0, 0.002)  # what it reached (the section leaves it out)


# -- the report -----------------------------------------------------------------------------------------


def _at_resolution(case_dir, layout):
    """Put a case written by ``tests/test_report.py``'s helper at another layout (under a
    case id of its own)."""
    n = layout.get("n") or round(math.pi / layout["dx"] ** 2)
    case_dir = case_dir.rename(case_dir.with_name(f"{case_dir.name}_n{n}"))
    status = read_json(case_dir / "status.json")
    status.update(case=case_dir.name, particles=n, sweep={"scene.layout": layout})
    write_json(case_dir / "status.json", status)


def test_the_report_gives_the_orders_verdicts_and_figure_of_a_resolution_sweep(tmp_path, registry):
    root = tmp_path / "results"
    for dx in (0.1, 0.05, 0.025):
        # |ab_error_extent| at 8 ms: order 1 for standard (two seeds: 0.2 dx and 0.6 dx), order 2 for corrected
        for seed, c in ((1, 0.2), (2, 0.6)):
            _at_resolution(_case(root, "standard", seed, c * dx, kind="lattice"), {"kind": "lattice", "dx": dx, "seed": seed})
        _at_resolution(_case(root, "corrected", 1, -2.0 * dx**2, kind="lattice"), {"kind": "lattice", "dx": dx})
    # hybrid: unstable at the finer resolution, so one completed resolution only
    _at_resolution(_case(root, "hybrid", 1, 0.03, kind="lattice"), {"kind": "lattice", "dx": 0.1})
    _at_resolution(_case(root, "hybrid", 2, 0.03, status="unstable", kind="lattice"), {"kind": "lattice", "dx": 0.05})
    write_report(root, registry)
    text = (root / "report.md").read_text()
    start = text.index("## Convergence with resolution")
    assert text.rindex("## scene.layout") < start < text.index("## Speed against error")
    part = text[start : text.index("## Speed against error")]
    table = part[part.index("### |ab_error_extent| at t = 8 ms") :]
    table = table[: table.index("![")]
    assert "| series | dx [m] | particles | seeds | \\|ab_error_extent\\| | observed order |" in table
    assert "| standard | 0.1 | 314 | 2 | 0.04 (mean of 2) | — |" in table  # the mean over the seeds
    assert "| standard | 0.05 | 1257 | 2 | 0.02 (mean of 2) | 1.00 |" in table
    assert "| corrected | 0.025 | 5027 | 1 | 0.00125 | 2.00 |" in table
    assert "| hybrid | 0.05 | 1257 | 0 of 1 completed (1 unstable) | unstable | — |" in table
    assert "| standard | 3 | 1.00 ± 0.00 | converges, order ≈ 1.00 ± 0.00 |" in table
    assert "| corrected | 3 | 2.00 ± 0.00 | converges, order ≈ 2.00 ± 0.00 |" in table
    assert "| hybrid | 1 | — | fewer than two completed resolutions (1): no order |" in table
    assert "± one standard error of the slope" in part
    figures = [line for line in part.splitlines() if line.startswith("![Convergence of |ab_error_extent| at t = 8 ms")]
    assert len(figures) == 1
    name = figures[0][figures[0].index("(figures/") + len("(figures/") : -1]
    assert (root / "figures" / name).stat().st_size > 10_000


# -- self-convergence -----------------------------------------------------------------------------------


def _floor(t):
    """A converged value Q*(t) that is not 0: a model error no refinement removes."""
    return 0.02 + 0.01 * np.sin(900.0 * t)


def _power_law(h, p, t):
    """Q_h(t) = Q*(t) + C(t) h^p, C(t) of changing sign."""
    return _floor(t) - 0.7 * np.cos(700.0 * t) * h**p


@pytest.mark.parametrize("p", [1.0, 2.0])
def test_the_differences_of_a_power_law_fall_at_its_order_whatever_its_floor(p):
    t = np.linspace(0.0, T, 41)
    series = [(t, _power_law(h, p, t)) for h in DX]
    outputs = [{0.002: float(_power_law(h, p, 0.002)), T: float(_power_law(h, p, T))} for h in DX]
    found = self_convergence(DX[::-1], series[::-1], outputs[::-1])  # any order
    assert [(d.coarse, d.fine) for d in found.differences] == list(zip(DX, DX[1:]))
    assert found.orders_at_end == (None, pytest.approx(p, abs=1e-9), pytest.approx(p, abs=1e-9))
    assert found.orders_of_maximum == (None, pytest.approx(p, abs=1e-9), pytest.approx(p, abs=1e-9))
    assert [d.t_end for d in found.differences] == [T, T, T] and [d.rows for d in found.differences] == [40, 40, 40]
    c_end = 0.7 * abs(math.cos(700.0 * T))
    assert [d.at_end for d in found.differences] == pytest.approx([c_end * (a**p - b**p) for a, b in zip(DX, DX[1:])], rel=1e-9)
    assert found.verdict == f"self-converges, order ≈ {p:.2f} ± 0.00"
    assert found.extrapolation.value == pytest.approx(_floor(T), rel=1e-12) and found.extrapolation.time == T
    # against the exact solution (0) the same values have the floor: their |error| does not fall to 0
    errors = [abs(float(_power_law(h, p, T))) for h in DX]
    assert not verdict(DX, errors).startswith("converges")


@pytest.mark.parametrize("p", [1.0, 1.5, 2.0])
@pytest.mark.parametrize("r", [2.0, 3.0])
def test_richardson_returns_the_converged_value_of_an_exact_power_law(p, r):
    dx = [0.3, 0.1, 0.1 / r, 0.1 / r**2]  # the coarsest at another ratio: only the three finest count
    q_star, c = 0.0123, -0.7
    values = [q_star + c * h**p for h in dx]
    values[0] = 55.0
    found = richardson(dx, values)
    assert found.value == pytest.approx(q_star, rel=1e-12) and found.order == pytest.approx(p, rel=1e-12)
    assert found.spacings == pytest.approx(dx[1:]) and found.reason == ""
    assert values[-1] != pytest.approx(q_star, rel=1e-4)  # the finest value alone is not it


def test_richardson_makes_no_extrapolation_without_monotone_convergence():
    dx = [0.1, 0.05, 0.025]
    growing = richardson(dx, [0.0, 0.01, 0.03])
    assert growing.value is None and growing.order == pytest.approx(-1.0) and growing.reason == "the observed order -1.00 is not positive"
    oscillating = richardson(dx, [0.0, 0.02, 0.01])
    assert oscillating.value is None and oscillating.reason == "the differences change sign (oscillatory convergence)"
    equal = richardson(dx, [0.3, 0.3, 0.1])
    assert equal.value is None and equal.order is None and "exactly 0" in equal.reason
    with pytest.raises(SphkitError, match="needs three resolutions"):
        richardson(dx[:2], [0.1, 0.2])
    with pytest.raises(SphkitError, match="two values at the spacing 0.05"):
        richardson([0.1, 0.05, 0.05], [0.1, 0.2, 0.3])


def test_the_finer_series_is_interpolated_onto_the_coarser_times_exactly_for_a_series_linear_in_t():
    t_coarse = np.linspace(0.0, T, 9)  # 0, 1, ..., 8 ms
    t_fine = np.array([0.0035, 0.0, 0.0004, 0.0013, 0.0029, 0.0051, 0.0075, 0.0066])  # unsorted, ends at 7.5 ms
    q_fine = -1.0 + 40.0 * t_fine
    q_fine[3] = np.nan  # a row without a value is left out
    t, d = series_difference(t_coarse, 3.0 + 250.0 * t_coarse, t_fine, q_fine)
    # the overlap: t = 0 left out, the coarse times from the fine series' first time after 0 to its last
    assert t == pytest.approx([0.001 * k for k in range(1, 8)], abs=1e-15)
    assert d == pytest.approx(4.0 + 210.0 * t, rel=1e-13)
    assert series_difference([0.001, 0.002], [1.0, 2.0], [0.003, 0.004], [1.0, 2.0])[0].size == 0  # no overlap
    with pytest.raises(SphkitError, match="one value per time"):
        series_difference([0.0, 1.0], [1.0], [0.0, 1.0], [1.0, 2.0])


def test_the_seed_mean_is_taken_at_the_first_seeds_times_the_others_interpolated():
    first, second = np.array([0.0, 0.001, 0.002, 0.003, 0.004]), np.array([0.0, 0.0007, 0.0018, 0.0031])
    t, mean = seed_mean_series([(first, 1.0 + 100.0 * first), (second, 3.0 - 300.0 * second)])
    assert t == pytest.approx([0.001, 0.002, 0.003]) and mean == pytest.approx(2.0 - 100.0 * t, rel=1e-13)
    t, one = seed_mean_series([(first, first**2)])
    assert t == pytest.approx(first[1:]) and one == pytest.approx(first[1:] ** 2)


def test_differences_that_grow_with_refinement_do_not_self_converge():
    t = np.linspace(0.0, T, 9)
    values = [0.01 * np.sin(800.0 * t) / h for h in DX]  # diverges as 1/h
    found = self_convergence(DX, list(zip([t] * 4, values)), [{T: float(v[-1])} for v in values])
    assert found.orders_of_maximum == (None, pytest.approx(-1.0), pytest.approx(-1.0))
    assert found.verdict == (
        "does not self-converge: the difference at the finest dx = 0.0125 is not below the one at the coarsest dx = 0.05"
    )
    assert found.extrapolation.value is None and found.extrapolation.reason == "the observed order -1.00 is not positive"
    two = self_convergence(DX[:2], list(zip([t] * 2, values[:2])), [{T: 1.0}, {T: 2.0}])
    assert two.verdict == "fewer than two nonzero differences between successive resolutions (1): no order"
    assert two.extrapolation.reason == "fewer than three resolutions (2)"


def _series_result(root, case_id, dx, q, *, status="completed", summary=None, name="e"):
    """A case at lattice spacing ``dx`` whose ``name`` is ``q(t)`` in its series.csv and outputs."""
    d = root / case_id
    d.mkdir(parents=True)
    times = np.linspace(0.0, T, 9) + np.r_[0.0, [1e-5 * dx] * 7, 0.0]
    write_csv(d / "series.csv", [{"t": float(s), name: float(q(s))} for s in times])
    outputs = {f"{s:g}": {name: float(q(s))} for s in (0.002, T)}
    sweep = {"scene.layout": {"kind": "lattice", "dx": dx}}
    return CaseResult(case_id, "a", status, "", d, sweep=sweep, outputs=outputs, summary=summary or {})


def test_a_whole_run_number_gets_no_self_convergence_table_and_a_resolution_that_stopped_is_left_out(tmp_path):
    results = [_series_result(tmp_path, f"c{dx}", dx, lambda t, dx=dx: 0.01 + dx * t) for dx in DX]
    text = "\n".join(section(results, ["e"], tmp_path))
    assert "#### Self-convergence of e" in text
    summary = [_series_result(tmp_path / "s", f"c{dx}", dx, lambda t: t, summary={"e": 0.1 * dx}) for dx in DX]
    text = "\n".join(section(summary, ["e"], tmp_path))
    assert "### |e| over the whole run (a summary number)" in text and "Self-convergence" not in text
    results[1] = _series_result(tmp_path / "u", "u", DX[1], lambda t: 0.01 + DX[1] * t, status="unstable")
    lvs = self_levels(refinement_series(results)[0], "e")
    assert [lv.left_out for lv in lvs] == ["", "0 of 1 completed (1 unstable)", "", ""]
    assert lvs[1].series is None and lvs[0].series is not None


def _with_series(case_dir, q):
    """Give a case written by ``tests/test_report.py``'s helper the time series ``q(t)`` of
    ``ab_error_extent`` (rows at slightly different times per resolution) and the same values
    at its outputs."""
    dx = read_json(case_dir / "status.json")["sweep"]["scene.layout"].get("dx", 0.1)
    times = [0.0] + [0.001 * k + 2e-5 * dx for k in range(1, 8)] + [T]
    write_csv(case_dir / "series.csv", [{"t": t, "ab_error_extent": q(t)} for t in times])
    metrics = read_json(case_dir / "metrics.json")
    for key, row in metrics["outputs"].items():
        row["ab_error_extent"] = q(float(key))
    write_json(case_dir / "metrics.json", metrics)
    return case_dir


def test_the_report_gives_the_self_convergence_of_a_scheme_whose_error_has_a_floor(tmp_path, registry):
    root = tmp_path / "results"

    def case(variant, seed, dx, q, status="completed"):
        d = _with_series(_case(root, variant, seed, 0.01, status=status, kind="lattice"), q)
        _at_resolution(d, {"kind": "lattice", "dx": dx, "seed": seed})

    for dx in (0.1, 0.05, 0.025):
        # standard: 0.05 - c dx t/T, c = 0.2 and 0.6 by seed: |error| rises towards the floor 0.05 (no
        # convergence against exact), the seed means' differences fall at order 1
        for seed, c in ((1, 0.2), (2, 0.6)):
            case("standard", seed, dx, lambda t, c=c, dx=dx: (0.05 - c * dx) * t / T)
        case("corrected", 1, dx, lambda t, dx=dx: (0.02 + dx**2) * t / T)  # order 2 towards 0.02
        # hybrid: unstable at dx = 0.05, so one difference, 0.1 to 0.025
        case("hybrid", 1, dx, lambda t, dx=dx: (0.03 + dx) * t / T, status="unstable" if dx == 0.05 else "completed")
    write_report(root, registry)
    text = (root / "report.md").read_text()
    part = text[text.index("## Convergence with resolution") : text.index("## Speed against error")]
    exact = part[part.index("### |ab_error_extent| at t = 8 ms") :]
    assert "| standard | 3 | " in exact and "| does not converge: the error at the finest dx = 0.025 is not below" in exact
    start = exact.index("#### Self-convergence of ab_error_extent")
    assert exact.index("![Convergence of |ab_error_extent|") < start  # after the against-exact tables and figure
    table = exact[start:]
    assert "**Self-convergence.** Below each time-series measure: the differences between successive resolutions. They fall to zero for a scheme that converges, whatever the model's own error" in part
    assert part.index("**Self-convergence.**") < part.index("### |ab_error_extent|")
    assert "| series | dx [m], coarse → fine | \\|d\\| at t = 8 ms | observed order | largest \\|d\\| over t | observed order |" in table
    # the seed means: 0.05 - 0.4 dx at 8 ms
    assert "| standard | 0.1 → 0.05 | 0.02 | — | 0.02 | — |" in table
    assert "| standard | 0.05 → 0.025 | 0.01 | 1.00 | 0.01 | 1.00 |" in table
    assert "| corrected | 0.05 → 0.025 | 0.00187 | 2.00 | 0.00187 | 2.00 |" in table  # 0.001875, to 3 digits
    assert "| hybrid | dx = 0.05 left out: 0 of 1 completed (1 unstable) | — | — | — | — |" in table
    assert "| hybrid | 0.1 → 0.025 | 0.075 | — | 0.075 | — |" in table
    assert "| standard | 3 | 0.05 at t = 8 ms (p = 1.00, from dx = 0.1, 0.05, 0.025) | self-converges, order ≈ 1.00 |" in table
    assert "| corrected | 3 | 0.02 at t = 8 ms (p = 2.00, from dx = 0.1, 0.05, 0.025) | self-converges, order ≈ 2.00 |" in table
    assert (
        "| hybrid | 2 | no extrapolation: fewer than three resolutions (2) | "
        "fewer than two nonzero differences between successive resolutions (1): no order |"
    ) in table
    assert "Self-convergence of ab_error_map" not in part  # the series.csv have no ab_error_map column


def test_with_refinement_ratios_that_differ_the_order_uses_the_ratio_of_the_finer_pair():
    dx = [0.1, 0.05, 0.0125]  # ratios 2 and 4; Q = dx, so the differences are 0.05 and 0.0375
    t = np.linspace(0.0, T, 5)
    found = self_convergence(dx, [(t, h * t / T) for h in dx], [{T: h} for h in dx])
    approximation = math.log(0.05 / 0.0375) / math.log(4.0)  # 0.21, not the power law's 1
    assert found.orders_of_maximum[1] == pytest.approx(approximation) and found.orders_at_end[1] == pytest.approx(approximation)
    assert found.extrapolation.order == pytest.approx(approximation)


def test_an_error_that_falls_to_a_floor_stalls_and_the_differences_self_converge():
    """e = 0.0032 + 0.001 dx falls at every refinement, with a fitted order near 0: a floor,
    not convergence; its differences between resolutions fall at order 1."""
    from sphkit.results.convergence import STALLED_ORDER, verdict

    dx = [0.05, 0.025, 0.0125, 0.00625]
    floor = [0.0032 + 0.001 * h for h in dx]
    text = verdict(dx, floor)
    assert text.startswith("does not converge: it stalls near 0.0032") and f"below {STALLED_ORDER:g}" in text
    diffs = [a - b for a, b in zip(floor, floor[1:])]
    assert verdict(dx[1:], diffs, of="difference", verb="self-converge").startswith("self-converges, order ≈ 1.00")
