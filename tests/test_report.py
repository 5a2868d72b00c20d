"""The report's statistics over seeds, its claim verdicts and its energy section, on
synthetic case directories whose numbers are known."""

from __future__ import annotations

import math

import pytest

import sphkit
from sphkit.contract.output import write_csv, write_json
from sphkit.results.report import write_report
from sphkit.run.casedir import collect_results
from sphkit.study.model import ClaimRule
from sphkit.results.verdicts import Spread, by_layout, decide, layout_label, rule_statement, seed_of, seed_statistics, value_at, win_fractions

T = 8.0e-3


def _case(root, variant, seed, err, *, status="completed", fit=None, energy=None, drift=None, kind="random", noise=None):
    """One case directory: ``err`` (and ``fit``) is ``ab_error_map`` (``ab_error_extent``) at
    2 ms and 8 ms; ``None`` at 8 ms for a case that stopped before. ``noise`` is the noise
    watch's summary (``noise_growth``, ``noise_flagged``, ...) and gives the series a
    ``noise_fraction`` column."""
    layout = {"kind": kind, "n": 100, "seed": seed} if kind == "random" else {"kind": "lattice", "dx": 0.1}
    case_id = f"{variant}-{kind}_seed{seed}"
    d = root / case_id
    d.mkdir(parents=True)
    outputs = {"0.002": {"t": 0.002, "ab_error_map": err * 0.5, "ab_error_extent": (fit or err) * 0.5}}
    if status == "completed":
        outputs["0.008"] = {"t": T, "ab_error_map": err, "ab_error_extent": fit if fit is not None else err}
    summary = {"ab0_error_extent": -0.02}
    if energy is not None:
        summary.update(E_drift_end=drift, E_drift_max=abs(drift) * 1.5, energy_balance=energy)
    if noise is not None:
        summary.update(noise)
    write_json(d / "metrics.json", {"outputs": outputs, "summary": summary})
    series = [{"t": 0.0, "ab_error_map": 0.0, "E_drift": 0.0}, {"t": 0.002, "ab_error_map": err * 0.5, "E_drift": (drift or 0.0) / 2}]
    if noise is not None:
        for row, value in zip(series, (0.0, 1e-5), strict=True):
            row["noise_fraction"] = value
    write_csv(d / "series.csv", series)
    (d / "config.yaml").write_text(
        f"study: synthetic\ncase: {case_id}\nvariant: {variant}\nscene: {{name: elliptical_drop}}\n"
        "run: {t_end: 0.008, output_times: [0.002, 0.008]}\n"
    )
    write_json(
        d / "status.json",
        {
            "case": case_id,
            "variant": variant,
            "status": status,
            "reason": "" if status == "completed" else "density left the band",
            "particles": 100,
            "steps": 10,
            "wall_time": 1.0,
            "t_reached": T if status == "completed" else 0.003,
            "sweep": {"scene.layout": layout},
        },
    )
    return d


BEATS = ClaimRule(rule="beats", method="corrected", other="standard", measure="ab_error_map", time=T, at_least=7, of=8, also=["ab_error_extent"])
ALIKE = ClaimRule(rule="alike", method="hybrid", other="corrected", measure="ab_error_map", time=T)


@pytest.fixture
def study_dir(tmp_path):
    root = tmp_path / "results"
    for s in range(1, 9):
        # corrected: 1 % + s/1000, lower than standard's 2 % in 7 of 8 seeds (not seed 8); by the
        # fit the order is reversed
        _case(root, "corrected", s, 0.01 + 0.001 * s if s < 8 else 0.05, fit=0.03, energy=1e-14, drift=1e-5 * s)
        _case(root, "standard", s, -0.02, fit=0.01, energy=0.2, drift=0.01)
        _case(root, "hybrid", s, 0.0, status="unstable" if s <= 3 else "completed", energy=1.3, drift=2.0)
    _case(root, "corrected", 0, 0.001, kind="lattice", fit=0.001)
    _case(root, "standard", 0, 0.05, kind="lattice", fit=0.04)
    return root


def test_seeds_are_set_aside_to_find_the_layout():
    sweep = {"scene.layout": {"kind": "random", "n": 1308, "seed": 3}, "scheme.timestep.cfl": 0.1}
    assert seed_of(sweep) == (3,)
    assert layout_label(sweep) == "scene.layout = kind=random, n=1308"
    assert seed_of({"scene.layout": {"kind": "lattice", "dx": 0.1}}) == ()
    assert seed_of({"scene.layout.seed": 4}) == (4,) and layout_label({"scene.layout.seed": 4}) == "all cases"


def test_spread_over_seeds():
    sp = Spread.of([1.0, 2.0, 3.0, 6.0])
    assert (sp.n, sp.mean, sp.min, sp.max) == (4, 3.0, 1.0, 6.0)
    assert sp.std == pytest.approx(math.sqrt(14 / 3))
    assert Spread.of([2.5]).std == 0.0 and Spread.of([]) is None


def test_statistics_and_win_fractions(study_dir):
    random = by_layout(collect_results(study_dir))["scene.layout = kind=random, n=100"]
    stats = seed_statistics(random, ["ab_error_map"], [0.002, T])
    reached, n, spreads = stats[("corrected", T)]
    expected = [0.01 + 0.001 * s for s in range(1, 8)] + [0.05]
    assert (reached, n) == (8, 8)
    assert spreads["ab_error_map"].mean == pytest.approx(sum(expected) / 8)
    assert spreads["ab_error_map"].max == 0.05 and spreads["ab_error_map"].min == pytest.approx(0.011)
    assert stats[("hybrid", T)][:2] == (5, 8) and stats[("hybrid", 0.002)][:2] == (8, 8)
    wins = win_fractions(random, "ab_error_map", T)
    assert wins[("corrected", "standard")] == (7, 8) and wins[("standard", "corrected")] == (1, 8)
    # the hybrid has |error| 0 where it got there (5 seeds); where it stopped, corrected wins
    assert wins[("hybrid", "corrected")] == (5, 8) and wins[("corrected", "hybrid")] == (3, 8)


def test_the_claim_rules_decide_per_layout_with_their_numbers(study_dir):
    layouts = by_layout(collect_results(study_dir))
    random, lattice = layouts["scene.layout = kind=random, n=100"], layouts["scene.layout = kind=lattice, dx=0.1"]
    v = decide(BEATS, random, "random")
    assert v.outcome == "holds" and "lower in 7 of 8 seeds (needs 7)" in v.detail
    (measure, outcome, detail), = v.also
    assert (measure, outcome) == ("ab_error_extent", "fails") and "lower in 0 of 8" in detail  # the fit reverses it
    v = decide(BEATS, lattice, "lattice")
    assert v.outcome == "holds" and "lower in 1 of 1 case (needs 1)" in v.detail
    v = decide(ALIKE, random, "random")
    assert v.outcome == "not decidable" and v.detail.startswith("hybrid unstable in 3 of 8 seeds")
    assert decide(ALIKE, lattice, "lattice").detail == "no case of hybrid in this layout"
    one = ClaimRule(rule="beats", method="standard", other="corrected", measure="ab_error_map", time=T, at_least=7, of=8)
    assert decide(one, random, "random").outcome == "fails"


def test_alike_within_and_beyond_the_seed_spread(tmp_path):
    for s in range(1, 5):
        _case(tmp_path, "a", s, 0.01 * s)
        _case(tmp_path, "b", s, 0.01 * s + 0.002)  # std of a, b: 1.29 %; mean difference 0.2 %
        _case(tmp_path, "c", s, 0.01 * s + 0.05)  # mean difference 5 %
    results = collect_results(tmp_path)
    near = decide(ClaimRule(rule="alike", method="b", other="a", measure="ab_error_map", time=T), results, "x")
    far = decide(ClaimRule(rule="alike", method="c", other="a", measure="ab_error_map", time=T), results, "x")
    assert near.outcome == "holds" and "mean difference +0.20 % against a seed spread of 1.29 %" in near.detail
    assert far.outcome == "fails" and "+5.00 %" in far.detail


def test_alike_within_a_relative_tolerance_decides_one_case_per_variant(tmp_path):
    _case(tmp_path, "a", 1, 0.010)
    _case(tmp_path, "b", 1, 0.012)  # 0.2 % apart: a sixth of the larger
    _case(tmp_path, "c", 1, 0.020)  # half of the larger
    results = collect_results(tmp_path)
    spread = ClaimRule(rule="alike", method="b", other="a", measure="ab_error_map", time=T)
    assert decide(spread, results, "x").outcome == "not decidable"  # one case: no seed spread
    near = decide(spread.model_copy(update={"within": 0.25}), results, "x")
    far = decide(ClaimRule(rule="alike", method="c", other="a", measure="ab_error_map", time=T, within=0.25), results, "x")
    assert near.outcome == "holds" and "differ by 16.7 % of the larger (allowed 25 %; one case each)" in near.detail
    assert far.outcome == "fails" and "1.00 %" in far.detail and "2.00 %" in far.detail
    assert "differ by at most 25 % of the larger" in rule_statement(near.rule)


def test_the_report_states_the_rules_verdicts_statistics_and_energy(study_dir):
    write_report(study_dir, sphkit.build_registry(), claim=[BEATS, ALIKE])
    text = (study_dir / "report.md").read_text()
    claim = text[text.index("## The paper's claim") : text.index("## Summary")]
    assert "1. corrected beats standard if its |ab_error_map| at 8 ms is lower in at least 7 of 8 seeds." in claim
    assert "| 1 | scene.layout = kind=random, n=100 | **holds** | lower in 7 of 8 seeds (needs 7)" in claim
    assert "not decidable** | hybrid unstable in 3 of 8 seeds" in claim
    assert "fails: lower in 0 of 8 seeds" in claim  # the verdict by the fit, beside it
    group = text[text.index("## scene.layout = kind=random, n=100") :]
    assert "| corrected | 8 ms | 8 of 8 | +1.85 % ± 1.29 % [+1.10 %, +5.00 %]" in group
    assert "| hybrid | 8 ms | 5 of 8 |" in group
    assert "| corrected | — | 3/8 | 7/8 |" in group  # win fractions (columns: corrected, hybrid, standard)
    assert "By |ab_error_extent|:" in group and "(a different order)" in group
    energy = text[text.index("## Energy") :]
    assert "| corrected | 1.00e-14 | 8 | 4.50e-05 [1.00e-05, 8.00e-05] | 1.20e-04 |" in energy
    assert "| hybrid | 1.3 | 8 | 2 [2, 2] | 3 |" in energy
    assert "| standard-random_seed1 | standard | completed | 0.01 | 0.015 | 0.2 |" in energy
    assert any(p.name.endswith("_energy_drift.png") for p in (study_dir / "figures").iterdir())
    # ``sphkit report DIR`` decides the stored rules again
    (study_dir / "report.md").unlink()
    write_report(study_dir, sphkit.build_registry())
    assert claim.splitlines()[4] in (study_dir / "report.md").read_text()


def test_without_claim_rules_the_scenes_declared_alternative_measure_is_reported_beside_the_primary(tmp_path):
    # a study without rules (like the cost study): the drop declares ab_error_extent, so the
    # rankings and the cheapest-scheme table come again by it, and here they differ
    for variant, err, fit in (("corrected", 0.004, 0.03), ("standard", 0.05, 0.002)):
        config = _case(tmp_path, variant, 0, err, fit=fit, kind="lattice") / "config.yaml"
        config.write_text(config.read_text().replace("{name: elliptical_drop}", "{name: elliptical_drop, layout: {kind: lattice, dx: 0.1}}"))
    write_report(tmp_path, sphkit.build_registry())
    text = (tmp_path / "report.md").read_text()
    assert "each ranking is shown again by |ab_error_extent|" in text
    group = text[text.index("## scene.layout") : text.index("## Speed against error")]
    assert "By |ab_error_extent|: standard" in group and "(a different order)" in group
    cheapest = text[text.index("## The cheapest scheme for a given error") :]
    assert "The same runs by |ab_error_extent|, another measure of the same error (the ranking above is by |ab_error_map|):" in cheapest
    assert "| 0.5 % | corrected | lattice | 100 | 1 | 0.4 % |" in cheapest
    assert "below 0.5 % standard (lattice, 100) instead of corrected (lattice, 100)" in cheapest


def test_no_energy_section_without_energy_accounting(tmp_path):
    _case(tmp_path, "a", 1, 0.01)
    write_report(tmp_path)
    assert "## Energy" not in (tmp_path / "report.md").read_text()


def test_reference_points_are_drawn_and_listed_and_a_missing_file_is_said(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the file is relative to the working directory, like outputs.dir
    root = tmp_path / "results"
    for variant, err in (("corrected", 0.001), ("standard", 0.05)):
        config = _case(root, variant, 0, err, kind="lattice") / "config.yaml"
        config.write_text(config.read_text().replace("{name: elliptical_drop}", "{name: elliptical_drop, layout: {kind: lattice, dx: 0.1}}"))
    refs = tmp_path / "refs.csv"
    refs.write_text("method,group,particles,wall_time,ab_error_map\nPySPH,lattice,100,0.25,0.004\nPySPH,lattice,400,2.0,-0.0005\n")
    write_report(root, sphkit.build_registry(), claim=[BEATS], reference_points="refs.csv")
    text = (root / "report.md").read_text()
    section = text[text.index("## The cheapest scheme for a given error") :]
    # below 0.4 %: the corrected case (0.1 %, 1 s), four times PySPH's 0.25 s; below 0.05 %: none
    assert "| PySPH | lattice | 100 | 0.25 | 0.4 % | corrected (lattice, 100): 0.1 % | 1 | 4.00 |" in section
    assert "| PySPH | lattice | 400 | 2 | 0.05 % | none |" in section
    assert "Reference points from `refs.csv` (2 runs)." in section
    # ``sphkit report DIR`` uses the stored file again; without the file the report says so
    refs.unlink()
    write_report(root, sphkit.build_registry())
    text = (root / "report.md").read_text()
    assert "| PySPH |" not in text and "`refs.csv` (the study's `report.reference_points`) does not exist" in text
    assert "1. corrected beats standard" in text  # the stored claim rules still decide


def test_the_noise_section_warns_of_flagged_cases_and_plots_the_noise(tmp_path):
    _case(tmp_path, "corrected", 0, 0.01, kind="lattice", noise={"noise_growth": 14.5, "noise_flagged": 1.0, "noise_onset": 0.0052, "noise_fraction_end": 4e-4})
    _case(tmp_path, "standard", 0, 0.05, kind="lattice", noise={"noise_growth": 2.1, "noise_flagged": 0.0, "noise_fraction_end": 1e-5})
    text = write_report(tmp_path, sphkit.build_registry()).read_text()
    section = text.split("## Particle noise", 1)[1].split("\n## ", 1)[0]
    assert "**Warning: corrected-lattice_seed0** (corrected): its particle noise grows by 14.5x" in section
    assert "from t = 5.2 ms" in section and "Warning: standard" not in section
    assert "| standard-lattice_seed0 | standard | completed | 1.00e-05 | — | 2.1 | no |" in section
    figure = next(line for line in section.splitlines() if line.startswith("![Particle noise"))
    assert (tmp_path / "figures" / figure.split("(figures/")[1].rstrip(")")).exists()


def test_a_report_of_cases_without_noise_has_no_noise_section(tmp_path):
    _case(tmp_path, "standard", 0, 0.05, kind="lattice")
    assert "## Particle noise" not in write_report(tmp_path, sphkit.build_registry()).read_text()


def test_a_claim_can_compare_a_whole_run_measure_for_cases_that_got_to_its_time(tmp_path):
    """value_at takes a column the outputs lack from the case's summary (an error's largest value
    over the run), but only for a case that reached the rule's time."""
    from sphkit.run.casedir import CaseResult

    done = CaseResult("a", "x", "completed", "", tmp_path, outputs={"0.008": {"ab_error_map": 0.001}}, summary={"ab_error_map_max": 0.004})
    cut = CaseResult("b", "x", "unstable", "", tmp_path, outputs={"0.002": {"ab_error_map": 0.001}}, summary={"ab_error_map_max": 0.004})
    assert value_at(done, "ab_error_map_max", T) == 0.004 and value_at(done, "ab_error_map", T) == 0.001
    assert value_at(cut, "ab_error_map_max", T) is None
    assert value_at(done, "ab_error_map_rms", T) is None
