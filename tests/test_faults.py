"""Bad input and faults, each as a careful user meets it: no hang, nothing written outside
the output root, nothing of the user's overwritten, no broken result taken as complete,
no user mistake called a bug (exit 3)."""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import pytest
from tiny_study import count_resolutions, one_thread, summary_rows, tiny_study  # noqa: F401 - one_thread is a fixture

from sphkit.cli import main
from sphkit.contract.errors import ExitCode
from sphkit.run.root import study_root

pytestmark = pytest.mark.usefixtures("one_thread")

TINY = dict(sweep=None, t_end=1.0e-4)


def study_file(folder: Path, text: str | None = None, name: str = "s.yaml") -> Path:
    path = folder / name
    path.write_text(text if text is not None else tiny_study(**TINY))
    return path


def run(*args: str) -> int:
    return main(["study", "run", *args, "--workers", "1", "--no-progress"])


# -- hangs and unbounded work ---------------------------------------------------------------


@pytest.mark.parametrize(
    ("old", "new", "where"),
    [
        ("run: {t_end: 0.0001,", "run: {series_interval: 1.0e-300, t_end: 0.0001,", "run.series_interval"),
        ("run: {t_end: 0.0001,", "run: {checkpoint_interval: 1.0e-300, t_end: 0.0001,", "run.checkpoint_interval"),
        ("run: {t_end: 0.0001, output_times: [5e-05, 0.0001]}", "run: {t_end: 1.0e+300}", "run.t_end"),
        ("  integrator: predictor_corrector\n", "  integrator: predictor_corrector\n  timestep: {mode: fixed, dt: 1.0e-300}\n", "scheme.timestep.dt"),
    ],
)
def test_unbounded_intervals_and_step_counts_are_refused_at_once(tmp_path, capsys, old, new, where):
    text = tiny_study(**TINY)
    assert old in text
    path = study_file(tmp_path, text.replace(old, new))
    assert run(str(path), "-o", str(tmp_path / "out")) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert f"{path}:" in err and where in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # refused before anything ran: the work is bounded, not timed


def test_the_next_output_time_advances_whatever_the_interval():
    from sphkit.engine.simulation import next_multiple

    for t, step in [(1.0, 1e-300), (1e6, 1e-12), (0.3, 0.1), (0.0, 0.25), (2.5e-4, 2.5e-5)]:
        nxt = next_multiple(t, step)
        assert nxt > t and nxt - t <= step * (1 + 1e-9) + abs(t) * 1e-15


def test_a_scene_data_file_that_is_a_device_is_refused(tmp_path, capsys):
    text = textwrap.dedent(
        """
        study: dam
        scene: {name: dam_break, resolution: 4, data: /dev/zero}
        scheme: {kernel: cubic_spline, eos: {name: tait, c0: 20.0}, formulation: symmetric,
                 integrator: leapfrog, boundaries: [dynamic_boundary], body_forces: [gravity]}
        run: {t_end: 0.1}
        """
    )
    assert main(["study", "validate", str(study_file(tmp_path, text))]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert "/dev/zero" in err and "not a regular file" in err and "Traceback" not in err  # refused unread


@pytest.mark.parametrize("kind", ["long_string", "long_list", "device"])
def test_huge_or_endless_study_files_are_refused_within_seconds(tmp_path, capsys, kind):
    if kind == "device":
        path = Path("/dev/zero")
    else:
        body = "description: '" + "x" * 3_000_000 + "'\n" if kind == "long_string" else "l: [" + "1," * 600_000 + "1]\n"
        path = study_file(tmp_path, tiny_study(**TINY) + body)
    assert main(["study", "validate", str(path)]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    # refused by its size or kind before it is parsed (a bound on the bytes read, not a timing)
    assert str(path) in err and ("larger than 1 MiB" in err or "device" in err) and "Traceback" not in err


def test_too_many_nodes_too_deep_or_too_many_cases_are_refused_while_read(registry, monkeypatch):
    from sphkit.contract.errors import ConfigError
    from sphkit.study import load_study_text

    with pytest.raises(ConfigError, match="more than 50,000 nodes"):
        load_study_text(tiny_study(**TINY) + "l: [" + "1," * 200_000 + "1]\n", registry, file="big.yaml")
    with pytest.raises(ConfigError, match="nested more than 64 deep"):
        load_study_text(tiny_study(**TINY) + "l: " + "[" * 5000 + "]" * 5000 + "\n", registry, file="deep.yaml")
    monkeypatch.setenv("SPHKIT_MEMORY_LIMIT", "64M")  # room to validate 2,048 cases
    text = tiny_study(**TINY).replace("variants:\n", "variants:\n" + "".join(f"  v{i}: {{}}\n" for i in range(3000)), 1)
    with pytest.raises(ConfigError, match="3002 variant.s. times 1 sweep combination.s. make 3,002 cases, more than 2,048"):
        load_study_text(text, registry, file="many.yaml")


def test_a_sweep_is_bounded_by_the_memory_validation_needs_not_by_a_fixed_count(registry, monkeypatch):
    """Issue 28: no fixed cap of 2,000 cases; a sweep may have as many as validating them
    fits in half the memory, and the work is one resolved document per combination."""
    import sphkit.study.load
    import sphkit.study.sweep
    import sphkit.study.variants
    from sphkit.contract.errors import ConfigError
    from sphkit.study import load_study_text

    text = tiny_study(sweep="[" + ", ".join(str(0.1 + i * 1e-4) for i in range(80)) + "]")
    text += "    scheme.h_factor: [" + ", ".join(str(1.2 + i * 1e-3) for i in range(20)) + "]\n"
    resolved = count_resolutions(monkeypatch)
    study = load_study_text(text, registry, file="sweep.yaml")
    assert len(study.cases()) == 2 * 80 * 20  # 3,200: more than the old cap
    assert resolved[0] <= 1 + 80 * 20 + 80 + 20  # the base, each combination, each value alone
    monkeypatch.setenv("SPHKIT_MEMORY_LIMIT", "64M")
    with pytest.raises(ConfigError) as info:
        load_study_text(text, registry, file="sweep.yaml")
    (problem,) = info.value.problems
    assert problem.line is not None and problem.dotted_path == "sweep"
    assert "2 variant(s) times 1,600 sweep combination(s) make 3,200 cases, more than 2,048 in one study" in problem.message
    assert "half of the 64.0 MiB of SPHKIT_MEMORY_LIMIT" in problem.message


# -- writing where it should not -------------------------------------------------------------


def test_an_outputs_dir_through_a_symbolic_link_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "elsewhere").mkdir()
    os.symlink(tmp_path / "elsewhere", tmp_path / "link")
    for directory in ("link", "link/sub"):
        path = study_file(tmp_path, tiny_study(**TINY) + f"outputs: {{dir: {directory}}}\n")
        assert run(str(path)) == ExitCode.USAGE_ERROR
        err = capsys.readouterr().err
        assert "passes through the symbolic link 'link'" in err and "--output" in err
    assert list((tmp_path / "elsewhere").iterdir()) == []
    # named on the command line, the link is the user's choice
    path = study_file(tmp_path)
    assert run(str(path), "-o", "link/sub", "--no-report") == 0
    assert (tmp_path / "elsewhere" / "sub" / "standard" / "status.json").is_file()


def test_a_tilde_in_outputs_dir_is_refused_and_expanded_on_the_command_line(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    path = study_file(tmp_path, tiny_study(**TINY) + "outputs: {dir: ~/x}\n")
    assert run(str(path)) == ExitCode.USAGE_ERROR
    assert "'~' is not expanded in outputs.dir" in capsys.readouterr().err
    assert not (tmp_path / "~").exists()
    path = study_file(tmp_path)
    assert run(str(path), "-o", "~/x", "--no-report") == 0
    assert (tmp_path / "home" / "x" / "standard" / "status.json").is_file() and not (tmp_path / "~").exists()


def test_a_directory_with_the_users_files_is_refused_and_left_alone(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "report.md").write_text("my own notes\n")
    (tmp_path / "standard").mkdir()
    (tmp_path / "standard" / "thesis.tex").write_text("\\documentclass{article}\n")
    path = study_file(tmp_path, tiny_study(**TINY) + "outputs: {dir: .}\n")
    before = sorted(str(p) for p in tmp_path.rglob("*"))
    assert run(str(path)) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert "holds files sphkit did not write (s.yaml, standard/)" in err
    assert sorted(str(p) for p in tmp_path.rglob("*")) == before
    assert (tmp_path / "report.md").read_text() == "my own notes\n"


def test_a_study_root_is_marked_and_reused(tmp_path, capsys):
    path = study_file(tmp_path)
    out = tmp_path / "out"
    assert run(str(path), "-o", str(out)) == 0
    marker = json.loads((out / ".sphkit-study").read_text())
    assert marker["sphkit_study"] == "tiny"
    assert run(str(path), "-o", str(out)) == 0  # its own files (report.md, figures/) are sphkit's
    assert "2 complete (skipped), 0 to run" in capsys.readouterr().out


def test_report_refuses_a_directory_without_study_results(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("x")
    assert main(["report", str(tmp_path)]) == ExitCode.USAGE_ERROR
    assert "holds no study results" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_a_second_run_on_the_same_root_is_refused_while_the_first_runs(tmp_path):
    # The first run is made far too long to finish while the second starts (a short one raced
    # it: on a fast machine both cases were done before the second process had imported
    # sphkit); it is killed afterwards, which must release the lock.
    path = study_file(tmp_path, tiny_study(sweep=None, t_end=1.0))
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "sphkit.cli", "study", "run", str(path), "-o", str(out), "--no-report", "--workers", "1", "--threads", "1"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while not any(out.glob("*/config.yaml")) and time.monotonic() < deadline and first.poll() is None:
            time.sleep(0.02)
        assert first.poll() is None, "the first run ended before the second could try"
        second = subprocess.run(
            [sys.executable, "-m", "sphkit.cli", "study", "run", str(path), "-o", str(out), "--no-report"],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert first.poll() is None, "the first run ended while the second tried"
        assert second.returncode == ExitCode.USAGE_ERROR
        assert f"another sphkit run (pid {first.pid} on" in second.stderr and "Traceback" not in second.stderr
    finally:
        first.kill()
        first.wait(timeout=60)
    with study_root(out, "tiny"):  # the killed run's lock died with it
        pass


def test_result_files_honour_the_umask(tmp_path):
    path = study_file(tmp_path)
    old = os.umask(0o022)
    try:
        assert run(str(path), "-o", str(tmp_path / "out"), "--no-report") == 0
    finally:
        os.umask(old)
    for name in ("status.json", "metrics.json", "series.csv", "snapshots/case.pvd"):
        mode = stat.S_IMODE((tmp_path / "out" / "standard" / name).stat().st_mode)
        assert mode == 0o644, (name, oct(mode))


# -- broken results taken as complete --------------------------------------------------------


@pytest.mark.parametrize("damage", ["delete metrics.json", "delete series.csv", "truncate series.csv", "delete snapshots/case.pvd", "garbage metrics.json"])
def test_a_case_with_a_missing_or_damaged_result_file_runs_again(tmp_path, capsys, damage):
    path = study_file(tmp_path)
    out = tmp_path / "out"
    assert run(str(path), "-o", str(out), "--no-report") == 0
    before = summary_rows(out)
    action, name = damage.split()
    target = out / "standard" / name
    if action == "delete":
        target.unlink()
    elif action == "truncate":
        target.write_text(target.read_text()[:40])
    else:
        target.write_text("{ not json")
    capsys.readouterr()
    assert run(str(path), "-o", str(out), "--no-report") == 0
    printed = capsys.readouterr().out
    assert "1 to run" in printed and "standard: runs again, " in printed
    assert summary_rows(out) == before


def test_report_names_a_case_it_cannot_read(tmp_path, capsys):
    text = tiny_study(**TINY).replace("  standard: {}\n", "  standard: {}\n  other: {}\n")
    path = study_file(tmp_path, text)
    out = tmp_path / "out"
    assert run(str(path), "-o", str(out), "--no-report") == 0
    (out / "other" / "status.json").write_text("{ broken")
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    err = capsys.readouterr().err
    assert f"sphkit: warning: {out / 'other'}: left out, its results cannot be read" in err


def test_a_truncated_checkpoint_with_resume_starts_the_case_afresh(tmp_path, capsys):
    text = tiny_study(**TINY).replace("run: {t_end: 0.0001,", "run: {checkpoint_interval: 2.0e-5, t_end: 0.0001,")
    path = study_file(tmp_path, text)
    out = tmp_path / "out"
    clean = tmp_path / "clean"
    assert run(str(path), "-o", str(clean), "--no-report") == 0
    assert run(str(path), "-o", str(out), "--no-report") == 0
    case = out / "standard"
    (case / "status.json").unlink()  # as if killed after the checkpoint was written
    data = (clean / "standard" / "config.yaml").read_bytes()
    assert data
    archive = case / "checkpoint.npz"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("P.npy", b"\x93NUMPY" + b"\x00" * 100)
    archive.write_bytes(archive.read_bytes()[:60])  # truncated, as by a full disk
    assert run(str(path), "-o", str(out), "--no-report", "--resume") == 0
    assert "cannot be read (truncated or damaged); the case starts afresh" in (case / "log.txt").read_text()
    assert json.loads((case / "status.json").read_text())["status"] == "completed"
    assert summary_rows(out) == summary_rows(clean)


# -- user mistakes are not bugs --------------------------------------------------------------


@pytest.mark.parametrize("address", ["not a url", "tcp://127.0.0.1:notaport", "tcp://127.0.0.1:99999"])
def test_a_malformed_dask_address_is_a_usage_error(tmp_path, capsys, address):
    path = study_file(tmp_path)
    assert main(["study", "run", str(path), "--executor", "dask", "--address", address]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert "is not a scheduler address" in err and "internal error" not in err


def test_losing_the_dask_scheduler_stops_the_study_with_a_summary(tmp_path):
    pytest.importorskip("distributed")
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    dask = [sys.executable, "-m", "distributed.cli.dask_scheduler"]
    scheduler = subprocess.Popen([*dask, "--host", "127.0.0.1", "--port", str(port), "--dashboard-address", ":0"],
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                               "--dashboard-address", ":0"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    path = study_file(tmp_path, tiny_study(t_end=1.5e-3, sweep="[0.2, 0.3, 0.4]"))
    out = tmp_path / "out"
    try:
        study = subprocess.Popen(
            [sys.executable, "-m", "sphkit.cli", "study", "run", str(path), "-o", str(out), "--executor", "dask",
             "--address", address, "--no-report", "--no-progress"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        deadline = time.monotonic() + 180
        while not list(out.glob("*/status.json")) and time.monotonic() < deadline and study.poll() is None:
            time.sleep(0.05)
        assert study.poll() is None, study.communicate()
        scheduler.kill()
        stdout, stderr = study.communicate(timeout=180)
    finally:
        scheduler.kill()
        worker.kill()
        scheduler.wait()
        worker.wait()
    assert study.returncode == ExitCode.CASES_FAILED, stderr
    assert "the connection to the Dask scheduler was lost" in stderr and "run it again to resume" in stderr
    assert "Traceback" not in stderr and "internal error" not in stderr
    assert (out / "summary.csv").is_file() and summary_rows(out)
    # the next run (locally) completes the study
    assert run(str(path), "-o", str(out), "--no-report") == 0
    assert len(summary_rows(out)) == 6


def test_a_script_without_the_main_guard_is_refused_not_recorded_as_failed(tmp_path):
    path = study_file(tmp_path, tiny_study(sweep="[0.2, 0.3]", t_end=1.0e-4))
    out = tmp_path / "out"
    script = tmp_path / "noguard.py"
    script.write_text(
        f"import sphkit\nresults = sphkit.run_study({str(path)!r}, {str(out)!r}, workers=2, report=False)\nprint('done', len(results))\n"
    )
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode != 0
    assert 'if __name__ == "__main__":' in done.stderr and "SphkitError" in done.stderr
    assert not list(out.glob("*/status.json"))  # nothing recorded as failed
    script.write_text(
        "import sphkit\n\nif __name__ == '__main__':\n"
        f"    results = sphkit.run_study({str(path)!r}, {str(out)!r}, workers=2, report=False)\n    print('done', len(results))\n"
    )
    done = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0 and "done 4" in done.stdout, done.stderr


class _Twin:
    """A plugin that provides a kernel under a name the built-ins already use."""

    def __init__(self):
        from sphkit import Kernel, hookimpl

        class CubicSpline(Kernel):
            name = "cubic_spline"
            description = "a second cubic spline (test)"
            reference = "test"

        self.kernel = CubicSpline
        self.hookimpl = hookimpl

    def plugin(self):
        kernel = self.kernel

        class Plugin:
            @self.hookimpl
            def sphkit_register(self, registry):
                registry.add(kernel)

        return Plugin()


def test_plugins_list_shows_a_duplicated_name(monkeypatch, capsys):
    import types

    module = types.ModuleType("twin_plugin")
    module.plugin = _Twin().plugin()
    monkeypatch.setitem(sys.modules, "twin_plugin", module.plugin)
    code = main(["-p", "twin_plugin", "plugins", "list", "--category", "kernel"])
    captured = capsys.readouterr()
    assert code == ExitCode.USAGE_ERROR
    assert "cubic_spline" in captured.out and "wendland_c2" in captured.out
    assert "kernel 'cubic_spline' is provided twice" in captured.err
    assert main(["-p", "twin_plugin", "study", "validate", "studies/paper_elliptical_drop.yaml"]) == ExitCode.USAGE_ERROR


def test_an_unknown_name_in_disable_plugins_is_a_warning(monkeypatch, capsys):
    monkeypatch.setenv("SPHKIT_DISABLE_PLUGINS", "sphkit-extra-kernels-typo")
    assert main(["plugins", "list", "--category", "kernel"]) == 0
    err = capsys.readouterr().err
    assert "SPHKIT_DISABLE_PLUGINS names 'sphkit-extra-kernels-typo', which is no installed plugin" in err


# -- round three (issue 28): signals, changed studies, strict types, I/O faults, plugins, sizes --------


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    out = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry.name))
    return out


def _cmdline(pid: int) -> str:
    try:
        return (Path("/proc") / str(pid) / "cmdline").read_text()
    except OSError:
        return ""


def _alive(pid: int) -> bool:
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads the process table from /proc")
def test_sigterm_stops_a_study_at_once_and_its_workers_die_before_the_lock_is_free(tmp_path):
    """SIGTERM (what `timeout` and CI runners send) to the main process of `--workers 2`: a
    message, exit 143, the running cases discarded whole, the summary written, no worker
    left (none goes on writing), and the root's lock free only once they are gone."""
    path = study_file(tmp_path, tiny_study(sweep="[0.2, 0.3]", t_end=1.0))
    out = tmp_path / "out"
    main_process = subprocess.Popen(
        [sys.executable, "-m", "sphkit.cli", "study", "run", str(path), "-o", str(out), "--workers", "2", "--threads", "1", "--no-progress"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 180
        while len(list(out.glob("*/config.yaml"))) < 2 and time.monotonic() < deadline and main_process.poll() is None:
            time.sleep(0.05)
        workers = [p for p in _children(main_process.pid) if "spawn_main" in _cmdline(p)]
        assert main_process.poll() is None and len(workers) == 2, "the cases ended before the signal; make them longer"
        main_process.send_signal(signal.SIGTERM)
        stdout, stderr = main_process.communicate(timeout=120)
    finally:
        main_process.kill()
    assert main_process.returncode == ExitCode.TERMINATED == 143, stderr
    assert "stopped by SIGTERM" in stderr and "run the study again to resume" in stderr and "Traceback" not in stderr
    assert "discarded" in stdout and (out / "summary.csv").is_file()
    assert not [p for p in workers if _alive(p)]  # the workers died with it
    assert not list(out.glob("*/status.json"))  # nothing half-run counts as done
    with study_root(out, "tiny"):  # and the lock went with the last of them
        pass


def test_worker_processes_hold_the_roots_lock_until_they_are_gone(tmp_path):
    import fcntl

    from sphkit.run.executors import ProcessPoolSession

    out = tmp_path / "out"
    session = ProcessPoolSession(lambda event: None, 1, threads=1)
    try:
        with study_root(out, "tiny") as lock:
            session.hold_root_lock(lock.fd)
            worker = session._ensure_pool().submit(os.getpid).result(timeout=120)
        fd = os.open(out / ".sphkit-lock", os.O_RDWR)
        try:
            with pytest.raises(BlockingIOError):  # this process let go; its worker holds on
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            session.abort()
            assert not _alive(worker)
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # gone with the last worker
        finally:
            os.close(fd)
    finally:
        session.abort()
        session.close()


def test_sighup_with_one_worker_discards_the_running_case_and_exits_129(tmp_path, monkeypatch, capsys):
    import sphkit.run.executors

    real = sphkit.run.executors.run_case

    def hang_up_then_run(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGHUP)  # the terminal goes away as the first case starts
        return real(*args, **kwargs)

    monkeypatch.setattr(sphkit.run.executors, "run_case", hang_up_then_run)
    out = tmp_path / "out"
    assert run(str(study_file(tmp_path)), "-o", str(out)) == ExitCode.HANGUP == 129
    captured = capsys.readouterr()
    assert "stopped by SIGHUP" in captured.err and "Traceback" not in captured.err
    assert "standard: discarded" in captured.out and "1 not started" in captured.out
    assert (out / "summary.csv").is_file() and not list(out.glob("*/status.json"))
    assert not (out / "report.md").exists()  # stopped at once: the next run writes it
    monkeypatch.setattr(sphkit.run.executors, "run_case", real)
    assert run(str(study_file(tmp_path)), "-o", str(out), "--no-report") == 0  # and completes the rest
    assert len(summary_rows(out)) == 2


def test_a_changed_study_names_its_changed_cases_and_keeps_their_results_unless_replace(tmp_path, capsys):
    text = tiny_study(**TINY).replace("run: {t_end: 0.0001,", "run: {checkpoint_interval: 2.0e-5, t_end: 0.0001,")
    path = study_file(tmp_path, text)
    out = tmp_path / "out"
    assert run(str(path), "-o", str(out), "--no-report") == 0
    before = summary_rows(out)
    study_file(tmp_path, text.replace("alpha: 0.01", "alpha: 0.05"))
    capsys.readouterr()
    assert run(str(path), "-o", str(out), "--no-report") == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert "1 case(s) in" in err and "were run with another configuration" in err
    assert "  standard: scheme.viscosity.alpha 0.01 -> 0.05" in err and "--replace" in err
    assert summary_rows(out) == before  # nothing replaced
    # --resume says when it cannot use a checkpoint: here one of the old configuration
    (out / "standard" / "status.json").unlink()  # as if killed after a checkpoint
    with zipfile.ZipFile(out / "standard" / "checkpoint.npz", "w") as z:
        z.writestr("P.npy", b"whole, but of the old configuration")
    assert run(str(path), "-o", str(out), "--no-report", "--resume") == 0
    printed = capsys.readouterr().out
    assert "standard: --resume ignores its checkpoint: checkpoint.npz was written for another configuration " \
           "(scheme.viscosity.alpha 0.01 -> 0.05); the case starts afresh" in printed
    assert "1 complete (skipped), 1 to run" in printed
    study_file(tmp_path, text.replace("alpha: 0.01", "alpha: 0.02"))
    assert run(str(path), "-o", str(out), "--no-report", "--replace") == 0
    assert "standard: its results are replaced (another configuration: scheme.viscosity.alpha 0.05 -> 0.02)" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("old", "new", "where", "words"),
    [
        ("gamma: 7", "gamma: true", "scheme.eos.gamma", "expected a number, found the boolean true"),
        ("alpha: 0.01", "alpha: true", "scheme.viscosity.alpha", "expected a number, found the boolean true"),
        ("dx: 0.1", "dx: true", "scene.layout.dx", "expected a number <= 0.5, found the boolean true"),
        ("layout: {kind: lattice, dx: 0.1}", "layout: {kind: random, n: 300, seed: false}", "scene.layout.seed", "found the boolean false"),
        ("corrections: [xsph]", "corrections: [{name: xsph, eps: true}]", "scheme.corrections[0].eps", "the boolean true"),
        ("  standard: {}\n", '  "std\\n": {}\n', "variants", "found \"std\\n\""),
        ("  standard: {}\n", f"  {'s' * 300}: {{}}\n", "variants", "has at most 100 characters"),
        ("{name: elliptical_drop,", "{name: elliptical_drop, radius: 1.0e-300,", "scene", "a single particle"),
    ],
)
def test_booleans_are_not_numbers_names_fit_a_directory_and_bodies_have_neighbours(registry, old, new, where, words):
    from sphkit.contract.errors import ConfigError
    from sphkit.study import load_study_text

    text = tiny_study(**TINY)
    assert old in text
    with pytest.raises(ConfigError) as info:
        load_study_text(text.replace(old, new), registry, file="s.yaml")
    (problem,) = info.value.problems
    assert problem.dotted_path.startswith(where) and problem.line is not None and words in problem.message, problem.format()


def test_validate_refuses_what_run_refuses_and_prints_names_escaped(tmp_path, capsys):
    tank = textwrap.dedent(
        """
        study: tank
        scene: {name: hydrostatic_tank, dx: 0.1, depth: 0.5, width: 0.5}
        scheme: {kernel: cubic_spline, eos: {name: tait, c0: 20.0}, formulation: symmetric,
                 integrator: leapfrog, body_forces: [gravity]}
        run: {t_end: 0.001}
        """
    )
    assert main(["study", "validate", str(study_file(tmp_path, tank))]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert "scheme.boundaries: the scene has walls but the scheme names no boundary treatment" in err
    text = tiny_study(**TINY).replace("  standard: {}\n", '  "std\\e[31mRED": {}\n')
    assert main(["study", "validate", str(study_file(tmp_path, text))]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert "\x1b" not in err and 'variants.std\\e[31mRED' in err and '"std\\e[31mRED"' in err


def _failing_writes(monkeypatch, number: int, fails) -> None:
    """Every atomic write of a file whose name ``fails(name)`` fails with the errno ``number``."""
    import sphkit.contract.output

    real = sphkit.contract.output.tempfile.mkstemp

    def mkstemp(*args, **kwargs):
        name = str(kwargs.get("prefix", ""))[1:-1]  # ".name." for the file "name"
        if fails(name):
            raise OSError(number, os.strerror(number))
        return real(*args, **kwargs)

    monkeypatch.setattr(sphkit.contract.output.tempfile, "mkstemp", mkstemp)


def _report_file(name: str) -> bool:
    return name == "report.md" or name.endswith(".png")


def test_a_full_disk_or_a_read_only_root_is_the_machines_fault_never_exit_3(tmp_path, monkeypatch, capsys):
    import errno

    text = tiny_study(**TINY).replace("run: {t_end: 0.0001,", "run: {checkpoint_interval: 2.0e-5, t_end: 0.0001,")
    path = study_file(tmp_path, text)
    out = tmp_path / "out"
    # the disk fills up at the first checkpoint: the study stops there, nothing recorded as failed
    with monkeypatch.context() as m:
        _failing_writes(m, errno.ENOSPC, lambda name: name == "checkpoint.npz")
        assert run(str(path), "-o", str(out)) == ExitCode.CASES_FAILED
    captured = capsys.readouterr()
    assert "the study stopped: cannot write" in captured.err and "checkpoint.npz: No space left on device" in captured.err
    assert "1 not started" in captured.out and not list(out.glob("*/status.json")) and "Traceback" not in captured.err
    # the next plain run completes the rest, as the docs say; then the figures do not fit
    with monkeypatch.context() as m:
        _failing_writes(m, errno.ENOSPC, _report_file)
        assert run(str(path), "-o", str(out)) == ExitCode.CASES_FAILED
    captured = capsys.readouterr()
    assert "2 to run" in captured.out and len(summary_rows(out)) == 2
    assert "the report cannot be written: cannot write" in captured.err and "No space left on device" in captured.err
    assert f"sphkit report {out}" in captured.err and "internal error" not in captured.err
    # `sphkit report` on a root it may not write: a message, exit 1
    with monkeypatch.context() as m:
        _failing_writes(m, errno.EROFS, _report_file)
        assert main(["report", str(out)]) == ExitCode.CASES_FAILED
    err = capsys.readouterr().err
    assert "sphkit: error: cannot write" in err and "Read-only file system" in err and "internal error" not in err
    assert main(["report", str(out)]) == 0


def test_an_ascii_terminal_gets_plain_letters_not_an_error(tmp_path, monkeypatch):
    import io

    streams = {name: io.TextIOWrapper(io.BytesIO(), encoding="ascii", errors="strict") for name in ("stdout", "stderr")}
    for name, stream in streams.items():
        monkeypatch.setattr(sys, name, stream)
    path = study_file(tmp_path)
    assert main(["study", "validate", str(path)]) == 0
    assert run(str(path), "-o", str(tmp_path / "out"), "--no-report") == 0
    for stream in streams.values():
        stream.flush()
    printed = streams["stdout"].buffer.getvalue().decode("ascii")
    assert "valid - 2 variants" in printed and "standard: completed - 317 particles" in printed
    assert streams["stdout"].errors == "strict"  # put back as it was


def _plugin_module(folder: Path, name: str, text: str) -> None:
    (folder / f"{name}.py").write_text(textwrap.dedent(text))


def test_a_broken_plugin_is_a_warning_naming_it_and_every_other_command_works(tmp_path, monkeypatch, capsys):
    from importlib.metadata import EntryPoint

    import sphkit.contract.registry

    monkeypatch.syspath_prepend(str(tmp_path))
    _plugin_module(tmp_path, "exits_plugin", "import sys\nsys.exit('cannot find my licence file')\n")
    _plugin_module(tmp_path, "hook_plugin", """
        from sphkit import hookimpl

        @hookimpl
        def sphkit_register(registry, extra_arg):
            pass
        """)
    _plugin_module(tmp_path, "kernel_plugin", """
        from sphkit import Kernel, hookimpl

        class Forgetful(Kernel):
            name = "forgetful"
            description = "its shape_functions forgets the dimension"
            reference = "test"
            support = 2.0

            def shape_functions(self):
                return (lambda q: q, lambda q: 1.0)

        @hookimpl
        def sphkit_register(registry):
            registry.add(Forgetful)
        """)
    installed = sphkit.contract.registry.entry_points(group="sphkit")
    broken = [EntryPoint(name, name, "sphkit") for name in ("exits_plugin", "hook_plugin", "kernel_plugin")]
    monkeypatch.setattr(sphkit.contract.registry, "entry_points", lambda group: [*installed, *broken])
    assert main(["plugins", "list", "--category", "kernel"]) == 0
    captured = capsys.readouterr()
    assert "cubic_spline" in captured.out and "forgetful" not in captured.out
    assert "exits_plugin (exits_plugin) failed to import and was skipped: it called sys.exit('cannot find my licence file')" in captured.err
    assert "hook_plugin was skipped: its hook does not match sphkit's" in captured.err and "sphkit calls sphkit_register(registry)" in captured.err
    assert "kernel_plugin was rejected" in captured.err and "shape_functions: takes shape_functions(self)" in captured.err
    assert main(["study", "validate", str(study_file(tmp_path))]) == 0
    text = tiny_study(**TINY).replace("kernel: cubic_spline", "kernel: forgetful")
    assert main(["study", "validate", str(study_file(tmp_path, text))]) == ExitCode.USAGE_ERROR
    assert "unknown kernel 'forgetful'" in capsys.readouterr().err
    assert main(["-p", "exits_plugin", "plugins", "list"]) == ExitCode.USAGE_ERROR  # named on the command line: refused
    assert "cannot import the plugin module 'exits_plugin': it called sys.exit(" in capsys.readouterr().err


def test_the_memory_estimate_counts_at_most_every_particle_as_a_neighbour(registry):
    from sphkit.study import load_study_text
    from sphkit.study.checks import bytes_per_particle, estimate_memory

    # h = 1000 x the spacing on a 317-particle drop: every particle sees all 317, about 10^5
    # pairs (refused before as "needs about 54.2 GiB")
    study = load_study_text(tiny_study(**TINY).replace("h_factor: 1.3", "h_factor: 1000"), registry, file="s.yaml")
    assert estimate_memory(study.cases()[0], 317, 2, 2.0) < 2 * 2**20
    assert bytes_per_particle(2, 2.0, 1000, 0.2, 2, 317) == bytes_per_particle(2, 2.0, 10**6, 0.2, 2, 317)
