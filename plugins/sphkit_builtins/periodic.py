"""Periodic scenes: the Taylor–Green vortex, a viscous flow with an exact decay."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import Metric, Scene, seed_field
from sphkit.contract.scene import ReportHints, SceneSetup, StateView


class TaylorGreenParams(ParamsModel):
    n: int = Field(50, ge=8, le=4000, description="particles per side of the box")
    length: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="side L of the periodic box [m]")
    U: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="velocity amplitude [m/s]")
    Re: float = Field(100.0, gt=0.0, allow_inf_nan=False, description="Reynolds number U L / nu of the reference")
    rho0: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="density [kg/m^3]")
    perturbation: float = Field(
        0.0, ge=0.0, lt=0.5, allow_inf_nan=False, description="random displacement of the lattice, up to this fraction of dx"
    )
    seed: int = seed_field(0, description="random seed of the perturbation")


def taylor_green_velocity(x: np.ndarray, U: float, L: float) -> np.ndarray:
    """The vortex's velocity ``[n, 2]`` at positions ``x [n, 2]``, at ``t = 0``."""
    k = 2.0 * math.pi / L
    return np.column_stack(
        (-U * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]), U * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1]))
    )


class TaylorGreen(Scene):
    """The 2D Taylor–Green vortex in a periodic box ``[0, L]^2``.

    .. math::
        u = -U e^{-bt}\\cos(kx)\\sin(ky),\\quad v = U e^{-bt}\\sin(kx)\\cos(ky),\\quad
        p = -\\frac{\\rho_0 U^2}{4} e^{-2bt}\\big(\\cos 2kx + \\cos 2ky\\big),\\qquad
        k = \\frac{2\\pi}{L},\\ b = 2k^2\\nu = \\frac{8\\pi^2\\nu}{L^2},\\ \\nu = \\frac{UL}{Re}

    is an exact solution of the incompressible Navier–Stokes equations. The
    particles start on a square lattice (``n`` per side, at cell centres,
    optionally displaced at random by up to ``perturbation dx``) with this
    velocity and pressure; the scheme's EOS turns the pressure into densities.
    The scheme's viscosity must match ``Re``: ``nu = U L / Re``, e.g.
    ``morris_laminar`` or ``newtonian`` with ``mu = rho0 U L / Re``, or
    ``monaghan_artificial`` with ``pairs: all`` and ``nu`` (not the
    approaching-only switch: ``nu = alpha h c0 / 8`` does not hold for it).
    Weakly compressible SPH needs a background pressure here (the vortex's
    pressure is negative in places; without it the tensile instability clumps
    the particles): give the EOS a ``background_pressure`` (the scene's
    pressure is a gauge pressure, to which the EOS adds it), or use the
    ``transport_velocity`` formulation, which puts it on the advection only.
    """

    name = "taylor_green"
    description = "Taylor-Green vortex in a periodic box: exact viscous decay"
    reference = (
        "Taylor & Green (1937), Proc. R. Soc. A 158, 499, doi:10.1098/rspa.1937.0036; in SPH e.g. "
        "Adami, Hu & Adams (2013), J. Comput. Phys. 241, 292, doi:10.1016/j.jcp.2013.01.043"
    )
    Params = TaylorGreenParams
    params: TaylorGreenParams
    dimension = 2

    def estimate_particles(self) -> int:
        return self.params.n**2

    def build(self) -> SceneSetup:
        p = self.params
        L, U, n = p.length, p.U, p.n
        dx = L / n
        axis = (np.arange(n) + 0.5) * dx
        X, Y = np.meshgrid(axis, axis, indexing="ij")
        x = np.column_stack((X.ravel(), Y.ravel()))
        if p.perturbation > 0.0:
            rng = np.random.default_rng(p.seed)
            x = np.mod(x + rng.uniform(-p.perturbation, p.perturbation, size=x.shape) * dx, L)
        k = 2.0 * math.pi / L
        nu = U * L / p.Re
        rate = 2.0 * k * k * nu
        rho0 = p.rho0
        pressure = -0.25 * rho0 * U * U * (np.cos(2.0 * k * x[:, 0]) + np.cos(2.0 * k * x[:, 1]))

        def reference(t: float) -> dict[str, float]:
            return {"U": U, "length": L, "nu": nu, "decay_rate_exact": rate, "amplitude_exact": U * math.exp(-rate * t)}

        hints = ReportHints(
            primary_error="decay_rate_mode_error",
            error_series="l1_error",
            series=(
                ("amplitude of the exact mode against exp(-8 pi^2 nu t / L^2)", ("amplitude",), ("amplitude_exact",)),
                ("kinetic energy / initial", ("ke_ratio",), ()),
                ("L1 velocity error / current amplitude", ("l1_error",), ()),
                ("largest speed (one particle) against v_max(0) exp(-8 pi^2 nu t / L^2)", ("v_max",), ("v_max_exact",)),
                ("density range", ("rho_min", "rho_max"), ()),
            ),
        )
        return SceneSetup(
            dim=2,
            x=x,
            v=taylor_green_velocity(x, U, L),
            rho=np.full(len(x), rho0),
            m=np.full(len(x), rho0 * dx * dx),
            spacing=dx,
            rho0=rho0,
            periods=(L, L, 0.0),
            reference=reference,
            default_metrics=("taylor_green", "momentum", "density_range", "particle_noise"),
            hints=hints,
            summary=f"{n} x {n} particles, dx = {dx:g} m, Re = {p.Re:g}, nu = {nu:g} m^2/s"
            + (f", perturbed by up to {p.perturbation:g} dx" if p.perturbation else ""),
            p_init=pressure,
        )


class TaylorGreenMetricParams(ParamsModel):
    fit_start: float = Field(
        0.5,
        ge=0.0,
        allow_inf_nan=False,
        description="start of the decay-rate fit window, in units of L/U (after the initial transient)",
    )
    fit_end: float | None = Field(
        None, gt=0.0, allow_inf_nan=False, description="end of the fit window, in units of L/U; default: the end of the run"
    )


def fit_decay(t: np.ndarray, amplitude: np.ndarray, t0: float, t1: float) -> tuple[float, float, int]:
    """Least-squares fit ``ln a(t) = ln a_fit(0) - b t`` over ``t0 <= t <= t1``.

    Returns ``(b, a_fit(0), points)``; NaNs when fewer than three positive
    samples lie in the window.
    """
    t = np.asarray(t, float)
    a = np.asarray(amplitude, float)
    inside = (t >= t0 - 1e-12 * max(1.0, abs(t0))) & (t <= t1 + 1e-12 * max(1.0, abs(t1))) & (a > 0.0) & np.isfinite(a)
    k = int(inside.sum())
    if k < 3:
        return math.nan, math.nan, k
    slope, intercept = np.polyfit(t[inside], np.log(a[inside]), 1)
    return float(-slope), float(math.exp(intercept)), k


class TaylorGreenMetric(Metric):
    """Decay of the Taylor–Green vortex against the exact solution.

    Every output row holds, against the particles' own values at ``t = 0``
    (so that only the scheme's error counts):

    - ``amplitude``: the velocity projected on the exact mode at the particles'
      positions, ``A = sum m v.u(x) / sum m |u(x)|^2`` with
      ``u = (-cos kx sin ky, sin kx cos ky)``, over ``A(0)``;
      ``amplitude_exact = e^{-bt}``;
    - ``ke_ratio``: the kinetic energy ``E = sum m |v|^2`` over ``E(0)``
      (exactly ``e^{-2bt}``), which also counts noise outside the mode;
    - ``l1_error``: the mean over particles of ``|v_i - v_exact(x_i, t)|`` over
      the current amplitude ``U e^{-bt}``;
    - ``v_max``, ``v_max_exact = v_max(0) e^{-bt}``, ``v_max_error``: the
      largest speed, a single particle's, as a side column only.

    The summary fits the decay rate over a window after the initial transient
    (``fit_start`` to ``fit_end``, in units of ``L/U``): a Lagrangian lattice
    rearranges near the stagnation points in the first ``0.1-0.2 L/U`` and
    loses part of the amplitude there at any resolution, which a rate taken
    since ``t = 0`` would mix into the decay. Reported:

    - ``decay_rate_mode`` and ``decay_rate_mode_error``: from ``ln A``;
      ``decay_rate_ke`` and ``decay_rate_ke_error``: from ``ln E / 2``; the
      errors against ``b = 8 pi^2 nu / L^2``;
    - ``transient_loss_mode`` and ``transient_loss_ke``: the amplitude lost in
      the transient, ``1 - A_fit(0)`` (``1 - sqrt(E_fit(0))``), the fitted line
      extrapolated back to ``t = 0``;
    - ``l1_error_max`` (over the run) and ``l1_error_end``;
    - ``fit_points``: the output rows in the window (the rates are NaN below three).
    """

    name = "taylor_green"
    description = "Taylor-Green decay: decay rates fitted after the transient (mode projection, kinetic energy), transient loss, L1 error"
    reference = "Taylor & Green (1937), Proc. R. Soc. A 158, 499, doi:10.1098/rspa.1937.0036"
    Params = TaylorGreenMetricParams
    params: TaylorGreenMetricParams

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        assert setup.reference is not None  # the scenes of this metric have one
        ref = setup.reference(t)
        U, L, rate = ref["U"], ref["length"], ref["decay_rate_exact"]
        decay = math.exp(-rate * t)
        init = view.initial or view
        mode = taylor_green_velocity(view.x, 1.0, L)
        mode0 = taylor_green_velocity(init.x, 1.0, L)
        amp = _projection(view.m, view.v, mode)
        amp0 = _projection(init.m, init.v, mode0)
        speed = np.linalg.norm(view.v, axis=1)
        vmax, vmax0 = float(speed.max()), float(np.linalg.norm(init.v, axis=1).max())
        ke = float(np.sum(view.m * np.sum(view.v**2, axis=1)))
        ke0 = float(np.sum(init.m * np.sum(init.v**2, axis=1)))
        return {
            "amplitude": amp / amp0,
            "amplitude_exact": decay,
            "ke_ratio": ke / ke0,
            "l1_error": float(np.mean(np.linalg.norm(view.v - U * decay * mode, axis=1))) / (U * decay),
            "v_max": vmax / U,
            "v_max_exact": vmax0 / U * decay,
            "v_max_error": vmax / (vmax0 * decay) - 1.0,
        }

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        if not series:
            return {}
        assert setup.reference is not None  # the scenes of this metric have one
        ref = setup.reference(0.0)
        scale = ref["length"] / ref["U"]
        rate = ref["decay_rate_exact"]
        t = np.array([r["t"] for r in series], float)
        t0 = self.params.fit_start * scale
        t1 = self.params.fit_end * scale if self.params.fit_end is not None else float(t.max())
        b_mode, a_mode, k = fit_decay(t, np.array([r["amplitude"] for r in series], float), t0, t1)
        b2_ke, e_ke, _ = fit_decay(t, np.array([r["ke_ratio"] for r in series], float), t0, t1)
        l1 = np.array([r["l1_error"] for r in series], float)
        return {
            "decay_rate_mode": b_mode,
            "decay_rate_mode_error": b_mode / rate - 1.0,
            "decay_rate_ke": 0.5 * b2_ke,
            "decay_rate_ke_error": 0.5 * b2_ke / rate - 1.0,
            "transient_loss_mode": 1.0 - a_mode,
            "transient_loss_ke": 1.0 - math.sqrt(e_ke) if e_ke == e_ke else math.nan,
            "l1_error_max": float(np.nanmax(l1)),
            "l1_error_end": float(l1[-1]),
            "fit_points": k,
        }


def _projection(m: np.ndarray, v: np.ndarray, mode: np.ndarray) -> float:
    """The amplitude of ``v`` along ``mode`` in the mass-weighted inner product."""
    return float(np.sum(m * np.sum(v * mode, axis=1)) / np.sum(m * np.sum(mode * mode, axis=1)))


@hookimpl
def sphkit_register(registry: Registry) -> None:
    registry.add(TaylorGreen)
    registry.add(TaylorGreenMetric)
