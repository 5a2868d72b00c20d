"""Equations of state: Tait (weakly compressible, stiff) and linear.

``functions(rho0)`` returns ``(pressure, sound_speed)``: plain scalar closures
over the parameter values, which numba compiles into a scheme's loops. The
reference density ``rho0`` comes from the scene, so it is stated once.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import ConfigDict, Field, model_validator

from sphkit import (
    ConfigError,
    EquationOfState,
    ParamsModel,
    Problem,
    Registry,
    hookimpl,
)
from sphkit.contract.components import DensityFunction, EosState


def _check_reference_density(eos: str, rho0: float) -> float:
    rho0 = float(rho0)
    if not (math.isfinite(rho0) and rho0 > 0.0):
        raise ConfigError(
            [
                Problem(
                    f"eos {eos!r} needs a positive reference density",
                    expected="a finite rho0 > 0 [kg/m^3], e.g. 1000 for water",
                    found=repr(rho0),
                )
            ]
        )
    return rho0


# -- Tait -------------------------------------------------------------------------


class TaitParams(ParamsModel):
    """Parameters of :class:`Tait`: ``gamma`` and exactly one of ``B`` or ``c0``."""

    model_config = ConfigDict(allow_inf_nan=False)

    gamma: float = Field(7.0, ge=1.0, description="polytropic exponent (7 for water)")
    B: float | None = Field(None, gt=0.0, description="stiffness B [Pa]; give B or c0")
    c0: float | None = Field(
        None, gt=0.0, description="sound speed at rho0 [m/s], sets B = rho0 c0^2 / gamma; give B or c0"
    )
    background_pressure: float = Field(0.0, description="constant pressure added everywhere [Pa]")

    @model_validator(mode="after")
    def _exactly_one_of_b_and_c0(self) -> TaitParams:
        if (self.B is None) == (self.c0 is None):
            found = "both" if self.B is not None else "neither"
            raise ValueError(
                f"give exactly one of 'B' (stiffness, Pa) or 'c0' (sound speed at rho0, m/s), "
                f"found {found}; e.g. B: 285.714e6 or c0: 1414.2 for the Mosqueira et al. drop"
            )
        return self


class Tait(EquationOfState):
    """Tait equation of state (Cole 1948; in SPH, Monaghan 1994).

    .. math::
        p(\\rho) = B \\left[\\left(\\frac{\\rho}{\\rho_0}\\right)^\\gamma - 1\\right] + p_b,
        \\qquad
        c^2(\\rho) = \\frac{\\mathrm{d}p}{\\mathrm{d}\\rho}
                  = \\frac{\\gamma B}{\\rho_0} \\left(\\frac{\\rho}{\\rho_0}\\right)^{\\gamma - 1},
        \\qquad c_0 = \\sqrt{\\gamma B / \\rho_0}

    Give the stiffness ``B`` or the reference sound speed ``c0`` (then
    :math:`B = \\rho_0 c_0^2 / \\gamma`). :math:`p_b` is ``background_pressure``.
    The pressure is evaluated as :math:`B\\,\\mathrm{expm1}(\\gamma\\,
    \\mathrm{log1p}((\\rho - \\rho_0)/\\rho_0))`, which keeps full relative
    precision for the small compressions of weakly compressible SPH.

    Reading of Mosqueira et al. (2002), eq. (3): the paper prints
    :math:`p/p_0 = (k + 1)(\\rho/\\rho_0)^\\gamma - k` with a dimensionless
    :math:`k`, but then gives :math:`k = 285.714\\ \\mathrm{MN/m^2}` and
    :math:`c = \\sqrt{\\gamma k / \\rho}`. Both are consistent with the Tait form
    above with :math:`B = k` = 285.714 MPa, :math:`\\gamma = 7`,
    :math:`\\rho_0 = 1000\\ \\mathrm{kg/m^3}` and zero gauge pressure at
    :math:`\\rho_0`, so :math:`c_0 = \\sqrt{7 \\cdot 285.714 \\times 10^6 / 1000}
    \\approx 1414.2` m/s; that is how sphkit reads it (``tait`` with
    ``B: 285.714e6``). The literal eq. (3) differs by the term
    :math:`p_0 (\\rho/\\rho_0)^\\gamma` (with :math:`p_0` = 1 atm,
    :math:`3.5 \\times 10^{-4} B`), which is dropped.

    References: Cole (1948), *Underwater Explosions*, Princeton University
    Press; Monaghan (1994), J. Comput. Phys. 110, 399,
    doi:10.1006/jcph.1994.1034; Mosqueira, Cueto-Felgueroso, Colominas,
    Navarrina & Casteleiro (2002), II Congreso Internacional de Métodos
    Numéricos en Ingeniería y Ciencias Aplicadas, Guanajuato, eq. (3).
    """

    name = "tait"
    description = "Tait equation p = B((rho/rho0)^gamma - 1) + p_b, given B or c0"
    reference = (
        "Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034; "
        "Mosqueira et al. (2002), eq. (3) read as Tait with B = k = 285.714 MPa"
    )
    Params = TaitParams
    params: TaitParams
    examples = ({"B": 285.714e6, "gamma": 7.0}, {"c0": 20.0, "background_pressure": 100.0})

    def stiffness(self, rho0: float) -> float:
        """``B`` [Pa]: as given, or ``rho0 c0^2 / gamma``."""
        rho0 = _check_reference_density(self.name, rho0)
        p = self.params
        if p.B is not None:
            return p.B
        assert p.c0 is not None  # the model validator guarantees one of the two
        return rho0 * p.c0 * p.c0 / p.gamma

    def reference_sound_speed(self, rho0: float) -> float:
        """``c0 = sqrt(gamma B / rho0)`` [m/s]: as given, or from ``B``."""
        p = self.params
        if p.c0 is not None:
            return p.c0
        return math.sqrt(p.gamma * self.stiffness(rho0) / _check_reference_density(self.name, rho0))

    def background_pressure(self, rho0: float) -> float:
        return self.params.background_pressure

    def _constants(self, rho0: float) -> tuple[float, float, float, float, float, float, float]:
        """``(rho0, B, gamma, p_b, 1/rho0, c0, (gamma - 1)/2)``, as both compiled forms use them."""
        rho0 = _check_reference_density(self.name, rho0)
        gamma = self.params.gamma
        return (
            rho0, self.stiffness(rho0), gamma, self.params.background_pressure, 1.0 / rho0,
            self.reference_sound_speed(rho0), 0.5 * (gamma - 1.0),
        )

    def functions(self, rho0: float) -> tuple[DensityFunction, DensityFunction]:
        rho0, stiffness, gamma, p_background, inv_rho0, c0, half_gamma_minus_one = self._constants(rho0)

        def pressure(rho: float) -> float:
            return stiffness * math.expm1(gamma * math.log1p((rho - rho0) * inv_rho0)) + p_background

        def sound_speed(rho: float) -> float:
            return c0 * math.exp(half_gamma_minus_one * math.log1p((rho - rho0) * inv_rho0))

        return pressure, sound_speed

    def state_function(self, rho0: float) -> EosState:
        """``(p, c)`` in one function. For an integer ``gamma`` (7 for water) without
        transcendental functions: ``x^gamma - 1 = u sum_k C(gamma, k) u^(k-1)`` with
        ``u = x - 1`` by Horner's rule, free of cancellation for small compressions as
        ``expm1(gamma log1p(u))`` is, and ``c = c0 sqrt(x^(gamma-1))``; otherwise with one
        logarithm for both. Equal to :meth:`functions` to round-off (the kit checks it);
        on the speed benchmark's drop the EOS pass takes 5 times less."""
        rho0, stiffness, gamma, p_background, inv_rho0, c0, half_gamma_minus_one = self._constants(rho0)
        if gamma == int(gamma) and 1 <= gamma <= 16:
            g = int(gamma)
            # C(g, k) for k = g, g-1, ..., 1: the Horner coefficients, highest power first
            binomial = tuple(float(math.comb(g, k)) for k in range(g, 0, -1))

            def integer_state(rho: float) -> tuple[float, float]:
                u = (rho - rho0) * inv_rho0
                poly = 0.0
                for b in binomial:
                    poly = poly * u + b
                x = 1.0 + u
                xg1 = 1.0
                for _ in range(g - 1):
                    xg1 *= x
                return stiffness * (u * poly) + p_background, c0 * math.sqrt(xg1)

            return integer_state

        def state(rho: float) -> tuple[float, float]:
            log_x = math.log1p((rho - rho0) * inv_rho0)
            return stiffness * math.expm1(gamma * log_x) + p_background, c0 * math.exp(half_gamma_minus_one * log_x)

        return state

    def internal_energy(self, rho0: float) -> DensityFunction:
        """``e(rho) = B/rho0 [x^(g-1)/(g-1) + 1/x - g/(g-1)] + p_b (1/rho0 - 1/rho)`` with
        ``x = rho/rho0``, ``g = gamma`` (``B/rho0 [ln x + 1/x - 1]`` for ``gamma = 1``),
        evaluated as ``expm1((g-1) log1p(u))/(g-1) - u/(1+u)`` with ``u = x - 1`` so that the
        small compressions of weakly compressible SPH keep their relative precision."""
        rho0 = _check_reference_density(self.name, rho0)
        b_over_rho0 = self.stiffness(rho0) / rho0
        gm1 = self.params.gamma - 1.0
        pb_over_rho0 = self.params.background_pressure / rho0
        inv_rho0 = 1.0 / rho0
        isothermal = gm1 == 0.0
        inv_gm1 = 0.0 if isothermal else 1.0 / gm1

        def energy(rho: float) -> float:
            u = (rho - rho0) * inv_rho0
            shrink = u / (1.0 + u)  # 1 - rho0/rho
            if isothermal:
                first = math.log1p(u)
            else:
                first = math.expm1(gm1 * math.log1p(u)) * inv_gm1
            return b_over_rho0 * (first - shrink) + pb_over_rho0 * shrink

        return energy

    def density(self, p: np.ndarray, rho0: float) -> np.ndarray:
        """The inverse: ``rho = rho0 (1 + (p - p_b)/B)^(1/gamma)``."""
        B = self.stiffness(rho0)
        return rho0 * np.power(1.0 + (np.asarray(p, dtype=float) - self.params.background_pressure) / B, 1.0 / self.params.gamma)


# -- linear -------------------------------------------------------------------------


class LinearParams(ParamsModel):
    """Parameters of :class:`Linear`."""

    model_config = ConfigDict(allow_inf_nan=False)

    c0: float = Field(gt=0.0, description="sound speed [m/s], the same at every density")
    background_pressure: float = Field(0.0, description="constant pressure added everywhere [Pa]")


class Linear(EquationOfState):
    """Linear (weakly compressible) equation of state with a constant sound speed.

    .. math::
        p(\\rho) = c_0^2 (\\rho - \\rho_0) + p_b, \\qquad c(\\rho) = c_0

    The Tait equation linearised about :math:`\\rho_0`; with :math:`p_b = 0`
    and the offset :math:`c_0^2 \\rho_0` it is the isothermal
    :math:`p = c_0^2 \\rho` of Morris, Fox & Zhu (1997), J. Comput. Phys. 136,
    214, doi:10.1006/jcph.1997.5776.
    """

    name = "linear"
    description = "linear EOS p = c0^2 (rho - rho0) + p_b, constant sound speed"
    reference = "Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, doi:10.1006/jcph.1997.5776"
    Params = LinearParams
    params: LinearParams
    examples = ({"c0": 20.0, "background_pressure": 100.0},)

    def reference_sound_speed(self, rho0: float) -> float:
        _check_reference_density(self.name, rho0)
        return self.params.c0

    def background_pressure(self, rho0: float) -> float:
        return self.params.background_pressure

    def functions(self, rho0: float) -> tuple[DensityFunction, DensityFunction]:
        rho0 = _check_reference_density(self.name, rho0)
        c0 = self.params.c0
        c0_squared = c0 * c0
        p_background = self.params.background_pressure

        def pressure(rho: float) -> float:
            return c0_squared * (rho - rho0) + p_background

        def sound_speed(rho: float) -> float:
            return c0

        return pressure, sound_speed

    def internal_energy(self, rho0: float) -> DensityFunction:
        """``e(rho) = c0^2 [ln x + 1/x - 1] + p_b (1/rho0 - 1/rho)`` with ``x = rho/rho0``."""
        rho0 = _check_reference_density(self.name, rho0)
        c0_squared = self.params.c0**2
        pb_over_rho0 = self.params.background_pressure / rho0
        inv_rho0 = 1.0 / rho0

        def energy(rho: float) -> float:
            u = (rho - rho0) * inv_rho0
            shrink = u / (1.0 + u)
            return c0_squared * (math.log1p(u) - shrink) + pb_over_rho0 * shrink

        return energy

    def density(self, p: np.ndarray, rho0: float) -> np.ndarray:
        """The inverse: ``rho = rho0 + (p - p_b)/c0^2``."""
        return rho0 + (np.asarray(p, dtype=float) - self.params.background_pressure) / self.params.c0**2


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(Tait)
    registry.add(Linear)
