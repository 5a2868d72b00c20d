"""Conformance of every registered equation of state, and the Tait specifics.

The properties run on the Python closures ``functions(rho0)`` returns (a new
parameter set would otherwise mean a new numba compilation per example);
``test_functions_compile`` checks once per EOS that numba compiles them to the
same numbers.

Tolerances: ``p(rho0)`` equals the background pressure to ``1e-12`` of the
pressure scale ``rho0 c0^2``; ``c^2`` equals a central difference of ``p``
(step ``1e-5 rho``) to relative ``1e-6`` plus the difference's rounding error
``4 eps |p| / (2 step)`` (it matters when a large background pressure meets a
small ``c0``); ``c(rho0)`` equals
``reference_sound_speed`` to relative ``1e-12``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import ValidationError

import sphkit
from sphkit import ConfigError, EquationOfState
from sphkit.contract.jit import njit
from sphkit_builtins.eos import Linear, Tait

#: Densities relative to rho0 over which the EOS properties are checked.
DENSITY_RATIOS = np.linspace(0.5, 2.0, 151)
FD_STEP = 1e-5
FD_TOL = 1e-6
EPS = float(np.finfo(float).eps)

gammas = st.floats(1.0, 10.0)
stiffnesses = st.floats(1e3, 1e10)
sound_speeds = st.floats(1.0, 3000.0)
background_pressures = st.one_of(st.just(0.0), st.floats(-1e5, 1e5))
reference_densities = st.floats(1.0, 1e4)

#: Parameter strategies for the registered EOS. An EOS not listed here is
#: tested with its default parameters.
PARAMETERS: dict[str, st.SearchStrategy[dict[str, float]]] = {
    "tait": st.one_of(
        st.fixed_dictionaries({"gamma": gammas, "B": stiffnesses, "background_pressure": background_pressures}),
        st.fixed_dictionaries({"gamma": gammas, "c0": sound_speeds, "background_pressure": background_pressures}),
    ),
    "linear": st.fixed_dictionaries({"c0": sound_speeds, "background_pressure": background_pressures}),
}
#: One fixed parameter set per EOS, for the compilation test.
EXAMPLES: dict[str, dict[str, float]] = {
    "tait": {"B": 285.714e6, "gamma": 7.0},
    "linear": {"c0": 20.0, "background_pressure": 100.0},
}


def _eos_classes() -> list[object]:
    return [pytest.param(e.component, id=e.name) for e in sphkit.build_registry().entries("eos")]


def _instance(cls: type[EquationOfState], params: dict[str, float] | None) -> EquationOfState:
    try:
        return cls(**(params or {}))
    except ValidationError as exc:
        pytest.fail(f"eos {cls.name!r} has required parameters: add it to PARAMETERS and EXAMPLES ({exc})")


def _strategy(cls: type[EquationOfState]) -> st.SearchStrategy[EquationOfState]:
    if cls.name in PARAMETERS:
        return PARAMETERS[cls.name].map(lambda p: _instance(cls, p))
    return st.just(None).map(lambda _: _instance(cls, None))


eos_classes = pytest.mark.parametrize("cls", _eos_classes())


def test_builtin_eos_are_registered() -> None:
    assert {"tait", "linear"} <= set(sphkit.build_registry().names("eos"))


# -- every EOS ----------------------------------------------------------------------


@eos_classes
@given(data=st.data(), rho0=reference_densities)
def test_pressure_increases_with_density(cls: type[EquationOfState], data: st.DataObject, rho0: float) -> None:
    pressure, _ = data.draw(_strategy(cls)).functions(rho0)
    p = np.array([pressure(float(x)) for x in DENSITY_RATIOS * rho0])
    assert np.all(np.diff(p) > 0.0)


@eos_classes
@given(data=st.data(), rho0=reference_densities)
def test_pressure_at_reference_density_is_background(
    cls: type[EquationOfState], data: st.DataObject, rho0: float
) -> None:
    eos = data.draw(_strategy(cls))
    pressure, _ = eos.functions(rho0)
    scale = rho0 * eos.reference_sound_speed(rho0) ** 2
    assert pressure(rho0) == pytest.approx(eos.background_pressure(rho0), abs=1e-12 * scale)


@eos_classes
@given(data=st.data(), rho0=reference_densities, ratio=st.floats(0.5, 2.0))
def test_sound_speed_squared_is_dp_drho(
    cls: type[EquationOfState], data: st.DataObject, rho0: float, ratio: float
) -> None:
    pressure, sound_speed = data.draw(_strategy(cls)).functions(rho0)
    rho = ratio * rho0
    step = FD_STEP * rho
    p_plus, p_minus = pressure(rho + step), pressure(rho - step)
    dp_drho = (p_plus - p_minus) / (2.0 * step)
    # the difference of two pressures of size |p| carries a rounding error ~ eps |p|
    rounding = 4.0 * EPS * max(abs(p_plus), abs(p_minus)) / (2.0 * step)
    assert sound_speed(rho) ** 2 == pytest.approx(dp_drho, rel=FD_TOL, abs=rounding)


@eos_classes
@given(data=st.data(), rho0=reference_densities)
def test_sound_speed_at_reference_density(cls: type[EquationOfState], data: st.DataObject, rho0: float) -> None:
    eos = data.draw(_strategy(cls))
    _, sound_speed = eos.functions(rho0)
    assert sound_speed(rho0) == pytest.approx(eos.reference_sound_speed(rho0), rel=1e-12)


@eos_classes
def test_functions_compile(cls: type[EquationOfState]) -> None:
    eos = _instance(cls, EXAMPLES.get(cls.name))
    rho0 = 1000.0
    pressure, sound_speed = eos.functions(rho0)
    compiled_pressure, compiled_sound_speed = njit(pressure), njit(sound_speed)
    for rho in (500.0, 990.0, 1000.0, 1010.0, 2000.0):
        assert compiled_pressure(rho) == pytest.approx(pressure(rho), rel=1e-13, abs=1e-9)
        assert compiled_sound_speed(rho) == pytest.approx(sound_speed(rho), rel=1e-13)


@eos_classes
@pytest.mark.parametrize("rho0", [0.0, -1000.0, math.inf, math.nan])
def test_reference_density_must_be_positive(cls: type[EquationOfState], rho0: float) -> None:
    eos = _instance(cls, EXAMPLES.get(cls.name))
    with pytest.raises(ConfigError, match="reference density"):
        eos.functions(rho0)


# -- Tait ---------------------------------------------------------------------------


def _tait(**params: float) -> Tait:
    return Tait(**params)


def test_tait_is_registered_as_tait() -> None:
    assert sphkit.build_registry().get("eos", "tait") is Tait


@given(gamma=gammas, c0=sound_speeds, rho0=reference_densities)
def test_tait_stiffness_and_sound_speed_agree(gamma: float, c0: float, rho0: float) -> None:
    from_c0 = _tait(gamma=gamma, c0=c0)
    stiffness = from_c0.stiffness(rho0)
    assert c0 == pytest.approx(math.sqrt(gamma * stiffness / rho0), rel=1e-13)
    from_b = _tait(gamma=gamma, B=stiffness)
    assert from_b.reference_sound_speed(rho0) == pytest.approx(c0, rel=1e-13)
    p_b, c_b = from_b.functions(rho0)
    p_c, c_c = from_c0.functions(rho0)
    for rho in (0.7 * rho0, rho0, 1.3 * rho0):
        assert p_b(rho) == pytest.approx(p_c(rho), rel=1e-12, abs=1e-12 * stiffness)
        assert c_b(rho) == pytest.approx(c_c(rho), rel=1e-12)


@given(gamma=gammas, B=stiffnesses, rho0=reference_densities, ratio=st.floats(0.5, 2.0))
def test_tait_matches_its_formula(gamma: float, B: float, rho0: float, ratio: float) -> None:
    pressure, sound_speed = _tait(gamma=gamma, B=B, background_pressure=10.0).functions(rho0)
    rho = ratio * rho0
    assert pressure(rho) == pytest.approx(B * (ratio**gamma - 1.0) + 10.0, rel=1e-10, abs=1e-10 * B)
    assert sound_speed(rho) ** 2 == pytest.approx(gamma * B / rho0 * ratio ** (gamma - 1.0), rel=1e-12)


@pytest.mark.parametrize(
    "params",
    [
        {},
        {"B": 1e6, "c0": 10.0},
        {"gamma": 7.0},
        {"B": 0.0},
        {"c0": -1.0},
        {"B": math.inf},
        {"c0": math.nan},
        {"B": 1e6, "gamma": 0.9},
        {"B": 1e6, "background_pressure": math.inf},
        {"B": 1e6, "rho0": 1000.0},
    ],
    ids=["neither", "both", "gamma-only", "B-zero", "c0-negative", "B-inf", "c0-nan", "gamma-below-1",
         "background-inf", "unknown-key"],
)
def test_tait_rejects_invalid_parameters(params: dict[str, float]) -> None:
    with pytest.raises(ValidationError):
        _tait(**params)


def test_tait_paper_values() -> None:
    """Mosqueira et al. (2002): gamma = 7, k = B = 285.714 MPa, rho0 = 1000 kg/m^3."""
    eos = _tait(gamma=7.0, B=285.714e6)
    assert eos.reference_sound_speed(1000.0) == pytest.approx(1414.2, abs=0.05)
    assert eos.background_pressure(1000.0) == 0.0
    assert _tait(c0=1414.2).stiffness(1000.0) == pytest.approx(285.714e6, rel=1e-4)


# -- linear -------------------------------------------------------------------------


@given(c0=sound_speeds, rho0=reference_densities, ratio=st.floats(0.5, 2.0))
def test_linear_has_constant_sound_speed(c0: float, rho0: float, ratio: float) -> None:
    eos = Linear(c0=c0)
    pressure, sound_speed = eos.functions(rho0)
    assert sound_speed(ratio * rho0) == c0
    assert pressure(ratio * rho0) == pytest.approx(c0 * c0 * (ratio - 1.0) * rho0, rel=1e-12, abs=1e-9 * c0 * c0 * rho0)
