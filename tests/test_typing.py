"""The contract plugins build on is typed, and mypy holds the components to it.

The modules of the contract (component bases, the compiled signatures as Protocols, the
contexts, the registry and errors), the numerics the compiled functions meet (pair terms,
pair loop, compiled kernel, integrators, time step, energy) and every component of the
built-ins and of sphkit-extras are checked by mypy (``[tool.mypy]`` in pyproject.toml, with
:data:`FLAGS`: every function annotated). The rest of the package is not yet
(docs/plugin-guide.md, "The public API").
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: What the suite asks of a checked module beyond pyproject.toml's settings: every function
#: annotated, so that mypy checks its body and holds a compiled function to its Protocol;
#: no ``# type: ignore`` that has nothing left to silence.
FLAGS = ("--disallow-untyped-defs", "--disallow-incomplete-defs", "--warn-unused-ignores")

CONTRACT = (
    "sphkit/contract/components.py",
    "sphkit/contract/context.py",
    "sphkit/contract/hookspecs.py",
    "sphkit/contract/registry.py",
    "sphkit/contract/errors.py",
    "sphkit/contract/jit.py",
)
#: The numerics the compiled functions meet, and the engine modules that call them.
NUMERICS = (
    "sphkit/numerics/terms.py",
    "sphkit/numerics/pairloop.py",
    "sphkit/numerics/kernel_eval.py",
    "sphkit/contract/cores.py",
    "sphkit/contract/integrate.py",
    "sphkit/numerics/timestep.py",
    "sphkit/engine/energy.py",
    "sphkit/engine/formloop.py",
    "sphkit/engine/stages.py",
    "sphkit/engine/stageorder.py",
    "sphkit/engine/assembly.py",
    "sphkit/study/axes.py",
    "sphkit/results/verdicts.py",
    "sphkit/results/figures.py",
)
COMPONENTS = tuple(
    p.relative_to(ROOT).as_posix()
    for folder in ("plugins/sphkit_builtins", "plugins/sphkit-extras/sphkit_extras")
    for p in sorted((ROOT / folder).glob("*.py"))
)
CHECKED = CONTRACT + NUMERICS + COMPONENTS


def mypy(*paths: str | Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary", *FLAGS, *map(str, paths)],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )


def test_the_contract_the_numerics_and_the_components_pass_mypy():
    assert len(COMPONENTS) > 20  # the built-ins and the extras were found
    out = mypy(*CHECKED)
    assert out.returncode == 0, out.stdout + out.stderr


def test_mypy_sees_a_wrong_signature(tmp_path):
    """The check can fail: a Physics whose pair body has the wrong signature is an error."""
    bad = tmp_path / "bad_formulation.py"
    bad.write_text(
        "from sphkit.contract.components import Physics\n\n"
        "def typed_pair(P: object, i: int) -> tuple[float, ...]:  # the contract wants (P, i, j, q)\n"
        "    return (0.0,)\n\n"
        "physics = Physics(pair=typed_pair)\n"
    )
    out = mypy(bad)
    assert out.returncode != 0 and "PairBody" in out.stdout, out.stdout


#: Components whose compiled function does not fit its Protocol, and the Protocol mypy names.
WRONG_SIGNATURES = {
    "ShapeFunction": '''
from sphkit.contract.components import Kernel, ShapeFunction


def w(q: float, h: float) -> float:  # two arguments: the contract wants w(q)
    return 1.0 - q


class Bad(Kernel):
    name = "bad"

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        return w, w
''',
    "VectorPairTerm": '''
import numpy as np

from sphkit.contract.components import PairViscosity, VectorPairTerm
from sphkit.contract.context import CompileContext


class Bad(PairViscosity):
    name = "bad"

    def compile_pair(self, ctx: CompileContext) -> VectorPairTerm:
        def accel(i: int, j: int, P: np.ndarray, rx: float, ry: float, rz: float, r: float, h: float) -> tuple[float, float, float]:
            return 0.0, 0.0, 0.0  # no kernel value or gradient: the contract wants 12 arguments

        return accel
''',
    "StressFunction": '''
import numpy as np

from sphkit.contract.components import StressFunction, StressViscosity
from sphkit.contract.context import CompileContext


class Bad(StressViscosity):
    name = "bad"

    def compile_stress(self, ctx: CompileContext) -> StressFunction:
        def stress(gradv: np.ndarray, rho: float) -> np.ndarray:  # returns tau: the contract fills it
            return gradv

        return stress
''',
}


@pytest.mark.parametrize("protocol", sorted(WRONG_SIGNATURES))
def test_mypy_sees_a_component_with_a_wrong_compiled_signature(tmp_path, protocol):
    """A kernel, a pair viscosity and a stress viscosity whose compiled functions break the
    contract are mypy errors naming the Protocol they break."""
    bad = tmp_path / f"bad_{protocol.lower()}.py"
    bad.write_text(WRONG_SIGNATURES[protocol])
    out = mypy(bad)
    assert out.returncode != 0 and protocol in out.stdout, out.stdout


def test_every_scaffold_passes_mypy(tmp_path):
    """`sphkit plugin new` writes typed code: every category's skeleton, its test
    included, passes mypy with the suite's flags."""
    from sphkit.scaffold import SKELETON_CATEGORIES, write_skeleton

    paths = []
    for category in SKELETON_CATEGORIES:
        write_skeleton(f"sphkit-typed-{category}", category, tmp_path / category)
        paths += sorted((tmp_path / category).rglob("*.py"))
    assert len(paths) >= 2 * len(SKELETON_CATEGORIES)
    out = mypy(*paths)
    assert out.returncode == 0, out.stdout + out.stderr
