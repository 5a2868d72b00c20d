"""Diagnostics: semi-axes of a drop and its Lagrangian map, particle noise, kinetic energy,
momentum, density range."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from pydantic import Field

from sphkit import ParamsModel, Registry, hookimpl
from sphkit.contract.components import Metric
from sphkit.contract.jit import njit

if TYPE_CHECKING:
    from sphkit.contract.scene import SceneSetup, StateView


def _semi_axes_extent(x: np.ndarray) -> tuple[float, float]:
    return 0.5 * float(np.ptp(x[:, 0])), 0.5 * float(np.ptp(x[:, 1]))


def _ellipse_fit(x: np.ndarray, m: np.ndarray) -> tuple[float, float, float]:
    """Semi-axes ``(a, b)`` and the angle of the ``a`` axis from x [rad] of the ellipse with
    the cloud's mass-weighted second moments: a uniform ellipse has variance ``a^2/4``
    along its major axis and ``b^2/4`` along its minor one, so ``a = 2 sqrt(lambda)`` for
    the eigenvalues ``lambda`` of the covariance. ``a`` is the principal axis nearer to x."""
    w = m / m.sum()
    x = x[:, :2]
    d = x - w @ x
    cov = (d * w[:, None]).T @ d
    lam, vec = np.linalg.eigh(cov)
    k = int(np.argmax(np.abs(vec[0])))  # the eigenvector nearer to the x axis
    axis = vec[:, k] if vec[0, k] >= 0.0 else -vec[:, k]
    a = 2.0 * math.sqrt(max(float(lam[k]), 0.0))
    b = 2.0 * math.sqrt(max(float(lam[1 - k]), 0.0))
    return a, b, math.atan2(float(axis[1]), float(axis[0]))


class SemiAxes(Metric):
    r"""Semi-axes of a 2D drop, measured two ways, and their errors against the exact solution.

    **Convention.** Every error is against the analytic (exact) value, never against the
    cloud's own initial state: ``ab_error_* = a b / (a_exact b_exact) - 1`` (for the unit
    drop ``a b - 1``, the measure of Mosqueira et al. 2002, Fig. 1: zero for an
    incompressible drop) and ``a_error_* = a / a_exact - 1``, ``b_error_* = b / b_exact - 1``.
    The report ranks the methods by ``|ab_error_extent|``.

    Two measures of the semi-axes, side by side:

    - *extent* (``a``, ``b``, ``ab``): half the extent of the particle centres,
      ``a = (max x - min x)/2``, ``b = (max y - min y)/2`` (PySPH reports ``max y``);
    - *fit* (``a_fit``, ``b_fit``, ``ab_fit``, ``fit_angle``): the ellipse with the cloud's
      second moments, the principal axes of the mass-weighted covariance
      :math:`C = \sum_i w_i (x_i - x_c)(x_i - x_c)^T`, :math:`w_i = m_i / \sum m`; a
      uniform ellipse has eigenvalues :math:`a^2/4, b^2/4`, so :math:`a = 2\sqrt{\lambda}`.
      It uses every particle, so a single stray particle barely moves it.

    **The initial cloud's offset** is reported apart, as whole-run numbers (``summary``):
    ``ab0_error_extent = a_0 b_0 / R^2 - 1`` and ``ab0_error_fit`` (a random cloud's
    outermost particles lie inside the circle: -1.4 % to -3.9 % by extents for the 1308
    uniformly random particles of seeds 1-8, while the fit scatters by about ±2 %),
    with ``a0``, ``b0``, ``a0_fit``, ``b0_fit``. It is never subtracted from the errors
    above; ``(1 + ab_error_extent) / (1 + ab0_error_extent) - 1`` is the change since t = 0.
    One column divides it out: ``ab_error_fit_rel = (1 + ab_error_fit) / (1 + ab0_error_fit) - 1``,
    the fit's error with the lattice's (or cloud's) mass deficit at t = 0 taken away (a
    lattice clipped to the disk has ``N dx^2 / (pi R^2) - 1`` of -0.13 % to +0.05 % for
    ``nx = 20-160``, which the fit reads as an error from the first step).

    Without an analytic reference only the semi-axes are reported.
    """

    name = "semi_axes"
    description = "Drop semi-axes from extents and from a second-moment ellipse fit; their errors against the exact solution"
    reference = "Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034; Mosqueira et al. (2002), section 5"

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        a, b = _semi_axes_extent(view.x)
        af, bf, angle = _ellipse_fit(view.x, view.m)
        out = {"a": a, "b": b, "ab": a * b, "a_fit": af, "b_fit": bf, "ab_fit": af * bf, "fit_angle": angle}
        reference = setup.reference
        ref = reference(t) if reference is not None else {}
        if reference is not None and "a_exact" in ref and "b_exact" in ref:
            ae, be = ref["a_exact"], ref["b_exact"]
            out.update(
                a_exact=ae,
                b_exact=be,
                ab_error_extent=a * b / (ae * be) - 1.0,
                a_error_extent=a / ae - 1.0,
                b_error_extent=b / be - 1.0,
                ab_error_fit=af * bf / (ae * be) - 1.0,
                a_error_fit=af / ae - 1.0,
                b_error_fit=bf / be - 1.0,
            )
            init = view.initial or view
            af0, bf0, _ = _ellipse_fit(init.x, init.m)
            ref0 = reference(0.0)
            out["ab_error_fit_rel"] = (af * bf / (ae * be)) / (af0 * bf0 / (ref0["a_exact"] * ref0["b_exact"])) - 1.0
        return out

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        a0, b0 = _semi_axes_extent(setup.x)
        af0, bf0, _ = _ellipse_fit(setup.x, setup.m)
        out = {"a0": a0, "b0": b0, "a0_fit": af0, "b0_fit": bf0}
        ref = setup.reference(0.0) if setup.reference is not None else {}
        if "a_exact" in ref and "b_exact" in ref:
            exact = ref["a_exact"] * ref["b_exact"]
            out.update(ab0_error_extent=a0 * b0 / exact - 1.0, ab0_error_fit=af0 * bf0 / exact - 1.0)
        return out


def affine_map(x0: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The least-squares affine map ``x ~ A x0 + c`` of every particle's initial position
    ``x0 [n, dim]`` to its position ``x [n, dim]``: returns ``A [dim, dim]``, ``c [dim]``
    and the non-affine displacements ``x - (A x0 + c)`` ``[n, dim]``."""
    c0, c1 = x0.mean(axis=0), x.mean(axis=0)
    d0, d1 = x0 - c0, x - c1
    # A minimises sum |d1 - A d0|^2: A = (d1^T d0)(d0^T d0)^-1
    A = np.linalg.solve(d0.T @ d0, d0.T @ d1).T
    c = c1 - A @ c0
    return A, c, d1 - d0 @ A.T


class LagrangianMap(Metric):
    r"""The drop measured by its Lagrangian map, independently of how its surface is sampled.

    The least-squares affine map of the initial positions onto the current ones over *all*
    particles, :math:`\mathbf x_i(t) \approx \mathbf A\,\mathbf x_i(0) + \mathbf c`, is the
    discrete counterpart of the exact solution's deformation gradient, which for the
    incompressible drop is :math:`\mathrm{diag}(a/R,\ b/R)`. Every particle weighs the same,
    so one or two lagging tip particles (which set the extents) or the lattice's mass
    deficit at the rim (which offsets the second-moment fit at t = 0) do not set it.

    Columns (errors against the exact solution, as :class:`SemiAxes`):

    - ``map_det`` :math:`\det\mathbf A` and ``a_map``, ``b_map``: the semi-axes
      :math:`R\sigma` from the singular values of :math:`\mathbf A`, each assigned to the
      axis its singular vector is nearer to; ``map_angle`` the rotation of that axis [rad];
    - ``ab_error_map = a_map b_map / (a_exact b_exact) - 1`` (:math:`\det\mathbf A - 1` for
      the unit drop), ``a_error_map``, ``b_error_map``;
    - ``volume_change`` :math:`\sum_i m_i/\rho_i \big/ \sum_i m_i/\rho_i(0) - 1`: the weakly
      compressible drop's own breathing, which the incompressible reference does not have
      and no refinement removes (the compressibility floor of ``ab_error_map``);
    - ``ab_error_map_net = (1 + ab_error_map)/(1 + volume_change) - 1``: the map's area
      change beyond what the continuity density says the fluid's volume did. It is zero for
      the exact weakly compressible solution too, so unlike ``ab_error_map`` it can
      converge to zero with resolution;
    - ``aspect_error_map = (a_map/b_map) / (a_exact/b_exact) - 1``: the shape error, blind to
      an isotropic breathing;
    - ``nonaffine_rms``: the RMS of the non-affine displacement :math:`|\mathbf x_i -
      \mathbf A\mathbf x_i(0) - \mathbf c|` in units of the initial particle spacing.

    ``summarise`` gives, for each error column, its largest absolute value over the recorded
    series (``*_max``) and its RMS over the series rows after t = 0 (``*_rms``): measures
    of the whole window that an oscillation's phase at one output time does not set.
    """

    name = "lagrangian_map"
    description = "Drop semi-axes, area and shape error from the least-squares affine map of all particles; the volume change beside it"
    reference = "Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034 (the affine solution); sphkit's measure"

    #: Error columns that ``summarise`` gives the window maximum and RMS of.
    WINDOW = ("ab_error_map", "ab_error_map_net", "aspect_error_map", "volume_change")

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        init = view.initial or view
        A, _, rest = affine_map(init.x, view.x)
        U, sig, _ = np.linalg.svd(A)
        # the singular value whose left singular vector lies nearer to x is the a axis
        k = int(np.argmax(np.abs(U[0, :2])))
        R = setup.reference(0.0).get("a_exact", 1.0) if setup.reference is not None else 1.0
        a, b = R * float(sig[k]), R * float(sig[1 - k])
        axis = U[:, k] if U[0, k] >= 0.0 else -U[:, k]
        vol0 = float(np.sum(init.m / init.rho))
        vol = float(np.sum(view.m / view.rho))
        dv = vol / vol0 - 1.0
        out = {
            "map_det": float(np.linalg.det(A)),
            "a_map": a,
            "b_map": b,
            "map_angle": math.atan2(float(axis[1]), float(axis[0])),
            "volume_change": dv,
            "nonaffine_rms": float(np.sqrt(np.mean(np.sum(rest * rest, axis=1)))) / setup.spacing,
        }
        ref = setup.reference(t) if setup.reference is not None else {}
        if "a_exact" in ref and "b_exact" in ref:
            ae, be = ref["a_exact"], ref["b_exact"]
            ab = a * b / (ae * be) - 1.0
            out.update(
                ab_error_map=ab,
                a_error_map=a / ae - 1.0,
                b_error_map=b / be - 1.0,
                ab_error_map_net=(1.0 + ab) / (1.0 + dv) - 1.0,
                aspect_error_map=(a / b) / (ae / be) - 1.0,
            )
        return out

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        return window_summary(series, self.WINDOW)


def window_summary(series: list[dict[str, float]], columns: tuple[str, ...]) -> dict[str, float]:
    """``{column}_max``, the largest ``|value|`` over the rows, and ``{column}_rms``, the RMS
    over the rows after ``t = 0``, of each column the rows have."""
    out: dict[str, float] = {}
    for col in columns:
        vals = np.array([r[col] for r in series if col in r and math.isfinite(r[col])], dtype=float)
        later = np.array([r[col] for r in series if col in r and math.isfinite(r[col]) and r.get("t", 1.0) > 0.0], dtype=float)
        if vals.size:
            out[f"{col}_max"] = float(np.max(np.abs(vals)))
        if later.size:
            out[f"{col}_rms"] = float(np.sqrt(np.mean(later * later)))
    return out


class ParticleNoiseParams(ParamsModel):
    support: float = Field(
        3.0, ge=1.5, le=6.0, allow_inf_nan=False, description="radius of the smoothing fit, in particle spacings"
    )


class ParticleNoise(Metric):
    r"""Particle noise: the kinetic energy of the velocity's deviation from its smoothed field,
    as a fraction of the total kinetic energy.

    The smoothed velocity :math:`\bar{\mathbf v}_i` is the value at :math:`\mathbf x_i` of the
    weighted least-squares *linear* fit :math:`\mathbf v_j \approx \bar{\mathbf v}_i +
    \mathbf B_i(\mathbf x_j - \mathbf x_i)` over the particles within ``support`` initial
    spacings (Wendland C2 weights, the particle itself included). A linear fit reproduces
    any affine velocity field exactly, at a free surface too, so the smooth part of a flow
    counts as signal and only what varies on the particle scale counts as noise:

    .. math::
        \text{noise\_fraction} = \frac{\sum_i m_i |\mathbf v_i - \bar{\mathbf v}_i|^2}{\sum_i m_i |\mathbf v_i|^2}.

    The fit runs over the fluid particles (periodic directions wrap, walls are left out).
    A field that curves on the scale of the fit leaves a residual of its own, a fraction of
    its energy proportional to ``(k r)^4`` for a mode of wavenumber ``k`` and
    ``r = support * spacing``: 5.6e-4 of the Taylor-Green vortex's energy at 32 particles per
    side, 3.6e-5 at 64 (the default support), a floor that falls with resolution. A white noise loses about ``(dim + 1)/N`` of its
    energy to the fit (``N`` neighbours), so it is counted nearly whole.
    It is a diagnostic of the short-wavelength instabilities that conserve the total energy
    (so the energy watchdog cannot see them): the run's watchdog flags a case whose noise
    grows past a factor of its early plateau (``run.watchdog.noise_growth``).
    ``summarise`` gives its largest value and its value at the end of the run.
    """

    name = "particle_noise"
    description = "Kinetic energy of the velocity's deviation from its local linear fit, as a fraction of the total"
    reference = "sphkit's diagnostic; the linear fit is moving least squares (Lancaster & Salkauskas 1981, doi:10.1090/S0025-5718-1981-0616367-1)"
    Params = ParticleNoiseParams
    params: ParticleNoiseParams
    examples = ({}, {"support": 2.0})

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        vs = smoothed_velocity(view.x, view.v, setup.spacing * float(self.params.support), setup.periods[: view.dim])
        dev = view.v - vs
        total = float(np.sum(view.m * np.sum(view.v * view.v, axis=1)))
        noise = float(np.sum(view.m * np.sum(dev * dev, axis=1)))
        return {"noise_fraction": noise / total if total > 0.0 else 0.0}

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        vals = [r["noise_fraction"] for r in series if "noise_fraction" in r and math.isfinite(r["noise_fraction"])]
        if not vals:
            return {}
        return {"noise_fraction_max": float(max(vals)), "noise_fraction_end": float(vals[-1])}


@njit
def _fit_moments(
    n: int, pairs: np.ndarray, y: np.ndarray, v: np.ndarray, per: np.ndarray, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """The weighted moments of the local linear fit, summed over each listed pair (both
    ways) and each particle with itself: ``M [n, dim+1, dim+1]`` of the basis ``(1, d/r)``
    and ``rhs [n, dim+1, dim]`` of the basis times the neighbour's velocity, with the
    Wendland C2 weight of ``|d|/r`` and ``d`` the minimum-image separation."""
    dim = y.shape[1]
    k = dim + 1
    M = np.zeros((n, k, k))
    rhs = np.zeros((n, k, dim))
    b = np.empty(k)
    for p in range(pairs.shape[0] * 2 + n):
        if p < 2 * pairs.shape[0]:
            i, j = (pairs[p >> 1, 0], pairs[p >> 1, 1]) if p % 2 == 0 else (pairs[p >> 1, 1], pairs[p >> 1, 0])
        else:
            i = j = p - 2 * pairs.shape[0]
        q2 = 0.0
        b[0] = 1.0
        for c in range(dim):
            d = y[j, c] - y[i, c]
            if per[c] > 0.0:
                d -= per[c] * np.round(d / per[c])
            b[c + 1] = d / radius
            q2 += b[c + 1] * b[c + 1]
        q = np.sqrt(q2)
        if q >= 1.0:
            continue
        w = (1.0 - q) ** 4 * (1.0 + 4.0 * q)
        for a in range(k):
            for e in range(k):
                M[i, a, e] += w * b[a] * b[e]
            for c in range(dim):
                rhs[i, a, c] += w * b[a] * v[j, c]
    return M, rhs


@njit
def _fit_values(M: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """The fitted value at each particle: the first row of ``M^-1 rhs`` (Gaussian
    elimination with partial pivoting). An ill-conditioned fit (too few or collinear
    neighbours: a pivot below 1e-9 of ``M00``, the moments of a full neighbourhood being
    O(M00)) falls back to the weighted mean ``rhs[0] / M00``."""
    n, k, dim = rhs.shape
    out = np.empty((n, dim))
    A = np.empty((k, k + dim))
    for i in range(n):
        for a in range(k):
            for e in range(k):
                A[a, e] = M[i, a, e]
            for c in range(dim):
                A[a, k + c] = rhs[i, a, c]
        ok = True
        for col in range(k):
            piv = col
            for r in range(col + 1, k):
                if abs(A[r, col]) > abs(A[piv, col]):
                    piv = r
            if abs(A[piv, col]) <= 1e-9 * M[i, 0, 0]:
                ok = False
                break
            if piv != col:
                for e in range(k + dim):
                    A[col, e], A[piv, e] = A[piv, e], A[col, e]
            for r in range(col + 1, k):
                f = A[r, col] / A[col, col]
                for e in range(col, k + dim):
                    A[r, e] -= f * A[col, e]
        if not ok:
            for c in range(dim):
                out[i, c] = rhs[i, 0, c] / M[i, 0, 0]
            continue
        for c in range(dim):  # back substitution, down to the constant term
            x = np.empty(k)
            for r in range(k - 1, -1, -1):
                acc = A[r, k + c]
                for e in range(r + 1, k):
                    acc -= A[r, e] * x[e]
                x[r] = acc / A[r, r]
            out[i, c] = x[0]
    return out


def smoothed_velocity(x: np.ndarray, v: np.ndarray, radius: float, periods: tuple[float, ...] = ()) -> np.ndarray:
    """The weighted least-squares linear fit of ``v [n, dim]`` round each particle of
    ``x [n, dim]`` within ``radius`` (Wendland C2 weights), evaluated at the particle.
    Directions with a positive period in ``periods`` wrap (minimum image)."""
    from scipy.spatial import cKDTree  # here: scipy.spatial costs start-up time of every command

    n, dim = x.shape
    per = np.zeros(dim)
    per[: len(periods)] = [float(p) for p in periods[:dim]]
    lo = x.min(axis=0)
    y = x - lo
    span = y.max(axis=0)
    box = np.where(per > 0.0, per, 3.0 * span + 4.0 * radius + 1.0)
    y = np.where(per > 0.0, np.mod(y, np.where(per > 0.0, per, 1.0)), y)
    tree = cKDTree(y, boxsize=box)
    pairs = tree.query_pairs(radius, output_type="ndarray")
    M, rhs = _fit_moments(n, pairs, y, v, per, radius)
    return _fit_values(M, rhs)


class KineticEnergy(Metric):
    """Total kinetic energy ``sum_i m_i |v_i|^2 / 2``."""

    name = "kinetic_energy"
    description = "Total kinetic energy"
    reference = "e.g. Monaghan (2005), Rep. Prog. Phys. 68, 1703, doi:10.1088/0034-4885/68/8/R01"

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        return {"kinetic_energy": 0.5 * float(np.sum(view.m * np.sum(view.v * view.v, axis=1)))}


class Momentum(Metric):
    """Total linear momentum ``sum m v`` (per component) and angular momentum
    ``sum m (x - x_c) x v`` about the initial centre of mass (the z component in 2D)."""

    name = "momentum"
    description = "Total linear and angular momentum"
    reference = "e.g. Bonet & Lok (1999), CMAME 180, 97, doi:10.1016/S0045-7825(99)00051-1"

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        m, x, v = view.m, view.x, view.v
        init = view.initial or view
        c = (init.m @ init.x) / init.m.sum()
        p = m @ v
        out = {f"momentum_{'xyz'[k]}": float(p[k]) for k in range(view.dim)}
        d = x - c
        if view.dim == 2:
            out["angular_momentum"] = float(np.sum(m * (d[:, 0] * v[:, 1] - d[:, 1] * v[:, 0])))
        elif view.dim == 3:
            L = np.sum(m[:, None] * np.cross(d, v), axis=0)
            out.update({f"angular_momentum_{'xyz'[k]}": float(L[k]) for k in range(3)})
        return out


class DensityRange(Metric):
    """Smallest, largest and mean density, relative to the reference density."""

    name = "density_range"
    description = "Density range relative to rho0"
    reference = "e.g. Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034"

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        r = view.rho / setup.rho0
        return {"rho_min": float(r.min()), "rho_max": float(r.max()), "rho_mean": float(r.mean())}


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for cls in (SemiAxes, LagrangianMap, ParticleNoise, KineticEnergy, Momentum, DensityRange):
        registry.add(cls)
