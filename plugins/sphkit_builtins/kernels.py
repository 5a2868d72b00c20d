"""Smoothing kernels: cubic spline, quintic spline, Wendland C2 and C4, Gaussian.

Every kernel is ``W(r, h) = sigma_d / h**d * w(q)`` with ``q = r / h``; this
module supplies the dimensionless shape ``w(q)``, its derivative ``dw/dq``
(plain scalar functions that numba compiles), the support radius in units of
``h`` and ``sigma_d``. The shape functions are only called for ``q >= 0``.
"""

from __future__ import annotations

import math

from sphkit import Kernel, Registry, hookimpl
from sphkit.contract.components import ShapeFunction

# -- cubic spline (M4) ----------------------------------------------------------


def _cubic_w(q: float) -> float:
    if q < 1.0:
        return 1.0 - 1.5 * q * q + 0.75 * q * q * q
    if q < 2.0:
        t = 2.0 - q
        return 0.25 * t * t * t
    return 0.0


def _cubic_dwdq(q: float) -> float:
    if q < 1.0:
        return -3.0 * q + 2.25 * q * q
    if q < 2.0:
        t = 2.0 - q
        return -0.75 * t * t
    return 0.0


class CubicSpline(Kernel):
    """M4 cubic B-spline.

    .. math::
        w(q) = \\begin{cases} 1 - \\tfrac32 q^2 + \\tfrac34 q^3 & 0 \\le q < 1 \\\\
               \\tfrac14 (2 - q)^3 & 1 \\le q < 2 \\\\ 0 & q \\ge 2 \\end{cases}

    with :math:`\\sigma_1 = 2/3`, :math:`\\sigma_2 = 10/(7\\pi)`, :math:`\\sigma_3 = 1/\\pi`.
    """

    name = "cubic_spline"
    description = "M4 cubic B-spline, support 2h"
    reference = "Monaghan & Lattanzio (1985), A&A 149, 135; Monaghan (1992), ARA&A 30, 543, doi:10.1146/annurev.aa.30.090192.002551"

    @property
    def support(self) -> float:
        return 2.0

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        return _cubic_w, _cubic_dwdq

    def normalisation(self, dim: int) -> float:
        return {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi}[dim]


# -- quintic spline (M6) --------------------------------------------------------


def _quintic_w(q: float) -> float:
    if q >= 3.0:
        return 0.0
    t3 = 3.0 - q
    w = t3 * t3 * t3 * t3 * t3
    if q < 2.0:
        t2 = 2.0 - q
        w -= 6.0 * t2 * t2 * t2 * t2 * t2
        if q < 1.0:
            t1 = 1.0 - q
            w += 15.0 * t1 * t1 * t1 * t1 * t1
    return w


def _quintic_dwdq(q: float) -> float:
    if q >= 3.0:
        return 0.0
    t3 = 3.0 - q
    d = -5.0 * t3 * t3 * t3 * t3
    if q < 2.0:
        t2 = 2.0 - q
        d += 30.0 * t2 * t2 * t2 * t2
        if q < 1.0:
            t1 = 1.0 - q
            d -= 75.0 * t1 * t1 * t1 * t1
    return d


class QuinticSpline(Kernel):
    """M6 quintic B-spline (Schoenberg), as used in SPH by Morris (1996).

    .. math::
        w(q) = \\begin{cases}
            (3-q)^5 - 6(2-q)^5 + 15(1-q)^5 & 0 \\le q < 1 \\\\
            (3-q)^5 - 6(2-q)^5 & 1 \\le q < 2 \\\\
            (3-q)^5 & 2 \\le q < 3 \\\\
            0 & q \\ge 3 \\end{cases}

    with :math:`\\sigma_1 = 1/120`, :math:`\\sigma_2 = 7/(478\\pi)`,
    :math:`\\sigma_3 = 1/(120\\pi)`. The kernel is :math:`C^4`.
    """

    name = "quintic_spline"
    description = "M6 quintic B-spline, support 3h"
    reference = (
        "Schoenberg (1946), Q. Appl. Math. 4, 45, doi:10.1090/qam/15914; "
        "Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, doi:10.1006/jcph.1997.5776"
    )

    @property
    def support(self) -> float:
        return 3.0

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        return _quintic_w, _quintic_dwdq

    def normalisation(self, dim: int) -> float:
        return {1: 1.0 / 120.0, 2: 7.0 / (478.0 * math.pi), 3: 1.0 / (120.0 * math.pi)}[dim]


# -- Wendland functions -----------------------------------------------------------
# Written in q on [0, 2]; t = 1 - q/2. In 1D the functions psi_{1,k} are used,
# in 2D and 3D psi_{3,k} (positive definite up to three dimensions).


def _wendland_c2_1d_w(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return t * t * t * (1.5 * q + 1.0)


def _wendland_c2_1d_dwdq(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return -3.0 * q * t * t


def _wendland_c2_w(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return t2 * t2 * (2.0 * q + 1.0)


def _wendland_c2_dwdq(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    return -5.0 * q * t * t * t


def _wendland_c4_1d_w(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return t2 * t2 * t * (2.0 * q * q + 2.5 * q + 1.0)


def _wendland_c4_1d_dwdq(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return -3.5 * q * t2 * t2 * (2.0 * q + 1.0)


def _wendland_c4_w(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return t2 * t2 * t2 * ((35.0 / 12.0) * q * q + 3.0 * q + 1.0)


def _wendland_c4_dwdq(q: float) -> float:
    if q >= 2.0:
        return 0.0
    t = 1.0 - 0.5 * q
    t2 = t * t
    return -(14.0 / 3.0) * q * t2 * t2 * t * (2.5 * q + 1.0)


_WENDLAND_REFERENCE = (
    "Wendland (1995), Adv. Comput. Math. 4, 389, doi:10.1007/BF02123482; "
    "Dehnen & Aly (2012), MNRAS 425, 1068, doi:10.1111/j.1365-2966.2012.21439.x"
)


class WendlandC2(Kernel):
    """Wendland C2 function, support 2h.

    With :math:`t = 1 - q/2` and :math:`q < 2` (zero beyond):

    .. math::
        w_1(q) = t^3 \\left(1 + \\tfrac32 q\\right), \\qquad
        w_{2,3}(q) = t^4 \\left(1 + 2q\\right)

    with :math:`\\sigma_1 = 5/8`, :math:`\\sigma_2 = 7/(4\\pi)`,
    :math:`\\sigma_3 = 21/(16\\pi)`. The 1D shape is Wendland's
    :math:`\\psi_{1,1}`, the 2D/3D one :math:`\\psi_{3,1}`.
    """

    name = "wendland_c2"
    description = "Wendland C2 function, support 2h"
    reference = _WENDLAND_REFERENCE

    @property
    def support(self) -> float:
        return 2.0

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        if dim == 1:
            return _wendland_c2_1d_w, _wendland_c2_1d_dwdq
        return _wendland_c2_w, _wendland_c2_dwdq

    def normalisation(self, dim: int) -> float:
        return {1: 5.0 / 8.0, 2: 7.0 / (4.0 * math.pi), 3: 21.0 / (16.0 * math.pi)}[dim]


class WendlandC4(Kernel):
    """Wendland C4 function, support 2h.

    With :math:`t = 1 - q/2` and :math:`q < 2` (zero beyond):

    .. math::
        w_1(q) = t^5 \\left(1 + \\tfrac52 q + 2 q^2\\right), \\qquad
        w_{2,3}(q) = t^6 \\left(1 + 3q + \\tfrac{35}{12} q^2\\right)

    with :math:`\\sigma_1 = 3/4`, :math:`\\sigma_2 = 9/(4\\pi)`,
    :math:`\\sigma_3 = 495/(256\\pi)`. The 1D shape is Wendland's
    :math:`\\psi_{1,2}`, the 2D/3D one :math:`\\psi_{3,2}`.
    """

    name = "wendland_c4"
    description = "Wendland C4 function, support 2h"
    reference = _WENDLAND_REFERENCE

    @property
    def support(self) -> float:
        return 2.0

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        if dim == 1:
            return _wendland_c4_1d_w, _wendland_c4_1d_dwdq
        return _wendland_c4_w, _wendland_c4_dwdq

    def normalisation(self, dim: int) -> float:
        return {1: 3.0 / 4.0, 2: 9.0 / (4.0 * math.pi), 3: 495.0 / (256.0 * math.pi)}[dim]


# -- Gaussian ---------------------------------------------------------------------


def _gaussian_w(q: float) -> float:
    if q >= 3.0:
        return 0.0
    return math.exp(-q * q)


def _gaussian_dwdq(q: float) -> float:
    if q >= 3.0:
        return 0.0
    return -2.0 * q * math.exp(-q * q)


class Gaussian(Kernel):
    """Gaussian truncated at :math:`q = 3`.

    .. math::
        w(q) = \\begin{cases} e^{-q^2} & q < 3 \\\\ 0 & q \\ge 3 \\end{cases},
        \\qquad \\sigma_d = \\pi^{-d/2}

    normalised as the untruncated Gaussian, so the truncation loses mass:

    .. math::
        1 - \\int W \\,\\mathrm{d}V = \\begin{cases}
            \\operatorname{erfc}(3) \\approx 2.209 \\times 10^{-5} & d = 1 \\\\
            e^{-9} \\approx 1.234 \\times 10^{-4} & d = 2 \\\\
            \\operatorname{erfc}(3) + \\tfrac{6}{\\sqrt\\pi} e^{-9}
                \\approx 4.398 \\times 10^{-4} & d = 3 \\end{cases}

    and ``W`` jumps at the cut :math:`r = 3h` by :math:`e^{-9} \\sigma_d / h^d`
    (``w`` by :math:`e^{-9} \\approx 1.23 \\times 10^{-4}`). The pointwise
    gradient does not see that jump, so the second moment is
    :math:`\\int \\mathbf{x} \\otimes \\nabla W \\,\\mathrm{d}V = -(1 - \\epsilon_d) I`
    with :math:`\\epsilon_d` = the missing mass plus
    :math:`e^{-9} \\sigma_d |B_3|` (:math:`|B_3|` the volume of the ball of
    radius 3): :math:`\\epsilon_1 = \\operatorname{erfc}(3) + 6 e^{-9}/\\sqrt\\pi
    \\approx 4.40 \\times 10^{-4}`, :math:`\\epsilon_2 = 10 e^{-9} \\approx 1.23
    \\times 10^{-3}`, :math:`\\epsilon_3 = \\operatorname{erfc}(3) + 42
    e^{-9}/\\sqrt\\pi \\approx 2.95 \\times 10^{-3}`.
    """

    name = "gaussian"
    description = "Gaussian truncated at 3h, normalised as the untruncated one"
    reference = "Gingold & Monaghan (1977), MNRAS 181, 375, doi:10.1093/mnras/181.3.375"

    @property
    def support(self) -> float:
        return 3.0

    def shape_functions(self, dim: int) -> tuple[ShapeFunction, ShapeFunction]:
        return _gaussian_w, _gaussian_dwdq

    def normalisation(self, dim: int) -> float:
        return math.pi ** (-0.5 * dim)

    def truncation_mass(self, dim: int) -> float:
        tail = math.exp(-9.0)
        return {1: math.erfc(3.0), 2: tail, 3: math.erfc(3.0) + 6.0 / math.sqrt(math.pi) * tail}[dim]


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for kernel in (CubicSpline, QuinticSpline, WendlandC2, WendlandC4, Gaussian):
        registry.add(kernel)
