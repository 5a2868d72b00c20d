"""Viscous channel flows with exact series solutions: the start-up of plane Poiseuille
flow (driven by a body force) and of plane Couette flow (driven by a sliding wall)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from pydantic import Field

from sphkit import ConfigError, ParamsModel, Problem, Registry, hookimpl
from sphkit.contract.components import Metric, Scene
from sphkit.contract.scene import ReportHints, SceneSetup, StateView, Walls
from sphkit_builtins.tanks import lattice_block

MORRIS_1997 = "Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, doi:10.1006/jcph.1997.5776"

#: The series keep every mode whose decay factor ``exp(-n^2 pi^2 nu t / L^2)`` is at least
#: this; the modes left out then add up to less than 1e-15 of the velocity scale.
SERIES_CUTOFF = 1e-14
#: The most modes a series may need (``t`` down to ``3e-12 L^2/nu``); earlier times raise.
MAX_MODES = 1_000_000
#: Modes summed at a time: the work array is ``[len(y), _BLOCK]``.
_BLOCK = 1024


# -- the exact solutions ---------------------------------------------------------------------


def poiseuille_velocity(
    y: np.ndarray | float, t: float, force: float, nu: float, width: float, terms: int | None = None
) -> np.ndarray:
    """Start-up of plane Poiseuille flow: the velocity along ``x`` at heights ``y``.

    Fluid at rest between walls at rest at ``y = 0`` and ``y = L``, driven from
    ``t = 0`` by a body force (acceleration) ``F`` along ``x``:

    .. math::
        u(y, t) = \\frac{F}{2\\nu} y (L - y)
        - \\sum_{n\\ \\mathrm{odd}} \\frac{4 F L^2}{\\nu \\pi^3 n^3}
          \\sin\\frac{n\\pi y}{L}\\, e^{-n^2\\pi^2\\nu t/L^2},

    the solution of ``u_t = nu u_yy + F`` with ``u = 0`` on both walls and at
    ``t = 0``; the steady peak is ``u_max = F L^2 / (8 nu)`` at ``y = L/2``.

    Parameters
    ----------
    y
        Heights ``[n]`` (any shape) [m].
    t
        Time since the start [s]; ``t <= 0`` gives the fluid at rest, exactly zero.
    force
        Body force per unit mass ``F`` [m/s^2].
    nu
        Kinematic viscosity [m^2/s].
    width
        Distance ``L`` between the walls [m].
    terms
        The highest mode ``n`` kept (the odd ones up to it); default: every mode with
        ``exp(-n^2 pi^2 nu t / L^2) >= 1e-14`` (:data:`SERIES_CUTOFF`), a truncation
        error below ``1e-15 u_max``.

    Returns
    -------
    numpy.ndarray
        ``u`` with the shape of ``y`` [m/s].

    References
    ----------
    Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, doi:10.1006/jcph.1997.5776 (Poiseuille flow).
    """
    eta, shape = _heights(y, width)
    if t <= 0.0:
        return np.zeros(shape)
    tau = nu * t / width**2
    n = np.arange(1, _modes(tau, terms) + 1, 2, dtype=float)
    amplitudes = 4.0 * force * width**2 / (nu * math.pi**3 * n**3)
    steady = 0.5 * force / nu * width**2 * eta * (1.0 - eta)
    return (steady - _sine_series(eta, tau, n, amplitudes)).reshape(shape)


def couette_velocity(
    y: np.ndarray | float, t: float, wall_speed: float, nu: float, width: float, terms: int | None = None
) -> np.ndarray:
    """Start-up of plane Couette flow: the velocity along ``x`` at heights ``y``.

    Fluid at rest between a wall at rest at ``y = 0`` and one at ``y = L`` that
    slides along ``x`` at ``U`` from ``t = 0``:

    .. math::
        u(y, t) = U \\frac{y}{L}
        - \\frac{2U}{\\pi} \\sum_{n \\ge 1} \\frac{(-1)^{n+1}}{n}
          \\sin\\frac{n\\pi y}{L}\\, e^{-n^2\\pi^2\\nu t/L^2},

    the solution of ``u_t = nu u_yy`` with ``u(0) = 0``, ``u(L) = U`` and ``u = 0``
    at ``t = 0``.

    Parameters
    ----------
    y
        Heights ``[n]`` (any shape) [m].
    t
        Time since the wall started [s]; ``t <= 0`` gives the fluid at rest, exactly
        zero (at ``y = L`` too: the wall's speed jumps to ``U`` at ``t = 0+``).
    wall_speed
        Speed ``U`` of the wall at ``y = L`` [m/s].
    nu
        Kinematic viscosity [m^2/s].
    width
        Distance ``L`` between the walls [m].
    terms
        The highest mode ``n`` kept; default: every mode with
        ``exp(-n^2 pi^2 nu t / L^2) >= 1e-14`` (:data:`SERIES_CUTOFF`), a truncation
        error below ``1e-15 U``.

    Returns
    -------
    numpy.ndarray
        ``u`` with the shape of ``y`` [m/s].

    References
    ----------
    Morris, Fox & Zhu (1997), J. Comput. Phys. 136, 214, doi:10.1006/jcph.1997.5776 (Couette flow).
    """
    eta, shape = _heights(y, width)
    if t <= 0.0:
        return np.zeros(shape)
    tau = nu * t / width**2
    n = np.arange(1, _modes(tau, terms) + 1, dtype=float)
    amplitudes = 2.0 * wall_speed / math.pi * np.where(n % 2 == 1, 1.0, -1.0) / n
    return (wall_speed * eta - _sine_series(eta, tau, n, amplitudes)).reshape(shape)


def channel_velocity(
    y: np.ndarray | float, t: float, *, force: float, wall_speed: float, nu: float, width: float
) -> np.ndarray:
    """Start-up of a plane channel flow driven by a body force ``F`` and a top wall
    sliding at ``U`` together: the equation and its boundary conditions are linear, so
    the velocity is the sum of :func:`poiseuille_velocity` and :func:`couette_velocity`
    (either drive may be zero). Arguments as there; returns ``u`` with the shape of ``y``."""
    return poiseuille_velocity(y, t, force, nu, width) + couette_velocity(y, t, wall_speed, nu, width)


def _heights(y: np.ndarray | float, width: float) -> tuple[np.ndarray, tuple[int, ...]]:
    """``y / L`` flattened, and the shape of ``y``."""
    y = np.asarray(y, dtype=float)
    return y.ravel() / width, y.shape


def _modes(tau: float, terms: int | None) -> int:
    """The highest mode kept at ``tau = nu t / L^2``: ``terms``, or the last ``n`` with
    ``exp(-n^2 pi^2 tau) >= SERIES_CUTOFF``."""
    if terms is not None:
        if terms < 1:
            raise ValueError(f"terms = {terms}: the series needs at least one mode")
        return terms
    needed = math.sqrt(math.log(1.0 / SERIES_CUTOFF) / (math.pi**2 * tau))
    if needed > MAX_MODES:
        raise ValueError(
            f"nu t / L^2 = {tau:.3g} is too early for the series: it needs {needed:.3g} modes, more than "
            f"{MAX_MODES}; give terms= for a truncated sum, or a later t"
        )
    return max(1, math.floor(needed))


def _sine_series(eta: np.ndarray, tau: float, n: np.ndarray, amplitudes: np.ndarray) -> np.ndarray:
    """``sum_k a_k sin(n_k pi eta) exp(-n_k^2 pi^2 tau)`` at every ``eta``, in blocks of modes."""
    out = np.zeros(eta.size)
    for start in range(0, n.size, _BLOCK):
        nk = n[start : start + _BLOCK]
        weights = amplitudes[start : start + _BLOCK] * np.exp(-(nk * nk) * (math.pi**2 * tau))
        out += np.sin(np.outer(eta, nk) * math.pi) @ weights
    return out


# -- the geometry ------------------------------------------------------------------------------

#: The fewest spacings along the periodic direction: the neighbour search needs the period
#: to be at least twice the search radius, and 8 spacings cover kernels reaching 4 dx.
MIN_PERIODIC_SPACINGS = 8


@dataclass(frozen=True)
class ChannelLattice:
    """The particles of a periodic channel between walls at ``y = 0`` and ``y = width``.

    Attributes
    ----------
    fluid
        Fluid particles ``[n, 2]`` at the cell centres of ``[0, length) x (0, width)``.
    walls
        Wall particles ``[nw, 2]``: the rows at ``-(k + 1/2) dx`` below the channel,
        then those at ``width + (k + 1/2) dx`` above it, in the fluid's columns.
    top
        ``[nw]``: whether a wall particle is above the channel.
    dx
        The spacing [m].
    length
        The periodic length along ``x``, a whole number of spacings [m].
    """

    fluid: np.ndarray
    walls: np.ndarray
    top: np.ndarray
    dx: float
    length: float


def channel_lattice(width: float, n_across: int, length: float, wall_layers: int) -> ChannelLattice:
    """The lattice of a channel ``width`` wide with ``n_across`` particles across it,
    ``length`` long (a whole number of spacings ``width / n_across``) and ``wall_layers``
    rows of wall particles on each side."""
    dx = width / n_across
    depth = wall_layers * dx
    fluid = lattice_block(0.0, 0.0, length, width, dx)
    bottom = lattice_block(0.0, -depth, length, depth, dx)
    top = lattice_block(0.0, width, length, depth, dx)
    walls = np.concatenate((bottom, top))
    return ChannelLattice(fluid, walls, np.arange(len(walls)) >= len(bottom), dx, length)


class ChannelParams(ParamsModel):
    width: float = Field(1.0e-3, gt=0.0, allow_inf_nan=False, description="distance L between the walls [m]")
    n_across: int = Field(40, ge=4, le=4000, description="fluid particles across the channel: dx = width / n_across")
    length: float | None = Field(
        None,
        gt=0.0,
        allow_inf_nan=False,
        description="periodic length along x [m], rounded to whole spacings, at least "
        f"{MIN_PERIODIC_SPACINGS}; default: 0.4 width (at least {MIN_PERIODIC_SPACINGS} spacings)",
    )
    nu: float = Field(
        1.0e-6,
        gt=0.0,
        allow_inf_nan=False,
        description="kinematic viscosity of the exact solution [m^2/s]; the scheme's viscosity must match "
        "(morris_laminar: mu = rho0 nu)",
    )
    rho0: float = Field(1000.0, gt=0.0, allow_inf_nan=False, description="density of the fluid [kg/m^3]")
    wall_layers: int = Field(
        4, ge=1, le=8, description="rows of wall particles on each side (4 cover a kernel support of 4 dx)"
    )


def periodic_spacings(params: ChannelParams) -> int:
    """The channel's length in spacings: ``length / dx`` rounded, or ``0.4 n_across``
    rounded by default; at least :data:`MIN_PERIODIC_SPACINGS`.

    Raises :class:`~sphkit.contract.errors.ConfigError` for a ``length`` shorter than that.
    """
    if params.length is None:
        return max(MIN_PERIODIC_SPACINGS, round(0.4 * params.n_across))
    dx = params.width / params.n_across
    spacings = round(params.length / dx)
    if spacings < MIN_PERIODIC_SPACINGS:
        raise ConfigError(
            [
                Problem(
                    "the channel's periodic length is shorter than the neighbour search allows",
                    path=("scene", "length"),
                    expected=f"length >= {MIN_PERIODIC_SPACINGS} dx = {MIN_PERIODIC_SPACINGS * dx:g} m (dx = width / n_across)",
                    found=f"{params.length:g} m = {params.length / dx:.3g} dx",
                )
            ]
        )
    return spacings


class _Drive(NamedTuple):
    """What drives a channel flow: a body force along ``x`` [m/s^2], the top wall's speed
    [m/s], the velocity scale ``u_ref`` [m/s] and what the scheme must add for it."""

    force: float
    wall_speed: float
    u_ref: float
    scheme_note: str


class _ChannelFlow(Scene):
    """The geometry, reference and report hints shared by the channel scenes; a
    subclass says what drives the flow (:meth:`_drive`)."""

    dimension = 2
    params: ChannelParams

    def _drive(self) -> _Drive:
        raise NotImplementedError

    def estimate_particles(self) -> int:
        return self.params.n_across * periodic_spacings(self.params)

    def build(self) -> SceneSetup:
        p = self.params
        L, nu, rho0 = p.width, p.nu, p.rho0
        dx = L / p.n_across
        spacings = periodic_spacings(p)
        lattice = channel_lattice(L, p.n_across, spacings * dx, p.wall_layers)
        drive = self._drive()
        x, w = lattice.fluid, lattice.walls
        wall_v = None
        if drive.wall_speed != 0.0:
            wall_v = np.zeros_like(w)
            wall_v[lattice.top, 0] = drive.wall_speed
        viscous_time = L * L / nu
        # the nearest point of the wall face, for walls that mirror the fluid across it
        surface = w.copy()
        surface[:, 1] = np.where(lattice.top, L, 0.0)

        def reference(t: float) -> dict[str, float]:
            centre = channel_velocity(0.5 * L, t, force=drive.force, wall_speed=drive.wall_speed, nu=nu, width=L)
            return {
                "u_ref": drive.u_ref,
                "nu": nu,
                "width": L,
                "force": drive.force,
                "wall_speed": drive.wall_speed,
                "viscous_time": viscous_time,
                "u_centre_exact": float(centre) / drive.u_ref,
            }

        hints = ReportHints(
            primary_error="u_error_linf",
            alternative_errors=("u_error_rms",),
            convergence=("u_error_linf", "u_error_rms", "u_error_linf_end"),
            series=(
                ("velocity error against the series solution", ("u_error_linf", "u_error_rms"), ()),
                ("centre-line velocity / u_ref", ("u_centre",), ("u_centre_exact",)),
                ("cross-stream speed / u_ref", ("v_cross_max",), ()),
            ),
        )
        return SceneSetup(
            dim=2,
            x=x,
            v=np.zeros_like(x),
            rho=np.full(len(x), rho0),
            m=np.full(len(x), rho0 * dx * dx),
            spacing=dx,
            rho0=rho0,
            periods=(lattice.length, 0.0, 0.0),
            # through a wall: beyond its first row of particles, half a spacing past the face
            # (between the face and that row a fluid particle is compressed, not through)
            bounds=(np.array([-1.0e6 * L, -0.5 * dx]), np.array([1.0e6 * L, L + 0.5 * dx])),
            reference=reference,
            default_metrics=("channel_profile", "particle_noise"),
            hints=hints,
            summary=(
                f"{len(x)} fluid and {len(w)} wall particles, {p.n_across} across L = {L:g} m (dx = {dx:g} m), "
                f"periodic length {lattice.length:g} m ({spacings} dx), nu = {nu:g} m^2/s, "
                f"u_ref = {drive.u_ref:g} m/s, Re = {drive.u_ref * L / nu:g}, viscous time L^2/nu = {viscous_time:g} s; "
                f"the scheme needs a viscosity with nu = {nu:g} m^2/s (morris_laminar: mu = {rho0 * nu:g} Pa s)"
                + drive.scheme_note
            ),
            walls=Walls(w, np.full(len(w), rho0 * dx * dx), np.full(len(w), rho0), dx, v=wall_v, surface=surface),
        )


# -- the scenes ------------------------------------------------------------------------------


class PoiseuilleParams(ChannelParams):
    force: float = Field(
        1.0e-4,
        gt=0.0,
        allow_inf_nan=False,
        description="body force per unit mass F along x [m/s^2]; the scheme adds it as gravity g = [F, 0]",
    )


class Poiseuille(_ChannelFlow):
    """Start-up of plane Poiseuille flow in a periodic channel, against the exact series.

    Fluid at rest between two walls at rest, ``y = 0`` and ``y = L`` (``width``),
    periodic along ``x`` over ``length``, is driven from ``t = 0`` by a body force
    ``F`` along ``x``. The velocity (:func:`poiseuille_velocity`) rises to the
    parabola ``F y (L - y) / (2 nu)``, peak ``u_max = F L^2 / (8 nu)``, on the
    viscous time ``L^2 / nu`` (the slowest mode decays as
    ``exp(-pi^2 nu t / L^2)``).

    Fluid particles sit at the cell centres of a lattice of spacing
    ``dx = L / n_across`` in ``[0, length) x (0, L)``; ``wall_layers`` rows of
    wall particles lie at ``(k + 1/2) dx`` below ``y = 0`` and above ``y = L``,
    in the fluid's columns. The scheme must

    - add the driving force as a body force, ``{name: gravity, g: [F, 0.0]}``
      (the scene's summary gives the value);
    - have the viscosity of the exact solution, ``nu`` (``morris_laminar`` with
      ``mu = rho0 nu``);
    - treat the wall particles as SPH particles (a particle boundary), whose
      velocity in the viscous pair term makes the wall no-slip. Where the no-slip
      sits is the boundary's: ``generalised_wall`` (Adami, Hu & Adams 2012) puts
      it near ``y = 0`` with its Shepard ``no_slip`` velocity (a slip length of
      order ``h``) and on it with ``no_slip_fit``, which continues the fluid's
      profile linearly through the wall face (the scene gives the face,
      ``Walls.surface``); ``dynamic_boundary`` gives the wall particles the wall's own velocity, which
      puts it at the first wall row, half a spacing beyond the face, so the flow is
      that of a channel ``L + dx`` wide: ``u_max`` higher by
      ``(1 + 1/n_across)^2 - 1``, 27 % at 8 across, 5 % at 40 (first-order in ``dx``);
    - run without the energy check (``run.watchdog.energy_growth: null``): the
      body force's potential ``-F x`` jumps by ``F length`` per unit mass when
      a particle crosses the periodic face.

    Any fluid particle found beyond the first row of wall particles (``y < -dx/2``
    or ``y > L + dx/2``) has passed a wall and stops
    the run as ``unstable``.

    The defaults are Morris, Fox & Zhu's: ``L = 1e-3 m``, ``nu = 1e-6 m^2/s``,
    ``rho0 = 1000``, ``u_max = 1.25e-5 m/s`` and ``Re = u_max L / nu = 0.0125``
    (also PySPH's example). Morris et al. quote ``F = 2e-4 m/s^2`` with that
    ``u_max``; but for this width and ``nu`` the series gives
    ``u_max = F L^2 / (8 nu) = 2.5e-5 m/s`` for ``F = 2e-4``, so the default
    ``F = 1e-4 m/s^2`` is the one that gives their ``u_max`` and ``Re``.
    """

    name = "poiseuille"
    description = "Start-up of plane Poiseuille flow between walls, driven by a body force: exact series solution"
    reference = MORRIS_1997
    Params = PoiseuilleParams
    params: PoiseuilleParams

    def _drive(self) -> _Drive:
        p = self.params
        return _Drive(
            p.force,
            0.0,
            p.force * p.width**2 / (8.0 * p.nu),
            f"; the scheme must add the body force {{name: gravity, g: [{p.force:g}, 0.0]}}",
        )


class CouetteParams(ChannelParams):
    wall_speed: float = Field(
        1.25e-5,
        gt=0.0,
        allow_inf_nan=False,
        description="speed U of the top wall along x from t = 0 [m/s] (the bottom wall is at rest)",
    )


class Couette(_ChannelFlow):
    """Start-up of plane Couette flow in a periodic channel, against the exact series.

    Fluid at rest between a wall at rest at ``y = 0`` and one at ``y = L``
    (``width``) that slides along ``x`` at ``U`` (``wall_speed``) from
    ``t = 0``, periodic along ``x`` over ``length``. The velocity
    (:func:`couette_velocity`) spreads from the moving wall as a boundary layer
    of thickness ``~ sqrt(nu t)`` and settles to the line ``U y / L`` on the
    viscous time ``L^2 / nu``.

    The geometry is :class:`Poiseuille`'s: a lattice of spacing
    ``dx = L / n_across``, ``wall_layers`` rows of wall particles on either
    side; the top wall's particles move with ``v = (U, 0)``, the bottom's are at
    rest. There is no body force. The scheme must

    - have the viscosity of the exact solution, ``nu`` (``morris_laminar`` with
      ``mu = rho0 nu``);
    - treat the wall particles as SPH particles (a particle boundary), whose
      velocity in the viscous pair term makes the wall no-slip; as for
      :class:`Poiseuille`, ``dynamic_boundary`` puts the no-slip at the first wall
      rows, half a spacing beyond the faces (the profile of a channel ``L + dx``
      wide), ``generalised_wall`` at the faces;
    - run without the energy check (``run.watchdog.energy_growth: null``): the
      moving wall does work on the fluid.

    Any fluid particle found beyond the first row of wall particles (``y < -dx/2``
    or ``y > L + dx/2``) has passed a wall and stops
    the run as ``unstable``. The defaults are Morris, Fox & Zhu's:
    ``L = 1e-3 m``, ``nu = 1e-6 m^2/s``, ``rho0 = 1000``, ``U = 1.25e-5 m/s``,
    ``Re = U L / nu = 0.0125``.
    """

    name = "couette"
    description = "Start-up of plane Couette flow between a wall at rest and a sliding wall: exact series solution"
    reference = MORRIS_1997
    Params = CouetteParams
    params: CouetteParams

    def _drive(self) -> _Drive:
        U = self.params.wall_speed
        return _Drive(0.0, U, U, f"; the top wall's particles move at {U:g} m/s along x (no body force)")


# -- the metric ------------------------------------------------------------------------------


class ChannelProfileParams(ParamsModel):
    settle_time: float = Field(
        0.1,
        ge=0.0,
        allow_inf_nan=False,
        description="the summary's maxima are over the rows from this time on, in viscous times width^2/nu",
    )


#: The centre-line window's slack beyond half a spacing, in spacings: with an even
#: ``n_across`` the two middle rows start exactly half a spacing off the centre line.
CENTRE_SLACK = 0.1


class ChannelProfile(Metric):
    """The velocity profile of a channel flow against its exact series solution.

    Every output row holds, over the fluid particles, with ``u_exact`` the scene's
    series (:func:`channel_velocity`) at each particle's height and ``u_ref`` the
    scene's velocity scale (the steady peak ``F L^2 / (8 nu)`` of Poiseuille flow,
    the wall speed ``U`` of Couette flow):

    - ``u_error_linf``: ``max_i |u_i - u_exact(y_i, t)| / u_ref``;
      ``u_error_rms``: the root mean square of the same;
    - ``v_cross_max``: the largest cross-stream speed ``max_i |v_i| / u_ref``
      (zero for the exact flow);
    - ``u_centre``: the mean ``u`` of the particles within half a spacing of the
      centre line ``y = L/2`` (and a tenth of a spacing's slack, so the two middle
      rows of an even ``n_across`` stay in as they jitter), over ``u_ref``;
      ``u_centre_exact``: the series at ``y = L/2``. (With an even ``n_across``
      the middle rows sit half a spacing off the centre line, where the steady
      Poiseuille velocity is lower by ``(dx/L)^2 u_max``: 1.6 % at 8 across,
      0.06 % at 40.)
    - ``u_bulk``: the mean ``u`` over all fluid particles, over ``u_ref`` (the flow
      rate per unit width over ``u_ref L``; steady ``2/3`` for Poiseuille flow, ``1/2``
      for Couette flow).

    The summary:

    - ``u_error_linf_end``, ``u_error_rms_end``: at the last row;
    - ``u_error_linf_max``, ``u_error_rms_max``: the largest over the rows from
      ``settle_time`` on (in viscous times ``L^2 / nu``; default 0.1). The start-up
      is left out because no practical resolution resolves it: Couette flow begins as
      a boundary layer ``sqrt(nu t)`` thick at the moving wall, thinner than a spacing
      until ``nu t = dx^2`` and ``0.32 L`` thick at ``0.1 L^2 / nu`` (2.5 spacings at 8
      across, 13 at 40), Poiseuille flow with two such layers at the walls; NaN if no
      row is that late;
    - ``steady_change``: how fast the profile still changes at the end,
      ``max(|du_centre|, |du_bulk|) / dt * L^2 / nu`` between the last two rows (each
      already over ``u_ref``): for the exact flow ``pi^2 = 9.9`` times what the
      slowest mode still takes off the steady value, 0 when steady; NaN with fewer than two rows at
      different times. (The summary sees only the time series, not the particles, so
      the change is measured on these two columns, not particle by particle.)
    """

    name = "channel_profile"
    description = "Channel flow velocity profile against the exact series: L-inf and RMS error, centre-line speed, cross flow"
    reference = MORRIS_1997
    Params = ChannelProfileParams
    params: ChannelProfileParams

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        assert setup.reference is not None  # the scenes of this metric have one
        ref = setup.reference(t)
        u_ref, L = ref["u_ref"], ref["width"]
        y, u = view.x[:, 1], view.v[:, 0]
        exact = channel_velocity(y, t, force=ref["force"], wall_speed=ref["wall_speed"], nu=ref["nu"], width=L)
        error = np.abs(u - exact) / u_ref
        centre = np.abs(y - 0.5 * L) <= (0.5 + CENTRE_SLACK) * setup.spacing
        return {
            "u_error_linf": float(error.max()),
            "u_error_rms": float(np.sqrt(np.mean(error**2))),
            "v_cross_max": float(np.abs(view.v[:, 1]).max()) / u_ref,
            "u_centre": float(u[centre].mean()) / u_ref if centre.any() else math.nan,
            "u_centre_exact": ref["u_centre_exact"],
            "u_bulk": float(u.mean()) / u_ref,
        }

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        if not series:
            return {}
        assert setup.reference is not None  # the scenes of this metric have one
        viscous_time = setup.reference(0.0)["viscous_time"]
        last = series[-1]
        start = self.params.settle_time * viscous_time * (1.0 - 1e-9)
        late = [r for r in series if r["t"] >= start]
        out = {
            "u_error_linf_end": float(last["u_error_linf"]),
            "u_error_rms_end": float(last["u_error_rms"]),
            "u_error_linf_max": max((float(r["u_error_linf"]) for r in late), default=math.nan),
            "u_error_rms_max": max((float(r["u_error_rms"]) for r in late), default=math.nan),
            "steady_change": math.nan,
        }
        earlier = [r for r in series if r["t"] < last["t"]]
        if earlier:
            prev = earlier[-1]
            dt = float(last["t"] - prev["t"])
            changes = [abs(float(last[c]) - float(prev[c])) for c in ("u_centre", "u_bulk")]
            change = max((c for c in changes if math.isfinite(c)), default=math.nan)
            out["steady_change"] = change / dt * viscous_time
        return out


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for cls in (Poiseuille, Couette, ChannelProfile):
        registry.add(cls)
