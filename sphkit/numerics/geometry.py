"""Pair separations, with the minimum image in periodic directions.

Every pair loop of a scheme takes its separations from the function built here,
so a periodic box is handled in one place.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from sphkit.contract.jit import njit


def make_separation(dim: int, x_offset: int, periods: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Any:
    """Build ``separation(P, i, j) -> (rx, ry, rz, r)`` with ``r_ij = x_i - x_j``.

    Parameters
    ----------
    dim
        Number of space dimensions; unused components are returned as zero.
    x_offset
        Column of the first position component in the packed array ``P``.
    periods
        Box length per direction where the box is periodic, 0 elsewhere.
    """
    lx, ly, lz = (float(p) for p in periods)

    @njit(inline="always")
    def separation(P: np.ndarray, i: int, j: int) -> tuple[float, float, float, float]:
        rx = P[i, x_offset] - P[j, x_offset]
        if lx > 0.0:
            rx -= lx * math.floor(rx / lx + 0.5)
        ry = 0.0
        rz = 0.0
        if dim > 1:
            ry = P[i, x_offset + 1] - P[j, x_offset + 1]
            if ly > 0.0:
                ry -= ly * math.floor(ry / ly + 0.5)
        if dim > 2:
            rz = P[i, x_offset + 2] - P[j, x_offset + 2]
            if lz > 0.0:
                rz -= lz * math.floor(rz / lz + 0.5)
        return rx, ry, rz, math.sqrt(rx * rx + ry * ry + rz * rz)

    return separation
