"""The cheapest scheme for a given error: error against cost, its Pareto front, and
the cheapest variant below each error tolerance.

Pure functions from summary rows (one mapping per case, e.g. built by the report
from the case results) to :class:`Point` s, the front, a Markdown table and a
matplotlib figure. The error column is a parameter (for the elliptical drop, the
scene's primary error (``ab_error_extent`` for the drop) at the last output time); its absolute value
is used. A point is on the front when no other point is at most as expensive
*and* at most as wrong, one of the two strictly.

A random layout is a sample: one lucky seed must not decide what is cheapest. The table
therefore ranks :class:`Configuration` s, the cases that differ only by their seed (same
variant, layout kind and particle count), by their *worst* seed, and counts a
configuration only when every one of its seeds completed; the mean over the seeds is
given beside it as the alternative ranking.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from sphkit.contract.errors import SphkitError

#: The error tolerances of the cheapest-variant table (1 %, 0.5 %, 0.1 %).
TOLERANCES: tuple[float, ...] = (0.01, 0.005, 0.001)


@dataclass(frozen=True)
class Point:
    """One case on the error-cost plane.

    Attributes
    ----------
    method
        The scheme variant.
    group
        What else distinguishes the case (e.g. the particle layout), shown by the marker.
    particles
        Particle count.
    cost
        Wall time of the run [s].
    error
        ``|error|`` at the measured time.
    case
        The case's identifier.
    """

    method: str
    group: str
    particles: int
    cost: float
    error: float
    case: str = ""


@dataclass(frozen=True)
class Configuration:
    """The cases of one variant, layout kind and particle count: its seeds.

    Attributes
    ----------
    method, group, particles
        As in :class:`Point`.
    cases
        How many cases (seeds) the configuration has, whatever their outcome.
    completed
        How many of them completed with a finite error and cost.
    cost
        Mean stepping time of the completed cases [s] (wall time less compilation).
    error_mean
        Mean ``|error|`` over the completed cases.
    error_worst
        Largest ``|error|`` over the seeds; ``inf`` unless every seed completed.
    """

    method: str
    group: str
    particles: int
    cases: int
    completed: int
    cost: float
    error_mean: float
    error_worst: float

    @property
    def all_completed(self) -> bool:
        return self.completed == self.cases


def configurations(
    rows: Iterable[Mapping[str, Any]],
    error: str,
    cost: str = "wall_time",
    method: str = "variant",
    group: str = "group",
    apart: str = "apart",
) -> list[Configuration]:
    """The rows grouped by (method, group, particles), every row counted as a seed, the
    completed ones (see :func:`points`) giving the cost and the errors. Rows whose
    ``apart`` values differ (e.g. other swept values than their seeds) are never seeds of
    one configuration."""
    rows = list(rows)
    seeds: dict[tuple[str, str, int, str], int] = {}
    for row in rows:
        key = (str(row.get(method, "")), str(row.get(group, "")), int(row.get("particles", 0) or 0), str(row.get(apart, "")))
        seeds[key] = seeds.get(key, 0) + 1
    done: dict[tuple[str, str, int, str], list[Point]] = {}
    for row in rows:
        for p in points([row], error, cost, method, group):
            done.setdefault((p.method, p.group, p.particles, str(row.get(apart, ""))), []).append(p)
    out = []
    for key, n in seeds.items():
        pts = done.get(key, [])
        if pts:
            mean_cost = sum(p.cost for p in pts) / len(pts)
            mean_error = sum(p.error for p in pts) / len(pts)
            worst = max(p.error for p in pts) if len(pts) == n else math.inf
        else:
            mean_cost, mean_error, worst = math.nan, math.nan, math.inf
        out.append(Configuration(key[0], key[1], key[2], n, len(pts), mean_cost, mean_error, worst))
    return out


def cheapest_configuration(configs: Sequence[Configuration], tolerance: float, by: str = "worst") -> Configuration | None:
    """The configuration of least mean cost, all of whose seeds completed, whose worst
    (``by="worst"``) or mean (``by="mean"``) ``|error|`` is below ``tolerance``."""
    if by not in ("worst", "mean"):
        raise ValueError(f"by must be 'worst' or 'mean', not {by!r}")
    below = [c for c in configs if c.all_completed and (c.error_worst if by == "worst" else c.error_mean) < tolerance]
    return min(below, key=lambda c: (c.cost, c.error_worst)) if below else None


def points(
    rows: Iterable[Mapping[str, Any]],
    error: str,
    cost: str = "wall_time",
    method: str = "variant",
    group: str = "group",
) -> list[Point]:
    """The completed rows with a finite, positive cost and a finite error, as points.

    ``rows`` are mappings with the columns ``method``, ``group``, ``particles``,
    ``cost``, ``error`` (names given by the arguments), optionally ``status``
    (rows whose status is not ``completed`` are left out) and ``case``.
    """
    out = []
    for row in rows:
        if row.get("status", "completed") != "completed":
            continue
        c, e = row.get(cost), row.get(error)
        if not isinstance(c, int | float) or not isinstance(e, int | float):
            continue
        if not (math.isfinite(c) and c > 0.0 and math.isfinite(e)):
            continue
        out.append(
            Point(str(row.get(method, "")), str(row.get(group, "")), int(row.get("particles", 0)), float(c), abs(float(e)), str(row.get("case", "")))
        )
    return out


def front(pts: Sequence[Point]) -> list[Point]:
    """The Pareto front of ``pts``, by increasing cost (and decreasing error)."""
    best = math.inf
    out = []
    for p in sorted(pts, key=lambda p: (p.cost, p.error)):
        if p.error < best:
            out.append(p)
            best = p.error
    return out


def cheapest(pts: Sequence[Point], tolerance: float) -> Point | None:
    """The cheapest point whose error is below ``tolerance`` (``None`` if none is)."""
    below = [p for p in pts if p.error < tolerance]
    return min(below, key=lambda p: (p.cost, p.error)) if below else None


def table(configs: Sequence[Configuration], error_name: str, tolerances: Sequence[float] = TOLERANCES) -> list[str]:
    """Markdown lines: for each tolerance, the cheapest configuration that reaches it on
    every seed (the ranking), and the cheapest by the mean over its seeds (the alternative);
    without seeds (one case per configuration), the cheapest case only."""
    if not _seeded(configs):
        lines = [
            f"| to reach \\|{error_name}\\| below | cheapest | layout | particles | stepping time [s] | \\|{error_name}\\| |",
            "|---:|---|---|---:|---:|---:|",
        ]
        for tol in tolerances:
            w = cheapest_configuration(configs, tol, "worst")
            cells = (
                f"{w.method} | {w.group} | {w.particles} | {w.cost:.3g} | {_percent(w.error_worst)}"
                if w is not None
                else f"none of the {len(configs)} configurations | | | |"
            )
            lines.append(f"| {_percent(tol)} | {cells} |")
        return lines
    lines = [
        f"| to reach \\|{error_name}\\| below | cheapest on every seed | layout | particles | seeds | mean stepping time [s] "
        f"| worst \\|{error_name}\\| | cheapest by the mean over seeds | mean stepping time [s] | mean \\|{error_name}\\| |",
        "|---:|---|---|---:|---:|---:|---:|---|---:|---:|",
    ]
    for tol in tolerances:
        w = cheapest_configuration(configs, tol, "worst")
        m = cheapest_configuration(configs, tol, "mean")
        left = (
            f"{w.method} | {w.group} | {w.particles} | {w.cases} | {w.cost:.3g} | {_percent(w.error_worst)}"
            if w is not None
            else f"none of the {len(configs)} configurations | | | | |"
        )
        right = f"{m.method} ({m.group}, {m.particles}) | {m.cost:.3g} | {_percent(m.error_mean)}" if m is not None else "none | |"
        lines.append(f"| {_percent(tol)} | {left} | {right} |")
    return lines


def _seeded(configs: Sequence[Configuration]) -> bool:
    """Whether some configuration has more than one case (seed)."""
    return any(c.cases > 1 for c in configs)


def agreement(configs: Sequence[Configuration], other: Sequence[Configuration], other_name: str, tolerances: Sequence[float] = TOLERANCES) -> str:
    """A sentence: at which tolerances the cheapest configuration on every seed is the same
    by the other measure (``other``, the configurations by ``other_name``) as by the
    ranking's (``configs``), and what it is instead where it is not."""

    def name(c: Configuration | None) -> str:
        return "none" if c is None else f"{c.method} ({c.group}, {c.particles})"

    same, differ = [], []
    for tol in tolerances:
        a, b = name(cheapest_configuration(configs, tol)), name(cheapest_configuration(other, tol))
        if a == b:
            same.append(_percent(tol))
        else:
            differ.append(f"below {_percent(tol)} {b} instead of {a}")
    if not differ:
        return f"By |{other_name}| every answer is the same."
    text = f"By |{other_name}| the answer differs: " + "; ".join(differ) + "."
    return text + (f" The same below {', '.join(same)}." if same else "")


def figure(
    pts: Sequence[Point],
    path: Path,
    error_name: str,
    references: Sequence[Point] = (),
    title: str = "",
) -> Path:
    """Error against wall time, one colour per method and one marker per group (both in
    the legend, beside the axes), the Pareto front as a line; ``references`` (e.g. another
    code's runs) as black crosses. Written to ``path`` (PNG); returns it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sphkit.results.figures import outside_legend, readable_log_ticks, save_figure

    methods = list(dict.fromkeys(p.method for p in pts))
    groups = list(dict.fromkeys(p.group for p in pts))
    cmap = plt.get_cmap("tab10")
    colours = {m: cmap(k % 10) for k, m in enumerate(methods)}
    markers = dict(zip(groups, "os^vDP*Xh<>", strict=False))
    fig, ax = plt.subplots(figsize=(9.0, 5.0), layout="constrained")
    for p in pts:
        ax.loglog(p.cost, max(p.error, 1e-16), markers.get(p.group, "o"), color=colours[p.method], alpha=0.8, ms=6, linestyle="none")
    best = front(pts)
    if best:
        ax.step([p.cost for p in best], [max(p.error, 1e-16) for p in best], where="post", color="0.3", lw=1.2, label="Pareto front")
    for ref in references:
        ax.loglog(ref.cost, max(ref.error, 1e-16), "kx", ms=8)
    if references:
        ax.plot([], [], "kx", label=references[0].method)
    for m in methods:
        ax.plot([], [], "s", color=colours[m], label=m)
    for g in groups:
        ax.plot([], [], markers.get(g, "o"), color="0.5", label=f"layout: {g or 'the scene default'}")
    ax.margins(0.08)
    lo, hi = sorted(ax.get_ylim())
    for tol in TOLERANCES:
        if lo <= tol <= hi:
            ax.axhline(tol, color="0.8", lw=0.8, ls="--")
    ax.set_xlabel("stepping time [s] (compilation excluded)")
    ax.set_ylabel(f"|{error_name}| [-]")
    ax.grid(True, which="both", alpha=0.3)
    readable_log_ticks(ax)
    outside_legend(fig, ax)
    if title:
        ax.set_title(title, fontsize=10)
    return save_figure(fig, Path(path))


def section(
    rows: Iterable[Mapping[str, Any]],
    error: str,
    figure_path: Path,
    references: Sequence[Point] = (),
    references_note: str = "",
    alternatives: Sequence[str] = (),
) -> list[str]:
    """The report's Markdown section: the figure and the cheapest-configuration table (no
    lines when no row has the error); ``references`` (another code's runs, see
    :func:`read_reference_points`) drawn as crosses and listed, not ranked;
    ``references_note`` says where they come from (or why there are none);
    ``alternatives``, other measures of the same error (columns of the rows): the table
    again by each, not ranked, with what differs from the ranking's answers."""
    rows = list(rows)
    pts = points(rows, error)
    if not pts:
        return []
    configs = configurations(rows, error)
    fig = figure(pts, figure_path, error, references, title="error against cost")
    caption = (
        f"The cheapest scheme for a given error: |{error}| against stepping time (wall time less compilation) for every completed case, "
        "colour by method (a variant with its setting), marker by kind of layout (both in the legend); the line is the "
        "Pareto front of the cases (lower left is better); dashed: the tolerances of the table."
    )
    failed = [c for c in configs if not c.all_completed]
    lines = ["## The cheapest scheme for a given error", "", f"![{caption}](figures/{fig.name})", "", f"*{caption}*", ""]
    if _seeded(configs):
        lines += [
            "A configuration is a variant (with its setting of swept scheme values), a kind of layout and a particle count; its "
            "seeds are its cases. It ranks by its worst seed, and only when every seed completed; the mean over the seeds is the "
            f"alternative ranking beside it. {len(configs)} configurations, {len(failed)} of them with a seed that did "
            "not complete (not ranked).",
            "",
        ]
    else:
        lines += [
            "A configuration is a variant (with its setting of swept scheme values), a kind of layout and a particle count: "
            f"one case each, as no seed is swept. {len(configs)} configurations, {len(failed)} of them did not complete (not ranked).",
            "",
        ]
    lines += table(configs, error)
    ranked = [Point(c.method, c.group, c.particles, c.cost, c.error_worst) for c in configs if c.all_completed]
    best = front(ranked)
    if best:
        front_of = "worst seed against mean stepping time" if _seeded(configs) else "error against stepping time"
        lines += ["", f"On the front ({front_of}): " + "; ".join(
            f"{p.method} ({p.group}, {p.particles} particles, {p.cost:.3g} s, {_percent(p.error)})" for p in best) + "."]
    for alt in alternatives:
        alt_configs = configurations(rows, alt)
        if not any(c.completed for c in alt_configs):
            continue
        lines += [
            "",
            f"The same runs by |{alt}|, another measure of the same error (the ranking above is by |{error}|):",
            "",
            *table(alt_configs, alt),
            "",
            agreement(configs, alt_configs, alt),
        ]
    if references:
        lines += [
            "",
            "Another code's runs (the crosses; not ranked, not on the front), each with the cheapest configuration "
            "here whose worst seed has a smaller error. They were timed in a run of their own, not alternated with "
            "these cases, and their scheme is that code's own: compare the times roughly.",
            "",
            *reference_table(references, error, configs),
        ]
    if references_note:
        lines += ["", references_note]
    return lines


#: The columns a reference-points file must have (besides the error column).
REFERENCE_COLUMNS: tuple[str, ...] = ("method", "group", "particles", "wall_time")


def read_reference_points(path: Path | str, error: str) -> list[Point]:
    """Another code's runs from a CSV file, as points drawn beside the study's cases.

    The file (``#`` lines are comments, e.g. how the runs were made) has a header with at
    least the columns ``method``, ``group``, ``particles``, ``wall_time`` (seconds) and
    ``error`` (the study's error measure, e.g. ``ab_error_extent``); one run per line. A
    missing column or a value that is not a finite number is an error naming the file,
    the line and the column."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SphkitError(f"{path}: cannot read the reference points ({exc.strerror or exc})") from None
    numbered = [(k, line) for k, line in enumerate(text.splitlines(), start=1) if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise SphkitError(f"{path}: no header and no runs (expected the columns {', '.join((*REFERENCE_COLUMNS, error))})")
    reader = csv.reader([line for _, line in numbered])
    header = [h.strip() for h in next(reader)]
    missing = [c for c in (*REFERENCE_COLUMNS, error) if c not in header]
    if missing:
        raise SphkitError(
            f"{path}:{numbered[0][0]}: the header lacks the column{'s' if len(missing) > 1 else ''} {', '.join(missing)} "
            f"(expected at least {', '.join((*REFERENCE_COLUMNS, error))}; found {', '.join(header)})"
        )
    col = {name: header.index(name) for name in (*REFERENCE_COLUMNS, error)}
    out = []
    for (line_no, _), fields in zip(numbered[1:], reader, strict=True):
        if len(fields) != len(header):
            raise SphkitError(f"{path}:{line_no}: {len(fields)} values for the {len(header)} columns of the header")

        def number(name: str) -> float:
            raw = fields[col[name]].strip()
            try:
                value = float(raw)
            except ValueError:
                value = math.nan
            if not math.isfinite(value):
                raise SphkitError(f"{path}:{line_no}: column {name}: expected a finite number, found {raw!r}")
            return value

        cost, err, particles = number("wall_time"), number(error), number("particles")
        if cost <= 0.0:
            raise SphkitError(f"{path}:{line_no}: column wall_time: expected a positive time in seconds, found {cost!r}")
        if particles < 1 or particles != int(particles):
            raise SphkitError(f"{path}:{line_no}: column particles: expected a whole number >= 1, found {fields[col['particles']]!r}")
        out.append(Point(fields[col["method"]].strip(), fields[col["group"]].strip(), int(particles), cost, abs(err)))
    return out


def reference_table(refs: Sequence[Point], error_name: str, configs: Sequence[Configuration] = ()) -> list[str]:
    """The reference points as a Markdown table, each with the cheapest configuration of
    ``configs`` whose worst seed is below its error (and that one's cost over its own)."""
    lines = [
        f"| code | layout | particles | wall time [s] | \\|{error_name}\\| | cheapest configuration below that error | its mean stepping time [s] | its time / the code's |",
        "|---|---|---:|---:|---:|---|---:|---:|",
    ]
    for p in refs:
        best = cheapest_configuration(configs, p.error) if configs else None
        there = (
            f"{best.method} ({best.group}, {best.particles}): {_percent(best.error_worst)} | {best.cost:.3g} | {best.cost / p.cost:.2f}"
            if best is not None
            else "none | | "
        )
        lines.append(f"| {p.method} | {p.group} | {p.particles} | {p.cost:.3g} | {_percent(p.error)} | {there} |")
    return lines


def _percent(x: float) -> str:
    return f"{100.0 * x:.3g} %"
