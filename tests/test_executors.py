"""Executors: the same study in this process, in a local process pool and on a Dask cluster."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from tiny_study import assert_same_rows, one_thread, summary_rows, write_study  # noqa: F401 - one_thread is a fixture

import sphkit
from sphkit.cli import main
from sphkit.run.executors import InProcessSession, ProcessPoolSession, threads_per_case
from sphkit.contract.output import read_vtu

pytestmark = pytest.mark.usefixtures("one_thread")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return write_study(tmp_path_factory.mktemp("executors"), name="executors", t_end=4.0e-4, sweep=None)


@pytest.fixture(scope="module")
def reference(study, one_thread):
    out = study.parent / "in_process"
    assert main(["study", "run", str(study), "-o", str(out), "--workers", "1", "--no-report", "--no-progress"]) == 0
    return out


def assert_same_results(a, b):
    assert_same_rows(summary_rows(a), summary_rows(b))
    for case in ("standard", "corrected"):
        snaps_a = sorted((a / case / "snapshots").glob("*.vtu"))
        snaps_b = sorted((b / case / "snapshots").glob("*.vtu"))
        assert [p.name for p in snaps_a] == [p.name for p in snaps_b] and len(snaps_a) == 3
        pa, da = read_vtu(snaps_a[-1])
        pb, db = read_vtu(snaps_b[-1])
        np.testing.assert_array_equal(pb, pa)
        np.testing.assert_array_equal(db["density"], da["density"])
        assert (b / case / "provenance.json").exists() and (b / case / "log.txt").exists()


def test_executors_are_registered_components(registry):
    assert {"local", "dask"} <= set(registry.names("executor"))
    local = registry.create("executor", "local", {"workers": 3})
    assert local.params.workers == 3


def test_threads_per_case_share_the_cores():
    assert threads_per_case(1, cores=8) == 8
    assert threads_per_case(2, cores=8) == 4
    assert threads_per_case(3, cores=2) == 1


def test_local_with_one_worker_runs_in_this_process_and_with_more_in_a_pool(registry):
    local = registry.create("executor", "local", {"workers": 2})
    assert isinstance(local.open(lambda e: None, (), n_tasks=1), InProcessSession)
    session = local.open(lambda e: None, (), n_tasks=5)
    try:
        assert isinstance(session, ProcessPoolSession) and session.slots == 2 and session.threads == threads_per_case(2)
    finally:
        session.close()


def test_a_process_pool_gives_the_in_process_results(study, reference, tmp_path, capsys):
    out = tmp_path / "pool"
    assert main(["study", "run", str(study), "-o", str(out), "--workers", "2", "--no-report", "--no-progress"]) == 0
    assert "executor: local, 2 processes x" in capsys.readouterr().out
    assert_same_results(reference, out)
    prov = sphkit.open_results(out)["standard"].provenance
    assert prov["executor"].startswith("local, 2 processes") and prov["machine"]["numba_threads"] == threads_per_case(2)


def test_a_dask_local_cluster_gives_the_in_process_results(study, reference, tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        out = tmp_path / "dask"
        code = main(
            ["study", "run", str(study), "-o", str(out), "--executor", "dask", "--address", cluster.scheduler_address, "--no-report", "--no-progress"]
        )
        assert code == 0
        printed = capsys.readouterr().out
        assert f"executor: dask, {cluster.scheduler_address} (2 threads)" in printed
        assert_same_results(reference, out)
        # resume works the same way on Dask: nothing left to run
        assert main(["study", "run", str(study), "-o", str(out), "--executor", "dask", "--address", cluster.scheduler_address, "--no-report"]) == 0
        assert "2 complete (skipped), 0 to run" in capsys.readouterr().out
    prov = sphkit.open_results(out)["corrected"].provenance
    assert prov["executor"].startswith("dask") and prov["machine"]["numba_threads"] == 1


def test_an_unreachable_dask_scheduler_is_an_error_not_a_hang(registry):
    pytest.importorskip("distributed")
    dask = registry.create("executor", "dask", {"address": "tcp://127.0.0.1:9", "timeout": 1.0})
    with pytest.raises(sphkit.SphkitError, match="cannot connect to the Dask scheduler at tcp://127.0.0.1:9"):
        dask.open(lambda e: None, (), n_tasks=1)


PLUGINS = str(Path(__file__).parent / "data" / "plugins")


def test_a_worker_that_dies_fails_its_case_and_not_the_study(tmp_path, monkeypatch, capsys):
    monkeypatch.syspath_prepend(PLUGINS)  # the spawned workers get this sys.path too
    study = write_study(tmp_path, name="crash", t_end=2.0e-4, sweep=None)
    study.write_text(study.read_text().replace("  standard: {}\n", "  standard: {}\n  dies: {corrections: [kill_worker]}\n"))
    out = tmp_path / "out"
    code = main(["-p", "sphkit_crash_plugin", "study", "run", str(study), "-o", str(out), "--workers", "2", "--no-report", "--no-progress"])
    assert code == 1
    printed = capsys.readouterr()
    statuses = {p.parent.name: json.loads(p.read_text()) for p in out.glob("*/status.json")}
    assert statuses["standard"]["status"] == statuses["corrected"]["status"] == "completed"
    assert statuses["dies"]["status"] == "failed" and "worker process died" in statuses["dies"]["reason"]
    assert "dies: lost" in printed.out and "trying it again, alone" in printed.out


def test_progress_bars_on_a_terminal_and_lines_elsewhere(monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")  # the lines are cut to the terminal's width, whatever runs the test
    import io

    from sphkit.run.progress import StudyProgress
    from sphkit.run.casedir import CaseResult

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    now = [100.0]
    term = Terminal()
    bars = StudyProgress(3, stream=term, refresh=0.0, clock=lambda: now[0])
    bars.case_started("a", 1e-3)
    now[0] += 2.0
    bars.case_progress("a", 5e-4, 10)
    text = term.getvalue()
    assert "0/3 done · 1 running · 0 failed · ETA --" in text and "t = 5.00e-04 / 0.001 s  10 steps · 5 steps/s · last 0.0 s ago" in text
    now[0] += 30.0  # no step since: the heartbeat shows the stall on the next redraw
    bars.tick()
    assert term.getvalue().rstrip().endswith("10 steps · 0 steps/s · NO STEP FOR 0:30")
    bars.case_finished(CaseResult("a", "v", "unstable", "NaN", Path("."), n_particles=10, steps=5, wall_time=1.0))
    assert "[1/3] a: unstable (NaN)" in term.getvalue() and "1 failed" in term.getvalue() and "ETA 1:04" in term.getvalue()  # 32 s for 1 of 3
    bars.close()
    assert term.getvalue().endswith("\x1b[J")

    # before its first step a case is starting (assembly, compilation), not stalled
    now = [0.0]
    starting = Terminal()
    first = StudyProgress(1, stream=starting, refresh=0.0, clock=lambda: now[0])
    first.case_started("b", 1e-3)
    now[0] = 42.0
    first.tick()
    assert starting.getvalue().rstrip().endswith("starting: assembly and compilation, 0:42")
    first.close()

    lines = []
    now = [0.0]
    plain = StudyProgress(2, echo=lines.append, stream=io.StringIO(), heartbeat=60.0, clock=lambda: now[0])
    plain.case_started("a", 1e-3)
    now[0] = 1.0
    plain.case_progress("a", 5e-4, 10)
    plain.tick()
    assert lines == []  # not due yet
    now[0] = 61.0
    plain.tick()
    assert lines == ["running a: t = 5.000e-04 / 0.001 s, 10 steps · 0 steps/s · NO STEP FOR 1:00"]
    lines.clear()
    plain.case_finished(CaseResult("a", "v", "completed", "", Path("."), n_particles=10, steps=5, wall_time=1.0))
    assert lines == ["[1/2] a: completed — 10 particles, 5 steps, 1.00 s, 50 particle-steps/s"]


def test_cases_at_once_must_fit_in_memory(registry, monkeypatch):
    from sphkit.study.checks import check_concurrent_memory
    from sphkit.study import load_study_text
    from tiny_study import tiny_study

    cases = load_study_text(tiny_study().replace("dx: 0.1", "dx: 0.01"), registry).cases()
    monkeypatch.setenv("SPHKIT_MEMORY_LIMIT", "1G")  # each case: about 50 MiB of particles + 300 MiB of process
    check_concurrent_memory(cases, 2, registry)
    with pytest.raises(sphkit.ConfigError, match="running 4 cases at once needs about") as info:
        check_concurrent_memory(cases, 4, registry)
    assert info.value.problems[0].expected == "--workers 2 or fewer"
