"""The import direction of the whole package: layers import downwards only, and nothing imports in a cycle.

To place a new module, add it (or a pattern covering it) to the row of its layer in ``LAYERS``.
A module may import modules of its own layer or of any layer above it in the table; an import
under ``if TYPE_CHECKING:`` (annotations only) is exempt. A function-level import counts like
any other: deferring an import does not change which way it points.
"""

from __future__ import annotations

import ast
import fnmatch
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "sphkit"

#: Layers from the bottom up, each with the modules in it (``*`` matches any part of a name).
LAYERS: list[tuple[str, tuple[str, ...]]] = [
    # what plugins implement and every module leans on (sphkit/contract/), and the public
    # paths plugins import it by (sphkit.components is sphkit.contract.components)
    ("contracts", ("sphkit", "sphkit.contract", "sphkit.contract.*",
                   "sphkit.components", "sphkit.context", "sphkit.errors", "sphkit.integrate", "sphkit.jit", "sphkit.scene")),
    # compiled building blocks (sphkit/numerics/)
    ("numerics", ("sphkit.numerics", "sphkit.numerics.*", "sphkit.pairloop")),
    # a scheme becomes a time loop (sphkit/engine/)
    ("engine", ("sphkit.engine", "sphkit.engine.*")),
    # study files: schema, variants, sweeps, cases, checks
    ("study", ("sphkit.study", "sphkit.study.*")),
    # running studies: case directories, executors, the scheduler
    ("run", ("sphkit.run", "sphkit.run.*")),
    # reading what was run (sphkit/results/); the kit plugin authors test with; the scaffold
    ("results", ("sphkit.results", "sphkit.results.*", "sphkit.testing", "sphkit.testing.*", "sphkit.scaffold")),
    ("cli", ("sphkit.cli",)),
]

#: Imports that point upwards on purpose, with the reason.
EXCEPTIONS = {
    # `sphkit.run_study` and friends: the public façade imports the Python API on first use
    ("sphkit", "sphkit.results.api"),
    # `sphkit.SchemeParts`: the public name of the parts a plugin's tests assemble, imported on first use
    ("sphkit", "sphkit.engine.assembly"),
}


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer_of(module: str) -> int:
    for rank, (_, patterns) in enumerate(LAYERS):
        if any(fnmatch.fnmatchcase(module, pattern) for pattern in patterns):
            return rank
    raise AssertionError(f"{module} is in no layer: add it to LAYERS in {Path(__file__).name}")


def _type_checking_only(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    while node in parents:
        node = parents[node]
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return True
    return False


def sphkit_imports(path: Path) -> list[tuple[int, str]]:
    """``(line, module)`` of every import of a sphkit module in ``path``, at any depth."""
    tree = ast.parse(path.read_text(), filename=str(path))
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    here = module_name(path)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            # `from sphkit.study import checks` imports the submodule when there is one
            names = []
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                is_module = (ROOT / Path(*sub.split("."))).with_suffix(".py").exists() or (ROOT / Path(*sub.split("."))).is_dir()
                names.append(sub if is_module else base)
        else:
            continue
        if _type_checking_only(node, parents):
            continue
        out += [(node.lineno, name) for name in names if name == "sphkit" or name.startswith("sphkit.")]
    return out


def graph() -> dict[str, list[tuple[int, str]]]:
    return {module_name(path): sphkit_imports(path) for path in sorted(PACKAGE.rglob("*.py"))}


def test_every_module_has_a_layer():
    for module in graph():
        layer_of(module)


def test_imports_point_downwards_only():
    wrong = []
    for module, imports in graph().items():
        for line, target in imports:
            if (module, target) in EXCEPTIONS:
                continue
            if layer_of(target) > layer_of(module):
                wrong.append(
                    f"{module}:{line} imports {target} ({LAYERS[layer_of(module)][0]} -> {LAYERS[layer_of(target)][0]})"
                )
    assert wrong == []


def test_no_module_imports_itself_through_others():
    edges = {m: {t for _, t in imports if (m, t) not in EXCEPTIONS and t != m} for m, imports in graph().items()}
    # a submodule's import also runs its package's __init__
    for module in list(edges):
        for target in list(edges[module]):
            parent = target.rpartition(".")[0]
            while parent and parent != module and not module.startswith(parent + "."):
                edges[module].add(parent)
                parent = parent.rpartition(".")[0]
    cycles = []
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node)
    assert cycles == []


def test_the_layer_test_sees_a_wrong_import(tmp_path):
    """The checker itself: an upward import and a TYPE_CHECKING one, in a file it parses."""
    fake = PACKAGE / "study" / "_layer_probe.py"
    fake.write_text(
        "from typing import TYPE_CHECKING\nfrom sphkit.run import casedir\nif TYPE_CHECKING:\n    from sphkit.cli import main\n"
    )
    try:
        found = sphkit_imports(fake)
    finally:
        fake.unlink()
    assert found == [(2, "sphkit.run.casedir")]
    assert layer_of("sphkit.run.casedir") > layer_of("sphkit.study._layer_probe")
