"""The contract plugins build on is typed, and mypy holds the formulations to it.

The modules of the contract (component bases, the compiled signatures as Protocols, the
contexts, the registry and errors), the framework's formulation loop and the
formulations built on them are checked by mypy (``[tool.mypy]`` in pyproject.toml).
The rest of the package is not yet (docs/plugin-guide.md, "The public API").
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

CHECKED = (
    "sphkit/components.py",
    "sphkit/context.py",
    "sphkit/hookspecs.py",
    "sphkit/registry.py",
    "sphkit/errors.py",
    "sphkit/formloop.py",
    "plugins/sphkit_builtins/formulations.py",
    "plugins/sphkit_builtins/transport.py",
    "plugins/sphkit_builtins/riemann.py",
    "plugins/sphkit-extras/sphkit_extras/edac.py",
)


def test_the_contract_and_the_formulations_pass_mypy():
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary", *CHECKED],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_mypy_sees_a_wrong_signature(tmp_path):
    """The check can fail: a Physics whose pair body has the wrong signature is an error."""
    bad = tmp_path / "bad_formulation.py"
    bad.write_text(
        "from sphkit.components import Physics\n\n"
        "def pair(P, i):  # two arguments: the contract wants (P, i, j, q)\n"
        "    return (0.0,)\n\n"
        "def typed_pair(P: object, i: int) -> tuple[float, ...]:\n"
        "    return (0.0,)\n\n"
        "physics = Physics(pair=typed_pair)\n"
    )
    out = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary", str(bad)],
        cwd=ROOT, capture_output=True, text=True, timeout=600,
    )
    assert out.returncode != 0 and "PairBody" in out.stdout, out.stdout
