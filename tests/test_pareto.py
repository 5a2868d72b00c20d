"""sphkit.results.pareto: points from summary rows, the Pareto front, the cheapest variant per
tolerance, the figure and the report section."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sphkit.results import pareto
from sphkit.contract.errors import SphkitError

ROWS = [
    {"variant": "standard", "group": "lattice", "particles": 1257, "wall_time": 1.0, "err": 0.02},
    {"variant": "standard", "group": "lattice", "particles": 5025, "wall_time": 4.0, "err": -0.004},
    {"variant": "corrected", "group": "lattice", "particles": 1257, "wall_time": 2.0, "err": 0.006},
    {"variant": "corrected", "group": "lattice", "particles": 5025, "wall_time": 9.0, "err": 0.0008},
    {"variant": "standard_corrected", "group": "random", "particles": 1308, "wall_time": 3.0, "err": 0.03},
    {"variant": "broken", "group": "random", "particles": 1308, "wall_time": 0.5, "err": 1e-9, "status": "unstable"},
    {"variant": "no_error", "group": "random", "particles": 1308, "wall_time": 0.5, "err": None},
    {"variant": "nan", "group": "random", "particles": 1308, "wall_time": 0.5, "err": math.nan},
]


def test_points_keep_completed_rows_with_finite_numbers_and_take_the_absolute_error():
    pts = pareto.points(ROWS, "err")
    assert [p.method for p in pts] == ["standard", "standard", "corrected", "corrected", "standard_corrected"]
    assert pts[1].error == 0.004


def test_front_and_cheapest_on_a_known_set():
    pts = pareto.points(ROWS, "err")
    best = pareto.front(pts)
    assert [(p.method, p.cost) for p in best] == [("standard", 1.0), ("corrected", 2.0), ("standard", 4.0), ("corrected", 9.0)]
    assert pareto.cheapest(pts, 0.01).cost == 2.0  # corrected at 0.6 %
    assert pareto.cheapest(pts, 0.005).cost == 4.0  # standard at 0.4 %
    assert pareto.cheapest(pts, 0.001).cost == 9.0
    assert pareto.cheapest(pts, 1e-4) is None


@given(st.lists(st.tuples(st.floats(1e-3, 1e3), st.floats(1e-6, 1.0)), min_size=1, max_size=30))
def test_front_is_exactly_the_non_dominated_points(pairs):
    pts = [pareto.Point("m", "g", 1, c, e) for c, e in pairs]
    best = pareto.front(pts)

    def dominated(p):
        return any(q.cost <= p.cost and q.error <= p.error and (q.cost < p.cost or q.error < p.error) for q in pts)

    non_dominated = {(p.cost, p.error) for p in pts if not dominated(p)}
    assert {(p.cost, p.error) for p in best} == non_dominated
    for a, b in itertools.pairwise(best):
        assert a.cost <= b.cost and a.error > b.error
    for tol in (0.5, 0.01, 1e-4):
        c = pareto.cheapest(pts, tol)
        below = [p.cost for p in pts if p.error < tol]
        assert (c is None) == (not below)
        if below:
            assert c.cost == min(below)
            assert (c.cost, c.error) in {(p.cost, p.error) for p in best}


def test_table_names_the_cheapest_variant_per_tolerance():
    lines = pareto.table(pareto.configurations(ROWS, "err"), "err", tolerances=(0.01, 1e-4))
    # one case per configuration (no seeds): the cheapest case, without seed columns
    assert lines[0].startswith("| to reach \\|err\\| below | cheapest | layout | particles | stepping time [s] |")
    assert lines[2] == "| 1 % | corrected | lattice | 1257 | 2 | 0.6 % |"
    assert "none of the 8 configurations" in lines[3]
    seeded = pareto.table(pareto.configurations(SEEDS, "err"), "err", tolerances=(0.01,))
    assert "| seeds |" in seeded[0] and seeded[2] == "| 1 % | steady | random | 1308 | 2 | 4 | 0.9 % | steady (random, 1308) | 4 | 0.85 % |"


SEEDS = [
    # one lucky seed among bad ones: cheap, but not below 1 % on every seed
    *({"variant": "lucky", "group": "random", "particles": 1308, "wall_time": 1.0, "err": e} for e in (0.004, 0.03, 0.05)),
    # steady: every seed below 1 %, dearer
    *({"variant": "steady", "group": "random", "particles": 1308, "wall_time": w, "err": e} for w, e in ((3.0, 0.008), (5.0, 0.009))),
    # the cheapest mean of all, but one seed blew up
    {"variant": "fragile", "group": "random", "particles": 1308, "wall_time": 0.5, "err": 0.001},
    {"variant": "fragile", "group": "random", "particles": 1308, "wall_time": 0.1, "err": None, "status": "unstable"},
]


def test_configurations_are_ranked_by_their_worst_seed_and_only_when_every_seed_completed():
    configs = {c.method: c for c in pareto.configurations(SEEDS, "err")}
    assert (configs["lucky"].cases, configs["lucky"].completed) == (3, 3)
    assert configs["lucky"].error_worst == 0.05 and math.isclose(configs["lucky"].error_mean, 0.028)
    assert configs["steady"].cost == 4.0 and configs["steady"].error_worst == 0.009
    assert (configs["fragile"].completed, configs["fragile"].error_worst) == (1, math.inf)
    assert pareto.cheapest_configuration(list(configs.values()), 0.01).method == "steady"
    assert pareto.cheapest_configuration(list(configs.values()), 0.03, by="mean").method == "lucky"
    assert pareto.cheapest_configuration(list(configs.values()), 0.005) is None  # only the lucky seed and the fragile one
    # the per-case view would have crowned the lucky seed
    assert pareto.cheapest(pareto.points(SEEDS, "err"), 0.01).method == "fragile"


def test_figure_and_section_are_written(tmp_path):
    refs = [pareto.Point("PySPH", "lattice", 5025, 6.0, 0.003)]
    path = pareto.figure(pareto.points(ROWS, "err"), tmp_path / "p.png", "err", refs)
    assert path.stat().st_size > 1000
    import matplotlib.image

    img = matplotlib.image.imread(path)
    assert img.shape[0] > 300 and np.ptp(img) > 0  # a picture, not a blank
    lines = pareto.section(ROWS, "err", tmp_path / "s.png")
    assert lines[0] == "## The cheapest scheme for a given error"
    assert "![" in lines[2] and (tmp_path / "s.png").exists()
    assert any(line.startswith("| 0.5 % | standard | lattice | 5025 |") for line in lines)
    assert any("one case each, as no seed is swept. 8 configurations, 3 of them did not complete" in line for line in lines)
    seeded = pareto.section(SEEDS, "err", tmp_path / "seeds.png")
    assert any("configurations, 1 of them with a seed that did not complete" in line for line in seeded)
    assert pareto.section(ROWS, "missing_column", tmp_path / "none.png") == []


TWO_MEASURES = [
    # "ext" ranks; by "fit" the cheap corrected run is far worse and the dear one better
    {"variant": "standard", "group": "lattice", "particles": 1257, "wall_time": 1.0, "ext": 0.09, "fit": 0.08},
    {"variant": "corrected", "group": "lattice", "particles": 1257, "wall_time": 2.0, "ext": 0.004, "fit": 0.03},
    {"variant": "corrected", "group": "lattice", "particles": 5025, "wall_time": 9.0, "ext": 0.006, "fit": 0.0005},
]


def test_the_section_gives_the_table_again_by_each_alternative_measure_and_says_where_the_answer_differs(tmp_path):
    lines = pareto.section(TWO_MEASURES, "ext", tmp_path / "s.png", alternatives=("fit",))
    text = "\n".join(lines)
    # the ranking's table, by ext: corrected on 1257 below 1 % and 0.5 %, none below 0.1 %
    assert "| 1 % | corrected | lattice | 1257 | 2 | 0.4 % |" in text
    assert "| 0.5 % | corrected | lattice | 1257 | 2 | 0.4 % |" in text
    # the same runs by fit: corrected on 5025 everywhere, 0.1 % reached
    assert "The same runs by |fit|, another measure of the same error (the ranking above is by |ext|):" in text
    assert "| 0.1 % | corrected | lattice | 5025 | 9 | 0.05 % |" in text
    sentence = next(line for line in lines if line.startswith("By |fit|"))
    assert sentence == (
        "By |fit| the answer differs: below 1 % corrected (lattice, 5025) instead of corrected (lattice, 1257); "
        "below 0.5 % corrected (lattice, 5025) instead of corrected (lattice, 1257); "
        "below 0.1 % corrected (lattice, 5025) instead of none."
    )
    # a measure that gives the same answers says so; one that no row has adds nothing
    halved = [dict(r, fit=r["ext"] / 2) for r in TWO_MEASURES]
    assert "By |fit| every answer is the same." in pareto.section(halved, "ext", tmp_path / "t.png", alternatives=("fit",))
    absent = pareto.section(TWO_MEASURES, "ext", tmp_path / "u.png", alternatives=("absent",))
    assert not any("absent" in line for line in absent) and len(absent) == len(pareto.section(TWO_MEASURES, "ext", tmp_path / "w.png"))


REFERENCE_CSV = """# another code's runs
method,group,particles,wall_time,err,steps
PySPH,lattice,1257,0.5,-0.007,300
PySPH,lattice,5025,3.0,0.0005,600
"""


def test_reference_points_are_read_with_the_absolute_error_and_listed_beside_the_cheapest_configuration(tmp_path):
    path = tmp_path / "refs.csv"
    path.write_text(REFERENCE_CSV)
    refs = pareto.read_reference_points(path, "err")
    assert refs == [pareto.Point("PySPH", "lattice", 1257, 0.5, 0.007), pareto.Point("PySPH", "lattice", 5025, 3.0, 0.0005)]
    lines = pareto.section(ROWS, "err", tmp_path / "s.png", refs, "Reference points from refs.csv (2 runs).")
    rows = [line for line in lines if line.startswith("| PySPH |")]
    # below 0.7 %: corrected at 1257 particles (0.6 %, 2 s) is the cheapest, 4 times PySPH's 0.5 s;
    # below 0.05 % no configuration of ROWS is
    assert rows[0] == "| PySPH | lattice | 1257 | 0.5 | 0.7 % | corrected (lattice, 1257): 0.6 % | 2 | 4.00 |"
    assert rows[1].startswith("| PySPH | lattice | 5025 | 3 | 0.05 % | none |")
    assert lines[-1] == "Reference points from refs.csv (2 runs)."


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("method,group,particles,err\nPySPH,lattice,10,0.1\n", "refs.csv:1: the header lacks the column wall_time"),
        ("# made by hand\n\nmethod,group,particles,wall_time,err\nPySPH,lattice,10,fast,0.1\n", "refs.csv:4: column wall_time: expected a finite number, found 'fast'"),
        ("method,group,particles,wall_time,err\nPySPH,lattice,10,1.0,nan\n", "refs.csv:2: column err: expected a finite number, found 'nan'"),
        ("method,group,particles,wall_time,err\nPySPH,lattice,10.5,1.0,0.1\n", "refs.csv:2: column particles: expected a whole number >= 1"),
        ("method,group,particles,wall_time,err\nPySPH,lattice,10,0,0.1\n", "refs.csv:2: column wall_time: expected a positive time"),
        ("method,group,particles,wall_time,err\nPySPH,lattice,10,1.0\n", "refs.csv:2: 4 values for the 5 columns of the header"),
        ("# nothing\n", "refs.csv: no header and no runs"),
    ],
)
def test_a_bad_reference_file_is_an_error_naming_the_file_line_and_column(tmp_path, text, message):
    path = tmp_path / "refs.csv"
    path.write_text(text)
    with pytest.raises(SphkitError) as info:
        pareto.read_reference_points(path, "err")
    assert message in str(info.value)
