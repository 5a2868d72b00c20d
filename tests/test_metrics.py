"""The elliptical drop's semi-axes metric: extents and the principal-axes ellipse fit,
errors against the exact value, the initial offset apart."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sphkit
from sphkit.contract.scene import SceneSetup, StateView


def _uniform_ellipse(a: float, b: float, angle: float, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    r = np.sqrt(rng.random(n))
    theta = 2 * np.pi * rng.random(n)
    x = np.column_stack((a * r * np.cos(theta), b * r * np.sin(theta)))
    c, s = math.cos(angle), math.sin(angle)
    return x @ np.array([[c, s], [-s, c]]) + np.array([0.3, -0.2])


def _metric():
    return sphkit.build_registry().create("metric", "semi_axes")


def _setup(x0: np.ndarray, a_exact: float = 1.0, b_exact: float = 1.0) -> SceneSetup:
    n = len(x0)
    return SceneSetup(
        dim=2, x=x0, v=np.zeros((n, 2)), rho=np.full(n, 1000.0), m=np.full(n, 1.0), spacing=0.1, rho0=1000.0,
        reference=lambda t: {"a_exact": a_exact, "b_exact": b_exact},
    )


def _view(x: np.ndarray) -> StateView:
    n = len(x)
    return StateView(0.0, x, np.zeros((n, 2)), np.full(n, 1000.0), np.full(n, 1.0), np.zeros(n))


@pytest.mark.parametrize("angle", [0.0, 0.4, -1.2])
def test_the_fit_finds_the_principal_axes_of_a_uniform_ellipse(angle):
    """a = 2 sqrt(lambda): within the sampling error of 200 000 points, at any orientation;
    moments along x and y alone would mix the axes of a rotated ellipse."""
    x = _uniform_ellipse(1.6, 0.625, angle, 200_000, seed=1)
    out = _metric().compute(_view(x), _setup(x, 1.6, 0.625), 0.0)
    # ``a`` is the principal axis nearer to x: the major one unless the ellipse is turned past 45 degrees
    near_x, other, axis = (1.6, 0.625, angle) if abs(angle) < math.pi / 4 else (0.625, 1.6, angle + math.pi / 2)
    assert out["a_fit"] == pytest.approx(near_x, rel=3e-3) and out["b_fit"] == pytest.approx(other, rel=3e-3)
    assert out["ab_error_fit"] == pytest.approx(0.0, abs=5e-3)
    assert math.remainder(out["fit_angle"] - axis, math.pi) == pytest.approx(0.0, abs=1e-2)
    xy_only = 2 * np.sqrt(np.var(x, axis=0))
    if abs(angle) > 0.3:
        assert abs(xy_only[0] / 1.6 - 1) > 0.05  # what the old x/y moments measured


def test_errors_are_against_the_exact_value_and_the_initial_offset_is_apart():
    x0 = _uniform_ellipse(1.0, 1.0, 0.0, 1308, seed=3)  # a random cloud: its extents are inside R = 1
    metric = _metric()
    setup = _setup(x0)
    initial = metric.summarise([], setup)
    a0, b0 = np.ptp(x0, axis=0) / 2
    assert initial["ab0_error_extent"] == pytest.approx(a0 * b0 - 1.0) and initial["ab0_error_extent"] < -0.005
    assert initial["a0"] == pytest.approx(a0) and initial["b0_fit"] > 0
    # the same cloud stretched to the exact ellipse a = 1.25, b = 0.8 (area kept)
    x = x0 * np.array([1.25, 0.8])
    out = metric.compute(_view(x), _setup(x0, 1.25, 0.8), 0.0)
    assert out["ab_error_extent"] == pytest.approx(1.25 * a0 * 0.8 * b0 - 1.0)  # not folded: the offset stays in
    assert out["a_error_extent"] == pytest.approx(a0 - 1.0) and out["b_error_extent"] == pytest.approx(b0 - 1.0)
    assert out["ab_error_fit"] == pytest.approx(out["ab_fit"] - 1.0)
    assert (1 + out["ab_error_extent"]) / (1 + initial["ab0_error_extent"]) - 1 == pytest.approx(0.0, abs=1e-12)


def test_without_a_reference_only_the_semi_axes():
    x = _uniform_ellipse(1.0, 0.5, 0.0, 500, seed=2)
    setup = _setup(x)
    setup.reference = None
    out = _metric().compute(_view(x), setup, 0.0)
    assert {"a", "b", "ab", "a_fit", "b_fit", "ab_fit", "fit_angle"} == set(out)
    assert set(_metric().summarise([], setup)) == {"a0", "b0", "a0_fit", "b0_fit"}
