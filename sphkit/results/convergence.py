r"""Convergence with resolution: observed orders from stored results.

When a study sweeps the particle spacing, the cases of one variant that differ only in
their resolution form a *refinement series*. This module finds those series in the
:class:`~sphkit.run.casedir.CaseResult` records of a study, takes each error measure at
each resolution (the mean of its absolute value over the seeds that completed), and gives

- :func:`observed_orders`: the order between successive resolutions,
  :math:`p_i = \ln(e_i / e_{i+1}) / \ln(\Delta x_i / \Delta x_{i+1})`, coarse to fine;
- :func:`fitted_order`: the least-squares slope of :math:`\ln e` against
  :math:`\ln \Delta x`, with the slope's standard error;
- :func:`verdict`: one sentence, *converges*, *does not converge* or *not monotone*;
- :func:`self_convergence`: for a measure recorded as a time series, the differences
  between successive resolutions, :math:`d_k(t) = Q_k(t) - Q_{k+1}(t)`
  (:func:`series_difference`), their observed orders, the :func:`richardson` estimate of
  the converged value and a verdict, *self-converges* or *does not self-converge*;
- :func:`section`: the report's Markdown section "Convergence with resolution", with a
  log-log figure per measure (:func:`figure`, the only function that needs matplotlib,
  imported when it is called).

**Which cases form a series.** A swept value is taken as the resolution when changing it,
everything else (the variant and every other swept value, seeds set aside) fixed, changes
the particle spacing: a layout's ``dx`` or ``n``, but not its ``kind`` or a time-step
factor. A series is then one variant with one set of the other swept values (the layout
kind, ``scheme.timestep.cfl``, ...); its resolutions are its distinct resolution values,
each with its seeds. A sweep that changes the spacing only together with another value (a
zip of ``dx`` with ``cfl``) has no value that changes it alone, and gives no series.

**The spacing of a case** is the scene's particle spacing as the run records it
(``summary["spacing"]``); for results written before runs recorded it, a swept layout's
``dx``, else :math:`n^{-1/d}` from the particle count (``d`` from ``summary["dim"]``,
default 2), which is proportional to the spacing of a fixed domain and so gives the same
orders.

**Against the exact solution and against itself.** The measures are errors against an
exact reference. When the model differs from the one the reference solves (a weakly
compressible run against the incompressible solution), the error has a floor that no
refinement removes, and the orders against the exact solution say "does not converge"
for a scheme that converges to its own model's solution. The differences between
successive resolutions fall to zero at the scheme's order whatever the model's own error;
the Richardson estimate is then that floor.

The observed order of accuracy follows Roache (1997), "Quantification of uncertainty in
computational fluid dynamics", Annu. Rev. Fluid Mech. 29, 123-160,
doi:10.1146/annurev.fluid.29.1.123.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from sphkit.contract.errors import SphkitError
from sphkit.contract.output import read_table
from sphkit.results.verdicts import coordinates, format_time
from sphkit.study.axes import sweep_leaves

if TYPE_CHECKING:
    from sphkit.run.casedir import CaseResult

__all__ = [
    "SAME_SPACING",
    "STALLED_ORDER",
    "SAME_TIME",
    "SPACING_SOURCES",
    "Difference",
    "Extrapolation",
    "Level",
    "SelfConvergence",
    "SelfLevel",
    "Series",
    "case_spacing",
    "figure",
    "fitted_order",
    "levels",
    "measure_value",
    "observed_orders",
    "read_series",
    "refinement_series",
    "richardson",
    "rises",
    "section",
    "seed_mean_series",
    "self_convergence",
    "self_levels",
    "self_verdict",
    "series_difference",
    "verdict",
]

#: Where a case's spacing came from, best first (see :func:`case_spacing`).
SPACING_SOURCES = ("summary", "sweep dx", "particle count")
#: Relative tolerance within which two spacings are one resolution.
SAME_SPACING = 1e-6


# -- the orders -------------------------------------------------------------------------------


def _checked_spacings(spacings: Iterable[float], what: str) -> list[float]:
    """The spacings, checked to be positive and distinct, largest first; ``what`` names
    the values given per spacing, for the error."""
    dxs = sorted((float(s) for s in spacings), reverse=True)
    for dx in dxs:
        if not (math.isfinite(dx) and dx > 0.0):
            raise SphkitError(f"a particle spacing must be a positive number, found {dx!r}")
    for a, b in zip(dxs, dxs[1:]):
        if math.isclose(a, b, rel_tol=SAME_SPACING):
            raise SphkitError(f"two {what} at the spacing {a:.4g}: give one per resolution (the mean over its seeds)")
    return dxs


def _coarse_to_fine(spacings: Sequence[float], errors: Sequence[float]) -> list[tuple[float, float]]:
    """The ``(spacing, error)`` pairs, checked, largest spacing first."""
    if len(spacings) != len(errors):
        raise SphkitError(f"{len(spacings)} spacings but {len(errors)} errors: give one error per spacing")
    pairs = sorted(zip((float(s) for s in spacings), (float(e) for e in errors), strict=True), reverse=True)
    _checked_spacings(spacings, "errors")
    for dx, e in pairs:
        if not (math.isfinite(e) and e > 0.0):
            raise SphkitError(
                f"an error of {e!r} (at spacing {dx:.4g}) has no logarithm: orders need positive finite |errors|; "
                "leave that resolution out"
            )
    return pairs


def observed_orders(spacings: Sequence[float], errors: Sequence[float]) -> list[float]:
    r"""The observed order between each pair of successive resolutions, coarse to fine.

    .. math::

        p_i = \frac{\ln(e_i / e_{i+1})}{\ln(\Delta x_i / \Delta x_{i+1})},
        \qquad \Delta x_i > \Delta x_{i+1}.

    Parameters
    ----------
    spacings
        Particle spacings ``[n]``, in any order, all distinct.
    errors
        The positive error ``[n]`` at each spacing.

    Returns
    -------
    list of float
        ``n - 1`` orders, the first between the two coarsest resolutions (empty for
        ``n < 2``). An error that grows with refinement gives a negative order.
    """
    pairs = _coarse_to_fine(spacings, errors)
    return [math.log(e0 / e1) / math.log(dx0 / dx1) for (dx0, e0), (dx1, e1) in zip(pairs, pairs[1:])]


def fitted_order(spacings: Sequence[float], errors: Sequence[float]) -> tuple[float, float | None]:
    r"""The least-squares slope of :math:`\ln e` against :math:`\ln \Delta x` and its
    standard error.

    With :math:`x = \ln \Delta x`, :math:`y = \ln e` over ``n`` resolutions,

    .. math::

        p = \frac{\sum (x - \bar x)(y - \bar y)}{\sum (x - \bar x)^2}, \qquad
        \sigma_p = \sqrt{\frac{\sum r^2 / (n - 2)}{\sum (x - \bar x)^2}},

    :math:`r` the residuals of the fitted line. :math:`\sigma_p` is one standard error of
    the slope (about a 68 % interval for normal scatter of :math:`\ln e`).

    Returns
    -------
    (order, stderr)
        ``stderr`` is ``None`` for two resolutions (a line through two points has no
        spread).

    Raises
    ------
    SphkitError
        For fewer than two resolutions, or a spacing or error that is not positive.
    """
    pairs = _coarse_to_fine(spacings, errors)
    n = len(pairs)
    if n < 2:
        raise SphkitError(f"a fitted order needs at least two resolutions, found {n}")
    x = [math.log(dx) for dx, _ in pairs]
    y = [math.log(e) for _, e in pairs]
    xm, ym = math.fsum(x) / n, math.fsum(y) / n
    sxx = math.fsum((a - xm) ** 2 for a in x)
    slope = math.fsum((a - xm) * (b - ym) for a, b in zip(x, y)) / sxx
    if n == 2:
        return slope, None
    residuals = [b - (ym + slope * (a - xm)) for a, b in zip(x, y)]
    return slope, math.sqrt(math.fsum(r * r for r in residuals) / (n - 2) / sxx)


def rises(spacings: Sequence[float], errors: Sequence[float]) -> list[tuple[float, float]]:
    """The successive resolutions ``(coarser, finer)`` between which the error does not fall."""
    pairs = _coarse_to_fine(spacings, errors)
    return [(dx0, dx1) for (dx0, e0), (dx1, e1) in zip(pairs, pairs[1:]) if e1 >= e0]


def _spacing_text(dx: float) -> str:
    return f"{dx:.4g}"


def _order_text(order: float, stderr: float | None) -> str:
    return f"{order:.2f}" + (f" ± {stderr:.2f}" if stderr is not None else "")


#: A fitted order below this, with the error falling at every refinement, is a stall at a
#: floor rather than convergence (halving dx then gains less than 30 %).
STALLED_ORDER = 0.5


def verdict(spacings: Sequence[float], errors: Sequence[float], *, of: str = "error", verb: str = "converge") -> str:
    """What the errors of one series do under refinement, in one sentence.

    - ``converges, order ≈ p`` (``p`` the :func:`fitted_order`, ± its standard error)
      when the error falls at every refinement;
    - ``does not converge`` when the error at the finest resolution is not below the
      one at the coarsest, or the fitted order is not positive;
    - ``not monotone`` otherwise: it falls overall but rises between the resolutions
      named;
    - ``does not converge: it stalls`` when it falls at every refinement but with a fitted
      order below :data:`STALLED_ORDER`: the error has reached a floor of the model (e.g. a
      weakly compressible drop's breathing against the incompressible solution), which the
      self-convergence separates;
    - with fewer than two resolutions, that there is no order.

    ``spacings`` and ``errors`` are those of the completed resolutions only. ``of`` names
    what the errors are and ``verb`` what they do, for the same sentences about other
    quantities: :func:`self_convergence` passes ``of="difference"``,
    ``verb="self-converge"`` ("self-converges, order ≈ 2.00", "does not self-converge").
    """
    if len(spacings) < 2:
        return f"fewer than two completed resolutions ({len(spacings)}): no order"
    pairs = _coarse_to_fine(spacings, errors)
    order, stderr = fitted_order(spacings, errors)
    (dx_coarse, e_coarse), (dx_fine, e_fine) = pairs[0], pairs[-1]
    if e_fine >= e_coarse:
        return (
            f"does not {verb}: the {of} at the finest dx = {_spacing_text(dx_fine)} is not below the one at "
            f"the coarsest dx = {_spacing_text(dx_coarse)}"
        )
    if order <= 0.0:
        return f"does not {verb}: the fitted order {_order_text(order, stderr)} is not positive"
    up = rises(spacings, errors)
    if not up and order < STALLED_ORDER:
        return (
            f"does not {verb}: it stalls near {e_fine:.3g} (fitted order {_order_text(order, stderr)}, below "
            f"{STALLED_ORDER:g}): a floor that refinement does not remove"
        )
    if not up:
        return f"{verb}s, order ≈ {_order_text(order, stderr)}"
    where = " and between ".join(f"dx = {_spacing_text(a)} and {_spacing_text(b)}" for a, b in up)
    return f"not monotone: falls overall (fitted order {_order_text(order, stderr)}) but rises between {where}"


# -- the series -------------------------------------------------------------------------------


def _sweep_values(result: CaseResult) -> dict[str, Any]:
    """The sweep's values by dotted path, seeds left out."""
    return sweep_leaves(coordinates(result))


def _hashable(value: Any) -> Any:
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    return json.dumps(value, sort_keys=True, default=str)


def _number(value: Any) -> float | None:
    if isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value):
        return float(value)
    return None


def case_spacing(result: CaseResult) -> tuple[float, str] | None:
    """The particle spacing of a case and where it came from (one of
    :data:`SPACING_SOURCES`), or ``None`` when the case gives none.

    ``summary["spacing"]`` when the run recorded it, else a ``dx`` among the swept values,
    else ``n_particles ** (-1 / dim)`` with ``dim = summary.get("dim", 2)``.
    """
    recorded = _number(result.summary.get("spacing"))
    if recorded is not None and recorded > 0.0:
        return recorded, "summary"
    for path, value in _sweep_values(result).items():
        dx = _number(value)
        if path.rsplit(".", 1)[-1] == "dx" and dx is not None and dx > 0.0:
            return dx, "sweep dx"
    if result.n_particles > 0:
        dim = _number(result.summary.get("dim")) or 2.0
        return result.n_particles ** (-1.0 / round(dim)), "particle count"
    return None


def _best(spacings: Iterable[tuple[float, str] | None]) -> tuple[list[float], str | None]:
    """The spacings from the best source among those given (:data:`SPACING_SOURCES`), so
    that one resolution or one comparison never mixes two sources."""
    known = [s for s in spacings if s is not None]
    if not known:
        return [], None
    source = min((src for _, src in known), key=SPACING_SOURCES.index)
    return [dx for dx, src in known if src == source], source


def _resolution_paths(values: Sequence[Mapping[str, Any]], variants: Sequence[str], spacing: Sequence[tuple[float, str] | None]) -> set[str]:
    """The swept values that change the spacing with the variant and all other swept
    values (seeds aside) fixed; the arguments are per case."""
    found = set()
    for path in sorted({p for v in values for p in v}):
        groups: dict[Any, list[int]] = {}
        for k, v in enumerate(values):
            if spacing[k] is not None:
                rest = tuple(sorted((p, _hashable(x)) for p, x in v.items() if p != path))
                groups.setdefault((variants[k], rest), []).append(k)
        for members in groups.values():
            _, source = _best(spacing[k] for k in members)
            compared = [(k, s[0]) for k in members if (s := spacing[k]) is not None and s[1] == source]
            dxs = sorted(dx for _, dx in compared)
            changed = len({_hashable(values[k].get(path)) for k, _ in compared}) > 1
            if changed and not math.isclose(dxs[0], dxs[-1], rel_tol=SAME_SPACING):
                found.add(path)
                break
    return found


@dataclass(frozen=True)
class Series:
    """The cases of one variant that differ only in resolution (and seed).

    Attributes
    ----------
    variant
        The scheme variant.
    setting
        The other swept values that the series' cases share, seeds aside, as
        ``(dotted path, value)``: what distinguishes it from the variant's other series.
    resolutions
        ``(spacing, cases)`` per resolution, coarse to fine; ``spacing`` is ``None`` when
        no case of it gives one (listed last).
    sources
        Where the spacings came from (:data:`SPACING_SOURCES`).
    """

    variant: str
    setting: tuple[tuple[str, Any], ...]
    resolutions: tuple[tuple[float | None, tuple[CaseResult, ...]], ...]
    sources: tuple[str, ...] = ()

    @property
    def swept(self) -> bool:
        """Whether the series has at least two distinct spacings."""
        dxs = sorted(dx for dx, _ in self.resolutions if dx is not None)
        return len(dxs) >= 2 and not math.isclose(dxs[0], dxs[-1], rel_tol=SAME_SPACING)


def refinement_series(results: Iterable[CaseResult]) -> list[Series]:
    """The study's results as refinement series (see the module's docstring), in the
    order their variants and settings first appear; a series with a single resolution is
    included (its :attr:`Series.swept` is false)."""
    results = list(results)
    found = [case_spacing(r) for r in results]
    values = [_sweep_values(r) for r in results]
    resolution = _resolution_paths(values, [r.variant for r in results], found)
    grouped: dict[Any, dict[Any, list[int]]] = {}
    settings: dict[Any, tuple[str, tuple[tuple[str, Any], ...]]] = {}
    for k, r in enumerate(results):
        setting = tuple((p, v) for p, v in sorted(values[k].items()) if p not in resolution)
        key = (r.variant, tuple((p, _hashable(v)) for p, v in setting))
        settings.setdefault(key, (r.variant, setting))
        point = tuple(sorted((p, _hashable(v)) for p, v in values[k].items() if p in resolution))
        grouped.setdefault(key, {}).setdefault(point, []).append(k)
    out = []
    for key, points in grouped.items():
        members, sources = [], set()
        for cases in points.values():
            known, source = _best(found[k] for k in cases)
            members.append((statistics.median(known) if known else None, tuple(results[k] for k in cases)))
            sources.add(source)
        members.sort(key=lambda m: (m[0] is None, -(m[0] or 0.0)))
        variant, setting = settings[key]
        out.append(Series(variant, setting, tuple(members), tuple(s for s in SPACING_SOURCES if s in sources)))
    return out


def measure_value(result: CaseResult, name: str) -> tuple[float, float | None] | None:
    """``(|value|, time)`` of the measure ``name`` in a case: a whole-run summary number
    (``time`` ``None``), else the output column at the last output time the case reached;
    ``None`` when the case has neither or the value is not a finite number."""
    whole = _number(result.summary.get(name))
    if whole is not None:
        return abs(whole), None
    if not result.outputs:
        return None
    last = max(result.outputs, key=float)
    value = _number(result.outputs[last].get(name))
    return (abs(value), float(last)) if value is not None else None


@dataclass(frozen=True)
class Level:
    """One measure at one resolution of a series.

    Attributes
    ----------
    spacing
        The resolution's particle spacing (``None`` if unknown).
    particles
        The particle counts of its cases.
    error
        Mean ``|measure|`` over the completed cases that have it; ``None`` when none has.
    used
        How many cases the mean is over.
    cases
        How many cases (seeds) the resolution has.
    not_completed
        The statuses of the cases that did not complete, with their counts.
    times
        The output times the values were taken at (empty for a whole-run number).
    """

    spacing: float | None
    particles: tuple[int, ...]
    error: float | None
    used: int
    cases: int
    not_completed: tuple[tuple[str, int], ...]
    times: tuple[float, ...]

    @property
    def in_orders(self) -> bool:
        """Whether the level has a spacing and a positive error, so it enters the orders."""
        return self.spacing is not None and self.error is not None and self.error > 0.0


def _not_completed(cases: Iterable[CaseResult]) -> tuple[tuple[str, int], ...]:
    """The statuses of the cases that did not complete, with their counts."""
    statuses: dict[str, int] = {}
    for c in cases:
        if c.status != "completed":
            statuses[c.status] = statuses.get(c.status, 0) + 1
    return tuple(sorted(statuses.items()))


def levels(series: Series, name: str) -> list[Level]:
    """The measure ``name`` at each resolution of ``series``, coarse to fine; a case that
    did not complete is counted at its resolution but not in its mean."""
    out = []
    for dx, cases in series.resolutions:
        values = [v for c in cases if c.status == "completed" and (v := measure_value(c, name)) is not None]
        out.append(
            Level(
                spacing=dx,
                particles=tuple(sorted({c.n_particles for c in cases if c.n_particles > 0})),
                error=math.fsum(v for v, _ in values) / len(values) if values else None,
                used=len(values),
                cases=len(cases),
                not_completed=_not_completed(cases),
                times=tuple(sorted({t for _, t in values if t is not None})),
            )
        )
    return out


# -- self-convergence -------------------------------------------------------------------------

#: Relative tolerance (of the later end time) within which a time counts as inside another
#: series' time range, and two output times are one.
SAME_TIME = 1e-9


def _clean(t: ArrayLike, q: ArrayLike, what: str) -> tuple[np.ndarray, np.ndarray]:
    """The rows of a time series with ``t > 0`` and both numbers finite, by increasing
    ``t``, each time once (its first row)."""
    times = np.asarray(t, dtype=float).ravel()
    values = np.asarray(q, dtype=float).ravel()
    if times.shape != values.shape:
        raise SphkitError(f"the {what} series has {times.size} times but {values.size} values: give one value per time")
    keep = np.isfinite(times) & np.isfinite(values) & (times > 0.0)
    times, first = np.unique(times[keep], return_index=True)
    return times, values[keep][first]


def _inside(times: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Which of ``times`` lie in the range of ``t`` (to :data:`SAME_TIME`)."""
    if not times.size or not t.size:
        return np.zeros(times.size, dtype=bool)
    tol = SAME_TIME * max(abs(float(times[-1])), abs(float(t[-1])))
    return (times >= t[0] - tol) & (times <= t[-1] + tol)


def series_difference(t_coarse: ArrayLike, q_coarse: ArrayLike, t_fine: ArrayLike, q_fine: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    r"""The signed difference of a coarser and a finer resolution's time series of one
    quantity, at the coarser series' times.

    .. math::

        d(t_j) = Q_\mathrm{coarse}(t_j) - \tilde Q_\mathrm{fine}(t_j),

    :math:`\tilde Q_\mathrm{fine}` the finer series interpolated linearly between its rows
    (the rows of two resolutions fall at slightly different times). Only the times
    :math:`t_j` of the coarser series inside the finer one's time range count (to a
    relative :data:`SAME_TIME`, for an end time that differs by round-off); rows at
    ``t <= 0`` (the initial state) and rows with a value that is not finite are left
    out of both series.

    Parameters
    ----------
    t_coarse, q_coarse
        Times and values ``[n]`` of the coarser resolution, in any order.
    t_fine, q_fine
        Times and values ``[m]`` of the finer resolution.

    Returns
    -------
    (t, d)
        Arrays ``[k]``, ``k <= n``, by increasing ``t``; empty when the series do not
        overlap.

    Raises
    ------
    SphkitError
        When a series has not one value per time.
    """
    tc, qc = _clean(t_coarse, q_coarse, "coarse")
    tf, qf = _clean(t_fine, q_fine, "fine")
    inside = _inside(tc, tf)
    t = tc[inside]
    return t, (qc[inside] - np.interp(t, tf, qf) if t.size else np.empty(0))


def seed_mean_series(series: Sequence[tuple[ArrayLike, ArrayLike]]) -> tuple[np.ndarray, np.ndarray]:
    """The mean of the time series of one quantity over the seeds of one resolution.

    The mean is taken at the times of the first series (rows at ``t > 0`` with a finite
    value) inside the time range every series covers, the others interpolated linearly
    there (their rows fall at slightly different times). One series is returned as it is,
    cleaned as in :func:`series_difference`.

    Parameters
    ----------
    series
        ``(t, q)`` per seed, arrays of one length each.

    Returns
    -------
    (t, mean)
        Arrays ``[k]``; empty when the series have no time in common.
    """
    if not series:
        raise SphkitError("a seed mean needs at least one series")
    cleaned = [_clean(t, q, f"seed {k + 1}'s") for k, (t, q) in enumerate(series)]
    times = cleaned[0][0]
    keep = np.ones(times.size, dtype=bool)
    for t, _ in cleaned[1:]:
        keep &= _inside(times, t)
    times = times[keep]
    if not times.size:
        return times, np.empty(0)
    return times, np.mean([np.interp(times, t, q) for t, q in cleaned], axis=0)


@dataclass(frozen=True)
class Extrapolation:
    """A Richardson estimate of the converged value (see :func:`richardson`).

    Attributes
    ----------
    value
        The estimate :math:`Q^*`; ``None`` when no extrapolation is made.
    order
        The observed order :math:`p` of the two differences (``None`` when one is 0).
    spacings
        The three spacings it is made from, coarse to fine.
    reason
        Why no extrapolation is made (``""`` when one is).
    time
        The output time of the values (``None`` when not given).
    """

    value: float | None
    order: float | None
    spacings: tuple[float, ...] = ()
    reason: str = ""
    time: float | None = None


def richardson(spacings: Sequence[float], values: Sequence[float]) -> Extrapolation:
    r"""The Richardson estimate of the converged value from the three finest resolutions.

    With the values :math:`Q_c, Q_m, Q_f` at the spacings
    :math:`\Delta x_c > \Delta x_m > \Delta x_f`, :math:`r = \Delta x_m / \Delta x_f`,

    .. math::

        p = \frac{\ln\left|(Q_c - Q_m) / (Q_m - Q_f)\right|}{\ln r}, \qquad
        Q^* = Q_f + \frac{Q_f - Q_m}{r^p - 1},

    exact for :math:`Q_h = Q^* + C h^p` and a constant refinement ratio
    :math:`\Delta x_c / \Delta x_m = r`. For ratios that differ, :math:`p` is the
    approximation with the ratio of the finer pair (the exact order of the power law then
    solves a transcendental equation, Roache 1997). The extrapolation assumes monotone
    convergence: none is made when a difference is 0, when the two differences have
    opposite signs (oscillatory convergence) or when :math:`p` is not positive, and
    :attr:`Extrapolation.reason` says which.

    L. F. Richardson (1911), "The approximate arithmetical solution by finite differences
    of physical problems involving differential equations", Phil. Trans. R. Soc. A 210,
    307-357, doi:10.1098/rsta.1911.0009.

    Parameters
    ----------
    spacings
        Particle spacings ``[n]``, ``n >= 3``, in any order, all distinct; the three
        smallest are used.
    values
        The signed value ``[n]`` at each spacing (a seed mean).

    Raises
    ------
    SphkitError
        For fewer than three resolutions, or a spacing or value that is not a finite
        number (or a spacing that is not positive, or two equal).
    """
    if len(spacings) != len(values):
        raise SphkitError(f"{len(spacings)} spacings but {len(values)} values: give one value per spacing")
    if len(spacings) < 3:
        raise SphkitError(f"a Richardson estimate needs three resolutions, found {len(spacings)}")
    if not all(math.isfinite(float(v)) for v in values):
        raise SphkitError(f"the values {list(values)!r} are not all finite numbers")
    dx_c, dx_m, dx_f = _checked_spacings(spacings, "values")[-3:]
    by_dx = dict(zip((float(s) for s in spacings), (float(v) for v in values), strict=True))
    q_c, q_m, q_f = by_dx[dx_c], by_dx[dx_m], by_dx[dx_f]
    used = (dx_c, dx_m, dx_f)
    d_coarse, d_fine = q_c - q_m, q_m - q_f
    if d_coarse == 0.0 or d_fine == 0.0:
        return Extrapolation(None, None, used, "a difference between the three finest resolutions is exactly 0, so no order")
    r = dx_m / dx_f
    p = math.log(abs(d_coarse / d_fine)) / math.log(r)
    if d_coarse * d_fine < 0.0:
        return Extrapolation(None, p, used, "the differences change sign (oscillatory convergence)")
    if p <= 0.0:
        return Extrapolation(None, p, used, f"the observed order {p:.2f} is not positive")
    return Extrapolation(q_f + (q_f - q_m) / (r**p - 1.0), p, used)


@dataclass(frozen=True)
class Difference:
    r"""The difference of one pair of successive resolutions (see :func:`self_convergence`).

    Attributes
    ----------
    coarse, fine
        The pair's spacings.
    at_end
        :math:`|d|` at ``t_end`` (``None`` when the two have no output time after 0 in
        common).
    t_end
        The last output time both resolutions reached.
    maximum
        :math:`\max_t |d(t)|` over the time series (``None`` when they do not overlap).
    rows
        How many times the series' difference is taken at.
    """

    coarse: float
    fine: float
    at_end: float | None
    t_end: float | None
    maximum: float | None
    rows: int


@dataclass(frozen=True)
class SelfConvergence:
    """What the differences between successive resolutions of one series do.

    Attributes
    ----------
    differences
        One per pair of successive resolutions, coarse to fine.
    orders_at_end, orders_of_maximum
        Per difference, the observed order from the previous difference (``None`` for the
        first, and where either is 0 or missing or, at the end, their times differ), of
        :attr:`Difference.at_end` and :attr:`Difference.maximum`.
    extrapolation
        The :func:`richardson` estimate at the last output time the three finest
        resolutions reached.
    verdict
        One sentence on the maxima (see :func:`self_convergence`).
    """

    differences: tuple[Difference, ...]
    orders_at_end: tuple[float | None, ...]
    orders_of_maximum: tuple[float | None, ...]
    extrapolation: Extrapolation
    verdict: str


def _same_time(a: float, b: float) -> bool:
    return math.isclose(a, b, rel_tol=SAME_TIME, abs_tol=0.0)


def _same_end(a: Difference, b: Difference) -> bool:
    return a.t_end is not None and b.t_end is not None and _same_time(a.t_end, b.t_end)


def _at(values: Mapping[float, float], t: float) -> float:
    return next(v for s, v in values.items() if _same_time(s, t))


def _last_common(outputs: Sequence[Mapping[float, float]]) -> float | None:
    """The last output time after 0 that every mapping has."""
    common = [t for t in outputs[0] if t > 0.0 and all(any(_same_time(t, s) for s in other) for other in outputs[1:])]
    return max(common) if common else None


def _orders_between(diffs: Sequence[Difference], value: Callable[[Difference], float | None], same_end: bool) -> tuple[float | None, ...]:
    """The observed order of each difference from the previous positive one."""
    out: list[float | None] = [None] * len(diffs)
    previous: Difference | None = None
    for k, d in enumerate(diffs):
        v = value(d)
        if v is None or v <= 0.0:
            continue
        before = value(previous) if previous is not None else None
        if previous is not None and before is not None and (not same_end or _same_end(previous, d)):
            out[k] = observed_orders([previous.fine, d.fine], [before, v])[0]
        previous = d
    return tuple(out)


def self_verdict(spacings: Sequence[float], differences: Sequence[float]) -> str:
    """The :func:`verdict` of the differences between successive resolutions, each
    placed at the finer spacing of its pair: "self-converges, order ≈ p", "does not
    self-converge: ...", "not monotone: ..."; with fewer than two positive differences,
    that there is no order."""
    used = [(dx, d) for dx, d in zip(spacings, differences, strict=True) if d > 0.0]
    if len(used) < 2:
        return f"fewer than two nonzero differences between successive resolutions ({len(used)}): no order"
    return verdict([dx for dx, _ in used], [d for _, d in used], of="difference", verb="self-converge")


def self_convergence(
    spacings: Sequence[float],
    series: Sequence[tuple[ArrayLike, ArrayLike]],
    outputs: Sequence[Mapping[float, float]],
) -> SelfConvergence:
    r"""The differences between successive resolutions of one quantity, their orders,
    the Richardson estimate of its converged value and a verdict.

    For each pair of successive resolutions, coarse :math:`k` and fine :math:`k + 1`,
    :math:`d_k(t) = Q_k(t) - Q_{k+1}(t)` (:func:`series_difference`), taken twice:
    :math:`|d_k|` at the last output time both reached, from ``outputs``, and
    :math:`\max_t |d_k(t)|` over the time series. Whatever the model's own error (a
    weakly compressible run's difference from the incompressible solution), the
    differences fall to zero at the scheme's order for a scheme that converges (Roache
    1997). The observed order between successive differences is

    .. math::

        p_k = \frac{\ln(d_k / d_{k+1})}{\ln(\Delta x_{k+1} / \Delta x_{k+2})},

    i.e. :func:`observed_orders` with each difference placed at the finer spacing of its
    pair: exact for :math:`Q_h = Q^* + C h^p` and a constant refinement ratio, and for
    ratios that differ the approximation with the ratio of the finer pair (as in
    :func:`richardson`). The verdict (:func:`self_verdict`) is on the maxima over time,
    which a difference that happens to cross zero at the last output does not fool.

    Parameters
    ----------
    spacings
        Particle spacings ``[n]``, in any order, all distinct.
    series
        ``(t, Q)`` per spacing: the signed time series (a seed mean).
    outputs
        The signed values by output time, per spacing (a seed mean).

    Returns
    -------
    SelfConvergence
        ``n - 1`` differences, coarse to fine.
    """
    if not len(spacings) == len(series) == len(outputs):
        raise SphkitError(f"{len(spacings)} spacings, {len(series)} series and {len(outputs)} output sets: give one of each per resolution")
    order = _checked_spacings(spacings, "series")
    at = {float(dx): k for k, dx in enumerate(spacings)}
    diffs = []
    for a, b in zip(order, order[1:]):
        ka, kb = at[a], at[b]
        t, d = series_difference(*series[ka], *series[kb])
        t_end = _last_common([outputs[ka], outputs[kb]])
        at_end = abs(_at(outputs[ka], t_end) - _at(outputs[kb], t_end)) if t_end is not None else None
        diffs.append(Difference(a, b, at_end, t_end, float(np.max(np.abs(d))) if d.size else None, int(t.size)))
    if len(order) < 3:
        extrapolation = Extrapolation(None, None, tuple(order), f"fewer than three resolutions ({len(order)})")
    else:
        finest = [at[dx] for dx in order[-3:]]
        t_end = _last_common([outputs[k] for k in finest])
        if t_end is None:
            extrapolation = Extrapolation(None, None, tuple(order[-3:]), "the three finest resolutions have no output time in common")
        else:
            extrapolation = replace(richardson(order[-3:], [_at(outputs[k], t_end) for k in finest]), time=t_end)
    maxima = [(d.fine, d.maximum) for d in diffs if d.maximum is not None]
    return SelfConvergence(
        differences=tuple(diffs),
        orders_at_end=_orders_between(diffs, lambda d: d.at_end, same_end=True),
        orders_of_maximum=_orders_between(diffs, lambda d: d.maximum, same_end=False),
        extrapolation=extrapolation,
        verdict=self_verdict([dx for dx, _ in maxima], [m for _, m in maxima]),
    )


def read_series(result: CaseResult) -> Any | None:
    """A case's ``series.csv`` as a DataFrame (:func:`sphkit.contract.output.read_table`);
    ``None`` when it has none or it cannot be read."""
    path = Path(result.directory) / "series.csv"
    if not path.is_file():
        return None
    try:
        return read_table(path)
    except (OSError, ValueError):
        return None


def _column(table: Any | None, name: str) -> tuple[np.ndarray, np.ndarray] | None:
    """The ``(t, name)`` columns of a series table, ``None`` when it has not both as numbers."""
    if table is None or "t" not in table.columns or name not in table.columns:
        return None
    try:
        return table["t"].to_numpy(dtype=float), table[name].to_numpy(dtype=float)
    except (TypeError, ValueError):
        return None


@dataclass(frozen=True, eq=False)
class SelfLevel:
    """One resolution of a series, for the self-convergence of one measure.

    Attributes
    ----------
    spacing
        The resolution's particle spacing (``None`` if unknown).
    cases
        How many cases (seeds) the resolution has.
    series
        The seed mean ``(t, Q)`` of the signed time series (:func:`seed_mean_series`);
        ``None`` when the resolution is left out.
    outputs
        ``(time, Q)``: the seed mean of the signed value at each output time every seed
        has.
    left_out
        Why the resolution is left out of the differences (``""`` when it is in them).
    """

    spacing: float | None
    cases: int
    series: tuple[np.ndarray, np.ndarray] | None
    outputs: tuple[tuple[float, float], ...]
    left_out: str


def _signed_outputs(result: CaseResult, name: str) -> dict[float, float]:
    found = ((float(t), _number(row.get(name))) for t, row in result.outputs.items())
    return {t: v for t, v in found if v is not None}


def self_levels(series: Series, name: str, read: Callable[[CaseResult], Any | None] = read_series) -> list[SelfLevel]:
    """The measure ``name`` at each resolution of ``series``, coarse to fine, as
    :func:`self_convergence` takes it: the seed means of the signed time series (from
    ``read``, a case's ``series.csv`` by default) and output values. A resolution with a
    case that did not complete, without a spacing, or with a case whose series lacks the
    column, is left out (:attr:`SelfLevel.left_out` says why)."""
    out = []
    for dx, cases in series.resolutions:
        stopped = _not_completed(cases)
        mean: tuple[np.ndarray, np.ndarray] | None = None
        outputs: tuple[tuple[float, float], ...] = ()
        if dx is None:
            why = "no particle spacing"
        elif stopped:
            why = _completed_text(len(cases), stopped)
        else:
            columns = [_column(read(c), name) for c in cases]
            missing = sum(col is None for col in columns)
            mean = seed_mean_series([col for col in columns if col is not None]) if not missing else None
            if missing:
                why = f"no time series of {name} in {missing} of {len(cases)} cases"
            elif mean is not None and not mean[0].size:
                why = "no time after 0 that all seeds' series cover"
            else:
                why = ""
            values = [_signed_outputs(c, name) for c in cases]
            common = sorted(t for t in values[0] if all(any(_same_time(t, s) for s in v) for v in values[1:]))
            outputs = tuple((t, math.fsum(_at(v, t) for v in values) / len(values)) for t in common)
        out.append(SelfLevel(dx, len(cases), mean if not why else None, outputs, why))
    return out


# -- the report's section ---------------------------------------------------------------------


def _setting_names(series: Sequence[Series]) -> list[str]:
    """The setting paths whose values differ between the series (the rest says nothing)."""
    paths = sorted({p for s in series for p, _ in s.setting})
    return [p for p in paths if len({_hashable(dict(s.setting).get(p)) for s in series}) > 1]


def _series_label(s: Series, names: Sequence[str]) -> str:
    setting = dict(s.setting)
    parts = [f"{p} = {setting[p]}" for p in names if p in setting]
    return s.variant + (f" ({', '.join(parts)})" if parts else "")


def _when(lv_times: Iterable[float]) -> str:
    times = sorted(set(lv_times))
    if not times:
        return "over the whole run (a summary number)"
    if len(times) == 1:
        return f"at t = {format_time(times[0])}"
    return "at the last output time each case reached (" + ", ".join(format_time(t) for t in times) + ")"


def _completed_text(cases: int, not_completed: Sequence[tuple[str, int]]) -> str:
    others = ", ".join(f"{k} {s}" for s, k in not_completed)
    return f"{cases - sum(k for _, k in not_completed)} of {cases} completed ({others})"


def _cases_text(lv: Level) -> str:
    return _completed_text(lv.cases, lv.not_completed) if lv.not_completed else str(lv.cases)


def _error_text(lv: Level, number: Callable[[float], str]) -> str:
    if lv.error is not None:
        return number(lv.error) + (f" (mean of {lv.used})" if lv.used > 1 else "")
    if lv.not_completed and lv.used == 0 and sum(k for _, k in lv.not_completed) == lv.cases:
        return "/".join(s for s, _ in lv.not_completed)
    return "—"


def _slug(name: str) -> str:
    keep = "".join(ch if ch.isalnum() else "_" for ch in name.lower())
    return "_".join(p for p in keep.split("_") if p)[:40] or "measure"


def _spacing_unit(series: Sequence[Series]) -> tuple[str, str]:
    """The spacing's column header and the sentence saying where it came from."""
    sources = {src for s in series for src in s.sources}
    said = {
        "summary": "the scene's particle spacing as each run recorded it",
        "sweep dx": "the swept layout's dx",
        "particle count": "n^(-1/d) from the particle count n (no unit; proportional to the spacing, so the orders are the same)",
    }
    text = "; ".join(said[src] for src in SPACING_SOURCES if src in sources)
    if "particle count" not in sources:
        return "dx [m]", text
    return ("n^(-1/d)" if sources == {"particle count"} else "dx [m] or n^(-1/d)"), text


def _particles_text(lv: Level) -> str:
    if not lv.particles:
        return "—"
    lo, hi = lv.particles[0], lv.particles[-1]
    return str(lo) if lo == hi else f"{lo} to {hi}"


def _in_orders(lvs: Sequence[Level]) -> tuple[list[float], list[float]]:
    """The spacings and errors of the levels that enter the orders."""
    used = [(lv.spacing, lv.error) for lv in lvs if lv.in_orders]
    return [dx for dx, _ in used if dx is not None], [e for _, e in used if e is not None]


def _self_convergence_lines(
    swept: Sequence[Series],
    name: str,
    head: str,
    names: Sequence[str],
    number: Callable[[float], str],
    read: Callable[[CaseResult], Any | None],
) -> list[str]:
    """The self-convergence table of one measure (no lines for a whole-run summary number
    or a measure no case has a time series of)."""
    cases = [c for s in swept for _, members in s.resolutions for c in members]
    if any(_number(c.summary.get(name)) is not None for c in cases):
        return []  # a whole-run number: no time series to difference
    table = [(s, self_levels(s, name, read)) for s in swept]
    if not any(lv.series is not None for _, lvs in table for lv in lvs):
        return []
    studies = []
    for s, lvs in table:
        used = [lv for lv in lvs if lv.series is not None and lv.spacing is not None]
        found = (
            self_convergence([lv.spacing for lv in used if lv.spacing is not None], [lv.series for lv in used if lv.series is not None], [dict(lv.outputs) for lv in used])
            if len(used) >= 2
            else None
        )
        studies.append((s, lvs, used, found))
    ends = {d.t_end for *_, found in studies if found is not None for d in found.differences if d.t_end is not None}
    one_end = next(iter(ends)) if len(ends) == 1 else None
    at_end = f"at t = {format_time(one_end)}" if one_end is not None else "at the last output both reached"
    out = [
        f"#### Self-convergence of {name}",
        "",
        f"Differences between successive resolutions of {name} (the signed values; method in the section's "
        f"introduction), in its units.",
        "",
        f"| series | {head}, coarse → fine | \\|d\\| {at_end} | observed order | largest \\|d\\| over t | observed order |",
        "|---|---|---|---|---|---|",
    ]
    verdicts = []
    for s, lvs, used, found in studies:
        label = _series_label(s, names)
        rows = {}
        if found is not None:
            for d, p_end, p_max in zip(found.differences, found.orders_at_end, found.orders_of_maximum, strict=True):
                end = "—" if d.at_end is None else number(d.at_end) + (f" (t = {format_time(d.t_end)})" if one_end is None and d.t_end is not None else "")
                rows[d.fine] = (
                    f"| {label} | {_spacing_text(d.coarse)} → {_spacing_text(d.fine)} | {end} | {_maybe_order(p_end)} | "
                    f"{number(d.maximum) if d.maximum is not None else '—'} | {_maybe_order(p_max)} |"
                )
        for lv in lvs:
            if lv.left_out:
                where = f"dx = {_spacing_text(lv.spacing)}" if lv.spacing is not None else "a resolution"
                out.append(f"| {label} | {where} left out: {lv.left_out} | — | — | — | — |")
            elif lv.spacing in rows:
                out.append(rows[lv.spacing])
        if found is None:
            estimate, sentence = "no extrapolation: fewer than three resolutions", self_verdict([], [])
        else:
            estimate, sentence = _estimate_text(found.extrapolation, number), found.verdict
        verdicts.append(f"| {label} | {len(used)} | {estimate} | {sentence} |")
    out += ["", f"| series | resolutions in the differences | Richardson estimate of {name} | verdict |", "|---|---|---|---|", *verdicts, ""]
    return out


def _maybe_order(p: float | None) -> str:
    return f"{p:.2f}" if p is not None else "—"


def _estimate_text(e: Extrapolation, number: Callable[[float], str]) -> str:
    if e.value is None or e.order is None:
        return f"no extrapolation: {e.reason}"
    when = f" at t = {format_time(e.time)}" if e.time is not None else ""
    return f"{number(e.value)}{when} (p = {e.order:.2f}, from dx = {', '.join(_spacing_text(dx) for dx in e.spacings)})"


def _cached(read: Callable[[CaseResult], Any | None]) -> Callable[[CaseResult], Any | None]:
    """``read``, reading each case directory once."""
    seen: dict[Path, Any | None] = {}

    def cached(result: CaseResult) -> Any | None:
        key = Path(result.directory)
        if key not in seen:
            seen[key] = read(result)
        return seen[key]

    return cached


#: How the section's self-convergence tables are made (said once, above the first measure).
SELF_CONVERGENCE_TEXT = (
    "**Self-convergence.** Below each time-series measure: the differences between successive resolutions. They "
    "fall to zero for a scheme that converges, whatever the model's own error (e.g. the weak compressibility's), "
    "which the errors against the exact solution include. For each pair, coarse and fine, d(t) = Q_coarse(t) - "
    "Q_fine(t) of the signed values, the finer time series interpolated linearly onto the coarser one's times over "
    "the time range both cover (t = 0 left out); with several seeds, the difference of the seed means. |d| is "
    "taken at the last output time both reached and as its largest value over the time series. The observed order "
    "between successive differences is p = ln(d_coarser_pair/d_finer_pair) / ln(dx ratio of the finer pair), exact "
    "for a constant refinement ratio; the verdict is on the largest |d|, each difference placed at the finer "
    "spacing of its pair. The Richardson estimate Q* = Q_f + (Q_f - Q_m)/(r^p - 1) (r = dx_m/dx_f) from the three "
    "finest resolutions is the value the measure converges to: for an error against the exact solution, the "
    "model's own error, which no refinement removes. A resolution with a case that did not complete is left out "
    "of the differences."
)


def section(
    results: Iterable[CaseResult],
    measures: Sequence[str],
    figdir: Path,
    number: Callable[[float], str] = lambda v: f"{v:.3g}",
    read: Callable[[CaseResult], Any | None] = read_series,
) -> list[str]:
    """The report's section "Convergence with resolution" (no lines when no series has two
    resolutions).

    For each measure in ``measures`` that some case has: a table of the error at every
    resolution of every series (with its seeds and the observed order from the next coarser
    resolution in the orders), a table of the fitted order and the :func:`verdict` of each
    series, and a log-log figure (:func:`figure`) written into ``figdir``. A case that did
    not complete is shown at its resolution and left out of the orders. Then, for a
    measure that is a time-series column (not a whole-run summary number), the
    self-convergence of each series (:func:`self_convergence`): the differences between
    successive resolutions (each case's ``series.csv``), their orders, the Richardson
    estimate (:func:`richardson`) and a verdict; a resolution with a case that did not
    complete is left out of the differences. ``number`` formats the errors, differences
    and estimates (the report passes its own formatter); ``read`` gives a case's time series
    (default :func:`read_series`; the report passes the tables it has already read).
    """
    swept = [s for s in refinement_series(results) if s.swept]
    if not swept:
        return []
    head, spacing_text = _spacing_unit(swept)
    names = _setting_names(swept)
    read = _cached(read)
    out = [
        "",
        "## Convergence with resolution",
        "",
        f"Resolution is swept: {len(swept)} series (a variant, with the swept values other than the resolution; seeds "
        f"set aside). Spacing dx: {spacing_text}. Per resolution, the error is the mean of |error| over the seeds that "
        "completed; the observed order between successive resolutions is p = ln(e_coarse/e_fine) / "
        "ln(dx_coarse/dx_fine), and the fitted order the least-squares slope of ln e against ln dx, ± one standard "
        "error of the slope (none with two resolutions). A case that did not complete is shown at its resolution "
        "and left out of the orders.",
        "",
    ]
    intro = len(out)
    shown = 0
    for k, name in enumerate(measures, 1):
        table = [(s, levels(s, name)) for s in swept]
        if not any(lv.error is not None for _, lvs in table for lv in lvs):
            continue
        shown += 1
        when = _when(t for _, lvs in table for lv in lvs for t in lv.times)
        out += [
            f"### |{name}| {when}",
            "",
            f"| series | {head} | particles | seeds | \\|{name}\\| | observed order |",
            "|---|---|---|---|---|---|",
        ]
        fits = []
        for s, lvs in table:
            if not any(lv.error is not None or lv.not_completed for lv in lvs):
                continue  # the measure is not in this series' results
            dxs, errs = _in_orders(lvs)
            orders = dict(zip(dxs[1:], observed_orders(dxs, errs)))
            label = _series_label(s, names)
            for lv in lvs:
                order = orders.get(lv.spacing) if lv.in_orders and lv.spacing is not None else None
                out.append(
                    f"| {label} | {_spacing_text(lv.spacing) if lv.spacing is not None else '—'} | {_particles_text(lv)} | "
                    f"{_cases_text(lv)} | {_error_text(lv, number)} | {f'{order:.2f}' if order is not None else '—'} |"
                )
            fitted = _order_text(*fitted_order(dxs, errs)) if len(dxs) >= 2 else "—"
            fits.append(f"| {label} | {len(dxs)} | {fitted} | {verdict(dxs, errs)} |")
        zero = any(lv.error == 0.0 for _, lvs in table for lv in lvs)
        out += ["", "| series | resolutions in the orders | fitted order | verdict |", "|---|---|---|---|", *fits, ""]
        out += [
            "The fitted order is ± one standard error of the slope of ln e against ln dx."
            + (" An error of exactly 0 has no logarithm: that resolution is left out of the orders." if zero else ""),
            "",
        ]
        caption, path = figure(table, name, when, Path(figdir) / f"convergence_{k}_{_slug(name)}.png", names, head)
        if path is not None:
            out += [f"![{caption}](figures/{path.name})", "", f"*{caption}*", ""]
        out += _self_convergence_lines(swept, name, head, names, number, read)
    if not shown:
        listed = ", ".join(measures) if measures else "none: the scene declares no error measure"
        out += [f"No case has any of the measures ({listed}), so no order is given.", ""]
    if any(line.startswith("#### Self-convergence of ") for line in out):
        out[intro:intro] = [SELF_CONVERGENCE_TEXT, ""]
    return out


def figure(
    curves: Sequence[tuple[Series, Sequence[Level]]],
    name: str,
    when: str,
    path: Path,
    setting_names: Sequence[str] = (),
    spacing_head: str = "dx [m]",
) -> tuple[str, Path | None]:
    """The error against particle spacing on log-log axes, written to ``path`` (PNG).

    One line with markers per series (colour by variant, line style and marker by the
    swept values in ``setting_names``), drawn through its :func:`levels` that enter the
    orders; the reference slopes of order 1 and 2 dashed and labelled, from half the
    smallest error at the coarsest spacing; the legend outside the axes. Returns the
    caption and the file (``None`` when there is nothing to draw).
    """
    drawn = [(s, [lv for lv in lvs if lv.in_orders]) for s, lvs in curves]
    drawn = [(s, lvs) for s, lvs in drawn if lvs]
    if not drawn:
        return "", None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cmap = plt.get_cmap("tab10")
    colours = {v: cmap(k % 10) for k, v in enumerate(sorted({s.variant for s, _ in drawn}))}

    def setting_of(s: Series) -> tuple[str, ...]:
        return tuple(str(dict(s.setting).get(p)) for p in setting_names)

    settings = list(dict.fromkeys(setting_of(s) for s, _ in drawn))
    styles = [("-", "o"), ("--", "s"), ("-.", "^"), (":", "D"), ("-", "v"), ("--", "P")]
    from sphkit.results.figures import outside_legend, save_figure

    fig, ax = plt.subplots(figsize=(9.0, 4.6), layout="constrained")
    for s, lvs in drawn:
        line, marker = styles[settings.index(setting_of(s)) % len(styles)]
        dxs, errs = _in_orders(lvs)
        ax.loglog(dxs, errs, line, marker=marker, ms=6, color=colours[s.variant], label=_series_label(s, setting_names))
    points = [(dx, e) for _, lvs in drawn for dx, e in zip(*_in_orders(lvs))]
    lo, hi = min(dx for dx, _ in points), max(dx for dx, _ in points)
    anchor = 0.5 * min(e for dx, e in points if math.isclose(dx, hi, rel_tol=SAME_SPACING))
    for order, grey in ((1, "0.3"), (2, "0.6")):
        ys = [anchor, anchor * (lo / hi) ** order]
        ax.loglog([hi, lo], ys, "--", color=grey, lw=1.0, label=f"order {order} (reference)")
        # labelled inside the axes, at the finest spacing, clear of the tick labels
        ax.annotate(f"order {order}", (lo, ys[1]), textcoords="offset points", xytext=(4, 2), ha="left", fontsize=8, color=grey)
    # the sweep's own spacings as the x ticks (log minor ticks would crowd a factor-8 range)
    from matplotlib.ticker import FixedLocator, NullLocator

    spacings = sorted({dx for dx, _ in points})
    ax.xaxis.set_major_locator(FixedLocator(spacings))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([_spacing_text(dx) for dx in spacings])
    ax.set_xlabel(f"particle spacing {spacing_head}")
    ax.set_ylabel(f"|{name}| [-]")
    ax.set_title(f"|{name}| {when}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    outside_legend(fig, ax)
    save_figure(fig, path)
    return (
        f"Convergence of |{name}| {when}: the mean over the completed seeds against the particle spacing, one line "
        "per series; dashed: reference slopes of order 1 and 2. Resolutions where no case completed are left out "
        "(see the table).",
        path,
    )
