"""Input errors: every problem of a study placed at its file, line and key; physics checked
before anything runs; faults that name the path. And a property: random mutations of a
valid study always end in a SphkitError that says where, never in another exception."""

from __future__ import annotations

import copy
import errno
import math
import os
import re
from collections import Counter

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tiny_study import count_resolutions, one_thread, tiny_study  # noqa: F401 - one_thread is a fixture

import sphkit
from sphkit import ConfigError, SphkitError, hookimpl
from sphkit.cli import main
from sphkit.contract.components import EquationOfState, Kernel
from sphkit.contract.errors import ExitCode
from sphkit.study import dump_yaml, load_study_text
from sphkit.study.yamlio import parse_yaml

pytestmark = pytest.mark.usefixtures("one_thread")


def problems(text: str, registry, file: str = "study.yaml"):
    with pytest.raises(ConfigError) as info:
        load_study_text(text, registry, file=file)
    return info.value.problems


def test_the_tiny_study_is_valid(registry):
    study = load_study_text(tiny_study(), registry, file="tiny.yaml")
    assert len(study.cases()) == 4


# -- cross checks ----------------------------------------------------------------------------


def test_h_below_the_particle_spacing_is_rejected_with_the_reason(registry):
    (p,) = [p for p in problems(tiny_study().replace("h_factor: 1.3", "h_factor: 0.8"), registry) if "h_factor" in p.dotted_path]
    assert p.file == "study.yaml" and p.line == 6 and p.dotted_path == "scheme.h_factor"
    assert "below the spacing" in p.message and p.expected.startswith("h_factor >= 1") and p.found == "0.8"


def test_a_sweep_value_that_breaks_a_cross_check_is_placed_at_the_sweep(registry):
    text = tiny_study(sweep=None) + "sweep:\n  product:\n    scheme.h_factor: [1.3, 0.5]\n"
    found = problems(text, registry)
    placed = [p for p in found if p.dotted_path == "sweep.product.scheme.h_factor[1]"]
    assert placed and "0.5" in placed[0].message and placed[0].line == text.splitlines().index("    scheme.h_factor: [1.3, 0.5]") + 1


def test_gradient_correction_with_too_few_neighbours_names_the_correction(registry):
    text = tiny_study().replace("    corrections: [kernel_renormalisation, gradient_correction]", "    h_factor: 0.45\n    corrections: [kernel_renormalisation, gradient_correction]")
    found = problems(text, registry)
    grad = [p for p in found if p.dotted_path == "variants.corrected.corrections[1]"]
    assert grad and "gradient_correction" in grad[0].message and "neighbours" in grad[0].message
    assert "larger h_factor" in grad[0].expected
    assert any(p.dotted_path == "variants.corrected.h_factor" for p in found)  # and all at once


class Only3D(Kernel):
    name = "only_3d"
    description = "a kernel defined in 3D only (test)"
    reference = "test"
    dimensions = (3,)

    @property
    def support(self) -> float:
        return 2.0


class SilentEOS(EquationOfState):
    name = "silent"
    description = "an EOS with zero sound speed (test)"
    reference = "test"

    def reference_sound_speed(self, rho0: float) -> float:
        return 0.0


class _Plugin:
    @hookimpl
    def sphkit_register(self, registry):
        registry.add(Only3D)
        registry.add(SilentEOS)


@pytest.fixture(scope="module")
def test_registry():
    return sphkit.build_registry(plugins=[_Plugin()])


def test_a_kernel_not_defined_in_the_scenes_dimension(test_registry):
    text = tiny_study().replace("  standard: {}", "  standard: {kernel: only_3d}")
    (p,) = problems(text, test_registry)
    assert p.dotted_path == "variants.standard.kernel" and "not defined in 2 dimensions" in p.message
    assert "3D" in p.expected


def test_an_eos_with_zero_sound_speed(test_registry):
    text = tiny_study().replace("eos: {name: tait, B: 285.714e6, gamma: 7}", "eos: silent")
    (p,) = problems(text, test_registry)
    assert p.dotted_path == "scheme.eos" and "sound speed c0 = 0.0" in p.message


@pytest.mark.parametrize(
    ("old", "new", "path", "words"),
    [
        ("B: 285.714e6", "B: .nan", "scheme.eos.B", "finite"),
        ("B: 285.714e6", "B: -1.0", "scheme.eos.B", "> 0"),
        ("B: 285.714e6, gamma: 7", "c0: 0.0, gamma: 7", "scheme.eos.c0", "> 0"),
        ("{name: elliptical_drop,", "{name: elliptical_drop, rho0: -1000.0,", "scene.rho0", "> 0"),
        ("h_factor: 1.3", "h_factor: .inf", "scheme.h_factor", "finite"),
        ("run: {t_end: 0.0004,", "run: {t_end: 0.0001,", "run.output_times[0]", "after t_end"),
    ],
)
def test_non_physical_numbers_are_rejected_with_a_reason(registry, old, new, path, words):
    text = tiny_study()
    assert old in text
    found = problems(text.replace(old, new), registry)
    assert any(p.dotted_path == path and words in p.message for p in found), [p.format() for p in found]


def test_a_study_larger_than_the_machine_is_refused_with_the_estimate(registry, monkeypatch):
    monkeypatch.setenv("SPHKIT_MEMORY_LIMIT", "64M")
    (p,) = problems(tiny_study().replace("dx: 0.1", "dx: 0.01"), registry)
    assert p.dotted_path == "scene" and "needs about" in p.message and "more than this machine's 64.0 MiB" in p.message
    assert re.match(r"3\d{4} particles, about [\d.]+ MiB", p.found) and "standard-cfl0.2" in p.message


def test_the_memory_check_does_not_build_a_huge_scene(registry):
    found = problems(tiny_study().replace("dx: 0.1", "dx: 0.0001"), registry)
    assert any("needs about" in p.message for p in found)  # 3e8 particles: refused at once


@pytest.mark.parametrize("directory", ["../elsewhere", "/tmp/absolute", "results/../../up"])
def test_an_output_directory_cannot_leave_the_working_tree(registry, directory):
    found = problems(tiny_study() + f"outputs: {{dir: {directory}}}\n", registry)
    assert [p.dotted_path for p in found] == ["outputs.dir"]


def test_a_case_directory_cannot_escape_the_root_through_a_link(tmp_path, registry):
    from sphkit.run.casedir import case_directory

    (tmp_path / "root").mkdir()
    (tmp_path / "outside").mkdir()
    os.symlink(tmp_path / "outside", tmp_path / "root" / "standard")
    with pytest.raises(SphkitError, match="leads outside the output root"):
        case_directory(tmp_path / "root", "standard")
    with pytest.raises(SphkitError, match="cannot name a directory"):
        case_directory(tmp_path / "root", "../standard")


def test_cli_reports_every_problem_with_file_and_line_and_exits_2(tmp_path, capsys):
    text = tiny_study().replace("h_factor: 1.3", "h_factor: 0.5").replace("alpha: 0.01", "alpah: 0.01").replace("integrator: predictor_corrector", "integrator: predictor_corector")
    path = tmp_path / "broken.yaml"
    path.write_text(text)
    assert main(["study", "run", str(path), "-o", str(tmp_path / "out")]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert f"{path}:11: scheme.integrator: unknown integrator 'predictor_corector'; did you mean 'predictor_corrector'?" in err
    assert f"{path}:9: scheme.viscosity.alpah: unknown parameter 'alpah'" in err
    assert "problems found in" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # refused before anything started


def test_unknown_executor_and_misplaced_options(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(tiny_study())
    assert main(["study", "run", str(path), "--executor", "dusk"]) == ExitCode.USAGE_ERROR
    assert "did you mean 'dask'" in capsys.readouterr().err
    assert main(["study", "run", str(path), "--address", "tcp://127.0.0.1:1"]) == ExitCode.USAGE_ERROR
    assert "--address is not an option of the local executor" in capsys.readouterr().err
    assert main(["study", "run", str(path), "--workers", "0"]) == ExitCode.USAGE_ERROR


# -- faults that name the path ------------------------------------------------------------------


def test_an_output_root_that_is_a_file_names_the_path(tmp_path, capsys):
    path = tmp_path / "s.yaml"
    path.write_text(tiny_study(sweep=None))
    blocker = tmp_path / "results"
    blocker.write_text("not a directory")
    assert main(["study", "run", str(path), "-o", str(blocker / "sub"), "--workers", "1"]) == ExitCode.USAGE_ERROR
    err = capsys.readouterr().err
    assert f"cannot create the output directory {blocker / 'sub'}" in err and "Traceback" not in err


def test_a_full_disk_names_the_file_and_leaves_no_status(tmp_path, registry, monkeypatch, capsys):
    import sphkit.contract.output

    path = tmp_path / "s.yaml"
    path.write_text(tiny_study(sweep=None, t_end=1.0e-4))
    real = sphkit.contract.output.tempfile.mkstemp

    def mkstemp(*args, **kwargs):
        if str(kwargs.get("prefix", "")).startswith(".particles_"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(*args, **kwargs)

    monkeypatch.setattr(sphkit.contract.output.tempfile, "mkstemp", mkstemp)
    code = main(["study", "run", str(path), "-o", str(tmp_path / "out"), "--workers", "1", "--no-report", "--only", "standard"])
    assert code == ExitCode.CASES_FAILED
    import json

    # a full disk is the machine's fault, not the case's: the study stops at once, naming the
    # file, and the case is not recorded as failed (the next plain run runs it)
    err = capsys.readouterr().err
    assert "the study stopped: cannot write" in err and "snapshots/particles_0000.vtu" in err
    assert "No space left on device" in err and "Traceback" not in err
    assert not (tmp_path / "out" / "standard" / "status.json").exists()
    monkeypatch.setattr(sphkit.contract.output.tempfile, "mkstemp", real)
    assert main(["study", "run", str(path), "-o", str(tmp_path / "out"), "--workers", "1", "--no-report", "--only", "standard"]) == 0
    assert json.loads((tmp_path / "out" / "standard" / "status.json").read_text())["status"] == "completed"

    # when even the status cannot be written, the study stops on the fault (exit 1), naming the path,
    # with nothing that counts as done; once there is room again, the next run completes it
    (tmp_path / "out2").mkdir()
    (tmp_path / "out2" / ".sphkit-study").write_text("{}\n")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(sphkit.contract.output.tempfile, "mkstemp", full)
    code = main(["study", "run", str(path), "-o", str(tmp_path / "out2"), "--workers", "1", "--no-report", "--only", "standard"])
    assert code == ExitCode.CASES_FAILED
    captured = capsys.readouterr()
    assert "the study stopped: cannot write" in captured.err and str(tmp_path / "out2" / "standard") in captured.err
    assert "No space left" in captured.err and "Traceback" not in captured.err
    assert "the summary cannot be written" in captured.out and "run the study again to resume" in captured.out
    assert not (tmp_path / "out2" / "standard" / "status.json").exists()
    monkeypatch.setattr(sphkit.contract.output.tempfile, "mkstemp", real)
    assert main(["study", "run", str(path), "-o", str(tmp_path / "out2"), "--workers", "1", "--no-report", "--only", "standard"]) == 0
    assert json.loads((tmp_path / "out2" / "standard" / "status.json").read_text())["status"] == "completed"


# -- the property --------------------------------------------------------------------------------------

VALID = parse_yaml(tiny_study()).data  # YAML 1.2, as sphkit reads it (2.5e-4 is a number)


def _paths(data, prefix=()):
    out = [prefix] if prefix else []
    if isinstance(data, dict):
        for k, v in data.items():
            out += _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += _paths(v, prefix + (i,))
    return out


def _parent(data, path):
    for part in path[:-1]:
        data = data[part]
    return data


scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 0.0, -0.0, 1e-300, 1e300, -1e-9, 2**63, "", "1.3", "yes", "none", "~"]),
    st.text(max_size=12),
)
values = st.one_of(scalars, st.lists(scalars, max_size=3), st.dictionaries(st.text(max_size=6), scalars, max_size=3))
NAMES = ["cubic_splin", "tait2", "xsph_", "standard", "leapfrog", "wendland_c2", "newtonian", "gaussian", "none", "lattice", "random"]
CORRUPTIONS = [":", "[", "]", "{", "}", "&a", "*a", "!!python/object/apply:os.system ['true']", "\t", "- ", "? ", "|", ">", "%", "@", "`", '"', "'", "\x00", "<<: *x", "!!binary", "\n  - x\n"]


#: Values for the classes of issue 15 (paths, intervals)
OUTPUT_DIRS = ["~/x", "~", ".", "a/../b", "/abs", "x\x00y", "C:\\x", "results/ok", "", " ", "..", "./.", "link/x"]
INTERVALS = [1e-300, 5e-324, 1e-30, 1e-12, 1e-9, 1e300, 0.0, -1e-9, math.inf, math.nan, 2.5e-5]
INTERVAL_KEYS = [("run", "series_interval"), ("run", "checkpoint_interval"), ("run", "t_end"), ("run", "max_steps"),
                 ("scheme", "timestep")]


def _size_mutation(draw, text: str) -> str:
    """Something large: a long list or string, deep nesting, many variants, a large sweep."""
    what = draw(st.sampled_from(["list", "string", "nesting", "variants", "sweep"]))
    n = draw(st.sampled_from([10_000, 60_000, 400_000]))
    if what == "list":
        return text + "extra: [" + "1," * n + "1]\n"
    if what == "string":
        return text + "description: '" + "x" * (n * 5) + "'\n"
    if what == "nesting":
        depth = draw(st.sampled_from([50, 500, 5000]))
        return text + "extra: " + "[" * depth + "]" * depth + "\n"
    if what == "variants":
        return text.replace("variants:\n", "variants:\n" + "".join(f"  v{i}: {{}}\n" for i in range(n // 100)), 1)
    values = ", ".join(str(1.2 + i * 1e-4) for i in range(n // 500))
    return text + f"    scheme.h_factor: [{values}]\n"


def _shape_mutation(draw, data):
    """The right values in the wrong shape."""
    what = draw(st.sampled_from(["top_list", "top_scalar", "wrap_list", "wrap_dict", "flatten"]))
    if what == "top_list":
        return [data]
    if what == "top_scalar":
        return draw(st.sampled_from([1, "study", None, 0.5]))
    path = draw(st.sampled_from(_paths(data)))
    parent = _parent(data, path)
    if what == "wrap_list":
        parent[path[-1]] = [parent[path[-1]]]
    elif what == "wrap_dict":
        parent[path[-1]] = {"value": parent[path[-1]]}
    elif isinstance(parent[path[-1]], dict | list):
        parent[path[-1]] = str(parent[path[-1]])
    return data


@st.composite
def mutated_study(draw):
    data = copy.deepcopy(VALID)
    kind = draw(
        st.sampled_from(
            ["delete", "replace", "rename", "unknown_name", "numbers", "yaml_text", "several", "size", "shape", "paths", "intervals"]
        )
    )
    if kind == "size":
        return kind, _size_mutation(draw, dump_yaml(data))
    if kind == "shape":
        return kind, dump_yaml(_shape_mutation(draw, data))
    if kind == "paths":
        data.setdefault("outputs", {})["dir"] = draw(st.sampled_from(OUTPUT_DIRS))
        return kind, dump_yaml(data)
    if kind == "intervals":
        for _ in range(draw(st.integers(1, 3))):
            section, key = draw(st.sampled_from(INTERVAL_KEYS))
            value = draw(st.sampled_from(INTERVALS))
            if key == "timestep":
                data[section][key] = {"mode": "fixed", "dt": value}
            elif key == "max_steps":
                data[section][key] = draw(st.sampled_from([1, 10, 10**18, 0, -5]))
            else:
                data[section][key] = value
        return kind, dump_yaml(data)
    rounds = draw(st.integers(2, 4)) if kind == "several" else 1
    for _ in range(rounds):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = _parent(data, path)
        key = path[-1]
        action = draw(st.sampled_from(["delete", "replace", "rename", "unknown_name", "numbers"])) if kind in ("several", "yaml_text") else kind
        if action == "delete":
            del parent[key]
        elif action == "replace":
            parent[key] = draw(values)
        elif action == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from([f"{key}x", f"{key}"[:-1] or "k", "extra", "Name", "name"]))] = parent.pop(key)
        elif action == "unknown_name":
            parent[key] = draw(st.sampled_from(NAMES))
        elif action == "numbers":
            value = parent[key]
            if isinstance(value, int | float) and not isinstance(value, bool):
                parent[key] = value * draw(st.sampled_from([-1, 0, 1e-9, 1e9, math.nan, math.inf]))
            else:
                parent[key] = draw(st.sampled_from([-1.0, 0, math.nan, -math.inf, 1e308]))
    text = dump_yaml(data)
    if kind == "yaml_text":
        for _ in range(draw(st.integers(1, 3))):
            at = draw(st.integers(0, len(text)))
            if draw(st.booleans()):
                text = text[:at] + draw(st.sampled_from(CORRUPTIONS)) + text[at:]
            else:
                text = text[:at] + text[at + draw(st.integers(1, 20)) :]
    return kind, text


def _sweep_size(text: str) -> tuple[int, int]:
    """``(combinations, values)`` of the sweep of a study's text as written (``(1, 0)``
    without one): what its validation may resolve, one document per combination and one
    per value (to tell which keys change which variant)."""
    try:
        raw = parse_yaml(text).data
    except Exception:  # noqa: BLE001 - a text that does not parse has no sweep
        return 1, 0
    sweep = raw.get("sweep") if isinstance(raw, dict) else None
    if not isinstance(sweep, dict):
        return 1, 0
    tables = [t for t in (sweep.get("product"), sweep.get("zip")) if isinstance(t, dict)]
    lists = [v for t in tables for v in t.values() if isinstance(v, list)]
    product = sweep.get("product") if isinstance(sweep.get("product"), dict) else {}
    zipped = sweep.get("zip") if isinstance(sweep.get("zip"), dict) else {}
    combos = math.prod(len(v) for v in product.values() if isinstance(v, list))
    combos *= max((len(v) for v in zipped.values() if isinstance(v, list)), default=1)
    return max(combos, 1), sum(len(v) for v in lists)


def test_mutated_study_files_end_in_a_sphkit_error_that_says_where(registry, capsys, monkeypatch):
    """Every mutation (keys, values, YAML text, and the classes of issue 15: size, shape,
    output paths, intervals) is refused with a problem placed at a line, or accepted,
    with bounded work: at most one document resolved per sweep combination and per sweep
    value (and the base), so no mutation costs more than its cases (the YAML reader bounds
    the bytes and nodes; the case count is bounded by ``max_cases``). An accepted one is
    bounded too (its output root stays inside the working directory, its time series and
    step count are finite and capped). No wall clock: timings belong to the benchmarks."""
    import sphkit.study.load
    import sphkit.study.sweep
    import sphkit.study.variants
    from sphkit.study.checks import max_cases
    from sphkit.study.model import MAX_CHECKPOINTS, MAX_SERIES_ROWS

    tried: Counter[str] = Counter()
    outcomes: Counter[str] = Counter()
    resolved = count_resolutions(monkeypatch)
    most = [0]

    @settings(max_examples=int(os.environ.get("SPHKIT_MUTATIONS", "500")), deadline=None, suppress_health_check=list(HealthCheck), database=None)
    @given(mutated_study())
    def check(mutation):
        kind, text = mutation
        tried[kind] += 1
        resolved[0] = 0
        try:
            study = load_study_text(text, registry, file="mutated.yaml")
        except ConfigError as exc:
            outcomes["ConfigError"] += 1
            assert exc.problems
            for p in exc.problems:
                assert p.file == "mutated.yaml", p.format()
                assert (p.line is not None and p.line >= 1) or (not p.path and "file" in p.message), p.format()
                assert p.message.strip()
        except SphkitError as exc:  # another typed error must still say where
            outcomes[type(exc).__name__] += 1
            assert "mutated.yaml" in str(exc) or "study" in str(exc)
        else:
            outcomes["valid"] += 1
            out = study.outputs.dir
            assert not os.path.isabs(out) and ".." not in out.split("/") and not out.startswith("~")
            assert len(study.cases()) <= max_cases()[0]
            for case in study.cases():
                run = case.run
                assert run.t_end / run.series_interval <= MAX_SERIES_ROWS
                assert run.checkpoint_interval is None or run.t_end / run.checkpoint_interval <= MAX_CHECKPOINTS
                if case.scheme.timestep.mode == "fixed":
                    assert run.t_end / case.scheme.timestep.dt <= run.max_steps
        finally:
            combos, values = _sweep_size(text)
            most[0] = max(most[0], resolved[0])
            assert resolved[0] <= 1 + combos + values, f"{kind}: {resolved[0]} documents resolved for {combos} combination(s)"

    check()
    total = sum(tried.values())
    with capsys.disabled():
        print(
            f"\nmutated study inputs tried: {total} {dict(tried)}; outcomes {dict(outcomes)}; "
            f"at most {most[0]} documents resolved for one"
        )
    assert total >= 100 and outcomes["ConfigError"] > total // 2
    assert all(tried[k] for k in ("size", "shape", "paths", "intervals"))


# -- the property, for interrupted runs ---------------------------------------------------------------


@pytest.fixture(scope="module")
def interrupted_setup(tmp_path_factory, one_thread):
    folder = tmp_path_factory.mktemp("interrupted")
    path = folder / "s.yaml"
    path.write_text(tiny_study(sweep=None, t_end=1.0e-4))
    clean = folder / "clean"
    assert main(["study", "run", str(path), "-o", str(clean), "--workers", "1", "--no-report", "--no-progress"]) == 0
    return path, clean


def test_a_run_interrupted_at_any_write_is_completed_by_the_next_run(interrupted_setup, tmp_path_factory, monkeypatch, capsys):
    """A full disk or a second Ctrl-C at the k-th file write of a study, for any k: the run ends
    with a user-facing exit code (never 3, never a traceback), nothing half-written counts as
    done, and the next run completes the study with the very numbers of an uninterrupted one."""
    import sphkit.contract.output
    from tiny_study import summary_rows

    path, clean = interrupted_setup
    real = sphkit.contract.output.tempfile.mkstemp
    seen: Counter[str] = Counter()

    @settings(max_examples=int(os.environ.get("SPHKIT_INTERRUPTIONS", "10")), deadline=None, suppress_health_check=list(HealthCheck), database=None)
    @given(st.integers(1, 26), st.sampled_from(["disk full", "ctrl-c"]))
    def check(k, fault):
        out = tmp_path_factory.mktemp("run")
        calls = [0]

        def mkstemp(*args, **kwargs):
            calls[0] += 1
            if calls[0] == k:
                if fault == "ctrl-c":
                    raise KeyboardInterrupt
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            return real(*args, **kwargs)

        monkeypatch.setattr(sphkit.contract.output.tempfile, "mkstemp", mkstemp)
        try:
            code = main(["study", "run", str(path), "-o", str(out), "--workers", "1", "--no-report", "--no-progress"])
        finally:
            monkeypatch.setattr(sphkit.contract.output.tempfile, "mkstemp", real)
        captured = capsys.readouterr()
        assert code in (ExitCode.OK, ExitCode.CASES_FAILED, ExitCode.USAGE_ERROR, ExitCode.INTERRUPTED), captured.err
        assert "Traceback" not in captured.err and "internal error" not in captured.err
        seen[f"{fault}->{int(code)}"] += 1
        assert main(["study", "run", str(path), "-o", str(out), "--workers", "1", "--no-report", "--no-progress", "--rerun-failed"]) == 0
        capsys.readouterr()
        assert summary_rows(out) == summary_rows(clean)  # bitwise: the same text
        assert not list(out.rglob("*.tmp"))

    check()
    with capsys.disabled():
        print(f"\ninterrupted runs: {dict(seen)}")
    assert sum(seen.values()) >= 5
