"""The report's figures as a referee reads them, and every sweep axis as an axis.

Two tiny drop studies are run and reported: the stand-in study (two variants, a CFL sweep)
and one that sweeps a scheme parameter (``scheme.h_factor``) over random layouts of two
seeds. Every figure the report saves is checked on its matplotlib objects
(:func:`sphkit.results.figures.figure_problems`: labelled axes with units, limits that show
every curve, legends beside the data, no text cut off or overlapping, readable log ticks),
and the scheme parameter must be an axis everywhere: its own legend entries, table column,
verdict rows and Pareto configurations, with the layouts' seeds as the only seeds.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from tiny_study import one_thread, tiny_study  # noqa: F401  (one_thread is a fixture)

from sphkit import build_registry, run_study
from sphkit.results import figures
from sphkit.results.figures import figure_problems, legend_labels
from sphkit.results.report import write_report
from sphkit.results.verdicts import by_layout, by_setting, seed_of
from sphkit.run.casedir import collect_results

H_SWEEP = """sweep:
  product:
    scene.layout: [{kind: random, n: 200, seed: 1, min_separation: 0.5}, {kind: random, n: 200, seed: 2, min_separation: 0.5}]
    scheme.h_factor: [1.2, 1.5]
"""
CLAIM = [{"rule": "beats", "method": "corrected", "other": "standard", "measure": "ab_error_map", "time": 4.0e-4, "at_least": 1, "of": 2}]


def _report(root: Path, monkeypatch: pytest.MonkeyPatch, claim: Any = None) -> tuple[str, dict[str, Any]]:
    """Write the report of ``root``; the text and, per figure file, its problems and legend."""
    seen: dict[str, Any] = {}
    save = figures.save_figure

    def checked(fig: Any, path: Path) -> Path:
        name = Path(path).name
        seen[name] = {"problems": figure_problems(fig, name=name), "legend": legend_labels(fig), "axes": fig.axes}
        return save(fig, path)

    monkeypatch.setattr(figures, "save_figure", checked)
    path = write_report(root, build_registry(), claim=claim)
    return path.read_text(), seen


@pytest.fixture(scope="module")
def h_study(tmp_path_factory: pytest.TempPathFactory, one_thread: None) -> Path:  # noqa: F811
    root = tmp_path_factory.mktemp("hsweep")
    study = root / "study.yaml"
    study.write_text(tiny_study("hsweep", sweep=None, extra=H_SWEEP))
    run_study(study, root / "out", workers=1, report=False)
    return root / "out"


@pytest.fixture(scope="module")
def tiny_results(tmp_path_factory: pytest.TempPathFactory, one_thread: None) -> Path:  # noqa: F811
    root = tmp_path_factory.mktemp("tiny")
    study = root / "study.yaml"
    study.write_text(tiny_study("tiny"))
    run_study(study, root / "out", workers=1, report=False)
    return root / "out"


def test_every_figure_of_the_stand_in_study_passes_the_check(tiny_results: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    text, seen = _report(tiny_results, monkeypatch)
    assert len(seen) >= 8, sorted(seen)
    assert {k: v["problems"] for k, v in seen.items() if v["problems"]} == {}
    # the CFL sweep is a coordinate: one legend entry per variant and value
    fig1 = next(v for k, v in seen.items() if k.endswith("fig1_initial_and_error.png"))
    assert sorted(fig1["legend"]) == sorted(f"{v}, timestep.cfl = {c}" for v in ("standard", "corrected") for c in (0.2, 0.3))
    # no seeds: nothing is a mean over seeds, no count of seeds, no seed column
    assert "seeds" not in text.lower(), [ln for ln in text.splitlines() if "seeds" in ln.lower()][:3]


def test_every_figure_of_a_scheme_sweep_passes_the_check_with_the_swept_values_in_the_legends(
    h_study: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    text, seen = _report(h_study, monkeypatch, claim=CLAIM)
    assert {k: v["problems"] for k, v in seen.items() if v["problems"]} == {}
    series = [f"{v}, h_factor = {h}" for v in ("standard", "corrected") for h in (1.2, 1.5)]
    for name in ("fig1_initial_and_error", "series_0", "noise", "energy_drift"):
        fig = next(v for k, v in seen.items() if name in k)
        assert sorted(lab for lab in fig["legend"] if "reference" not in lab) == sorted(series), (name, fig["legend"])
    speed = seen["speed_vs_error.png"]
    assert sorted(speed["legend"]) == sorted(series)
    assert len(speed["axes"]) == 1  # one particle count: no empty particles panel
    pareto = seen["pareto.png"]
    assert {f"{v} (h_factor = {h})" for v in ("standard", "corrected") for h in (1.2, 1.5)} <= set(pareto["legend"])
    assert any(lab.startswith("layout: ") for lab in pareto["legend"])  # the marker legend the caption promises
    # fig2: one row per variant and setting, each row labelled with its setting
    fig2 = next(v for k, v in seen.items() if "fig2" in k)
    rows = [ax.get_ylabel() for ax in fig2["axes"] if ax.get_ylabel()]
    assert len(rows) == 4 and all("h_factor = " in r and "[m]" in r for r in rows), rows


def test_a_scheme_sweep_is_a_coordinate_and_only_declared_seeds_are_seeds(h_study: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    results = collect_results(h_study)
    assert len(results) == 8
    assert {seed_of(r) for r in results} == {(1,), (2,)}
    layouts = by_layout(results)
    assert list(layouts) == ["scene.layout = kind=random, n=200, min_separation=0.5"]
    settings = by_setting(layouts[next(iter(layouts))])
    assert sorted(s["scheme.h_factor"] for s, _ in settings) == [1.2, 1.5] and all(len(s) == 1 for s, _ in settings)
    assert all(len(members) == 4 for _, members in settings)  # 2 variants x 2 seeds each
    text, _ = _report(h_study, monkeypatch, claim=CLAIM)
    # the summary table has the swept values as columns, the seed last
    head = next(ln for ln in text.splitlines() if ln.startswith("| case | variant"))
    assert re.search(r"\| h_factor \|.*layout\.seed \|", head), head
    assert "layout.kind" not in head and "Every case has layout.kind = random" in text  # the same in every case: said once
    assert head.count("|") <= 14, head  # the ranking columns only: the rest is in summary.csv
    # the claim is decided per setting, over the two seeds of each
    verdicts = [ln for ln in text.splitlines() if ln.startswith("| 1 |")]
    assert len(verdicts) == 2 and all("of 2 seeds" in v for v in verdicts), verdicts
    assert "h_factor = 1.2" in verdicts[0] and "h_factor = 1.5" in verdicts[1]
    # two seeds per Pareto configuration, not four
    pareto_rows = [ln for ln in text.splitlines() if re.match(r"\| [0-9.]+ % \| \w+ \(h_factor", ln)]
    assert pareto_rows and all("| 2 |" in ln for ln in pareto_rows if "none of" not in ln), pareto_rows
    assert "Over the 2 seeds" in text


def test_the_check_finds_what_a_referee_would_object_to() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4, 3))
    ax.plot([0, 1, 2], [0, 5, 1], label="a")
    ax.set_ylim(0, 2)  # clips the peak
    ax.set_xlabel("t")  # no unit, and no y label
    ax.legend(loc="upper right")  # over the data
    ax.set_title("a title far too long to fit in a figure this narrow, running off both of its edges")
    found = figure_problems(fig, name="bad")
    plt.close(fig)
    assert any("y axis has no label" in p for p in found), found
    assert any("'t' gives no [unit]" in p for p in found), found
    assert any("outside the limits" in p for p in found), found
    assert any("legend lies over panel 1" in p for p in found), found
    assert any("cut off" in p and "title" in p for p in found), found
    fig, ax = plt.subplots(figsize=(4, 3), layout="constrained")
    ax.loglog([2.0, 3.0, 4.0], [1.0, 2.0, 3.0])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [-]")
    found = figure_problems(fig, name="log")
    plt.close(fig)
    assert any("multiples of 10^0" in p or "labelled tick" in p for p in found), found
