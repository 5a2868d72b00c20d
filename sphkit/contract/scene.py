"""What a scene hands to the simulation, and what a metric reads."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class ReportHints:
    """How the study report should present a scene's results.

    Attributes
    ----------
    primary_error
        The metric column (or ``summarise`` result) that measures a case's error
        (tables, speed-against-error plots).
    alternative_errors
        Other measures of the same error (e.g. the drop's axes from extents and from
        second moments): the report ranks by ``primary_error`` and gives every ranking
        and cheapest-scheme table again by each of these, saying where they differ.
    series
        Figures of time series: ``(title, columns, reference_columns)``; each
        column is plotted per variant, each reference column once, dashed.
    outline
        ``outline(t) -> (x, y)``: a reference curve drawn over particle snapshots
        (e.g. the analytic ellipse), or ``None``.
    convergence
        The measures whose observed order of convergence the report gives when a study
        sweeps the resolution: time-series columns (taken by their absolute value at the
        last output time) or whole-run summary numbers (e.g. an error's maximum over the
        run). The primary and alternative errors are always among them.
    """

    primary_error: str | None = None
    alternative_errors: tuple[str, ...] = ()
    series: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = ()
    #: The time-series column plotted against time beside the initial particles (the
    #: paper's Figure 1); default ``primary_error`` (set it when that is a whole-run summary).
    error_series: str | None = None
    outline: Callable[[float], tuple[np.ndarray, np.ndarray]] | None = None
    convergence: tuple[str, ...] = ()


@dataclass
class Walls:
    """Wall particles a scene declares: positions ``[nw, dim]``, masses and initial
    densities ``[nw]``, their spacing and, optionally, the velocity ``v [nw, dim]``
    each wall particle moves with (a lid or a sliding plate; zero when ``None``).
    The scheme's boundary component decides how they act (as SPH particles, or as
    force markers). Wall particles keep their positions: a velocity is the velocity
    of a wall that slides along itself (a lid, a plate), which the fluid next to it
    sees in every pair term and, with a no-slip wall, in the viscous term."""

    x: np.ndarray
    m: np.ndarray
    rho: np.ndarray
    spacing: float
    v: np.ndarray | None = None
    #: The nearest point of the wall surface (the fluid domain's boundary) to each wall
    #: particle, ``[nw, dim]``, for boundaries that mirror the fluid across the wall
    #: (``generalised_wall`` with ``velocity: no_slip_fit``); ``None`` if the scene does
    #: not know its surface.
    surface: np.ndarray | None = None

    def velocity(self, dim: int) -> np.ndarray:
        """The walls' velocity ``[nw, dim]`` (zeros for walls at rest)."""
        if self.v is None:
            return np.zeros((self.n, dim))
        return np.ascontiguousarray(self.v, dtype=np.float64).reshape(self.n, dim)

    @property
    def n(self) -> int:
        return self.x.shape[0]


@dataclass
class SceneSetup:
    """Initial particles and what else the scene knows.

    Arrays are in the scene's particle order: ``x, v [n, dim]``, ``rho, m [n]``.
    ``spacing`` is the particle spacing the smoothing length is scaled from
    (``h = h_factor * spacing``). ``periods`` gives the box length of periodic
    directions (0 elsewhere); ``bounds`` an optional box the fluid must stay in.
    ``reference(t)`` returns analytic or experimental values for metrics.
    ``walls`` are the scene's wall particles, if it has any (``bounds`` then says
    where the fluid must stay: a particle outside has passed through a wall).
    """

    dim: int
    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    m: np.ndarray
    spacing: float
    rho0: float
    periods: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bounds: tuple[np.ndarray, np.ndarray] | None = None
    reference: Callable[[float], dict[str, float]] | None = None
    default_metrics: tuple[str, ...] = ()
    hints: ReportHints = field(default_factory=ReportHints)
    summary: str = ""
    walls: Walls | None = None
    #: Measured or tabulated reference data (e.g. ``{"T": ..., "Z": ...}``) for metrics' summaries.
    reference_data: dict[str, np.ndarray] = field(default_factory=dict)
    #: An initial *gauge* pressure field ``[n]`` (and ``walls_p`` for the walls): when
    #: given, the initial densities come from the scheme's EOS,
    #: ``rho = eos.density(p + p_background)`` (the EOS's background pressure is added,
    #: since a scene cannot know it), and each mass is scaled by ``rho/rho0`` so that the
    #: particle keeps the volume ``m/rho0``.
    p_init: np.ndarray | None = None
    walls_p: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = self.x.shape[0]
        self.x = np.ascontiguousarray(self.x, dtype=np.float64).reshape(n, self.dim)
        self.v = np.ascontiguousarray(self.v, dtype=np.float64).reshape(n, self.dim)
        self.rho = np.ascontiguousarray(self.rho, dtype=np.float64).reshape(n)
        self.m = np.ascontiguousarray(self.m, dtype=np.float64).reshape(n)

    @property
    def n(self) -> int:
        return self.x.shape[0]


@dataclass(frozen=True)
class StateView:
    """Named copies of the fluid particles' fields, in the scene's original particle order."""

    t: float
    x: np.ndarray
    v: np.ndarray
    rho: np.ndarray
    m: np.ndarray
    p: np.ndarray
    initial: StateView | None = None
    #: Wall particles (when the scheme keeps them as particles): a view of their own.
    walls: StateView | None = None
    #: The scheme's other particle fields by name (those its components add, e.g. an
    #: evolved pressure of a formulation's own), ``[n]`` or ``[n, width]``.
    fields: Mapping[str, np.ndarray] = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.x.shape[0]

    @property
    def dim(self) -> int:
        return self.x.shape[1]
