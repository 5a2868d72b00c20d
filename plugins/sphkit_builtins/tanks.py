"""Scenes with walls: the hydrostatic tank and the dam break (Martin & Moyce 1952)."""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from sphkit import ConfigError, ParamsModel, Problem, Registry, hookimpl
from sphkit.contract.components import Metric, Scene
from sphkit.contract.scene import ReportHints, SceneSetup, StateView, Walls


def lattice_block(x0: float, y0: float, width: float, height: float, dx: float) -> np.ndarray:
    """Particles at cell centres of a ``width x height`` block with corner ``(x0, y0)``."""
    nx = max(1, round(width / dx))
    ny = max(1, round(height / dx))
    X, Y = np.meshgrid(x0 + (np.arange(nx) + 0.5) * dx, y0 + (np.arange(ny) + 0.5) * dx, indexing="ij")
    return np.column_stack((X.ravel(), Y.ravel()))


def tank_walls(length: float, height: float, dx: float, layers: int) -> np.ndarray:
    """Wall particles of an open rectangular tank whose inside is ``[0, length] x [0, height]``:
    ``layers`` rows at spacing ``dx`` below the bottom and beside both sides, corners included."""
    nx = round(length / dx)
    ny = round(height / dx)
    pts = []
    for k in range(layers):
        off = (k + 0.5) * dx
        for i in range(-layers, nx + layers):  # bottom rows, under the side walls too
            pts.append(((i + 0.5) * dx, -off))
        for j in range(ny):
            pts.append((-off, (j + 0.5) * dx))
            pts.append((length + off, (j + 0.5) * dx))
    return np.array(pts)


class TankParams(ParamsModel):
    width: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="tank (and water) width [m]")
    depth: float = Field(1.0, gt=0.0, allow_inf_nan=False, description="water depth H [m]")
    dx: float = Field(0.05, gt=0.0, allow_inf_nan=False, description="particle spacing [m]")
    wall_layers: int = Field(3, ge=1, le=8, description="rows of wall particles (3 cover a 2.6 dx support)")
    rho0: float = Field(1000.0, gt=0.0, allow_inf_nan=False, description="density of the water [kg/m^3]")
    g: float = Field(9.81, gt=0.0, allow_inf_nan=False, description="gravity the column is in equilibrium with [m/s^2]")


class HydrostaticTank(Scene):
    """Still water of depth ``H`` in an open tank, started in hydrostatic equilibrium.

    Fluid particles fill ``[0, W] x [0, H]`` on a lattice of spacing ``dx``; the
    tank's walls (sides up to ``1.5 H``, and the bottom) are ``wall_layers``
    rows of wall particles. The initial pressure is ``p = rho0 g (H - y)``
    (fluid and walls; zero for the wall particles above the water); the
    scheme's EOS turns it into densities. The scheme
    must add ``gravity`` with the same ``g``. A correct scheme keeps the water
    still: the report gives the bottom pressure against ``rho0 g H``, the
    pressure profile, the spurious velocities and the drift of the water's
    centre of mass, and any fluid particle found outside the tank stops the run
    as ``unstable``.
    """

    name = "hydrostatic_tank"
    description = "Still water in an open tank: hydrostatic pressure, spurious currents, drift"
    reference = "e.g. Adami, Hu & Adams (2012), J. Comput. Phys. 231, 7057, doi:10.1016/j.jcp.2012.05.005"
    Params = TankParams
    params: TankParams
    dimension = 2

    def estimate_particles(self) -> int:
        return max(1, round(self.params.width / self.params.dx)) * max(1, round(self.params.depth / self.params.dx))

    def build(self) -> SceneSetup:
        p = self.params
        x = lattice_block(0.0, 0.0, p.width, p.depth, p.dx)
        wall_height = 1.5 * p.depth
        w = tank_walls(p.width, wall_height, p.dx, p.wall_layers)
        m = np.full(len(x), p.rho0 * p.dx**2)
        H, rho0, g = p.depth, p.rho0, p.g
        walls = Walls(w, np.full(len(w), p.rho0 * p.dx**2), np.full(len(w), p.rho0), p.dx)

        def reference(t: float) -> dict[str, float]:
            return {"p_bottom_exact": rho0 * g * H, "depth": H, "g": g}

        hints = ReportHints(
            primary_error="p_bottom_error",
            series=(
                ("bottom pressure error against rho0 g H", ("p_bottom_error",), ()),
                ("largest speed / sqrt(g H)", ("v_max",), ()),
                ("drift of the centre of mass [dx]", ("drift",), ()),
                ("density range", ("rho_min", "rho_max"), ()),
            ),
        )
        return SceneSetup(
            dim=2,
            x=x,
            v=np.zeros_like(x),
            rho=np.full(len(x), p.rho0),
            m=m,
            spacing=p.dx,
            rho0=p.rho0,
            bounds=(np.array([0.0, 0.0]), np.array([p.width, 10.0 * H])),
            reference=reference,
            default_metrics=("hydrostatic", "density_range", "particle_noise"),
            hints=hints,
            summary=f"{len(x)} fluid and {len(w)} wall particles, dx = {p.dx:g} m, depth {H:g} m",
            walls=walls,
            p_init=rho0 * g * (H - x[:, 1]),
            walls_p=rho0 * g * np.clip(H - w[:, 1], 0.0, None),  # no suction above the water
        )


class HydrostaticMetricParams(ParamsModel):
    settle_time: float = Field(
        0.5, ge=0.0, allow_inf_nan=False, description="the summary judges the rows from this time on [s]"
    )


class HydrostaticMetric(Metric):
    """Pressure profile, spurious velocities and drift of water at rest.

    - ``p_bottom_error``: the pressure extrapolated to the bottom by a
      least-squares line through ``p(y)`` of the fluid particles (the top two
      rows left out), against ``rho0 g H``;
    - ``p_slope_error``: that line's slope against ``-rho0 g``;
    - ``p_profile_rms``: rms deviation of the particle pressures from
      ``rho0 g (H - y)``, relative to ``rho0 g H``;
    - ``v_max``, ``v_rms``: spurious speeds relative to ``sqrt(g H)``;
    - ``drift``: vertical displacement of the centre of mass since ``t = 0``, in units of ``dx``;
    - ``lost``: fluid particles outside the tank (``setup.bounds``): through a wall.
      The watchdog stops a run at the first one, so a completed run reports 0;
    - ``surface_rise``: the highest fluid particle against the initial top row, in ``dx``;
      ``thrown``: fluid particles more than one spacing above the initial top row.

    The summary judges the run after the start-up (``settle_time``): the range of
    ``p_bottom_error`` over the rows from then on (``p_bottom_error_min``,
    ``p_bottom_error_max``, ``p_bottom_error_worst``: the largest magnitude), the largest
    ``v_max`` (``v_max_late``) and the most particles thrown at any time (``thrown_max``).
    """

    name = "hydrostatic"
    description = "Hydrostatic pressure (bottom value, slope, profile), spurious speeds, drift, particles thrown"
    reference = "e.g. Adami, Hu & Adams (2012), J. Comput. Phys. 231, 7057, doi:10.1016/j.jcp.2012.05.005"
    Params = HydrostaticMetricParams
    params: HydrostaticMetricParams

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        late = [r for r in series if r["t"] >= self.params.settle_time - 1e-12]
        if not late:
            return {}
        errors = np.array([r["p_bottom_error"] for r in late], dtype=float)
        return {
            "p_bottom_error_min": float(errors.min()),
            "p_bottom_error_max": float(errors.max()),
            "p_bottom_error_worst": float(errors[np.argmax(np.abs(errors))]),
            "v_max_late": float(max(r["v_max"] for r in late)),
            "thrown_max": float(max(r["thrown"] for r in series)),
            "surface_rise_max": float(max(r["surface_rise"] for r in series)),
        }

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        assert setup.reference is not None  # the scenes of this metric have one
        ref = setup.reference(0.0)
        pb, H, g = ref["p_bottom_exact"], ref["depth"], ref["g"]
        rho0 = setup.rho0
        y, p = view.x[:, 1], view.p
        below = y < H - 2.0 * setup.spacing
        A = np.column_stack((np.ones(below.sum()), y[below]))
        (a, b), *_ = np.linalg.lstsq(A, p[below], rcond=None)
        speed = np.linalg.norm(view.v, axis=1)
        init = view.initial or view
        drift = (np.average(y, weights=view.m) - np.average(init.x[:, 1], weights=init.m)) / setup.spacing
        top0 = float(init.x[:, 1].max())
        return {
            "p_bottom": float(a),
            "p_bottom_error": float(a / pb - 1.0),
            "p_slope_error": float(-b / (rho0 * g) - 1.0),
            "p_profile_rms": float(np.sqrt(np.mean((p - rho0 * g * (H - y)) ** 2)) / pb),
            "v_max": float(speed.max() / math.sqrt(g * H)),
            "v_rms": float(np.sqrt(np.mean(speed**2)) / math.sqrt(g * H)),
            "drift": float(drift),
            "lost": float(_count_outside(view.x, setup.bounds)),
            "surface_rise": float((y.max() - top0) / setup.spacing),
            "thrown": float(np.count_nonzero(y > top0 + setup.spacing)),
        }


def _count_outside(x: np.ndarray, bounds: tuple[np.ndarray, np.ndarray] | None) -> int:
    if bounds is None:
        return 0
    lower, upper = bounds
    return int(np.count_nonzero(np.any((x < lower) | (x > upper), axis=1)))


#: Martin & Moyce's surge-front data for a column twice as high as wide, shipped with the package.
MARTIN_MOYCE_CSV = Path(__file__).with_name("data") / "martin_moyce_1952_n2_2.csv"


@lru_cache(maxsize=8)
def read_front_data(path: str) -> tuple[np.ndarray, np.ndarray]:
    """``(T, Z)`` from a CSV with a ``T,Z`` header; lines starting with ``#`` are comments.

    Raises :class:`~sphkit.contract.errors.ConfigError` naming the file if it cannot be read
    or holds fewer than two points in increasing ``T``.
    """

    def bad(message: str, found: str) -> ConfigError:
        return ConfigError(
            [
                Problem(
                    f"surge-front data {path}: {message}",
                    path=("scene", "data"),
                    expected="a CSV file with a 'T,Z' header, '#' comment lines and two or more rows in increasing T",
                    found=found,
                )
            ]
        )

    limit = 1 << 20  # a table of measured points, not a data set
    try:
        if not Path(path).is_file():
            raise bad("is not a regular file", "a device, a directory or nothing" if Path(path).exists() else "no such file")
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
        if len(raw) > limit:
            raise bad(f"is larger than {limit >> 20} MiB", f"{Path(path).stat().st_size} bytes")
        lines = [ln.strip() for ln in raw.decode("utf-8").splitlines()]
    except OSError as exc:
        raise bad("cannot be read", exc.strerror or str(exc)) from None
    except UnicodeDecodeError as exc:
        raise bad("is not UTF-8 text", f"byte {exc.start}") from None
    rows = [ln for ln in lines if ln and not ln.startswith("#")]
    if not rows or [c.strip() for c in rows[0].split(",")][:2] != ["T", "Z"]:
        raise bad("no 'T,Z' header", rows[0] if rows else "an empty file")
    try:
        data = np.array([[float(c) for c in ln.split(",")[:2]] for ln in rows[1:]], dtype=float).reshape(-1, 2)
    except ValueError as exc:
        raise bad("a row is not two numbers", str(exc)) from None
    T, Z = data[:, 0], data[:, 1]
    if len(T) < 2 or not np.all(np.diff(T) > 0) or not np.all(np.isfinite(data)):
        raise bad("needs two or more finite rows in increasing T", f"{len(T)} row(s)")
    T.setflags(write=False)
    Z.setflags(write=False)
    return T, Z


class DamBreakParams(ParamsModel):
    width: float = Field(
        0.05715, gt=0.0, allow_inf_nan=False, description="column width L [m] (Martin & Moyce's a = 2.25 in)"
    )
    height_ratio: float = Field(2.0, gt=0.0, le=10.0, allow_inf_nan=False, description="column height / width (n^2)")
    resolution: int = Field(20, ge=2, le=2000, description="particles across the column width: dx = L / resolution")
    tank_length: float = Field(15.0, gt=1.0, allow_inf_nan=False, description="inside length of the tank, in L")
    wall_height: float = Field(2.5, gt=0.0, allow_inf_nan=False, description="height of the tank's side walls, in L")
    wall_layers: int = Field(3, ge=1, le=8, description="rows of wall particles (dynamic_boundary: 3; repulsive_wall: 1)")
    wall_spacing: float = Field(
        1.0, gt=0.1, le=1.0, allow_inf_nan=False, description="spacing of the wall particles, in dx (markers may be denser)"
    )
    rho0: float = Field(1000.0, gt=0.0, allow_inf_nan=False, description="density of the water [kg/m^3]")
    g: float = Field(9.81, gt=0.0, allow_inf_nan=False, description="gravity (the scheme adds it) [m/s^2]")
    data: str | None = Field(
        None,
        description="CSV of the measured front (header T,Z; '#' comments), a path relative to the working "
        "directory; default: Martin & Moyce (1952), n^2 = 2, shipped with sphkit",
    )


class DamBreak(Scene):
    """Collapse of a water column (dam break) against Martin & Moyce (1952).

    A column of width ``L`` and height ``n^2 L`` (``height_ratio``) stands at the
    left end of an open tank whose inside is ``[0, tank_length L] x [0,
    wall_height L]``; at ``t = 0`` it is released. Fluid particles fill the
    column on a lattice of spacing ``dx = L / resolution``, started with the
    hydrostatic pressure ``rho0 g (n^2 L - y)`` (the scheme's EOS turns it into
    densities; the wall particles under and beside the column get it too). The
    scheme must add ``gravity`` with the same ``g``. The walls are
    ``wall_layers`` rows of wall particles at spacing ``wall_spacing dx``; the
    scheme's boundary decides how they act.

    The reference is the surge front of Martin & Moyce in their variables

    .. math::
        T = t\\sqrt{2g/L},\\qquad Z = x_{front}/L,

    read from ``data`` (by default their Figure 3 for ``n^2 = 2``, ``L = 2.25 in``);
    ``reference(t)`` interpolates it linearly, NaN outside the measured range.
    Output times at the data points' ``t = T sqrt(L / 2g)`` put the front error
    of every data point in the summary. Any fluid particle found outside the
    tank's inside (past a wall) stops the run as ``unstable``.
    """

    name = "dam_break"
    description = "Collapsing water column in a tank: surge front against Martin & Moyce (1952)"
    reference = (
        "Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312, doi:10.1098/rsta.1952.0007; "
        "e.g. Monaghan (1994), J. Comput. Phys. 110, 399, doi:10.1006/jcph.1994.1034"
    )
    Params = DamBreakParams
    params: DamBreakParams
    dimension = 2

    def estimate_particles(self) -> int:
        p = self.params
        return p.resolution * max(1, round(p.height_ratio * p.resolution))

    def build(self) -> SceneSetup:
        p = self.params
        L, g, rho0 = p.width, p.g, p.rho0
        dx = L / p.resolution
        H = p.height_ratio * L
        length, height = p.tank_length * L, p.wall_height * L
        if height < H:
            raise ConfigError(
                [
                    Problem(
                        "the tank's walls are lower than the water column",
                        path=("scene", "wall_height"),
                        expected=f"wall_height >= height_ratio = {p.height_ratio:g}",
                        found=f"{p.wall_height:g}",
                    )
                ]
            )
        T_data, Z_data = read_front_data(str(p.data or MARTIN_MOYCE_CSV))
        x = lattice_block(0.0, 0.0, L, H, dx)
        ws = p.wall_spacing * dx
        w = tank_walls(length, height, ws, p.wall_layers)
        scale = math.sqrt(2.0 * g / L)

        def z_exp(t: float) -> float:
            T = t * scale
            if T < T_data[0] or T > T_data[-1]:
                return math.nan
            return float(np.interp(T, T_data, Z_data))

        def reference(t: float) -> dict[str, float]:
            return {"T": t * scale, "Z_exp": z_exp(t), "width": L}

        def outline(t: float) -> tuple[np.ndarray, np.ndarray]:
            # the tank, and the measured front as a short vertical mark (NaN breaks the line)
            xf = z_exp(t) * L
            return (
                np.array([0.0, 0.0, length, length, np.nan, xf, xf]),
                np.array([height, 0.0, 0.0, height, np.nan, 0.0, 0.5 * L]),
            )

        hints = ReportHints(
            primary_error="front_rel_error_mean",
            error_series="front_error",
            series=(
                ("surge front Z = x_front / L (dashed: Martin & Moyce 1952)", ("Z_front", "Z_front_bulk"), ("Z_exp",)),
                ("front error Z - Z_exp", ("front_error", "front_error_bulk"), ()),
                ("density range", ("rho_min", "rho_max"), ()),
            ),
            outline=outline,
        )
        fluid_p = rho0 * g * (H - x[:, 1])
        # walls beside and under the column carry its hydrostatic pressure, the others none
        under = (w[:, 0] < L) & (w[:, 1] < H)
        walls_p = np.where(under, rho0 * g * np.clip(H - w[:, 1], 0.0, None), 0.0)
        return SceneSetup(
            dim=2,
            x=x,
            v=np.zeros_like(x),
            rho=np.full(len(x), rho0),
            m=np.full(len(x), rho0 * dx * dx),
            spacing=dx,
            rho0=rho0,
            bounds=(np.array([0.0, 0.0]), np.array([length, math.inf])),
            reference=reference,
            default_metrics=("surge_front", "density_range", "particle_noise"),
            hints=hints,
            summary=(
                f"{len(x)} fluid and {len(w)} wall particles, L = {L:g} m, dx = L/{p.resolution}, "
                f"tank {p.tank_length:g} L x {p.wall_height:g} L"
            ),
            walls=Walls(w, np.full(len(w), rho0 * ws * ws), np.full(len(w), rho0), ws),
            p_init=fluid_p,
            walls_p=walls_p,
            reference_data={"T": np.asarray(T_data, float), "Z": np.asarray(Z_data, float)},
        )


class SurgeFrontParams(ParamsModel):
    bulk_neighbours: int = Field(
        3, ge=1, le=20, description="Z_front_bulk: a particle counts if it has this many fluid neighbours ..."
    )
    bulk_radius: float = Field(1.5, gt=0.5, le=5.0, allow_inf_nan=False, description="... within this many dx")
    early_until: float = Field(
        3.0,
        gt=0.0,
        allow_inf_nan=False,
        description="the summary's main errors use the measured points up to this T (the collapsing column, "
        "before the front is a thin film); later points are summarised separately",
    )


class SurgeFront(Metric):
    """Position of the surge front of a dam break against the measured one.

    - ``Z_front``: the water's edge, the largest ``x`` of the fluid particles
      plus half a spacing (a particle stands for the cell ``dx`` wide around
      it), over ``L``: ``Z = 1`` exactly for the initial column at any
      resolution;
    - ``Z_front_bulk``: the same over the particles with at least
      ``bulk_neighbours`` other fluid particles within ``bulk_radius dx``, which
      leaves out isolated droplets ahead of the front;
    - ``T = t sqrt(2g/L)``, ``Z_exp``: the measured front at ``T`` (interpolated;
      NaN outside the data's range);
    - ``front_error = Z_front - Z_exp`` (in units of ``L``), ``front_rel_error =
      front_error / Z_exp``, ``front_error_bulk`` likewise.

    Martin & Moyce measured the leading edge on the floor, which for a front
    along a dry bed is the largest ``x``.
    """

    name = "surge_front"
    description = "Dam-break surge front Z = x_front / L at the water's edge, against the experimental front"
    reference = "Martin & Moyce (1952), Phil. Trans. R. Soc. A 244, 312, doi:10.1098/rsta.1952.0007"
    Params = SurgeFrontParams
    params: SurgeFrontParams

    def summarise(self, series: list[dict[str, Any]], setup: SceneSetup) -> dict[str, float]:
        """Over the measured points the run reached (the simulated front interpolated
        in time at each measured ``T``), split at ``early_until``:

        - ``front_rel_error_mean``: mean of ``|Z_front - Z_exp| / Z_exp`` over the
          points with ``T <= early_until``; ``front_error_mean``/``_max`` the mean
          and largest ``|Z_front - Z_exp|`` there (in ``L``); ``front_bias``: the
          mean of ``(Z_front - Z_exp) / Z_exp`` (positive: ahead of the data);
          ``front_points``: how many;
        - ``front_rel_error_mean_late``, ``front_error_mean_late``,
          ``front_points_late``: the same over the later points.
        """
        data = setup.reference_data
        if "T" not in data or not series:
            return {}
        T = np.array([r["T"] for r in series], dtype=float)
        Z = np.array([r["Z_front"] for r in series], dtype=float)
        reached = data["T"] <= T.max() * (1.0 + 1e-9)
        early = reached & (data["T"] <= self.params.early_until)
        late = reached & ~early
        out: dict[str, float] = {"front_points": int(early.sum()), "front_points_late": int(late.sum())}
        for mask, suffix in ((early, ""), (late, "_late")):
            if not mask.any():
                continue
            z_exp = data["Z"][mask]
            diff = np.interp(data["T"][mask], T, Z) - z_exp
            out[f"front_rel_error_mean{suffix}"] = float(np.mean(np.abs(diff) / z_exp))
            out[f"front_error_mean{suffix}"] = float(np.mean(np.abs(diff)))
            out[f"front_error_max{suffix}"] = float(np.max(np.abs(diff)))
            out[f"front_bias{suffix}"] = float(np.mean(diff / z_exp))
        return out

    def compute(self, view: StateView, setup: SceneSetup, t: float) -> dict[str, float]:
        from scipy.spatial import cKDTree

        assert setup.reference is not None  # the scenes of this metric have one
        ref = setup.reference(t)
        L, z_exp = ref["width"], ref["Z_exp"]
        x = view.x
        edge = 0.5 * setup.spacing
        front = float(x[:, 0].max()) + edge
        k = self.params.bulk_neighbours
        if view.n > k:
            dist, _ = cKDTree(x).query(x, k=k + 1, distance_upper_bound=self.params.bulk_radius * setup.spacing)
            bulk = np.isfinite(dist[:, k])
            front_bulk = float(x[bulk, 0].max()) + edge if bulk.any() else math.nan
        else:
            front_bulk = math.nan
        z, zb = front / L, front_bulk / L
        return {
            "T": ref["T"],
            "Z_front": z,
            "Z_front_bulk": zb,
            "Z_exp": z_exp,
            "front_error": z - z_exp,
            "front_rel_error": (z - z_exp) / z_exp,
            "front_error_bulk": zb - z_exp,
        }


@hookimpl
def sphkit_register(registry: Registry) -> None:
    for cls in (HydrostaticTank, HydrostaticMetric, DamBreak, SurgeFront):
        registry.add(cls)
