"""The cost of a case is its stepping alone: a case that compiles everything costs what a
warm re-run costs, and the compilation is recorded beside it (``startup_s``, ``compile_s``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from tiny_study import tiny_study

from sphkit.run.casedir import TIMING_COLUMNS, CaseResult, collect_results, write_status


def test_compile_time_is_a_timing_column_read_back_from_the_status(tmp_path):
    assert "compile_s" in TIMING_COLUMNS
    case = tmp_path / "a"
    case.mkdir()
    result = CaseResult("a", "standard", "completed", "", case, n_particles=10, steps=5, wall_time=1.0, startup_time=2.0, compile_time=0.5)
    for name, text in (("config.yaml", "{}\n"), ("series.csv", "t\n0\n"), ("metrics.json", "{}\n")):
        (case / name).write_text(text)
    write_status(result)
    back = collect_results(tmp_path)[0]
    assert (back.wall_time, back.startup_time, back.compile_time) == (1.0, 2.0, 0.5)
    assert back.summary_row()["compile_s"] == 0.5
    # a status written before compile_time was recorded reads back with none
    status = json.loads((case / "status.json").read_text())
    del status["compile_time"]
    (case / "status.json").write_text(json.dumps(status))
    assert collect_results(tmp_path)[0].compile_time == 0.0


#: Two variants of one scheme, the first 4x cheaper (4x fewer steps) and both below 10 %:
#: the cheapest below 10 % is "fast", unless the compilation the first case does is counted.
PARETO_STUDY = tiny_study(
    "order",
    1.0e-3,
    sweep=None,
    variants="  fast: {timestep: {cfl: 0.4}}\n  slow: {timestep: {cfl: 0.1}}\n",
    output_times=[1.0e-3],
    extra="outputs: {snapshots: none}\n",
)


def _cheapest_rows(report: Path) -> list[str]:
    """The Pareto table's rows: tolerance and the cheapest configuration's name."""
    text = report.read_text()
    table = text[text.index("## The cheapest scheme for a given error") :]
    return [" | ".join(line.split(" | ")[:2]) for line in table.splitlines() if line.startswith("| ") and " % | " in line][:3]


def test_a_cold_study_costs_what_a_warm_one_costs_and_gives_the_same_pareto_answers(tmp_path):
    """The study run twice, with numba's cache empty (its first case compiles everything) and
    full: the same costs, the same cheapest scheme, and the compilation in its own column."""
    study = tmp_path / "order.yaml"
    study.write_text(PARETO_STUDY)
    env = {k: v for k, v in os.environ.items() if k not in ("SPHKIT_NO_JIT_CACHE", "NUMBA_DISABLE_JIT")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba-cache")  # fresh: "fast", run first, compiles everything
    rows, cases, elapsed = {}, {}, {}
    for run in ("cold", "warm"):
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "sphkit.cli", "study", "run", str(study), "--output", str(tmp_path / run), "--workers", "1", "--threads", "1"],
            capture_output=True, text=True, env=env, timeout=600,
        )
        elapsed[run] = time.perf_counter() - t0
        assert done.returncode == 0, done.stdout + done.stderr
        rows[run] = _cheapest_rows(tmp_path / run / "report.md")
        cases[run] = {r.variant: r for r in collect_results(tmp_path / run)}
        assert all(r.status == "completed" for r in cases[run].values())
    cold, warm = cases["cold"]["fast"], cases["warm"]["fast"]
    assert cold.compile_time > 0.5, cold  # the stepping met code that start-up did not compile
    assert cold.compile_time > 2 * warm.compile_time, (cold.compile_time, warm.compile_time)
    for variant in ("fast", "slow"):  # the cost: the stepping alone (generous: a shared 2-core machine)
        a, b = cases["cold"][variant].wall_time, cases["warm"][variant].wall_time
        assert a <= b * 1.5 + 0.1, (variant, a, b)
    # the compiling case is still the cheaper one, so the answers are the same
    assert all(c["fast"].wall_time < c["slow"].wall_time for c in cases.values())
    assert rows["cold"] == rows["warm"] and rows["cold"][0] == "| 1 % | fast", rows
    # start-up, compilation and stepping account for the time the cold run took longer
    extra = elapsed["cold"] - elapsed["warm"]
    explained = sum(
        getattr(cases["cold"][v], k) - getattr(cases["warm"][v], k) for v in ("fast", "slow") for k in ("startup_time", "compile_time", "wall_time")
    )
    assert extra > 0.5 and abs(extra - explained) <= 0.25 * extra + 0.5, (extra, explained)
