"""Resume and faults: a killed or interrupted study, re-run, completes every case exactly once."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from tiny_study import assert_same_rows, one_thread, summary_rows, write_study  # noqa: F401 - a fixture

from sphkit.cli import main
from sphkit.contract.errors import ExitCode

SPHKIT = [sys.executable, "-m", "sphkit.cli"]


pytestmark = pytest.mark.usefixtures("one_thread")


def statuses(root: Path) -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text()) for p in sorted(root.glob("*/status.json"))}


def running_dirs(root: Path) -> list[str]:
    """Case directories with a configuration but no status: a case in progress (or killed)."""
    return sorted(p.name for p in root.iterdir() if p.is_dir() and (p / "config.yaml").exists() and not (p / "status.json").exists())


def wait_for(condition, timeout: float = 120.0, process: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if process is not None and process.poll() is not None:
            out, err = process.communicate()
            pytest.fail(f"the study ended (exit {process.returncode}) before the moment the test waits for:\n{out}\n{err}")
        if time.monotonic() > deadline:
            pytest.fail("timed out")
        time.sleep(0.005)


@pytest.fixture(scope="module")
def slow_study(tmp_path_factory):
    """Four cases, each long enough (a few hundred steps) to be caught running."""
    folder = tmp_path_factory.mktemp("resume")
    return write_study(folder, name="resumable", t_end=1.5e-3)


@pytest.fixture(scope="module")
def clean_run(slow_study, one_thread):
    out = slow_study.parent / "clean"
    assert main(["study", "run", str(slow_study), "-o", str(out), "--workers", "1", "--no-report"]) == 0
    return out


def start(study: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [*SPHKIT, "study", "run", str(study), "-o", str(out), "--no-report", "--threads", "1", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, so that killpg reaches its workers too
    )


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_study_killed_during_a_case_resumes_with_every_case_exactly_once(slow_study, clean_run, tmp_path, capsys, workers):
    out = tmp_path / "killed"
    proc = start(slow_study, out, "--workers", workers)
    wait_for(lambda: out.is_dir() and len(statuses(out)) >= 1 and running_dirs(out), process=proc)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = set(statuses(out))
    killed = set(running_dirs(out))
    assert done_before and killed and not done_before & killed
    assert all(s["status"] == "completed" for s in statuses(out).values())

    capsys.readouterr()
    assert main(["study", "run", str(slow_study), "-o", str(out), "--workers", "1", "--no-report"]) == 0
    printed = capsys.readouterr().out
    assert f"{len(done_before)} complete (skipped), {4 - len(done_before)} to run" in printed
    final = statuses(out)
    assert len(final) == 4 and all(s["status"] == "completed" for s in final.values())
    assert not list(out.rglob("*.tmp"))  # a write the kill interrupted was cleaned up with its case
    # to the bit, although the cases ran in other processes than the clean run's
    assert_same_rows(summary_rows(out), summary_rows(clean_run))

    # a third run finds nothing to do
    assert main(["study", "run", str(slow_study), "-o", str(out), "--workers", "1", "--no-report"]) == 0
    assert "4 complete (skipped), 0 to run" in capsys.readouterr().out


@pytest.mark.parametrize("workers", ["1", "2"])
def test_first_ctrl_c_finishes_the_running_case_and_stops(slow_study, clean_run, tmp_path, capsys, workers):
    out = tmp_path / "interrupted"
    proc = start(slow_study, out, "--workers", workers)
    wait_for(lambda: out.is_dir() and running_dirs(out), process=proc)
    running = running_dirs(out)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal does: the workers get it too
    stdout, err = proc.communicate(timeout=120)
    assert proc.returncode == ExitCode.INTERRUPTED, err
    assert "no new case will start" in stdout + err and "interrupted: " in stdout
    done = statuses(out)
    assert set(running) <= set(done) and all(s["status"] == "completed" for s in done.values())
    assert len(done) < 4 and not running_dirs(out)
    assert [r["case"] for r in summary_rows(out)] == [r["case"] for r in summary_rows(clean_run) if r["case"] in done]

    assert main(["study", "run", str(slow_study), "-o", str(out), "--workers", "1", "--no-report"]) == 0
    assert_same_rows(summary_rows(out), summary_rows(clean_run))


def test_second_ctrl_c_discards_the_running_case_and_says_which(slow_study, tmp_path):
    out = tmp_path / "aborted"
    proc = start(slow_study, out, "--workers", "1")
    wait_for(lambda: out.is_dir() and running_dirs(out), process=proc)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, err = proc.communicate(timeout=120)
    assert proc.returncode == ExitCode.INTERRUPTED, err
    if not re.search(r"^\S+: discarded", stdout + err, flags=re.M):
        # the running case ended between the two signals: it is recorded, nothing is lost
        assert statuses(out) and all(st["status"] == "completed" for st in statuses(out).values())
        assert not running_dirs(out) and "Traceback" not in err
        return
    # every case named as discarded has no status (a resume runs it), and every case left
    # without a status is named (a case can be discarded before it wrote its configuration)
    named = re.findall(r"^(\S+): discarded", stdout + err, flags=re.M)
    assert named, stdout + err
    assert all(not (out / d / "status.json").exists() for d in named)
    assert set(running_dirs(out)) <= set(named)
    assert "Traceback" not in err


def _run(study: Path, out: Path, *extra: str) -> None:
    code = main(["study", "run", str(study), "-o", str(out), "--workers", "1", "--no-report", *extra])
    assert code in (0, 1)


def test_a_changed_configuration_reruns_only_its_cases(tmp_path, capsys):
    study = write_study(tmp_path, name="changes", t_end=2.0e-4)
    out = tmp_path / "out"
    _run(study, out)
    first = statuses(out)
    text = study.read_text().replace("viscosity: {name: newtonian, mu: 1.0e-3}", "viscosity: {name: newtonian, mu: 2.0e-3}")
    study.write_text(text)
    capsys.readouterr()
    # not silently: refused, naming the cases and what changed, the results kept
    assert main(["study", "run", str(study), "-o", str(out), "--workers", "1", "--no-report"]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert "2 case(s) in" in err and "were run with another configuration" in err and "--replace" in err
    assert "corrected-cfl0.2-0900eec9: scheme.viscosity.mu 0.001 -> 0.002" in err
    assert statuses(out) == first
    _run(study, out, "--replace")
    printed = capsys.readouterr().out
    assert "2 complete (skipped), 2 to run" in printed and "its results are replaced (another configuration: scheme.viscosity.mu" in printed
    second = statuses(out)
    changed = {k for k in second if second[k]["config_sha256"] != first[k]["config_sha256"]}
    assert changed == {k for k in second if k.startswith("corrected")}


def test_a_failed_case_is_recorded_kept_and_rerun_only_on_request(tmp_path, capsys):
    study = write_study(tmp_path, name="fails", t_end=1.0e-2, sweep=None)
    # about seven times the acoustic limit: every case goes unstable within a few steps
    study.write_text(study.read_text().replace("  integrator: predictor_corrector\n", "  integrator: predictor_corrector\n  timestep: {mode: fixed, dt: 2.0e-4}\n"))
    out = tmp_path / "out"
    assert main(["study", "run", str(study), "-o", str(out), "--workers", "1", "--no-report"]) == ExitCode.OK  # an outcome
    st = statuses(out)
    assert len(st) == 2 and {s["status"] for s in st.values()} == {"unstable"}  # the first did not stop the second
    assert all(s["reason"] for s in st.values())
    capsys.readouterr()
    assert main(["study", "run", str(study), "-o", str(out), "--workers", "1", "--no-report", "--strict"]) == ExitCode.CASES_FAILED
    printed = capsys.readouterr()
    assert "2 failed before (skipped; --rerun-failed runs them), 0 to run" in printed.out
    assert "unstable" in printed.err  # still reported
    assert main(["study", "run", str(study), "-o", str(out), "--workers", "1", "--no-report", "--rerun-failed", "--only", "standard"]) == ExitCode.OK
    assert "1 case(s), 1 to run" in capsys.readouterr().out


def test_a_status_without_the_configuration_hash_or_a_corrupt_one_reruns(tmp_path, capsys):
    study = write_study(tmp_path, name="corrupt", t_end=2.0e-4, sweep=None)
    out = tmp_path / "out"
    _run(study, out, "--only", "standard")
    (out / "standard" / "status.json").write_text("{ not json")
    capsys.readouterr()
    _run(study, out, "--only", "standard")
    assert "1 to run" in capsys.readouterr().out
    assert statuses(out)["standard"]["status"] == "completed"
