"""The ``sphkit`` command line."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from sphkit import ExitCode, __version__, cli

DATA = Path(__file__).parent / "data" / "studies"
FIXTURES = ["-p", "sphkit_study_fixtures"]
BROKEN = sorted(p.name for p in DATA.glob("*.yaml") if p.name not in {"valid.yaml", "sweep.yaml"})


@pytest.fixture(autouse=True)
def _environment(monkeypatch):
    monkeypatch.syspath_prepend(str(DATA))  # so that `-p sphkit_study_fixtures` imports
    monkeypatch.delenv("SPHKIT_DEBUG", raising=False)


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def test_console_script_is_installed():
    script = Path(sys.executable).with_name("sphkit")
    result = subprocess.run([str(script), "--help"], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "usage: sphkit" in result.stdout
    assert "plugins" in result.stdout and "study" in result.stdout


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0
    assert out.strip() == f"sphkit {__version__}"


# -- plugins --------------------------------------------------------------------------------


def test_plugins_list(capsys):
    code, out, _ = run(capsys, "plugins", "list")
    assert code == ExitCode.OK
    lines = out.splitlines()
    assert "kernel" in lines
    (row,) = [line for line in lines if line.split()[:1] == ["cubic_spline"]]
    assert "M4 cubic B-spline" in row and "[sphkit:kernels]" in row


def test_plugins_list_one_category_with_a_plugin(capsys):
    code, out, _ = run(capsys, *FIXTURES, "plugins", "list", "--category", "scene")
    assert code == ExitCode.OK
    assert out.splitlines()[0] == "scene"
    assert "toy_drop" in out and "[sphkit_study_fixtures]" in out
    assert "cubic_spline" not in out


def test_plugins_list_unknown_category_is_a_usage_error(capsys):
    code, _, err = run(capsys, "plugins", "list", "--category", "kernal")
    assert code == ExitCode.USAGE_ERROR
    assert "invalid choice: 'kernal'" in err and "'kernel'" in err


def test_plugins_show(capsys):
    code, out, _ = run(capsys, "plugins", "show", "cubic_spline")
    assert code == ExitCode.OK
    assert out.splitlines()[0] == "cubic_spline (kernel)"
    assert "provider:     sphkit:kernels" in out
    assert "reference:    Monaghan" in out
    assert "parameters:   none" in out


def test_plugins_show_parameter_table(capsys):
    code, out, _ = run(capsys, *FIXTURES, "plugins", "show", "toy_tait")
    assert code == ExitCode.OK
    rows = {line.split()[0]: line.split() for line in out.splitlines()[5:]}
    assert rows["name"] == ["name", "type", "default", "description"]
    assert rows["B"][:3] == ["B", "float", "required"]
    assert rows["gamma"][:3] == ["gamma", "float", "7.0"]


TYPED_PLUGIN = """
from typing import ClassVar, Literal

from pydantic import Field

import sphkit
from sphkit import Component, ParamsModel


class RandomPlacement(ParamsModel):
    kind: Literal["random"] = "random"


class LatticePlacement(ParamsModel):
    kind: Literal["lattice"] = "lattice"


class Typed(Component):
    category: ClassVar[str] = "metric"
    name: ClassVar[str] = "typed_metric"
    description: ClassVar[str] = "a metric with parameters of every kind of type"
    reference: ClassVar[str] = "a test fixture"

    class Params(ParamsModel):
        weights: Literal["volume", "mass"] = Field("volume", description="the weights")
        placement: RandomPlacement | LatticePlacement = Field(default_factory=RandomPlacement, discriminator="kind")
        cap: float | None = None
        g: tuple[float, ...] = (0.0, -9.81)


@sphkit.hookimpl
def sphkit_register(registry):
    registry.add(Typed)
"""


def test_plugins_show_spells_out_the_types(capsys, tmp_path, monkeypatch):
    """A Literal shows its values, a union of classes their names (not their modules)."""
    (tmp_path / "typed_params_plugin.py").write_text(TYPED_PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    code, out, _ = run(capsys, "-p", "typed_params_plugin", "plugins", "show", "typed_metric")
    assert code == ExitCode.OK
    lines = out.splitlines()[6:]
    main = lines[: next((k for k, line in enumerate(lines) if not line.startswith("    ")), len(lines))]
    types = {cells[0]: cells[1] for cells in (re.split(r"\s{2,}", line.strip()) for line in main)}
    assert types == {
        "weights": "'volume' | 'mass'",
        "placement": "RandomPlacement | LatticePlacement",
        "cap": "float | None",
        "g": "tuple[float, ...]",
    }
    # a parameter that is a choice of models shows each model's keys
    rest = "\n".join(lines[len(main):])
    assert "  placement: RandomPlacement" in rest and "  placement: LatticePlacement" in rest
    assert re.search(r"^\s+kind\s+'lattice'\s+'lattice'", rest, flags=re.M)


def test_plugins_show_unknown_name(capsys):
    code, _, err = run(capsys, "plugins", "show", "cubic_splin")
    assert code == ExitCode.USAGE_ERROR
    assert "did you mean 'cubic_spline'?" in err


def test_plugins_show_ambiguous_name_asks_for_a_category(capsys):
    code, _, err = run(capsys, *FIXTURES, "plugins", "show", "toy_twin")
    assert code == ExitCode.USAGE_ERROR
    assert "several categories (body_force, metric)" in err and "--category" in err
    code, out, _ = run(capsys, *FIXTURES, "plugins", "show", "toy_twin", "--category", "metric")
    assert code == ExitCode.OK
    assert out.startswith("toy_twin (metric)")


def test_unknown_plugin_module(capsys):
    code, _, err = run(capsys, "-p", "no_such_plugin_module", "plugins", "list")
    assert code == ExitCode.USAGE_ERROR
    assert "cannot import the plugin module 'no_such_plugin_module'" in err


# -- study validate -------------------------------------------------------------------------------


def test_study_validate_a_valid_file(capsys):
    path = DATA / "valid.yaml"
    code, out, err = run(capsys, *FIXTURES, "study", "validate", str(path))
    assert code == ExitCode.OK, err
    lines = out.splitlines()
    assert lines[0] == f"{path}: valid — 3 variants, 3 cases"
    assert lines[1].split() == ["case", "variant", "sweep"]
    assert [line.split()[0] for line in lines[2:]] == ["standard", "corrected", "standard_corrected"]


def test_study_validate_a_sweep(capsys):
    code, out, _ = run(capsys, *FIXTURES, "study", "validate", str(DATA / "sweep.yaml"))
    assert code == ExitCode.OK
    assert "valid — 2 variants, 24 cases" in out
    assert "scene.layout.n=500" in out
    assert "... and 4 more" in out


def test_study_validate_three_errors(capsys):
    path = DATA / "three_errors.yaml"
    code, out, err = run(capsys, *FIXTURES, "study", "validate", str(path))
    assert code == ExitCode.USAGE_ERROR
    assert out == ""
    heads = [line for line in err.splitlines() if line.startswith(str(path))]
    assert [h.split(": ")[0] for h in heads] == [f"{path}:6", f"{path}:8", f"{path}:15"]
    assert err.splitlines()[-1] == f"3 problems found in {path}"


@pytest.mark.parametrize("name", BROKEN)
def test_study_validate_broken_files(capsys, name):
    code, out, err = run(capsys, *FIXTURES, "study", "validate", str(DATA / name))
    assert code == ExitCode.USAGE_ERROR
    assert err.startswith(f"{DATA / name}:")
    assert "problem" in err.splitlines()[-1]


def test_study_validate_missing_file(capsys):
    code, _, err = run(capsys, "study", "validate", "no/such/study.yaml")
    assert code == ExitCode.USAGE_ERROR
    assert "no/such/study.yaml: cannot read the file: no such file" in err


# -- usage errors and failures ---------------------------------------------------------------------


@pytest.mark.parametrize(
    "argv",
    [["frobnicate"], ["study"], ["plugins"], ["study", "validate"], ["study", "explode"], ["--no-such-flag"], []],
)
def test_usage_errors_exit_2(capsys, argv):
    code, _, err = run(capsys, *argv)
    assert code == ExitCode.USAGE_ERROR
    assert "usage: sphkit" in err


def _failing(exc):
    def handler(args):
        raise exc

    return handler


def test_internal_error_is_one_paragraph_without_traceback(capsys, monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", [*cli.COMMANDS, cli.Command(("boom",), "fail", _failing(ZeroDivisionError("oops")))])
    code, _, err = run(capsys, "boom")
    assert code == ExitCode.INTERNAL_ERROR
    assert err.startswith("sphkit: internal error: ZeroDivisionError: oops")
    assert "SPHKIT_DEBUG=1" in err


def test_internal_error_traceback_with_debug(capsys, monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", [*cli.COMMANDS, cli.Command(("boom",), "fail", _failing(ValueError("bad")))])
    monkeypatch.setenv("SPHKIT_DEBUG", "1")
    assert cli.main(["boom"]) == ExitCode.INTERNAL_ERROR
    err = capsys.readouterr().err
    assert "Traceback" in err and "ValueError: bad" in err


def test_keyboard_interrupt_exits_130(capsys, monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", [*cli.COMMANDS, cli.Command(("wait",), "wait", _failing(KeyboardInterrupt()))])
    code, _, err = run(capsys, "wait")
    assert code == 130
    assert "interrupted" in err


def test_a_new_subcommand_is_one_table_entry(capsys, monkeypatch):
    def arguments(parser):
        parser.add_argument("file")

    def explain(args):
        print(f"explaining {args.file}")
        return ExitCode.OK

    monkeypatch.setattr(
        cli, "COMMANDS", [*cli.COMMANDS, cli.Command(("study", "describe"), "show the stages", explain, arguments)]
    )
    code, out, _ = run(capsys, "study", "describe", "x.yaml")
    assert code == ExitCode.OK and out == "explaining x.yaml\n"
    code, out, _ = run(capsys, "study", "--help")
    assert "describe" in out and "validate" in out
