"""Moment and derivative errors of every registered kernel, as a Markdown table.

Run ``python benchmarks/kernel_moments.py [--panels N] [--points N]``.

The measurements are the ones the conformance kit and ``tests/test_kernels.py``
assert on (:mod:`sphkit.testing.kernels`, so the three cannot drift apart), at
finer resolution:

- ``|int W - 1|``: composite Gauss-Legendre in ``r`` with the surface factor,
  ``--panels`` panels of 8 nodes on ``[0, R]``, ``h = 1``;
- ``max |int x (x) grad W + I|``: the radial form ``(S_d/d) int r^d W'(r) dr``
  of the (isotropic) tensor, same quadrature, ``W'`` from
  ``CompiledKernel.gradients``;
- ``max rel. err dw/dq``: ``|dw/dq - central difference of w|`` (step 1e-5)
  over ``--points`` values of ``q`` in ``[1e-5, R - 2e-5]``, relative to
  ``max |dw/dq|``.

The Gaussian's first two columns are its truncation at ``3h``, not
quadrature error (see its docstring).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import sphkit
from sphkit.numerics.kernel_eval import CompiledKernel
from sphkit.testing import kernels as m


def rows(panels: int, points: int) -> list[tuple[str, int, float, float, float]]:
    out = []
    for entry in sphkit.build_registry().entries("kernel"):
        kernel = entry.component()
        for dim in kernel.dimensions:
            ck = CompiledKernel.build(kernel, dim)
            mass_error = abs(m.kernel_mass(ck, panels) - 1.0)
            moment_error = abs(m.second_moment(ck, panels) + 1.0)
            q = np.linspace(m.DWDQ_STEP, kernel.support - 2.0 * m.DWDQ_STEP, points)
            slope_error = float(np.max(m.dwdq_fd_error(kernel, dim, q)))
            out.append((entry.name, dim, mass_error, moment_error, slope_error))
    return out


def table(data: list[tuple[str, int, float, float, float]]) -> str:
    lines = [
        "| kernel | dim | \\|∫W dV − 1\\| | max \\|∫x⊗∇W dV + I\\| | max rel. err dw/dq (FD) |",
        "|---|---:|---:|---:|---:|",
    ]
    for name, dim, mass, moment, slope in data:
        lines.append(f"| {name} | {dim} | {mass:.2e} | {moment:.2e} | {slope:.2e} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--panels", type=int, default=2400, help="radial quadrature panels (8 nodes each)")
    parser.add_argument("--points", type=int, default=30001, help="q values for the dw/dq check")
    args = parser.parse_args(argv)
    print(table(rows(args.panels, args.points)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
