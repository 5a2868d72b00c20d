"""The Wendland C6 kernel (Wendland 1995), support 2h.

Written like sphkit's own Wendland kernels: in ``q = r/h`` on ``[0, 2]`` with
``t = 1 - q/2``, Wendland's ``psi_{1,3}`` in 1D and ``psi_{3,3}`` in 2D and 3D
(positive definite up to three dimensions).
"""

from __future__ import annotations

import math

from sphkit import Kernel, Registry, hookimpl
from sphkit.contract.components import ShapeFunction


def _c6_1d_w(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return t2 * t2 * t2 * t * (1.0 + q * (3.5 + q * (4.75 + 2.625 * q)))


def _c6_1d_dwdq(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return -0.375 * q * t2 * t2 * t2 * (12.0 + q * (36.0 + 35.0 * q))


def _c6_w(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    t4 = t2 * t2
    return t4 * t4 * (1.0 + q * (4.0 + q * (6.25 + 4.0 * q)))


def _c6_dwdq(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return -2.75 * q * t2 * t2 * t2 * t * (2.0 + q * (7.0 + 8.0 * q))


class WendlandC6(Kernel):
    """Wendland C6 function, support 2h.

    With :math:`t = 1 - q/2` and :math:`q < 2` (zero beyond):

    .. math::
        w_1(q) = t^7 \\left(1 + \\tfrac72 q + \\tfrac{19}{4} q^2 + \\tfrac{21}{8} q^3\\right),
        \\qquad
        w_{2,3}(q) = t^8 \\left(1 + 4q + \\tfrac{25}{4} q^2 + 4 q^3\\right)

    with :math:`\\sigma_1 = 55/64`, :math:`\\sigma_2 = 39/(14\\pi)`,
    :math:`\\sigma_3 = 1365/(512\\pi)` (Dehnen & Aly 2012, table 1, for the
    support radius :math:`H = 2h`: their constants divided by :math:`2^d`). The
    derivatives are

    .. math::
        w_1'(q) = -\\tfrac38 q\\, t^6 (12 + 36 q + 35 q^2),\\qquad
        w_{2,3}'(q) = -\\tfrac{11}{4} q\\, t^7 (2 + 7 q + 8 q^2).

    The 1D shape is Wendland's :math:`\\psi_{1,3}`, the 2D/3D one
    :math:`\\psi_{3,3}`; both are :math:`C^6` at the origin and at the support.
    Dehnen & Aly recommend high-order Wendland kernels for their stability
    against pairing at large neighbour numbers.
    """

    name = "wendland_c6"
    description = "Wendland C6 function, support 2h"
    reference = (
        "Wendland (1995), Adv. Comput. Math. 4, 389, doi:10.1007/BF02123482; "
        "Dehnen & Aly (2012), MNRAS 425, 1068, doi:10.1111/j.1365-2966.2012.21439.x"
    )

    @property
    def support(self) -> float:
        return 2.0

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        if dim == 1:
            return _c6_1d_w, _c6_1d_dwdq
        return _c6_w, _c6_dwdq

    def normalisation(self, dim: int) -> float:
        return {1: 55.0 / 64.0, 2: 39.0 / (14.0 * math.pi), 3: 1365.0 / (512.0 * math.pi)}[dim]


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(WendlandC6)
