"""Conformance checks of equations of state: monotone pressure, c^2 = dp/drho, the
background pressure, the inverse, compilation, and the internal energy."""

from __future__ import annotations

import math

import numpy as np

from sphkit.contract.components import EquationOfState
from sphkit.contract.errors import ConfigError
from sphkit.testing.conformance._framework import Context, overrides, require

_DENSITY_RATIOS = np.linspace(0.5, 2.0, 151)
_REFERENCE_DENSITIES = (1.0, 1000.0, 1.0e4)
_EOS_FD_STEP = 1e-5
_EOS_FD_TOL = 1e-6
_EPS = float(np.finfo(float).eps)


def eos_behaviour(ctx: Context, eos: EquationOfState, example: int | None) -> None:
    rec = ctx.rec
    rec.run("eos.monotone", lambda: _eos_monotone(eos), example=example)
    rec.run("eos.background_pressure", lambda: _eos_background(eos), example=example)
    rec.run("eos.sound_speed_is_dp_drho", lambda: _eos_sound_speed(eos), example=example)
    rec.run("eos.reference_sound_speed", lambda: _eos_reference_sound_speed(eos), example=example)
    rec.run("eos.compiles", lambda: _eos_compiles(eos), example=example)
    if overrides(type(eos), EquationOfState, "state_function"):
        rec.run("eos.state_function_matches", lambda: _eos_state_function(eos), example=example)
    rec.run("eos.rejects_invalid_reference_density", lambda: _eos_rejects(eos), example=example)
    if overrides(type(eos), EquationOfState, "density"):
        rec.run("eos.inverse", lambda: _eos_inverse(eos), example=example)
    rec.run("eos.internal_energy_zero_at_rho0", lambda: _energy_zero(eos), example=example)
    rec.run("eos.internal_energy_is_integral_of_p_over_rho2", lambda: _energy_quadrature(eos), example=example)
    rec.run("eos.internal_energy_derivative", lambda: _energy_derivative(eos), example=example)


def _eos_state_function(eos: EquationOfState) -> None:
    """``state_function``'s ``(p, c)`` equal ``functions``' pressure and sound speed."""
    from sphkit.numerics.kernel_eval import as_compiled

    for rho0 in _REFERENCE_DENSITIES:
        state = eos.state_function(rho0)
        require(state is not None, "state_function is overridden but returns None")
        state = as_compiled(state)
        pressure, sound_speed = (as_compiled(f) for f in eos.functions(rho0))
        for rho in _DENSITY_RATIOS * rho0:
            p, c = state(float(rho))
            p_ref, c_ref = pressure(float(rho)), sound_speed(float(rho))
            scale = rho0 * eos.reference_sound_speed(rho0) ** 2
            require(
                abs(p - p_ref) <= 1e-12 * scale and abs(c - c_ref) <= 1e-12 * abs(c_ref),
                f"state_function({rho:.6g}) = ({p:.15g}, {c:.15g}) but functions give ({p_ref:.15g}, {c_ref:.15g}) (rho0 = {rho0:g})",
            )


def _eos_monotone(eos: EquationOfState) -> None:
    for rho0 in _REFERENCE_DENSITIES:
        pressure, _ = eos.functions(rho0)
        p = np.array([pressure(float(x)) for x in _DENSITY_RATIOS * rho0])
        bad = np.flatnonzero(~(np.diff(p) > 0.0))
        require(
            bad.size == 0,
            f"pressure does not increase with density (rho0 = {rho0:g}): "
            f"p({_DENSITY_RATIOS[bad[0]] if bad.size else 0:.4g} rho0) >= p of the next density",
        )


def _eos_background(eos: EquationOfState) -> None:
    for rho0 in _REFERENCE_DENSITIES:
        pressure, _ = eos.functions(rho0)
        scale = rho0 * eos.reference_sound_speed(rho0) ** 2
        p0, pb = pressure(rho0), eos.background_pressure(rho0)
        require(
            abs(p0 - pb) <= 1e-12 * scale + 1e-12 * abs(pb),
            f"p(rho0) = {p0!r} but background_pressure(rho0) = {pb!r} (rho0 = {rho0:g})",
        )


def _eos_sound_speed(eos: EquationOfState) -> None:
    for rho0 in _REFERENCE_DENSITIES:
        pressure, sound_speed = eos.functions(rho0)
        for ratio in np.linspace(0.5, 2.0, 31):
            rho = float(ratio * rho0)
            step = _EOS_FD_STEP * rho
            p_plus, p_minus = pressure(rho + step), pressure(rho - step)
            dp = (p_plus - p_minus) / (2.0 * step)
            rounding = 4.0 * _EPS * max(abs(p_plus), abs(p_minus)) / (2.0 * step)
            c2 = sound_speed(rho) ** 2
            require(
                abs(c2 - dp) <= _EOS_FD_TOL * abs(dp) + rounding,
                f"c^2 = {c2!r} but dp/drho = {dp!r} at rho = {ratio:.3g} rho0 (rho0 = {rho0:g})",
            )


def _eos_reference_sound_speed(eos: EquationOfState) -> None:
    for rho0 in _REFERENCE_DENSITIES:
        c0 = eos.reference_sound_speed(rho0)
        require(isinstance(c0, int | float) and math.isfinite(c0) and c0 > 0, f"reference_sound_speed({rho0:g}) = {c0!r}")
        _, sound_speed = eos.functions(rho0)
        c = sound_speed(rho0)
        require(abs(c - c0) <= 1e-12 * c0, f"c(rho0) = {c!r} but reference_sound_speed(rho0) = {c0!r} (rho0 = {rho0:g})")


def _eos_compiles(eos: EquationOfState) -> None:
    from sphkit.numerics.kernel_eval import as_compiled

    rho0 = 1000.0
    pressure, sound_speed = eos.functions(rho0)
    cp, cc = as_compiled(pressure), as_compiled(sound_speed)
    for rho in (500.0, 990.0, 1000.0, 1010.0, 2000.0):
        for name, a, b in (("pressure", cp(rho), pressure(rho)), ("sound speed", cc(rho), sound_speed(rho))):
            require(
                abs(a - b) <= 1e-13 * abs(b) + 1e-9,
                f"compiled {name}({rho:g}) = {a!r}, Python {b!r}: use plain arithmetic and math functions",
            )


def _eos_inverse(eos: EquationOfState) -> None:
    for rho0 in _REFERENCE_DENSITIES:
        pressure, _ = eos.functions(rho0)
        rho = _DENSITY_RATIOS * rho0
        p = np.array([pressure(float(x)) for x in rho])
        back = np.asarray(eos.density(p, rho0), dtype=float)
        err = float(np.abs(back - rho).max() / rho0)
        require(err <= 1e-9, f"density(pressure(rho)) differs from rho by {err:.3g} rho0 (rho0 = {rho0:g})")


def _eos_rejects(eos: EquationOfState) -> None:
    for rho0 in (0.0, -1000.0, math.inf, math.nan):
        try:
            eos.functions(rho0)
        except ConfigError:
            continue
        raise AssertionError(
            f"functions(rho0={rho0!r}) did not raise sphkit.ConfigError; check rho0 is finite and > 0 "
            "(raise ConfigError([Problem(...)]) naming the EOS)"
        )


def _energy_scale(eos: EquationOfState, rho0: float) -> float:
    """A specific energy of the EOS: ``c0^2``, with the background pressure's ``p_b / rho0``."""
    return eos.reference_sound_speed(rho0) ** 2 + abs(eos.background_pressure(rho0)) / rho0


def _energy_zero(eos: EquationOfState) -> None:
    from sphkit.numerics.kernel_eval import as_compiled

    for rho0 in _REFERENCE_DENSITIES:
        e = eos.internal_energy(rho0)
        for name, value in (("e", e(rho0)), ("compiled e", as_compiled(e)(rho0))):
            require(
                abs(value) <= 1e-14 * _energy_scale(eos, rho0),
                f"{name}(rho0) = {value!r}; the internal energy is zero at the reference density (rho0 = {rho0:g})",
            )


def _energy_quadrature(eos: EquationOfState) -> None:
    """``e(rho) = int_{rho0}^{rho} p(s)/s^2 ds``, by 40-point Gauss-Legendre quadrature."""
    from sphkit.numerics.kernel_eval import as_compiled

    nodes, weights = np.polynomial.legendre.leggauss(40)
    for rho0 in _REFERENCE_DENSITIES:
        pressure, _ = eos.functions(rho0)
        e = eos.internal_energy(rho0)
        ec = as_compiled(e)
        for ratio in (0.5, 0.8, 0.99, 0.9999, 1.0001, 1.01, 1.3, 2.0):
            rho = ratio * rho0
            s = 0.5 * (rho - rho0) * nodes + 0.5 * (rho + rho0)
            integral = 0.5 * (rho - rho0) * sum(w * pressure(float(si)) / si**2 for w, si in zip(weights, s, strict=True))
            scale = abs(integral) + 1e-15 * _energy_scale(eos, rho0)
            for name, value in (("e", e(rho)), ("compiled e", ec(rho))):
                require(
                    abs(value - integral) <= 1e-9 * scale,
                    f"{name}({ratio:g} rho0) = {value!r}, but int p/rho^2 drho = {integral!r} (rho0 = {rho0:g})",
                )


def _energy_derivative(eos: EquationOfState) -> None:
    """``de/drho = p/rho^2`` by central differences."""
    for rho0 in _REFERENCE_DENSITIES:
        pressure, _ = eos.functions(rho0)
        e = eos.internal_energy(rho0)
        for ratio in np.linspace(0.5, 2.0, 31):
            rho = float(ratio * rho0)
            step = _EOS_FD_STEP * rho
            de = (e(rho + step) - e(rho - step)) / (2.0 * step)
            expected = pressure(rho) / rho**2
            # rounding of e, and a floor where p/rho^2 passes through zero
            floor = 4.0 * _EPS * _energy_scale(eos, rho0) / (2.0 * step) + _EOS_FD_TOL * _energy_scale(eos, rho0) / rho0
            require(
                abs(de - expected) <= _EOS_FD_TOL * abs(expected) + floor,
                f"de/drho = {de!r} but p/rho^2 = {expected!r} at rho = {ratio:.3g} rho0 (rho0 = {rho0:g})",
            )
