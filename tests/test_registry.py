"""The registry: built-ins through entry points, duplicates, unknown names, broken plugins."""

from __future__ import annotations

import ast
import subprocess
import sys
import textwrap
import warnings
from pathlib import Path

import pytest

import sphkit
from sphkit import Kernel, ParamsModel, hookimpl
from sphkit.contract.errors import DuplicateComponentError, RegistryError, UnknownComponentError
from sphkit.contract.registry import PluginLoadWarning, build_registry

ROOT = Path(__file__).resolve().parents[1]


class _Twin(Kernel):
    name = "cubic_spline"
    description = "a second cubic spline"
    reference = "test"


class _TwinPlugin:
    @hookimpl
    def sphkit_register(self, registry):
        registry.add(_Twin)


def test_builtins_arrive_through_entry_points(registry):
    builtins = [e for e in registry.entries() if e.component.__module__.startswith("sphkit_builtins.")]
    assert builtins and all(e.provider.startswith("sphkit:") for e in builtins)
    for category, name in [
        ("kernel", "cubic_spline"),
        ("eos", "tait"),
        ("correction", "gradient_correction"),
        ("viscosity", "monaghan_artificial"),
        ("formulation", "stress_divergence"),
        ("integrator", "predictor_corrector"),
        ("scene", "elliptical_drop"),
        ("metric", "semi_axes"),
    ]:
        assert registry.get(category, name).name == name


def test_duplicate_name_names_both_providers():
    with pytest.raises(DuplicateComponentError) as err:
        build_registry(plugins=[_TwinPlugin()])
    text = str(err.value)
    assert "sphkit:kernels" in text and "_TwinPlugin" in text and "cubic_spline" in text


def test_unknown_name_suggests_the_closest():
    # the built-in kernels only: an installed plugin's kernel (sphkit-extras' wendland_c6)
    # would be as close to the misspelt name as the built-ins' and could be the suggestion
    import sphkit_builtins.kernels

    registry = build_registry(use_entry_points=False, plugins=[sphkit_builtins.kernels])
    assert {"cubic_spline", "wendland_c2", "wendland_c4"} <= set(registry.names("kernel"))
    with pytest.raises(UnknownComponentError) as err:
        registry.get("kernel", "wendland_c3")
    assert err.value.suggestion in ("wendland_c2", "wendland_c4")
    assert "did you mean" in str(err.value) and "cubic_spline" in str(err.value)
    with pytest.raises(RegistryError, match="did you mean 'kernel'"):
        registry.names("kernels")


def test_components_must_declare_their_contract():
    class Loose(ParamsModel):
        model_config = {"extra": "allow"}

    class Bad(Kernel):
        name = "BadName"
        description = "x"
        reference = "y"

    class Open(Kernel):
        name = "open_kernel"
        description = "x"
        reference = "y"
        Params = Loose

    class NoRef(Kernel):
        name = "no_ref"
        description = "x"
        reference = ""

    reg = sphkit.Registry()
    with pytest.raises(RegistryError, match="snake_case"):
        reg.add(Bad)
    with pytest.raises(RegistryError, match="forbid unknown keys"):
        reg.add(Open)
    with pytest.raises(RegistryError, match="reference"):
        reg.add(NoRef)


def _fake_distribution(tmp_path: Path, module_source: str, module: str = "fake_sphkit_plugin") -> Path:
    site = tmp_path / "site"
    (site / f"{module}-0.1.dist-info").mkdir(parents=True)
    (site / f"{module}-0.1.dist-info" / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module}\nVersion: 0.1\n")
    (site / f"{module}-0.1.dist-info" / "entry_points.txt").write_text(f"[sphkit]\nfake = {module}\n")
    (site / f"{module}.py").write_text(textwrap.dedent(module_source))
    return site


PLUGIN_SOURCE = """
    import math
    from sphkit import Kernel, hookimpl

    class Lucy(Kernel):
        '''Lucy's quartic kernel, support h (written in q on [0, 1]).'''
        name = "lucy_quartic"
        description = "Lucy (1977) quartic kernel"
        reference = "Lucy (1977), AJ 82, 1013"
        @property
        def support(self):
            return 1.0
        def shape_functions(self, dim):
            def w(q):
                return (1 + 3 * q) * (1 - q) ** 3 if q < 1 else 0.0
            def dwdq(q):
                return -12 * q * (1 - q) ** 2 if q < 1 else 0.0
            return w, dwdq
        def normalisation(self, dim):
            return {1: 5 / 4, 2: 5 / math.pi, 3: 105 / (16 * math.pi)}[dim]

    @hookimpl
    def sphkit_register(registry):
        registry.add(Lucy)
"""


def test_a_plugin_is_loaded_from_its_entry_point(tmp_path, monkeypatch):
    site = _fake_distribution(tmp_path, PLUGIN_SOURCE)
    monkeypatch.syspath_prepend(str(site))
    reg = build_registry()
    entry = reg.entry("kernel", "lucy_quartic")
    assert entry.provider == "fake_sphkit_plugin:fake"
    assert "cubic_spline" in reg.names("kernel")
    monkeypatch.setenv("SPHKIT_DISABLE_PLUGINS", "fake_sphkit_plugin")
    assert "lucy_quartic" not in build_registry().names("kernel")


def test_a_broken_plugin_is_one_warning_and_the_rest_loads(tmp_path, monkeypatch):
    site = _fake_distribution(tmp_path, "raise ImportError('no module named fortran_core')\n", module="broken_plugin")
    monkeypatch.syspath_prepend(str(site))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        reg = build_registry()
    messages = [str(w.message) for w in caught if issubclass(w.category, PluginLoadWarning)]
    assert len(messages) == 1 and "broken_plugin" in messages[0] and "fortran_core" in messages[0]
    assert "tait" in reg.names("eos")


def test_the_core_imports_no_plugin_module():
    offenders = []
    for path in (ROOT / "sphkit").rglob("*.py"):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [f"{path.relative_to(ROOT)}: {n}" for n in names if n.split(".")[0] in ("sphkit_builtins", "plugins")]
    assert offenders == []
    code = "import sys, sphkit, sphkit.cli, sphkit.run.scheduler, sphkit.results.report; print(any(m.startswith('sphkit_builtins') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
