"""The viscosity a pair term delivers, measured on a shear wave; and the alpha <-> nu
mapping offered only where it holds.

On a periodic lattice a shear wave ``v = V e sin(k . x)`` (``e`` normal to ``k``) has the
viscous acceleration ``nu lap v = -nu |k|^2 v``; its divergence is zero, so a term that
represents ``nu (lap v + 2 grad div v)`` must give the same. Two waves: along the lattice
axes (``k = (0, 2 pi)``) and along its diagonal (``k = (2 pi, 2 pi)``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphkit.engine.assembly import SchemeParts
from sphkit.contract.errors import ConfigError
from sphkit.contract.registry import build_registry
from sphkit.study import load_study_text
from sphkit.testing.conformance import check
from sphkit.testing.probe import RateProbe
from sphkit_builtins.viscosity import MorrisLaminar, artificial_viscosity_nu

REG = build_registry()
N = 40  # particles per side of the unit box
C0 = 10.0


def _measured_nu(
    viscosity: str, params: dict, h_factor: float = 1.3, kernel: str = "cubic_spline", diagonal: bool = False
) -> float:
    """``-<a.e sin(k.x)> / (|k|^2 <v.e sin(k.x)>)``: the kinematic viscosity the term gives a shear wave."""
    dx = 1.0 / N
    axis = (np.arange(N) + 0.5) * dx
    X, Y = np.meshgrid(axis, axis, indexing="ij")
    x = np.column_stack((X.ravel(), Y.ravel()))
    k = 2.0 * math.pi * (np.array([1.0, 1.0]) if diagonal else np.array([0.0, 1.0]))
    e = np.array([1.0, -1.0]) / math.sqrt(2.0) if diagonal else np.array([1.0, 0.0])
    s = np.sin(x @ k)
    v = 0.1 * s[:, None] * e

    def accel(name: str, p: dict) -> np.ndarray:
        parts = SchemeParts(
            REG.create("kernel", kernel),
            REG.create("eos", "linear", {"c0": C0}),
            REG.create("formulation", "symmetric"),
            REG.create("viscosity", name, p),
        )
        rho = np.ones(len(x))
        pr = RateProbe(parts, x, v, rho, rho * dx * dx, h_factor * dx, rho0=1.0, periods=(1.0, 1.0, 0.0))
        return pr.rate("v").reshape(len(x), 2)

    a = accel(viscosity, params) - accel("none", {})
    return float(-np.sum((a @ e) * s) / ((k @ k) * np.sum((v @ e) * s)))


def test_monaghan_on_all_pairs_is_the_viscosity_alpha_h_c0_over_8():
    """Over the two orientations the all-pairs term is ``nu = alpha h c0 / 8``; on a square
    lattice it is anisotropic: 14 % low for a shear along the axes, 14 % high along the
    diagonal (the lattice's fourth moment is not isotropic; it does not converge away with
    the resolution at a fixed h / dx)."""
    alpha, h = 0.4, 1.3 / N
    nu = artificial_viscosity_nu(alpha, h, C0, 2)
    assert nu == pytest.approx(alpha * h * C0 / 8.0)
    along, diagonal = (_measured_nu("monaghan_artificial", {"alpha": alpha, "pairs": "all"}, diagonal=d) for d in (False, True))
    assert 0.5 * (along + diagonal) == pytest.approx(nu, rel=0.01)
    assert along == pytest.approx(0.86 * nu, rel=0.02) and diagonal == pytest.approx(1.14 * nu, rel=0.02)


def test_monaghan_given_nu_delivers_it_at_any_resolution():
    for h_factor, kernel in ((1.3, "cubic_spline"), (1.0, "quintic_spline")):
        both = [_measured_nu("monaghan_artificial", {"pairs": "all", "nu": 0.01}, h_factor, kernel, d) for d in (False, True)]
        assert 0.5 * sum(both) == pytest.approx(0.01, rel=0.01), (kernel, both)


def test_approaching_pairs_only_deliver_about_half_the_mapped_viscosity():
    """Why the mapping is refused there: the switch drops the receding half of the pairs."""
    alpha, h = 0.4, 1.3 / N
    for diagonal in (False, True):
        measured = _measured_nu("monaghan_artificial", {"alpha": alpha}, diagonal=diagonal)
        assert 0.3 < measured / artificial_viscosity_nu(alpha, h, C0, 2) < 0.7


def test_morris_laminar_delivers_mu_over_rho_in_every_direction():
    """The Morris term is isotropic on the lattice (its weight has only the kernel's second moment)."""
    for diagonal in (False, True):
        assert _measured_nu("morris_laminar", {"mu": 0.01}, diagonal=diagonal) == pytest.approx(0.01, rel=0.01)
    assert REG.create("viscosity", "morris_laminar", {"mu": 0.01}).kinematic_viscosity(1.0) == 0.01


def test_nu_is_refused_with_approaching_pairs_naming_the_key(registry):
    text = """
study: refused
scene: {name: taylor_green, n: 16}
scheme:
  kernel: cubic_spline
  eos: {name: linear, c0: 10.0, background_pressure: 1.0}
  formulation: symmetric
  viscosity: {name: monaghan_artificial, nu: 0.01}
  integrator: predictor_corrector
run: {t_end: 0.01}
"""
    with pytest.raises(ConfigError) as err:
        list(load_study_text(text, registry).cases())
    message = str(err.value)
    assert "viscosity" in message and "pairs: all" in message
    both = text.replace("{name: monaghan_artificial, nu: 0.01}", "{name: monaghan_artificial, pairs: all, nu: 0.01, alpha: 0.1}")
    with pytest.raises(ConfigError, match="not both"):
        list(load_study_text(both, registry).cases())
    assert REG.create("viscosity", "monaghan_artificial", {"pairs": "all", "nu": 0.02}).kinematic_viscosity(1.0) == 0.02
    assert REG.create("viscosity", "monaghan_artificial").kinematic_viscosity(1.0) is None


def test_morris_is_not_rotation_invariant_and_says_so():
    """The laminar term acts along v_ij, so a rigid rotation is damped: it must not claim otherwise."""
    report = check(MorrisLaminar, dims=(2,), max_examples=5)
    assert "viscosity.zero_for_rotation" not in report.names()
    assert "viscosity.zero_for_translation" in report.names()
