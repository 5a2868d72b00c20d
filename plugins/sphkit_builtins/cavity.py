"""The lid-driven cavity against Ghia, Ghia & Shin (1982): the scene, its centreline
profiles and the local quadratic fit that reads a velocity off the particles at a point."""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import lru_cache
from itertools import combinations_with_replacement
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from sphkit import ConfigError, ParamsModel, Problem, Registry, hookimpl
from sphkit.contract.components import Metric, Scene
from sphkit.contract.scene import ReportHints, SceneSetup, StateView, Walls
from sphkit_builtins.tanks import lattice_block

GHIA_REFERENCE = "Ghia, Ghia & Shin (1982), J. Comput. Phys. 48, 387, doi:10.1016/0021-9991(82)90058-4"

#: The Reynolds numbers of Ghia et al.'s tables that are shipped with sphkit.
GHIA_REYNOLDS: tuple[int, ...] = (100, 400, 1000)

_DATA = Path(__file__).with_name("data")
#: Ghia et al.'s Table I: u/U along the vertical centreline x = L/2, against y/L.
GHIA_U_CSV = _DATA / "ghia_1982_cavity_u_vertical_centreline.csv"
#: Ghia et al.'s Table II: v/U along the horizontal centreline y = L/2, against x/L.
GHIA_V_CSV = _DATA / "ghia_1982_cavity_v_horizontal_centreline.csv"


# -- Ghia et al.'s tables ------------------------------------------------------------------


@lru_cache(maxsize=8)
def read_centreline_table(path: str, coordinate: str) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """A centreline table: the coordinate ``[k]`` (in units of ``L``) and, per Reynolds
    number, the velocity component ``[k]`` (in units of ``U``), in the file's order.

    The CSV has a header ``{coordinate},Re100,Re400,...``; lines starting with ``#``
    are comments (the citation). Raises :class:`~sphkit.contract.errors.ConfigError` naming the
    file if it cannot be read, or if a row is not numbers or a coordinate is outside
    ``[0, 1]``. The arrays are read-only (they are cached).
    """

    def bad(message: str, found: str) -> ConfigError:
        return ConfigError(
            [
                Problem(
                    f"cavity centreline data {path}: {message}",
                    path=("scene",),
                    expected=f"a CSV file with a '{coordinate},Re100,...' header, '#' comment lines and "
                    f"two or more rows of numbers, {coordinate} in [0, 1]",
                    found=found,
                )
            ]
        )

    try:
        lines = [ln.strip() for ln in Path(path).read_text(encoding="utf-8").splitlines()]
    except FileNotFoundError:
        raise bad("is missing (sphkit's package data is incomplete)", "no such file") from None
    except OSError as exc:
        raise bad("cannot be read", exc.strerror or str(exc)) from None
    except UnicodeDecodeError as exc:
        raise bad("is not UTF-8 text", f"byte {exc.start}") from None
    rows = [ln for ln in lines if ln and not ln.startswith("#")]
    header = [c.strip() for c in rows[0].split(",")] if rows else []
    if not header or header[0] != coordinate or len(header) < 2 or not all(c.startswith("Re") for c in header[1:]):
        raise bad(f"no '{coordinate},Re...' header", rows[0] if rows else "an empty file")
    try:
        reynolds = [int(c[2:]) for c in header[1:]]
        data = np.array([[float(c) for c in ln.split(",")] for ln in rows[1:]], dtype=float)
    except ValueError as exc:
        raise bad("a header entry or a row is not a number", str(exc)) from None
    if data.ndim != 2 or data.shape[0] < 2 or data.shape[1] != len(header):
        raise bad(f"needs two or more rows of {len(header)} numbers", f"{len(rows) - 1} row(s)")
    if not np.all(np.isfinite(data)) or np.any(data[:, 0] < 0.0) or np.any(data[:, 0] > 1.0):
        span = f"{coordinate} from {data[:, 0].min():g} to {data[:, 0].max():g}"
        raise bad(f"a value is not finite or a {coordinate} is outside [0, 1]", span)
    data.setflags(write=False)
    return data[:, 0], {re: data[:, c + 1] for c, re in enumerate(reynolds)}


def ghia_profiles(re: float) -> dict[str, np.ndarray]:
    """Ghia et al.'s centreline profiles at Reynolds number ``re``, in units of ``L``
    and ``U``, in their tables' order (from the lid down, from the right wall leftwards),
    the two wall points of each line included:

    - ``y [17]``, ``u [17]``: ``u/U`` along the vertical centreline ``x = L/2``;
    - ``x [17]``, ``v [17]``: ``v/U`` along the horizontal centreline ``y = L/2``.

    Raises :class:`~sphkit.contract.errors.ConfigError` when ``re`` is not one of
    :data:`GHIA_REYNOLDS`.
    """
    y, u = read_centreline_table(str(GHIA_U_CSV), "y")
    x, v = read_centreline_table(str(GHIA_V_CSV), "x")
    tabulated = sorted(set(u) & set(v))
    match = [r for r in tabulated if math.isclose(re, r, rel_tol=1e-9)]
    if not match:
        raise ConfigError(
            [
                Problem(
                    "Ghia, Ghia & Shin (1982) tabulate the centreline profiles at a few Reynolds numbers only",
                    path=("scene", "re"),
                    expected="re: one of " + ", ".join(str(r) for r in tabulated),
                    found=f"{re:g}",
                )
            ]
        )
    return {"y": y, "u": u[match[0]], "x": x, "v": v[match[0]]}


# -- the local quadratic fit ----------------------------------------------------------------

#: The smallest ratio of the weighted design matrix's singular values a fit accepts. The
#: quadratic fit within 3 spacings gives about 0.06 in the bulk of a lattice or of a cloud
#: jittered by 0.4 spacings, and no less than 0.005 anywhere in a filled square, walls and
#: corners included; a degenerate neighbourhood (fewer points than coefficients, or all on
#: two lines) gives 1e-17.
FIT_RCOND = 1.0e-6


def interpolate_quadratic(
    x: np.ndarray, values: np.ndarray, probes: np.ndarray, spacing: float, radius: float = 3.0
) -> np.ndarray:
    r"""The values ``[m]`` (or ``[m, k]``) at ``probes [m, dim]`` of a field carried by the
    particles ``x [n, dim]`` as ``values [n]`` (or ``[n, k]``): at each probe the weighted
    least-squares fit of a quadratic polynomial centred at the probe,

    .. math::
        \min_{\mathbf c} \sum_j w_j \Big(f_j - c_0 - \sum_a c_a d_{j,a}
            - \sum_{a \le b} c_{ab}\, d_{j,a} d_{j,b}\Big)^2,
        \qquad \mathbf d_j = \frac{\mathbf x_j - \mathbf x_p}{r},\quad
        w_j = (1 - q_j)^4 (1 + 4 q_j),\ q_j = |\mathbf d_j| < 1,

    over the particles within ``r = radius * spacing`` (Wendland C2 weights), evaluated at the
    probe: the constant ``c_0``. It is exact for any quadratic field, on any cloud and
    next to a wall or a free surface where the neighbourhood is one-sided, unlike a Shepard
    average ``sum_j w_j f_j / sum_j w_j``, whose bias there and in a curved profile is first
    order in ``r``. Where the quadratic system is ill-conditioned (fewer neighbours than the
    ``(dim + 1)(dim + 2)/2`` coefficients, or all on two lines: singular values in a ratio
    below :data:`FIT_RCOND`) the fit falls back to a linear one, then to the weighted mean;
    a probe with no particle within ``r`` gets NaN.

    The least-squares problem is solved by the singular value decomposition of the weighted
    design matrix (not the normal equations, which square its condition number).
    """
    values = np.asarray(values, dtype=float)
    fitted, _ = local_polynomial_fit(x, values.reshape(len(values), -1), probes, radius * spacing)
    return fitted.reshape((len(fitted),) + values.shape[1:])


def local_polynomial_fit(
    x: np.ndarray, values: np.ndarray, probes: np.ndarray, reach: float
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`interpolate_quadratic` with the fit's radius ``reach`` as a length and
    ``values [n, k]``: the fitted values ``[m, k]`` and the degree of each probe's fit
    ``[m]`` (2; 1 or 0 after a fallback; -1 for no particle within reach)."""
    from scipy.spatial import cKDTree  # here: scipy.spatial costs start-up time of every command

    x = np.asarray(x, dtype=float)
    probes = np.asarray(probes, dtype=float).reshape(-1, x.shape[1])
    m, k = len(probes), values.shape[1]
    fitted = np.full((m, k), np.nan)
    degree = np.full(m, -1, dtype=np.int64)
    if m == 0 or len(x) == 0:
        return fitted, degree
    near = cKDTree(x).query_ball_point(probes, reach)
    counts = np.fromiter((len(a) for a in near), dtype=np.int64, count=m)
    width = max(1, int(counts.max()))
    slots = np.arange(width) < counts[:, None]  # [m, width]: which entries are particles
    index = np.zeros((m, width), dtype=np.int64)
    index[slots] = np.concatenate([np.asarray(a, dtype=np.int64) for a in near])
    d = (x[index] - probes[:, None, :]) / reach
    q = np.sqrt(np.sum(d * d, axis=2))
    w = np.where(slots & (q < 1.0), (1.0 - np.minimum(q, 1.0)) ** 4 * (1.0 + 4.0 * q), 0.0)
    sw = np.sqrt(w)
    f = values[index] * sw[:, :, None]
    todo = np.flatnonzero(w.sum(axis=1) > 0.0)
    for order in (2, 1):
        if todo.size == 0:
            break
        A = _monomials(d[todo], order) * sw[todo, :, None]
        value, ok = _constant_term(A, f[todo])
        fitted[todo[ok]] = value[ok]
        degree[todo[ok]] = order
        todo = todo[~ok]
    if todo.size:
        fitted[todo] = np.einsum("pj,pjc->pc", w[todo], values[index[todo]]) / w[todo].sum(axis=1)[:, None]
        degree[todo] = 0
    return fitted, degree


def _monomials(d: np.ndarray, order: int) -> np.ndarray:
    """The polynomial basis ``[..., nb]`` at separations ``d [..., dim]``: ``1``, then
    ``d_a``, then ``d_a d_b`` (``a <= b``), up to ``order``."""
    dim = d.shape[-1]
    columns = [np.ones(d.shape[:-1])]
    for p in range(1, order + 1):
        columns += [np.prod(d[..., list(c)], axis=-1) for c in combinations_with_replacement(range(dim), p)]
    return np.stack(columns, axis=-1)


def _constant_term(A: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The first coefficient ``[p, k]`` of the least-squares solutions of ``A [p, K, nb]
    c = f [p, K, k]``, and whether each system is well conditioned ``[p]``."""
    p, K, nb = A.shape
    if K < nb:  # fewer equations than coefficients: pad, so the zero singular values show
        A = np.concatenate((A, np.zeros((p, nb - K, nb))), axis=1)
        f = np.concatenate((f, np.zeros((p, nb - K, f.shape[2]))), axis=1)
    U, S, Vt = np.linalg.svd(A, full_matrices=False)
    ok = S[:, -1] > FIT_RCOND * S[:, 0]
    inverse = np.divide(1.0, S, out=np.zeros_like(S), where=S > 0.0)
    value = np.einsum("ps,ps,pKs,pKc->pc", Vt[:, :, 0], inverse, U, f)
    return value, ok


# -- the scene ---------------------------------------------------------------------------


def frame_walls(length: float, height: float, dx: float, layers: int) -> np.ndarray:
    """Wall particles of a closed box whose inside is ``[0, length] x [0, height]``:
    ``layers`` rows at spacing ``dx`` outside all four sides, corners filled (the cell
    centres of the lattice that extends the inside's by ``layers`` cells, less the inside's)."""
    nx, ny = round(length / dx), round(height / dx)
    i = np.arange(-layers, nx + layers)
    j = np.arange(-layers, ny + layers)
    I, J = np.meshgrid(i, j, indexing="ij")
    outside = (I < 0) | (I >= nx) | (J < 0) | (J >= ny)
    return np.column_stack(((I[outside] + 0.5) * dx, (J[outside] + 0.5) * dx))


class CavityParams(ParamsModel):
    nx: int = Field(50, ge=8, le=2000, description="fluid particles across the cavity: dx = L / nx")
    re: float = Field(
        100.0,
        gt=0.0,
        allow_inf_nan=False,
        description="Reynolds number U L / nu; Ghia et al.'s profiles exist for 100, 400 and 1000",
    )
    size: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="side L of the square cavity [m]")
    lid_speed: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="speed U of the lid, moving in +x [m/s]")
    rho0: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="reference density of the fluid [kg/m^3]")
    wall_layers: int = Field(
        4, ge=1, le=8, description="rows of wall particles outside each side (4 cover a support of 4 dx)"
    )


class LidDrivenCavity(Scene):
    r"""The lid-driven cavity: a square ``[0, L]^2`` of fluid at rest whose top wall
    slides along itself at speed ``U``, against the steady centreline profiles of Ghia,
    Ghia & Shin (1982).

    Fluid particles fill the square on the lattice of cell centres, ``dx = L / nx``,
    masses ``rho0 dx^2``. The walls are a closed frame of ``wall_layers`` rows of wall
    particles outside all four sides, corners filled; the rows above the lid
    (``y > L``), the corners above the side walls included, carry the velocity ``(U, 0)``,
    the others rest. The scheme's boundary decides how they act (with
    ``dynamic_boundary`` they are SPH particles that the viscous term sees, so the fluid
    next to them is dragged: a no-slip wall).

    The scheme's viscosity must give the scene's Reynolds number,

    .. math::
        \nu = \frac{U L}{Re}, \qquad \mu = \rho_0 \nu

    (e.g. ``morris_laminar`` with ``mu = rho0 U L / re``); ``reference(t)`` gives
    ``U``, ``size``, ``nu`` and ``re``, ``reference_data`` Ghia et al.'s profiles at this
    ``re`` (``y``, ``u`` along ``x = L/2``; ``x``, ``v`` along ``y = L/2``; metres and
    m/s, in their tables' order), so ``re`` must be one they tabulate: 100, 400 or
    1000. The flow spins up from rest over several ``L/U`` (PySPH runs Re = 100 to
    ``t = 10 L/U``; higher Re take longer): the ``cavity_profiles`` metric's
    ``ke_change`` says how steady the end of a run is. The lid does work on the
    fluid, so the total energy grows from zero: a study of the cavity turns the
    watchdog's energy check off (``run: {watchdog: {energy_growth: null}}``), which
    otherwise stops the spin-up as ``unstable`` within the first ``0.2 L/U``.

    The corner singularity: at the lid's two ends the wall velocity jumps from ``U`` to
    0: the shear stress and the pressure grow like ``1/r`` towards the corner, and the
    force on the lid like the logarithm of the resolution. A discrete model smears the
    jump over a smoothing length; the centreline profiles, far from the corners, depend
    little on how, but the pressure and the particles' order near the top corners do
    (a weakly compressible scheme's largest density excursions are there).

    For comparison, PySPH's example (``pysph/examples/cavity.py``): the
    transport-velocity scheme (TVF, Adami, Hu & Adams 2013) with the quintic spline at
    ``h = dx``, ``nx = 50``, ``c0 = 10 U``, ``p0 = p_b = rho0 c0^2``, ``rho0 = 1``,
    ``dt = min(0.25 h / (c0 + U), 0.125 h^2 / nu)``, run to ``t = 10 L/U``; its solid
    frame is about five spacings thick, the particles above the lid moving with ``U``
    as here; it compares the velocities on a grid averaged over the last five outputs.
    """

    name = "lid_driven_cavity"
    description = "Lid-driven square cavity: centreline velocity profiles against Ghia, Ghia & Shin (1982)"
    reference = (
        GHIA_REFERENCE + "; in SPH e.g. Adami, Hu & Adams (2013), J. Comput. Phys. 241, 292, doi:10.1016/j.jcp.2013.01.043"
    )
    Params = CavityParams
    params: CavityParams
    dimension = 2
    examples = ({}, {"nx": 16, "re": 400, "wall_layers": 3})

    def estimate_particles(self) -> int:
        return self.params.nx**2

    def build(self) -> SceneSetup:
        p = self.params
        L, U, rho0, re = p.size, p.lid_speed, p.rho0, p.re
        ghia = ghia_profiles(re)
        dx = L / p.nx
        nu = U * L / re
        x = lattice_block(0.0, 0.0, L, L, dx)
        w = frame_walls(L, L, dx, p.wall_layers)
        lid = w[:, 1] > L
        wall_v = np.zeros_like(w)
        wall_v[lid, 0] = U

        def reference(t: float) -> dict[str, float]:
            return {"U": U, "size": L, "nu": nu, "re": re}

        def outline(t: float) -> tuple[np.ndarray, np.ndarray]:
            # the cavity, and the two centrelines the profiles are measured on
            h = 0.5 * L
            return (
                np.array([0.0, 0.0, L, L, 0.0, np.nan, h, h, np.nan, 0.0, L]),
                np.array([L, 0.0, 0.0, L, L, np.nan, 0.0, L, np.nan, h, h]),
            )

        hints = ReportHints(
            primary_error="profile_error_avg",
            error_series="profile_error",
            alternative_errors=("profile_error", "u_rms_error_avg", "v_rms_error_avg", "profile_max_error_avg"),
            series=(
                ("deviation from Ghia et al. (RMS over the centreline points, / U)", ("u_rms_error", "v_rms_error"), ()),
                ("kinetic energy / (rho0 U^2 L^2 / 2)", ("ke",), ()),
            ),
            outline=outline,
            convergence=("profile_error_avg", "u_rms_error_avg", "v_rms_error_avg", "profile_max_error_avg", "profile_error"),
        )
        return SceneSetup(
            dim=2,
            x=x,
            v=np.zeros_like(x),
            rho=np.full(len(x), rho0),
            m=np.full(len(x), rho0 * dx * dx),
            spacing=dx,
            rho0=rho0,
            # through a wall: beyond its first row of particles, half a spacing past the face
            # (between the face and that row a fluid particle is compressed, not through: the
            # face itself stopped runs whose particles came within a spacing of a wall row)
            bounds=(np.full(2, -0.5 * dx), np.full(2, L + 0.5 * dx)),
            reference=reference,
            default_metrics=("cavity_profiles", "particle_noise"),
            hints=hints,
            summary=(
                f"{len(x)} fluid and {len(w)} wall particles ({int(lid.sum())} in the lid), dx = L/{p.nx}, "
                f"Re = {re:g}, nu = {nu:g} m^2/s"
            ),
            # the nearest point of the box to each wall particle: where the wall face is
            # (the corner, for the corner particles), for walls that mirror the fluid across it
            walls=Walls(w, np.full(len(w), rho0 * dx * dx), np.full(len(w), rho0), dx, v=wall_v, surface=np.clip(w, 0.0, L)),
            reference_data={"y": ghia["y"] * L, "u": ghia["u"] * U, "x": ghia["x"] * L, "v": ghia["v"] * U},
        )


# -- the metric ---------------------------------------------------------------------------


class CavityProfilesParams(ParamsModel):
    radius: float = Field(
        3.0,
        ge=2.0,
        le=6.0,
        allow_inf_nan=False,
        description="radius of the local quadratic fit, in particle spacings (below 3, probes next to a wall "
        "may see too few rows for a quadratic: fit_fallbacks counts them)",
    )
    steady_window: float = Field(
        0.1,
        gt=0.0,
        le=1.0,
        allow_inf_nan=False,
        description="ke_change: the relative change of the kinetic energy over this last fraction of the run",
    )
    average_window: float = Field(
        1.0,
        gt=0.0,
        allow_inf_nan=False,
        description="the *_avg errors: the fitted profiles averaged over the outputs of this last stretch of "
        "the run, in units of L/U, before they are compared with Ghia et al. (0: the last output only)",
    )


class CavityProfiles(Metric):
    """The centreline velocity profiles of a lid-driven cavity against Ghia et al.

    At each output, the velocity at each of Ghia et al.'s points — ``u`` at ``(L/2,
    y_k)``, ``v`` at ``(x_k, L/2)`` — from the fluid particles by the local quadratic fit
    of :func:`interpolate_quadratic` (``radius`` spacings). Their points on the walls
    (``y = 0, L``; ``x = 0, L``) are left out: there the values are the boundary
    conditions. Over the 15 interior points of each line:

    - ``u_rms_error``, ``v_rms_error``: RMS of ``(u_fit - u_Ghia) / U`` (of ``v``);
    - ``u_max_error``, ``v_max_error``: the largest ``|u_fit - u_Ghia| / U``;
    - ``profile_error = max(u_rms_error, v_rms_error)``, ``profile_max_error`` the larger
      maximum;
    - ``ke = sum_i m_i |v_i|^2 / 2 / (rho0 U^2 L^2 / 2)``: the fluid's kinetic energy;
    - ``fit_fallbacks``: probes whose quadratic fit was ill-conditioned and fell back to
      a linear fit or the weighted mean (0 with a filled cavity);
    - ``u_kNN``, ``v_kNN`` [m/s]: the fitted values, ``NN`` the point's index in Ghia
      et al.'s tables (``reference_data["y"][NN]``, ``reference_data["x"][NN]``), so a
      figure can draw the profiles.

    ``summarise``: the same errors of the profiles averaged over the outputs of the run's
    last ``average_window`` ``L/U`` (``profile_error_avg``, ``u_rms_error_avg``,
    ``v_rms_error_avg``, ``profile_max_error_avg``; ``average_rows`` outputs): the
    steady flow's deviation without the particle noise of one instant, which at ``nx =
    50`` doubles the last output's (TVF: u RMS 1.53 % at ``t = 10`` against 0.51 %
    averaged over ``9 <= t <= 10``); the last row's errors (``profile_error_end``,
    ``u_rms_error_end``, ``v_rms_error_end``, ``profile_max_error_end``) and ``ke_change``: ``(ke_end -
    ke_before) / ke_end`` with ``ke_before`` at the start of the run's last
    ``steady_window`` (the row at or just before it): the steadiness of the flow the
    profiles were measured in (positive: still spinning up).
    """

    name = "cavity_profiles"
    description = "Lid-driven cavity: centreline u and v against Ghia et al. (1982) by a local quadratic fit"
    reference = GHIA_REFERENCE
    Params = CavityProfilesParams
    params: CavityProfilesParams
    examples = ({}, {"radius": 2.5, "steady_window": 0.2})

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        probes = centreline_probes(setup)
        assert setup.reference is not None  # the scenes of this metric have one
        ref = setup.reference(t)
        U, L = float(ref["U"]), float(ref["size"])
        u_at, v_at = probes["u_index"], probes["v_index"]
        points = np.concatenate((probes["u_points"], probes["v_points"]))
        fitted, degree = local_polynomial_fit(view.x, view.v, points, self.params.radius * setup.spacing)
        u = fitted[: len(u_at), 0]
        v = fitted[len(u_at) :, 1]
        ke = 0.5 * float(np.sum(view.m * np.sum(view.v * view.v, axis=1)))
        out = profile_errors(u, v, setup.reference_data, u_at, v_at, U)
        out["ke"] = ke / (0.5 * setup.rho0 * U * U * L * L)
        out["fit_fallbacks"] = float(np.count_nonzero(degree < 2))
        out.update({f"u_k{k:02d}": float(val) for k, val in zip(u_at, u)})
        out.update({f"v_k{k:02d}": float(val) for k, val in zip(v_at, v)})
        return out

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        if not series:
            return {}
        last = series[-1]
        out = {f"{c}_end": float(last[c]) for c in ("profile_error", "u_rms_error", "v_rms_error", "profile_max_error")}
        t = np.array([r["t"] for r in series], dtype=float)
        ke = np.array([r["ke"] for r in series], dtype=float)
        start = t[-1] - self.params.steady_window * (t[-1] - t[0])
        before = int(np.flatnonzero(t <= start + 1e-9 * (t[-1] - t[0]))[-1])
        out["ke_change"] = float((ke[-1] - ke[before]) / ke[-1]) if t[-1] > t[0] and ke[-1] > 0.0 else math.nan
        # the profiles averaged over the last average_window L/U: the steady flow's, without
        # the particle noise of one instant (a measure that can converge)
        assert setup.reference is not None  # the scenes of this metric have one
        ref = setup.reference(t[-1])
        window = self.params.average_window * float(ref["size"]) / float(ref["U"])
        rows = [r for r in series if r["t"] >= t[-1] - window - 1e-9 * max(window, 1.0)]
        probes = centreline_probes(setup)
        u_at, v_at = probes["u_index"], probes["v_index"]
        u = np.mean([[r[f"u_k{k:02d}"] for k in u_at] for r in rows], axis=0)
        v = np.mean([[r[f"v_k{k:02d}"] for k in v_at] for r in rows], axis=0)
        averaged = profile_errors(u, v, setup.reference_data, u_at, v_at, float(ref["U"]))
        out.update({f"{c}_avg": averaged[c] for c in ("profile_error", "u_rms_error", "v_rms_error", "profile_max_error")})
        out["average_rows"] = len(rows)
        return out


def profile_errors(
    u: np.ndarray, v: np.ndarray, reference: Mapping[str, np.ndarray], u_index: np.ndarray, v_index: np.ndarray, U: float
) -> dict[str, float]:
    """The deviations of the centreline values ``u`` (at Ghia et al.'s ``y[u_index]``) and
    ``v`` (at ``x[v_index]``) from their tables, over ``U``: ``u_rms_error``,
    ``v_rms_error``, ``u_max_error``, ``v_max_error``, ``profile_error`` (the larger RMS)
    and ``profile_max_error`` (the larger maximum)."""
    du = (np.asarray(u, dtype=float) - reference["u"][u_index]) / U
    dv = (np.asarray(v, dtype=float) - reference["v"][v_index]) / U
    u_rms, v_rms = float(np.sqrt(np.mean(du * du))), float(np.sqrt(np.mean(dv * dv)))
    u_max, v_max = float(np.max(np.abs(du))), float(np.max(np.abs(dv)))
    return {
        "u_rms_error": u_rms,
        "v_rms_error": v_rms,
        "u_max_error": u_max,
        "v_max_error": v_max,
        "profile_error": max(u_rms, v_rms),
        "profile_max_error": max(u_max, v_max),
    }


def centreline_probes(setup: SceneSetup) -> dict[str, np.ndarray]:
    """The interior points of Ghia et al.'s two centrelines in a cavity scene's set-up:
    ``u_points [nu, 2]`` at ``(L/2, y_k)`` and ``v_points [nv, 2]`` at ``(x_k, L/2)``,
    with their indices ``u_index``, ``v_index`` in the tables (``setup.reference_data``);
    the points on the walls (``0`` and ``L``) are left out."""
    data = setup.reference_data
    if not {"y", "u", "x", "v"} <= set(data) or setup.reference is None or "size" not in setup.reference(0.0):
        raise ConfigError(
            [
                Problem(
                    "the metric 'cavity_profiles' compares a lid-driven cavity with Ghia et al.'s profiles, "
                    "which this scene does not give",
                    path=("metrics",),
                    expected="scene: lid_driven_cavity (reference_data y, u, x, v and reference 'U', 'size')",
                    found=f"reference_data {sorted(data)}",
                )
            ]
        )
    L = float(setup.reference(0.0)["size"])
    edge = 1e-9 * L

    def interior(s: np.ndarray) -> np.ndarray:
        return np.flatnonzero((s > edge) & (s < L - edge))

    u_index, v_index = interior(data["y"]), interior(data["x"])
    half = np.full(len(u_index), 0.5 * L)
    return {
        "u_points": np.column_stack((half, data["y"][u_index])),
        "v_points": np.column_stack((data["x"][v_index], np.full(len(v_index), 0.5 * L))),
        "u_index": u_index,
        "v_index": v_index,
    }


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for cls in (LidDrivenCavity, CavityProfiles):
        registry.add(cls)
