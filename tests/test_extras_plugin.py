"""A third-party plugin, end to end: sphkit-extras found through its entry points,
listed, used from a study YAML and run through the conformance kit; the plugin
errors a user can meet; and the skeleton ``sphkit plugins new`` writes.

sphkit-extras is made discoverable the way an installation would (a temporary
``*.dist-info`` with its entry points, read from its ``pyproject.toml``, and the
package on ``sys.path``: :func:`sphkit.testing.plugins.discoverable`), so the
suite needs nothing beyond ``pip install -e ".[test]"``; the README and the docs
show the real ``pip install -e plugins/sphkit-extras``.
"""

from __future__ import annotations

import csv
import textwrap
import tomllib
import warnings
from pathlib import Path

import pytest
import yaml

from sphkit.cli import main
from sphkit.contract.registry import PluginLoadWarning, build_registry
from sphkit.study import dump_yaml, merge_scheme, read_yaml
from sphkit.testing.conformance import assert_conforms, check, conformance_entries
from sphkit.testing.plugins import discoverable, write_dist_info
from sphkit.scaffold import SKELETON_CATEGORIES

ROOT = Path(__file__).resolve().parents[1]
EXTRAS = ROOT / "plugins" / "sphkit-extras"
EXTRAS_COMPONENTS = {("kernel", "wendland_c6"), ("integrator", "pefrl"), ("formulation", "edac")}


@pytest.fixture(scope="module")
def extras():
    """sphkit-extras, visible through its entry points for the module's tests."""
    with discoverable(EXTRAS) as site:
        yield site


def _extras_entries(registry):
    return {(e.category, e.name): e for e in registry.entries() if e.provider.startswith("sphkit-extras:")}


# -- discovery --------------------------------------------------------------------------


def test_the_extras_arrive_through_their_entry_points(extras):
    registry = build_registry()
    found = _extras_entries(registry)
    assert set(found) == EXTRAS_COMPONENTS
    entry_points = tomllib.loads((EXTRAS / "pyproject.toml").read_text())["project"]["entry-points"]["sphkit"]
    assert {e.provider for e in found.values()} == {f"sphkit-extras:{name}" for name in entry_points}
    assert "cubic_spline" in registry.names("kernel")  # the built-ins are there too


def test_sphkit_plugins_list_shows_them(extras, capsys):
    assert main(["plugins", "list"]) == 0
    out = capsys.readouterr().out
    for _, name in EXTRAS_COMPONENTS:
        line = next(line for line in out.splitlines() if line.strip().startswith(name + " "))
        assert "[sphkit-extras:" in line


def test_disable_plugins_narrows_what_loads(extras, monkeypatch):
    monkeypatch.setenv("SPHKIT_DISABLE_PLUGINS", "sphkit-extras")
    assert _extras_entries(build_registry()) == {}
    monkeypatch.setenv("SPHKIT_DISABLE_PLUGINS", "extras_integrators")
    assert set(_extras_entries(build_registry())) == EXTRAS_COMPONENTS - {("integrator", "pefrl")}
    monkeypatch.setenv("SPHKIT_DISABLE_PLUGINS", "sphkit-extras:extras_kernels, extras_edac")
    assert set(_extras_entries(build_registry())) == {("integrator", "pefrl")}


# -- a study that uses them -----------------------------------------------------------------


def test_a_study_uses_them_end_to_end(extras, tmp_path, monkeypatch):
    """The plugin's own study file, shortened (coarser lattice, 0.5 ms), run by `sphkit study run`."""
    # cases run in this process use its per-process registry: build it afresh, with the plugin
    monkeypatch.setattr("sphkit.run.executors._REGISTRIES", {})
    doc = read_yaml(EXTRAS / "studies" / "extras_drop.yaml")
    scheme = merge_scheme(doc["scheme"], doc["variants"]["all_extras"])
    assert {scheme["kernel"], scheme["viscosity"]["name"], scheme["integrator"]} == {
        "wendland_c6",
        "morris_laminar",
        "pefrl",
    }
    doc["scene"]["layout"] = {"kind": "lattice", "dx": 0.05}
    doc["run"] = {"t_end": 5.0e-4, "output_times": [2.5e-4, 5.0e-4], "series_interval": 1.0e-4}
    doc["outputs"] = {"snapshots": "none"}
    study = tmp_path / "extras_drop.yaml"
    study.write_text(dump_yaml(doc))
    out = tmp_path / "results"

    assert main(["study", "validate", str(study)]) == 0
    code = main(["study", "run", str(study), "--output", str(out), "--only", "all_extras", "--workers", "1", "--no-progress"])
    assert code == 0
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["variant"] for r in rows] == ["all_extras"]
    assert rows[0]["status"] == "completed"
    assert abs(float(rows[0]["ab_error_extent@0.0005"])) < 5e-3
    config = yaml.safe_load(next(out.glob("*/config.yaml")).read_text())
    text = yaml.safe_dump(config)
    assert "wendland_c6" in text and "morris_laminar" in text and "pefrl" in text
    assert "all_extras" in (out / "report.md").read_text()


def test_the_study_file_is_valid_with_the_plugin_and_explains_what_is_missing_without(extras, tmp_path, monkeypatch, capsys):
    study = EXTRAS / "studies" / "extras_drop.yaml"
    assert main(["study", "validate", str(study)]) == 0
    monkeypatch.setenv("SPHKIT_DISABLE_PLUGINS", "sphkit-extras")
    assert main(["study", "validate", str(study)]) == 2
    err = capsys.readouterr().err
    assert "wendland_c6" in err and "pefrl" in err


# -- the conformance kit on them ------------------------------------------------------------


def test_the_extras_pass_the_conformance_kit(extras):
    entries = conformance_entries(provider="sphkit-extras")
    assert {(p.values[0].category, p.values[0].name) for p in entries} == EXTRAS_COMPONENTS
    for param in entries:
        report = assert_conforms(param.values[0])
        assert len(report.results) > 10


def test_the_declarations_of_the_extras_are_what_the_kit_checked(extras):
    registry = build_registry()
    pefrl = registry.get("integrator", "pefrl")
    assert (pefrl.order, pefrl.separable_order, pefrl.evaluations_per_step) == (2, 4, 4)


def test_the_readme_shows_the_real_installation():
    for text in ((EXTRAS / "README.md").read_text(), (ROOT / "docs" / "plugin-guide.md").read_text()):
        assert "pip install -e plugins/sphkit-extras" in text


# -- plugin errors -----------------------------------------------------------------------------


def _distribution(tmp_path: Path, name: str, source: str) -> Path:
    project = tmp_path / name
    (project / name).mkdir(parents=True)
    (project / name / "__init__.py").write_text(textwrap.dedent(source))
    (project / "pyproject.toml").write_text(
        f'[project]\nname = "{name}"\nversion = "0.1"\n[project.entry-points.sphkit]\n{name} = "{name}"\n'
    )
    return project


def test_a_component_with_an_open_parameter_model_is_rejected_and_the_rest_loads(tmp_path, extras):
    source = """
        from pydantic import BaseModel
        from sphkit import Kernel, hookimpl

        class Loose(BaseModel):
            h_scale: float = 1.0

        class LooseKernel(Kernel):
            '''A kernel whose parameters accept anything.'''
            name = "loose_kernel"
            description = "x"
            reference = "y"
            Params = Loose

        @hookimpl
        def sphkit_register(registry):
            registry.add(LooseKernel)
    """
    with discoverable(_distribution(tmp_path, "loose_plugin", source)):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            registry = build_registry()
    messages = [str(w.message) for w in caught if issubclass(w.category, PluginLoadWarning)]
    assert len(messages) == 1
    assert "loose_plugin" in messages[0] and "LooseKernel" in messages[0] and "forbid unknown keys" in messages[0]
    assert "loose_kernel" not in registry.names("kernel")
    assert "wendland_c6" in registry.names("kernel") and "tait" in registry.names("eos")


def test_write_dist_info_copies_every_entry_point(tmp_path):
    dist = write_dist_info(EXTRAS, tmp_path)
    text = (dist / "entry_points.txt").read_text()
    assert "[sphkit]" in text and "extras_kernels = sphkit_extras.kernels" in text
    assert "Name: sphkit-extras" in (dist / "METADATA").read_text()


# -- sphkit plugins new ------------------------------------------------------------------------


@pytest.mark.parametrize("category", SKELETON_CATEGORIES)
def test_plugins_new_writes_a_package_that_passes_the_structure_checks(category, tmp_path, capsys):
    name = f"my-{category}-plugin"
    assert main(["plugins", "new", name, "--category", category, "--directory", str(tmp_path)]) == 0
    root = tmp_path / name
    package = name.replace("-", "_")
    assert "pip install -e" in capsys.readouterr().out
    for path in ("pyproject.toml", "README.md", f"{package}/__init__.py", f"tests/test_{package}.py"):
        assert (root / path).is_file(), path
    project = tomllib.loads((root / "pyproject.toml").read_text())["project"]
    assert project["name"] == name and package in project["entry-points"]["sphkit"]
    with discoverable(root):
        registry = build_registry()
        entry = registry.entry(category, package)
        assert entry.provider == f"{name}:{package}"
        report = check(entry, structure_only=True)
        assert report.ok, str(report)


@pytest.mark.parametrize("category", SKELETON_CATEGORIES)
def test_the_skeleton_component_passes_the_whole_kit(category, tmp_path):
    """Every template, written and installed, passes the whole conformance kit (in 2D, a
    few random clouds per check): the templates cannot drift from the base classes."""
    name = f"full-{category}"
    assert main(["plugins", "new", name, "--category", category, "--directory", str(tmp_path), "--component", f"skeleton_{category}"]) == 0
    with discoverable(tmp_path / name):
        report = assert_conforms(build_registry().entry(category, f"skeleton_{category}"), dims=(2,), max_examples=3)
    behaviour = [r for r in report.results if not r.check.startswith("structure.")]
    assert behaviour or category in ("body_force", "executor"), f"no behavioural check ran on the {category} template"


def test_plugins_new_refuses_to_overwrite(tmp_path, capsys):
    (tmp_path / "taken").mkdir()
    assert main(["plugins", "new", "taken", "--category", "kernel", "--directory", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "already exists" in err and "nothing was written" in err
    assert list((tmp_path / "taken").iterdir()) == []


def test_plugins_new_rejects_a_bad_component_name(tmp_path, capsys):
    assert main(["plugins", "new", "ok-name", "--category", "eos", "--directory", str(tmp_path), "--component", "Bad-Name"]) == 2
    assert "--component" in capsys.readouterr().err
    assert not (tmp_path / "ok-name").exists()
