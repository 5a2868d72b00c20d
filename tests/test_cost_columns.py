"""The cost of a case is its stepping alone: a case that compiles everything costs what a
warm re-run costs, and the compilation is recorded beside it (``startup_s``, ``compile_s``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

from tiny_study import write_study

from sphkit.run.casedir import TIMING_COLUMNS, CaseResult, collect_results, write_status

#: One case in a fresh process; prints its summary row's timings and the seconds ``run_case`` took.
RUN_ONE = textwrap.dedent(
    """
    import json, sys, time
    import numba
    numba.set_num_threads(1)
    import sphkit
    from sphkit.run.casedir import collect_results
    t0 = time.perf_counter()
    sphkit.run_case(sys.argv[1], "standard", sys.argv[2])
    elapsed = time.perf_counter() - t0
    row = collect_results(sys.argv[2])[0].summary_row()
    print(json.dumps({k: row[k] for k in ("status", "wall_time_s", "startup_s", "compile_s")} | {"elapsed": elapsed}))
    """
)


def _run_one(study: Path, out: Path, cache: Path) -> dict[str, float]:
    env = {k: v for k, v in os.environ.items() if k not in ("SPHKIT_NO_JIT_CACHE", "NUMBA_DISABLE_JIT")}
    env["NUMBA_CACHE_DIR"] = str(cache)  # fresh: the first process compiles and saves, the second loads
    done = subprocess.run([sys.executable, "-c", RUN_ONE, str(study), str(out)], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_cold_case_costs_what_a_warm_one_costs(tmp_path):
    study = write_study(tmp_path, name="cost", sweep=None)
    cold = _run_one(study, tmp_path / "cold", tmp_path / "numba-cache")
    warm = _run_one(study, tmp_path / "warm", tmp_path / "numba-cache")
    assert cold["status"] == warm["status"] == "completed"
    assert cold["compile_s"] > 0.5, cold  # the stepping met code that start-up did not compile
    assert cold["compile_s"] > 2 * warm["compile_s"], (cold, warm)
    # the cost: the stepping alone, the same cold and warm (generous: a shared 2-core machine)
    assert cold["wall_time_s"] <= warm["wall_time_s"] * 1.5 + 0.1, (cold, warm)
    # start-up, compilation and stepping account for the time the cold run took longer
    extra = cold["elapsed"] - warm["elapsed"]
    explained = sum(cold[k] - warm[k] for k in ("startup_s", "compile_s", "wall_time_s"))
    assert extra > 0.5 and abs(extra - explained) <= 0.2 * extra + 0.3, (cold, warm)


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
