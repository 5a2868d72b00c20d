"""Plugins written from the guide import nothing of sphkit outside its public modules."""

from __future__ import annotations

import ast
from pathlib import Path

import sphkit

ROOT = Path(__file__).resolve().parents[1]
#: Components written against the public contract only (the proof that a scheme can be added
#: from the guide): the whole example distribution, and the built-in transport-velocity scheme.
WRITTEN_FROM_THE_GUIDE = [*sorted((ROOT / "plugins" / "sphkit-extras" / "sphkit_extras").glob("*.py"))] + [
    p for p in [ROOT / "plugins" / "sphkit_builtins" / "transport.py"] if p.exists()
]


def sphkit_imports(path: Path) -> set[str]:
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "sphkit":
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name.split(".")[0] == "sphkit")
    return out


def public(module: str) -> bool:
    return module in sphkit.PUBLIC_MODULES or module.startswith("sphkit.testing.")


def test_the_example_plugins_use_the_public_api_only():
    assert WRITTEN_FROM_THE_GUIDE
    private = {p.relative_to(ROOT).as_posix(): sorted(m for m in sphkit_imports(p) if not public(m)) for p in WRITTEN_FROM_THE_GUIDE}
    assert not any(private.values()), private


def test_the_plugin_guide_imports_the_public_api_only(tmp_path):
    """What the guide shows a plugin author to import is what the author may import."""
    import doc_runner

    private = []
    for block in doc_runner.blocks(ROOT / "docs" / "plugin-guide.md"):
        if block.lang == "python" and not (block.not_run or "").startswith(("signature", "synopsis")):
            source = tmp_path / "block.py"
            source.write_text(block.code)
            private += [f"{block.where}: {m}" for m in sorted(sphkit_imports(source)) if not public(m)]
    assert private == []


def test_the_public_names_of_the_package_import():
    for name in sphkit.__all__:
        assert getattr(sphkit, name) is not None, name
    from sphkit import SchemeParts
    from sphkit.engine.assembly import SchemeParts as internal

    assert SchemeParts is internal


def test_the_check_sees_a_private_import(tmp_path):
    f = tmp_path / "x.py"
    f.write_text("from sphkit.engine.assembly import assemble\nfrom sphkit.contract.components import Formulation\n")
    assert {m for m in sphkit_imports(f) if not public(m)} == {"sphkit.engine.assembly"}


def test_every_public_module_imports():
    import importlib

    for name in sphkit.PUBLIC_MODULES:
        importlib.import_module(name)


def test_the_flat_paths_of_earlier_versions_are_the_modules_themselves():
    """A plugin written against ``sphkit.components`` (and the other flat paths) gets the
    contract's module itself: the same classes, and a setting changed through one path is
    changed for the other."""
    import importlib

    import sphkit

    flat = {"components": "contract", "context": "contract", "errors": "contract", "integrate": "contract",
            "jit": "contract", "scene": "contract", "pairloop": "numerics"}
    for name, layer in flat.items():
        old = importlib.import_module(f"sphkit.{name}")
        new = importlib.import_module(f"sphkit.{layer}.{name}")
        assert old is new, name
        assert f"sphkit.{layer}.{name}" in sphkit.PUBLIC_MODULES, name
    from sphkit.components import Formulation
    from sphkit.contract.components import Formulation as Same

    assert Formulation is Same
